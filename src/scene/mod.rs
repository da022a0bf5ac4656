//! The scene graph: VRML97 nodes in an arena, PROTO declarations, ROUTEs, and the views over them that
//! animation needs (H-Anim skeletons, motions, time evaluation).
//!
//! A [`Scene`] keeps everything a file said, in the order it said it, so that writing it back and reading
//! the result gives an equal scene. DEF/USE sharing is real sharing: a `USE` refers to the same [`NodeId`].

pub mod attach;
pub mod bounds;
pub mod build;
pub mod carry;
pub mod clock;
pub mod edit;
pub mod eval;
pub mod extract;
pub mod grids;
pub mod hanim;
pub mod math;
pub mod mesh;
pub mod motion;
pub mod name;
pub mod node_list;
pub mod nodes;
pub mod schema;
pub mod summary;
pub mod surface;
pub mod touch;
pub mod value;

use std::borrow::Cow;
use std::collections::HashMap;

pub use name::FieldName;
pub use node_list::NodeList;
pub use nodes::{NodeMut, NodeRef, Nodes};
pub use schema::Builtin;
pub use value::{FieldType, FieldValue, GenericItem, Image};

/// Index of a node in [`Scene::nodes`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
pub struct NodeId(pub u32);

/// Index of a PROTO or EXTERNPROTO in [`Scene::protos`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ProtoId(pub u32);

/// How an interface member may be used (VRML97 clause 4.7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    Field,
    ExposedField,
    EventIn,
    EventOut,
}

impl Access {
    pub fn keyword(self) -> &'static str {
        match self {
            Access::Field => "field",
            Access::ExposedField => "exposedField",
            Access::EventIn => "eventIn",
            Access::EventOut => "eventOut",
        }
    }

    pub fn from_keyword(s: &[u8]) -> Option<Access> {
        Some(match s {
            b"field" => Access::Field,
            b"exposedField" => Access::ExposedField,
            b"eventIn" => Access::EventIn,
            b"eventOut" => Access::EventOut,
            _ => return None,
        })
    }
}

/// One member of a PROTO, EXTERNPROTO or Script interface, or of a built-in node type.
#[derive(Debug, Clone, PartialEq)]
pub struct InterfaceDecl {
    pub access: Access,
    pub field_type: FieldType,
    pub name: String,
    /// The initial value of a `field` or `exposedField` (`None` for events and in EXTERNPROTOs).
    pub value: Option<FieldValue>,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ProtoBody {
    /// `PROTO name [ … ] { statements }`.
    Inline(Vec<Statement>),
    /// `EXTERNPROTO name [ … ] "url" …`: the implementation lives elsewhere.
    Extern(Vec<String>),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Proto {
    pub name: String,
    pub interface: Vec<InterfaceDecl>,
    pub body: ProtoBody,
}

impl Proto {
    pub fn decl(&self, name: &str) -> Option<&InterfaceDecl> {
        self.interface.iter().find(|d| d.name == name)
    }

    /// The statements of a PROTO body, empty for an EXTERNPROTO.
    pub fn statements(&self) -> &[Statement] {
        match &self.body {
            ProtoBody::Inline(s) => s,
            ProtoBody::Extern(_) => &[],
        }
    }
}

/// `ROUTE from.fromField TO to.toField`, with the node names resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct Route {
    pub from: NodeId,
    pub from_field: String,
    pub to: NodeId,
    pub to_field: String,
}

/// A statement of a file, a PROTO body or a node body, in the order written.
#[derive(Debug, Clone, PartialEq)]
pub enum Statement {
    /// A node (a `USE` at statement level names an existing node again).
    Node(NodeId),
    /// Boxed: a file of two million Transforms is two million statements, and a ROUTE inline made
    /// each of them 56 bytes instead of 16.
    Route(Box<Route>),
    Proto(ProtoId),
}

/// What a node's type name resolved to when it was read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeKind {
    Builtin(Builtin),
    Proto(ProtoId),
    /// Not a VRML97 type and not declared by a PROTO (an Inventor node, say): kept as written.
    Unknown,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: FieldName,
    pub value: FieldValue,
}

