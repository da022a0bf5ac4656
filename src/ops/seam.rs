//! Where a motion that travels (a roll, a walk) is joined, repeated or ended, its velocity carries:
//! a browser plays positions between keys at its display's rate, and a seam that is exact in position
//! but not in speed shows as a kick from nowhere, a ball that stops dead. The rules (LANGUAGE.md,
//! "Seams"): a travelling motion that a window cuts comes to rest over its last stretch; DUPLICATE
//! blends one play's speed into the next over a few frames, as an NLA blends strips, and a play that
//! came to rest goes on at the speed its rest began from but the last; a translation JOINed to a motion
//! that travels grows as the motion goes.

use crate::scene::eval::interpolate;
use crate::scene::motion::{Channel, Motion};
use crate::scene::{Builtin, FieldValue, NodeId, Scene};

/// The display rate at which speeds are read (per second), as the lint plays motions.
pub const RATE: f64 = 120.0;

/// A motion slower than this along the ground at a cut is not moving there (m/s).
pub const MOVING: f64 = 0.05;

/// The longest stretch over which a cut travelling motion comes to rest (seconds), and the largest
/// share of what plays it may take.
pub const REST: f64 = 0.5;
pub const REST_SHARE: f64 = 0.25;

/// Half the stretch over which DUPLICATE blends one play's velocity into the next (seconds; at most a
/// quarter of a play).
pub const BLEND: f64 = 0.1;

/// The channel that moves the motion's object or figure through the world: the position keys of a
/// translation.
pub fn travel(m: &Motion) -> Option<&Channel> {
    m.channels
        .iter()
        .find(|c| c.kind == Builtin::PositionInterpolator && c.targets.iter().any(|t| t.field == "translation"))
}

/// A translation channel's keys and values, read once.
#[derive(Debug, Clone)]
pub struct Path {
    keys: Vec<f64>,
    values: Vec<[f64; 3]>,
}

impl Path {
    pub fn of(scene: &Scene, id: NodeId) -> Option<Path> {
        let keys: Vec<f64> = scene.field_value(id, "key")?.as_floats()?.into_iter().map(|k| k as f64).collect();
        let values: Vec<[f64; 3]> = match scene.field_value(id, "keyValue").as_deref() {
            Some(FieldValue::MVec3f(v)) => v.iter().map(|p| [p[0] as f64, p[1] as f64, p[2] as f64]).collect(),
            _ => return None,
        };
        (keys.len() >= 2 && values.len() >= keys.len()).then_some(Path { keys, values })
    }

    /// The position at fraction `f` (held before the first key and after the last).
    pub fn at(&self, f: f64) -> [f64; 3] {
        let k = self.keys.partition_point(|x| *x <= f);
        if k == 0 {
            return self.values[0];
        }
        if k >= self.keys.len() {
            return self.values[self.keys.len() - 1];
        }
        let (a, b) = (self.keys[k - 1], self.keys[k]);
        let w = if b > a { (f - a) / (b - a) } else { 1.0 };
        let (p, q) = (self.values[k - 1], self.values[k]);
        [p[0] + (q[0] - p[0]) * w, p[1] + (q[1] - p[1]) * w, p[2] + (q[2] - p[2]) * w]
    }

    /// The velocity at fraction `f`, per unit of fraction, over the step `step` before it (after it at
    /// the start).
    pub fn velocity(&self, f: f64, step: f64) -> [f64; 3] {
        let (a, b) = if f - step < 0.0 { (0.0, step.min(1.0)) } else { (f - step, f) };
        let (p, q) = (self.at(a), self.at(b));
        let d = (b - a).max(1e-12);
        [(q[0] - p[0]) / d, (q[1] - p[1]) / d, (q[2] - p[2]) / d]
    }

    /// How far along the ground it has gone by fraction `f`: the path is straight between its keys,
    /// so this is the sum of its level lengths up to `f`.
    fn ground(&self, f: f64) -> f64 {
        let level = |p: [f64; 3], q: [f64; 3]| ((q[0] - p[0]).powi(2) + (q[2] - p[2]).powi(2)).sqrt();
        let mut d = 0.0;
        for k in 1..self.keys.len() {
            if self.keys[k - 1] >= f {
                break;
            }
            let end = self.keys[k].min(f);
            d += level(self.values[k - 1], self.at(end));
        }
        d
    }
}

fn horizontal(v: [f64; 3]) -> f64 {
    (v[0] * v[0] + v[2] * v[2]).sqrt()
}

