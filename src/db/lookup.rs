//! How a ranked query finds the rows that meet a condition by a store's indexes, whatever the
//! library's size: a value by its text or its trigrams, then the rows holding it; a number by its
//! range. Only a test that no index orders (`!=`, `~` of a number, a comparison of a value that is
//! not a number) reads every newest row of its attribute.
//!
//! Both stores keep the same tables for it (SQLite's schema 4, PostgreSQL's migration 5): each
//! attribute's distinct values in lower case (`meta_value`), their padded trigrams (`meta_gram`), and
//! each metadata row's value. A store gives the reads ([`Lookup`]); the search is here, once, so that
//! both rank alike.

use std::collections::HashMap;

use super::query::{self, Cond, FuzzyTerm, Op, Test, Value};
use super::rank::{Degrees, Rows, mark};
use super::{Kind, ObjectId, Result};

/// How a value is compared: in lower case, as the queries' `=`, `~` and LIKE compare it. Folded here,
/// not by the server, whose `lower` depends on its locale.
pub fn fold(text: &str) -> String {
    text.to_lowercase()
}

/// A trigram as the gram table holds it: its three characters.
pub fn gram_text(g: &[char; 3]) -> String {
    g.iter().collect()
}

/// Whether a value's trigrams are kept: it has a letter. A value without one (a number, a vector, a
/// colour) is most of the values stored, a `~` of text rarely means one, and those of a key are few
/// enough to be read whole when it does.
pub fn has_grams(folded: &str) -> bool {
    folded.chars().any(char::is_alphabetic)
}

/// The trigrams kept of a folded value: none where it has no letter.
pub fn grams_of(folded: &str) -> Vec<String> {
    if has_grams(folded) { query::padded_trigrams(folded).iter().map(gram_text).collect() } else { Vec::new() }
}

/// The reads a store gives for the search, each by an index. Each hands its rows to `each` as it
/// reads them.
pub trait Lookup {
    /// The id of `key`'s value `folded`.
    fn value_id(&self, key: &str, folded: &str) -> Result<Option<i64>>;
    /// Every value of `key` (id and folded text); only those without trigrams kept where `bare`.
    fn values_of_key(&self, key: &str, bare: bool, each: &mut dyn FnMut(i64, &str)) -> Result<()>;
    /// How many values of `key` have each of `grams`, each counted to 10,000 at most (past it a
    /// gram is one of the common ones, whatever its count).
    fn gram_counts(&self, key: &str, grams: &[&str]) -> Result<Vec<i64>>;
    /// The values of `key` that have each of `grams`, a value once for each it has.
    fn gram_values(&self, key: &str, grams: &[&str], each: &mut dyn FnMut(i64)) -> Result<()>;
    /// The folded text of each of `ids`.
    fn value_texts(&self, ids: &[i64], each: &mut dyn FnMut(i64, &str)) -> Result<()>;
    /// The newest objects of `kind` with a row holding one of `values`, and which value.
    fn holding(&self, kind: Kind, values: &[i64], each: &mut dyn FnMut(ObjectId, i64)) -> Result<()>;
    /// Every newest row of `kind`'s `key`: its object and value.
    fn row_values(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, Option<i64>)) -> Result<()>;
    /// The newest rows of `kind`'s `key` whose number lies in `lo..=hi` (an end may be infinite).
    fn numbers(&self, kind: Kind, key: &str, lo: f64, hi: f64, each: &mut dyn FnMut(ObjectId, f64)) -> Result<()>;
    /// The newest rows of `kind`'s `key` that have no number, with their text.
    fn without_number(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, &str)) -> Result<()>;
    /// Every newest row of `kind`'s `key`: its object, number and text.
    fn every_row(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, Option<f64>, &str)) -> Result<()>;
    /// The newest scenes holding each of `ids` directly, lowest id first (see [`Rows::scenes_holding`]).
    fn scenes_holding(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, Vec<ObjectId>>>;
}

/// A store that gives the reads ranks by them; its weights and attributes are the store's.
impl<S: Lookup + super::Store> Rows for S {
    fn meeting(&self, kinds: &[Kind], cond: &Cond) -> Result<Vec<Degrees>> {
        meeting(self, kinds, cond)
    }

