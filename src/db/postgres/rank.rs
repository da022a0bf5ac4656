//! A ranked query's reads on the server ([`Lookup`]), each by an index whatever the library's size
//! (`meta_value`, `meta_gram`, `meta_by_value`, `meta_by_key`). A read of many ids or grams is one
//! statement: on a server each statement is a round trip.

use std::collections::HashMap;

use ::postgres::Row;

use super::PgStore;
use super::values::VALUE_ID;
use crate::db::lookup::Lookup;
use crate::db::{Kind, ObjectId, Result};

const VALUES_OF_KEY: &str = "SELECT id, folded FROM meta_value WHERE key = $1";
const BARE_VALUES: &str = "SELECT id, folded FROM meta_value WHERE key = $1 AND NOT grams";
const GRAM_COUNTS: &str = "SELECT (SELECT COUNT(*) FROM (SELECT 1 FROM meta_gram m WHERE m.key = $1 AND m.gram = u.g \
     LIMIT 10000) AS c) FROM UNNEST($2::text[]) WITH ORDINALITY AS u(g, i) ORDER BY u.i";
/// A value once for each gram it has, a gram given twice counting twice.
const GRAM_VALUES: &str =
    "SELECT m.value FROM UNNEST($2::text[]) AS u(g) JOIN meta_gram m ON m.key = $1 AND m.gram = u.g";
const VALUE_TEXTS: &str = "SELECT id, folded FROM meta_value WHERE id = ANY($1)";
const HOLDING: &str = "SELECT DISTINCT object, value FROM meta WHERE value = ANY($1) AND kind = $2 AND live";
const ROW_VALUES: &str = "SELECT object, value FROM meta WHERE kind = $1 AND key = $2 AND live";
/// A number's range, its ends infinite where the test has none.
const NUMBERS: &str = "SELECT object, num FROM meta WHERE kind = $1 AND key = $2 AND live AND num >= $3 AND num <= $4";
const WITHOUT_NUMBER: &str = "SELECT object, text FROM meta WHERE kind = $1 AND key = $2 AND live AND num IS NULL";
const EVERY_ROW: &str = "SELECT object, num, text FROM meta WHERE kind = $1 AND key = $2 AND live";
const SCENES_HOLDING: &str = "SELECT c.child, c.parent FROM contains c JOIN object o ON o.id = c.parent \
     WHERE c.child = ANY($1) AND o.kind = 'scene' AND o.latest ORDER BY c.child, c.parent";

/// Every statement a ranked query runs, each with arguments of its types, for the test of their plans.
#[cfg(test)]
pub(super) fn statements() -> Vec<&'static str> {
    vec![
        VALUE_ID,
        VALUES_OF_KEY,
        BARE_VALUES,
        GRAM_COUNTS,
        GRAM_VALUES,
        VALUE_TEXTS,
        HOLDING,
        ROW_VALUES,
        NUMBERS,
        WITHOUT_NUMBER,
        EVERY_ROW,
        SCENES_HOLDING,
    ]
}

impl PgStore {
    fn rows(&self, sql: &str, params: &[&(dyn ::postgres::types::ToSql + Sync)]) -> Result<Vec<Row>> {
        Ok(self.client.borrow_mut().query(sql, params)?)
    }
}

impl Lookup for PgStore {
    fn value_id(&self, key: &str, folded: &str) -> Result<Option<i64>> {
        Ok(self.rows(VALUE_ID, &[&key, &folded])?.first().map(|r| r.get(0)))
    }

    fn values_of_key(&self, key: &str, bare: bool, each: &mut dyn FnMut(i64, &str)) -> Result<()> {
        for r in self.rows(if bare { BARE_VALUES } else { VALUES_OF_KEY }, &[&key])? {
            each(r.get(0), r.get(1));
        }
        Ok(())
    }

    fn gram_counts(&self, key: &str, grams: &[&str]) -> Result<Vec<i64>> {
        Ok(self.rows(GRAM_COUNTS, &[&key, &grams])?.iter().map(|r| r.get(0)).collect())
    }

    fn gram_values(&self, key: &str, grams: &[&str], each: &mut dyn FnMut(i64)) -> Result<()> {
        for r in self.rows(GRAM_VALUES, &[&key, &grams])? {
            each(r.get(0));
        }
        Ok(())
    }

    fn value_texts(&self, ids: &[i64], each: &mut dyn FnMut(i64, &str)) -> Result<()> {
        for r in self.rows(VALUE_TEXTS, &[&ids])? {
            each(r.get(0), r.get(1));
        }
        Ok(())
    }

    fn holding(&self, kind: Kind, values: &[i64], each: &mut dyn FnMut(ObjectId, i64)) -> Result<()> {
        for r in self.rows(HOLDING, &[&values, &kind.as_str()])? {
            each(ObjectId(r.get(0)), r.get(1));
        }
        Ok(())
    }

    fn row_values(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, Option<i64>)) -> Result<()> {
        for r in self.rows(ROW_VALUES, &[&kind.as_str(), &key])? {
            each(ObjectId(r.get(0)), r.get(1));
        }
        Ok(())
    }

    fn numbers(&self, kind: Kind, key: &str, lo: f64, hi: f64, each: &mut dyn FnMut(ObjectId, f64)) -> Result<()> {
        for r in self.rows(NUMBERS, &[&kind.as_str(), &key, &lo, &hi])? {
            each(ObjectId(r.get(0)), r.get(1));
        }
        Ok(())
    }

    fn without_number(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, &str)) -> Result<()> {
        for r in self.rows(WITHOUT_NUMBER, &[&kind.as_str(), &key])? {
            each(ObjectId(r.get(0)), r.get(1));
        }
        Ok(())
    }

    fn every_row(&self, kind: Kind, key: &str, each: &mut dyn FnMut(ObjectId, Option<f64>, &str)) -> Result<()> {
        for r in self.rows(EVERY_ROW, &[&kind.as_str(), &key])? {
            each(ObjectId(r.get(0)), r.get(1), r.get(2));
        }
        Ok(())
    }

    fn scenes_holding(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, Vec<ObjectId>>> {
        let raw: Vec<i64> = ids.iter().map(|i| i.0).collect();
        let mut out: HashMap<ObjectId, Vec<ObjectId>> = HashMap::new();
        for r in self.rows(SCENES_HOLDING, &[&raw])? {
            out.entry(ObjectId(r.get(0))).or_default().push(ObjectId(r.get(1)));
        }
        Ok(out)
    }
}
