//! What a played motion does between its keys, and what looks wrong in it: a bone that turns or a
//! joint that moves faster than any body does (or than the motion it came from did), a joint that
//! jumps, a loop that does not close, a foot through the floor or lifted off it.

use super::sample::{DOWN, Playback};

/// One step of a playback (from sample `k` to `k + 1`) of one track, and how much happened in it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// Degrees per 1/rate s for a turn, metres per second for a speed.
    pub value: f64,
    pub track: usize,
    pub k: usize,
}

/// The worst steps of a playback.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Figures {
    /// The largest turn of a bone in one step, degrees (over steps of 1/rate s).
    pub turn: Option<Step>,
    /// The fastest a joint moves in one step, m/s.
    pub speed: Option<Step>,
    /// The same across a loop's wrap.
    pub wrap_turn: Option<Step>,
    pub wrap_speed: Option<Step>,
    /// For each foot track, the lowest its sole comes and when (sample index).
    pub feet: Vec<(usize, f64, usize)>,
}

/// The turn (degrees, scaled to one step of 1/rate s) and speed (m/s) of track `i` from sample `k`.
pub fn step(p: &Playback, i: usize, k: usize) -> (f64, f64) {
    let (a, b) = (&p.samples[k], &p.samples[k + 1]);
    let dt = (b.time - a.time).max(1e-9);
    let per_step = (1.0 / p.rate) / dt;
    let turn = a.rotation[i].angle_to(&b.rotation[i]).to_degrees() * per_step;
    let speed = (b.position[i] - a.position[i]).norm() / dt;
    (turn, speed)
}

fn worse(slot: &mut Option<Step>, s: Step) {
    if slot.is_none_or(|w| s.value > w.value) {
        *slot = Some(s);
    }
}

impl Figures {
    pub fn of(p: &Playback) -> Figures {
        let mut f = Figures::default();
        for k in 0..p.samples.len().saturating_sub(1) {
            let wrapping = p.wrap == Some(k + 1);
            for i in 0..p.tracks.len() {
                let (turn, speed) = step(p, i, k);
                // A ball rolling spins at 1,700°/s: a turn is judged on the bones of figures only.
                if p.tracks[i].figure.is_some() {
                    worse(if wrapping { &mut f.wrap_turn } else { &mut f.turn }, Step { value: turn, track: i, k });
                }
                worse(if wrapping { &mut f.wrap_speed } else { &mut f.speed }, Step { value: speed, track: i, k });
            }
        }
        for (i, t) in p.tracks.iter().enumerate() {
            if !t.foot {
                continue;
            }
            let low = p.samples.iter().enumerate().map(|(k, s)| (s.low[i], k)).min_by(|a, b| a.0.total_cmp(&b.0));
            if let Some((y, k)) = low {
                f.feet.push((i, y, k));
            }
        }
        f
    }

    /// The worst turn over every step, where it starts again included.
    pub fn any_turn(&self) -> Option<Step> {
        let mut w = self.turn;
        if let Some(s) = self.wrap_turn {
            worse(&mut w, s);
        }
        w
    }

    pub fn any_speed(&self) -> Option<Step> {
        let mut w = self.speed;
        if let Some(s) = self.wrap_speed {
            worse(&mut w, s);
        }
        w
    }
}

/// How far a result may go past what it is judged against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Degrees per step a bone may turn beyond the source's worst (or, alone, at most).
    pub turn: f64,
    /// A joint's speed may be this many times the source's worst…
    pub speed_factor: f64,
    /// …plus this (m/s); alone, this is the most.
    pub speed: f64,
    /// How far a sole may go below the floor (or below where the source's went), metres.
    pub below: f64,
    /// How far a sole may rise where the source's was down, metres.
    pub lifted: f64,
    /// The floor's height.
    pub floor: f64,
}

impl Limits {
    /// Against the motion a result came from (issue 26's bounds): 5° a step and 1.5 × + 0.5 m/s more
    /// than it, feet within 1 cm lower and 2 cm higher.
    pub const AGAINST_SOURCE: Limits =
        Limits { turn: 5.0, speed_factor: 1.5, speed: 0.5, below: 0.01, lifted: 0.02, floor: 0.0 };
    /// A motion on its own: no body turns a bone 12° in 1/120 s (1,440°/s; a dog's kick turns 4.6°)
    /// or moves a joint at 8 m/s (a kick's paw moves at 2.4).
    pub const ALONE: Limits =
        Limits { turn: 12.0, speed_factor: 0.0, speed: 8.0, below: 0.01, lifted: 0.02, floor: 0.0 };
}

