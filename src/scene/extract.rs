//! Copying parts of one scene into another: a model's subtree with the PROTOs it needs, a motion's nodes.
//! DEF names and DEF/USE sharing are kept; a USE of a node outside the copied part becomes a copy.

use std::collections::HashMap;

use super::{
    FieldValue, GenericItem, InterfaceDecl, NodeId, NodeKind, Proto, ProtoBody, ProtoId, Route, Scene, Statement,
};

/// Copies nodes (with everything they contain) from `from` into `into`, remembering what it copied so
/// that shared nodes stay shared.
pub struct Copier<'a> {
    from: &'a Scene,
    nodes: HashMap<NodeId, NodeId>,
    protos: HashMap<ProtoId, ProtoId>,
}

impl<'a> Copier<'a> {
    pub fn new(from: &'a Scene) -> Self {
        Copier { from, nodes: HashMap::new(), protos: HashMap::new() }
    }

    /// The copy of `id` in `into` (made now, or the one made before).
    pub fn node(&mut self, id: NodeId, into: &mut Scene) -> NodeId {
        if let Some(&c) = self.nodes.get(&id) {
            return c;
        }
        let src = self.from.node(id).to_node();
        let kind = match src.kind {
            NodeKind::Proto(p) => NodeKind::Proto(self.proto(p, into)),
            k => k,
        };
        // Reserve the id first so the copy keeps the file order (parents before children).
        let new = into.add_node(super::Node::new(src.type_name(), kind));
        self.nodes.insert(id, new);
        let mut node = src;
        node.kind = kind;
        for f in &mut node.fields {
            f.value = self.value(&f.value, into);
        }
        let (mut decls, inner) = node.take_body();
        for d in &mut decls {
            d.value = d.value.as_ref().map(|v| self.value(v, into));
        }
        let inner = inner.iter().map(|s| self.statement(s, into)).collect();
        node.set_body(decls, inner);
        into.set_node(new, node);
        new
    }

    pub fn mapped(&self, id: NodeId) -> Option<NodeId> {
        self.nodes.get(&id).copied()
    }

    fn value(&mut self, v: &FieldValue, into: &mut Scene) -> FieldValue {
        match v {
            FieldValue::Node(Some(id)) => FieldValue::Node(Some(self.node(*id, into))),
            FieldValue::MNode(ids) => FieldValue::MNode(ids.iter().map(|id| self.node(*id, into)).collect()),
            FieldValue::Generic { items, bracketed } => FieldValue::Generic {
                items: items
                    .iter()
                    .map(|i| match i {
                        GenericItem::Node(id) => GenericItem::Node(self.node(*id, into)),
                        other => other.clone(),
                    })
                    .collect(),
                bracketed: *bracketed,
            },
            other => other.clone(),
        }
    }

    fn statement(&mut self, s: &Statement, into: &mut Scene) -> Statement {
        match s {
            Statement::Node(id) => Statement::Node(self.node(*id, into)),
            Statement::Route(r) => Statement::Route(Box::new(self.route(r, into))),
            Statement::Proto(p) => Statement::Proto(self.proto(*p, into)),
        }
    }

    pub fn route(&mut self, r: &Route, into: &mut Scene) -> Route {
        Route {
            from: self.node(r.from, into),
            from_field: r.from_field.clone(),
            to: self.node(r.to, into),
            to_field: r.to_field.clone(),
        }
    }

    /// The copy of a PROTO; declared at the top of `into` (before the nodes that use it) the first time.
    pub fn proto(&mut self, p: ProtoId, into: &mut Scene) -> ProtoId {
        if let Some(&c) = self.protos.get(&p) {
            return c;
        }
        // A PROTO of the same name and interface already in the target is the same PROTO.
        let src = self.from.proto(p);
        if let Some(k) =
            into.protos.iter().position(|q| q.name == src.name && same_interface(&q.interface, &src.interface))
        {
            let id = ProtoId(k as u32);
            self.protos.insert(p, id);
            return id;
        }
        let src = src.clone();
        let body = match &src.body {
            ProtoBody::Inline(stmts) => ProtoBody::Inline(stmts.iter().map(|s| self.statement(s, into)).collect()),
            ProtoBody::Extern(urls) => ProtoBody::Extern(urls.clone()),
        };
        let interface = src
            .interface
            .iter()
            .map(|d| InterfaceDecl { value: d.value.as_ref().map(|v| self.value(v, into)), ..d.clone() })
            .collect();
        into.protos.push(Proto { name: src.name.clone(), interface, body });
        let id = ProtoId((into.protos.len() - 1) as u32);
        self.protos.insert(p, id);
        // PROTO statements go before every node statement, in the order they were needed.
        let at =
            into.statements.iter().position(|s| !matches!(s, Statement::Proto(_))).unwrap_or(into.statements.len());
        into.statements.insert(at, Statement::Proto(id));
        id
    }
}

fn same_interface(a: &[InterfaceDecl], b: &[InterfaceDecl]) -> bool {
    a.len() == b.len()
        && a.iter().zip(b).all(|(x, y)| x.name == y.name && x.field_type == y.field_type && x.access == y.access)
}

/// A new scene holding copies of `roots` (as top-level nodes) and of the ROUTEs among the copied nodes.
pub fn subscene(from: &Scene, roots: &[NodeId]) -> Scene {
    subscene_among(from, roots, &from.routes())
}

/// The same, with the scene's ROUTEs given: gathering them walks the whole scene, which for each of
/// many models of one scene made its import quadratic.
pub fn subscene_among(from: &Scene, roots: &[NodeId], routes: &[&Route]) -> Scene {
    let mut into = Scene::default();
    let mut c = Copier::new(from);
    for &r in roots {
        let id = c.node(r, &mut into);
        into.statements.push(Statement::Node(id));
    }
    for r in routes {
        if let (Some(a), Some(b)) = (c.mapped(r.from), c.mapped(r.to)) {
            into.statements.push(Statement::Route(Box::new(Route {
                from: a,
                from_field: r.from_field.clone(),
                to: b,
                to_field: r.to_field.clone(),
            })));
        }
    }
    into
}
