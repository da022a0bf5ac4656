//! The DEF names of one name space while a file is read.
//!
//! A file of two million DEFs held a map from an owned name to a node of 32 bytes an entry, at
//! twice the entries for room: 130 MB beside names the nodes hold already. This table holds only
//! node ids (4 bytes an entry) and finds a name through the node that carries it.

use hashbrown::HashTable;
use hashbrown::hash_table::Entry;
use std::hash::BuildHasher;

use crate::scene::{NodeId, Scene};

#[derive(Default)]
pub struct Defs {
    table: HashTable<NodeId>,
    hasher: foldhash::fast::RandomState,
}

fn name_of(scene: &Scene, id: NodeId) -> &str {
    scene.node(id).def.unwrap_or_default()
}

impl Defs {
    pub fn get(&self, scene: &Scene, name: &str) -> Option<NodeId> {
        self.table.find(self.hasher.hash_one(name), |&id| name_of(scene, id) == name).copied()
    }

    /// Names `id` by its DEF name (already on the node): a name DEFined again names its last node.
    pub fn insert(&mut self, scene: &Scene, id: NodeId) {
        let name = name_of(scene, id);
        let hasher = &self.hasher;
        match self.table.entry(
            hasher.hash_one(name),
            |&k| name_of(scene, k) == name,
            |&k| hasher.hash_one(name_of(scene, k)),
        ) {
            Entry::Occupied(mut e) => *e.get_mut() = id,
            Entry::Vacant(e) => {
                e.insert(id);
            }
        }
    }

    pub fn names<'s>(&'s self, scene: &'s Scene) -> impl Iterator<Item = &'s str> {
        self.table.iter().map(move |&id| name_of(scene, id))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Builtin, Node, NodeKind};

    #[test]
    fn a_name_finds_its_last_node_and_others_find_none() {
        let mut scene = Scene::default();
        let mut defs = Defs::default();
        let named = |scene: &mut Scene, name: &str| {
            let mut n = Node::new("Group", NodeKind::Builtin(Builtin::Group));
            n.def = Some(name.into());
            scene.add_node(n)
        };
        let ids: Vec<NodeId> = (0..1000).map(|k| named(&mut scene, &format!("N{k}"))).collect();
        for &id in &ids {
            defs.insert(&scene, id);
        }
        let again = named(&mut scene, "N7");
        defs.insert(&scene, again);
        assert_eq!(defs.get(&scene, "N8"), Some(ids[8]));
        assert_eq!(defs.get(&scene, "N7"), Some(again));
        assert_eq!(defs.get(&scene, "N1000"), None);
        assert_eq!(defs.names(&scene).count(), 1000);
    }
}
