//! Clocks: when a TimeSensor runs, and how a scene's motions are written for a browser.
//!
//! In the database every motion keeps its own TimeSensor, started and stopped where the story needs
//! it, so that it can be taken out and reused. A browser counts time from 1970, where a clock started
//! at 2 s was over long ago; so the file animdb writes runs every motion on a clock of its own (its
//! TimeSensor, under its own DEF name) that loops over the story's common period from the start, all
//! of them in step (the paper's animation engine, without its Script node). Every field a motion
//! drives gets one interpolator whose keys are the motion's keys remapped onto that period, with the
//! motion's start, stop, cycles and hold folded in, and the clocks' precedence settled where two
//! motions drive one field (that interpolator is fed by each of their clocks, which send the same
//! fraction). A browser playing the result shows what [`super::eval::evaluate`] computes for the
//! scene, at every time of the period; each motion's own clock is given back by [`Timing`], which
//! [`super::carry`] writes into the file beside it.

use std::collections::{HashMap, HashSet};

use super::attach::{def_names, unique_name};
use super::eval::{EvalOptions, event_base, interpolate};
use super::{Builtin, Field, FieldValue, Node, NodeId, NodeKind, Route, Scene, Statement};

/// When one TimeSensor runs, in scene seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Run {
    pub start: f64,
    /// The time it stops (infinite for a loop nothing stops).
    pub end: f64,
    pub cycle: f64,
}

/// Which side of an instant a value is taken from, where it jumps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Before,
    After,
}

impl Run {
    /// The run of sensor `id`, or `None` when it never sends anything (disabled, or no positive cycle).
    pub fn of(scene: &Scene, id: NodeId, opts: &EvalOptions) -> Option<Run> {
        let get = |name: &str| scene.field_value(id, name);
        if !get("enabled").and_then(|v| v.as_bool()).unwrap_or(true) {
            return None;
        }
        let cycle = get("cycleInterval").and_then(|v| v.as_f64()).unwrap_or(1.0);
        if cycle.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let looping = get("loop").and_then(|v| v.as_bool()).unwrap_or(false);
        let (start, stop) = match opts.solo {
            Some(s) if s == id => (0.0, 0.0),
            Some(_) => return None,
            None => (
                get("startTime").and_then(|v| v.as_f64()).unwrap_or(0.0),
                get("stopTime").and_then(|v| v.as_f64()).unwrap_or(0.0),
            ),
        };
        let mut end = f64::INFINITY;
        if stop > start {
            end = stop;
        }
        if !looping {
            end = end.min(start + cycle);
        }
        // A sensor whose whole run lies before the world started never sends anything.
        if end <= 0.0 && start < 0.0 {
            return None;
        }
        Some(Run { start, end, cycle })
    }

    /// The time of the last event sent by `t`.
    pub fn last_event(&self, t: f64) -> f64 {
        t.min(self.end)
    }

    /// The fraction last sent by time `t` and whether the sensor is still running; `None` before it
    /// starts. At the end of a cycle the fraction is 1, as browsers send it.
    pub fn state(&self, t: f64) -> Option<(f64, bool)> {
        if t < self.start {
            return None;
        }
        let te = t.min(self.end);
        let f = (te - self.start) / self.cycle;
        let mut frac = f - f.floor();
        if frac == 0.0 && te > self.start {
            frac = 1.0;
        }
        Some((frac, t < self.end))
    }

    /// The fraction just before or just after `t`: at a cycle boundary a loop goes from 1 to 0.
    pub fn fraction(&self, t: f64, side: Side) -> Option<f64> {
        if t < self.start || (t == self.start && side == Side::Before) {
            return None;
        }
        let te = t.min(self.end);
        let f = (te - self.start) / self.cycle;
        let k = f.round();
        if (f - k).abs() > 1e-9 {
            return Some(f - f.floor());
        }
        let running = te < self.end;
        Some(if side == Side::After && running || k == 0.0 { 0.0 } else { 1.0 })
    }
}

/// One interpolator feeding a field, and the clock feeding it.
struct Source {
    run: Option<Run>,
    sensor: NodeId,
    interpolator: NodeId,
}

