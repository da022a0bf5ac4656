//! A motion sampled as a browser plays it: at its display's rate, between the keys (slerp for
//! rotations, as VRML97 interpolates), over one cycle and across the wrap of a loop.

use nalgebra::UnitQuaternion;

use crate::scene::eval::{EvalOptions, Evaluation, Placement, Prepared};
use crate::scene::hanim::HAnim;
use crate::scene::math::{self, Vec3};
use crate::scene::motion::Motion;
use crate::scene::{NodeId, Scene};

/// The display rate motions are judged at: a fast monitor's, so that what a slower one skips is seen.
pub const RATE: f64 = 120.0;

/// Most samples one playback takes (ten minutes at 120 Hz): a longer story is judged on its first part.
pub const MAX_SAMPLES: usize = 72_000;

/// A sole this close to the lowest its figure comes is on the floor (metres).
pub const DOWN: f64 = 0.01;

/// What is followed as it plays: a joint of a figure, or an object a motion moves.
#[derive(Debug, Clone, PartialEq)]
pub struct Track {
    pub node: NodeId,
    /// Its H-Anim name, else its DEF name.
    pub name: String,
    /// Which figure it belongs to (an index into [`Playback::figures`]); `None` for an object.
    pub figure: Option<usize>,
    /// A foot: a limb end of its figure that comes down to the figure's lowest level.
    pub foot: bool,
}

/// One figure: a skeleton's root joint, with the name of the model it is.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    pub root: NodeId,
    pub name: String,
}

/// Every track's state at one instant.
#[derive(Debug, Clone)]
pub struct Sample {
    pub time: f64,
    /// World position of each track (a joint's centre, an object's origin).
    pub position: Vec<Vec3>,
    /// Each track's orientation in the world: how its bone points, whatever turned it.
    pub rotation: Vec<UnitQuaternion<f64>>,
    /// For feet, the height of the lowest point of the limb that ends in them (the sole); NaN for
    /// other tracks.
    pub low: Vec<f64>,
}

/// A motion (or a whole scene) played at [`RATE`].
#[derive(Debug, Clone)]
pub struct Playback {
    pub rate: f64,
    pub tracks: Vec<Track>,
    pub figures: Vec<Figure>,
    pub samples: Vec<Sample>,
    /// Where the play starts again (a loop's next cycle, a motion that plays once played again): the
    /// index of the first sample after its end.
    pub wrap: Option<usize>,
    /// How long one play lasts (a cycle, or the story), seconds.
    pub length: f64,
    /// Whether it is meant to go on where it starts again (a loop): a motion that plays once, or a
    /// story, may end elsewhere than it began.
    pub looping: bool,
}

fn label(scene: &Scene, id: NodeId) -> String {
    let n = scene.node(id);
    n.field("name")
        .and_then(|v| v.as_str())
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .or_else(|| n.def.map(str::to_string))
        .unwrap_or_else(|| format!("node {}", id.0))
}

fn is_joint(scene: &Scene, id: NodeId) -> bool {
    scene.node(id).hanim() == Some(HAnim::Joint)
}

/// The index of a placement's nearest enclosing joint placement.
fn joint_above(scene: &Scene, pl: &[Placement], k: usize) -> Option<usize> {
    let mut at = pl[k].parent;
    while let Some(p) = at {
        if is_joint(scene, pl[p].node) {
            return Some(p);
        }
        at = pl[p].parent;
    }
    None
}

/// The rotation part of a world transform, its scale taken out.
fn orientation(m: &math::Mat4) -> UnitQuaternion<f64> {
    let mut r: nalgebra::Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    for mut c in r.column_iter_mut() {
        let n = c.norm();
        if n > 1e-12 {
            c /= n;
        }
    }
    // A world transform without shear leaves the columns orthonormal once their scale is out: the
    // quaternion is read off directly. With shear (a non-uniform scale under a turn) the nearest
    // rotation is found iteratively, which is ten times slower and rarely needed.
    let off = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
    if off < 1e-9 {
        let q = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(r));
        return UnitQuaternion::new_normalize(q.into_inner());
    }
    UnitQuaternion::from_matrix(&r)
}

/// The height of the lowest point of what hangs under placement `k` (its geometry), or of its origin.
fn lowest(ev: &Evaluation, pl: &[Placement], k: usize) -> f64 {
    crate::scene::bounds::lowest(ev, pl, Some(k)).unwrap_or_else(|| ev.position(&pl[k]).y)
}

