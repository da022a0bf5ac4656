//! Field types and typed field values of VRML97 (ISO/IEC 14772-1, clause 5).

use super::{NodeId, NodeList};

/// The VRML97 field types. `Generic` stands for a value whose type nobody declared (a field of a node type
/// that is not VRML97); it is parsed by its shape and kept so the file round-trips.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FieldType {
    SFBool,
    SFColor,
    SFFloat,
    SFImage,
    SFInt32,
    SFNode,
    SFRotation,
    SFString,
    SFTime,
    SFVec2f,
    SFVec3f,
    MFColor,
    MFFloat,
    MFInt32,
    MFNode,
    MFRotation,
    MFString,
    MFTime,
    MFVec2f,
    MFVec3f,
}

impl FieldType {
    pub const ALL: [FieldType; 20] = [
        FieldType::SFBool,
        FieldType::SFColor,
        FieldType::SFFloat,
        FieldType::SFImage,
        FieldType::SFInt32,
        FieldType::SFNode,
        FieldType::SFRotation,
        FieldType::SFString,
        FieldType::SFTime,
        FieldType::SFVec2f,
        FieldType::SFVec3f,
        FieldType::MFColor,
        FieldType::MFFloat,
        FieldType::MFInt32,
        FieldType::MFNode,
        FieldType::MFRotation,
        FieldType::MFString,
        FieldType::MFTime,
        FieldType::MFVec2f,
        FieldType::MFVec3f,
    ];

    pub fn name(self) -> &'static str {
        match self {
            FieldType::SFBool => "SFBool",
            FieldType::SFColor => "SFColor",
            FieldType::SFFloat => "SFFloat",
            FieldType::SFImage => "SFImage",
            FieldType::SFInt32 => "SFInt32",
            FieldType::SFNode => "SFNode",
            FieldType::SFRotation => "SFRotation",
            FieldType::SFString => "SFString",
            FieldType::SFTime => "SFTime",
            FieldType::SFVec2f => "SFVec2f",
            FieldType::SFVec3f => "SFVec3f",
            FieldType::MFColor => "MFColor",
            FieldType::MFFloat => "MFFloat",
            FieldType::MFInt32 => "MFInt32",
            FieldType::MFNode => "MFNode",
            FieldType::MFRotation => "MFRotation",
            FieldType::MFString => "MFString",
            FieldType::MFTime => "MFTime",
            FieldType::MFVec2f => "MFVec2f",
            FieldType::MFVec3f => "MFVec3f",
        }
    }

    pub fn from_name(s: &str) -> Option<FieldType> {
        FieldType::ALL.iter().copied().find(|t| t.name() == s)
    }

    /// What a value of this type looks like, for "expected …" messages.
    pub fn describe(self) -> &'static str {
        match self {
            FieldType::SFBool => "TRUE or FALSE",
            FieldType::SFColor => "a colour (3 numbers)",
            FieldType::SFFloat => "a number",
            FieldType::SFImage => "an image (width height components pixels…)",
            FieldType::SFInt32 => "an integer",
            FieldType::SFNode => "a node, USE name or NULL",
            FieldType::SFRotation => "a rotation (axis x y z and angle)",
            FieldType::SFString => "a quoted string",
            FieldType::SFTime => "a time in seconds",
            FieldType::SFVec2f => "a 2D vector (2 numbers)",
            FieldType::SFVec3f => "a 3D vector (3 numbers)",
            FieldType::MFColor => "colours: [ r g b, … ]",
            FieldType::MFFloat => "numbers: [ a, b, … ]",
            FieldType::MFInt32 => "integers: [ a, b, … ]",
            FieldType::MFNode => "nodes: [ Node { }, … ]",
            FieldType::MFRotation => "rotations: [ x y z angle, … ]",
            FieldType::MFString => "strings: [ \"a\", … ]",
            FieldType::MFTime => "times: [ t, … ]",
            FieldType::MFVec2f => "2D vectors: [ x y, … ]",
            FieldType::MFVec3f => "3D vectors: [ x y z, … ]",
        }
    }
}

/// A pixel image (SFImage): `width height components` then one packed integer per pixel.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub components: u32,
    pub pixels: Vec<u32>,
}

