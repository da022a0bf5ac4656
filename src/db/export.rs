//! Scene graphs out of the database: a scene or a model as stored; a motion on its model.

use super::{ChannelRow, DbError, Kind, ObjectId, Result, Source, Store};
use crate::scene::Scene;
use crate::scene::attach::{Binding, attach_motion};
use crate::vrml;

pub fn parse_stored(o: &Source) -> Result<Scene> {
    vrml::read_str(&o.vrml).map(|p| p.scene).map_err(|e| {
        DbError::Invalid(format!("{} {} v{}: stored VRML does not read: {e}", o.info.kind, o.info.name, o.info.version))
    })
}

pub fn bindings(channels: &[ChannelRow]) -> Vec<Binding> {
    channels
        .iter()
        .map(|c| Binding { interpolator: c.interpolator.clone(), target: c.target.clone(), field: c.field.clone() })
        .collect()
}

/// Takes out of a model the clocks and interpolators of the motions it holds itself (a TimeSensor inside
/// a model's own children): each stored motion is attached afresh, and would otherwise play twice.
fn without_own_motions(scene: &mut Scene) {
    let ids: Vec<_> = crate::scene::motion::motions(scene)
        .iter()
        .flat_map(|m| std::iter::once(m.sensor).chain(m.channels.iter().map(|c| c.interpolator)))
        .collect();
    crate::scene::edit::remove_all(scene, &ids);
}

/// A model with all its motions on it (each on its own TimeSensor), for the operations that take motions
/// from models (`GET walking FROM Nancy`).
pub fn model_with_motions(store: &dyn Store, id: ObjectId) -> Result<Scene> {
    let o = store.source(id)?;
    let mut scene = parse_stored(&o)?;
    without_own_motions(&mut scene);
    for m in o.children.iter().filter(|c| c.kind == Kind::Motion) {
        let motion = store.source(m.id)?;
        attach_motion(&mut scene, &parse_stored(&motion)?, &bindings(&motion.channels), None);
    }
    Ok(scene)
}

/// The scene graph an object stands for, ready to write or play.
pub fn assemble(store: &dyn Store, id: ObjectId) -> Result<Scene> {
    let o = store.source(id)?;
    match o.info.kind {
        Kind::Scene => parse_stored(&o),
        // A model alone: its motions would all play at once; export a motion to see it on its model.
        Kind::Model => parse_stored(&o),
        Kind::Motion => {
            let motion_scene = parse_stored(&o)?;
            let Some(model) = o.parents.iter().find(|p| p.kind == Kind::Model) else { return Ok(motion_scene) };
            let mut scene = parse_stored(&store.source(model.id)?)?;
            without_own_motions(&mut scene);
            let attached = attach_motion(&mut scene, &motion_scene, &bindings(&o.channels), None);
            // A motion on its model plays when the file opens, though it waited for a touch where it
            // came from: nothing here would start it.
            for id in attached.nodes {
                if scene.node(id).builtin() == Some(crate::scene::Builtin::TimeSensor) {
                    crate::scene::edit::set_field(&mut scene, id, "startTime", crate::scene::FieldValue::Time(0.0));
                    crate::scene::edit::set_field(&mut scene, id, "stopTime", crate::scene::FieldValue::Time(0.0));
                }
            }
            Ok(scene)
        }
    }
}
