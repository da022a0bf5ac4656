//! Times to draw for playing a scene: a range at a frame rate, a number of frames over the scene's
//! duration, and the clock of a play button.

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

/// The clock of a play button: the time shown, advanced by the wall clock while playing, in steps of a
/// frame, from `start` to `end` and round again (or stopping at the end).
#[derive(Debug, Clone, PartialEq)]
pub struct Player {
    pub start: f64,
    pub end: f64,
    pub fps: f64,
    pub looping: bool,
    playing: bool,
    /// The time shown.
    t: f64,
    /// Wall-clock time not yet made into whole frames.
    pending: f64,
}

impl Player {
    pub fn new(start: f64, end: f64, fps: f64) -> Player {
        let fps = if fps.is_finite() && fps > 0.0 { fps } else { 30.0 };
        let (start, end) = if end >= start { (start, end) } else { (end, start) };
        Player { start, end, fps, looping: true, playing: false, t: start, pending: 0.0 }
    }

    pub fn time(&self) -> f64 {
        self.t
    }

    pub fn playing(&self) -> bool {
        self.playing
    }

    /// Play or pause; playing from the end starts again from the start.
    pub fn toggle(&mut self) {
        self.playing = !self.playing;
        if self.playing && self.t >= self.end {
            self.t = self.start;
        }
        self.pending = 0.0;
    }

    /// Shows time `t` (kept within the range), paused where it was or playing on from there.
    pub fn seek(&mut self, t: f64) {
        if t.is_finite() {
            self.t = t.clamp(self.start, self.end);
        }
        self.pending = 0.0;
    }

    /// One frame forward (or back, with a negative count), pausing.
    pub fn step(&mut self, frames: i64) {
        self.playing = false;
        let k = ((self.t - self.start) * self.fps).round() + frames as f64;
        self.seek(self.start + k / self.fps);
    }

    /// `elapsed` seconds of wall clock have passed: the new time to show when a frame is due, else
    /// `None` (paused, or less than a frame has passed).
    pub fn tick(&mut self, elapsed: f64) -> Option<f64> {
        if !(self.playing && elapsed.is_finite() && elapsed > 0.0) {
            return None;
        }
        self.pending += elapsed;
        let frames = (self.pending * self.fps).floor();
        if frames < 1.0 {
            return None;
        }
        self.pending -= frames / self.fps;
        let length = self.end - self.start;
        let mut t = self.t + frames / self.fps;
        if t > self.end {
            if self.looping && length > 0.0 {
                t = self.start + (t - self.start) % length;
            } else {
                t = self.end;
                self.playing = false;
            }
        }
        self.t = t;
        Some(t)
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
    fn the_player_advances_by_whole_frames_and_loops() {
        let mut p = Player::new(0.0, 1.0, 10.0);
        assert_eq!(p.tick(0.5), None, "paused");
        p.toggle();
        assert_eq!(p.tick(0.05), None, "half a frame");
        assert_eq!(p.tick(0.05), Some(0.1));
        let t = p.tick(0.25).unwrap();
        assert!((t - 0.3).abs() < 1e-9, "{t}");
        let t = p.tick(0.8).unwrap();
        assert!((t - 0.1).abs() < 1e-9, "round again: {t}");
        p.looping = false;
        assert_eq!(p.tick(5.0), Some(1.0));
        assert!(!p.playing(), "stopped at the end");
        p.toggle();
        assert_eq!(p.time(), 0.0, "playing from the end starts again");
        p.step(3);
        assert!(!p.playing() && (p.time() - 0.3).abs() < 1e-9);
        p.step(-10);
        assert_eq!(p.time(), 0.0);
        p.seek(7.0);
        assert_eq!(p.time(), 1.0);
        p.seek(f64::NAN);
        assert_eq!(p.time(), 1.0);
    }

    #[test]
    fn frames_include_both_ends() {
        assert_eq!(at_rate(0.0, 1.0, 4.0), vec![0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(spread(0.0, 2.0, 3), vec![0.0, 1.0, 2.0]);
        assert_eq!(spread(5.0, 9.0, 1), vec![5.0]);
    }
}