/// Something that looks wrong when the motion plays.
#[derive(Debug, Clone, PartialEq)]
pub struct Finding {
    pub kind: FindingKind,
    /// The track's name.
    pub what: String,
    /// Seconds into the play.
    pub time: f64,
    /// Degrees, m/s or metres, as the kind says.
    pub value: f64,
    /// What the source did there, or the limit passed.
    pub against: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FindingKind {
    /// A bone turns faster than allowed in one step.
    Turn,
    /// A joint moves faster than allowed.
    Speed,
    /// The same, across a loop's wrap: the loop does not close.
    Seam,
    /// A sole below the floor (or below the source's).
    Below,
    /// A sole off the floor where the source's was down.
    Lifted,
}

impl std::fmt::Display for Finding {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (what, t, v, a) = (&self.what, self.time, self.value, self.against);
        match self.kind {
            FindingKind::Turn => write!(f, "{what} turns {v:.1}° in one step at {t:.3} s (at most {a:.1}°)"),
            FindingKind::Speed => write!(f, "{what} moves at {v:.2} m/s at {t:.3} s (at most {a:.2} m/s)"),
            FindingKind::Seam => {
                write!(f, "{what} jumps at the loop's wrap ({t:.3} s): {v:.1} where at most {a:.1} (° or m/s)")
            }
            FindingKind::Below => {
                write!(f, "{what}'s sole is {:.1} cm below the floor at {t:.3} s", (a - v) * 100.0)
            }
            FindingKind::Lifted => {
                write!(f, "{what}'s sole lifts {:.1} cm off the floor at {t:.3} s, where it was down", (v - a) * 100.0)
            }
        }
    }
}

/// A playback judged, by itself or against the motion it came from.
#[derive(Debug, Clone)]
pub struct Report {
    pub figures: Figures,
    /// The source's figures, where there is a source.
    pub source: Option<Figures>,
    pub findings: Vec<Finding>,
    /// The names of the tracks (for saying which bone a figure is of).
    pub names: Vec<String>,
    /// The samples' times (for saying when).
    pub times: Vec<f64>,
    pub rate: f64,
    /// Whether where the play starts again was judged (a loop, or against a source).
    pub wrap_judged: bool,
}

/// Judges `p` against `limits`, by itself or against `source` (the same motion before a statement
/// changed it, played the same way: its tracks are matched by node, then by name).
pub fn judge(p: &Playback, source: Option<&Playback>, limits: &Limits) -> Report {
    let figures = Figures::of(p);
    let own = source.map(Figures::of);
    let names: Vec<String> = p.tracks.iter().map(|t| t.name.clone()).collect();
    let times: Vec<f64> = p.samples.iter().map(|s| s.time).collect();
    let mut findings = Vec::new();
    let src_turn = own.as_ref().and_then(|f| f.any_turn()).map(|s| s.value);
    let src_speed = own.as_ref().and_then(|f| f.any_speed()).map(|s| s.value);
    let max_turn = src_turn.map(|t| t + limits.turn).unwrap_or(limits.turn);
    let max_speed = src_speed.map(|v| v * limits.speed_factor + limits.speed).unwrap_or(limits.speed);
    // A motion that plays once, or a story, by itself may end elsewhere than it began (seated, the
    // ball at rest down the lane): where it starts again is judged against a source's, or in a loop.
    let judge_wrap = source.is_some() || p.looping;
    // Each track's worst step past the limits, once per track.
    for (i, name) in names.iter().enumerate().take(p.tracks.len()) {
        let mut turn: Option<Step> = None;
        let mut speed: Option<Step> = None;
        for k in 0..p.samples.len().saturating_sub(1) {
            if !judge_wrap && p.wrap == Some(k + 1) {
                continue;
            }
            let (t, v) = step(p, i, k);
            if t > max_turn && p.tracks[i].figure.is_some() {
                worse(&mut turn, Step { value: t, track: i, k });
            }
            if v > max_speed {
                worse(&mut speed, Step { value: v, track: i, k });
            }
        }
        for (s, kind, against) in [(turn, FindingKind::Turn, max_turn), (speed, FindingKind::Speed, max_speed)] {
            let Some(s) = s else { continue };
            let kind = if p.wrap == Some(s.k + 1) { FindingKind::Seam } else { kind };
            findings.push(Finding { kind, what: name.clone(), time: times[s.k], value: s.value, against });
        }
    }
    feet(p, source, limits, &mut findings);
    findings.sort_by(|a, b| a.time.total_cmp(&b.time));
    Report { figures, source: own, findings, names, times, rate: p.rate, wrap_judged: judge_wrap }
}

