//! `lint`: every motion of a file or a stored object played as a browser plays it, and what looks wrong.

use std::process::ExitCode;

use animdb::lint::{self, FindingKind, Limits};
use animdb::scene::motion;

use super::db::DbArgs;
use super::out::say;

pub struct LintArgs<'a> {
    pub motion: Option<&'a str>,
    pub max_turn: f64,
    pub max_speed: f64,
    pub floor: f64,
    pub json: bool,
}

#[derive(serde::Serialize)]
struct Worst {
    what: String,
    time: f64,
    value: f64,
}

#[derive(serde::Serialize)]
struct Wrap {
    turn: f64,
    speed: f64,
}

#[derive(serde::Serialize)]
struct Found {
    kind: &'static str,
    what: String,
    time: f64,
    value: f64,
    limit: f64,
    message: String,
}

#[derive(serde::Serialize)]
struct PlayJson {
    /// `null` for the whole scene on its own clocks.
    motion: Option<String>,
    length: f64,
    looping: bool,
    /// Degrees in one step of 1/120 s.
    turn: Option<Worst>,
    /// Metres per second.
    speed: Option<Worst>,
    /// The step where the play starts again (a loop's wrap), where it is judged.
    wrap: Option<Wrap>,
    /// The lowest a foot's sole comes, metres.
    lowest_sole: Option<Worst>,
    findings: Vec<Found>,
}

#[derive(serde::Serialize)]
struct LintJson {
    source: String,
    rate: f64,
    ok: bool,
    plays: Vec<PlayJson>,
}

fn kind_name(k: FindingKind) -> &'static str {
    match k {
        FindingKind::Turn => "turn",
        FindingKind::Speed => "speed",
        FindingKind::Seam => "seam",
        FindingKind::Below => "below",
        FindingKind::Lifted => "lifted",
    }
}

fn finite(name: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() && v >= 0.0 || name == "--floor" && v.is_finite() {
        Ok(v)
    } else {
        Err(format!(
            "error: {name} takes a finite number{}, not {v}",
            if name == "--floor" { "" } else { " from 0 up" }
        ))
    }
}

pub fn lint(source: &str, db: &DbArgs, a: LintArgs) -> Result<ExitCode, String> {
    let limits = Limits {
        turn: finite("--max-turn", a.max_turn)?,
        speed: finite("--max-speed", a.max_speed)?,
        floor: finite("--floor", a.floor)?,
        ..Limits::ALONE
    };
    let p = super::source::read(source, db)?;
    let motions = motion::motions(&p.scene);
    let only = match a.motion {
        None => None,
        Some(name) => Some(motion::find_motion(&motions, &p.scene, name).ok_or_else(|| {
            let names: Vec<&str> = motions.iter().map(|m| m.name.as_str()).collect();
            let hint = animdb::vrml::error::suggest(name, names.iter().copied())
                .map(|s| format!("; did you mean {s}?"))
                .unwrap_or_default();
            format!(
                "error: {} has no motion {}{hint} (its motions: {})",
                animdb::text::inert(source),
                animdb::text::inert(name),
                if names.is_empty() { "none".into() } else { animdb::text::inert(&names.join(", ")).into_owned() }
            )
        })?),
    };
    let plays = lint::plays(&p.scene, only, &limits);
    let ok = plays.iter().all(|p| p.report.passes());
    let code = if ok { ExitCode::SUCCESS } else { ExitCode::FAILURE };
    if a.json {
        let out =
            LintJson { source: source.to_string(), rate: lint::RATE, ok, plays: plays.iter().map(play_json).collect() };
        say!("{}", serde_json::to_string_pretty(&out).map_err(|e| e.to_string())?);
        return Ok(code);
    }
    if plays.is_empty() {
        say!("{}: no motion", animdb::text::inert(source));
    }
    for play in &plays {
        let what = match &play.motion {
            Some(m) => format!("{} ({:.3} s{})", m, play.length, if play.looping { ", loops" } else { "" }),
            None => format!("the scene on its clocks ({:.3} s)", play.length),
        };
        say!("{}: {}", animdb::text::inert(&what), animdb::text::inert(&play.report.summary()));
        for f in &play.report.findings {
            say!("  {}", animdb::text::inert(&f.to_string()));
        }
    }
    Ok(code)
}

fn play_json(p: &lint::Play) -> PlayJson {
    let r = &p.report;
    let worst = |s: Option<lint::judge::Step>| {
        s.map(|s| Worst { what: r.names[s.track].clone(), time: r.times[s.k], value: s.value })
    };
    PlayJson {
        motion: p.motion.clone(),
        length: p.length,
        looping: p.looping,
        turn: worst(r.figures.turn),
        speed: worst(r.figures.speed),
        wrap: match (r.wrap_judged, r.figures.wrap_turn, r.figures.wrap_speed) {
            (true, Some(t), Some(v)) => Some(Wrap { turn: t.value, speed: v.value }),
            _ => None,
        },
        lowest_sole: r.figures.feet.iter().min_by(|a, b| a.1.total_cmp(&b.1)).map(|(i, y, k)| Worst {
            what: r.names[*i].clone(),
            time: r.times[*k],
            value: *y,
        }),
        findings: r
            .findings
            .iter()
            .map(|f| Found {
                kind: kind_name(f.kind),
                what: f.what.clone(),
                time: f.time,
                value: f.value,
                limit: f.against,
                message: f.to_string(),
            })
            .collect(),
    }
}
