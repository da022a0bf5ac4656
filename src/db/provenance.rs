//! Where a derived object came from, as metadata: one `derived_from` entry for each object it was made
//! from (its name, the version as its number), and one `made_by` entry for each statement that made
//! it, in order. A query matches them as any metadata (`MOTION WHERE derived_from = 'wiping'`);
//! `show` prints them as the object's provenance. They describe one version only: a new version of
//! the name does not take them from the one before.

use super::meta::{MetaEntry, Origin};

pub const DERIVED_FROM: &str = "derived_from";
pub const MADE_BY: &str = "made_by";

/// Whether `key` is one of provenance's.
pub fn is_provenance(key: &str) -> bool {
    key == DERIVED_FROM || key == MADE_BY
}

/// The entries for sources (name, version) and the statements that made an object.
pub fn entries(sources: &[(String, u32)], made_by: &[String]) -> Vec<MetaEntry> {
    let mut out: Vec<MetaEntry> = sources
        .iter()
        .map(|(name, version)| MetaEntry {
            key: DERIVED_FROM.into(),
            text: name.clone(),
            num: (*version > 0).then_some(*version as f64),
            origin: Origin::Own,
        })
        .collect();
    out.extend(made_by.iter().map(|s| MetaEntry::text(MADE_BY, s.clone(), Origin::Own)));
    out
}

/// The sources (name, version; 0 where none is known) and statements `meta` records.
pub fn read(meta: &[MetaEntry]) -> (Vec<(String, u32)>, Vec<String>) {
    let sources = meta
        .iter()
        .filter(|m| m.key == DERIVED_FROM)
        .map(|m| (m.text.clone(), m.num.map(|v| v as u32).unwrap_or(0)))
        .collect();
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
