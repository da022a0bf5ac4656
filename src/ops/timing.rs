//! The motion adjustments of the language on a motion's own keys: CROP (keep the first part), DUPLICATE
//! (play it several times in a row), CHANGE SPEED, PROJECT (keep a window). Each rewrites the
//! interpolators' keys and the TimeSensor's cycleInterval, sampling every channel where any had a key so
//! that nothing between keys is lost at a cut.

use crate::scene::eval::interpolate;
use crate::scene::motion::Motion;
use crate::scene::{Builtin, FieldValue, Node, NodeId, Scene};

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TimingError {
    #[error("CROP BY takes a percentage above 0 and at most 100, not {0}")]
    Crop(f64),
    #[error("DUPLICATE BY takes a whole number of plays from 1 to {MAX_PLAYS}, not {0}")]
    Duplicate(f64),
    #[error("CHANGE SPEED BY takes a factor above 0, not {0}")]
    Speed(f64),
    #[error("the window {0} s to {1} s is not inside the motion's 0 to {2} s")]
    Window(f64, f64, f64),
    #[error("the result would have {0} keys, more than the {max} a motion may have", max = super::limits::MAX_KEYS)]
    TooManyKeys(usize),
}

pub(super) fn set(node: &mut Node, name: &str, v: FieldValue) {
    match node.fields.iter_mut().find(|f| f.name == name) {
        Some(f) => f.value = v,
        None => node.push_field(crate::scene::Field::new(name, v)),
    }
}

/// Makes the motion last `d` seconds. A window it plays in (USE … WHEN: a stopTime after its
/// startTime) keeps its start and is scaled with the motion: the window says when the motion plays as
/// timed when it was used, so that a later CHANGE SPEED, DUPLICATE or CROP shows in it rather than
/// being cut off at the window's old end.
fn set_duration(scene: &mut Scene, m: &Motion, d: f64) {
    let time = |scene: &Scene, name: &str| scene.field_value(m.sensor, name).and_then(|v| v.as_f64());
    let (start, stop) = (time(scene, "startTime").unwrap_or(0.0), time(scene, "stopTime").unwrap_or(0.0));
    if stop > start && m.duration > 0.0 {
        let stop = start + (stop - start) * d / m.duration;
        set(&mut scene.node_mut(m.sensor), "stopTime", FieldValue::Time(stop));
    }
    set(&mut scene.node_mut(m.sensor), "cycleInterval", FieldValue::Time(d));
}

/// The value of an interpolator at fraction `f` of its own keys.
fn sample(scene: &Scene, id: NodeId, kind: Builtin, f: f64) -> Option<FieldValue> {
    interpolate(kind, &*scene.field_value(id, "key")?, &*scene.field_value(id, "keyValue")?, f)
}

/// A keyValue list from sampled values (all of one interpolator's type).
pub(super) fn key_values(kind: Builtin, vals: Vec<FieldValue>) -> FieldValue {
    match kind {
        Builtin::OrientationInterpolator => {
            FieldValue::MRotation(vals.into_iter().filter_map(|v| v.as_rotation()).collect())
        }
        Builtin::ScalarInterpolator => {
            FieldValue::MFloat(vals.into_iter().filter_map(|v| v.as_f64().map(|x| x as f32)).collect())
        }
        Builtin::ColorInterpolator => FieldValue::MColor(vals.into_iter().filter_map(|v| v.as_vec3()).collect()),
        Builtin::CoordinateInterpolator | Builtin::NormalInterpolator => FieldValue::MVec3f(
            vals.into_iter()
                .flat_map(|v| match v {
                    FieldValue::MVec3f(p) => p,
                    _ => Vec::new(),
                })
                .collect(),
        ),
        _ => FieldValue::MVec3f(vals.into_iter().filter_map(|v| v.as_vec3()).collect()),
    }
}

