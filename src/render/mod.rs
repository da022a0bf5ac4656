//! The wireframe preview: a scene at time t through a camera, drawn with tiny-skia, and encoded for a
//! terminal as sixel, braille or half blocks.
//!
//! [`Preview`] is made once for a scene and then asked for frames: the scene's clocks, ROUTEs and every
//! geometry's edges are found once, so a frame costs one evaluation, a projection and the drawing.

pub mod camera;
pub mod cells;
pub mod framing;
pub mod playback;
pub mod png;
pub mod raster;
pub mod sixel;
pub mod terminal;
pub mod wire;

use tiny_skia::Pixmap;

use crate::scene::NodeId;
use crate::scene::Scene;
use crate::scene::bounds::Bounds;
use crate::scene::eval::{EvalOptions, Prepared};
use crate::scene::math::Vec3;
use crate::theme::PreviewColors;
use camera::Camera;
use raster::{Indexed, Palette, Style};
use wire::{Shapes, Wire};

/// What a frame shows besides the scene.
#[derive(Debug, Clone, Default)]
pub struct Layers {
    /// Drawn in the selection's ink, with all below it.
    pub selected: Option<NodeId>,
    /// A ground grid around what is drawn.
    pub grid: bool,
    /// The world axes at the origin.
    pub axes: bool,
    /// What the grid and axes are sized for (by default what the frame draws); playback gives the box of
    /// all its frames, so that the grid stays put while things move.
    pub extent: Option<Bounds>,
    /// IK targets.
    pub targets: Vec<Vec3>,
    /// Another wire drawn first in the ghost's ink (the original motion beside the edited one).
    pub ghost: Option<Wire>,
    /// Paths drawn as lines through their points: where an end effector goes over a motion, in the
    /// ghost's ink before an edit and the target's after.
    pub trails: Vec<(Vec<Vec3>, wire::Ink)>,
    /// Which clocks run (a motion played alone, in the Motion Adjustment view).
    pub clocks: EvalOptions,
}

impl Layers {
    /// The scene with a grid and axes, as the views and the CLI show it.
    pub fn standard() -> Layers {
        Layers { grid: true, axes: true, ..Layers::default() }
    }
}

/// The nodes from the top-level one down to placement `k`, as its parents give them.
fn chain_to(placed: &[crate::scene::eval::Placement], k: usize) -> Vec<NodeId> {
    let mut chain = vec![placed[k].node];
    let mut at = placed[k].parent;
    while let Some(p) = at {
        chain.push(placed[p].node);
        at = placed[p].parent;
    }
    chain.reverse();
    chain
}

/// A scene made ready for drawing many frames.
pub struct Preview<'s> {
    scene: &'s Scene,
    prepared: Prepared<'s>,
    shapes: Shapes<'s>,
    pub palette: Palette,
    pub style: Style,
}

impl<'s> Preview<'s> {
    pub fn new(scene: &'s Scene, colors: &PreviewColors) -> Preview<'s> {
        Preview {
            scene,
            prepared: Prepared::new(scene),
            shapes: Shapes::new(scene),
            palette: Palette::new(colors),
            style: Style::default(),
        }
    }

    pub fn scene(&self) -> &'s Scene {
        self.scene
    }

    /// The scene's own lines at time `t`: shapes, bones and joints (no grid, axes, targets or ghost).
    pub fn scene_wire(&self, t: f64, layers: &Layers) -> Wire {
        let ev = self.prepared.evaluate(t, &layers.clocks);
        self.shapes.wire(&ev, &ev.placements(), layers.selected)
    }

    /// Everything a frame at time `t` draws.
    pub fn wire(&self, t: f64, layers: &Layers) -> Wire {
        let scene = self.scene_wire(t, layers);
        let mut w = Wire::default();
        let around = layers.extent.or_else(|| scene.bounds()).or_else(|| layers.ghost.as_ref().and_then(Wire::bounds));
        if layers.grid {
            w.grid(&around.unwrap_or(Bounds { min: Vec3::new(-1.0, 0.0, -1.0), max: Vec3::new(1.0, 0.0, 1.0) }));
        }
        if layers.axes {
            w.axes(axes_length(around.as_ref()));
        }
        if let Some(g) = &layers.ghost {
            w.extend(&g.clone().ghosted());
        }
        w.extend(&scene);
        let size = around.map(|b| b.size().norm() * 0.03).unwrap_or(0.05).clamp(0.02, 0.5);
        for (path, ink) in &layers.trails {
            for pair in path.windows(2) {
                w.line(pair[0], pair[1], *ink);
            }
        }
        for t in &layers.targets {
            w.target(*t, size);
        }
        w
    }