/// A motion's own clock, as the scene had it before [`playable`] put it on the common period, and
/// where its interpolators went: what it takes to give the motion back as it was.
#[derive(Debug, Clone, PartialEq)]
pub struct Timing {
    /// The DEF name of its TimeSensor (the same in the file).
    pub clock: String,
    pub cycle: f64,
    pub start: f64,
    pub stop: f64,
    pub looping: bool,
    pub channels: Vec<TimedChannel>,
}

/// One interpolator of a motion and the one of the file that plays it.
#[derive(Debug, Clone, PartialEq)]
pub struct TimedChannel {
    /// Its DEF name in the scene.
    pub own: String,
    /// The file's interpolator for the field it drives.
    pub written: String,
    /// Whether that interpolator also plays another interpolator's keys (of another motion, or of
    /// the same) for the same field.
    pub shared: bool,
    /// Its own keys and values (flattened), where the file's interpolator does not hold them as they
    /// are: remapped onto the period, or merged. Carried whole, so that the motion comes back exactly
    /// and a file written from what came back is the same file.
    pub keys: Option<(Vec<f32>, Vec<f32>)>,
}

/// A field that motions drive, with what drives it.
struct Driven {
    node: NodeId,
    field: String,
    to_field: String,
    kind: Builtin,
    sources: Vec<Source>,
}

