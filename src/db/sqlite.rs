//! The [`Store`] on an SQLite file (rusqlite, bundled SQLite, WAL).

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};

use rusqlite::{Connection, OptionalExtension, params};

use super::meta::{ATTRIBUTES, MetaEntry, Origin};
use super::query::{self, Cond, Filter, Op, Query, Test, Value};
use super::{
    ChannelRow, ChildRef, DbError, Hit, Kind, NewObject, NodeRow, Object, ObjectId, ObjectInfo, Result, Store,
};

pub struct SqliteStore {
    conn: Connection,
    path: PathBuf,
}

const INFO_COLS: &str = "o.id, o.kind, o.name, o.version, o.latest, o.created";

fn info_row(r: &rusqlite::Row) -> rusqlite::Result<ObjectInfo> {
    let kind: String = r.get(1)?;
    Ok(ObjectInfo {
        id: ObjectId(r.get(0)?),
        kind: Kind::parse(&kind).unwrap_or(Kind::Model),
        name: r.get(2)?,
        version: r.get(3)?,
        latest: r.get::<_, i64>(4)? == 1,
        created: r.get(5)?,
    })
}

fn now() -> f64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_secs_f64()).unwrap_or(0.0)
}

impl SqliteStore {
    /// Opens a database file; with `create`, a missing file is created (empty: seeding is the caller's).
    pub fn open(path: &Path, create: bool) -> Result<SqliteStore> {
        let conn = super::schema::open(path, create)?;
        Ok(SqliteStore { conn, path: path.to_path_buf() })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The connection, for checks (`PRAGMA integrity_check`) and tools.
    pub fn connection(&self) -> &Connection {
        &self.conn
    }

    /// Inserts metadata rows in bulk, in one transaction (the benchmark's and big imports' path).
    pub fn insert_meta(&mut self, rows: &[(ObjectId, MetaEntry)]) -> Result<()> {
        let tx = self.conn.transaction()?;
        {
            let mut st =
                tx.prepare_cached("INSERT INTO meta (object, key, text, num, origin) VALUES (?1, ?2, ?3, ?4, ?5)")?;
            for (id, m) in rows {
                st.execute(params![id.0, m.key, m.text, m.num, m.origin.code()])?;
            }
        }
        tx.commit()?;
        Ok(())
    }

    fn weight_map(&self) -> Result<HashMap<String, f64>> {
        Ok(self.weights()?.into_iter().collect())
    }

    /// Stored rows that may meet `cond`, over the newest objects of `kind`: (object, text, num).
    fn candidates(&self, cond: &Cond, kind: Kind) -> Result<Vec<(ObjectId, String, Option<f64>)>> {
        const BASE: &str = "SELECT m.object, m.text, m.num FROM meta m JOIN object o ON o.id = m.object \
                            WHERE o.kind = ?1 AND o.latest = 1 AND m.key = ?2";
        let k = kind.as_str();
        let a = cond.attr.as_str();
        let collect = |sql: &str, p: &[&dyn rusqlite::ToSql]| -> Result<Vec<(ObjectId, String, Option<f64>)>> {
            let mut st = self.conn.prepare_cached(sql)?;
            let rows = st.query_map(p, |r| Ok((ObjectId(r.get(0)?), r.get(1)?, r.get(2)?)))?;
            Ok(rows.collect::<rusqlite::Result<Vec<_>>>()?)
        };
        match &cond.test {
            Test::Between(lo, hi) => collect(&format!("{BASE} AND m.num BETWEEN ?3 AND ?4"), &[&k, &a, lo, hi]),
            Test::Compare(op, Value::Number(v)) => {
                let eps = 1e-9 * v.abs().max(1.0);
                match op {
                    Op::Eq => {
                        collect(&format!("{BASE} AND m.num BETWEEN ?3 AND ?4"), &[&k, &a, &(v - eps), &(v + eps)])
                    }
                    Op::Lt => collect(&format!("{BASE} AND m.num < ?3"), &[&k, &a, v]),
                    Op::Le => collect(&format!("{BASE} AND m.num <= ?3"), &[&k, &a, v]),
                    Op::Gt => collect(&format!("{BASE} AND m.num > ?3"), &[&k, &a, v]),
                    Op::Ge => collect(&format!("{BASE} AND m.num >= ?3"), &[&k, &a, v]),
                    _ => collect(BASE, &[&k, &a]),
                }
            }
            Test::Compare(op, Value::Text(t)) => match op {
                Op::Eq => collect(&format!("{BASE} AND m.text = ?3 COLLATE NOCASE"), &[&k, &a, t]),
                Op::Like => collect(&format!("{BASE} AND m.text LIKE ?3"), &[&k, &a, t]),
                // Long enough to share a trigram with what it misspells: the index finds the candidates.
                Op::Fuzzy if t.chars().count() >= 5 => {
                    let chars: Vec<char> = t.to_lowercase().chars().collect();
                    let grams: HashSet<String> = chars.windows(3).map(|w| w.iter().collect()).collect();
                    let expr = grams
                        .iter()
                        .map(|g| format!("\"{}\"", g.replace('"', "\"\"")))
                        .collect::<Vec<_>>()
                        .join(" OR ");
                    collect(
                        "SELECT m.object, m.text, m.num FROM meta_fts f JOIN meta m ON m.rowid = f.rowid \
                         JOIN object o ON o.id = m.object \
                         WHERE meta_fts MATCH ?3 AND m.key = ?2 AND o.kind = ?1 AND o.latest = 1",
                        &[&k, &a, &expr],
                    )
                }
                _ => collect(BASE, &[&k, &a]),
            },
        }
    }

    /// Scores of every object that meets `f`: from SQL over the newest objects of `kind`, or from the
    /// rows of the objects in `within`.
    fn eval(
        &self,
        f: &Filter,
        kind: Kind,
        within: Option<&HashMap<ObjectId, Vec<MetaEntry>>>,
        w: &HashMap<String, f64>,
    ) -> Result<HashMap<ObjectId, f64>> {
        match f {
            Filter::Cond(c) => {
                let mut out: HashMap<ObjectId, f64> = HashMap::new();
                let mut add = |id: ObjectId, d: f64| {
                    if d > 0.0 {
                        let e = out.entry(id).or_insert(0.0);
                        *e = e.max(d);
                    }
                };
                match within {
                    Some(rows) => {
                        for (id, ms) in rows {
                            for m in ms.iter().filter(|m| m.key == c.attr) {
                                add(*id, query::degree(&c.test, &m.text, m.num));
                            }
                        }
                    }
                    None => {
                        for (id, text, num) in self.candidates(c, kind)? {
                            add(id, query::degree(&c.test, &text, num));
                        }
                    }
                }
                Ok(out)
            }
            Filter::And(parts) | Filter::Or(parts) => {
                let maps: Vec<HashMap<ObjectId, f64>> =
                    parts.iter().map(|p| self.eval(p, kind, within, w)).collect::<Result<_>>()?;
                let weights: Vec<f64> = parts.iter().map(|p| filter_weight(p, w)).collect();
                let total: f64 = weights.iter().sum::<f64>().max(1e-12);
                let and = matches!(f, Filter::And(_));
                let ids: HashSet<ObjectId> = if and {
                    let smallest = maps.iter().min_by_key(|m| m.len()).cloned().unwrap_or_default();
                    smallest.into_keys().filter(|id| maps.iter().all(|m| m.contains_key(id))).collect()
                } else {
                    maps.iter().flat_map(|m| m.keys().copied()).collect()
                };
                Ok(ids
                    .into_iter()
                    .map(|id| {
                        let s: f64 =
                            maps.iter().zip(&weights).map(|(m, wt)| m.get(&id).copied().unwrap_or(0.0) * wt).sum();
                        (id, s / total)
                    })
                    .collect())
            }
        }
    }

    fn infos(&self, ids: &[ObjectId]) -> Result<HashMap<ObjectId, ObjectInfo>> {
        let mut out = HashMap::new();
        let mut st = self.conn.prepare_cached(&format!("SELECT {INFO_COLS} FROM object o WHERE o.id = ?1"))?;
        for id in ids {
            if let Some(i) = st.query_row([id.0], info_row).optional()? {
                out.insert(*id, i);
            }
        }
        Ok(out)
    }

    fn meta_of(&self, id: ObjectId) -> Result<Vec<MetaEntry>> {
        let mut st =
            self.conn.prepare_cached("SELECT key, text, num, origin FROM meta WHERE object = ?1 ORDER BY rowid")?;
        let rows = st.query_map([id.0], |r| {
            Ok(MetaEntry { key: r.get(0)?, text: r.get(1)?, num: r.get(2)?, origin: Origin::from_code(r.get(3)?) })
        })?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn related(&self, sql: &str, id: ObjectId) -> Result<Vec<ObjectInfo>> {
        let mut st = self.conn.prepare_cached(sql)?;
        let rows = st.query_map([id.0], info_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }
}

/// Records what an object contains and carries the contents' metadata up to it, so a search finds it.
fn link_children(
    tx: &rusqlite::Transaction,
    id: ObjectId,
    children: &[(ChildRef, Option<String>)],
    batch_ids: &[ObjectId],
) -> Result<()> {
    let mut link = tx.prepare_cached("INSERT OR IGNORE INTO contains (parent, child, node) VALUES (?1, ?2, ?3)")?;
    let mut up = tx.prepare_cached(
        "INSERT INTO meta (object, key, text, num, origin, via) SELECT ?1, key, text, num, 2, ?2 FROM meta WHERE object = ?2",
    )?;
    for (child, node) in children {
        let cid = match child {
            ChildRef::Stored(c) => *c,
            ChildRef::Batch(k) if *k < batch_ids.len() => batch_ids[*k],
            ChildRef::Batch(k) => return Err(DbError::Invalid(format!("batch child {k} comes after its container"))),
        };
        if cid != id && link.execute(params![id.0, cid.0, node])? > 0 {
            up.execute(params![id.0, cid.0])?;
        }
    }
    Ok(())
}

fn filter_weight(f: &Filter, w: &HashMap<String, f64>) -> f64 {
    match f {
        Filter::Cond(c) => w.get(&c.attr).copied().unwrap_or(1.0),
        Filter::And(v) | Filter::Or(v) => v.iter().map(|x| filter_weight(x, w)).sum(),
    }
}

/// The `n` best of `scores`, best first (ties by id, so the order is stable).
fn top(scores: HashMap<ObjectId, f64>, n: usize) -> Vec<(ObjectId, f64)> {
    let mut v: Vec<(ObjectId, f64)> = scores.into_iter().collect();
    let cmp = |a: &(ObjectId, f64), b: &(ObjectId, f64)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0));
    if v.len() > n && n > 0 {
        v.select_nth_unstable_by(n - 1, cmp);
        v.truncate(n);
    }
    v.sort_by(cmp);
    v
}

impl Store for SqliteStore {
    fn put_batch(&mut self, batch: Vec<NewObject>) -> Result<Vec<ObjectId>> {
        let tx = self.conn.transaction()?;
        let mut ids: Vec<ObjectId> = Vec::with_capacity(batch.len());
        for obj in &batch {
            // The same model in another scene is the same object: an identical newest version is reused.
            let same: Option<i64> = tx
                .query_row(
                    "SELECT id FROM object WHERE kind = ?1 AND name = ?2 AND latest = 1 AND vrml = ?3",
                    params![obj.kind.as_str(), obj.name, obj.vrml],
                    |r| r.get(0),
                )
                .optional()?;
            if let Some(existing) = same {
                let id = ObjectId(existing);
                link_children(&tx, id, &obj.children, &ids)?;
                ids.push(id);
                continue;
            }
            let version: i64 = tx.query_row(
                "SELECT COALESCE(MAX(version), 0) + 1 FROM object WHERE kind = ?1 AND name = ?2",
                params![obj.kind.as_str(), obj.name],
                |r| r.get(0),
            )?;
            tx.execute(
                "UPDATE object SET latest = 0 WHERE kind = ?1 AND name = ?2 AND latest = 1",
                params![obj.kind.as_str(), obj.name],
            )?;
            tx.execute(
                "INSERT INTO object (kind, name, version, latest, vrml, created) VALUES (?1, ?2, ?3, 1, ?4, ?5)",
                params![obj.kind.as_str(), obj.name, version, obj.vrml, now()],
            )?;
            let id = ObjectId(tx.last_insert_rowid());
            {
                let mut st = tx.prepare_cached(
                    "INSERT INTO node (object, idx, parent, type, def, name) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                )?;
                for n in &obj.nodes {
                    st.execute(params![id.0, n.index, n.parent, n.node_type, n.def, n.name])?;
                }
                let mut st = tx.prepare_cached(
                    "INSERT INTO channel (object, interpolator, kind, target, field, keys) VALUES (?1, ?2, ?3, ?4, ?5, ?6)",
                )?;
                for c in &obj.channels {
                    st.execute(params![id.0, c.interpolator, c.kind, c.target, c.field, c.keys])?;
                }
                let mut st =
                    tx.prepare_cached("INSERT INTO meta (object, key, text, num, origin) VALUES (?1, ?2, ?3, ?4, ?5)")?;
                st.execute(params![id.0, "name", obj.name, Option::<f64>::None, Origin::Own.code()])?;
                for m in obj.meta.iter().filter(|m| m.key != "name") {
                    st.execute(params![id.0, m.key, m.text, m.num, m.origin.code()])?;
                }
            }
            link_children(&tx, id, &obj.children, &ids)?;
            ids.push(id);
        }
        tx.commit()?;
        Ok(ids)
    }

    fn find(&self, kind: Option<Kind>, name: &str) -> Result<Option<ObjectInfo>> {
        let kinds: Vec<Kind> = kind.map(|k| vec![k]).unwrap_or(Kind::ALL.to_vec());
        let mut st = self.conn.prepare_cached(&format!(
            "SELECT {INFO_COLS} FROM object o WHERE o.kind = ?1 AND o.latest = 1 AND o.name = ?2"
        ))?;
        for k in &kinds {
            if let Some(i) = st.query_row(params![k.as_str(), name], info_row).optional()? {
                return Ok(Some(i));
            }
        }
        let mut st = self.conn.prepare_cached(&format!(
            "SELECT {INFO_COLS} FROM object o WHERE o.kind = ?1 AND o.latest = 1 AND o.name = ?2 COLLATE NOCASE"
        ))?;
        for k in &kinds {
            if let Some(i) = st.query_row(params![k.as_str(), name], info_row).optional()? {
                return Ok(Some(i));
            }
        }
        Ok(None)
    }

    fn load(&self, id: ObjectId) -> Result<Object> {
        let (info, vrml) = self
            .conn
            .query_row(&format!("SELECT {INFO_COLS}, o.vrml FROM object o WHERE o.id = ?1"), [id.0], |r| {
                Ok((info_row(r)?, r.get::<_, String>(6)?))
            })
            .optional()?
            .ok_or_else(|| DbError::Invalid(format!("no object with id {}", id.0)))?;
        let mut st =
            self.conn.prepare_cached("SELECT idx, parent, type, def, name FROM node WHERE object = ?1 ORDER BY idx")?;
        let nodes = st
            .query_map([id.0], |r| {
                Ok(NodeRow {
                    index: r.get(0)?,
                    parent: r.get(1)?,
                    node_type: r.get(2)?,
                    def: r.get(3)?,
                    name: r.get(4)?,
                })
            })?
            .collect::<rusqlite::Result<_>>()?;
        let mut st = self.conn.prepare_cached(
            "SELECT interpolator, kind, target, field, keys FROM channel WHERE object = ?1 ORDER BY rowid",
        )?;
        let channels = st
            .query_map([id.0], |r| {
                Ok(ChannelRow {
                    interpolator: r.get(0)?,
                    kind: r.get(1)?,
                    target: r.get(2)?,
                    field: r.get(3)?,
                    keys: r.get(4)?,
                })
            })?
            .collect::<rusqlite::Result<_>>()?;
        Ok(Object {
            info,
            vrml,
            nodes,
            channels,
            meta: self.meta_of(id)?,
            children: self.related(
                &format!("SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.child WHERE c.parent = ?1 ORDER BY o.kind, o.name"),
                id,
            )?,
            parents: self.related(
                &format!("SELECT {INFO_COLS} FROM contains c JOIN object o ON o.id = c.parent WHERE c.child = ?1 ORDER BY o.kind, o.name"),
                id,
            )?,
        })
    }

    fn list(&self, kind: Option<Kind>) -> Result<Vec<ObjectInfo>> {
        let mut st = self.conn.prepare_cached(&format!(
            "SELECT {INFO_COLS} FROM object o WHERE o.latest = 1 AND (?1 IS NULL OR o.kind = ?1) \
             ORDER BY CASE o.kind WHEN 'scene' THEN 0 WHEN 'model' THEN 1 ELSE 2 END, o.name"
        ))?;
        let rows = st.query_map([kind.map(|k| k.as_str())], info_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn history(&self, kind: Kind, name: &str) -> Result<Vec<ObjectInfo>> {
        let mut st = self.conn.prepare_cached(&format!(
            "SELECT {INFO_COLS} FROM object o WHERE o.kind = ?1 AND o.name = ?2 ORDER BY o.version"
        ))?;
        let rows = st.query_map(params![kind.as_str(), name], info_row)?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn remove(&mut self, kind: Option<Kind>, name: &str) -> Result<usize> {
        let tx = self.conn.transaction()?;
        let n = tx.execute(
            "DELETE FROM object WHERE name = ?1 AND (?2 IS NULL OR kind = ?2)",
            params![name, kind.map(|k| k.as_str())],
        )?;
        tx.commit()?;
        Ok(n)
    }

    fn query(&self, q: &Query) -> Result<Vec<Hit>> {
        let known = self.attributes()?;
        query::check_attributes(q, &known)?;
        let limit = q.limit.unwrap_or(usize::MAX);
        let Some(filter) = &q.filter else {
            let mut hits: Vec<Hit> =
                self.list(Some(q.kind))?.into_iter().map(|o| Hit { object: o, score: 1.0, scene: None }).collect();
            hits.truncate(limit);
            return Ok(hits);
        };
        let w = self.weight_map()?;
        let mut hits: Vec<Hit> = Vec::new();
        let mut seen: HashSet<ObjectId> = HashSet::new();
        if q.kind != Kind::Scene {
            // The paper's order: search the scenes (which carry their contents' metadata) and name the
            // matching objects inside them; then the objects found on their own.
            let scenes = top(self.eval(filter, Kind::Scene, None, &w)?, usize::MAX);
            let mut inner: Vec<(f64, f64, ObjectId, String)> = Vec::new();
            let mut st = self.conn.prepare_cached(
                "SELECT c.child FROM contains c JOIN object o ON o.id = c.child WHERE c.parent = ?1 AND o.kind = ?2",
            )?;
            let names = self.infos(&scenes.iter().map(|s| s.0).collect::<Vec<_>>())?;
            for (scene, scene_score) in &scenes {
                let kids: Vec<i64> =
                    st.query_map(params![scene.0, q.kind.as_str()], |r| r.get(0))?.collect::<rusqlite::Result<_>>()?;
                let rows: HashMap<ObjectId, Vec<MetaEntry>> =
                    kids.into_iter().map(|k| Ok((ObjectId(k), self.meta_of(ObjectId(k))?))).collect::<Result<_>>()?;
                for (id, s) in self.eval(filter, q.kind, Some(&rows), &w)? {
                    let scene_name = names.get(scene).map(|i| i.name.clone()).unwrap_or_default();
                    inner.push((s, *scene_score, id, scene_name));
                }
            }
            inner.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.total_cmp(&a.1)).then(a.2.cmp(&b.2)));
            let infos = self.infos(&inner.iter().map(|x| x.2).collect::<Vec<_>>())?;
            for (s, _, id, scene) in inner {
                if hits.len() >= limit {
                    break;
                }
                if seen.insert(id)
                    && let Some(info) = infos.get(&id)
                {
                    hits.push(Hit { object: info.clone(), score: s, scene: Some(scene) });
                }
            }
        }
        if hits.len() < limit {
            let rest = top(
                self.eval(filter, q.kind, None, &w)?.into_iter().filter(|(id, _)| !seen.contains(id)).collect(),
                limit - hits.len(),
            );
            let infos = self.infos(&rest.iter().map(|x| x.0).collect::<Vec<_>>())?;
            for (id, s) in rest {
                if let Some(info) = infos.get(&id) {
                    hits.push(Hit { object: info.clone(), score: s, scene: None });
                }
            }
        }
        Ok(hits)
    }

    fn weights(&self) -> Result<Vec<(String, f64)>> {
        let mut st = self.conn.prepare_cached("SELECT attribute, weight FROM weight ORDER BY attribute")?;
        let rows = st.query_map([], |r| Ok((r.get(0)?, r.get(1)?)))?;
        Ok(rows.collect::<rusqlite::Result<_>>()?)
    }

    fn set_weight(&mut self, attribute: &str, weight: f64) -> Result<()> {
        if !(weight.is_finite() && weight >= 0.0) {
            return Err(DbError::Invalid(format!("a weight is a number from 0 up, not {weight}")));
        }
        let known = self.attributes()?;
        if !known.iter().any(|k| k == attribute) {
            return Err(query::QueryError::UnknownAttribute {
                name: attribute.into(),
                suggestion: crate::vrml::error::suggest(attribute, known.iter().map(String::as_str)),
                known,
            }
            .into());
        }
        self.conn.execute(
            "INSERT INTO weight (attribute, weight) VALUES (?1, ?2) ON CONFLICT (attribute) DO UPDATE SET weight = ?2",
            params![attribute, weight],
        )?;
        Ok(())
    }

    fn attributes(&self) -> Result<Vec<String>> {
        let mut out: Vec<String> = ATTRIBUTES.iter().map(|(a, _)| a.to_string()).collect();
        let mut st = self.conn.prepare_cached("SELECT key FROM meta_key ORDER BY key")?;
        for k in st.query_map([], |r| r.get::<_, String>(0))? {
            let k = k?;
            if !out.contains(&k) {
                out.push(k);
            }
        }
        Ok(out)
    }
}
