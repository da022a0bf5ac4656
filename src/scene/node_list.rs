//! The nodes of an MFNode field.
//!
//! Most such lists hold one node (`children Shape { … }`): a growable list of one took a heap block of
//! 32 bytes beside its own 24, a third of what a file of such Transforms cost over its nodes. One node
//! is held in place here, more in a list of their exact number; 16 bytes either way.

use super::NodeId;

#[derive(Clone, PartialEq, Eq)]
pub enum NodeList {
    One(NodeId),
    /// None, or more than one (never exactly one, so that equal lists are equal values).
    Many(Box<[NodeId]>),
}

impl Default for NodeList {
    fn default() -> Self {
        NodeList::Many(Box::default())
    }
}

impl NodeList {
    pub fn as_slice(&self) -> &[NodeId] {
        match self {
            NodeList::One(id) => std::slice::from_ref(id),
            NodeList::Many(ids) => ids,
        }
    }

    fn edit(&mut self, f: impl FnOnce(&mut Vec<NodeId>)) {
        let mut v = std::mem::take(self).as_slice().to_vec();
        f(&mut v);
        *self = v.into();
    }

    pub fn push(&mut self, id: NodeId) {
        self.edit(|v| v.push(id));
    }

    pub fn retain(&mut self, keep: impl FnMut(&NodeId) -> bool) {
        self.edit(|v| v.retain(keep));
    }
}

impl std::ops::Deref for NodeList {
    type Target = [NodeId];
    fn deref(&self) -> &[NodeId] {
        self.as_slice()
    }
}

impl From<Vec<NodeId>> for NodeList {
    fn from(v: Vec<NodeId>) -> NodeList {
        match v.as_slice() {
            [one] => NodeList::One(*one),
            _ => NodeList::Many(v.into_boxed_slice()),
        }
    }
}

impl FromIterator<NodeId> for NodeList {
    fn from_iter<I: IntoIterator<Item = NodeId>>(iter: I) -> NodeList {
        iter.into_iter().collect::<Vec<_>>().into()
    }
}

impl Extend<NodeId> for NodeList {
    fn extend<I: IntoIterator<Item = NodeId>>(&mut self, iter: I) {
        self.edit(|v| v.extend(iter));
    }
}

impl<'a> IntoIterator for &'a NodeList {
    type Item = &'a NodeId;
    type IntoIter = std::slice::Iter<'a, NodeId>;
    fn into_iter(self) -> Self::IntoIter {
        self.as_slice().iter()
    }
}

impl std::fmt::Debug for NodeList {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.as_slice()).finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_list_is_its_nodes_however_it_was_made() {
        let ids = |n: u32| (0..n).map(NodeId).collect::<Vec<_>>();
        assert_eq!(std::mem::size_of::<NodeList>(), 16);
        for n in 0..4 {
            let made: NodeList = ids(n).into();
            assert_eq!(made.as_slice(), ids(n).as_slice());
            let mut grown = NodeList::default();
            ids(n).into_iter().for_each(|id| grown.push(id));
            assert_eq!(grown, made);
            assert_eq!(ids(n).into_iter().collect::<NodeList>(), made);
        }
        let mut l: NodeList = ids(3).into();
        l.retain(|id| id.0 == 1);
        assert_eq!(l, NodeList::One(NodeId(1)));
        l.retain(|_| false);
        assert!(l.is_empty());
    }
}
