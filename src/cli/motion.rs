//! `retarget` and `map`: commands on motions.

use super::out::{say, tell};
use std::path::Path;
use std::process::ExitCode;

use animdb::ik::retarget::{Keep, RetargetOptions, retarget};
use animdb::mapping::{auto_map, joint_names};
use animdb::scene::motion;
use animdb::vrml;
use nalgebra::Vector3;

fn read(path: &Path) -> Result<animdb::scene::Scene, String> {
    super::source::read_file(path).map(|p| p.scene)
}

fn parse_xyz(s: &str) -> Result<Vector3<f64>, String> {
    let v: Vec<f64> =
        s.split(',').map(|x| x.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| bad_xyz(s))?;
    match v.as_slice() {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Vector3::new(*x, *y, *z)),
        _ => Err(bad_xyz(s)),
    }
}

fn bad_xyz(s: &str) -> String {
    format!("error: --target takes X,Y,Z in metres (e.g. 0.1,0.3,0), not {s:?}")
}

pub struct RetargetArgs<'a> {
    pub source: &'a str,
    pub db: &'a super::db::DbArgs,
    pub motion: &'a str,
    pub target: &'a str,
    pub end_effector: Option<String>,
    pub keep: &'a [String],
    pub contact: Option<f64>,
    pub chain: usize,
    pub hold: bool,
    pub json: bool,
    pub output: &'a Path,
}

pub fn retarget_cmd(a: RetargetArgs) -> Result<ExitCode, String> {
    let target = parse_xyz(a.target)?;
    let keep: Vec<Keep> = a
        .keep
        .iter()
        .map(|k| Keep::parse(k).ok_or_else(|| format!("error: --keep takes JOINT:below:H or JOINT:above:H, not {k:?}")))
        .collect::<Result<_, _>>()?;
    if let Some(c) = a.contact
        && !(c > 0.0 && c <= 1.0)
    {
        return Err(format!("error: --contact is a fraction of the motion, above 0 and at most 1, not {c}"));
    }
    let scene = super::source::read(a.source, a.db)?.scene;
    let motions = motion::motions(&scene);
    let m = motion::find_motion(&motions, &scene, a.motion).ok_or_else(|| {
        let names: Vec<&str> = motions.iter().map(|m| m.name.as_str()).collect();
        let hint = vrml::error::suggest(a.motion, names.iter().copied())
            .map(|s| format!("; did you mean {s}?"))
            .unwrap_or_default();
        format!("error: {} has no motion {}{hint} (its motions: {})", a.source, a.motion, names.join(", "))
    })?;
    let opts = RetargetOptions {
        target,
        end_effector: a.end_effector,
        keep,
        contact: a.contact,
        chain_joints: a.chain,
        hold: a.hold,
        ..Default::default()
    };
    let r = retarget(&scene, m, &opts).map_err(|e| format!("error: {e}"))?;
    let text = vrml::write(&r.scene);
    let to_stdout = a.output == Path::new("-");
    if to_stdout && a.json {
        return Err("error: --json and -o - would both write to standard output: give -o a file".into());
    }
    // What the output does, read back from what was written: not what the solver aimed at.
    let back = if to_stdout {
        super::out::data(&text);
        vrml::read_str(&text)
            .map(|p| p.scene)
            .map_err(|e| format!("error: the retargeted scene does not read back: {e}"))?
    } else {
        animdb::ops::journal::write_atomically(a.output, text.as_bytes())
            .map_err(|e| format!("error: cannot write {}: {e}", a.output.display()))?;
        read(a.output)?
    };
    let contact = r.contact * m.duration;
    let measured = animdb::ik::retarget::measure(
        &back,
        &m.name,
        (&r.end_effector, r.tip),
        target,
        contact,
        &opts.keep,
        opts.fps,
        None,
    )
    .ok_or_else(|| format!("error: {} does not read back with motion {}", a.output.display(), m.name))?;
    let shortfalls = animdb::ik::retarget::shortfalls(&measured, 20);
    let out_of_reach = (measured.miss > 1e-3).then(|| {
        match animdb::ik::retarget::longer_chain_reaching(
            &animdb::ik::retarget::Plans::default().planner(&scene, m, opts.fps, opts.context),
            &opts,
            r.contact,
        ) {
            Some((n, added)) => format!(
                "the target is out of reach of this chain; with --chain {n} (adding {}) it reaches",
                added.join(", ")
            ),
            None => "the target is out of reach of this chain; no longer chain reaches it either".into(),
        }
    });
    if a.json {
        #[derive(serde::Serialize)]
        struct Retargeted<'a> {
            motion: &'a str,
            file: String,
            frames: usize,
            end_effector: &'a str,
            chain: &'a [String],
            /// Seconds into the motion at which the target is reached.
            contact: f64,
            /// Distance from the target then, in millimetres, measured on the file written.
            miss_mm: f64,
            warnings: Vec<String>,
        }
        return super::json::print(&Retargeted {
            motion: &m.name,
            file: a.output.display().to_string(),
            frames: r.frames.len(),
            end_effector: &r.end_effector,
            chain: &r.chain,
            contact,
            miss_mm: measured.miss * 1000.0,
            warnings: shortfalls.into_iter().chain(out_of_reach).collect(),
        });
    }
    let when = if !m.looping && r.contact >= 1.0 - 1e-9 { "at the end" } else { "at the contact" };
    tell!(
        "retargeted {} ({} frames): end effector {}, chain {}; {when} ({contact:.3} s) {:.2} mm from the target",
        m.name,
        r.frames.len(),
        r.end_effector,
        r.chain.join(" → "),
        measured.miss * 1000.0
    );
    for line in shortfalls.iter().chain(&out_of_reach) {
        tell!("warning: {line}");
    }
    Ok(ExitCode::SUCCESS)
}

pub fn map_cmd(
    (source, target): (&str, &str),
    db: &super::db::DbArgs,
    pairs: &[String],
    mirror: bool,
    json: bool,
) -> Result<ExitCode, String> {
    let explicit: Vec<(String, String)> = pairs
        .iter()
        .map(|p| {
            p.split_once('=')
                .map(|(a, b)| (a.trim().to_string(), b.trim().to_string()))
                .ok_or_else(|| format!("error: --pair takes SOURCE=TARGET, not {p:?}"))
        })
        .collect::<Result<_, _>>()?;
    let (s, t) = (super::source::read(source, db)?.scene, super::source::read(target, db)?.scene);
    let (sj, tj) = (joint_names(&s), joint_names(&t));
    animdb::mapping::check_pairs(&sj, &tj, &explicit).map_err(|e| {
        let file = if e.side() == "the source" { source } else { target };
        format!("error: {file}: {e}")
    })?;
    let mapping = auto_map(&sj, &tj, &explicit, mirror);
    if json {
        return super::json::print(&mapping);
    }
    say!("{source} ({}) -> {target} ({})", mapping.source_convention.as_str(), mapping.target_convention.as_str());
    for p in &mapping.pairs {
        say!("  {} -> {}  ({})", p.source, p.target, p.how.as_str());
    }
    if !mapping.unmatched_source.is_empty() {
        say!("unmatched in the source: {}", mapping.unmatched_source.join(", "));
    }
    if !mapping.unmatched_target.is_empty() {
        say!("unmatched in the target: {}", mapping.unmatched_target.join(", "));
    }
    Ok(ExitCode::SUCCESS)
}
