//! Metadata: the paper's attributes (category, name, type, size, position, orientation, color), keywords
//! and free key=value pairs, and what is derived from a scene graph on import.

use crate::scene::bounds;
use crate::scene::eval::{EvalOptions, evaluate};
use crate::scene::hanim::{self, HAnim};
use crate::scene::motion::Motion;
use crate::scene::{Builtin, NodeId, Scene};

/// Where a metadata value came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Origin {
    /// Given by a user or a catalog.
    Own,
    /// Computed from the scene graph.
    Derived,
    /// A contained object's, carried up to its container.
    Propagated,
}

impl Origin {
    /// The word `show` and `--json` use.
    pub fn as_str(self) -> &'static str {
        match self {
            Origin::Own => "own",
            Origin::Derived => "derived",
            Origin::Propagated => "propagated",
        }
    }

    pub fn code(self) -> i64 {
        match self {
            Origin::Own => 0,
            Origin::Derived => 1,
            Origin::Propagated => 2,
        }
    }
    pub fn from_code(c: i64) -> Origin {
        match c {
            0 => Origin::Own,
            1 => Origin::Derived,
            _ => Origin::Propagated,
        }
    }
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct MetaEntry {
    pub key: String,
    pub text: String,
    /// The value as a number, where it is one (sizes, counts, durations).
    pub num: Option<f64>,
    pub origin: Origin,
}

impl MetaEntry {
    pub fn text(key: &str, text: impl Into<String>, origin: Origin) -> MetaEntry {
        MetaEntry { key: key.into(), text: text.into(), num: None, origin }
    }
    pub fn num(key: &str, num: f64, origin: Origin) -> MetaEntry {
        MetaEntry { key: key.into(), text: fmt_num(num), num: Some(num), origin }
    }
    /// A `key=value` from the command line or a catalog: a number where it reads as one.
    pub fn parse_pair(pair: &str) -> Option<MetaEntry> {
        let (k, v) = pair.split_once('=')?;
        let k = k.trim().to_lowercase();
        if k.is_empty() || !k.chars().all(|c| c.is_alphanumeric() || c == '_') {
            return None;
        }
        let v = v.trim();
        Some(match v.parse::<f64>() {
            Ok(n) if n.is_finite() => MetaEntry { key: k, text: v.into(), num: Some(n), origin: Origin::Own },
            _ => MetaEntry::text(&k, v, Origin::Own),
        })
    }
}

fn fmt_num(x: f64) -> String {
    let r = (x * 1e6).round() / 1e6;
    format!("{r}")
}

/// What a listing of the library shows of each object, beside its kind, name and version: its own
/// or derived values of these (each store keeps an index of these rows).
pub const LISTED: [&str; 5] = ["category", "type", "size", "duration", "joints"];

/// [`LISTED`] as an SQL list (`'category', 'type', …`): written out in a listing's statement, as a
/// store uses its partial index of listed rows only for a condition it finds written there.
pub fn listed_in_sql() -> String {
    LISTED.map(|k| format!("'{k}'")).join(", ")
}

/// What a listing shows of an object: of each key of [`LISTED`], the text of its first own or
/// derived row in the order they were stored. Held as the one text a store keeps in the object's row
/// (see [`Shown::encode`]), so that a listing of a whole library makes one of them an object.
#[derive(Debug, Clone, PartialEq)]
pub struct Shown(String);

impl Default for Shown {
    fn default() -> Shown {
        Shown::from_fields::<&str>(&Default::default())
    }
}

