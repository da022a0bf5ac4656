//! A ranked query's reads on SQLite, each by an index whatever the library's size: a value found by
//! its text or its trigrams ([`super::values`]) and then the rows holding it, a number by its range.
//! Only a test that no index orders (`!=`, `~` of a number, a comparison of a value that is not a
//! number) reads every newest row of its attribute.

use std::collections::HashMap;

use rusqlite::{OptionalExtension, params};

use super::SqliteStore;
use super::values::{VALUE_ID, fold, gram_text};
use crate::db::query::{self, Cond, FuzzyTerm, Op, Test, Value};
use crate::db::rank::{Degrees, Rows, mark};
use crate::db::{Kind, ObjectId, Result};

/// Past this many matching values, their rows are found by one pass over the attribute's rows rather
/// than a lookup a value (a lookup costs about what a pass costs for 4 to 5 rows).
const MANY_VALUES: usize = 20_000;

/// Past this many candidates for `~`, the attribute's values are read in one pass rather than one by
/// one.
const MANY_CANDIDATES: usize = 512;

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

impl SqliteStore {
    /// The values of `key` that meet `score` (above 0), each with its score.
    fn values_where(&self, key: &str, mut score: impl FnMut(&str) -> f64) -> Result<Vec<(i64, f64)>> {
        self.values_by(VALUES_OF_KEY, key, |_, t| score(t))
    }

    /// The values `sql` reads of `key` that meet `score` (given each value's id and text).
    fn values_by(&self, sql: &str, key: &str, mut score: impl FnMut(i64, &str) -> f64) -> Result<Vec<(i64, f64)>> {
        let mut st = self.conn.prepare_cached(sql)?;
        let mut rows = st.query([key])?;
        let mut out = Vec::new();
        while let Some(r) = rows.next()? {
            let id = r.get(0)?;
            let s = score(id, r.get_ref(1)?.as_str().unwrap_or(""));
            if s > 0.0 {
                out.push((id, s));
            }
        }
        Ok(out)
    }

    /// The values of `key` that `term` may match. Every value it matches shares at least `need` of
    /// the term's `T` padded trigrams, so of the `k` rarest lists it is in at least
    /// `need - (T - k)`: from `k = T - need + 1` (in one at least) every match is among those lists'
    /// values, and one list more (in two at least) leaves out most values that share a common
    /// trigram alone. Only what passes the count is read and scored exactly.
    fn fuzzy_values(&self, key: &str, term: &FuzzyTerm) -> Result<Vec<(i64, f64)>> {
        let need = term.shared_trigrams();
        if need == 0 {
            return self.values_where(key, |t| term.similarity(t));
        }
        let grams: Vec<String> = query::padded_trigrams(term.text()).iter().map(gram_text).collect();
        let mut count = self.conn.prepare_cached(GRAM_COUNT)?;
        let mut counted: Vec<(i64, &String)> = Vec::with_capacity(grams.len());
        for g in &grams {
            counted.push((count.query_row(params![key, g], |r| r.get(0))?, g));
        }
        counted.sort();
        let t = grams.len();
        let fewest = t.saturating_sub(need) + 1;
        let k = (fewest + 1).min(t);
        let at_least = (need + k).saturating_sub(t).max(1);
        let mut list = self.conn.prepare_cached(GRAM_LIST)?;
        let mut lists_in: HashMap<i64, usize> = HashMap::new();
        for (_, g) in counted.into_iter().take(k) {
            let mut rows = list.query(params![key, g])?;
            while let Some(r) = rows.next()? {
                *lists_in.entry(r.get(0)?).or_default() += 1;
            }
        }
        // The values whose trigrams are not kept are scored all.
        let mut out = self.values_by(BARE_VALUES, key, |_, t| term.similarity(t))?;
        lists_in.retain(|_, n| *n >= at_least);
        if lists_in.len() > MANY_CANDIDATES {
            // Many candidates (a short term): the key's values read in one pass, not one by one.
            let candidate = |id, t: &str| if lists_in.contains_key(&id) { term.similarity(t) } else { 0.0 };
            out.extend(self.values_by(VALUES_OF_KEY, key, candidate)?);
            return Ok(out);
        }
        let mut text = self.conn.prepare_cached(VALUE_TEXT)?;
        for id in lists_in.into_keys() {
            let s = text.query_row([id], |r| Ok(term.similarity(r.get_ref(0)?.as_str().unwrap_or(""))))?;
            if s > 0.0 {
                out.push((id, s));
            }
        }
        Ok(out)
    }