    /// Where `node` is at each of `times`: a joint's centre, any other node's origin, in the world (the
    /// origin where the node is not placed). For [`Layers::trails`].
    pub fn path_of(&self, node: NodeId, times: &[f64], clocks: &EvalOptions) -> Vec<Vec3> {
        // Where a node is depends only on what is above it: only the top-level nodes holding it are
        // placed (all of them where none does, as for a node of a PROTO's body).
        let all = self.scene.roots();
        let holding: Vec<NodeId> =
            all.iter().copied().filter(|r| crate::scene::edit::subtree(self.scene, *r).contains(&node)).collect();
        let roots = if holding.is_empty() { all } else { holding };
        let placed_at = |ev: &crate::scene::eval::Evaluation| {
            let placed = ev.placements_from(&roots);
            placed.iter().position(|p| p.node == node).map(|k| (placed[k].clone(), chain_to(&placed, k)))
        };
        // The nodes above it, found once: then each instant needs only their transforms, unless one
        // of them chooses what it places.
        let Some((_, chain)) = times.first().and_then(|t| placed_at(&self.prepared.evaluate(*t, clocks))) else {
            return vec![Vec3::zeros(); times.len()];
        };
        times
            .iter()
            .map(|t| {
                let ev = self.prepared.evaluate(*t, clocks);
                match ev.placed_along(&chain) {
                    Some(p) => ev.position(&p),
                    None => placed_at(&ev).map(|(p, _)| ev.position(&p)).unwrap_or_else(Vec3::zeros),
                }
            })
            .collect()
    }

    /// The box around the scene's own lines at time `t` (for fitting the camera).
    pub fn bounds(&self, t: f64, layers: &Layers) -> Option<Bounds> {
        self.scene_wire(t, layers).bounds()
    }

    /// The box around the selected node and what is below it at time `t` (for fitting the camera to
    /// the selection); `None` without a selection or when it draws nothing.
    pub fn selection_bounds(&self, t: f64, layers: &Layers) -> Option<Bounds> {
        layers.selected?;
        self.scene_wire(t, layers).bounds_of(wire::Ink::Selected)
    }

    /// A frame drawn onto `pixmap`.
    pub fn draw(&self, t: f64, camera: &Camera, layers: &Layers, pixmap: &mut Pixmap) {
        let w = self.wire(t, layers);
        raster::draw(&w, &camera.projector(pixmap.width(), pixmap.height()), &self.palette, self.style, pixmap);
    }

    /// A frame as a new `width` × `height` picture (each side from 1 to [`MAX_SIDE`] pixels).
    pub fn pixmap(&self, t: f64, camera: &Camera, layers: &Layers, width: u32, height: u32) -> Pixmap {
        let side = |n: u32| n.clamp(1, MAX_SIDE);
        let mut p = Pixmap::new(side(width), side(height)).expect("a picture of at most MAX_SIDE a side");
        self.draw(t, camera, layers, &mut p);
        p
    }

    /// A frame as palette indices, for the terminal encoders.
    pub fn indexed(&self, t: f64, camera: &Camera, layers: &Layers, width: u32, height: u32) -> Indexed {
        Indexed::of(&self.pixmap(t, camera, layers, width, height), &self.palette)
    }
}

/// The longest side of a picture: 8192 pixels (256 MiB of RGBA at most).
pub const MAX_SIDE: u32 = 8192;

/// Axes a fifth of the scene's size, at least 10 cm.
fn axes_length(b: Option<&Bounds>) -> f64 {
    b.map(|b| b.size().norm() / 5.0).unwrap_or(1.0).max(0.1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_along_the_nodes_above_is_the_path_the_whole_scene_places() {
        for (_, scene) in [crate::sample::scenes::maggie_on_sofa(), crate::sample::scenes::dog_kicking()] {
            path_matches_placement(&scene);
        }
    }

    fn path_matches_placement(scene: &Scene) {
        let scene = scene.clone();
        let preview = Preview::new(&scene, &crate::theme::Theme::default().preview);
        let times: Vec<f64> = (0..12).map(|k| k as f64 * 0.37).collect();
        let joints: Vec<NodeId> = scene
            .reachable()
            .into_iter()
            .filter(|id| scene.node(*id).hanim() == Some(crate::scene::hanim::HAnim::Joint))
            .collect();
        assert!(joints.len() > 10);
        // The sample's joints are placed by the transforms above them alone (no PROTO between).
        let ev = crate::scene::eval::evaluate(&scene, 0.0, &EvalOptions::default());
        let placed = ev.placements();
        let k = placed.iter().position(|p| p.node == joints[joints.len() - 1]).unwrap();
        assert!(ev.placed_along(&chain_to(&placed, k)).is_some());
        for &j in &joints {
            let fast = preview.path_of(j, &times, &EvalOptions::default());
            for (t, got) in times.iter().zip(fast) {
                let ev = crate::scene::eval::evaluate(&scene, *t, &EvalOptions::default());
                let placed = ev.placements();
                let want = placed.iter().find(|p| p.node == j).map(|p| ev.position(p)).unwrap();
                assert!((got - want).norm() < 1e-9, "joint {j:?} at {t}: {got} vs {want}");
            }
        }
    }
}
