//! A ranked query's reads on SQLite ([`Lookup`]), each by an index whatever the library's size: a
//! value found by its text or its trigrams ([`super::values`]) and then the rows holding it, a number
//! by its range.

use std::collections::HashMap;

use rusqlite::{OptionalExtension, params};

use super::SqliteStore;
use super::values::VALUE_ID;
use crate::db::lookup::Lookup;
use crate::db::{Kind, ObjectId, Result};

const VALUES_OF_KEY: &str = "SELECT id, folded FROM meta_value WHERE key = ?1";
/// The values of a key whose trigrams are not kept (see `meta_value.grams`).
const BARE_VALUES: &str = "SELECT id, folded FROM meta_value WHERE key = ?1 AND grams = 0";
/// Counted to a cap: past it a gram is one of the common ones, whatever its count.
const GRAM_COUNT: &str = "SELECT COUNT(*) FROM (SELECT 1 FROM meta_gram WHERE key = ?1 AND gram = ?2 LIMIT 10000)";
const GRAM_LIST: &str = "SELECT value FROM meta_gram WHERE key = ?1 AND gram = ?2";
const VALUE_TEXT: &str = "SELECT folded FROM meta_value WHERE id = ?1";
const HOLDING_VALUE: &str = "SELECT DISTINCT object FROM meta WHERE value = ?1 AND kind = ?2 AND live = 1";
const VALUES_OF_ROWS: &str = "SELECT object, value FROM meta WHERE kind = ?1 AND key = ?2 AND live = 1";
const WITHOUT_NUMBER: &str =
    "SELECT m.object, m.text FROM meta m WHERE m.kind = ?1 AND m.key = ?2 AND m.live = 1 AND m.num IS NULL";
const EVERY_ROW: &str = "SELECT object, num, text FROM meta WHERE kind = ?1 AND key = ?2 AND live = 1";
const SCENES_HOLDING: &str = "SELECT c.parent FROM contains c JOIN object o ON o.id = c.parent \
     WHERE c.child = ?1 AND o.kind = 'scene' AND o.latest = 1 ORDER BY c.parent";
/// The ends a number's range may have.
const BOUNDS: [&str; 4] = ["AND num >= ?3 AND num <= ?4", "AND num >= ?3", "AND num <= ?3", "AND num IS NOT NULL"];

fn numbers_sql(bound: &str) -> String {
    format!("SELECT object, num FROM meta WHERE kind = ?1 AND key = ?2 AND live = 1 {bound}")
}

/// Every statement a ranked query runs, for the test of their plans.
#[cfg(test)]
pub(super) fn statements() -> Vec<String> {
    let mut out: Vec<String> = [
        VALUE_ID,
        VALUES_OF_KEY,
        BARE_VALUES,
        GRAM_COUNT,
        GRAM_LIST,
        VALUE_TEXT,
        HOLDING_VALUE,
        VALUES_OF_ROWS,
        WITHOUT_NUMBER,
        EVERY_ROW,
        SCENES_HOLDING,
    ]
    .map(String::from)
    .to_vec();
    out.extend(BOUNDS.map(numbers_sql));
    out
}

/// Each row `rows` gives, to `each`.
fn each_row(mut rows: rusqlite::Rows, mut each: impl FnMut(&rusqlite::Row) -> rusqlite::Result<()>) -> Result<()> {
    while let Some(r) = rows.next()? {
        each(r)?;
    }
    Ok(())
}

fn text<'r>(r: &'r rusqlite::Row, i: usize) -> rusqlite::Result<&'r str> {
    Ok(r.get_ref(i)?.as_str().unwrap_or(""))
}

// On SQLite a statement is a call, not a round trip: the reads of many ids or grams are a statement
// each.
impl Lookup for SqliteStore {
    fn value_id(&self, key: &str, folded: &str) -> Result<Option<i64>> {
        Ok(self.conn.prepare_cached(VALUE_ID)?.query_row(params![key, folded], |r| r.get(0)).optional()?)
    }

    fn values_of_key(&self, key: &str, bare: bool, each: &mut dyn FnMut(i64, &str)) -> Result<()> {
        let mut st = self.conn.prepare_cached(if bare { BARE_VALUES } else { VALUES_OF_KEY })?;
        each_row(st.query([key])?, |r| {
            each(r.get(0)?, text(r, 1)?);
            Ok(())
        })
    }

