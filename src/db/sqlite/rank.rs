//! A ranked query's reads on SQLite, each by an index whatever the library's size: a value found by
//! its text or its trigrams ([`super::values`]) and then the rows holding it, a number by its range.
//! Only a test that no index orders (`!=`, `~` of a number, a comparison of a value that is not a
//! number) reads every newest row of its attribute.

use std::collections::{HashMap, HashSet};

use rusqlite::{OptionalExtension, params};

use super::SqliteStore;
use super::values::{fold, gram_text};
use crate::db::query::{self, Cond, FuzzyTerm, Op, Test, Value};
use crate::db::rank::{Degrees, Rows, mark};
use crate::db::{Kind, ObjectId, Result};

/// Past this many matching values, their rows are found by one pass over the attribute's rows rather
/// than a lookup a value.
const MANY_VALUES: usize = 512;

const VALUE_ID: &str = "SELECT id FROM meta_value WHERE key = ?1 AND folded = ?2";
const VALUES_OF_KEY: &str = "SELECT id, folded FROM meta_value WHERE key = ?1";
/// The values of a key whose trigrams are not kept (see `meta_value.grams`).
const BARE_VALUES: &str = "SELECT id, folded FROM meta_value WHERE key = ?1 AND grams = 0";
/// Counted to a cap: past it a gram is one of the common ones, whatever its count.
const GRAM_COUNT: &str = "SELECT COUNT(*) FROM (SELECT 1 FROM meta_gram WHERE key = ?1 AND gram = ?2 LIMIT 100000)";
const GRAM_LIST: &str =
    "SELECT g.value, v.folded FROM meta_gram g JOIN meta_value v ON v.id = g.value WHERE g.key = ?1 AND g.gram = ?2";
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
    fn values_where(&self, key: &str, score: impl FnMut(&str) -> f64) -> Result<Vec<(i64, f64)>> {
        self.values_by(VALUES_OF_KEY, key, score)
    }

    /// The values `sql` reads of `key` that meet `score`.
    fn values_by(&self, sql: &str, key: &str, mut score: impl FnMut(&str) -> f64) -> Result<Vec<(i64, f64)>> {
        let mut st = self.conn.prepare_cached(sql)?;
        let mut rows = st.query([key])?;
        let mut out = Vec::new();
        while let Some(r) = rows.next()? {
            let s = score(r.get_ref(1)?.as_str().unwrap_or(""));
            if s > 0.0 {
                out.push((r.get(0)?, s));
            }
        }
        Ok(out)
    }

    /// The values of `key` that `term` may match: every value that shares enough padded trigrams with
    /// it holds one of the `T - need + 1` rarest of its `T` (it could miss at most `need - 1`), so
    /// only their lists are read; the exact score decides.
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
        let take = grams.len().saturating_sub(need) + 1;
        let mut list = self.conn.prepare_cached(GRAM_LIST)?;
        let mut seen = HashSet::new();
        // The values whose trigrams are not kept are scored all.
        let mut out = self.values_by(BARE_VALUES, key, |t| term.similarity(t))?;
        for (_, g) in counted.into_iter().take(take) {
            let mut rows = list.query(params![key, g])?;
            while let Some(r) = rows.next()? {
                let id: i64 = r.get(0)?;
                if seen.insert(id) {
                    let s = term.similarity(r.get_ref(1)?.as_str().unwrap_or(""));
                    if s > 0.0 {
                        out.push((id, s));
                    }
                }
            }
        }
        Ok(out)
    }

    /// The newest objects of `kind` whose rows of `key` hold one of `values`, each by its value's
    /// score.
    fn holding_values(&self, kind: Kind, key: &str, values: &[(i64, f64)]) -> Result<Degrees> {
        let mut out = Degrees::new();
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
        let mut out = Degrees::new();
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
        self.each_without_number(kind, key, |id, text| mark(&mut out, id, query::degree(test, text, None)))?;
        Ok(out)
    }

    fn each_without_number(&self, kind: Kind, key: &str, mut f: impl FnMut(ObjectId, &str)) -> Result<()> {
        let mut st = self.conn.prepare_cached(WITHOUT_NUMBER)?;
        let mut rows = st.query(params![kind.as_str(), key])?;
        while let Some(r) = rows.next()? {
            f(ObjectId(r.get(0)?), r.get_ref(1)?.as_str().unwrap_or(""));
        }
        Ok(())
    }

    /// Every newest row of `kind`'s `key`, judged by `test`.
    fn every_row(&self, kind: Kind, key: &str, test: &Test) -> Result<Degrees> {
        let mut out = Degrees::new();
        let mut st = self.conn.prepare_cached(EVERY_ROW)?;
        let mut rows = st.query(params![kind.as_str(), key])?;
        while let Some(r) = rows.next()? {
            let d = query::degree(test, r.get_ref(2)?.as_str().unwrap_or(""), r.get(1)?);
            mark(&mut out, ObjectId(r.get(0)?), d);
        }
        Ok(out)
    }
}

impl Rows for SqliteStore {
    fn meeting(&self, kind: Kind, cond: &Cond) -> Result<Degrees> {
        let key = cond.attr.as_str();
        match &cond.test {
            Test::Compare(Op::Eq, Value::Text(t)) => {
                let v: Option<i64> =
                    self.conn.prepare_cached(VALUE_ID)?.query_row(params![key, fold(t)], |r| r.get(0)).optional()?;
                self.holding_values(kind, key, &v.map(|v| vec![(v, 1.0)]).unwrap_or_default())
            }
            Test::Compare(Op::Fuzzy, Value::Text(t)) => {
                let values = self.fuzzy_values(key, &FuzzyTerm::new(&fold(t)))?;
                self.holding_values(kind, key, &values)
            }
            Test::Compare(Op::Like, v) => {
                let pattern = match v {
                    Value::Text(t) => t.clone(),
                    Value::Number(n) => n.to_string(),
                };
                let values = self.values_where(key, |t| if query::like(t, &pattern) { 1.0 } else { 0.0 })?;
                self.holding_values(kind, key, &values)
            }
            // A text is never less or more than another: nothing meets these.
            Test::Compare(Op::Lt | Op::Le | Op::Gt | Op::Ge, Value::Text(_)) => Ok(Degrees::new()),
            Test::Compare(op @ (Op::Eq | Op::Lt | Op::Le | Op::Gt | Op::Ge), Value::Number(v)) => {
                // A little wider than the test at its ends: the test itself decides there.
                let near = 2e-9 * v.abs().max(1.0);
                let (lo, hi) = match op {
                    Op::Eq => (v - near, v + near),
                    Op::Lt | Op::Le => (f64::NEG_INFINITY, *v),
                    _ => (*v, f64::INFINITY),
                };
                self.numbers_in(kind, key, lo, hi, &cond.test)
            }
            Test::Between(a, b) => self.numbers_in(kind, key, *a, *b, &cond.test),
            _ => self.every_row(kind, key, &cond.test),
        }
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
