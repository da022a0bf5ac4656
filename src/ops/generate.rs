//! The VRML text generator (the paper's Fig. 11(b)): a scene result as a VRML97 file any browser plays,
//! its PROTOs, nodes, ROUTEs, and its motions on one master clock (see [`crate::scene::clock`]).

use crate::scene::Scene;

/// The VRML97 text of a scene result, all its timed motions on one master clock.
pub fn vrml(scene: &Scene) -> String {
    crate::vrml::write(&crate::scene::clock::one_clock(scene))
}
