//! The nodes of a scene, stored by columns.
//!
//! A node held by itself was 48 bytes and a heap block for its fields; a Transform holding one Box is
//! three nodes in 100 bytes of text, so a file of them took nearly five times its size. Here a node
//! is 20 bytes (its kind, the number of its DEF name, where its fields are), the fields of every
//! node lie in one list, the DEF names in one string, and the rare body (a Script's interface,
//! ROUTEs inside a node, a type name that is not a built-in's) in a map by node.
//!
//! Reading gives a [`NodeRef`], a view; changing goes through [`NodeMut`], which takes the node out
//! as an owned [`Node`] and puts it back when dropped. Fields a change leaves behind are garbage in
//! the list until there is as much garbage as fields, when the list is compacted.

use std::collections::HashMap;

use super::{Field, FieldName, FieldValue, Node, NodeBody, NodeId, NodeKind};

const NO_DEF: u32 = u32::MAX;

#[derive(Clone, Default)]
pub struct Nodes {
    kinds: Vec<NodeKind>,
    /// By node, the number of its DEF name in `names` (or [`NO_DEF`]).
    defs: Vec<u32>,
    names: String,
    /// Where each DEF name ends in `names` (it starts where the one before ends).
    name_ends: Vec<u32>,
    /// By node, its fields: `fields[start..start + len]`.
    spans: Vec<(u32, u32)>,
    bodies: HashMap<u32, Box<NodeBody>, foldhash::fast::RandomState>,
    /// A bit a node: whether it has a body in `bodies`. Reading a node is the hot path of evaluation
    /// (every field of every node, every frame), and most nodes have none: the bit spares them the
    /// map's lookup.
    with_body: Vec<u64>,
    fields: Vec<Field>,
    garbage: usize,
}

/// A node as it is stored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodeRef<'a> {
    pub kind: NodeKind,
    pub def: Option<&'a str>,
    pub fields: &'a [Field],
    pub(super) body: Option<&'a NodeBody>,
}

impl Nodes {
    pub fn len(&self) -> usize {
        self.kinds.len()
    }

    pub fn is_empty(&self) -> bool {
        self.kinds.is_empty()
    }

    pub fn get(&self, id: NodeId) -> NodeRef<'_> {
        let k = id.0 as usize;
        let (start, len) = self.spans[k];
        NodeRef {
            kind: self.kinds[k],
            def: self.def_name(self.defs[k]),
            fields: &self.fields[start as usize..(start + len) as usize],
            body: if self.has_body(k) { self.bodies.get(&id.0).map(|b| &**b) } else { None },
        }
    }

    fn has_body(&self, k: usize) -> bool {
        self.with_body.get(k / 64).is_some_and(|w| w & (1 << (k % 64)) != 0)
    }

    fn set_body(&mut self, id: NodeId, body: Option<Box<NodeBody>>) {
        let k = id.0 as usize;
        if self.with_body.len() <= k / 64 {
            self.with_body.resize(k / 64 + 1, 0);
        }
        match body {
            Some(b) => {
                self.with_body[k / 64] |= 1 << (k % 64);
                self.bodies.insert(id.0, b);
            }
            None => {
                self.with_body[k / 64] &= !(1 << (k % 64));
                self.bodies.remove(&id.0);
            }
        }
    }

    pub fn iter(&self) -> impl ExactSizeIterator<Item = NodeRef<'_>> + '_ {
        (0..self.len()).map(|k| self.get(NodeId(k as u32)))
    }

    fn def_name(&self, n: u32) -> Option<&str> {
        if n == NO_DEF {
            return None;
        }
        let end = self.name_ends[n as usize] as usize;
        let start = if n == 0 { 0 } else { self.name_ends[n as usize - 1] as usize };
        Some(&self.names[start..end])
    }

    fn add_name(&mut self, name: Option<&str>) -> u32 {
        let Some(name) = name else { return NO_DEF };
        self.names.push_str(name);
        self.name_ends.push(self.names.len() as u32);
        (self.name_ends.len() - 1) as u32
    }

    pub fn push(&mut self, node: Node) -> NodeId {
        let id = NodeId(self.len() as u32);
        let def = self.add_name(node.def.as_deref());
        self.kinds.push(node.kind);
        self.defs.push(def);
        self.spans.push((self.fields.len() as u32, node.fields.len() as u32));
        self.fields.extend(node.fields.into_vec());
        if node.body.is_some() {
            self.set_body(id, node.body);
        }
        id
    }

    /// The node as an owned [`Node`], its fields moved out (their places hold nothing until
    /// [`Nodes::put`] puts it back).
    pub fn take(&mut self, id: NodeId) -> Node {
        let k = id.0 as usize;
        let (start, len) = self.spans[k];
        let nothing = || Field { name: FieldName::new(""), value: FieldValue::Bool(false) };
        let fields: Vec<Field> = self.fields[start as usize..(start + len) as usize]
            .iter_mut()
            .map(|f| std::mem::replace(f, nothing()))
            .collect();
        Node {
            kind: self.kinds[k],
            def: self.def_name(self.defs[k]).map(Into::into),
            fields: fields.into_boxed_slice(),
            body: if self.has_body(k) { self.bodies.remove(&id.0) } else { None },
        }
    }

    /// Stores `node` as node `id`, in the place of what was there.
    pub fn put(&mut self, id: NodeId, node: Node) {
        let k = id.0 as usize;
        self.kinds[k] = node.kind;
        if self.def_name(self.defs[k]) != node.def.as_deref() {
            self.defs[k] = self.add_name(node.def.as_deref());
        }
        let (start, len) = self.spans[k];
        let fields = node.fields.into_vec();
        let n = fields.len() as u32;
        if n <= len {
            for (slot, f) in self.fields[start as usize..].iter_mut().zip(fields) {
                *slot = f;
            }
            self.spans[k] = (start, n);
            self.garbage += (len - n) as usize;
        } else {
            self.spans[k] = (self.fields.len() as u32, n);
            self.fields.extend(fields);
            self.garbage += len as usize;
        }
        self.set_body(id, node.body);
        if self.garbage > 1024 && self.garbage > self.fields.len() / 2 {
            self.compact();
        }
    }

    /// Every node's fields again in one run each, in node order, with nothing between them.
    fn compact(&mut self) {
        let mut fields = Vec::with_capacity(self.fields.len() - self.garbage);
        let old = std::mem::take(&mut self.fields);
        let mut old: Vec<Option<Field>> = old.into_iter().map(Some).collect();
        for span in &mut self.spans {
            let start = fields.len() as u32;
            fields.extend(old[span.0 as usize..(span.0 + span.1) as usize].iter_mut().filter_map(Option::take));
            span.0 = start;
        }
        self.fields = fields;
        self.garbage = 0;
    }
}

