//! A motion that a limb starts by striking its object (the kick that sends the ball rolling) must be
//! struck hard enough: a ball struck leaves at most about twice as fast as what strikes it (an elastic
//! knock from a much heavier limb; a real one is slower), so a roll that leaves faster than that looks
//! launched by nothing. Where a statement leaves it so (the roll sped up by CHANGE SPEED, or used as it
//! is on a slow swing), the limb's motion is quickened into the touch, the pose at the touch kept, up to
//! [`MOST`] times as fast; beyond that it is said, not hidden.

use super::timing;
use crate::scene::clock::Run;
use crate::scene::eval::EvalOptions;
use crate::scene::motion::{self, Motion};
use crate::scene::touch::{self, Strike, Touch};
use crate::scene::{NodeId, Scene};

/// How much faster than the limb that strikes it a struck object may leave.
pub const LAUNCH_PER_STRIKE: f64 = 2.0;

/// The most a swing is quickened at the touch: much more, and the limb's own turns would be flung.
pub const MOST: f64 = 1.5;

/// How long (seconds, one deviation of the retiming) the quickening lasts around the touch: a snap
/// into the strike, the swing's other frames as they were.
const WIDTH: f64 = 0.03;

/// A touch more than this off the start of the object's motion did not start it (seconds).
const AT_START: f64 = 1.5 / 120.0;

/// Limb tips slower than this toward the object push it, they do not strike it (m/s).
const STRIKING: f64 = 0.05;

/// What [`strike_hard_enough`] did: what it says of it, and the motions of the limb it quickened.
#[derive(Debug, Clone)]
pub struct Quickened {
    pub note: String,
    pub limb: Vec<Motion>,
}

/// Makes the limb that starts the motion clocked by `sensor` (if a limb does: a touch at its start)
/// strike hard enough for how fast the motion leaves, and says what was done; nothing when it already
/// does, or when no limb starts it.
pub fn strike_hard_enough(scene: &mut Scene, sensor: NodeId) -> Option<Quickened> {
    let all = motion::motions(scene);
    let m = all.iter().find(|m| m.sensor == sensor)?;
    let object = match m.target_nodes().as_slice() {
        [one] => *one,
        _ => return None,
    };
    let start = Run::of(scene, sensor, &EvalOptions::default())?.start;
    let found = touch::first_touch(scene, object, start, 2.0 / 30.0)?;
    if (found.time - start).abs() > AT_START {
        return None;
    }
    let before = touch::strike(scene, object, &found)?;
    if before.toward < STRIKING || before.launch <= LAUNCH_PER_STRIKE * before.toward {
        return None;
    }
    // Every motion that moves the limb (its joints, or the body above them) is quickened alike.
    let limb: Vec<Motion> = all
        .iter()
        .filter(|s| s.sensor != sensor)
        .filter(|s| s.target_nodes().iter().any(|t| crate::scene::edit::subtree(scene, *t).contains(&found.node)))
        .cloned()
        .collect();
    if limb.is_empty() {
        return None;
    }
    let wanted = before.launch / LAUNCH_PER_STRIKE;
    let mut gain = 1.0;
    let mut now = before;
    // The toward speed is the tip's, measured as played: a second look corrects what the keys between
    // the display's frames left of the first.
    for _ in 0..3 {
        let more = ((wanted * 1.02 / now.toward) * gain).min(MOST) / gain;
        if more <= 1.0 + 1e-3 {
            break;
        }
        for s in &limb {
            let current = motion::motions(scene).into_iter().find(|n| n.sensor == s.sensor)?;
            quicken_at(scene, &current, found.time, more);
        }
        gain *= more;
        now = touch::strike(scene, object, &found)?;
        if now.toward >= wanted || gain >= MOST - 1e-9 {
            break;
        }
    }
    Some(Quickened { note: said(m, &limb, &found, before, now, gain), limb })
}

/// Quickens `m` by `gain` at scene time `t`, on its own cycle.
fn quicken_at(scene: &mut Scene, m: &Motion, t: f64, gain: f64) {
    let Some(run) = Run::of(scene, m.sensor, &EvalOptions::default()) else { return };
    let Some((fraction, true)) = run.state(t) else { return };
    timing::quicken(scene, m, fraction, gain, WIDTH / run.cycle.max(1e-9));
}

fn said(m: &Motion, limb: &[Motion], found: &Touch, before: Strike, now: Strike, gain: f64) -> String {
    let names: Vec<&str> = limb.iter().map(|s| s.name.as_str()).collect();
    let what = format!(
        "{} leaves at {:.2} m/s when {} strikes it at {:.3} s, moving toward it at {:.2} m/s",
        m.name, now.launch, found.joint, found.time, before.toward
    );
    if now.toward >= before.launch / LAUNCH_PER_STRIKE - 1e-3 {
        format!(
            "{what}: {} swings {gain:.2} times as fast into the strike ({:.2} m/s), as a struck object leaves at \
             most {LAUNCH_PER_STRIKE} times as fast as what strikes it",
            names.join(", "),
            now.toward
        )
    } else {
        format!(
            "{what}: {} swings {gain:.2} times as fast into it ({:.2} m/s), the most it may, and that is still \
             slow for it: slow {} or speed up the swing",
            names.join(", "),
            now.toward,
            m.name
        )
    }
}