impl Shown {
    /// What is shown of an object with these rows, in the order they were stored.
    pub fn of<'m>(rows: impl IntoIterator<Item = &'m MetaEntry>) -> Shown {
        let mut fields: [Option<&str>; LISTED.len()] = Default::default();
        for m in rows.into_iter().filter(|m| m.origin != Origin::Propagated) {
            if let Some(k) = LISTED.iter().position(|l| *l == m.key) {
                fields[k].get_or_insert(m.text.as_str());
            }
        }
        Shown::from_fields(&fields)
    }

    /// Each key's text after `=`, nothing for a key without one, the keys apart by U+001F. Inside a
    /// text U+001E is written U+001E `0` and U+001F as U+001E `1`, so that any text comes back as it
    /// was.
    fn from_fields<S: AsRef<str>>(fields: &[Option<S>; LISTED.len()]) -> Shown {
        let mut out = String::new();
        for (k, t) in fields.iter().enumerate() {
            if k > 0 {
                out.push(UNIT);
            }
            if let Some(t) = t {
                out.push('=');
                for c in t.as_ref().chars() {
                    match c {
                        ESCAPE => out.push_str("\u{1e}0"),
                        UNIT => out.push_str("\u{1e}1"),
                        c => out.push(c),
                    }
                }
            }
        }
        Shown(out)
    }

    /// Each key shown and its text, in [`LISTED`]'s order.
    pub fn iter(&self) -> impl Iterator<Item = (&'static str, std::borrow::Cow<'_, str>)> {
        LISTED.iter().zip(self.0.split(UNIT)).filter_map(|(k, part)| {
            let t = part.strip_prefix('=')?;
            if !t.contains(ESCAPE) {
                return Some((*k, std::borrow::Cow::Borrowed(t)));
            }
            let mut s = String::with_capacity(t.len());
            let mut chars = t.chars();
            while let Some(c) = chars.next() {
                s.push(if c == ESCAPE {
                    match chars.next() {
                        Some('1') => UNIT,
                        _ => ESCAPE,
                    }
                } else {
                    c
                });
            }
            Some((*k, std::borrow::Cow::Owned(s)))
        })
    }

    /// The one text a store keeps in the object's row, from which a listing reads it back
    /// ([`Shown::decode`]): 100,000 objects show 300,000 values, and a listing reads a row an object.
    pub fn encode(&self) -> &str {
        &self.0
    }

    /// [`Shown::encode`]'s text, taken.
    pub fn into_encoded(self) -> String {
        self.0
    }

    /// What [`Shown::encode`] gave; a text it could not have given shows nothing rather than
    /// something wrong.
    pub fn decode(text: &str) -> Shown {
        if text.bytes().filter(|b| *b == UNIT as u8).count() == LISTED.len() - 1 {
            Shown(text.to_string())
        } else {
            Shown::default()
        }
    }
}

/// What a listing shows of many objects, read from their own and derived rows in any order, each
/// row with its place in the order stored: a whole library's in one pass.
pub struct Listings {
    /// Each object's place in the listing.
    at: foldhash::HashMap<i64, u32>,
    /// Of each object listed, the order of the row shown for each key, and what is shown.
    shown: Vec<([i64; LISTED.len()], [Option<String>; LISTED.len()])>,
    /// The object the last row was of, and its place: rows come grouped by object.
    last: Option<(i64, Option<u32>)>,
}

impl Listings {
    /// For the objects `ids`, in the listing's order.
    pub fn new(ids: impl ExactSizeIterator<Item = i64>) -> Listings {
        let n = ids.len();
        let mut at = foldhash::HashMap::with_capacity_and_hasher(n, Default::default());
        at.extend(ids.enumerate().map(|(k, id)| (id, k as u32)));
        Listings { at, shown: vec![([i64::MAX; LISTED.len()], Default::default()); n], last: None }
    }

    /// Takes a row of `object`: shown where the object is listed, its key is, and no row of it
    /// stored before is.
    pub fn take(&mut self, object: i64, key: &str, text: &str, order: i64) {
        let Some(k) = LISTED.iter().position(|l| *l == key) else { return };
        let at = match self.last {
            Some((o, at)) if o == object => at,
            _ => {
                let at = self.at.get(&object).copied();
                self.last = Some((object, at));
                at
            }
        };
        let Some(at) = at else { return };
        let (orders, shown) = &mut self.shown[at as usize];
        if order < orders[k] {
            orders[k] = order;
            shown[k] = Some(text.to_string());
        }
    }

    /// What is shown of each object, in the listing's order.
    pub fn shown(self) -> impl Iterator<Item = Shown> {
        self.shown.into_iter().map(|(_, s)| Shown::from_fields(&s))
    }
}

const UNIT: char = '\u{1f}';
const ESCAPE: char = '\u{1e}';

