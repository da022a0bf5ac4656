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

/// What a session knows of an object it made (by kind and the name the scene gives it): its
/// provenance, and defaults for what it has none of its own (the category of what it was made from).
/// `None` for what it did not make.
pub type Extra<'a> = dyn Fn(Kind, &str) -> Option<Vec<super::MetaEntry>> + 'a;

/// Adds `more` (what [`Extra`] gives) to an object's metadata `meta`: provenance replaces what the
/// version before had; any other key only where `meta` has none.
pub fn merge_extra(meta: &mut Vec<super::MetaEntry>, more: Vec<super::MetaEntry>) {
    if more.iter().any(|m| super::provenance::is_provenance(&m.key)) {
        meta.retain(|m| !super::provenance::is_provenance(&m.key));
    }
    for m in more {
        let provenance = super::provenance::is_provenance(&m.key);
        if provenance || !meta.iter().any(|e| e.key == m.key) {
            meta.push(m);
        }
    }
}

/// [`merge_extra`] for each object of a batch.
pub fn add_extra(batch: &mut [super::NewObject], extra: &Extra) {
    for o in batch {
        if let Some(more) = extra(o.kind, &o.name) {
            merge_extra(&mut o.meta, more);
        }
    }
}

/// One object of a scene as an import finds it: its kind, the name the scene gives it, and the DEF
/// name of the node it sits at.
pub type Found = (Kind, String, Option<String>);

/// The objects a scene named `scene_name` holds (itself, its models, its motions), as an import finds
/// them; a model also as the one node its root holds, where a catalogue may have named that instead
/// (the sample library's `dog` inside the scene's `dog_place`).
pub fn objects_of(scene_name: &str, scene: &Scene) -> Vec<(Found, Option<Found>)> {
    let def = |id: crate::scene::NodeId| scene.node(id).def.map(str::to_string);
    let mut out = vec![((Kind::Scene, scene_name.to_string(), None), None)];
    let roots = super::import::model_roots(scene);
    for (k, root) in roots.iter().enumerate() {
        let inner = match scene.children_of(*root).as_slice() {
            [only] if scene.node(*only).label().is_some() => {
                Some((Kind::Model, super::import::model_name(scene, *only, scene_name, k + 1), def(*only)))
            }
            _ => None,
        };
        out.push(((Kind::Model, super::import::model_name(scene, *root, scene_name, k + 1), def(*root)), inner));
    }
    out.extend(crate::scene::motion::motions(scene).into_iter().map(|m| ((Kind::Motion, m.name, def(m.sensor)), None)));
    out
}

/// What the library knows of each object of a scene, for the file that carries it: for a stored
/// scene, of the objects it holds where they sit (a model the sample library calls `bowling_ball` at
/// the node `ball`); else of the newest stored object of each name. Its own metadata and provenance,
/// and `extra` (what a session knows of what it made) for the names the scene gives.
pub fn describe(
    store: &dyn Store,
    scene_name: &str,
    scene: &Scene,
    extra: &Extra,
) -> Result<Vec<crate::scene::carry::Described>> {
    let stored_scene = store.find(Some(Kind::Scene), scene_name)?;
    let (children, placed) = match &stored_scene {
        Some(info) => {
            let src = store.source(info.id)?;
            (src.children, src.placed)
        }
        None => (Vec::new(), Vec::new()),
    };
    let mut out = Vec::new();
    let sits_at = |kind: Kind, def: &Option<String>| {
        def.as_ref().and_then(|d| {
            placed
                .iter()
                .filter(|(_, node)| node.as_deref() == Some(d.as_str()))
                .find_map(|(id, _)| children.iter().find(|c| c.id == *id && c.kind == kind))
        })
    };
    for (outer, inner) in objects_of(scene_name, scene) {
        // The model as the library placed it: at its root's node, else at the one node inside.
        let inner_at = inner.as_ref().and_then(|i| sits_at(i.0, &i.2));
        let (kind, found, at) = match (sits_at(outer.0, &outer.2), inner, inner_at) {
            (None, Some(inner), Some(at)) => (inner.0, inner.1, Some(at)),
            (at, _, _) => (outer.0, outer.1, at),
        };
        let info = match (kind, at) {
            (Kind::Scene, _) => stored_scene.clone(),
            (_, Some(child)) => Some(child.clone()),
            (_, None) => store.find(Some(kind), &found)?,
        };
        let name = info.as_ref().map(|i| i.name.clone()).unwrap_or_else(|| found.clone());
        let stored = match &info {
            Some(info) => store.meta(info.id)?,
            None => Vec::new(),
        };
        let mut own: Vec<super::MetaEntry> =
            stored.into_iter().filter(|m| m.origin == super::Origin::Own && m.key != "name").collect();
        if let Some(more) = extra(kind, &found) {
            merge_extra(&mut own, more);
        }
        let (sources, made_by) = super::provenance::read(&own);
        out.push(crate::scene::carry::Described {
            kind: kind.as_str().to_string(),
            stored_as: (name != found).then_some(name),
            name: found,
            meta: own
                .iter()
                .filter(|m| !super::provenance::is_provenance(&m.key))
                .map(|m| (m.key.clone(), m.text.clone()))
                .collect(),
            sources,
            made_by,
        });
    }
    Ok(out)
}
