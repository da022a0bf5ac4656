//! Each metadata row's value on the server (`meta_value`, `meta_gram`; see [`crate::db::lookup`]):
//! made by the write that first stores it, a write's values at once, in one statement for all those
//! the library has not got.

use std::collections::{HashMap, HashSet};

use ::postgres::types::ToSql;
use ::postgres::{Error, GenericClient, Row};

use super::prepared::PreparedTx;
use crate::db::Result;
use crate::db::lookup::{fold, grams_of};

/// What reads and writes rows: a write's transaction, prepared or not.
pub trait Sql {
    fn rows(&mut self, sql: &str, params: &[&(dyn ToSql + Sync)]) -> std::result::Result<Vec<Row>, Error>;
    fn run(&mut self, sql: &str, params: &[&(dyn ToSql + Sync)]) -> std::result::Result<u64, Error>;
}

impl Sql for PreparedTx<'_> {
    fn rows(&mut self, sql: &str, params: &[&(dyn ToSql + Sync)]) -> std::result::Result<Vec<Row>, Error> {
        self.query(sql, params)
    }

    fn run(&mut self, sql: &str, params: &[&(dyn ToSql + Sync)]) -> std::result::Result<u64, Error> {
        self.execute(sql, params)
    }
}

impl Sql for ::postgres::Transaction<'_> {
    fn rows(&mut self, sql: &str, params: &[&(dyn ToSql + Sync)]) -> std::result::Result<Vec<Row>, Error> {
        GenericClient::query(self, sql, params)
    }

    fn run(&mut self, sql: &str, params: &[&(dyn ToSql + Sync)]) -> std::result::Result<u64, Error> {
        GenericClient::execute(self, sql, params)
    }
}

/// The values (key and folded text) not found are made with their trigrams, the values found keep
/// theirs; every one's id comes back in the order given. A value another writer made after this
/// statement's snapshot is not seen by its join and comes back without an id.
pub(super) const IDS: &str = "WITH input AS (SELECT k, f, g, i FROM UNNEST($1::text[], $2::text[], $3::bool[]) \
       WITH ORDINALITY AS u(k, f, g, i)), \
     made AS (INSERT INTO meta_value (key, folded, grams) SELECT k, f, g FROM input ORDER BY i \
       ON CONFLICT (key, md5(folded)) DO NOTHING RETURNING id, key, folded), \
     grams AS (INSERT INTO meta_gram (key, gram, value) \
       SELECT m.key, u.gram, m.id FROM made m JOIN input i ON i.k = m.key AND i.f = m.folded \
       JOIN UNNEST($4::bigint[], $5::text[]) AS u(at, gram) ON u.at = i.i ON CONFLICT DO NOTHING) \
     SELECT COALESCE(m.id, v.id) FROM input i LEFT JOIN made m ON m.key = i.k AND m.folded = i.f \
       LEFT JOIN meta_value v ON v.key = i.k AND md5(v.folded) = md5(i.f) AND v.folded = i.f ORDER BY i.i";

/// A value's id, by its key and folded text (by the index of their hash: a text may be longer than
/// an index entry may be).
pub const VALUE_ID: &str = "SELECT id FROM meta_value WHERE key = $1 AND md5(folded) = md5($2) AND folded = $2";

/// Values a statement, at most: their trigrams go in the same statement.
const CHUNK: usize = 4096;

/// The value ids of one write (one transaction: an id made in a transaction that is rolled back is
/// not the library's), remembered: an import stores the same few values (a colour, a type)
/// thousands of times.
#[derive(Default)]
pub struct Values {
    known: HashMap<String, HashMap<String, i64>>,
}

impl Values {
    /// The id of each value (`key`, text), made where the library has not got it.
    pub fn ids(&mut self, tx: &mut dyn Sql, values: &[(&str, &str)]) -> Result<Vec<i64>> {
        let folded: Vec<String> = values.iter().map(|(_, t)| fold(t)).collect();
        let mut wanted: Vec<(&str, &str)> = Vec::new();
        {
            let mut asked: HashSet<(&str, &str)> = HashSet::new();
            for ((k, _), f) in values.iter().zip(&folded) {
                let known = self.known.get(*k).is_some_and(|m| m.contains_key(f.as_str()));
                if !known && asked.insert((k, f.as_str())) {
                    wanted.push((k, f.as_str()));
                }
            }
        }
        for chunk in wanted.chunks(CHUNK) {
            let keys: Vec<&str> = chunk.iter().map(|v| v.0).collect();
            let texts: Vec<&str> = chunk.iter().map(|v| v.1).collect();
            let mut has = Vec::with_capacity(chunk.len());
            let (mut at, mut gram) = (Vec::new(), Vec::new());
            for (i, f) in texts.iter().enumerate() {
                let g = grams_of(f);
                has.push(!g.is_empty());
                at.extend(std::iter::repeat_n(i as i64 + 1, g.len()));
                gram.extend(g);
            }
            let rows = tx.rows(IDS, &[&keys, &texts, &has, &at, &gram])?;
            for ((k, f), r) in chunk.iter().zip(rows) {
                let id = match r.get::<_, Option<i64>>(0) {
                    Some(id) => id,
                    // Made by another writer since the statement began: a statement of its own sees it.
                    None => tx.rows(VALUE_ID, &[k, f])?.first().map(|r| r.get(0)).ok_or_else(|| {
                        crate::db::DbError::Invalid(format!("the value {f:?} of {k} was neither found nor made"))
                    })?,
                };
                self.known.entry(k.to_string()).or_default().insert(f.to_string(), id);
            }
        }
        Ok(values.iter().zip(&folded).map(|((k, _), f)| self.known[*k][f.as_str()]).collect())
    }
}

/// Gives every metadata row of a library made before values were kept its value: each distinct
/// (key, text) once, then every row by a join (the migration that adds them).
pub fn fill(tx: &mut ::postgres::Transaction) -> Result<()> {
    let distinct: Vec<(String, String)> =
        tx.query("SELECT DISTINCT key, text FROM meta", &[])?.iter().map(|r| (r.get(0), r.get(1))).collect();
    tx.batch_execute("CREATE TEMP TABLE fold_of (key TEXT, text TEXT, value BIGINT) ON COMMIT DROP")?;
    let mut values = Values::default();
    for chunk in distinct.chunks(CHUNK) {
        let pairs: Vec<(&str, &str)> = chunk.iter().map(|(k, t)| (k.as_str(), t.as_str())).collect();
        let ids = values.ids(tx, &pairs)?;
        let keys: Vec<&str> = pairs.iter().map(|p| p.0).collect();
        let texts: Vec<&str> = pairs.iter().map(|p| p.1).collect();
        tx.execute(
            "INSERT INTO fold_of (key, text, value) SELECT * FROM UNNEST($1::text[], $2::text[], $3::bigint[])",
            &[&keys, &texts, &ids],
        )?;
    }
    tx.batch_execute(
        "CREATE INDEX ON fold_of (key, text); ANALYZE fold_of;
         UPDATE meta m SET value = f.value FROM fold_of f WHERE f.key = m.key AND f.text = m.text;",
    )?;
    Ok(())
}