/// Rewrites every channel of `m` so that new fraction `g` shows what old fraction `old(g)` showed, at the
/// new fractions `keys`.
fn remap(scene: &mut Scene, m: &Motion, keys: &[f64], old: impl Fn(f64) -> f64) {
    for c in &m.channels {
        let vals: Vec<FieldValue> =
            keys.iter().filter_map(|g| sample(scene, c.interpolator, c.kind, old(*g))).collect();
        if vals.len() != keys.len() {
            continue;
        }
        let kv = key_values(c.kind, vals);
        let mut node = scene.node_mut(c.interpolator);
        set(&mut node, "key", FieldValue::MFloat(keys.iter().map(|k| *k as f32).collect()));
        set(&mut node, "keyValue", kv);
    }
}

fn all_keys(scene: &Scene, m: &Motion) -> Vec<f64> {
    let mut k: Vec<f64> =
        m.key_fractions(scene).iter().map(|x| *x as f64).filter(|x| (0.0..=1.0).contains(x)).collect();
    k.extend([0.0, 1.0]);
    k.sort_by(f64::total_cmp);
    k.dedup_by(|a, b| (*a - *b).abs() < 1e-7);
    k
}

/// `CROP motion BY p`: keeps the first `p` % of the motion; its duration becomes `p` % of what it was.
/// A loop cropped goes on looping without a seam: over the last [`SEAM`] of its part it cross-fades back
/// to its first pose (a tenth of a wiping circle becomes a stroke and a return, where played over and
/// over as cut it would snap back at each end).
pub fn crop(scene: &mut Scene, m: &Motion, percent: f64) -> Result<(), TimingError> {
    if !(percent > 0.0 && percent <= 100.0) {
        return Err(TimingError::Crop(percent));
    }
    let p = percent / 100.0;
    let mut keys: Vec<f64> = all_keys(scene, m).into_iter().filter(|k| *k < p - 1e-9).map(|k| k / p).collect();
    let fade = m.looping && percent < 100.0;
    if fade {
        // Keys enough for the cross-fade to be smooth however few the part holds.
        keys.extend((0..SEAM_KEYS).map(|i| 1.0 - SEAM + SEAM * i as f64 / SEAM_KEYS as f64));
        keys.sort_by(f64::total_cmp);
        keys.dedup_by(|a, b| (*a - *b).abs() < 1e-7);
    }
    keys.push(1.0);
    remap(scene, m, &keys, |g| g * p);
    if fade {
        cross_fade_to_start(scene, m, &keys);
    }
    set_duration(scene, m, m.duration * p);
    Ok(())
}

/// The share of a cropped loop over which it fades back to its first pose.
pub const SEAM: f64 = 0.3;
const SEAM_KEYS: usize = 8;

/// Blends each channel's keys at fractions past 1 − [`SEAM`] toward its value at 0, smoothly, so that the
/// last key is the first.
fn cross_fade_to_start(scene: &mut Scene, m: &Motion, keys: &[f64]) {
    for c in &m.channels {
        let Some(first) = sample(scene, c.interpolator, c.kind, 0.0) else { continue };
        let vals: Vec<FieldValue> = keys
            .iter()
            .filter_map(|g| {
                let v = sample(scene, c.interpolator, c.kind, *g)?;
                let x = ((g - (1.0 - SEAM)) / SEAM).clamp(0.0, 1.0);
                let w = x * x * (3.0 - 2.0 * x);
                if w <= 0.0 {
                    return Some(v);
                }
                let pair = key_values(c.kind, vec![v, first.clone()]);
                interpolate(c.kind, &FieldValue::MFloat(vec![0.0, 1.0]), &pair, w)
            })
            .collect();
        if vals.len() == keys.len() {
            set(&mut scene.node_mut(c.interpolator), "keyValue", key_values(c.kind, vals));
        }
    }
}

/// The most plays one DUPLICATE makes.
pub const MAX_PLAYS: usize = 1000;