/// The standard attributes, with what each means; stored data may add free keys.
pub const ATTRIBUTES: &[(&str, &str)] = &[
    ("name", "the object's name"),
    ("category", "what it is: human, animal, furniture, prop, locomotion, gesture, …"),
    ("type", "model: humanoid, skeleton or rigid; motion: skeletal or rigid; scene: scene"),
    ("size", "largest extent of the bounding box, in metres"),
    ("width", "bounding box extent along x, in metres"),
    ("height", "bounding box extent along y, in metres"),
    ("depth", "bounding box extent along z, in metres"),
    ("position", "bounding box centre, x y z"),
    ("orientation", "rotation of the root, x y z angle"),
    ("color", "colour of the first material, by name"),
    ("rgb", "colour of the first material, r g b"),
    ("keywords", "words describing the object"),
    ("joints", "number of joints (models), or of joints driven (motions)"),
    ("humanoid", "yes for an H-Anim humanoid"),
    ("duration", "length of a motion (of a scene: its story, as its file loops over it), in seconds"),
    ("frames", "number of key frames of a motion"),
    ("fps", "key frames per second"),
    ("loop", "yes when the motion loops"),
    ("interpolators", "number of interpolators of a motion"),
    ("nodes", "number of scene-graph nodes"),
    ("models", "number of models in a scene"),
    ("motions", "number of motions in a scene"),
    ("source", "the file the object was imported from"),
    ("frame_time", "seconds between frames of a motion-capture source"),
    ("derived_from", "an object it was made from, by name (docs/FILES.md)"),
    ("derived_version", "an object it was made from, with its version: wiping v1"),
    ("made_by", "a statement that made it"),
];

/// Starting weights of the metadata-weights tool: names and categories count most.
pub const DEFAULT_WEIGHTS: &[(&str, f64)] = &[
    ("name", 3.0),
    ("category", 2.0),
    ("keywords", 1.5),
    ("type", 1.5),
    ("color", 1.0),
    ("size", 1.0),
    ("duration", 1.0),
];

const COLORS: &[(&str, [f64; 3])] = &[
    ("black", [0.05, 0.05, 0.05]),
    ("white", [0.95, 0.95, 0.95]),
    ("gray", [0.5, 0.5, 0.5]),
    ("red", [0.8, 0.1, 0.1]),
    ("green", [0.15, 0.65, 0.2]),
    ("blue", [0.15, 0.25, 0.8]),
    ("yellow", [0.9, 0.85, 0.15]),
    ("orange", [0.95, 0.55, 0.1]),
    ("purple", [0.5, 0.2, 0.6]),
    ("pink", [0.95, 0.6, 0.7]),
    ("brown", [0.45, 0.28, 0.12]),
    ("beige", [0.85, 0.75, 0.6]),
    ("cyan", [0.1, 0.75, 0.8]),
    ("navy", [0.05, 0.1, 0.35]),
];

/// The nearest colour name to an RGB value.
pub fn color_name(rgb: [f32; 3]) -> &'static str {
    let d = |c: &[f64; 3]| (0..3).map(|i| (c[i] - rgb[i] as f64).powi(2)).sum::<f64>();
    COLORS.iter().min_by(|a, b| d(&a.1).total_cmp(&d(&b.1))).map(|c| c.0).unwrap_or("gray")
}

fn first_color(scene: &Scene, root: NodeId) -> Option<[f32; 3]> {
    let mut stack = vec![root];
    let mut seen = std::collections::HashSet::new();
    while let Some(id) = stack.pop() {
        if !seen.insert(id) {
            continue;
        }
        if scene.node(id).builtin() == Some(Builtin::Material) {
            return scene.field_value(id, "diffuseColor").and_then(|v| v.as_vec3());
        }
        let mut kids = scene.children_of(id);
        kids.reverse();
        stack.extend(kids);
    }
    None
}

fn v3(v: [f64; 3]) -> String {
    format!("{} {} {}", fmt_num(v[0]), fmt_num(v[1]), fmt_num(v[2]))
}