/// One item of a value whose type is not declared anywhere (see [`FieldType`]).
#[derive(Debug, Clone, PartialEq)]
pub enum GenericItem {
    Number(f64),
    String(String),
    Bool(bool),
    /// A bare word such as an Inventor enum value (`style LINES`).
    Word(String),
    Node(NodeId),
    Null,
}

/// A field value. SF and MF values of each VRML97 type, an `IS` reference inside a PROTO body, or a
/// generic value (see [`FieldType`]).
#[derive(Debug, Clone, PartialEq)]
pub enum FieldValue {
    Bool(bool),
    Color([f32; 3]),
    Float(f32),
    /// Boxed: an image is rare, and inline it made every value of every field 8 bytes bigger.
    Image(Box<Image>),
    Int32(i32),
    Node(Option<NodeId>),
    Rotation([f32; 4]),
    String(String),
    Time(f64),
    Vec2f([f32; 2]),
    Vec3f([f32; 3]),
    MColor(Vec<[f32; 3]>),
    MFloat(Vec<f32>),
    MInt32(Vec<i32>),
    MNode(NodeList),
    MRotation(Vec<[f32; 4]>),
    MString(Vec<String>),
    MTime(Vec<f64>),
    MVec2f(Vec<[f32; 2]>),
    MVec3f(Vec<[f32; 3]>),
    /// `field IS interfaceField` inside a PROTO body.
    Is(String),
    /// A value of undeclared type; `bracketed` records whether it was written as a `[ … ]` list.
    Generic {
        items: Vec<GenericItem>,
        bracketed: bool,
    },
}

impl FieldValue {
    /// Gives back what a list grew by while it was read: a million nodes of one or two fields each
    /// held room for four.
    pub fn shrink_to_fit(&mut self) {
        match self {
            FieldValue::MColor(v) | FieldValue::MVec3f(v) => v.shrink_to_fit(),
            FieldValue::MFloat(v) => v.shrink_to_fit(),
            FieldValue::MInt32(v) => v.shrink_to_fit(),
            FieldValue::MRotation(v) => v.shrink_to_fit(),
            FieldValue::MString(v) => v.shrink_to_fit(),
            FieldValue::MTime(v) => v.shrink_to_fit(),
            FieldValue::MVec2f(v) => v.shrink_to_fit(),
            FieldValue::Generic { items, .. } => items.shrink_to_fit(),
            FieldValue::Image(img) => img.pixels.shrink_to_fit(),
            _ => {}
        }
    }

    /// The declared type of this value (`None` for `IS` and generic values).
    pub fn field_type(&self) -> Option<FieldType> {
        Some(match self {
            FieldValue::Bool(_) => FieldType::SFBool,
            FieldValue::Color(_) => FieldType::SFColor,
            FieldValue::Float(_) => FieldType::SFFloat,
            FieldValue::Image(_) => FieldType::SFImage,
            FieldValue::Int32(_) => FieldType::SFInt32,
            FieldValue::Node(_) => FieldType::SFNode,
            FieldValue::Rotation(_) => FieldType::SFRotation,
            FieldValue::String(_) => FieldType::SFString,
            FieldValue::Time(_) => FieldType::SFTime,
            FieldValue::Vec2f(_) => FieldType::SFVec2f,
            FieldValue::Vec3f(_) => FieldType::SFVec3f,
            FieldValue::MColor(_) => FieldType::MFColor,
            FieldValue::MFloat(_) => FieldType::MFFloat,
            FieldValue::MInt32(_) => FieldType::MFInt32,
            FieldValue::MNode(_) => FieldType::MFNode,
            FieldValue::MRotation(_) => FieldType::MFRotation,
            FieldValue::MString(_) => FieldType::MFString,
            FieldValue::MTime(_) => FieldType::MFTime,
            FieldValue::MVec2f(_) => FieldType::MFVec2f,
            FieldValue::MVec3f(_) => FieldType::MFVec3f,
            FieldValue::Is(_) | FieldValue::Generic { .. } => return None,
        })
    }

    /// Every node this value refers to, in order.
    pub fn child_nodes(&self) -> Vec<NodeId> {
        let mut out = Vec::new();
        self.for_each_node(|id| out.push(id));
        out
    }