/// The motion's ground speed at its end (m/s): what a cut there would stop dead.
pub fn end_speed(scene: &Scene, m: &Motion) -> f64 {
    let Some(path) = travel(m).and_then(|c| Path::of(scene, c.interpolator)) else { return 0.0 };
    let step = 1.0 / (RATE * m.duration.max(1e-9));
    horizontal(path.velocity(1.0, step)) / m.duration.max(1e-9)
}

/// The old fraction a motion brought to rest over its last `share` shows at new fraction `g`: as it
/// was up to the rest, then slowing at an even rate to a stop (the speed falls linearly to nothing).
pub fn resting(g: f64, share: f64) -> f64 {
    let a = 1.0 - share;
    if g <= a || share <= 0.0 {
        return g;
    }
    let x = ((g - a) / share).min(1.0);
    a + share * (x - x * x / 2.0)
}

/// Where a play that comes to rest at its end began to: the fraction its rest starts at, read off
/// the ground speed (falling evenly to nothing over its last stretch, as [`resting`] leaves it).
/// `None` for a play that ends moving, or that slows only as it always did.
pub fn rest_start(path: &Path, duration: f64) -> Option<f64> {
    let step = 1.0 / (RATE * duration.max(1e-9));
    let n = (1.0 / step).floor() as usize;
    // Speeds back from the end, one display step apart.
    let speed: Vec<f64> = (0..n).map(|i| horizontal(path.velocity(1.0 - i as f64 * step, step))).collect();
    let top = speed.iter().copied().fold(0.0, f64::max);
    if top <= 0.0 || speed[0] > 0.05 * top {
        return None;
    }
    // The longest stretch back from the end over which the speed is a straight line down to nothing.
    let mut best = None;
    for j in 3..n / 2 {
        let sj = speed[j];
        if sj < 0.2 * top {
            continue;
        }
        let fits = (0..j).all(|i| (speed[i] - sj * i as f64 / j as f64).abs() <= 0.06 * sj);
        if fits {
            best = Some(j);
        } else if best.is_some() {
            break;
        }
    }
    best.map(|j| 1.0 - j as f64 * step)
}

/// Weights of a translation added over fractions `a` to `b` of a motion (0 before, 1 after): as the
/// motion's own ground distance grows where it travels (the roll slows, so does what is added), else
/// evenly, eased in and out over at most a quarter of the window so that it neither jumps off nor
/// stops dead.
pub fn progress(path: Option<&Path>, a: f64, b: f64, duration: f64) -> impl Fn(f64) -> f64 {
    let travelled = path.map(|p| (p.clone(), p.ground(a), p.ground(b)));
    let by_ground = travelled.filter(|(_, d0, d1)| d1 - d0 > 0.01);
    let ease = ((b - a) * REST_SHARE).min(REST / duration.max(1e-9)).max(0.0);
    move |f: f64| {
        if b <= a {
            return if f >= b { 1.0 } else { 0.0 };
        }
        let f = f.clamp(a, b);
        match &by_ground {
            Some((p, d0, d1)) => ((p.ground(f) - d0) / (d1 - d0)).clamp(0.0, 1.0),
            None => eased(f - a, b - a, ease),
        }
    }
}

/// The share of `span` covered at `x` by a move at even speed that speeds up over its first `ease`
/// and slows over its last (a trapezoid of speed).
fn eased(x: f64, span: f64, ease: f64) -> f64 {
    let e = ease.min(span / 2.0);
    if e <= 0.0 {
        return (x / span).clamp(0.0, 1.0);
    }
    let v = 1.0 / (span - e);
    let d = if x < e {
        v * x * x / (2.0 * e)
    } else if x <= span - e {
        v * (x - e / 2.0)
    } else {
        let y = span - x;
        1.0 - v * y * y / (2.0 * e)
    };
    d.clamp(0.0, 1.0)
}