    fn scenes_holding(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, Vec<ObjectId>>> {
        Lookup::scenes_holding(self, ids)
    }

    fn weights(&self) -> Result<HashMap<String, f64>> {
        Ok(super::Store::weights(self)?.into_iter().collect())
    }

    fn attributes(&self) -> Result<Vec<String>> {
        super::Store::attributes(self)
    }
}

/// Past this many matching values, their rows are found by one pass over the attribute's rows rather
/// than a lookup a value (a lookup costs about what a pass costs for 4 to 5 rows).
const MANY_VALUES: usize = 20_000;

/// Past this many candidates for `~`, the attribute's values are read in one pass rather than by id.
const MANY_CANDIDATES: usize = 512;

/// How the rows that meet a condition are found.
enum Finder {
    /// The rows holding one of these values (id and score).
    Values(Vec<(i64, f64)>),
    /// The rows whose number may lie between these.
    Numbers(f64, f64),
    /// Every row of the attribute.
    Every,
}

/// For each of `kinds`, each newest object of it that meets `cond`, and how well (see
/// [`super::rank::Rows::meeting`]).
pub fn meeting(l: &dyn Lookup, kinds: &[Kind], cond: &Cond) -> Result<Vec<Degrees>> {
    let key = cond.attr.as_str();
    let finder = match &cond.test {
        Test::Compare(Op::Eq, Value::Text(t)) => {
            Finder::Values(l.value_id(key, &fold(t))?.map(|v| vec![(v, 1.0)]).unwrap_or_default())
        }
        Test::Compare(Op::Fuzzy, Value::Text(t)) => Finder::Values(fuzzy_values(l, key, &FuzzyTerm::new(&fold(t)))?),
        Test::Compare(Op::Like, v) => {
            let pattern = match v {
                Value::Text(t) => t.clone(),
                Value::Number(n) => n.to_string(),
            };
            Finder::Values(values_where(l, key, false, |_, t| if query::like(t, &pattern) { 1.0 } else { 0.0 })?)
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
        .map(|&kind| {
            let mut out = Degrees::default();
            match &finder {
                Finder::Values(values) => holding_values(l, kind, key, values, &mut out)?,
                Finder::Numbers(lo, hi) => {
                    l.numbers(kind, key, *lo, *hi, &mut |id, n| {
                        mark(&mut out, id, query::degree(&cond.test, "", Some(n)))
                    })?;
                    // A row without a number may hold text that reads as one.
                    l.without_number(kind, key, &mut |id, t| mark(&mut out, id, query::degree(&cond.test, t, None)))?;
                }
                Finder::Every => {
                    l.every_row(kind, key, &mut |id, n, t| mark(&mut out, id, query::degree(&cond.test, t, n)))?
                }
            }
            Ok(out)
        })
        .collect()
}

/// The values of `key` (only those without trigrams where `bare`) that meet `score` (above 0).
fn values_where(
    l: &dyn Lookup,
    key: &str,
    bare: bool,
    mut score: impl FnMut(i64, &str) -> f64,
) -> Result<Vec<(i64, f64)>> {
    let mut out = Vec::new();
    l.values_of_key(key, bare, &mut |id, t| {
        let s = score(id, t);
        if s > 0.0 {
            out.push((id, s));
        }
    })?;
    Ok(out)
}

/// The values of `key` that `term` may match. Every value it matches shares at least `need` of the
/// term's `T` padded trigrams, so of the `k` rarest lists it is in at least `need - (T - k)`: from
/// `k = T - need + 1` (in one at least) every match is among those lists' values, and one list more
/// (in two at least) leaves out most values that share a common trigram alone. Only what passes the
/// count is read and scored exactly.
fn fuzzy_values(l: &dyn Lookup, key: &str, term: &FuzzyTerm) -> Result<Vec<(i64, f64)>> {
    let need = term.shared_trigrams();
    if need == 0 {
        return values_where(l, key, false, |_, t| term.similarity(t));
    }
    let grams: Vec<String> = query::padded_trigrams(term.text()).iter().map(gram_text).collect();
    let refs: Vec<&str> = grams.iter().map(String::as_str).collect();
    let mut counted: Vec<(i64, &str)> = l.gram_counts(key, &refs)?.into_iter().zip(refs.iter().copied()).collect();
    counted.sort();
    let t = grams.len();
    let fewest = t.saturating_sub(need) + 1;
    let k = (fewest + 1).min(t);
    let at_least = (need + k).saturating_sub(t).max(1);
    let rarest: Vec<&str> = counted.into_iter().take(k).map(|(_, g)| g).collect();
    let mut lists_in: HashMap<i64, usize> = HashMap::new();
    l.gram_values(key, &rarest, &mut |v| *lists_in.entry(v).or_default() += 1)?;
    // The values whose trigrams are not kept are scored all.
    let mut out = values_where(l, key, true, |_, t| term.similarity(t))?;
    lists_in.retain(|_, n| *n >= at_least);
    if lists_in.len() > MANY_CANDIDATES {
        // Many candidates (a short term): the key's values read in one pass, not one by one.
        let candidate = |id, t: &str| if lists_in.contains_key(&id) { term.similarity(t) } else { 0.0 };
        out.extend(values_where(l, key, false, candidate)?);
        return Ok(out);
    }
    let ids: Vec<i64> = lists_in.into_keys().collect();
    l.value_texts(&ids, &mut |id, t| {
        let s = term.similarity(t);
        if s > 0.0 {
            out.push((id, s));
        }
    })?;
    Ok(out)
}

/// Marks the newest objects of `kind` whose rows of `key` hold one of `values`, each by its value's
/// score.
fn holding_values(l: &dyn Lookup, kind: Kind, key: &str, values: &[(i64, f64)], out: &mut Degrees) -> Result<()> {
    let score: HashMap<i64, f64> = values.iter().copied().collect();
    if values.len() > MANY_VALUES {
        return l.row_values(kind, key, &mut |id, v| {
            if let Some(s) = v.and_then(|v| score.get(&v)) {
                mark(out, id, *s);
            }
        });
    }
    if values.is_empty() {
        return Ok(());
    }
    let ids: Vec<i64> = values.iter().map(|v| v.0).collect();
    l.holding(kind, &ids, &mut |id, v| mark(out, id, score.get(&v).copied().unwrap_or(0.0)))
}

/// What a library migrated to the values must answer, on either store: two models, Wolf (category
/// Animal, size 1.5) and Dog (animal, 0.6), stored before values were kept.
#[cfg(test)]
pub(crate) fn answers_wolf_and_dog(store: &dyn super::Store) {
    let names = |q: &str| -> Vec<String> {
        let q = query::parse_query(q).unwrap();
        store.query(&q).unwrap().into_iter().map(|h| h.object.name).collect()
    };
    assert_eq!(names("QUERY MODEL WHERE name ~ 'wulf'"), ["Wolf"]);
    assert_eq!(names("QUERY MODEL WHERE category = 'ANIMAL'"), ["Wolf", "Dog"]);
    assert_eq!(names("QUERY MODEL WHERE name LIKE 'd%'"), ["Dog"]);
    assert_eq!(names("QUERY MODEL WHERE size < 1"), ["Dog"]);
}