/// `DUPLICATE motion BY n`: the motion `n` times in a row; its duration becomes `n` times what it was. A
/// motion that travels goes on from where each play ended.
pub fn duplicate(scene: &mut Scene, m: &Motion, times: f64) -> Result<(), TimingError> {
    if !(times >= 1.0 && times.fract() == 0.0 && times <= MAX_PLAYS as f64) {
        return Err(TimingError::Duplicate(times));
    }
    let n = times as usize;
    let base = all_keys(scene, m);
    // Refused before it is built: DUPLICATE BY 1000 of a DUPLICATE BY 1000 is a billion keys.
    let total = base.len().saturating_mul(n);
    if total > super::limits::MAX_KEYS {
        return Err(TimingError::TooManyKeys(total));
    }
    let mut keys = Vec::with_capacity(total);
    for r in 0..n {
        for (i, k) in base.iter().enumerate() {
            // Each play's first key, but the first play's, coincides with the previous play's last.
            if r > 0 && i == 0 {
                continue;
            }
            keys.push((r as f64 + k) / n as f64);
        }
    }
    let nf = n as f64;
    // Which play new fraction g shows: a play's boundary shows the end of the previous play.
    let play = move |g: f64| {
        let x = g * nf;
        let r = x.floor();
        if x >= nf {
            (nf - 1.0, 1.0)
        } else if x - r < 1e-9 && r > 0.0 {
            (r - 1.0, 1.0)
        } else {
            (r, x - r)
        }
    };
    // A motion that travels (a walk, a roll) goes on from where its previous play ended, its speed
    // carried across each seam (see seam::repeated).
    let travel: Vec<(NodeId, super::seam::Path)> = m
        .channels
        .iter()
        .filter(|c| c.kind == Builtin::PositionInterpolator && c.targets.iter().any(|t| t.field == "translation"))
        .filter_map(|c| Some((c.interpolator, super::seam::Path::of(scene, c.interpolator)?)))
        .collect();
    remap(scene, m, &keys, move |g| play(g).1);
    for (id, path) in travel {
        let mut own = keys.clone();
        own.extend(super::seam::seam_keys(&path, m.duration, n));
        own.sort_by(f64::total_cmp);
        own.dedup_by(|a, b| (*a - *b).abs() < 1e-7);
        let vals = super::seam::repeated(&path, m.duration, n, &own);
        let mut node = scene.node_mut(id);
        set(&mut node, "key", FieldValue::MFloat(own.iter().map(|k| *k as f32).collect()));
        set(&mut node, "keyValue", FieldValue::MVec3f(vals));
    }
    set_duration(scene, m, m.duration * nf);
    Ok(())
}

/// `CHANGE SPEED motion BY f`: plays `f` times as fast; its duration becomes its duration over `f`.
pub fn change_speed(scene: &mut Scene, m: &Motion, factor: f64) -> Result<(), TimingError> {
    if !(factor > 0.0 && factor.is_finite()) {
        return Err(TimingError::Speed(factor));
    }
    set_duration(scene, m, m.duration / factor);
    Ok(())
}

/// Plays motion `m` `gain` times as fast at fraction `at` of its cycle, and a little slower on either
/// side of it, so that every instant more than a few `width`s away (a fraction of the cycle) plays as
/// before and the pose at `at` itself is kept: what an animator does to a swing that must strike
/// harder. The retiming is τ(g) = g + (gain − 1)(g − at)·exp(−((g − at)/width)²), which goes forward
/// everywhere for a gain below 3; the motion plays τ, sampled at the display's rate around `at`.
pub fn quicken(scene: &mut Scene, m: &Motion, at: f64, gain: f64, width: f64) {
    const REACH: f64 = 3.5;
    let a = gain - 1.0;
    if !(a.abs() > 1e-9 && a > -0.9 && a < 2.0 && width > 0.0) || at - REACH * width < 0.0 || at + REACH * width > 1.0 {
        return;
    }
    let tau = |g: f64| {
        let u = (g - at) / width;
        if u.abs() >= REACH { g } else { g + a * (g - at) * (-u * u).exp() }
    };
    // τ goes forward, so its inverse is found by halving an interval that holds it.
    let inverse = |f: f64| {
        let (mut lo, mut hi) = (at - REACH * width, at + REACH * width);
        if f <= lo || f >= hi {
            return f;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if tau(mid) < f { lo = mid } else { hi = mid }
        }
        0.5 * (lo + hi)
    };
    let step = 1.0 / (240.0 * m.duration.max(1e-9));
    let mut keys: Vec<f64> = all_keys(scene, m).into_iter().map(inverse).collect();
    let mut g = at - REACH * width;
    while g < at + REACH * width {
        keys.push(g);
        g += step;
    }
    keys.sort_by(f64::total_cmp);
    keys.dedup_by(|x, y| (*x - *y).abs() < 1e-7);
    remap(scene, m, &keys, tau);
}

