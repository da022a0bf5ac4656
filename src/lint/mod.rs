//! Motions judged as they play. A VRML browser does not show keys: it interpolates between them
//! (slerp for rotations) at its display's rate, so a result exact at every key can still thrash an
//! arm between two of them, jump at a loop's wrap or put a foot through the floor. This module plays
//! a motion at 120 Hz ([`sample`]) and says what looks wrong ([`judge`]): by itself, or against the
//! motion a statement made it from.

pub mod judge;
pub mod sample;

pub use judge::{Figures, Finding, FindingKind, Limits, Report, judge};
pub use sample::{Playback, Plays, RATE};

use crate::scene::Scene;
use crate::scene::motion::{self, Motion};

/// The longest motion a statement's result is judged as played (seconds): 120 samples a second of
/// a whole scene each; a motion a thousand plays long is judged by its plays, not sample by sample.
pub const LONGEST: f64 = 30.0;

/// One play judged: a motion by itself, or the whole scene on its clocks.
#[derive(Debug, Clone)]
pub struct Play {
    /// The motion's name, or `None` for the scene as a browser opens it.
    pub motion: Option<String>,
    pub length: f64,
    pub looping: bool,
    pub report: Report,
}

/// Judges each motion of `scene` played by itself from 0 (only the one named `only`, if given), then,
/// without `only`, the whole scene on its own clocks (where it has more than one, or its one does not
/// start at 0): what `animdb lint` prints.
pub fn plays(scene: &Scene, only: Option<&Motion>, limits: &Limits) -> Vec<Play> {
    let all = motion::motions(scene);
    let chosen: Vec<&Motion> = match only {
        Some(m) => vec![m],
        None => all.iter().collect(),
    };
    let mut out: Vec<Play> = chosen
        .iter()
        .map(|m| Play {
            motion: Some(m.name.clone()),
            length: m.duration,
            looping: m.looping,
            report: judge(&Playback::of_motion(scene, m, None), None, limits),
        })
        .collect();
    let alone_is_all = all.len() == 1
        && crate::scene::clock::Run::of(scene, all[0].sensor, &Default::default()).is_some_and(|r| r.start == 0.0);
    if only.is_none() && !all.is_empty() && !alone_is_all {
        let p = Playback::of_scene(scene);
        out.push(Play { motion: None, length: p.length, looping: p.wrap.is_some(), report: judge(&p, None, limits) });
    }
    out
}

/// How far one play of a motion takes what it moves, and in how long.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Travel {
    pub seconds: f64,
    /// Over the ground (x and z), from where the play starts to where it ends.
    pub metres: f64,
}

impl Travel {
    /// Metres a second, on average over the play.
    pub fn speed(&self) -> f64 {
        if self.seconds > 0.0 { self.metres / self.seconds } else { 0.0 }
    }
}

/// Where motion `m` takes its model as it plays by itself: its figure's root (the object, for a
/// motion of a thing without a skeleton), from the first instant of a play to the last.
pub fn travel(scene: &Scene, m: &Motion) -> Option<Travel> {
    let p = Playback::ends_of_motion(scene, m);
    let root = p.figures.first().map(|f| f.root);
    let track = match root {
        Some(r) => p.track_of(r)?,
        None => p.tracks.iter().position(|t| t.figure.is_none())?,
    };
    let (a, b) = (p.samples.first()?.position[track], p.samples.last()?.position[track]);
    Some(Travel { seconds: m.duration, metres: (b.x - a.x).hypot(b.z - a.z) })
}

/// Motion `m` of `before` and the same motion after a statement changed it (`after`, where its
/// TimeSensor is the same node, or one of the same name), each played by itself as
/// [`Playback::of_motion`] plays it, the result judged against the source with
/// [`Limits::AGAINST_SOURCE`]. The joints named in `moved` were moved on purpose (a retarget's chain):
/// a foot among them may leave the floor. `None` when `after` no longer has the motion. The source is
/// played by `plays`, which keeps it for the next result judged against it.
pub fn against_source(
    before: &Scene,
    m: &Motion,
    after: &Scene,
    context: Option<f64>,
    moved: &[String],
    plays: &Plays,
) -> Option<Report> {
    let now = motion::motions(after);
    let changed = now
        .iter()
        .find(|n| n.sensor == m.sensor && after.node(n.sensor).def == before.node(m.sensor).def)
        .or_else(|| now.iter().find(|n| n.name == m.name))?;
    let source = plays.of_motion(before, m, context);
    let mut result = Playback::of_motion(after, changed, context);
    for t in result.tracks.iter_mut().filter(|t| moved.contains(&t.name)) {
        t.foot = false;
    }
    Some(judge(&result, Some(&source), &Limits::AGAINST_SOURCE))
}

/// Two scenes as a browser plays each on its own clocks (a scene before a statement and after it, as
/// written), the second judged against the first with [`Limits::AGAINST_SOURCE`], tracks matched by
/// name; the joints named in `moved` may leave the floor.
pub fn scene_against_source(before: &Scene, after: &Scene, moved: &[String]) -> Report {
    let source = Playback::of_scene(before);
    let mut result = Playback::of_scene(after);
    for t in result.tracks.iter_mut().filter(|t| moved.contains(&t.name)) {
        t.foot = false;
    }
    judge(&result, Some(&source), &Limits::AGAINST_SOURCE)
}
