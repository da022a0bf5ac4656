//! The VRML97 writer: canonical, readable text that reads back to an equal [`Scene`].
//!
//! Canonical means: a `#VRML V2.0 utf8` header, two-space indentation, one field per line, fields in the
//! order the scene holds them, numbers in their shortest exact form, no comments.

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use crate::scene::{FieldValue, GenericItem, InterfaceDecl, NodeId, Proto, ProtoBody, Route, Scene, Statement};

const WRAP: usize = 96;

/// The whole scene as VRML97 text.
pub fn write(scene: &Scene) -> String {
    let mut w = Writer::new(scene);
    w.out.push_str("#VRML V2.0 utf8\n\n");
    w.statements(&scene.statements, 0);
    w.out
}

/// One node (and what it contains) as VRML97 text, as it would appear inside a file.
pub fn write_node(scene: &Scene, id: NodeId) -> String {
    let mut w = Writer::new(scene);
    w.node(id, 0);
    w.out.push('\n');
    w.out
}

struct Writer<'s> {
    scene: &'s Scene,
    out: String,
    written: HashSet<NodeId>,
    /// Names given to nodes that a ROUTE refers to but that have no DEF (built by edits, not read).
    synthetic: HashMap<NodeId, String>,
}

impl<'s> Writer<'s> {
    fn new(scene: &'s Scene) -> Self {
        let mut synthetic = HashMap::new();
        for r in scene.routes() {
            for id in [r.from, r.to] {
                if scene.node(id).def.is_none() {
                    synthetic.entry(id).or_insert_with(|| format!("_animdb_{}", id.0));
                }
            }
        }
        Writer { scene, out: String::new(), written: HashSet::new(), synthetic }
    }

    fn name_of(&self, id: NodeId) -> Option<String> {
        self.scene.node(id).def.map(str::to_string).or_else(|| self.synthetic.get(&id).cloned())
    }

    fn indent(&mut self, level: usize) {
        for _ in 0..level {
            self.out.push_str("  ");
        }
    }

    fn statements(&mut self, stmts: &[Statement], level: usize) {
        let mut prev_kind = None;
        // A ROUTE can only name nodes written before it. Scenes read from files are in that order
        // already; scenes built in code may not be, so such ROUTEs wait for the end.
        let mut waiting: Vec<&Statement> = Vec::new();
        for s in stmts {
            if let Statement::Route(r) = s
                && !(self.written.contains(&r.from) && self.written.contains(&r.to))
            {
                waiting.push(s);
                continue;
            }
            let kind = std::mem::discriminant(s);
            // A blank line between runs of different statement kinds (nodes, routes) keeps files readable.
            if level == 0 && prev_kind.is_some_and(|k| k != kind || !matches!(s, Statement::Route(_))) {
                self.out.push('\n');
            }
            prev_kind = Some(kind);
            self.statement(s, level);
        }
        for (k, s) in waiting.into_iter().enumerate() {
            if level == 0 && k == 0 {
                self.out.push('\n');
            }
            self.statement(s, level);
        }
    }

    fn statement(&mut self, s: &Statement, level: usize) {
        self.indent(level);
        match s {
            Statement::Node(id) => self.node(*id, level),
            Statement::Route(r) => self.route(r),
            Statement::Proto(p) => self.proto(self.scene.proto(*p), level),
        }
        self.out.push('\n');
    }

    fn route(&mut self, r: &Route) {
        let from = self.name_of(r.from).unwrap_or_default();
        let to = self.name_of(r.to).unwrap_or_default();
        let _ = write!(self.out, "ROUTE {from}.{} TO {to}.{}", r.from_field, r.to_field);
    }

    fn proto(&mut self, p: &Proto, level: usize) {
        let kw = match p.body {
            ProtoBody::Inline(_) => "PROTO",
            ProtoBody::Extern(_) => "EXTERNPROTO",
        };
        let _ = write!(self.out, "{kw} {} [", p.name);
        if p.interface.is_empty() {
            self.out.push(']');
        } else {
            self.out.push('\n');
            for d in &p.interface {
                self.indent(level + 1);
                self.decl(d, level + 1);
                self.out.push('\n');
            }
            self.indent(level);
            self.out.push(']');
        }
        match &p.body {
            ProtoBody::Inline(stmts) => {
                self.out.push('\n');
                self.indent(level);
                self.out.push_str("{\n");
                self.statements(stmts, level + 1);
                self.indent(level);
                self.out.push('}');
            }
            ProtoBody::Extern(urls) => {
                self.out.push(' ');
                self.strings(urls, level);
            }
        }
    }