/// `PROJECT motion WHEN (t0, t1)`: keeps only the window from `t0` to `t1` seconds.
pub fn project(scene: &mut Scene, m: &Motion, t0: f64, t1: f64) -> Result<(), TimingError> {
    if !(t0 >= 0.0 && t1 > t0 && t1 <= m.duration + 1e-9) {
        return Err(TimingError::Window(t0, t1, m.duration));
    }
    let (a, b) = (t0 / m.duration, t1 / m.duration);
    let mut keys = vec![0.0];
    keys.extend(all_keys(scene, m).into_iter().filter(|k| *k > a + 1e-9 && *k < b - 1e-9).map(|k| (k - a) / (b - a)));
    keys.push(1.0);
    remap(scene, m, &keys, |g| a + g * (b - a));
    set_duration(scene, m, t1 - t0);
    Ok(())
}

/// `JOIN motion WITH translation (x, y, z)`: adds a displacement growing from nothing at the motion's
/// start (or the window's) to `d` at its end (or the window's) to the root it moves: the position keys of
/// the node whose position it drives, or of the node its rotations turn when it moves none. A motion
/// that keeps its object at one height (a ball rolling, a box sliding on a floor) goes on along the
/// floor: the vertical part is left out, and the height it would have lifted it by is returned.
pub fn add_translation(scene: &mut Scene, m: &Motion, mut d: [f64; 3], window: Option<(f64, f64)>) -> Option<f64> {
    let (a, b) = match window {
        Some((t0, t1)) if t1 > t0 => ((t0 / m.duration).clamp(0.0, 1.0), (t1 / m.duration).clamp(0.0, 1.0)),
        _ => (0.0, 1.0),
    };
    let position = super::seam::travel(m);
    let path = position.and_then(|c| super::seam::Path::of(scene, c.interpolator));
    let ramp = super::seam::progress(path.as_ref(), a, b, m.duration);
    let mut left_out = None;
    match position {
        Some(c) => {
            let heights: Vec<f32> = match scene.field_value(c.interpolator, "keyValue").as_deref() {
                Some(FieldValue::MVec3f(v)) => v.iter().map(|p| p[1]).collect(),
                _ => Vec::new(),
            };
            let level = heights.iter().copied().fold(f32::NEG_INFINITY, f32::max)
                - heights.iter().copied().fold(f32::INFINITY, f32::min);
            if heights.len() > 1 && level < 1e-4 && d[1] != 0.0 {
                left_out = Some(d[1]);
                d[1] = 0.0;
            }
            let mut keys: Vec<f64> = scene
                .field_value(c.interpolator, "key")
                .and_then(|v| v.as_floats())
                .unwrap_or_default()
                .into_iter()
                .map(|k| k as f64)
                .collect();
            keys.extend(window_keys(a, b));
            keys.sort_by(f64::total_cmp);
            keys.dedup_by(|x, y| (*x - *y).abs() < 1e-7);
            let vals: Vec<[f32; 3]> = keys
                .iter()
                .filter_map(|f| {
                    let v = sample(scene, c.interpolator, c.kind, *f)?.as_vec3()?;
                    let w = ramp(*f);
                    Some([v[0] + (d[0] * w) as f32, v[1] + (d[1] * w) as f32, v[2] + (d[2] * w) as f32])
                })
                .collect();
            let mut node = scene.node_mut(c.interpolator);
            set(&mut node, "key", FieldValue::MFloat(keys.iter().map(|k| *k as f32).collect()));
            set(&mut node, "keyValue", FieldValue::MVec3f(vals));
        }
        None => {
            // No position keys yet: a new interpolator from the node's own translation.
            let target = m.channels.first().and_then(|c| c.targets.first()).map(|t| t.node)?;
            let base = scene.field_value(target, "translation").and_then(|v| v.as_vec3()).unwrap_or([0.0; 3]);
            let mut keys = vec![0.0, 1.0];
            keys.extend(window_keys(a, b));
            keys.sort_by(f64::total_cmp);
            keys.dedup_by(|x, y| (*x - *y).abs() < 1e-7);
            let vals: Vec<[f32; 3]> = keys
                .iter()
                .map(|f| {
                    let w = ramp(*f);
                    [base[0] + (d[0] * w) as f32, base[1] + (d[1] * w) as f32, base[2] + (d[2] * w) as f32]
                })
                .collect();
            let mut taken = crate::scene::attach::def_names(scene);
            let mut n =
                Node::new("PositionInterpolator", crate::scene::NodeKind::Builtin(Builtin::PositionInterpolator));
            n.def = Some((crate::scene::attach::unique_name(&format!("{}_JoinXPI", m.name), &mut taken)).into());
            n.push_field(crate::scene::Field {
                name: "key".into(),
                value: FieldValue::MFloat(keys.iter().map(|k| *k as f32).collect()),
            });
            n.push_field(crate::scene::Field { name: "keyValue".into(), value: FieldValue::MVec3f(vals) });
            let id = scene.add_node(n);
            scene.statements.push(crate::scene::Statement::Node(id));
            let route = |from, ff: &str, to, tf: &str| crate::scene::Route {
                from,
                from_field: ff.into(),
                to,
                to_field: tf.into(),
            };
            scene.statements.push(crate::scene::Statement::Route(Box::new(route(
                m.sensor,
                "fraction_changed",
                id,
                "set_fraction",
            ))));
            scene.statements.push(crate::scene::Statement::Route(Box::new(route(
                id,
                "value_changed",
                target,
                "set_translation",
            ))));
        }
    }
    left_out
}

