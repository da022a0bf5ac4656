//! The ranking as every query once made it: the newest objects' metadata held in memory column by
//! column, each condition a scan. The stores now find rows by their indexes ([`super::lookup`]);
//! the tests hold them to this, the plain reading of the rules.

use std::collections::HashMap;
use std::sync::OnceLock;

use super::query::{self, Cond, Op, Test, Value};
use super::rank::{Degrees, Rows};
use super::{Kind, ObjectId, Result};

/// One attribute of the objects of one kind: a row per stored value.
#[derive(Default)]
pub struct Column {
    obj: Vec<u32>,
    text: Vec<String>,
    lower: Vec<String>,
    num: Vec<f64>,
    by_text: OnceLock<Distinct>,
    /// Which distinct values (by their place in [`Distinct`]) have each padded trigram.
    grams: OnceLock<HashMap<[char; 3], Vec<u32>>>,
}

impl Column {
    fn rows_with_text(&self, lower: &str) -> &[u32] {
        let d = self.distinct();
        d.index.get(lower).map(|&k| d.values[k].1.as_slice()).unwrap_or(&[])
    }

    /// Each distinct value (lower case) and the rows that hold it.
    fn distinct(&self) -> &Distinct {
        self.by_text.get_or_init(|| {
            let mut d = Distinct::default();
            for (r, t) in self.lower.iter().enumerate() {
                let k = *d.index.entry(t.clone()).or_insert_with(|| {
                    d.values.push((t.clone(), Vec::new()));
                    d.values.len() - 1
                });
                d.values[k].1.push(r as u32);
            }
            d
        })
    }

    /// The distinct values that may match `term`: those sharing enough padded trigrams with it
    /// ([`query::FuzzyTerm::shared_trigrams`]), or all of them where no count rules any out.
    fn fuzzy_candidates(&self, term: &query::FuzzyTerm) -> Vec<usize> {
        let d = self.distinct();
        let need = term.shared_trigrams();
        if need == 0 {
            return (0..d.values.len()).collect();
        }
        let grams = self.grams.get_or_init(|| {
            let mut m: HashMap<[char; 3], Vec<u32>> = HashMap::new();
            for (k, (t, _)) in d.values.iter().enumerate() {
                for g in query::padded_trigrams(t) {
                    m.entry(g).or_default().push(k as u32);
                }
            }
            m
        });
        let mut count = vec![0u16; d.values.len()];
        let mut out = Vec::new();
        for g in query::padded_trigrams(term.text()) {
            for &k in grams.get(&g).map(|v| v.as_slice()).unwrap_or(&[]) {
                let c = &mut count[k as usize];
                *c = c.saturating_add(1);
                if *c as usize == need {
                    out.push(k as usize);
                }
            }
        }
        out
    }
}

/// The distinct values of a column, each with the rows holding it.
#[derive(Default)]
pub struct Distinct {
    index: HashMap<String, usize>,
    values: Vec<(String, Vec<u32>)>,
}

/// The metadata of the newest objects of one kind.
#[derive(Default)]
pub struct KindIndex {
    pub ids: Vec<ObjectId>,
    pos: HashMap<ObjectId, u32>,
    columns: HashMap<String, Column>,
}

impl KindIndex {
    pub fn push(&mut self, id: ObjectId, key: &str, text: String, num: Option<f64>) {
        // Rows come grouped by object: the last one looked up is usually the one.
        let k = match self.ids.last() {
            Some(last) if *last == id => (self.ids.len() - 1) as u32,
            _ => match self.pos.get(&id) {
                Some(&k) => k,
                None => {
                    self.ids.push(id);
                    let k = (self.ids.len() - 1) as u32;
                    self.pos.insert(id, k);
                    k
                }
            },
        };
        let col = match self.columns.get_mut(key) {
            Some(c) => c,
            None => self.columns.entry(key.to_string()).or_default(),
        };
        col.obj.push(k);
        col.lower.push(if text.bytes().any(|b| b.is_ascii_uppercase()) || !text.is_ascii() {
            text.to_lowercase()
        } else {
            text.clone()
        });
        col.text.push(text);
        col.num.push(num.unwrap_or(f64::NAN));
    }

    /// How well each object meets `c` (0: not at all), by object position.
    fn cond(&self, c: &Cond) -> Vec<f32> {
        let mut out = vec![0f32; self.ids.len()];
        let Some(col) = self.columns.get(&c.attr) else { return out };
        let mut mark = |r: usize, d: f64| {
            let o = col.obj[r] as usize;
            if d as f32 > out[o] {
                out[o] = d as f32;
            }
        };
        let num = |r: usize| if col.num[r].is_nan() { None } else { Some(col.num[r]) };
        match &c.test {
            Test::Compare(Op::Eq, Value::Text(t)) => {
                for &r in col.rows_with_text(&t.to_lowercase()) {
                    mark(r as usize, 1.0);
                }
            }
            Test::Compare(Op::Fuzzy, Value::Text(t)) => {
                // Each distinct value is scored once; the trigram count only leaves out values that
                // cannot match (see `FuzzyTerm::shared_trigrams`), so the index gives the scorer's answer.
                let term = query::FuzzyTerm::new(&t.to_lowercase());
                let d = col.distinct();
                for k in col.fuzzy_candidates(&term) {
                    let (text, rows) = &d.values[k];
                    let s = term.similarity(text);
                    if s > 0.0 {
                        for &r in rows {
                            mark(r as usize, s);
                        }
                    }
                }
            }
            _ => {
                for r in 0..col.obj.len() {
                    let d = query::degree(&c.test, &col.text[r], num(r));
                    if d > 0.0 {
                        mark(r, d);
                    }
                }
            }
        }
        out
    }
}

/// The whole in-memory index: one per kind, stamped with the database version it was read at,
/// with the rest of what a ranked query reads, so that a query asks the database only who its
/// answers are (a round trip each is what a server store pays for every read).
#[derive(Default)]
pub struct MetaIndex {
    pub data_version: i64,
    pub kinds: HashMap<Kind, KindIndex>,
    /// The newest scenes holding each object, lowest id first: where a model or motion is found.
    pub scenes_holding: HashMap<ObjectId, Vec<ObjectId>>,
    pub weights: HashMap<String, f64>,
    /// The attributes a query may name.
    pub attributes: Vec<String>,
}

impl Rows for MetaIndex {
    fn meeting(&self, kinds: &[Kind], cond: &Cond) -> Result<Vec<Degrees>> {
        Ok(kinds
            .iter()
            .map(|kind| {
                let Some(objects) = self.kinds.get(kind) else { return Degrees::default() };
                let dense = objects.cond(cond);
                dense.into_iter().enumerate().filter(|(_, d)| *d > 0.0).map(|(k, d)| (objects.ids[k], d)).collect()
            })
            .collect())
    }

    fn scenes_holding(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, Vec<ObjectId>>> {
        Ok(ids.iter().filter_map(|id| Some((*id, self.scenes_holding.get(id)?.clone()))).collect())
    }

    fn weights(&self) -> Result<HashMap<String, f64>> {
        Ok(self.weights.clone())
    }

    fn attributes(&self) -> Result<Vec<String>> {
        Ok(self.attributes.clone())
    }
}