/// What can be read off a model's subtree (at rest, t = 0 with no motion playing).
/// A scene evaluated at rest once, for the metadata of all its models: evaluating it again for each
/// (5,614 top-level Transforms) made an import quadratic. It is placed one top-level node at a time
/// and only the boxes asked for are kept: the placements of a scene of two million Transforms held
/// at once were a gigabyte.
pub struct AtRest {
    scene: Option<bounds::Bounds>,
    models: std::collections::HashMap<NodeId, bounds::Bounds>,
}

impl AtRest {
    /// The box of the whole scene, and of each of `models` where it is first placed.
    pub fn of(scene: &Scene, models: &[NodeId]) -> AtRest {
        // Bounds at rest: with a sensor nobody runs, nothing moves.
        let ev = evaluate(scene, 0.0, &EvalOptions { solo: Some(NodeId(u32::MAX)), ..Default::default() });
        let wanted: std::collections::HashSet<NodeId> = models.iter().copied().collect();
        // The top-level nodes are placed each by itself, so runs of them are shared among the cores;
        // each run says the box of every model it places first, in order.
        let roots = scene.roots();
        let run = |part: &[NodeId]| {
            let mut found: Vec<(NodeId, Option<bounds::Bounds>)> = Vec::new();
            let mut all: Option<bounds::Bounds> = None;
            for &root in part {
                let pl = ev.placements_from(&[root]);
                for (k, p) in pl.iter().enumerate() {
                    if wanted.contains(&p.node) {
                        found.push((p.node, bounds::bounds(&ev, &pl, Some(k))));
                    }
                }
                if let Some(b) = bounds::bounds(&ev, &pl, None) {
                    all = Some(all.map_or(b, |s| s.join(&b)));
                }
            }
            (found, all)
        };
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
        let parts: Vec<_> = if cores > 1 && roots.len() >= 1024 {
            std::thread::scope(|s| {
                let handles: Vec<_> =
                    roots.chunks(roots.len().div_ceil(cores)).map(|p| s.spawn(move || run(p))).collect();
                handles.into_iter().map(|h| h.join().expect("a model's box is found without panicking")).collect()
            })
        } else {
            vec![run(&roots)]
        };
        let mut out = AtRest { scene: None, models: std::collections::HashMap::new() };
        let mut placed = std::collections::HashSet::new();
        for (found, all) in parts {
            // A model's box is where it is first placed.
            for (node, b) in found {
                if placed.insert(node)
                    && let Some(b) = b
                {
                    out.models.insert(node, b);
                }
            }
            if let Some(b) = all {
                out.scene = Some(out.scene.map_or(b, |s| s.join(&b)));
            }
        }
        out
    }

    fn bounds(&self, root: Option<NodeId>) -> Option<bounds::Bounds> {
        match root {
            None => self.scene,
            Some(r) => self.models.get(&r).copied(),
        }
    }
}

pub fn model_meta(scene: &Scene, root: NodeId, rest: &AtRest) -> Vec<MetaEntry> {
    use Origin::Derived as D;
    let mut out = Vec::new();
    let joints = hanim::joints_under(scene, root).len();
    let node = scene.node(root);
    let humanoid = node.hanim() == Some(HAnim::Humanoid);
    let kind = if humanoid {
        "humanoid"
    } else if joints > 0 {
        "skeleton"
    } else {
        "rigid"
    };
    out.push(MetaEntry::text("type", kind, D));
    out.push(MetaEntry::num("joints", joints as f64, D));
    out.push(MetaEntry::text("humanoid", if humanoid { "yes" } else { "no" }, D));
    if let Some(b) = rest.bounds(Some(root)) {
        let s = b.size();
        out.push(MetaEntry::num("size", s.max(), D));
        out.push(MetaEntry::num("width", s.x, D));
        out.push(MetaEntry::num("height", s.y, D));
        out.push(MetaEntry::num("depth", s.z, D));
        let c = b.center();
        out.push(MetaEntry::text("position", v3([c.x, c.y, c.z]), D));
    }
    let rot = scene.field_value(root, "rotation").and_then(|v| v.as_rotation()).unwrap_or([0.0, 0.0, 1.0, 0.0]);
    out.push(MetaEntry::text(
        "orientation",
        format!("{} {}", v3([rot[0] as f64, rot[1] as f64, rot[2] as f64]), fmt_num(rot[3] as f64)),
        D,
    ));
    if let Some(c) = first_color(scene, root) {
        out.push(MetaEntry::text("color", color_name(c), D));
        out.push(MetaEntry::text("rgb", v3([c[0] as f64, c[1] as f64, c[2] as f64]), D));
    }
    out.push(MetaEntry::num("nodes", subtree_len(scene, root) as f64, D));
    out
}

