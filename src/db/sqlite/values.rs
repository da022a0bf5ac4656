//! The distinct values of each attribute, in lower case, with their padded trigrams: what a ranked
//! query finds a value by (`=`, `~`, LIKE) without reading every metadata row. Every write that adds
//! a row gives it its value here ([`Values::id`]); a row copied from another (carried up into a
//! container) copies its value. A value outlives the rows that held it (an old version's): it is then
//! a candidate that no row answers, never a wrong answer.

use std::collections::HashMap;

use rusqlite::{Connection, OptionalExtension, params};

use crate::db::lookup::{fold, grams_of};

/// A value's id, by its key and folded text.
pub const VALUE_ID: &str = "SELECT id FROM meta_value WHERE key = ?1 AND folded = ?2";

/// The value ids of one write, remembered: an import stores the same few values (a colour, a type)
/// thousands of times.
#[derive(Default)]
pub struct Values {
    /// By key, then folded text: a value found again is looked up without a copy of its key.
    known: HashMap<String, HashMap<String, i64>>,
}

impl Values {
    /// The id of `key`'s value `text`, made (with its trigrams) when the library has not got it.
    pub fn id(&mut self, conn: &Connection, key: &str, text: &str) -> rusqlite::Result<i64> {
        let folded = fold(text);
        if let Some(id) = self.known.get(key).and_then(|k| k.get(&folded)) {
            return Ok(*id);
        }
        let found: Option<i64> =
            conn.prepare_cached(VALUE_ID)?.query_row(params![key, folded], |r| r.get(0)).optional()?;
        let id = match found {
            Some(id) => id,
            None => {
                let grams = grams_of(&folded);
                conn.prepare_cached("INSERT INTO meta_value (key, folded, grams) VALUES (?1, ?2, ?3)")?
                    .execute(params![key, folded, !grams.is_empty()])?;
                let id = conn.last_insert_rowid();
                let mut st =
                    conn.prepare_cached("INSERT OR IGNORE INTO meta_gram (key, gram, value) VALUES (?1, ?2, ?3)")?;
                for g in grams {
                    st.execute(params![key, g, id])?;
                }
                id
            }
        };
        self.known.entry(key.to_string()).or_default().insert(folded, id);
        Ok(id)
    }
}

/// Gives every metadata row of a library made before values were kept its value: each distinct
/// (key, text) once, then every row by a join (the schema migration that adds them).
pub fn fill(conn: &Connection) -> rusqlite::Result<()> {
    conn.execute_batch(
        "CREATE TEMP TABLE fold_of (key TEXT, text TEXT, value INTEGER, PRIMARY KEY (key, text)) WITHOUT ROWID",
    )?;
    {
        let mut values = Values::default();
        let mut distinct = conn.prepare("SELECT DISTINCT key, text FROM meta")?;
        let mut rows = distinct.query([])?;
        let mut put = conn.prepare("INSERT INTO fold_of (key, text, value) VALUES (?1, ?2, ?3)")?;
        while let Some(r) = rows.next()? {
            let (key, text): (String, String) = (r.get(0)?, r.get(1)?);
            let id = values.id(conn, &key, &text)?;
            put.execute(params![key, text, id])?;
        }
    }
    conn.execute_batch(
        "UPDATE meta SET value = (SELECT f.value FROM fold_of f WHERE f.key = meta.key AND f.text = meta.text);
         DROP TABLE fold_of;",
    )?;
    Ok(())
}