/// A figure's name: the nearest named node above its skeleton that is no part of one (the Humanoid,
/// the dog's Transform), else its root joint's.
fn figure_name(scene: &Scene, pl: &[Placement], root: usize) -> String {
    let mut at = pl[root].parent;
    while let Some(p) = at {
        let n = scene.node(pl[p].node);
        if !matches!(n.hanim(), Some(HAnim::Segment | HAnim::Joint))
            && let Some(l) = n.label()
        {
            return l.to_string();
        }
        at = pl[p].parent;
    }
    label(scene, pl[root].node)
}

/// What a playback follows, found on the first instant's placements.
struct Plan {
    tracks: Vec<Track>,
    figures: Vec<Figure>,
    /// Each track's placement, by index into an instant's placements.
    at: Vec<usize>,
    /// For a figure's limb ends, the placement whose geometry is the limb ending in it (from the
    /// joint above): its lowest point is the sole, when the limb is a leg.
    limb: Vec<Option<usize>>,
}

/// Every joint under the placements, and every node in `moved` (what the motions move, joints or
/// not), each once; figures by their skeleton's root joint.
fn plan(scene: &Scene, pl: &[Placement], moved: &[NodeId]) -> Plan {
    let mut tracks = Vec::new();
    let mut figures: Vec<Figure> = Vec::new();
    let mut at = Vec::new();
    let mut above = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for (k, p) in pl.iter().enumerate() {
        let joint = is_joint(scene, p.node);
        if !(joint || moved.contains(&p.node)) || !seen.insert(p.node) {
            continue;
        }
        let up = joint.then(|| joint_above(scene, pl, k)).flatten();
        let figure = joint.then(|| {
            let mut root = k;
            while let Some(up) = joint_above(scene, pl, root) {
                root = up;
            }
            let node = pl[root].node;
            figures.iter().position(|f| f.root == node).unwrap_or_else(|| {
                figures.push(Figure { root: node, name: figure_name(scene, pl, root) });
                figures.len() - 1
            })
        });
        tracks.push(Track { node: p.node, name: label(scene, p.node), figure, foot: false });
        at.push(k);
        above.push(up);
    }
    let parents: std::collections::HashSet<usize> = above.iter().flatten().copied().collect();
    let limb = (0..tracks.len())
        .map(|i| (tracks[i].figure.is_some() && !parents.contains(&at[i])).then(|| above[i].unwrap_or(at[i])))
        .collect();
    Plan { tracks, figures, at, limb }
}

/// Marks the feet: of each figure's limb ends, those whose limb comes, at some instant, within 3 cm of
/// the lowest any of them comes. The hand of a figure that stands is not one; all four paws of a dog
/// that lifts one to kick are. Other tracks' lows become NaN.
fn mark_feet(tracks: &mut [Track], figures: usize, samples: &mut [Sample]) {
    let low_of = |i: usize, s: &[Sample]| s.iter().map(|s| s.low[i]).fold(f64::INFINITY, f64::min);
    for f in 0..figures {
        let ends: Vec<usize> =
            (0..tracks.len()).filter(|&i| tracks[i].figure == Some(f) && samples[0].low[i].is_finite()).collect();
        let floor = ends.iter().map(|&i| low_of(i, samples)).fold(f64::INFINITY, f64::min);
        for i in ends {
            tracks[i].foot = low_of(i, samples) <= floor + 0.03;
        }
    }
    for (i, t) in tracks.iter().enumerate() {
        if !t.foot {
            for s in samples.iter_mut() {
                s.low[i] = f64::NAN;
            }
        }
    }
}

/// The instants of one play of `length` seconds at `rate`, as (the time evaluated, the time it is
/// shown at): from 0 on every 1/rate, the last at the end, then one step into the next play, so that
/// the wrap is played too: a loop goes on into its next cycle, and a motion that plays once starts
/// again (as a browser shows it when the file's clock loops).
fn instants(length: f64, rate: f64, looping: bool) -> (Vec<(f64, f64)>, usize) {
    let h = 1.0 / rate;
    let n = ((length * rate) - 1e-9).ceil().max(1.0) as usize;
    let n = n.min(MAX_SAMPLES);
    let mut times: Vec<(f64, f64)> = (0..n).map(|k| (k as f64 * h, k as f64 * h)).collect();
    times.push((length, length));
    let wrap = times.len();
    let next = n as f64 * h;
    let shown = if next > length + 1e-9 { next } else { length + h };
    times.push((if looping { shown } else { shown - length }, shown));
    (times, wrap)
}

/// What one instant shows of each track: its position, orientation and sole, or nothing where it is
/// not shown then.
type Seen = Vec<Option<(Vec3, UnitQuaternion<f64>, f64)>>;