impl Field {
    pub fn new(name: &str, value: FieldValue) -> Field {
        Field { name: FieldName::new(name), value }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// What the type name resolved to; the name itself is [`Node::type_name`].
    pub kind: NodeKind,
    pub def: Option<Box<str>>,
    /// The fields written in the file, in file order; a field not written has its default. A list
    /// of its exact length (16 bytes, where a growable one is 24 and keeps room to grow): change it
    /// through [`Node::push_field`] and [`Node::retain_fields`], or set it whole.
    pub fields: Box<[Field]>,
    /// A Script's interface, the statements inside a body and the type name of a node that is not
    /// built in, boxed together: nearly every node has none of them, and then they cost 8 bytes
    /// where they cost 72. Set through [`Node::set_body`] and [`Node::set_kind`], which keep `None`
    /// for nothing (so that equal nodes compare equal).
    body: Option<Box<NodeBody>>,
}

#[derive(Debug, Clone, PartialEq, Default)]
struct NodeBody {
    /// The type name as written, of a node whose kind does not name it (a PROTO instance, an
    /// unknown type).
    type_name: Option<Box<str>>,
    /// A Script's own interface (`eventIn SFTime touched`, `field SFNode x USE y`).
    pub decls: Vec<InterfaceDecl>,
    /// ROUTE and PROTO statements written inside the node's body.
    pub inner: Vec<Statement>,
}

impl Node {
    pub fn new(type_name: impl AsRef<str>, kind: NodeKind) -> Node {
        let mut node = Node { kind, def: None, fields: Box::default(), body: None };
        node.set_kind(type_name.as_ref(), kind);
        node
    }

    /// The node as a scene holds it.
    pub fn view(&self) -> NodeRef<'_> {
        NodeRef { kind: self.kind, def: self.def.as_deref(), fields: &self.fields, body: self.body.as_deref() }
    }

    pub fn type_name(&self) -> &str {
        self.view().type_name()
    }

    /// Makes the node one of type `type_name`, resolved as `kind` (a Group made a Transform).
    pub fn set_kind(&mut self, type_name: &str, kind: NodeKind) {
        self.kind = kind;
        let written = match kind {
            // A built-in's name is its kind's: a million Transforms do not hold a million copies of it.
            NodeKind::Builtin(b) if b.name() == type_name => None,
            _ => Some(type_name.into()),
        };
        let (decls, inner) = self.body.take().map(|b| (b.decls, b.inner)).unwrap_or_default();
        self.set_parts(written, decls, inner);
    }

    fn set_parts(&mut self, type_name: Option<Box<str>>, decls: Vec<InterfaceDecl>, inner: Vec<Statement>) {
        let empty = type_name.is_none() && decls.is_empty() && inner.is_empty();
        self.body = (!empty).then(|| Box::new(NodeBody { type_name, decls, inner }));
    }

    pub fn decls(&self) -> &[InterfaceDecl] {
        self.view().decls()
    }

    pub fn inner(&self) -> &[Statement] {
        self.view().inner()
    }

    /// Sets a Script's interface and the statements inside the body.
    pub fn set_body(&mut self, decls: Vec<InterfaceDecl>, inner: Vec<Statement>) {
        let written = self.body.take().and_then(|b| b.type_name);
        self.set_parts(written, decls, inner);
    }

    /// Takes the interface and the statements out of the body (to rebuild them).
    pub fn take_body(&mut self) -> (Vec<InterfaceDecl>, Vec<Statement>) {
        let Some(b) = self.body.take() else { return Default::default() };
        self.set_parts(b.type_name, Vec::new(), Vec::new());
        (b.decls, b.inner)
    }

    pub fn push_field(&mut self, field: Field) {
        let mut fields = std::mem::take(&mut self.fields).into_vec();
        fields.push(field);
        self.fields = fields.into_boxed_slice();
    }

    pub fn retain_fields(&mut self, keep: impl FnMut(&Field) -> bool) {
        let mut fields = std::mem::take(&mut self.fields).into_vec();
        fields.retain(keep);
        self.fields = fields.into_boxed_slice();
    }

    /// Sets the field `name`, adding it when it is not written.
    pub fn set_field(&mut self, name: &str, value: FieldValue) {
        match self.fields.iter_mut().find(|f| f.name == name) {
            Some(f) => f.value = value,
            None => self.push_field(Field::new(name, value)),
        }
    }