    fn decl(&mut self, d: &InterfaceDecl, level: usize) {
        let _ = write!(self.out, "{} {} {}", d.access.keyword(), d.field_type.name(), d.name);
        if let Some(v) = &d.value {
            self.out.push(' ');
            self.value(v, level);
        }
    }

    fn node(&mut self, id: NodeId, level: usize) {
        if self.written.contains(&id)
            && let Some(name) = self.name_of(id)
        {
            let _ = write!(self.out, "USE {name}");
            return;
        }
        self.written.insert(id);
        let node = self.scene.node(id);
        if let Some(name) = self.name_of(id) {
            let _ = write!(self.out, "DEF {name} ");
        }
        let _ = write!(self.out, "{} {{", node.type_name());
        if node.fields.is_empty() && node.decls().is_empty() && node.inner().is_empty() {
            self.out.push_str(" }");
            return;
        }
        self.out.push('\n');
        for d in node.decls() {
            self.indent(level + 1);
            self.decl(d, level + 1);
            self.out.push('\n');
        }
        for f in node.fields.iter() {
            self.indent(level + 1);
            // An unnamed field is a bare child of an Open Inventor node.
            if !f.name.is_empty() {
                self.out.push_str(&f.name);
                self.out.push(' ');
            }
            self.value(&f.value, level + 1);
            self.out.push('\n');
        }
        for s in node.inner() {
            self.statement(s, level + 1);
        }
        self.indent(level);
        self.out.push('}');
    }

    fn value(&mut self, v: &FieldValue, level: usize) {
        match v {
            FieldValue::Bool(b) => self.out.push_str(if *b { "TRUE" } else { "FALSE" }),
            FieldValue::Float(x) => push_f32(&mut self.out, *x),
            FieldValue::Time(x) => push_f64(&mut self.out, *x),
            FieldValue::Int32(x) => {
                let _ = write!(self.out, "{x}");
            }
            FieldValue::String(s) => push_string(&mut self.out, s),
            FieldValue::Vec2f(a) => push_tuple(&mut self.out, a),
            FieldValue::Vec3f(a) | FieldValue::Color(a) => push_tuple(&mut self.out, a),
            FieldValue::Rotation(a) => push_tuple(&mut self.out, a),
            FieldValue::Image(img) => {
                let _ = write!(self.out, "{} {} {}", img.width, img.height, img.components);
                let digits = (img.components.max(1) * 2) as usize;
                let items: Vec<String> = img.pixels.iter().map(|p| format!("0x{p:0digits$X}")).collect();
                if !items.is_empty() {
                    self.out.push(' ');
                    self.wrapped(&items, level, " ", false);
                }
            }
            FieldValue::Node(None) => self.out.push_str("NULL"),
            FieldValue::Node(Some(id)) => self.node(*id, level),
            FieldValue::MNode(ids) => {
                if ids.is_empty() {
                    self.out.push_str("[]");
                    return;
                }
                self.out.push_str("[\n");
                for id in ids {
                    self.indent(level + 1);
                    self.node(*id, level + 1);
                    self.out.push('\n');
                }
                self.indent(level);
                self.out.push(']');
            }
            FieldValue::MFloat(v) => self.list(v.iter().map(|x| fmt_f32(*x)), level),
            FieldValue::MTime(v) => self.list(v.iter().map(|x| fmt_f64(*x)), level),
            FieldValue::MInt32(v) => self.list(v.iter().map(|x| x.to_string()), level),
            FieldValue::MVec2f(v) => self.list(v.iter().map(tuple), level),
            FieldValue::MVec3f(v) | FieldValue::MColor(v) => self.list(v.iter().map(tuple), level),
            FieldValue::MRotation(v) => self.list(v.iter().map(tuple), level),
            FieldValue::MString(v) => self.strings(v, level),
            FieldValue::Is(name) => {
                let _ = write!(self.out, "IS {name}");
            }
            FieldValue::Generic { items, bracketed } => {
                if *bracketed {
                    self.out.push_str("[ ");
                }
                for (k, item) in items.iter().enumerate() {
                    if k > 0 {
                        self.out.push(' ');
                    }
                    match item {
                        GenericItem::Number(x) => push_f64(&mut self.out, *x),
                        GenericItem::String(s) => push_string(&mut self.out, s),
                        GenericItem::Bool(b) => self.out.push_str(if *b { "TRUE" } else { "FALSE" }),
                        GenericItem::Word(w) => self.out.push_str(w),
                        GenericItem::Null => self.out.push_str("NULL"),
                        GenericItem::Node(id) => self.node(*id, level),
                    }
                }
                if *bracketed {
                    self.out.push_str(" ]");
                }
            }
        }
    }