    fn gram_counts(&self, key: &str, grams: &[&str]) -> Result<Vec<i64>> {
        let mut st = self.conn.prepare_cached(GRAM_COUNT)?;
        Ok(grams.iter().map(|g| st.query_row(params![key, g], |r| r.get(0))).collect::<rusqlite::Result<_>>()?)
    }

    fn gram_values(&self, key: &str, grams: &[&str], each: &mut dyn FnMut(i64)) -> Result<()> {
        let mut st = self.conn.prepare_cached(GRAM_LIST)?;
        for g in grams {
            each_row(st.query(params![key, g])?, |r| {
                each(r.get(0)?);
                Ok(())
            })?;
        }
        Ok(())
    }

    fn value_texts(&self, ids: &[i64], each: &mut dyn FnMut(i64, &str)) -> Result<()> {
        let mut st = self.conn.prepare_cached(VALUE_TEXT)?;
        for &id in ids {
            st.query_row([id], |r| {
                each(id, text(r, 0)?);
                Ok(())
            })?;
        }
        Ok(())
    }

    fn holding(&self, kind: Kind, values: &[i64], each: &mut dyn FnMut(ObjectId, i64)) -> Result<()> {
        let mut st = self.conn.prepare_cached(HOLDING_VALUE)?;
        for &v in values {
            each_row(st.query(params![v, kind.as_str()])?, |r| {
                each(ObjectId(r.get(0)?), v);
                Ok(())
            })?;
        }
        Ok(())
    }