/// The scene with each of its timed motions on its own clock looping over the story's common period
/// ([`story_length`]), and how each clock was before. A loop that never stops is unrolled over the
/// period. A clock something else starts or stops (a TouchSensor's touchTime, a Script) is
/// interactive and left alone, with every clock that shares a field with it. The clocks loop so that a
/// browser counting time from 1970 still plays the story (from some point of it).
pub fn playable(scene: &Scene) -> (Scene, Vec<Timing>) {
    let routes: Vec<Route> = scene.routes().into_iter().cloned().collect();
    let sensors: Vec<NodeId> =
        scene.reachable().into_iter().filter(|id| scene.node(*id).builtin() == Some(Builtin::TimeSensor)).collect();
    let is_interp = |id: NodeId| scene.node(id).builtin().is_some_and(|b| b.is_interpolator());
    // A clock is timed when nothing routes into it and it only feeds interpolators' fractions.
    let mut timed: HashSet<NodeId> = sensors
        .iter()
        .copied()
        .filter(|s| {
            let outs: Vec<&Route> = routes.iter().filter(|r| r.from == *s).collect();
            !outs.is_empty()
                && !routes.iter().any(|r| r.to == *s)
                && outs.iter().all(|r| event_base(&r.from_field) == "fraction" && is_interp(r.to))
        })
        .collect();
    // An interpolator is ours when all its inputs are timed clocks' fractions; a field is ours when all
    // that drives it is ours. A clock sharing anything with what is not ours stays as it is, and so, to a
    // fixed point, does everything it shares.
    let inputs = |id: NodeId| routes.iter().filter(move |i| i.to == id);
    loop {
        let ours = |id: NodeId| {
            is_interp(id)
                && inputs(id).next().is_some()
                && inputs(id).all(|i| timed.contains(&i.from) && event_base(&i.to_field) == "fraction")
        };
        let foreign: HashSet<(NodeId, &str)> = routes
            .iter()
            .filter(|r| !(ours(r.from) && event_base(&r.from_field) == "value"))
            .map(|r| (r.to, event_base(&r.to_field)))
            .collect();
        let lost: Vec<NodeId> = timed
            .iter()
            .copied()
            .filter(|s| {
                routes.iter().filter(|r| r.from == *s).any(|r| {
                    !ours(r.to)
                        || routes.iter().filter(|o| o.from == r.to).any(|o| {
                            event_base(&o.from_field) != "value" || foreign.contains(&(o.to, event_base(&o.to_field)))
                        })
                })
            })
            .collect();
        if lost.is_empty() {
            break;
        }
        timed.retain(|s| !lost.contains(s));
    }
    let mut driven: Vec<Driven> = Vec::new();
    let mut index: HashMap<(NodeId, String), usize> = HashMap::new();
    for r in routes.iter().filter(|r| inputs(r.from).any(|i| timed.contains(&i.from))) {
        let field = event_base(&r.to_field).to_string();
        let k = *index.entry((r.to, field.clone())).or_insert_with(|| {
            driven.push(Driven {
                node: r.to,
                field,
                to_field: r.to_field.clone(),
                kind: scene.node(r.from).builtin().unwrap_or(Builtin::PositionInterpolator),
                sources: Vec::new(),
            });
            driven.len() - 1
        });
        for i in inputs(r.from) {
            driven[k].sources.push(Source {
                run: Run::of(scene, i.from, &EvalOptions::default()),
                sensor: i.from,
                interpolator: r.from,
            });
        }
    }
    if timed.is_empty() {
        return (scene.clone(), Vec::new());
    }
    // In file order, so that the same scene is always written the same.
    let timed_in_order: Vec<NodeId> = sensors.iter().copied().filter(|s| timed.contains(s)).collect();
    let runs: Vec<Run> = timed_in_order.iter().filter_map(|s| Run::of(scene, *s, &EvalOptions::default())).collect();
    let length = master_length(&runs);

    let mut out = scene.clone();
    let mut gone: Vec<NodeId> = timed.iter().copied().collect();
    for r in &routes {
        if timed.contains(&r.from) {
            gone.push(r.to);
        }
    }
    gone.sort_unstable_by_key(|id| id.0);
    gone.dedup();
    let mut taken = def_names(scene);
    let old_names: HashMap<NodeId, String> =
        gone.iter().filter_map(|id| Some((*id, scene.node(*id).def.map(str::to_string)?))).collect();
    super::edit::remove_all(&mut out, &gone);
    for name in old_names.values() {
        taken.remove(name);
    }
    // Each clock that runs is written again under its own name, on the common period; one that never
    // sends anything is left out, as it plays nothing.
    let mut clocks: HashMap<NodeId, NodeId> = HashMap::new();
    let mut timings: Vec<Timing> = Vec::new();
    for &s in &timed_in_order {
        if Run::of(scene, s, &EvalOptions::default()).is_none() {
            continue;
        }
        let get = |name: &str| scene.field_value(s, name).and_then(|v| v.as_f64()).unwrap_or(0.0);
        let def = old_names.get(&s).cloned().unwrap_or_else(|| "Clock".into());
        let mut clock = Node::new("TimeSensor", NodeKind::Builtin(Builtin::TimeSensor));
        clock.def = Some((unique_name(&def, &mut taken)).into());
        timings.push(Timing {
            clock: clock.def.as_ref().map(|d| d.to_string()).unwrap_or_default(),
            cycle: scene.field_value(s, "cycleInterval").and_then(|v| v.as_f64()).unwrap_or(1.0),
            start: get("startTime"),
            stop: get("stopTime"),
            looping: scene.field_value(s, "loop").and_then(|v| v.as_bool()).unwrap_or(false),
            channels: Vec::new(),
        });
        clock.push_field(Field { name: "cycleInterval".into(), value: FieldValue::Time(length) });
        clock.push_field(Field { name: "loop".into(), value: FieldValue::Bool(true) });
        let id = out.add_node(clock);
        out.statements.push(Statement::Node(id));
        clocks.insert(s, id);
    }
    let timing_of: HashMap<NodeId, usize> =
        timed_in_order.iter().filter(|s| clocks.contains_key(s)).enumerate().map(|(k, s)| (*s, k)).collect();
    let mut named: HashSet<NodeId> = HashSet::new();
    for d in &driven {
        let Some((key, key_value)) = bake(scene, d, length) else { continue };
        // The interpolator keeps its name when it alone drives the field; a merged one is named after
        // what it drives.
        let base = match d.sources.as_slice() {
            [only] if named.insert(only.interpolator) => {
                old_names.get(&only.interpolator).cloned().unwrap_or_else(|| "Interpolator".into())
            }
            _ => format!(
                "{}_{}{}",
                scene.node(d.node).def.map(str::to_string).unwrap_or_else(|| "node".into()),
                d.field,
                suffix(d.kind)
            ),
        };
        let mut node = Node::new(format!("{:?}", d.kind), NodeKind::Builtin(d.kind));
        node.def = Some((unique_name(&base, &mut taken)).into());
        let written = node.def.as_ref().map(|d| d.to_string()).unwrap_or_default();
        node.push_field(Field { name: "key".into(), value: FieldValue::MFloat(key) });
        node.push_field(Field { name: "keyValue".into(), value: key_value });
        let id = out.add_node(node);
        out.statements.push(Statement::Node(id));
        let shared = d.sources.len() > 1;
        let as_written = own_keys(&out, id);
        let mut fed: HashSet<NodeId> = HashSet::new();
        for src in &d.sources {
            let Some(&clock) = clocks.get(&src.sensor) else { continue };
            if fed.insert(clock) {
                out.statements.push(Statement::Route(Box::new(Route {
                    from: clock,
                    from_field: "fraction_changed".into(),
                    to: id,
                    to_field: "set_fraction".into(),
                })));
            }
            let own = old_names.get(&src.interpolator).cloned().unwrap_or_default();
            let keys = own_keys(scene, src.interpolator).filter(|k| shared || Some(k) != as_written.as_ref());
            let t = &mut timings[timing_of[&src.sensor]];
            if !t.channels.iter().any(|c| c.own == own && c.written == written) {
                t.channels.push(TimedChannel { own, written: written.clone(), shared, keys });
            }
        }
        if !fed.is_empty() {
            out.statements.push(Statement::Route(Box::new(Route {
                from: id,
                from_field: "value_changed".into(),
                to: d.node,
                to_field: d.to_field.clone(),
            })));
        }
    }
    (out, timings)
}

