//! Field names, interned: a field holds 4 bytes for its name where a string held 24.
//!
//! A file of two million Transforms has eight million fields and a few dozen distinct names. The
//! names of the built-in types' fields are numbered once, from the schema; any other name (a
//! PROTO's, a Script's, an unknown node's) is numbered the first time it is read and kept for the
//! life of the process, as a compiler keeps its symbols: what that keeps is bounded by the names
//! the files read hold, each once however often it is used.

use std::collections::HashMap;
use std::fmt;
use std::sync::{LazyLock, RwLock};

#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub struct FieldName(u32);

struct Names {
    names: Vec<&'static str>,
    ids: HashMap<&'static str, u32>,
}

/// The built-in types' field names: read without a lock, as nearly every name is one of them.
static SCHEMA: LazyLock<Names> = LazyLock::new(|| {
    let mut names = vec![""];
    names.extend(super::schema::all_field_names());
    names.sort_unstable();
    names.dedup();
    let ids = names.iter().enumerate().map(|(k, &n)| (n, k as u32)).collect();
    Names { names, ids }
});

/// Every other name read, numbered after the schema's.
static OTHERS: LazyLock<RwLock<Names>> =
    LazyLock::new(|| RwLock::new(Names { names: Vec::new(), ids: HashMap::new() }));

impl FieldName {
    pub fn new(name: &str) -> FieldName {
        if let Some(&id) = SCHEMA.ids.get(name) {
            return FieldName(id);
        }
        let base = SCHEMA.names.len() as u32;
        if let Some(&id) = OTHERS.read().unwrap_or_else(|e| e.into_inner()).ids.get(name) {
            return FieldName(base + id);
        }
        let mut others = OTHERS.write().unwrap_or_else(|e| e.into_inner());
        if let Some(&id) = others.ids.get(name) {
            return FieldName(base + id);
        }
        let kept: &'static str = Box::leak(name.into());
        let id = others.names.len() as u32;
        others.names.push(kept);
        others.ids.insert(kept, id);
        FieldName(base + id)
    }

    pub fn as_str(self) -> &'static str {
        let k = self.0 as usize;
        match SCHEMA.names.get(k) {
            Some(n) => n,
            None => OTHERS.read().unwrap_or_else(|e| e.into_inner()).names[k - SCHEMA.names.len()],
        }
    }
}

impl std::ops::Deref for FieldName {
    type Target = str;
    fn deref(&self) -> &str {
        self.as_str()
    }
}

impl AsRef<str> for FieldName {
    fn as_ref(&self) -> &str {
        self.as_str()
    }
}

impl From<&str> for FieldName {
    fn from(s: &str) -> FieldName {
        FieldName::new(s)
    }
}

impl From<String> for FieldName {
    fn from(s: String) -> FieldName {
        FieldName::new(&s)
    }
}

impl From<&String> for FieldName {
    fn from(s: &String) -> FieldName {
        FieldName::new(s)
    }
}

impl PartialEq<str> for FieldName {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for FieldName {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl PartialEq<String> for FieldName {
    fn eq(&self, other: &String) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<FieldName> for &str {
    fn eq(&self, other: &FieldName) -> bool {
        *self == other.as_str()
    }
}

impl PartialEq<FieldName> for str {
    fn eq(&self, other: &FieldName) -> bool {
        self == other.as_str()
    }
}

impl fmt::Display for FieldName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Debug for FieldName {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.as_str(), f)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_name_is_numbered_once_and_reads_back() {
        let (a, b) = (FieldName::new("translation"), FieldName::new(&String::from("translation")));
        assert_eq!(a, b);
        assert_eq!(a, "translation");
        let odd = FieldName::new("a name no schema has, 1");
        assert_eq!(odd, FieldName::new("a name no schema has, 1"));
        assert_ne!(odd, FieldName::new("a name no schema has, 2"));
        assert_eq!(odd.as_str(), "a name no schema has, 1");
        assert_eq!(FieldName::new("").as_str(), "");
        assert_eq!(format!("{a} {odd:?}"), "translation \"a name no schema has, 1\"");
    }

    #[test]
    fn names_are_numbered_the_same_from_many_threads() {
        let ids: Vec<Vec<FieldName>> = std::thread::scope(|s| {
            let run = || (0..200).map(|k| FieldName::new(&format!("threaded {k}"))).collect::<Vec<_>>();
            let handles: Vec<_> = (0..4).map(|_| s.spawn(run)).collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        assert!(ids.windows(2).all(|w| w[0] == w[1]));
        assert_eq!(ids[0][7].as_str(), "threaded 7");
    }
}
