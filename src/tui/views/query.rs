//! The Query view (Table 1 tasks 2, 3, 10, 11): a form of metadata conditions whose QUERY statement is
//! the pending command, the ranked results with their scores, and the use of a result: INSERT of a model
//! or scene into the current scene, GET of a motion from its model.

use animdb::db::query::parse_query;
use animdb::db::{Hit, Kind, Store};
use animdb::ops::ast::{Path, Statement};

/// The form's fields: a label, and how a value becomes a condition (None: the kind).
const FIELDS: &[(&str, Option<&str>)] = &[
    ("kind", None),
    ("category", Some("category = '{}'")),
    ("name ~", Some("name ~ '{}'")),
    ("keywords ~", Some("keywords ~ '{}'")),
    ("size at least", Some("size >= {}")),
    ("size at most", Some("size <= {}")),
    ("duration at least", Some("duration >= {}")),
    ("duration at most", Some("duration <= {}")),
];

pub struct QueryView {
    pub kind: Kind,
    pub values: Vec<String>,
    /// Over the fields, then the results.
    pub cursor: usize,
    pub hits: Vec<Hit>,
    pub error: Option<String>,
}

impl Default for QueryView {
    fn default() -> Self {
        QueryView {
            kind: Kind::Model,
            values: vec![String::new(); FIELDS.len()],
            cursor: 1,
            hits: Vec::new(),
            error: None,
        }
    }
}

impl QueryView {
    pub fn fields() -> usize {
        FIELDS.len()
    }

    pub fn on_field(&self) -> bool {
        self.cursor < FIELDS.len()
    }

    /// The label and value of field `k`.
    pub fn field(&self, k: usize) -> (&'static str, String) {
        let v = if k == 0 { self.kind.as_str().to_string() } else { self.values[k].clone() };
        (FIELDS[k].0, v)
    }

    pub fn set_field(&mut self, k: usize, v: &str) {
        if k == 0 {
            if let Some(kind) = Kind::parse(v) {
                self.kind = kind;
            }
        } else {
            // A quote would end the string early: doubled, it stands for itself.
            self.values[k] = v.replace('\'', "''");
        }
    }

    /// The query the form says, as text.
    pub fn text(&self) -> String {
        let conds: Vec<String> = FIELDS
            .iter()
            .zip(&self.values)
            .filter_map(|((_, f), v)| Some(f.as_ref()?.replace("{}", v.trim())).filter(|_| !v.trim().is_empty()))
            .collect();
        let kind = self.kind.as_str().to_uppercase();
        if conds.is_empty() {
            format!("QUERY {kind} LIMIT 50")
        } else {
            format!("QUERY {kind} WHERE {} LIMIT 50", conds.join(" AND "))
        }
    }

    /// Runs the query the form says.
    pub fn refresh(&mut self, store: &dyn Store) {
        self.error = None;
        match parse_query(&self.text()) {
            Ok(q) => match store.query(&q) {
                Ok(h) => self.hits = h,
                Err(e) => (self.hits, self.error) = (Vec::new(), Some(e.to_string())),
            },
            Err(e) => (self.hits, self.error) = (Vec::new(), Some(e.to_string())),
        }
        self.cursor = self.cursor.min(FIELDS.len() + self.hits.len().saturating_sub(1));
    }

    pub fn selected(&self) -> Option<&Hit> {
        self.cursor.checked_sub(FIELDS.len()).and_then(|k| self.hits.get(k))
    }

    /// The pending statement: the QUERY on a field; on a result, what using it does.
    pub fn pending(&self, store: &dyn Store, current: Option<&str>) -> Option<Statement> {
        let Some(hit) = self.selected() else {
            return parse_query(&self.text()).ok().map(Statement::Query);
        };
        let o = &hit.object;
        let one = |s: &str| Path(vec![s.to_string()]);
        match o.kind {
            Kind::Motion => {
                let from = store.source(o.id).ok()?.parents.into_iter().find(|p| p.kind == Kind::Model)?;
                Some(Statement::Get { motion: one(&o.name), from: one(&from.name), save_as: None })
            }
            _ => Some(Statement::Insert {
                object: one(&o.name),
                scene: one(current?),
                parent: Some(one("ROOT")),
                when: None,
                save_as: None,
            }),
        }
    }

    pub fn command(&mut self, name: &str) {
        if let Some(c) = super::moved(self.cursor, name, FIELDS.len() + self.hits.len(), 10) {
            self.cursor = c;
            return;
        }
        match name {
            "kind" => {
                self.kind = match self.kind {
                    Kind::Model => Kind::Motion,
                    Kind::Motion => Kind::Scene,
                    Kind::Scene => Kind::Model,
                }
            }
            "clear_field" if self.cursor > 0 && self.on_field() => self.values[self.cursor].clear(),
            _ => {}
        }
    }
}