/// An interpolator's keys and its values as plain numbers.
fn own_keys(scene: &Scene, id: NodeId) -> Option<(Vec<f32>, Vec<f32>)> {
    let key = match scene.field_value(id, "key")?.into_owned() {
        FieldValue::MFloat(k) => k,
        _ => return None,
    };
    let values = match scene.field_value(id, "keyValue")?.into_owned() {
        FieldValue::MRotation(v) => v.into_iter().flatten().collect(),
        FieldValue::MVec3f(v) | FieldValue::MColor(v) => v.into_iter().flatten().collect(),
        FieldValue::MFloat(v) => v,
        _ => return None,
    };
    Some((key, values))
}

/// The common period a scene's motions are written on: the story's length (the latest stop of a
/// motion that stops, else the longest cycle of those that loop), made a whole number of every
/// endless loop's cycles. What a file animdb writes loops over, and the duration it gives a scene.
pub fn story_length(scene: &Scene) -> f64 {
    story_length_of(scene, &super::motion::motions(scene))
}

/// [`story_length`] of the scene's `motions`, found already.
pub fn story_length_of(scene: &Scene, motions: &[super::motion::Motion]) -> f64 {
    let runs: Vec<Run> = motions.iter().filter_map(|m| Run::of(scene, m.sensor, &EvalOptions::default())).collect();
    if runs.is_empty() {
        return 0.0;
    }
    master_length(&runs)
}

/// The master's cycle: the story's length (the latest stop), made long enough for every loop that never
/// stops to complete its first cycle, then the first time after that at which all such loops that play
/// from the start complete a whole number of cycles, so that at the master's wrap they go on seamlessly
/// (a 0.4 s loop on a 1 s master would jump back every second). Where no such time comes within 1,000
/// cycles of the longest loop or an hour, the longest loop alone is kept seamless.
fn master_length(runs: &[Run]) -> f64 {
    let finite = runs.iter().filter(|r| r.end.is_finite()).map(|r| r.end).fold(0.0f64, f64::max);
    let endless: Vec<&Run> = runs.iter().filter(|r| !r.end.is_finite()).collect();
    let base = endless.iter().map(|r| r.start.max(0.0) + r.cycle).fold(finite, f64::max);
    if base <= 0.0 {
        return 1.0;
    }
    // Loops that start later are not playing at the master's start: no length makes their wrap seamless.
    let cycles: Vec<f64> = endless.iter().filter(|r| r.start <= 1e-9).map(|r| r.cycle).collect();
    let Some(longest) = cycles.iter().copied().reduce(f64::max) else { return base };
    let whole = |l: f64, c: f64| ((l / c) - (l / c).round()).abs() * c <= 1e-6 * l.max(1.0);
    let first = (base / longest - 1e-9).ceil().max(1.0);
    let mut k = first;
    while k < first + 1000.0 && k * longest <= 3600.0 {
        let l = k * longest;
        if cycles.iter().all(|c| whole(l, *c)) {
            return l;
        }
        k += 1.0;
    }
    first * longest
}

fn suffix(kind: Builtin) -> &'static str {
    match kind {
        Builtin::OrientationInterpolator => "XOI",
        Builtin::PositionInterpolator => "XPI",
        _ => "Interpolator",
    }
}