/// The smooth step from 0 to 1 over 0..1: no speed at either end.
pub fn smooth(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// The positions of `n` plays of a travelling path in a row, at new fractions `keys` (of the whole):
/// each play goes on from where the one before ended along the ground (heights are not added up: a
/// bounce repeats as a bounce). A play that slows (a roll) goes on at the speed the one before ended
/// at: its way along the ground is shortened in that ratio, as a roll slows on. A play that comes to
/// rest does so only the last time, the ones before going on at the speed their rest began from. And
/// over [`BLEND`] either side of each seam one play's velocity blends into the next's, so that what
/// is left of a difference (a turn, a bounce) does not jump.
pub fn repeated(path: &Path, duration: f64, n: usize, keys: &[f64]) -> Vec<[f32; 3]> {
    let step = 1.0 / (RATE * duration.max(1e-9));
    let rest = rest_start(path, duration);
    let start = path.at(0.0);
    // Within an inner play: the rest, where there is one, becomes going on at its first speed.
    let end_speed = match rest {
        Some(a) => path.velocity(a, step),
        None => path.velocity(1.0, step),
    };
    let start_speed = path.velocity(0.0, step);
    let inner = |u: f64| match rest {
        Some(a) if u > a => {
            let p = path.at(a);
            [0, 1, 2].map(|i| p[i] + end_speed[i] * (u - a))
        }
        _ => path.at(u),
    };
    let inner_end = inner(1.0);
    // Each play's scale along the ground, and where along it it starts.
    let (v0, v1) = (horizontal(start_speed), horizontal(end_speed));
    let slows = if v0 * step > 1e-9 && v1 * step > 1e-9 { (v1 / v0).clamp(0.25, 1.0) } else { 1.0 };
    let mut scale = vec![1.0f64; n];
    let mut origin = vec![[0.0f64; 3]; n];
    for r in 1..n {
        scale[r] = scale[r - 1] * slows;
        origin[r] =
            [0, 1, 2].map(|i| if i == 1 { 0.0 } else { origin[r - 1][i] + (inner_end[i] - start[i]) * scale[r - 1] });
    }
    let play = |r: usize, u: f64| {
        let own = if r + 1 < n { inner(u) } else { path.at(u) };
        [0, 1, 2].map(|i| if i == 1 { own[1] } else { start[i] + origin[r][i] + (own[i] - start[i]) * scale[r] })
    };
    let along = |v: [f64; 3], k: f64| [v[0] * k, v[1], v[2] * k];
    let h = (BLEND / duration.max(1e-9)).min(0.25);
    let nf = n as f64;
    keys.iter()
        .map(|g| {
            let x = (g * nf).clamp(0.0, nf);
            // The seam nearest, and where from it this is.
            let seam = x.round();
            let tau = x - seam;
            let p = if seam >= 1.0 && seam < nf && tau.abs() < h {
                let r = seam as usize - 1;
                // The play before, going on past its end at its end's velocity; the play after, come
                // from before its start at its start's velocity.
                let a = if tau <= 0.0 {
                    play(r, 1.0 + tau)
                } else {
                    let (e, v) = (play(r, 1.0), along(end_speed, scale[r]));
                    [0, 1, 2].map(|i| e[i] + v[i] * tau)
                };
                let b = if tau >= 0.0 {
                    play(r + 1, tau)
                } else {
                    let (s, v) = (play(r + 1, 0.0), along(start_speed, scale[r + 1]));
                    [0, 1, 2].map(|i| s[i] + v[i] * tau)
                };
                let w = smooth((tau + h) / (2.0 * h));
                [0, 1, 2].map(|i| a[i] + (b[i] - a[i]) * w)
            } else {
                // A play's boundary shows the end of the play before.
                let r = if x - x.floor() < 1e-9 && x >= 1.0 { x as usize - 1 } else { x.floor() as usize };
                let r = r.min(n - 1);
                play(r, x - r as f64)
            };
            [p[0] as f32, p[1] as f32, p[2] as f32]
        })
        .collect()
}

/// The new fractions [`repeated`] needs beside each play's own keys: enough across each seam's blend
/// and at a rest turned into going on for the curve to be followed.
pub fn seam_keys(path: &Path, duration: f64, n: usize) -> Vec<f64> {
    let h = (BLEND / duration.max(1e-9)).min(0.25);
    let rest = rest_start(path, duration);
    let nf = n as f64;
    let mut out = Vec::new();
    for s in 1..n {
        for i in 0..=SEAM_STEPS {
            out.push((s as f64 - h + 2.0 * h * i as f64 / SEAM_STEPS as f64) / nf);
        }
        if let Some(a) = rest {
            out.push((s as f64 - 1.0 + a) / nf);
        }
    }
    out
}

/// Keys across one seam's blend.
const SEAM_STEPS: usize = 12;

/// Rewrites every channel of `m` so that the motion comes to rest over its last `share` (see
/// [`resting`]), with keys enough over that stretch to follow the slowing.
pub fn come_to_rest(scene: &mut Scene, m: &Motion, share: f64) {
    let a = 1.0 - share;
    for c in &m.channels {
        let Some(keys) = scene.field_value(c.interpolator, "key").and_then(|v| v.as_floats()) else { continue };
        let mut fr: Vec<f64> = keys.into_iter().map(|k| k as f64).filter(|k| *k < a).collect();
        fr.extend((0..=REST_STEPS).map(|i| a + share * i as f64 / REST_STEPS as f64));
        fr.dedup_by(|x, y| (*x - *y).abs() < 1e-9);
        let (Some(key), Some(value)) =
            (scene.field_value(c.interpolator, "key"), scene.field_value(c.interpolator, "keyValue"))
        else {
            continue;
        };
        let vals: Vec<FieldValue> =
            fr.iter().filter_map(|g| interpolate(c.kind, &key, &value, resting(*g, share))).collect();
        if vals.len() != fr.len() {
            continue;
        }
        let kv = super::timing::key_values(c.kind, vals);
        let mut node = scene.node_mut(c.interpolator);
        super::timing::set(&mut node, "key", FieldValue::MFloat(fr.iter().map(|k| *k as f32).collect()));
        super::timing::set(&mut node, "keyValue", kv);
    }
}

/// Keys over a rest.
const REST_STEPS: usize = 16;

#[cfg(test)]
mod tests {
    use super::*;

    fn path(points: &[(f64, [f64; 3])]) -> Path {
        Path { keys: points.iter().map(|p| p.0).collect(), values: points.iter().map(|p| p.1).collect() }
    }

    #[test]
    fn a_rest_slows_evenly_to_a_stop_and_is_found_again() {
        // A roll at an even 1 m/s over 2 s, brought to rest over its last quarter.
        let p = path(&[(0.0, [0.0; 3]), (1.0, [2.0, 0.0, 0.0])]);
        let fr: Vec<f64> = (0..=400).map(|i| i as f64 / 400.0).collect();
        let rested = path(&fr.iter().map(|g| (*g, p.at(resting(*g, 0.25)))).collect::<Vec<_>>());
        let step = 1.0 / (RATE * 2.0);
        assert!(horizontal(rested.velocity(1.0, step)) / 2.0 < 0.02, "it stops");
        assert!((horizontal(rested.velocity(0.5, step)) / 2.0 - 1.0).abs() < 1e-6, "as it went before");
        let a = rest_start(&rested, 2.0).expect("the rest is found");
        assert!((a - 0.75).abs() < 0.03, "{a}");
        assert_eq!(rest_start(&p, 2.0), None, "a roll that ends moving has no rest");
    }

    #[test]
    fn repeated_plays_carry_their_speed_across_the_seams() {
        // A roll slowing from 3 to 2 m/s over its 1 s (x = 3t - t²/2), played twice.
        let fr: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let p = path(&fr.iter().map(|t| (*t, [3.0 * t - t * t / 2.0, 0.1, 0.0])).collect::<Vec<_>>());
        let keys: Vec<f64> = (0..=480).map(|i| i as f64 / 480.0).collect();
        let out = repeated(&p, 1.0, 2, &keys);
        let speeds: Vec<f64> = out.windows(2).map(|w| (w[1][0] - w[0][0]) as f64 * 240.0).collect();
        let worst = speeds.windows(2).map(|s| (s[1] - s[0]).abs()).fold(0.0, f64::max);
        assert!(worst < 0.1, "the speed steps by {worst} m/s between frames");
        // The second play goes on from 2 m/s, two thirds as fast: 2.5 m and two thirds of it again.
        assert!((out[480][0] as f64 - 2.5 * (1.0 + 2.0 / 3.0)).abs() < 0.05, "{:?}", out[480]);
        assert!(speeds.iter().skip(1).all(|v| *v <= speeds[0] + 1e-3), "it never speeds up again");
        assert!(out.iter().all(|q| (q[1] - 0.1).abs() < 1e-6), "heights are not added up");
    }

    #[test]
    fn a_translation_grows_as_the_motion_travels_and_else_eases() {
        let fr: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        let p = path(&fr.iter().map(|t| (*t, [3.0 * t - t * t / 2.0, 0.0, 0.0])).collect::<Vec<_>>());
        let w = progress(Some(&p), 0.0, 1.0, 1.0);
        assert!((w(0.5) - p.at(0.5)[0] / 2.5).abs() < 1e-3);
        let still = path(&[(0.0, [0.0; 3]), (1.0, [0.0; 3])]);
        let w = progress(Some(&still), 0.0, 1.0, 4.0);
        assert_eq!((w(0.0), w(1.0)), (0.0, 1.0));
        assert!((w(0.5) - 0.5).abs() < 1e-9);
        assert!(w(0.01) < 0.01 / 2.0, "it starts slowly: {}", w(0.01));
    }
}