impl PartialEq for Nodes {
    fn eq(&self, other: &Nodes) -> bool {
        self.len() == other.len() && self.iter().eq(other.iter())
    }
}

impl std::fmt::Debug for Nodes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.iter()).finish()
    }
}

/// A node taken out to be changed, put back when this is dropped.
pub struct NodeMut<'a> {
    nodes: &'a mut Nodes,
    id: NodeId,
    node: Option<Node>,
}

impl<'a> NodeMut<'a> {
    pub(super) fn new(nodes: &'a mut Nodes, id: NodeId) -> NodeMut<'a> {
        let node = Some(nodes.take(id));
        NodeMut { nodes, id, node }
    }
}

impl std::ops::Deref for NodeMut<'_> {
    type Target = Node;
    fn deref(&self) -> &Node {
        self.node.as_ref().expect("a node taken out is there until dropped")
    }
}

impl std::ops::DerefMut for NodeMut<'_> {
    fn deref_mut(&mut self) -> &mut Node {
        self.node.as_mut().expect("a node taken out is there until dropped")
    }
}

impl Drop for NodeMut<'_> {
    fn drop(&mut self) {
        if let Some(node) = self.node.take() {
            self.nodes.put(self.id, node);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Builtin;

    fn node(def: Option<&str>, fields: usize) -> Node {
        let mut n = Node::new("Group", NodeKind::Builtin(Builtin::Group));
        n.def = def.map(Into::into);
        n.fields = (0..fields).map(|k| Field::new(&format!("f{k}"), FieldValue::Int32(k as i32))).collect();
        n
    }

    #[test]
    fn nodes_read_back_as_stored_and_changed() {
        let mut nodes = Nodes::default();
        let a = nodes.push(node(Some("A"), 2));
        let b = nodes.push(node(None, 0));
        let c = nodes.push(node(Some("C"), 3));
        assert_eq!(nodes.get(a).def, Some("A"));
        assert_eq!(nodes.get(b).def, None);
        assert_eq!(nodes.get(c).fields.len(), 3);
        assert_eq!(nodes.get(c).fields[2].value, FieldValue::Int32(2));
        // Fewer fields stay in place, more move to the end; a new name is kept.
        let mut n = nodes.take(c);
        n.retain_fields(|f| f.name != "f1");
        n.def = Some("C2".into());
        nodes.put(c, n);
        let mut n = nodes.take(a);
        n.push_field(Field::new("more", FieldValue::Bool(true)));
        nodes.put(a, n);
        assert_eq!(nodes.get(c).def, Some("C2"));
        assert_eq!(nodes.get(c).fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(), ["f0", "f2"]);
        assert_eq!(nodes.get(a).fields.iter().map(|f| f.name.as_str()).collect::<Vec<_>>(), ["f0", "f1", "more"]);
        assert_eq!(nodes.get(a).def, Some("A"));
        let copy = nodes.clone();
        nodes.compact();
        assert_eq!(nodes.garbage, 0);
        assert_eq!(nodes.fields.len(), 5);
        assert!(nodes == copy);
    }

    #[test]
    fn many_changes_leave_no_more_garbage_than_fields() {
        let mut nodes = Nodes::default();
        let ids: Vec<NodeId> = (0..100).map(|_| nodes.push(node(None, 4))).collect();
        for round in 0..50 {
            for &id in &ids {
                let mut n = nodes.take(id);
                n.push_field(Field::new("x", FieldValue::Int32(round)));
                n.retain_fields(|f| f.name != "x" || f.value == FieldValue::Int32(round));
                nodes.put(id, n);
            }
        }
        assert!(nodes.garbage <= nodes.fields.len() / 2 + 1024);
        assert!(ids.iter().all(|&id| nodes.get(id).fields.len() == 5));
        assert!(ids.iter().all(|&id| nodes.get(id).fields[4].value == FieldValue::Int32(49)));
    }
}