fn subtree_len(scene: &Scene, root: NodeId) -> usize {
    let mut seen = std::collections::HashSet::new();
    let mut stack = vec![root];
    while let Some(id) = stack.pop() {
        if seen.insert(id) {
            stack.extend(scene.children_of(id));
        }
    }
    seen.len()
}

pub fn motion_meta(scene: &Scene, m: &Motion) -> Vec<MetaEntry> {
    use Origin::Derived as D;
    let frames = m.key_fractions(scene).len();
    let targets = m.target_nodes();
    let skeletal = targets.iter().any(|t| scene.node(*t).hanim() == Some(HAnim::Joint));
    let mut out = vec![
        MetaEntry::text("type", if skeletal { "skeletal" } else { "rigid" }, D),
        MetaEntry::num("duration", m.duration, D),
        MetaEntry::num("frames", frames as f64, D),
        MetaEntry::num("interpolators", m.channels.len() as f64, D),
        MetaEntry::num("joints", targets.len() as f64, D),
        MetaEntry::text("loop", if m.looping { "yes" } else { "no" }, D),
    ];
    if m.duration > 0.0 && frames > 1 {
        out.push(MetaEntry::num("fps", (frames - 1) as f64 / m.duration, D));
    }
    out
}

pub fn scene_meta(scene: &Scene, models: usize, motions: &[Motion], rest: &AtRest) -> Vec<MetaEntry> {
    use Origin::Derived as D;
    let mut out = vec![
        MetaEntry::text("type", "scene", D),
        MetaEntry::num("nodes", scene.reachable().len() as f64, D),
        MetaEntry::num("models", models as f64, D),
        MetaEntry::num("motions", motions.len() as f64, D),
    ];
    // The story's length, as its file loops over it (a whole number of its loops' cycles): one figure,
    // the one that plays.
    let story = crate::scene::clock::story_length_of(scene, motions);
    if !motions.is_empty() && story > 0.0 {
        out.push(MetaEntry::num("duration", story, D));
    }
    if let Some(b) = rest.bounds(None) {
        let s = b.size();
        out.push(MetaEntry::num("size", s.max(), D));
        out.push(MetaEntry::num("width", s.x, D));
        out.push(MetaEntry::num("height", s.y, D));
        out.push(MetaEntry::num("depth", s.z, D));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_a_listing_shows_comes_back_from_its_text_as_it_was() {
        let texts = ["", "rigid", "a=b", "\u{1f}", "\u{1e}", "\u{1e}1\u{1f}0=", "ünïcode \\ 'quoted'", "0.5"];
        for (k, a) in texts.iter().enumerate() {
            for b in texts.iter().skip(k) {
                let mut fields: [Option<String>; LISTED.len()] = Default::default();
                fields[0] = Some(a.to_string());
                fields[2] = Some(b.to_string());
                fields[4] = (a.len() % 2 == 0).then(|| format!("{b}{a}"));
                let s = Shown::from_fields(&fields);
                let back = Shown::decode(s.encode());
                assert_eq!(back, s, "{:?}", s.encode());
                let read: Vec<(&str, String)> = back.iter().map(|(k, t)| (k, t.into_owned())).collect();
                let want: Vec<(&str, String)> =
                    LISTED.iter().zip(&fields).filter_map(|(k, t)| Some((*k, t.clone()?))).collect();
                assert_eq!(read, want);
            }
        }
        assert_eq!(Shown::decode(Shown::default().encode()), Shown::default());
        assert_eq!(Shown::default().iter().count(), 0);
        // What no store wrote shows nothing.
        assert_eq!(Shown::decode("garbage"), Shown::default());
    }
}