    fn strings(&mut self, v: &[String], level: usize) {
        let items: Vec<String> = v
            .iter()
            .map(|s| {
                let mut o = String::new();
                push_string(&mut o, s);
                o
            })
            .collect();
        self.list(items.into_iter(), level);
    }

    /// `[ a, b, c ]` on one line when short, else wrapped lines indented one level deeper.
    fn list(&mut self, items: impl Iterator<Item = String>, level: usize) {
        let items: Vec<String> = items.collect();
        if items.is_empty() {
            self.out.push_str("[]");
            return;
        }
        let total: usize = items.iter().map(|s| s.len() + 2).sum();
        if total + level * 2 < WRAP - 20 && !items.iter().any(|s| s.contains('\n')) {
            self.out.push_str("[ ");
            self.out.push_str(&items.join(", "));
            self.out.push_str(" ]");
            return;
        }
        self.out.push_str("[\n");
        self.indent(level + 1);
        self.wrapped(&items, level + 1, ", ", true);
        self.out.push('\n');
        self.indent(level);
        self.out.push(']');
    }

    fn wrapped(&mut self, items: &[String], level: usize, sep: &str, _bracketed: bool) {
        let mut col = level * 2;
        for (k, s) in items.iter().enumerate() {
            if k > 0 {
                if col + sep.len() + s.len() > WRAP {
                    self.out.push_str(sep.trim_end());
                    self.out.push('\n');
                    self.indent(level);
                    col = level * 2;
                } else {
                    self.out.push_str(sep);
                    col += sep.len();
                }
            }
            self.out.push_str(s);
            col += s.len();
        }
    }
}

fn push_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        if c == '"' || c == '\\' {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('"');
}

fn tuple<const N: usize>(a: &[f32; N]) -> String {
    let mut s = String::new();
    push_tuple(&mut s, a);
    s
}

fn push_tuple<const N: usize>(out: &mut String, a: &[f32; N]) {
    for (k, x) in a.iter().enumerate() {
        if k > 0 {
            out.push(' ');
        }
        push_f32(out, *x);
    }
}

/// The shortest text that reads back as exactly `x`; exponent form only for very large or small values.
pub fn fmt_f32(x: f32) -> String {
    let mut s = String::new();
    push_f32(&mut s, x);
    s
}

pub fn fmt_f64(x: f64) -> String {
    let mut s = String::new();
    push_f64(&mut s, x);
    s
}

fn push_f32(out: &mut String, x: f32) {
    push_float(out, x as f64, x.is_infinite(), "1e39", |o| write!(o, "{x}"), |o| write!(o, "{x:e}"));
}

fn push_f64(out: &mut String, x: f64) {
    push_float(out, x, x.is_infinite(), "1e309", |o| write!(o, "{x}"), |o| write!(o, "{x:e}"));
}

/// Plain notation for ordinary magnitudes, exponent notation beyond; infinities as a literal that
/// overflows back to infinity in the same precision. Both notations print the shortest exact digits.
fn push_float(
    out: &mut String,
    x: f64,
    infinite: bool,
    overflow: &str,
    plain: impl FnOnce(&mut String) -> std::fmt::Result,
    exp: impl FnOnce(&mut String) -> std::fmt::Result,
) {
    if infinite {
        if x < 0.0 {
            out.push('-');
        }
        out.push_str(overflow);
    } else if x == 0.0 || (x.abs() >= 1e-4 && x.abs() < 1e15) {
        let _ = plain(out);
    } else {
        let _ = exp(out);
    }
}