/// Keys across a window a translation is added over: enough for its easing in and out to be followed.
fn window_keys(a: f64, b: f64) -> impl Iterator<Item = f64> {
    const STEPS: usize = 24;
    (0..=STEPS).map(move |i| a + (b - a) * i as f64 / STEPS as f64)
}

/// What one channel of a motion shows at time `t` seconds into it (a looping motion wraps, a finished one
/// holds its last value).
fn at(scene: &Scene, m: &Motion, interp: NodeId, kind: Builtin, t: f64) -> Option<FieldValue> {
    let f = if m.duration <= 0.0 {
        1.0
    } else if m.looping {
        let x = t / m.duration;
        if x > 0.0 && (x - x.floor()) < 1e-12 { 1.0 } else { x - x.floor() }
    } else {
        (t / m.duration).clamp(0.0, 1.0)
    };
    sample(scene, interp, kind, f)
}

fn blend(a: &FieldValue, b: &FieldValue, w: f64) -> FieldValue {
    use crate::scene::math;
    match (a.as_rotation(), b.as_rotation(), a.as_vec3(), b.as_vec3()) {
        (Some(ra), Some(rb), _, _) => {
            FieldValue::Rotation(math::rotation(&math::slerp(&math::quat(ra), &math::quat(rb), w)))
        }
        (_, _, Some(pa), Some(pb)) => {
            let l = |x: f32, y: f32| (x as f64 + (y as f64 - x as f64) * w) as f32;
            FieldValue::Vec3f([l(pa[0], pb[0]), l(pa[1], pb[1]), l(pa[2], pb[2])])
        }
        _ => {
            if w < 0.5 {
                a.clone()
            } else {
                b.clone()
            }
        }
    }
}

