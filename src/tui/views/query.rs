//! The Query view (Table 1 tasks 2, 3, 10, 11): a form of metadata conditions whose QUERY statement is
//! the pending command, the ranked results with their scores, and the use of a result: INSERT of a model
//! or scene into a scene (the current one, or one picked with its parent), GET of a motion from its
//! model and its USE on a model picked.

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
    // Any stored attribute, as the language writes a condition: `mood = 'cosy'`, `frame_time < 0.02`.
    ("other condition", Some("{}")),
];

/// The field whose value is a condition as written, quotes and all.
const RAW: usize = FIELDS.len() - 1;

pub struct QueryView {
    pub kind: Kind,
    pub values: Vec<String>,
    /// Over the fields, then the results.
    pub cursor: usize,
    /// The rows the list showed at its last draw: a page, for PageUp and PageDown.
    pub page: usize,
    pub hits: Vec<Hit>,
    pub error: Option<String>,
    /// Where a result goes, when picked: else the current scene, under ROOT.
    pub target: Option<Target>,
    /// When what is used shows (INSERT) or plays (USE), in frames: else always.
    pub when: Option<(i64, i64)>,
    /// The result just put into the session: staged again only once the cursor has moved, so that a
    /// second Enter does not put it in twice.
    pub accepted: Option<animdb::db::ObjectId>,
}

/// Where a result goes: a scene, and the parent a model or scene goes under or the model a motion is
/// used on.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Target {
    pub scene: String,
    pub parent: Option<String>,
    pub model: Option<String>,
}

impl Default for QueryView {
    fn default() -> Self {
        QueryView {
            kind: Kind::Model,
            values: vec![String::new(); FIELDS.len()],
            cursor: 1,
            page: 0,
            hits: Vec::new(),
            error: None,
            target: None,
            accepted: None,
            when: None,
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
            self.values[k] = v.to_string();
        }
    }

    /// The query the form says, as text.
    pub fn text(&self) -> String {
        let conds: Vec<String> = FIELDS
            .iter()
            .zip(&self.values)
            .enumerate()
            .filter(|(_, (_, v))| !v.trim().is_empty())
            .filter_map(|(k, ((_, f), v))| {
                // A quote would end the string early: doubled, it stands for itself.
                let v = if k == RAW { v.trim().to_string() } else { v.trim().replace('\'', "''") };
                Some(f.as_ref()?.replace("{}", &v))
            })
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
        let text = self.text();
        match parse_query(&text) {
            Ok(q) => match store.query(&q) {
                Ok(h) => self.hits = h,
                Err(e) => (self.hits, self.error) = (Vec::new(), Some(e.to_string())),
            },
            Err(e) => {
                let shown = e.diagnostic(&text).render(animdb::diagnostic::Form::Line);
                (self.hits, self.error) = (Vec::new(), Some(shown))
            }
        }
        self.cursor = self.cursor.min(FIELDS.len() + self.hits.len().saturating_sub(1));
    }

    pub fn selected(&self) -> Option<&Hit> {
        self.cursor.checked_sub(FIELDS.len()).and_then(|k| self.hits.get(k))
    }

    /// The pending statements: the QUERY on a field; on a result, what using it does: INSERT of a
    /// model or scene, GET of a motion (then its USE, when a model was picked).
    pub fn pending(&self, store: &dyn Store, current: Option<&str>) -> Vec<Statement> {
        let Some(hit) = self.selected() else {
            return parse_query(&self.text()).ok().map(Statement::Query).into_iter().collect();
        };
        if self.accepted == Some(hit.object.id) {
            return Vec::new();
        }
        let o = &hit.object;
        let one = |s: &str| Path(vec![s.to_string()]);
        let scene = self.target.as_ref().map(|t| t.scene.as_str()).or(current);
        match o.kind {
            Kind::Motion => {
                let Some(from) = store
                    .outline(o.id, animdb::db::Held::First(0))
                    .ok()
                    .and_then(|s| s.parents.into_iter().find(|p| p.kind == Kind::Model))
                else {
                    return Vec::new();
                };
                let get = Statement::Get { motion: one(&o.name), from: one(&from.name), save_as: None };
                let on = self.target.as_ref().and_then(|t| Some(Path(vec![t.scene.clone(), t.model.clone()?])));
                match on {
                    Some(model) => vec![
                        get,
                        Statement::Use {
                            motion: one(&o.name),
                            to: model,
                            map: Vec::new(),
                            when: self.window(),
                            save_as: None,
                        },
                    ],
                    None => vec![get],
                }
            }
            _ => {
                let Some(scene) = scene else { return Vec::new() };
                let parent = self.target.as_ref().and_then(|t| t.parent.clone()).unwrap_or_else(|| "ROOT".into());
                vec![Statement::Insert {
                    object: one(&o.name),
                    scene: one(scene),
                    parent: Some(one(&parent)),
                    when: self.window(),
                    save_as: None,
                }]
            }
        }
    }

    fn window(&self) -> Option<animdb::ops::ast::Window> {
        use animdb::ops::ast::{Time, Window};
        self.when.map(|(a, b)| Window { start: Time::Frames(a as f64), end: Time::Frames(b as f64) })
    }

    /// Sets the window from text (`6 12`), or clears it (empty).
    pub fn set_window(&mut self, text: &str) -> Result<(), String> {
        if text.trim().is_empty() {
            self.when = None;
            return Ok(());
        }
        let n: Result<Vec<i64>, _> = text.split([' ', ',']).filter(|s| !s.is_empty()).map(str::parse).collect();
        match n.as_deref() {
            Ok([a, b]) if 0 <= *a && a < b => {
                self.when = Some((*a, *b));
                Ok(())
            }
            _ => Err(format!("a window is two frame numbers, the first smaller (6 12), not {text:?}")),
        }
    }

    pub fn command(&mut self, name: &str) {
        if let Some(c) = super::moved(self.cursor, name, FIELDS.len() + self.hits.len(), self.page.max(1)) {
            self.cursor = c;
            self.accepted = None;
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
