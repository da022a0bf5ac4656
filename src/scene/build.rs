//! Building scene graphs in code: for importers, the sample library and the operations.

use super::{Field, FieldValue, Node, NodeId, NodeKind, ProtoId, Route, Scene, Statement, schema::Builtin};

const HANIM_PROTOS: &str = include_str!("hanim_protos.wrl");

/// A scene under construction. Node types resolve as the reader resolves them: a PROTO of the scene
/// first, then a VRML97 type.
pub struct Builder {
    pub scene: Scene,
}

impl Default for Builder {
    fn default() -> Self {
        Self::new()
    }
}

impl Builder {
    pub fn new() -> Builder {
        Builder { scene: Scene::default() }
    }

    /// A scene that starts with the H-Anim 1.1 PROTOs (Joint, Segment, Site, Humanoid).
    pub fn with_hanim() -> Builder {
        let parsed = crate::vrml::read_str(HANIM_PROTOS).expect("the H-Anim PROTOs read");
        Builder { scene: parsed.scene }
    }

    pub fn proto_named(&self, name: &str) -> Option<ProtoId> {
        self.scene.protos.iter().rposition(|p| p.name == name).map(|i| ProtoId(i as u32))
    }

    /// A node of type `type_name` with these fields; it is not placed anywhere yet.
    pub fn node(&mut self, type_name: &str, def: Option<&str>, fields: Vec<(&str, FieldValue)>) -> NodeId {
        let kind = match self.proto_named(type_name) {
            Some(p) => NodeKind::Proto(p),
            None => Builtin::from_name(type_name).map(NodeKind::Builtin).unwrap_or(NodeKind::Unknown),
        };
        let mut node = Node::new(type_name, kind);
        node.def = def.map(Into::into);
        node.fields = fields.into_iter().map(|(n, v)| Field::new(n, v)).collect();
        self.scene.add_node(node)
    }

    /// Places a node at the top level of the scene.
    pub fn top(&mut self, id: NodeId) -> NodeId {
        self.scene.statements.push(Statement::Node(id));
        id
    }

    pub fn route(&mut self, from: NodeId, from_field: &str, to: NodeId, to_field: &str) {
        self.scene.statements.push(Statement::Route(Box::new(Route {
            from,
            from_field: from_field.into(),
            to,
            to_field: to_field.into(),
        })));
    }

    /// Adds `child` to the MFNode field `field` of `parent` (creating the field if it is not written).
    pub fn push_child(&mut self, parent: NodeId, field: &str, child: NodeId) {
        let mut node = self.scene.node_mut(parent);
        match node.fields.iter_mut().find(|f| f.name == field) {
            Some(Field { value: FieldValue::MNode(v), .. }) => v.push(child),
            _ => node.push_field(Field::new(field, FieldValue::MNode(super::NodeList::One(child)))),
        }
    }

    pub fn finish(self) -> Scene {
        self.scene
    }
}

/// Field value shorthands.
pub mod v {
    use super::FieldValue;

    pub fn vec3(x: f64, y: f64, z: f64) -> FieldValue {
        FieldValue::Vec3f([x as f32, y as f32, z as f32])
    }
    pub fn color(r: f64, g: f64, b: f64) -> FieldValue {
        FieldValue::Color([r as f32, g as f32, b as f32])
    }
    pub fn rot(x: f64, y: f64, z: f64, a: f64) -> FieldValue {
        FieldValue::Rotation([x as f32, y as f32, z as f32, a as f32])
    }
    pub fn float(x: f64) -> FieldValue {
        FieldValue::Float(x as f32)
    }
    pub fn time(x: f64) -> FieldValue {
        FieldValue::Time(x)
    }
    pub fn string(s: &str) -> FieldValue {
        FieldValue::String(s.to_string())
    }
    pub fn boolean(b: bool) -> FieldValue {
        FieldValue::Bool(b)
    }
    pub fn node(id: super::NodeId) -> FieldValue {
        FieldValue::Node(Some(id))
    }
    pub fn nodes(ids: Vec<super::NodeId>) -> FieldValue {
        FieldValue::MNode(ids.into())
    }
}
