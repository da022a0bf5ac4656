//! The 54 node types of VRML97 and their interfaces, read once from `schema.txt`.

use std::collections::HashMap;
use std::sync::OnceLock;

use super::InterfaceDecl;

macro_rules! builtins {
    ($($name:ident),* $(,)?) => {
        /// A node type of the VRML97 standard.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Builtin { $($name),* }

        impl Builtin {
            pub const ALL: &'static [Builtin] = &[$(Builtin::$name),*];

            pub fn name(self) -> &'static str {
                match self { $(Builtin::$name => stringify!($name)),* }
            }

            pub fn from_name(s: &str) -> Option<Builtin> {
                match s { $(stringify!($name) => Some(Builtin::$name),)* _ => None }
            }
        }
    };
}

builtins! {
    Anchor, Appearance, AudioClip, Background, Billboard, Box, Collision, Color, ColorInterpolator, Cone,
    Coordinate, CoordinateInterpolator, Cylinder, CylinderSensor, DirectionalLight, ElevationGrid, Extrusion,
    Fog, FontStyle, Group, ImageTexture, IndexedFaceSet, IndexedLineSet, Inline, LOD, Material, MovieTexture,
    NavigationInfo, Normal, NormalInterpolator, OrientationInterpolator, PixelTexture, PlaneSensor, PointLight,
    PointSet, PositionInterpolator, ProximitySensor, ScalarInterpolator, Script, Shape, Sound, Sphere,
    SphereSensor, SpotLight, Switch, Text, TextureCoordinate, TextureTransform, TimeSensor, TouchSensor,
    Transform, Viewpoint, VisibilitySensor, WorldInfo,
}

impl Builtin {
    pub fn is_interpolator(self) -> bool {
        matches!(
            self,
            Builtin::ColorInterpolator
                | Builtin::CoordinateInterpolator
                | Builtin::NormalInterpolator
                | Builtin::OrientationInterpolator
                | Builtin::PositionInterpolator
                | Builtin::ScalarInterpolator
        )
    }

    /// Node types whose `children` (or `level` / `choice`) are placed in the world.
    pub fn is_grouping(self) -> bool {
        matches!(
            self,
            Builtin::Anchor
                | Builtin::Billboard
                | Builtin::Collision
                | Builtin::Group
                | Builtin::Transform
                | Builtin::Switch
                | Builtin::LOD
                | Builtin::Inline
        )
    }

    pub fn is_geometry(self) -> bool {
        matches!(
            self,
            Builtin::Box
                | Builtin::Cone
                | Builtin::Cylinder
                | Builtin::ElevationGrid
                | Builtin::Extrusion
                | Builtin::IndexedFaceSet
                | Builtin::IndexedLineSet
                | Builtin::PointSet
                | Builtin::Sphere
                | Builtin::Text
        )
    }
}

const SCHEMA: &str = include_str!("schema.txt");

fn table() -> &'static HashMap<Builtin, Vec<InterfaceDecl>> {
    static TABLE: OnceLock<HashMap<Builtin, Vec<InterfaceDecl>>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let entries = crate::vrml::read::parse_schema(SCHEMA).expect("schema.txt is valid");
        entries
            .into_iter()
            .map(|(name, decls)| (Builtin::from_name(&name).expect("schema.txt names VRML97 types only"), decls))
            .collect()
    })
}

/// The interface of a built-in node type, in the order of the standard.
pub fn interface(b: Builtin) -> &'static [InterfaceDecl] {
    table().get(&b).map(|v| v.as_slice()).unwrap_or(&[])
}

/// Every name a built-in node type gives a field (each as often as types give it).
pub fn all_field_names() -> impl Iterator<Item = &'static str> {
    table().values().flatten().map(|d| d.name.as_str())
}

pub fn decl(b: Builtin, name: &str) -> Option<&'static InterfaceDecl> {
    interface(b).iter().find(|d| d.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_has_an_interface() {
        for b in Builtin::ALL {
            assert!(!interface(*b).is_empty(), "{} has no interface", b.name());
        }
        assert_eq!(Builtin::ALL.len(), 54);
    }

    #[test]
    fn defaults_are_typed() {
        let d = decl(Builtin::TimeSensor, "cycleInterval").unwrap();
        assert_eq!(d.value, Some(super::super::FieldValue::Time(1.0)));
        let d = decl(Builtin::Transform, "rotation").unwrap();
        assert_eq!(d.value, Some(super::super::FieldValue::Rotation([0.0, 0.0, 1.0, 0.0])));
    }
}
