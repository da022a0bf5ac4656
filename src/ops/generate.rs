//! The VRML text generator (the paper's Fig. 11(b)): a scene result as a VRML97 file any browser plays,
//! its PROTOs, nodes, ROUTEs, and its motions each on a clock of its own over the story's common period
//! (see [`crate::scene::clock`]), with what animdb knows of it beside them (see
//! [`crate::scene::carry`]), so that the file comes back as it was.

use crate::scene::Scene;
use crate::scene::carry::{self, Carried, Described};

/// The VRML97 text of a scene result, its motions' own clocks carried in the file.
pub fn vrml(scene: &Scene) -> String {
    vrml_describing(scene, Vec::new(), Vec::new())
}

/// [`vrml`] with what the library knows of the scene's objects and its attributes' weights.
pub fn vrml_describing(scene: &Scene, objects: Vec<Described>, weights: Vec<(String, f64)>) -> String {
    let (mut out, timings) = crate::scene::clock::playable(scene);
    carry::embed(&mut out, &Carried { timings, objects, weights });
    crate::vrml::write(&out)
}

/// The VRML97 text of scene `name` as animdb writes files: playable in any browser, with what the
/// library knows of its objects carried beside, and `extra` (what a session knows of what it made)
/// for the names it gives.
pub fn file_text(
    store: &dyn crate::db::Store,
    name: &str,
    scene: &Scene,
    extra: &crate::db::export::Extra,
) -> crate::db::Result<String> {
    let objects = crate::db::export::describe(store, name, scene, extra)?;
    Ok(vrml_describing(scene, objects, store.weights()?))
}