    /// The newest objects of `kind` whose rows of `key` hold one of `values`, each by its value's
    /// score.
    fn holding_values(&self, kind: Kind, key: &str, values: &[(i64, f64)]) -> Result<Degrees> {
        let mut out = Degrees::default();
        if values.len() > MANY_VALUES {
            let score: HashMap<i64, f64> = values.iter().copied().collect();
            let mut st = self.conn.prepare_cached(VALUES_OF_ROWS)?;
            let mut rows = st.query(params![kind.as_str(), key])?;
            while let Some(r) = rows.next()? {
                if let Some(s) = r.get::<_, Option<i64>>(1)?.and_then(|v| score.get(&v)) {
                    mark(&mut out, ObjectId(r.get(0)?), *s);
                }
            }
            return Ok(out);
        }
        let mut st = self.conn.prepare_cached(HOLDING_VALUE)?;
        for (v, s) in values {
            let mut rows = st.query(params![v, kind.as_str()])?;
            while let Some(r) = rows.next()? {
                mark(&mut out, ObjectId(r.get(0)?), *s);
            }
        }
        Ok(out)
    }

    /// The newest rows of `kind`'s `key` whose number may lie in `lo..=hi`, and those with no number
    /// (whose text may read as one), each judged by `test`.
    fn numbers_in(&self, kind: Kind, key: &str, lo: f64, hi: f64, test: &Test) -> Result<Degrees> {
        let mut out = Degrees::default();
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
        let mut rows = st.query(&args[..])?;
        while let Some(r) = rows.next()? {
            mark(&mut out, ObjectId(r.get(0)?), query::degree(test, "", r.get(1)?));
        }
        drop(rows);
        // A row without a number may hold text that reads as one.
        let mut st = self.conn.prepare_cached(WITHOUT_NUMBER)?;
        let mut rows = st.query(params![kind.as_str(), key])?;
        while let Some(r) = rows.next()? {
            let d = query::degree(test, r.get_ref(1)?.as_str().unwrap_or(""), None);
            mark(&mut out, ObjectId(r.get(0)?), d);
        }
        Ok(out)
    }

    /// Every newest row of `kind`'s `key`, judged by `test`.
    fn every_row(&self, kind: Kind, key: &str, test: &Test) -> Result<Degrees> {
        let mut out = Degrees::default();
        let mut st = self.conn.prepare_cached(EVERY_ROW)?;
        let mut rows = st.query(params![kind.as_str(), key])?;
        while let Some(r) = rows.next()? {
            let d = query::degree(test, r.get_ref(2)?.as_str().unwrap_or(""), r.get(1)?);
            mark(&mut out, ObjectId(r.get(0)?), d);
        }
        Ok(out)
    }
}

/// How the rows that meet a condition are found.
enum Finder {
    /// The rows holding one of these values (id and score).
    Values(Vec<(i64, f64)>),
    /// The rows whose number may lie between these.
    Numbers(f64, f64),
    /// Every row of the attribute.
    Every,
}

impl Rows for SqliteStore {
    fn meeting(&self, kinds: &[Kind], cond: &Cond) -> Result<Vec<Degrees>> {
        let key = cond.attr.as_str();
        let finder = match &cond.test {
            Test::Compare(Op::Eq, Value::Text(t)) => {
                let v: Option<i64> =
                    self.conn.prepare_cached(VALUE_ID)?.query_row(params![key, fold(t)], |r| r.get(0)).optional()?;
                Finder::Values(v.map(|v| vec![(v, 1.0)]).unwrap_or_default())
            }
            Test::Compare(Op::Fuzzy, Value::Text(t)) => {
                Finder::Values(self.fuzzy_values(key, &FuzzyTerm::new(&fold(t)))?)
            }
            Test::Compare(Op::Like, v) => {
                let pattern = match v {
                    Value::Text(t) => t.clone(),
                    Value::Number(n) => n.to_string(),
                };
                Finder::Values(self.values_where(key, |t| if query::like(t, &pattern) { 1.0 } else { 0.0 })?)
            }
            // A text is never less or more than another: nothing meets these.
            Test::Compare(Op::Lt | Op::Le | Op::Gt | Op::Ge, Value::Text(_)) => Finder::Values(Vec::new()),
            Test::Compare(op @ (Op::Eq | Op::Lt | Op::Le | Op::Gt | Op::Ge), Value::Number(v)) => {
                // A little wider than the test at its ends: the test itself decides there.
                let near = 2e-9 * v.abs().max(1.0);
                match op {
                    Op::Eq => Finder::Numbers(v - near, v + near),
                    Op::Lt | Op::Le => Finder::Numbers(f64::NEG_INFINITY, *v),
                    _ => Finder::Numbers(*v, f64::INFINITY),
                }
            }
            Test::Between(a, b) => Finder::Numbers(*a, *b),
            _ => Finder::Every,
        };
        kinds
            .iter()
            .map(|&kind| match &finder {
                Finder::Values(values) => self.holding_values(kind, key, values),
                Finder::Numbers(lo, hi) => self.numbers_in(kind, key, *lo, *hi, &cond.test),
                Finder::Every => self.every_row(kind, key, &cond.test),
            })
            .collect()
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

    fn weights(&self) -> Result<HashMap<String, f64>> {
        Ok(crate::db::Store::weights(self)?.into_iter().collect())
    }

    fn attributes(&self) -> Result<Vec<String>> {
        crate::db::Store::attributes(self)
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