    pub fn for_each_node(&self, mut f: impl FnMut(NodeId)) {
        match self {
            FieldValue::Node(Some(id)) => f(*id),
            FieldValue::MNode(ids) => ids.iter().copied().for_each(f),
            FieldValue::Generic { items, .. } => {
                for item in items {
                    if let GenericItem::Node(id) = item {
                        f(*id)
                    }
                }
            }
            _ => {}
        }
    }

    /// Numbers of a generic value, so typed accessors can read files whose node types were not declared.
    fn generic_numbers(&self) -> Option<Vec<f64>> {
        match self {
            FieldValue::Generic { items, .. } => items
                .iter()
                .map(|i| match i {
                    GenericItem::Number(n) => Some(*n),
                    _ => None,
                })
                .collect(),
            _ => None,
        }
    }

    pub fn as_f64(&self) -> Option<f64> {
        match self {
            FieldValue::Float(v) => Some(*v as f64),
            FieldValue::Time(v) => Some(*v),
            FieldValue::Int32(v) => Some(*v as f64),
            _ => match self.generic_numbers()?.as_slice() {
                [v] => Some(*v),
                _ => None,
            },
        }
    }

    pub fn as_bool(&self) -> Option<bool> {
        match self {
            FieldValue::Bool(b) => Some(*b),
            FieldValue::Generic { items, .. } => match items.as_slice() {
                [GenericItem::Bool(b)] => Some(*b),
                _ => None,
            },
            _ => None,
        }
    }

    pub fn as_i32(&self) -> Option<i32> {
        match self {
            FieldValue::Int32(v) => Some(*v),
            _ => self.as_f64().map(|v| v as i32),
        }
    }

    pub fn as_vec3(&self) -> Option<[f32; 3]> {
        match self {
            FieldValue::Vec3f(v) | FieldValue::Color(v) => Some(*v),
            _ => match self.generic_numbers()?.as_slice() {
                [x, y, z] => Some([*x as f32, *y as f32, *z as f32]),
                _ => None,
            },
        }
    }

    pub fn as_rotation(&self) -> Option<[f32; 4]> {
        match self {
            FieldValue::Rotation(v) => Some(*v),
            _ => match self.generic_numbers()?.as_slice() {
                [x, y, z, a] => Some([*x as f32, *y as f32, *z as f32, *a as f32]),
                _ => None,
            },
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            FieldValue::String(s) => Some(s),
            FieldValue::MString(v) => v.first().map(|s| s.as_str()),
            FieldValue::Generic { items, .. } => match items.first() {
                Some(GenericItem::String(s)) => Some(s),
                _ => None,
            },
            _ => None,
        }
    }

    pub fn as_strings(&self) -> Vec<&str> {
        match self {
            FieldValue::String(s) => vec![s.as_str()],
            FieldValue::MString(v) => v.iter().map(|s| s.as_str()).collect(),
            FieldValue::Generic { items, .. } => items
                .iter()
                .filter_map(|i| match i {
                    GenericItem::String(s) => Some(s.as_str()),
                    _ => None,
                })
                .collect(),
            _ => Vec::new(),
        }
    }

    pub fn as_floats(&self) -> Option<Vec<f32>> {
        match self {
            FieldValue::MFloat(v) => Some(v.clone()),
            FieldValue::Float(v) => Some(vec![*v]),
            _ => self.generic_numbers().map(|v| v.into_iter().map(|x| x as f32).collect()),
        }
    }

    /// Number of elements of an MF value (1 for an SF value).
    pub fn len(&self) -> usize {
        match self {
            FieldValue::MColor(v) | FieldValue::MVec3f(v) => v.len(),
            FieldValue::MFloat(v) => v.len(),
            FieldValue::MInt32(v) => v.len(),
            FieldValue::MNode(v) => v.len(),
            FieldValue::MRotation(v) => v.len(),
            FieldValue::MString(v) => v.len(),
            FieldValue::MTime(v) => v.len(),
            FieldValue::MVec2f(v) => v.len(),
            FieldValue::Generic { items, .. } => items.len(),
            FieldValue::Node(None) => 0,
            _ => 1,
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}
