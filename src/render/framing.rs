//! What the camera is fitted to: the box around what matters in a scene over a playback, not around
//! everything. A ball kicked far away, a light or a lone prop out at the horizon would shrink the rest to
//! a speck; a thing that stands apart from the others on its own, smaller than the gap, is left out.

use crate::scene::Scene;
use crate::scene::bounds::{Bounds, bounds};
use crate::scene::eval::{EvalOptions, Prepared};
use crate::scene::math::Vec3;

fn union(a: Option<Bounds>, b: Bounds) -> Option<Bounds> {
    Some(match a {
        None => b,
        Some(a) => Bounds { min: a.min.inf(&b.min), max: a.max.sup(&b.max) },
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// The box the camera should frame for `scene` at `times`: each top-level thing's box over all the
/// times, then without the things whose box lies further from the others' middle than four times the
/// spread of the rest (with three or more things to judge by).
pub fn framed(scene: &Scene, times: &[f64]) -> Option<Bounds> {
    let prepared = Prepared::new(scene);
    let mut things: Vec<Option<Bounds>> = Vec::new();
    for &t in times {
        let ev = prepared.evaluate(t, &EvalOptions::default());
        let pl = ev.placements();
        let roots = pl.iter().enumerate().filter(|(_, p)| p.parent.is_none()).map(|(k, _)| k);
        for (i, k) in roots.enumerate() {
            if things.len() <= i {
                things.push(None);
            }
            if let Some(b) = bounds(&ev, &pl, Some(k)) {
                things[i] = union(things[i], b);
            }
        }
    }
    let boxes: Vec<Bounds> = things.into_iter().flatten().collect();
    if boxes.len() < 3 {
        return boxes.into_iter().fold(None, union);
    }
    let centres: Vec<Vec3> = boxes.iter().map(Bounds::center).collect();
    let middle = Vec3::new(
        median(centres.iter().map(|c| c.x).collect()),
        median(centres.iter().map(|c| c.y).collect()),
        median(centres.iter().map(|c| c.z).collect()),
    );
    let spread = median(boxes.iter().map(|b| (b.center() - middle).norm() + b.size().norm() / 2.0).collect());
    let kept = boxes.iter().filter(|b| {
        let gap = (b.center() - middle).norm();
        gap <= 4.0 * spread.max(1e-3) || b.size().norm() >= gap
    });
    kept.copied().fold(None, union).or_else(|| boxes.into_iter().fold(None, union))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene(text: &str) -> Scene {
        crate::vrml::read_str(text).unwrap().scene
    }

    #[test]
    fn a_lone_far_thing_is_left_out_and_a_big_one_is_not() {
        let near = "Transform { children Shape { geometry Box { size 1 1 1 } } }\n\
                    Transform { translation 2 0 0 children Shape { geometry Box { size 1 1 1 } } }\n\
                    Transform { translation 0 0 2 children Shape { geometry Box { size 1 1 1 } } }\n";
        let ball = "Transform { translation 40 0 0 children Shape { geometry Sphere { radius 0.1 } } }\n";
        let b = framed(&scene(&format!("#VRML V2.0 utf8\n{near}{ball}")), &[0.0]).unwrap();
        assert!(b.max.x < 3.0, "{b:?}");
        let wall = "Transform { translation 40 0 0 children Shape { geometry Box { size 80 2 1 } } }\n";
        let b = framed(&scene(&format!("#VRML V2.0 utf8\n{near}{wall}")), &[0.0]).unwrap();
        assert!(b.max.x > 79.0, "{b:?}");
        // Two things: nothing to judge an outlier by.
        let two = "Transform { children Shape { geometry Box {} } }\n".to_string() + ball;
        assert!(framed(&scene(&format!("#VRML V2.0 utf8\n{two}")), &[0.0]).unwrap().max.x > 40.0);
    }
}