    pub fn field(&self, name: &str) -> Option<&FieldValue> {
        self.view().field(name)
    }

    pub fn builtin(&self) -> Option<Builtin> {
        self.view().builtin()
    }

    pub fn hanim(&self) -> Option<hanim::HAnim> {
        self.view().hanim()
    }

    pub fn label(&self) -> Option<&str> {
        self.view().label()
    }
}

impl<'a> NodeRef<'a> {
    /// The type name as written (`Transform`, `Joint`, `hanim_Joint`, …).
    pub fn type_name(&self) -> &'a str {
        match (self.body.and_then(|b| b.type_name.as_deref()), self.kind) {
            (Some(written), _) => written,
            (None, NodeKind::Builtin(b)) => b.name(),
            (None, _) => "",
        }
    }

    pub fn decls(&self) -> &'a [InterfaceDecl] {
        self.body.map_or(&[], |b| &b.decls)
    }

    pub fn inner(&self) -> &'a [Statement] {
        self.body.map_or(&[], |b| &b.inner)
    }

    pub fn field(&self, name: &str) -> Option<&'a FieldValue> {
        self.fields.iter().find(|f| f.name == name).map(|f| &f.value)
    }

    pub fn builtin(&self) -> Option<Builtin> {
        match self.kind {
            NodeKind::Builtin(b) => Some(b),
            _ => None,
        }
    }

    pub fn hanim(&self) -> Option<hanim::HAnim> {
        // No built-in type is an H-Anim one: asked of every node every frame, this spares them the
        // matching of their names.
        if self.body.is_none() && matches!(self.kind, NodeKind::Builtin(_)) {
            return None;
        }
        hanim::HAnim::from_type_name(self.type_name())
    }

    /// The name a user knows the node by: the DEF name, else an H-Anim `name` field.
    pub fn label(&self) -> Option<&'a str> {
        self.def.or_else(|| self.field("name").and_then(|v| v.as_str()))
    }

    /// An owned copy, to change and store elsewhere.
    pub fn to_node(&self) -> Node {
        Node {
            kind: self.kind,
            def: self.def.map(Into::into),
            fields: self.fields.into(),
            body: self.body.map(|b| Box::new(b.clone())),
        }
    }
}

/// A whole VRML97 world: the node arena, PROTO declarations, and the top-level statements.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Scene {
    pub nodes: Nodes,
    pub protos: Vec<Proto>,
    pub statements: Vec<Statement>,
}