/// The keys (fractions of the master's cycle) and values of one driven field.
fn bake(scene: &Scene, d: &Driven, length: f64) -> Option<(Vec<f32>, FieldValue)> {
    const MAX_CYCLES: f64 = 10_000.0;
    let mut times = vec![0.0, length];
    for s in &d.sources {
        let Some(run) = s.run else { continue };
        let keys: Vec<f64> = match scene.field_value(s.interpolator, "key").as_deref() {
            Some(FieldValue::MFloat(k)) => k.iter().map(|x| *x as f64).collect(),
            _ => Vec::new(),
        };
        let (lo, hi) = (run.start.max(0.0), run.end.min(length));
        if hi < lo {
            continue;
        }
        let mut own = vec![run.start, run.end];
        let first = ((lo - run.start) / run.cycle).floor().max(0.0);
        let last = ((hi - run.start) / run.cycle).ceil().min(first + MAX_CYCLES);
        let mut k = first;
        while k <= last {
            let base = run.start + k * run.cycle;
            own.push(base);
            own.extend(keys.iter().map(|f| base + f * run.cycle));
            k += 1.0;
        }
        times.extend(own.into_iter().filter(|t| *t >= lo && *t <= hi));
    }
    times.sort_by(f64::total_cmp);
    times.dedup_by(|a, b| (*a - *b).abs() < 1e-9);

    let authored = scene.field_value(d.node, &d.field).map(|v| v.into_owned());
    let value = |t: f64, side: Side| -> Option<FieldValue> {
        let mut best: Option<((f64, f64, usize), &Source, f64)> = None;
        for (k, s) in d.sources.iter().enumerate() {
            let Some(run) = s.run else { continue };
            let Some(frac) = run.fraction(t, side) else { continue };
            let rank = (run.last_event(t), run.start, k);
            if best.as_ref().is_none_or(|(b, _, _)| rank.partial_cmp(b) == Some(std::cmp::Ordering::Greater)) {
                best = Some((rank, s, frac));
            }
        }
        match best {
            Some((_, s, frac)) => {
                let key = scene.field_value(s.interpolator, "key")?;
                let kv = scene.field_value(s.interpolator, "keyValue")?;
                interpolate(d.kind, &key, &kv, frac)
            }
            None => authored.clone(),
        }
    };
    let mut keys: Vec<(f64, FieldValue)> = Vec::new();
    for &t in &times {
        let after = if t < length { value(t, Side::After) } else { None };
        let before = if t > 0.0 { value(t, Side::Before) } else { None };
        match (before, after) {
            (Some(b), Some(a)) if !close(&b, &a) => keys.extend([(t, b), (t, a)]),
            (b, a) => keys.extend(a.or(b).map(|v| (t, v))),
        }
    }
    let keys = simplify(d.kind, keys);
    let fractions = keys.iter().map(|(t, _)| (t / length) as f32).collect();
    Some((fractions, gather(keys.into_iter().map(|(_, v)| v))?))
}

/// Leaves out the keys a straight (or slerped) line through their neighbours gives anyway.
fn simplify(kind: Builtin, keys: Vec<(f64, FieldValue)>) -> Vec<(f64, FieldValue)> {
    let mut out: Vec<(f64, FieldValue)> = Vec::with_capacity(keys.len());
    for i in 0..keys.len() {
        let (t, v) = &keys[i];
        if let (Some((t0, v0)), Some((t1, v1))) = (out.last(), keys.get(i + 1))
            && *t0 < *t
            && *t < *t1
            && (i == 0 || keys[i - 1].0 < *t)
        {
            let w = (t - t0) / (t1 - t0);
            let key = FieldValue::MFloat(vec![0.0, 1.0]);
            if let Some(kv) = gather([v0.clone(), v1.clone()].into_iter())
                && let Some(mid) = interpolate(kind, &key, &kv, w)
                && close(&mid, v)
            {
                continue;
            }
        }
        out.push((*t, v.clone()));
    }
    out
}

