//! Times to draw for playing a scene: a range at a frame rate, or a number of frames over the scene's
//! duration.

use crate::scene::Builtin;
use crate::scene::Scene;
use crate::scene::clock::Run;
use crate::scene::eval::EvalOptions;

/// From when the first clock starts to when the last one ends (a loop counted once round); `None`
/// when nothing in the scene moves.
pub fn span(scene: &Scene, clocks: &EvalOptions) -> Option<(f64, f64)> {
    scene
        .reachable()
        .into_iter()
        .filter(|id| scene.node(*id).builtin() == Some(Builtin::TimeSensor))
        .filter_map(|id| Run::of(scene, id, clocks))
        .map(|r| (r.start.max(0.0), if r.end.is_finite() { r.end } else { r.start.max(0.0) + r.cycle }))
        .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)))
}

/// The times of frames from `start` to `end` at `fps`, both ends included.
pub fn at_rate(start: f64, end: f64, fps: f64) -> Vec<f64> {
    let fps = if fps.is_finite() && fps > 0.0 { fps } else { 30.0 };
    let n = ((end - start).max(0.0) * fps).round() as usize;
    (0..=n.min(1_000_000)).map(|k| (start + k as f64 / fps).min(end)).collect()
}

/// `n` frames spread over `start` to `end`, both ends included (one frame: the start).
pub fn spread(start: f64, end: f64, n: usize) -> Vec<f64> {
    match n {
        0 => Vec::new(),
        1 => vec![start],
        _ => (0..n).map(|k| start + (end - start) * k as f64 / (n - 1) as f64).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_span_covers_every_clock() {
        let p = crate::vrml::read_str(
            "#VRML V2.0 utf8\nDEF A TimeSensor { cycleInterval 2 startTime 1 }\n\
             DEF B TimeSensor { cycleInterval 3 loop TRUE }\nDEF C TimeSensor { enabled FALSE cycleInterval 99 }",
        )
        .unwrap();
        assert_eq!(span(&p.scene, &EvalOptions::default()), Some((0.0, 3.0)));
        let still = crate::vrml::read_str("#VRML V2.0 utf8\nGroup {}").unwrap();
        assert_eq!(span(&still.scene, &EvalOptions::default()), None);
    }

    #[test]
    fn frames_include_both_ends() {
        assert_eq!(at_rate(0.0, 1.0, 4.0), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(spread(0.0, 2.0, 3), vec![0.0, 1.0, 2.0]);
        assert_eq!(spread(5.0, 9.0, 1), vec![5.0]);
    }
}