/// Instants evaluated each on their own, so the times are shared among the cores: fewer than this
/// would cost more to hand out than to play.
const SHARED_FROM: usize = 64;

/// Plays what `scene` shows at the `times` under `opts` and follows every joint under `roots` and
/// every node of `moved`, on as many threads as the machine has cores.
fn play(
    scene: &Scene,
    roots: &[NodeId],
    moved: &[NodeId],
    times: &[(f64, f64)],
    opts: &EvalOptions,
) -> (Vec<Track>, Vec<Figure>, Vec<Sample>) {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()).min(8);
    play_on(scene, roots, moved, times, opts, cores)
}

/// [`play`] on at most `cores` threads.
fn play_on(
    scene: &Scene,
    roots: &[NodeId],
    moved: &[NodeId],
    times: &[(f64, f64)],
    opts: &EvalOptions,
    cores: usize,
) -> (Vec<Track>, Vec<Figure>, Vec<Sample>) {
    let prepared = Prepared::new(scene);
    let Some(&(first, _)) = times.first() else { return (Vec::new(), Vec::new(), Vec::new()) };
    let p = {
        let ev = prepared.evaluate(first, opts);
        self::plan(scene, &ev.placements_from(roots), moved)
    };
    let see = |t: f64| -> Seen {
        let ev = prepared.evaluate(t, opts);
        let pl = ev.placements_from(roots);
        // A Switch or LOD may place other nodes at another time: the tracks are found again by node.
        let at: Vec<Option<usize>> =
            if p.at.iter().zip(&p.tracks).all(|(&k, t)| pl.get(k).is_some_and(|q| q.node == t.node)) {
                p.at.iter().map(|&k| Some(k)).collect()
            } else {
                p.tracks.iter().map(|t| pl.iter().position(|q| q.node == t.node)).collect()
            };
        at.iter()
            .enumerate()
            .map(|(i, k)| {
                let q = &pl[(*k)?];
                let low = match p.limb[i] {
                    Some(limb) if pl.get(limb).is_some() => lowest(&ev, &pl, limb),
                    _ => f64::NAN,
                };
                Some((ev.position(q), orientation(&q.world), low))
            })
            .collect()
    };
    // Each instant is evaluated from the scene alone, so runs of them play on threads of their own.
    let seen: Vec<Seen> = if cores > 1 && times.len() >= SHARED_FROM {
        let run = times.len().div_ceil(cores);
        std::thread::scope(|threads| {
            let handles: Vec<_> = times
                .chunks(run)
                .map(|part| threads.spawn(|| part.iter().map(|&(t, _)| see(t)).collect::<Vec<Seen>>()))
                .collect();
            handles.into_iter().flat_map(|h| h.join().expect("an instant plays without panicking")).collect()
        })
    } else {
        times.iter().map(|&(t, _)| see(t)).collect()
    };
    let mut samples: Vec<Sample> = Vec::with_capacity(times.len());
    for (&(_, shown), seen) in times.iter().zip(seen) {
        let n = seen.len();
        let mut s = Sample {
            time: shown,
            position: Vec::with_capacity(n),
            rotation: Vec::with_capacity(n),
            low: Vec::with_capacity(n),
        };
        for (i, now) in seen.into_iter().enumerate() {
            // Not shown now: it stays where it was last seen.
            let last = samples.last();
            let (position, rotation, low) = now.unwrap_or_else(|| {
                last.map(|l| (l.position[i], l.rotation[i], l.low[i])).unwrap_or((
                    Vec3::zeros(),
                    UnitQuaternion::identity(),
                    f64::NAN,
                ))
            });
            s.position.push(position);
            s.rotation.push(rotation);
            s.low.push(low);
        }
        samples.push(s);
    }
    let mut tracks = p.tracks;
    if !samples.is_empty() {
        mark_feet(&mut tracks, p.figures.len(), &mut samples);
    }
    (tracks, p.figures, samples)
}

impl Playback {
    /// Motion `m` of `scene` playing by itself from 0 (in the posture the scene's other motions leave
    /// its model in at `context`, if given), one cycle and, for a loop, its wrap: every joint of the
    /// model it moves, and what else it moves.
    pub fn of_motion(scene: &Scene, m: &Motion, context: Option<f64>) -> Playback {
        let roots = model_roots(scene, m);
        let (times, wrap) = instants(m.duration, RATE, m.looping);
        let opts = EvalOptions { solo: Some(m.sensor), context };
        let (tracks, figures, samples) = play(scene, &roots, &m.target_nodes(), &times, &opts);
        Playback { rate: RATE, tracks, figures, samples, wrap: Some(wrap), length: m.duration, looping: m.looping }
    }