/// Values of one type gathered into the keyValue list of an interpolator.
fn gather(values: impl Iterator<Item = FieldValue>) -> Option<FieldValue> {
    let mut out: Option<FieldValue> = None;
    for v in values {
        match (&mut out, v) {
            (None, FieldValue::Rotation(r)) => out = Some(FieldValue::MRotation(vec![r])),
            (None, FieldValue::Vec3f(p)) => out = Some(FieldValue::MVec3f(vec![p])),
            (None, FieldValue::Color(c)) => out = Some(FieldValue::MColor(vec![c])),
            (None, FieldValue::Float(x)) => out = Some(FieldValue::MFloat(vec![x])),
            (None, FieldValue::MVec3f(ps)) => out = Some(FieldValue::MVec3f(ps)),
            (Some(FieldValue::MRotation(a)), FieldValue::Rotation(r)) => a.push(r),
            (Some(FieldValue::MVec3f(a)), FieldValue::Vec3f(p)) => a.push(p),
            (Some(FieldValue::MColor(a)), FieldValue::Color(c)) => a.push(c),
            (Some(FieldValue::MFloat(a)), FieldValue::Float(x)) => a.push(x),
            (Some(FieldValue::MVec3f(a)), FieldValue::MVec3f(ps)) => a.extend(ps),
            _ => return None,
        }
    }
    out
}

/// Equal to within what f32 keys keep. Rotations compare as quaternions with their sign: a turn of 2π
/// is the same pose as none, but slerping to it from π goes the other way.
fn close(a: &FieldValue, b: &FieldValue) -> bool {
    const EPS: f32 = 1e-5;
    let near = |x: &[f32], y: &[f32]| x.len() == y.len() && x.iter().zip(y).all(|(p, q)| (p - q).abs() <= EPS);
    match (a, b) {
        (FieldValue::Rotation(x), FieldValue::Rotation(y)) => {
            let (p, q) = (super::math::quat(*x), super::math::quat(*y));
            (p.coords - q.coords).amax() <= EPS as f64
        }
        (FieldValue::Vec3f(x), FieldValue::Vec3f(y)) | (FieldValue::Color(x), FieldValue::Color(y)) => near(x, y),
        (FieldValue::Float(x), FieldValue::Float(y)) => (x - y).abs() <= EPS,
        (FieldValue::MVec3f(x), FieldValue::MVec3f(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(p, q)| near(p, q))
        }
        _ => a == b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(start: f64, end: f64, cycle: f64) -> Run {
        Run { start, end, cycle }
    }

    #[test]
    fn a_loop_jumps_from_one_to_zero_at_its_cycle_boundary() {
        let r = run(1.0, f64::INFINITY, 2.0);
        assert_eq!(r.fraction(1.0, Side::Before), None);
        assert_eq!(r.fraction(1.0, Side::After), Some(0.0));
        assert_eq!(r.fraction(3.0, Side::Before), Some(1.0));
        assert_eq!(r.fraction(3.0, Side::After), Some(0.0));
        assert!((r.fraction(2.0, Side::After).unwrap() - 0.5).abs() < 1e-12);
    }

    #[test]
    fn the_master_lasts_a_whole_number_of_every_loop_s_cycles() {
        let endless = |cycle: f64| run(0.0, f64::INFINITY, cycle);
        assert!((master_length(&[endless(0.4)]) - 0.4).abs() < 1e-12);
        assert!((master_length(&[endless(0.4), endless(0.6)]) - 1.2).abs() < 1e-9);
        // A story of 3 s with a 0.4 s loop: 3.2 s, so the loop wraps where it began.
        assert!((master_length(&[run(0.0, 3.0, 1.0), endless(0.4)]) - 3.2).abs() < 1e-9);
        assert_eq!(master_length(&[run(0.0, 2.5, 1.0)]), 2.5);
        // A later loop cannot wrap seamlessly: the story's length serves.
        assert_eq!(master_length(&[run(1.0, f64::INFINITY, 0.7)]), 1.7);
    }

    #[test]
    fn a_clock_that_stopped_holds_its_last_fraction() {
        let r = run(0.0, 1.0, 1.0);
        assert_eq!(r.fraction(1.0, Side::After), Some(1.0));
        assert_eq!(r.fraction(5.0, Side::Before), Some(1.0));
        let stopped = run(0.0, 2.5, 1.0);
        assert!((stopped.fraction(4.0, Side::After).unwrap() - 0.5).abs() < 1e-9);
        assert_eq!(stopped.state(4.0).map(|s| s.1), Some(false));
    }
}
