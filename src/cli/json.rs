//! The JSON the command line prints (`docs/JSON.md`): one shape per kind of thing, whichever command
//! prints it. A stored object is a [`Record`] in `ls`, `query`, `show`, `import`, `export` and `rm`
//! alike; times are RFC 3339; numbers read from single-precision data are written as the shortest
//! decimal that is that number ([`animdb::decimal`]) (`-0.00405`, not `-0.004050000105053186`); enums are lowercase words.

use std::collections::BTreeMap;
use std::process::ExitCode;

use animdb::db::meta::MetaEntry;
use animdb::db::{Kind, ObjectInfo, Origin, Store};
use serde::Serialize;

/// A stored object: who it is, and its metadata by attribute (own and derived; what is carried up
/// from the objects it contains is theirs, and `show` lists it apart).
#[derive(Serialize)]
pub struct Record {
    pub id: i64,
    pub kind: Kind,
    pub name: String,
    pub version: u32,
    pub latest: bool,
    pub created: String,
    pub metadata: BTreeMap<String, Value>,
}

/// A metadata value: a number where it is one, else its text; an attribute given more than once
/// (several keywords) is a list of them.
#[derive(Serialize, Clone, PartialEq, Debug)]
#[serde(untagged)]
pub enum Value {
    /// A whole number (a count): written without a fraction, `17` not `17.0`.
    Integer(i64),
    Number(f64),
    Text(String),
    List(Vec<Value>),
}

impl Value {
    fn of(m: &MetaEntry) -> Value {
        // The number as its text says it: the text is what `show` prints and what a query compares.
        match m.num.and_then(|_| m.text.parse::<f64>().ok()).or(m.num) {
            Some(n) if n.fract() == 0.0 && n.abs() < 9e15 => Value::Integer(n as i64),
            Some(n) => Value::Number(n),
            None => Value::Text(m.text.clone()),
        }
    }

    fn and(self, more: Value) -> Value {
        match self {
            Value::List(mut l) => {
                l.push(more);
                Value::List(l)
            }
            one => Value::List(vec![one, more]),
        }
    }
}

/// The metadata of an object, own and derived, as [`Record::metadata`] holds it.
pub fn metadata<'a>(meta: impl IntoIterator<Item = &'a MetaEntry>) -> BTreeMap<String, Value> {
    let mut out: BTreeMap<String, Value> = BTreeMap::new();
    for m in meta.into_iter().filter(|m| m.origin != Origin::Propagated) {
        let v = Value::of(m);
        match out.remove(&m.key) {
            Some(had) => out.insert(m.key.clone(), had.and(v)),
            None => out.insert(m.key.clone(), v),
        };
    }
    out
}

pub fn record_with(info: &ObjectInfo, meta: &[MetaEntry]) -> Record {
    Record {
        id: info.id.0,
        kind: info.kind,
        name: info.name.clone(),
        version: info.version,
        latest: info.latest,
        created: rfc3339(info.created),
        metadata: metadata(meta),
    }
}

/// The record of a stored object, its metadata read from the store.
pub fn record(store: &dyn Store, info: &ObjectInfo) -> Result<Record, String> {
    let meta = store.meta(info.id).map_err(|e| format!("error: {e}"))?;
    Ok(record_with(info, &meta))
}

pub fn records(store: &dyn Store, infos: &[ObjectInfo]) -> Result<Vec<Record>, String> {
    infos.iter().map(|i| record(store, i)).collect()
}

/// Seconds since 1970 as an RFC 3339 time in UTC, to the second.
pub fn rfc3339(secs: f64) -> String {
    let t = time::OffsetDateTime::from_unix_timestamp(secs.floor() as i64).unwrap_or(time::OffsetDateTime::UNIX_EPOCH);
    t.format(&time::format_description::well_known::Rfc3339).unwrap_or_default()
}

/// Prints a value as the one JSON document of standard output.
pub fn print<T: Serialize>(v: &T) -> Result<ExitCode, String> {
    let text = serde_json::to_string_pretty(v).map_err(|e| format!("error: {e}"))?;
    super::out::say!("{text}");
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_are_rfc3339() {
        assert_eq!(rfc3339(0.0), "1970-01-01T00:00:00Z");
        assert_eq!(rfc3339(1_797_200_000.7), "2026-12-13T22:13:20Z");
    }

    #[test]
    fn repeated_attributes_are_lists_and_carried_values_stay_out() {
        let meta = [
            MetaEntry::num("size", 0.5, Origin::Derived),
            MetaEntry::text("keywords", "a", Origin::Own),
            MetaEntry::text("keywords", "b", Origin::Own),
            MetaEntry::text("category", "toy", Origin::Propagated),
        ];
        let m = metadata(&meta);
        assert_eq!(serde_json::to_string(&m).unwrap(), r#"{"keywords":["a","b"],"size":0.5}"#);
    }
}