    fn row_values(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, Option<i64>)) -> Result<()> {
        let mut st = self.conn.prepare_cached(VALUES_OF_ROWS)?;
        each_row(st.query(params![kind.as_str(), key])?, |r| {
            each(ObjectId(r.get(0)?), r.get(1)?);
            Ok(())
        })
    }

    fn numbers(&self, kind: Kind, key: &str, lo: f64, hi: f64, each: &mut dyn FnMut(ObjectId, f64)) -> Result<()> {
        let (bound, ends): (&str, Vec<f64>) = match (lo.is_finite(), hi.is_finite()) {
            (true, true) => (BOUNDS[0], vec![lo, hi]),
            (true, false) => (BOUNDS[1], vec![lo]),
            (false, true) => (BOUNDS[2], vec![hi]),
            (false, false) => (BOUNDS[3], vec![]),
        };
        let mut st = self.conn.prepare_cached(&numbers_sql(bound))?;
        let kind_name = kind.as_str();
        let mut args: Vec<&dyn rusqlite::ToSql> = vec![&kind_name, &key];
        args.extend(ends.iter().map(|e| e as &dyn rusqlite::ToSql));
        each_row(st.query(&args[..])?, |r| {
            each(ObjectId(r.get(0)?), r.get(1)?);
            Ok(())
        })
    }

    fn without_number(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, &str)) -> Result<()> {
        let mut st = self.conn.prepare_cached(WITHOUT_NUMBER)?;
        each_row(st.query(params![kind.as_str(), key])?, |r| {
            each(ObjectId(r.get(0)?), text(r, 1)?);
            Ok(())
        })
    }

    fn every_row(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, Option<f64>, &str)) -> Result<()> {
        let mut st = self.conn.prepare_cached(EVERY_ROW)?;
        each_row(st.query(params![kind.as_str(), key])?, |r| {
            each(ObjectId(r.get(0)?), r.get(1)?, text(r, 2)?);
            Ok(())
        })
    }

    fn scenes_holding(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, Vec<ObjectId>>> {
        let mut st = self.conn.prepare_cached(SCENES_HOLDING)?;
        let mut out = HashMap::new();
        for id in ids {
            let scenes: Vec<ObjectId> =
                st.query_map([id.0], |r| r.get(0).map(ObjectId))?.collect::<rusqlite::Result<_>>()?;
            if !scenes.is_empty() {
                out.insert(*id, scenes);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::db::Store;
    use crate::db::index::MetaIndex;
    use crate::db::rank;

    /// The library's newest rows held in memory, as every query read them before schema 4 (and as
    /// the PostgreSQL store still does): the ranking the indexes must give again.
    fn in_memory(store: &SqliteStore) -> MetaIndex {
        let mut ix = MetaIndex::default();
        let mut st = store.conn.prepare("SELECT object, kind, key, text, num FROM meta WHERE live = 1").unwrap();
        let mut rows = st.query([]).unwrap();
        while let Some(r) = rows.next().unwrap() {
            let kind = Kind::parse(r.get_ref(1).unwrap().as_str().unwrap()).unwrap();
            let key: String = r.get(2).unwrap();
            ix.kinds.entry(kind).or_default().push(
                ObjectId(r.get(0).unwrap()),
                &key,
                r.get(3).unwrap(),
                r.get(4).unwrap(),
            );
        }
        let mut st = store
            .conn
            .prepare(
                "SELECT c.child, c.parent FROM contains c JOIN object o ON o.id = c.parent \
                 WHERE o.kind = 'scene' AND o.latest = 1 ORDER BY c.child, c.parent",
            )
            .unwrap();
        let mut rows = st.query([]).unwrap();
        while let Some(r) = rows.next().unwrap() {
            ix.scenes_holding.entry(ObjectId(r.get(0).unwrap())).or_default().push(ObjectId(r.get(1).unwrap()));
        }
        ix.weights = Store::weights(store).unwrap().into_iter().collect();
        ix.attributes = Store::attributes(store).unwrap();
        ix
    }

    #[test]
    fn the_indexes_rank_as_the_rows_held_in_memory_did() {
        let dir = tempfile::tempdir().unwrap();
        let mut store = SqliteStore::open(&dir.path().join("r.db"), true).unwrap();
        crate::sample::seed(&mut store).unwrap();
        // Values a query may trip on: upper case and accents, a number written as text, a word list.
        let dog = store.find(Some(Kind::Model), "dog").unwrap().unwrap().id;
        store.set_attribute(dog, "keywords", Some("Fetch, KICK, Café")).unwrap();
        store.set_attribute(dog, "rating", Some("4.5")).unwrap();
        let ball = store.find(Some(Kind::Model), "ball1").unwrap().unwrap().id;
        store.set_attribute(ball, "keywords", Some("kick ball")).unwrap();
        store.set_attribute(ball, "rating", Some("high")).unwrap();
        let ix = in_memory(&store);
        let queries = [
            "MODEL WHERE name ~ 'dgo'",
            "MODEL WHERE name ~ 'an' LIMIT 4",
            "MODEL WHERE name ~ 'barmiad'",
            "SCENE WHERE name ~ 'dog'",
            "MOTION WHERE name ~ 'walkin'",
            "MODEL WHERE category = 'ANIMAL'",
            "MODEL WHERE category LIKE 'b%'",
            "SCENE WHERE category LIKE '%o%' LIMIT 3",
            "MODEL WHERE size < 1",
            "MODEL WHERE size <= 0.092 OR joints = 17",
            "MODEL WHERE size BETWEEN 0.5 AND 2",
            "SCENE WHERE duration >= 1.5 OR category = 'sport'",
            "MOTION WHERE duration > 1 AND duration < 2.5",
            "MODEL WHERE type != 'humanoid'",
            "MODEL WHERE size ~ 2",
            "MODEL WHERE keywords ~ 'kik'",
            "MODEL WHERE keywords ~ 'cafe'",
            "MODEL WHERE keywords = 'kick ball' OR rating > 4",
            "MODEL WHERE rating ~ 'hihg' OR rating = 4.5",
            "SCENE WHERE keywords ~ 'fetch' AND size > 1",
            "MODEL WHERE name ~ 'dog' AND category = 'animal' LIMIT 1",
            "MODEL",
            "SCENE LIMIT 2",
        ];
        for text in queries {
            let q = crate::db::query::parse_query_loosely(text).unwrap();
            let shown = |hits: Vec<crate::db::Hit>| -> Vec<(String, String, Option<String>)> {
                hits.into_iter().map(|h| (h.object.name, format!("{:.6}", h.score), h.scene)).collect()
            };
            let now = shown(rank::answer(&store, &q, &store, |ids| store.infos(ids)).unwrap());
            let before = shown(rank::answer(&store, &q, &ix, |ids| store.infos(ids)).unwrap());
            assert_eq!(now, before, "{text}");
            assert!(!now.is_empty(), "{text} finds something");
        }
    }
}
