//! The metadata of the newest objects, held in memory column by column, so that a ranked query costs a
//! scan of a few arrays rather than thousands of B-tree probes. Built from SQLite on the first query and
//! dropped whenever the database changes (by this store, or by another process: `PRAGMA data_version`).

use std::collections::HashMap;
use std::sync::OnceLock;

use super::query::{self, Cond, Filter, Op, Test, Value};
use super::{Kind, ObjectId};

/// One attribute of the objects of one kind: a row per stored value.
#[derive(Default)]
pub struct Column {
    obj: Vec<u32>,
    text: Vec<String>,
    lower: Vec<String>,
    num: Vec<f64>,
    by_text: OnceLock<HashMap<String, Vec<u32>>>,
    grams: OnceLock<HashMap<[char; 3], Vec<u32>>>,
}

fn trigrams(s: &str) -> Vec<[char; 3]> {
    let c: Vec<char> = s.chars().collect();
    let mut g: Vec<[char; 3]> = c.windows(3).map(|w| [w[0], w[1], w[2]]).collect();
    g.sort();
    g.dedup();
    g
}

impl Column {
    fn rows_with_text(&self, lower: &str) -> &[u32] {
        let map = self.by_text.get_or_init(|| {
            let mut m: HashMap<String, Vec<u32>> = HashMap::new();
            for (r, t) in self.lower.iter().enumerate() {
                m.entry(t.clone()).or_default().push(r as u32);
            }
            m
        });
        map.get(lower).map(|v| v.as_slice()).unwrap_or(&[])
    }

    /// Rows sharing at least half of the term's trigrams: the only ones a typo of it can be.
    fn fuzzy_candidates(&self, term: &str) -> Vec<u32> {
        let grams = self.grams.get_or_init(|| {
            let mut m: HashMap<[char; 3], Vec<u32>> = HashMap::new();
            for (r, t) in self.lower.iter().enumerate() {
                for g in trigrams(t) {
                    m.entry(g).or_default().push(r as u32);
                }
            }
            m
        });
        let want = trigrams(term);
        let need = want.len().div_ceil(2).max(1) as u8;
        let mut count = vec![0u8; self.obj.len()];
        let mut out = Vec::new();
        for g in &want {
            for &r in grams.get(g).map(|v| v.as_slice()).unwrap_or(&[]) {
                let c = &mut count[r as usize];
                *c = c.saturating_add(1);
                if *c == need {
                    out.push(r);
                }
            }
        }
        out
    }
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

    pub fn position(&self, id: ObjectId) -> Option<u32> {
        self.pos.get(&id).copied()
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
            Test::Compare(Op::Fuzzy, Value::Text(t)) if t.chars().count() >= 4 => {
                let q = t.to_lowercase();
                for r in col.fuzzy_candidates(&q) {
                    let s = query::similarity_lower(&col.lower[r as usize], &q);
                    if s >= query::FUZZY_THRESHOLD {
                        mark(r as usize, s);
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

    /// Each object's score for `f` (0: it does not meet it), and the filter's weight.
    pub fn eval(&self, f: &Filter, w: &HashMap<String, f64>) -> (Vec<f32>, f64) {
        match f {
            Filter::Cond(c) => (self.cond(c), w.get(&c.attr).copied().unwrap_or(1.0)),
            Filter::And(parts) | Filter::Or(parts) => {
                let and = matches!(f, Filter::And(_));
                let mut acc = vec![0f32; self.ids.len()];
                let mut all = vec![true; if and { self.ids.len() } else { 0 }];
                let mut total = 0.0;
                for p in parts {
                    let (s, pw) = self.eval(p, w);
                    total += pw;
                    for (k, v) in s.iter().enumerate() {
                        acc[k] += v * pw as f32;
                        if and && *v <= 0.0 {
                            all[k] = false;
                        }
                    }
                }
                let t = total.max(1e-12) as f32;
                for (k, a) in acc.iter_mut().enumerate() {
                    *a = if and && !all[k] { 0.0 } else { *a / t };
                }
                (acc, total)
            }
        }
    }
}

/// The whole in-memory index: one per kind, stamped with the database version it was read at.
#[derive(Default)]
pub struct MetaIndex {
    pub data_version: i64,
    pub kinds: HashMap<Kind, KindIndex>,
}