/// Soles below the floor (by themselves) or below the source's, and soles lifted where the source's
/// were down: the worst instant of each foot, for each.
fn feet(p: &Playback, source: Option<&Playback>, limits: &Limits, out: &mut Vec<Finding>) {
    for (i, t) in p.tracks.iter().enumerate().filter(|(_, t)| t.foot) {
        let j = source.and_then(|s| s.track_of(t.node).or_else(|| s.track_named(&t.name)));
        // The worst instant of each: (how far, the sole's height, what it is measured from, sample).
        let mut below: Option<(f64, f64, f64, usize)> = None;
        let mut lifted: Option<(f64, f64, f64, usize)> = None;
        for (k, s) in p.samples.iter().enumerate() {
            let y = s.low[i];
            if !y.is_finite() {
                continue;
            }
            let src = j.and_then(|j| source?.samples.get(k).map(|q| q.low[j])).filter(|y| y.is_finite());
            let base = src.map_or(limits.floor, |sy| sy.min(limits.floor));
            let depth = base - y;
            if depth > limits.below && below.is_none_or(|w| depth > w.0) {
                below = Some((depth, y, base, k));
            }
            if let Some(sy) = src
                && sy <= limits.floor + DOWN
                && y - sy > limits.lifted
                && lifted.is_none_or(|w| y - sy > w.0)
            {
                lifted = Some((y - sy, y, sy, k));
            }
        }
        for (worst, kind) in [(below, FindingKind::Below), (lifted, FindingKind::Lifted)] {
            if let Some((_, y, from, k)) = worst {
                out.push(Finding { kind, what: t.name.clone(), time: p.samples[k].time, value: y, against: from });
            }
        }
    }
}

impl Report {
    /// Whether nothing looks wrong.
    /// What a statement's result says of it: the figures, then the first `most` findings.
    pub fn notes(&self, most: usize) -> Vec<String> {
        std::iter::once(self.summary()).chain(self.findings.iter().take(most).map(|f| f.to_string())).collect()
    }

    pub fn passes(&self) -> bool {
        self.findings.is_empty()
    }

    /// The figures in a line: "as played at 120 Hz: bones turn at most 0.7° a step (r_shoulder at
    /// 1.533 s; before 0.60°), joints move at most 0.56 m/s (…), where it starts again 0.4° and
    /// 0.30 m/s, lowest sole l_ankle at +0.000 m".
    pub fn summary(&self) -> String {
        let own = |s: Option<Step>, unit: &str| s.map(|s| format!("; before {:.2}{unit}", s.value)).unwrap_or_default();
        let src = self.source.as_ref();
        let mut parts = Vec::new();
        if let Some(t) = self.figures.turn {
            let before = own(src.and_then(|f| f.turn), "°");
            let (who, when) = (&self.names[t.track], self.times[t.k]);
            parts.push(format!("bones turn at most {:.1}° a step ({who} at {when:.3} s{before})", t.value));
        }
        if let Some(v) = self.figures.speed {
            let before = own(src.and_then(|f| f.speed), " m/s");
            let (who, when) = (&self.names[v.track], self.times[v.k]);
            parts.push(format!("joints move at most {:.2} m/s ({who} at {when:.3} s{before})", v.value));
        }
        if self.wrap_judged
            && let (Some(t), Some(v)) = (self.figures.wrap_turn, self.figures.wrap_speed)
        {
            parts.push(format!("where it starts again {:.1}° and {:.2} m/s", t.value, v.value));
        }
        if let Some((i, y, _)) = self.figures.feet.iter().min_by(|a, b| a.1.total_cmp(&b.1)) {
            parts.push(format!("lowest sole {} at {:+.3} m", self.names[*i], y));
        }
        if parts.is_empty() {
            parts.push("nothing moves".into());
        }
        format!("as played at {:.0} Hz: {}", self.rate, parts.join(", "))
    }
}