    /// Motion `m` played by itself, seen only at its start and its end (what [`of_motion`] plays first
    /// and last): enough to say where a play takes what it moves.
    ///
    /// [`of_motion`]: Playback::of_motion
    pub fn ends_of_motion(scene: &Scene, m: &Motion) -> Playback {
        let roots = model_roots(scene, m);
        let opts = EvalOptions { solo: Some(m.sensor), context: None };
        let times = [(0.0, 0.0), (m.duration, m.duration)];
        let (tracks, figures, samples) = play(scene, &roots, &m.target_nodes(), &times, &opts);
        Playback {
            rate: 1.0 / m.duration.max(1e-9),
            tracks,
            figures,
            samples,
            wrap: None,
            length: m.duration,
            looping: m.looping,
        }
    }

    /// The whole scene on its own clocks, as a browser that has just opened it plays it: its story
    /// (the latest end of a clock that ends, or the longest cycle of those that loop) and, where a loop
    /// plays from the start, on across the wrap of the longest one.
    pub fn of_scene(scene: &Scene) -> Playback {
        let motions = crate::scene::motion::motions(scene);
        let runs: Vec<crate::scene::clock::Run> = motions
            .iter()
            .filter_map(|m| crate::scene::clock::Run::of(scene, m.sensor, &EvalOptions::default()))
            .collect();
        let ends = runs.iter().filter(|r| r.end.is_finite()).map(|r| r.end).fold(0.0f64, f64::max);
        let endless = runs.iter().filter(|r| !r.end.is_finite() && r.start <= 1e-9).map(|r| r.cycle).reduce(f64::max);
        let later = runs.iter().filter(|r| !r.end.is_finite()).map(|r| r.start.max(0.0) + r.cycle).fold(0.0, f64::max);
        let length = ends.max(later).max(endless.unwrap_or(0.0));
        let length = if length > 0.0 { length } else { 1.0 };
        // A master clock's wrap (a file animdb wrote) is its cycle's end, the story's: it is played
        // across. A story that ends stays at its end.
        let looping = endless.is_some_and(|c| (c - length).abs() < 1e-9);
        let (mut times, wrap) = instants(length, RATE, true);
        if !looping {
            times.pop();
        }
        let moved: Vec<NodeId> = motions.iter().flat_map(|m| m.target_nodes()).collect();
        let (tracks, figures, samples) = play(scene, &scene.roots(), &moved, &times, &EvalOptions::default());
        Playback { rate: RATE, tracks, figures, samples, wrap: looping.then_some(wrap), length, looping: false }
    }

    /// The track following `node`.
    pub fn track_of(&self, node: NodeId) -> Option<usize> {
        self.tracks.iter().position(|t| t.node == node)
    }

    /// The track called `name` (an H-Anim or DEF name).
    pub fn track_named(&self, name: &str) -> Option<usize> {
        self.tracks.iter().position(|t| t.name == name)
    }
}

/// Motions played, kept for the next statement that plays them again: a RETARGET nudged in the view
/// changes its result, not its source, and each try judges a result against the same source. Keyed
/// by the scene itself (compared whole: a pass over its nodes, where a play evaluates it hundreds of
/// times), the motion's clock and the context.
#[derive(Debug, Default)]
pub struct Plays {
    kept: std::cell::RefCell<Vec<Played>>,
}

/// A play kept: the scene, the motion's clock and the context it was played in, and the play.
type Played = (Scene, NodeId, Option<f64>, std::rc::Rc<Playback>);

/// How many plays [`Plays`] keeps: a statement judges against one source, the next preview again.
const KEPT_PLAYS: usize = 2;

impl Plays {
    /// [`Playback::of_motion`], played once for a scene, motion and context however often it is asked.
    pub fn of_motion(&self, scene: &Scene, m: &Motion, context: Option<f64>) -> std::rc::Rc<Playback> {
        let found = self
            .kept
            .borrow()
            .iter()
            .find_map(|(s, sensor, c, p)| (*sensor == m.sensor && *c == context && s == scene).then(|| p.clone()));
        if let Some(p) = found {
            return p;
        }
        let p = std::rc::Rc::new(Playback::of_motion(scene, m, context));
        let mut kept = self.kept.borrow_mut();
        if kept.len() >= KEPT_PLAYS {
            kept.remove(0);
        }
        kept.push((scene.clone(), m.sensor, context, p.clone()));
        p
    }
}