/// `JOIN first WITH second WHEN (t0, t1)` on one model: `second` plays from the start; `first` starts at
/// `t0` and takes over by `t1`, each joint both move blended between them over the window; a joint only
/// `second` moves goes on as it did (a loop goes on looping), one only `first` moves holds its own
/// rotation until `first` starts. Both motions' nodes give way to one TimeSensor `<name>_Time` and one
/// interpolator per driven field. Returns the new TimeSensor.
pub fn join(scene: &mut Scene, first: &Motion, second: &Motion, t0: f64, t1: f64, name: &str, fps: f64) -> NodeId {
    use crate::scene::{Field, NodeKind, Route, Statement};
    let t1 = t1.max(t0);
    let total = (t0 + first.duration).max(if second.looping { 0.0 } else { second.duration }).max(1e-3);
    let n = ((total * fps).ceil() as usize).clamp(2, 100_000);
    let times: Vec<f64> = (0..=n).map(|k| total * k as f64 / n as f64).collect();
    // Every (node, field) either motion drives, with its interpolator in each.
    struct Driven {
        node: NodeId,
        field: String,
        kind: Builtin,
        first: Option<NodeId>,
        second: Option<NodeId>,
    }
    let mut fields: Vec<Driven> = Vec::new();
    for (which, m) in [(0, first), (1, second)] {
        for c in &m.channels {
            if !matches!(c.kind, Builtin::OrientationInterpolator | Builtin::PositionInterpolator) {
                continue;
            }
            for t in &c.targets {
                let slot = match fields.iter().position(|f| f.node == t.node && f.field == t.field) {
                    Some(k) => k,
                    None => {
                        fields.push(Driven {
                            node: t.node,
                            field: t.field.clone(),
                            kind: c.kind,
                            first: None,
                            second: None,
                        });
                        fields.len() - 1
                    }
                };
                if which == 0 {
                    fields[slot].first = Some(c.interpolator);
                } else {
                    fields[slot].second = Some(c.interpolator);
                }
            }
        }
    }
    // Eased at both ends, so that neither motion's speed changes in a step where the blend starts
    // and ends.
    let ramp = |t: f64| {
        if t1 > t0 {
            super::seam::smooth((t - t0) / (t1 - t0))
        } else if t >= t0 {
            1.0
        } else {
            0.0
        }
    };
    let mut made: Vec<(NodeId, String, Builtin, Vec<FieldValue>)> = Vec::new();
    for Driven { node, field, kind, first: ia, second: ib } in &fields {
        let own = scene.field_value(*node, field).map(|v| v.into_owned());
        let vals: Option<Vec<FieldValue>> = times
            .iter()
            .map(|&t| {
                let b = match ib {
                    Some(i) => at(scene, second, *i, *kind, t),
                    None => own.clone(),
                }?;
                match ia {
                    Some(i) if t >= t0 => {
                        let a = at(scene, first, *i, *kind, t - t0)?;
                        Some(blend(&b, &a, ramp(t)))
                    }
                    _ => Some(b),
                }
            })
            .collect();
        if let Some(v) = vals {
            made.push((*node, field.clone(), *kind, v));
        }
    }
    // The two motions give way to the joined one.
    for m in [first, second] {
        for id in std::iter::once(m.sensor).chain(m.channels.iter().map(|c| c.interpolator)) {
            crate::scene::edit::remove(scene, id);
        }
    }
    let mut taken = crate::scene::attach::def_names(scene);
    let mut clock = Node::new("TimeSensor", NodeKind::Builtin(Builtin::TimeSensor));
    clock.def = Some((crate::scene::attach::unique_name(&format!("{name}_Time"), &mut taken)).into());
    clock.push_field(Field { name: "cycleInterval".into(), value: FieldValue::Time(total) });
    clock.push_field(Field { name: "loop".into(), value: FieldValue::Bool(first.looping && second.looping) });
    let clock = scene.add_node(clock);
    scene.statements.push(Statement::Node(clock));
    let keys = FieldValue::MFloat(times.iter().map(|t| (t / total) as f32).collect());
    for (node, field, kind, vals) in made {
        let base = scene
            .node(node)
            .field("name")
            .and_then(|v| v.as_str())
            .map(str::to_string)
            .or_else(|| scene.node(node).def.map(str::to_string))
            .unwrap_or_default();
        let suffix = if kind == Builtin::OrientationInterpolator { "XOI" } else { "XPI" };
        let mut n = Node::new(kind.name(), NodeKind::Builtin(kind));
        n.def = Some((crate::scene::attach::unique_name(&format!("{base}{suffix}"), &mut taken)).into());
        n.push_field(Field { name: "key".into(), value: keys.clone() });
        n.push_field(Field { name: "keyValue".into(), value: key_values(kind, vals) });
        let id = scene.add_node(n);
        scene.statements.push(Statement::Node(id));
        let route = |from, ff: &str, to, tf: &str| Route { from, from_field: ff.into(), to, to_field: tf.into() };
        scene.statements.push(Statement::Route(Box::new(route(clock, "fraction_changed", id, "set_fraction"))));
        scene.statements.push(Statement::Route(Box::new(route(id, "value_changed", node, &format!("set_{field}")))));
    }
    clock
}
