//! Where a derived object came from, as metadata: for each object it was made from, a `derived_from`
//! entry (its name) and a `derived_version` entry (`wiping v1`); and one `made_by` entry for each
//! statement that made it, in order. A query matches them as any metadata (`MOTION WHERE derived_from
//! = 'wiping'`); `show` prints them as the object's provenance. They describe one version only: a new
//! version of the name does not take them from the one before.

use super::meta::{MetaEntry, Origin};

pub const DERIVED_FROM: &str = "derived_from";
pub const DERIVED_VERSION: &str = "derived_version";
pub const MADE_BY: &str = "made_by";

/// Whether `key` is one of provenance's.
pub fn is_provenance(key: &str) -> bool {
    key == DERIVED_FROM || key == DERIVED_VERSION || key == MADE_BY
}

/// The entries for sources (name, version) and the statements that made an object.
pub fn entries(sources: &[(String, u32)], made_by: &[String]) -> Vec<MetaEntry> {
    let mut out: Vec<MetaEntry> =
        sources.iter().map(|(name, _)| MetaEntry::text(DERIVED_FROM, name.clone(), Origin::Own)).collect();
    out.extend(
        sources
            .iter()
            .filter(|(_, v)| *v > 0)
            .map(|(name, v)| MetaEntry::text(DERIVED_VERSION, format!("{name} v{v}"), Origin::Own)),
    );
    out.extend(made_by.iter().map(|s| MetaEntry::text(MADE_BY, s.clone(), Origin::Own)));
    out
}

/// The sources (name, version; 0 where none is known) and statements `meta` records of its object
/// itself (not what was carried up to it from what it contains).
pub fn read(meta: &[MetaEntry]) -> (Vec<(String, u32)>, Vec<String>) {
    let own: Vec<&MetaEntry> = meta.iter().filter(|m| m.origin != Origin::Propagated).collect();
    let meta = own.as_slice();
    let version = |name: &str| {
        meta.iter()
            .filter(|m| m.key == DERIVED_VERSION)
            .find_map(|m| m.text.strip_prefix(name)?.strip_prefix(" v")?.parse().ok())
            .unwrap_or(0)
    };
    let sources = meta.iter().filter(|m| m.key == DERIVED_FROM).map(|m| (m.text.clone(), version(&m.text))).collect();
    let made = meta.iter().filter(|m| m.key == MADE_BY).map(|m| m.text.clone()).collect();
    (sources, made)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn provenance_reads_back_as_it_was_written() {
        let sources = vec![("kicking".to_string(), 1), ("wagging".into(), 3)];
        let made = vec!["JOIN kicking WITH wagging WHEN (50, 60)".to_string()];
        let e = entries(&sources, &made);
        assert!(e.iter().all(|m| is_provenance(&m.key) && m.origin == Origin::Own));
        assert_eq!(read(&e), (sources, made));
    }
}