/// The top-level nodes that hold what the motion moves: its model, with all that places it.
pub fn model_roots(scene: &Scene, m: &Motion) -> Vec<NodeId> {
    let targets = m.target_nodes();
    let roots = scene.roots();
    let found: Vec<NodeId> = roots
        .iter()
        .copied()
        .filter(|r| {
            let nodes: std::collections::HashSet<NodeId> = crate::scene::edit::subtree(scene, *r).into_iter().collect();
            targets.iter().any(|t| nodes.contains(t))
        })
        .collect();
    if found.is_empty() { roots } else { found }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_play_is_played_across_its_wrap() {
        let (t, wrap) = instants(1.0, 4.0, true);
        let shown: Vec<f64> = t.iter().map(|t| t.1).collect();
        assert_eq!(shown, vec![0.0, 0.25, 0.5, 0.75, 1.0, 1.25]);
        assert_eq!((wrap, t[5].0), (5, 1.25));
        let (t, wrap) = instants(0.9, 4.0, true);
        let shown: Vec<f64> = t.iter().map(|t| t.1).collect();
        assert_eq!(shown, vec![0.0, 0.25, 0.5, 0.75, 0.9, 1.0]);
        assert_eq!(wrap, 5);
        // Played once, the next play starts from 0 again.
        let (t, _) = instants(0.9, 4.0, false);
        assert_eq!(t[5], (1.0 - 0.9, 1.0));
    }

    #[test]
    fn a_play_shared_among_threads_is_the_play_on_one() {
        let (_, scene) = crate::sample::scenes::dog_kicking();
        let m = crate::scene::motion::motions(&scene).remove(0);
        let (times, _) = instants(m.duration, RATE, m.looping);
        assert!(times.len() >= SHARED_FROM, "enough instants to be shared: {}", times.len());
        let opts = EvalOptions { solo: Some(m.sensor), context: None };
        let roots = model_roots(&scene, &m);
        let one = play_on(&scene, &roots, &m.target_nodes(), &times, &opts, 1);
        let three = play_on(&scene, &roots, &m.target_nodes(), &times, &opts, 3);
        assert_eq!(one.0, three.0);
        assert_eq!(one.2.len(), three.2.len());
        for (a, b) in one.2.iter().zip(&three.2) {
            assert_eq!((a.time, &a.position, &a.rotation), (b.time, &b.position, &b.rotation));
            assert!(a.low.iter().zip(&b.low).all(|(x, y)| x == y || (x.is_nan() && y.is_nan())));
        }
        assert!(one.0.iter().any(|t| t.foot), "the dog stands on feet");
    }

    #[test]
    fn a_bone_is_oriented_as_the_nearest_rotation_of_its_transform() {
        let turned = crate::scene::math::transform_matrix(
            [0.2, 1.0, 0.0],
            [0.0; 3],
            [0.3, 1.0, -0.2, 2.1],
            [0.6; 3],
            [0.0, 0.0, 1.0, 0.0],
        );
        // Sheared: a non-uniform scale under a turn, where the nearest rotation is found iteratively.
        let sheared = turned
            * crate::scene::math::transform_matrix(
                [0.0; 3],
                [0.0; 3],
                [1.0, 0.0, 0.0, 0.8],
                [2.0, 0.5, 1.0],
                [0.0, 0.0, 1.0, 0.0],
            );
        for m in [turned, sheared] {
            let mut r: nalgebra::Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
            for mut c in r.column_iter_mut() {
                c /= c.norm();
            }
            let q = orientation(&m);
            assert!(q.angle_to(&UnitQuaternion::from_matrix(&r)) < 1e-9);
        }
    }

    #[test]
    fn a_source_is_played_once_for_the_results_judged_against_it() {
        let (_, scene) = crate::sample::scenes::dog_kicking();
        let m = crate::scene::motion::motions(&scene).remove(0);
        let plays = Plays::default();
        let first = plays.of_motion(&scene, &m, None);
        assert!(std::rc::Rc::ptr_eq(&first, &plays.of_motion(&scene.clone(), &m, None)));
        assert!(!std::rc::Rc::ptr_eq(&first, &plays.of_motion(&scene, &m, Some(0.5))));
        let mut moved = scene.clone();
        let dog = moved.find_def("dog").expect("the dog");
        crate::scene::edit::set_field(&mut moved, dog, "translation", crate::scene::FieldValue::Vec3f([1.0, 0.0, 0.0]));
        let again = plays.of_motion(&moved, &m, None);
        assert!(!std::rc::Rc::ptr_eq(&first, &again), "another scene is played again");
        assert_eq!(again.samples.len(), first.samples.len());
    }
}