impl Scene {
    pub fn node(&self, id: NodeId) -> NodeRef<'_> {
        self.nodes.get(id)
    }

    /// The node, to change: it is stored again when what this gives is dropped.
    pub fn node_mut(&mut self, id: NodeId) -> NodeMut<'_> {
        NodeMut::new(&mut self.nodes, id)
    }

    /// Stores `node` as node `id`, in the place of what was there.
    pub fn set_node(&mut self, id: NodeId, node: Node) {
        self.nodes.put(id, node);
    }

    pub fn proto(&self, id: ProtoId) -> &Proto {
        &self.protos[id.0 as usize]
    }

    pub fn add_node(&mut self, node: Node) -> NodeId {
        self.nodes.push(node)
    }

    /// The nodes named by top-level statements, in order (without repeats from statement-level USE).
    pub fn roots(&self) -> Vec<NodeId> {
        let mut seen = vec![false; self.nodes.len()];
        self.statements
            .iter()
            .filter_map(|s| match s {
                Statement::Node(id) if !std::mem::replace(&mut seen[id.0 as usize], true) => Some(*id),
                _ => None,
            })
            .collect()
    }

    /// The interface of a node's type: a built-in's schema, a PROTO's declarations, a Script's own decls.
    pub fn interface_of(&self, id: NodeId) -> Vec<&InterfaceDecl> {
        let node = self.node(id);
        let mut out: Vec<&InterfaceDecl> = match node.kind {
            NodeKind::Builtin(b) => schema::interface(b).iter().collect(),
            NodeKind::Proto(p) => self.proto(p).interface.iter().collect(),
            NodeKind::Unknown => Vec::new(),
        };
        out.extend(node.decls().iter());
        out
    }

    /// The declaration of one field or event of a node's type.
    pub fn decl_of(&self, id: NodeId, name: &str) -> Option<&InterfaceDecl> {
        let node = self.node(id);
        match node.kind {
            NodeKind::Builtin(b) => schema::decl(b, name),
            NodeKind::Proto(p) => self.proto(p).decl(name),
            NodeKind::Unknown => None,
        }
        .or_else(|| node.decls().iter().find(|d| d.name == name))
    }

    /// A field's value: as written, else the default of the node's type.
    pub fn field_value(&self, id: NodeId, name: &str) -> Option<Cow<'_, FieldValue>> {
        if let Some(v) = self.node(id).field(name) {
            return Some(Cow::Borrowed(v));
        }
        self.decl_of(id, name).and_then(|d| d.value.as_ref()).map(Cow::Borrowed)
    }

    /// The nodes a node contains, through every SFNode / MFNode field (and a Script's SFNode fields).
    pub fn children_of(&self, id: NodeId) -> Vec<NodeId> {
        let mut out = Vec::new();
        self.for_each_child(id, |c| out.push(c));
        out
    }

    /// [`Scene::children_of`] without the list.
    pub fn for_each_child(&self, id: NodeId, mut f: impl FnMut(NodeId)) {
        let node = self.node(id);
        for field in node.fields.iter() {
            field.value.for_each_node(&mut f);
        }
        for d in node.decls() {
            if let Some(v) = &d.value {
                v.for_each_node(&mut f);
            }
        }
    }

    /// The top-level DEF names and the nodes they name (a name DEFined twice names its last node).
    /// Nodes inside PROTO bodies live in their own name spaces and are not included.
    pub fn def_index(&self) -> HashMap<&str, NodeId> {
        self.reachable().into_iter().filter_map(|id| self.node(id).def.map(|d| (d, id))).collect()
    }

    pub fn find_def(&self, name: &str) -> Option<NodeId> {
        self.def_index().get(name).copied()
    }

    /// The two ROUTEs of the paper's Fig. 17(b) that put an interpolator on a clock and on what it
    /// drives: `clock.fraction_changed → interpolator.set_fraction`, `interpolator.value_changed →
    /// target.to_field`.
    pub fn route_channel(&mut self, clock: NodeId, interpolator: NodeId, target: NodeId, to_field: &str) {
        let route = |from, from_field: &str, to, to_field: &str| {
            Statement::Route(Box::new(Route { from, from_field: from_field.into(), to, to_field: to_field.into() }))
        };
        self.statements.push(route(clock, "fraction_changed", interpolator, "set_fraction"));
        self.statements.push(route(interpolator, "value_changed", target, to_field));
    }

    /// Every ROUTE of the top-level name space: top-level ones and those written inside node bodies.
    pub fn routes(&self) -> Vec<&Route> {
        fn route(s: &Statement) -> Option<&Route> {
            match s {
                Statement::Route(r) => Some(r),
                _ => None,
            }
        }
        let mut out: Vec<&Route> = self.statements.iter().filter_map(route).collect();
        self.for_each_reachable(|id| out.extend(self.node(id).inner().iter().filter_map(route)));
        out
    }

    /// Every node reachable from the top-level statements, each once, in depth-first file order.
    pub fn reachable(&self) -> Vec<NodeId> {
        let mut out = Vec::new();
        self.for_each_reachable(|id| out.push(id));
        out
    }

    /// [`Scene::reachable`] without the list: a scene of six million nodes is counted, searched or
    /// summed with a bit a node, where the list was 4 bytes a node and a flag 1 more.
    pub fn for_each_reachable(&self, mut f: impl FnMut(NodeId)) {
        let mut seen = vec![0u64; self.nodes.len().div_ceil(64)];
        let (mut stack, mut kids) = (Vec::new(), Vec::new());
        for s in &self.statements {
            let Statement::Node(root) = s else { continue };
            stack.push(*root);
            while let Some(id) = stack.pop() {
                let bit = 1u64 << (id.0 % 64);
                match seen.get_mut(id.0 as usize / 64) {
                    Some(word) if *word & bit == 0 => *word |= bit,
                    _ => continue,
                }
                f(id);
                // Children go on the stack last first, so that they come off it in file order.
                kids.clear();
                self.for_each_child(id, |c| kids.push(c));
                stack.extend(kids.iter().rev());
            }
        }
    }
}
