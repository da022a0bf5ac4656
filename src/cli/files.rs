//! `check`, `fmt`, `info` and `pose`: commands on VRML97 files.

use super::out::{say, tell};
use std::path::Path;
use std::process::ExitCode;

use animdb::scene::{hanim, motion, summary};
use animdb::vrml::{self, Parsed};

use super::db::DbArgs;
use super::source::read_file as read;

fn print_warnings(p: &Parsed) {
    for w in &p.warnings {
        tell!("{w}");
    }
}

/// What `check` says of one file (`--json`: one of these a file).
#[derive(serde::Serialize)]
struct Checked {
    file: String,
    ok: bool,
    nodes: usize,
    routes: usize,
    protos: usize,
    joints: usize,
    motions: usize,
    /// Each on one line (`file:line:col: warning: …`).
    warnings: Vec<String>,
    error: Option<String>,
    /// What the text output shows: each warning or the error in full, its line quoted.
    #[serde(skip)]
    shown: Vec<String>,
}

fn checked(f: &Path, read: Result<Parsed, Box<animdb::diagnostic::Diagnostic>>) -> Checked {
    use animdb::diagnostic::Form;
    let file = f.display().to_string();
    match read {
        Ok(p) => {
            let s = &p.scene;
            Checked {
                file,
                ok: true,
                nodes: {
                    let mut n = 0;
                    s.for_each_reachable(|_| n += 1);
                    n
                },
                routes: s.routes().len(),
                protos: s.protos.len(),
                joints: hanim::humanoids(s).iter().map(|h| hanim::joints_under(s, *h).len()).sum(),
                motions: motion::motions(s).len(),
                warnings: p.warnings.iter().map(|w| w.diagnostic().render(Form::Line)).collect(),
                error: None,
                shown: p.warnings.iter().map(|w| w.to_string()).collect(),
            }
        }
        Err(e) => Checked {
            file,
            ok: false,
            nodes: 0,
            routes: 0,
            protos: 0,
            joints: 0,
            motions: 0,
            warnings: Vec::new(),
            error: Some(e.render(Form::Line)),
            shown: vec![e.to_string()],
        },
    }
}

pub fn check(files: &[std::path::PathBuf], quiet: bool, as_json: bool) -> Result<ExitCode, String> {
    let mut failed = false;
    let mut all = Vec::new();
    for f in files {
        let c = checked(f, super::source::read_diagnosed(f));
        failed |= !c.ok;
        if as_json {
            all.push(c);
            continue;
        }
        if !c.ok {
            c.shown.iter().for_each(|e| tell!("{e}"));
            continue;
        }
        if !quiet {
            c.shown.iter().for_each(|w| tell!("{w}"));
        }
        let warn = match c.warnings.len() {
            0 => String::new(),
            n => format!(", {}", super::out::count(n, "warning")),
        };
        say!(
            "{}: ok: {}, {}, {}, {}, {}{warn}",
            c.file,
            super::out::count(c.nodes, "node"),
            super::out::count(c.routes, "route"),
            super::out::count(c.protos, "proto"),
            super::out::count(c.joints, "joint"),
            super::out::count(c.motions, "motion"),
        );
    }
    if as_json {
        super::json::print(&all)?;
    }
    Ok(if failed { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}

pub fn fmt(file: &Path) -> Result<ExitCode, String> {
    let p = read(file)?;
    print_warnings(&p);
    let text = vrml::write(&p.scene);
    super::out::data(&text);
    Ok(ExitCode::SUCCESS)
}

fn json<T: serde::Serialize>(v: &T) -> Result<ExitCode, String> {
    say!("{}", serde_json::to_string_pretty(v).map_err(|e| e.to_string())?);
    Ok(ExitCode::SUCCESS)
}

pub fn info(source: &str, db: &DbArgs, as_json: bool) -> Result<ExitCode, String> {
    let p = super::source::read(source, db)?;
    let info = summary::info(&p.scene);
    if as_json {
        return json(&info);
    }
    print_warnings(&p);
    say!("{source}: {}, {}", super::out::count(info.nodes, "node"), super::out::count(info.routes, "route"));
    if !info.protos.is_empty() {
        say!("protos: {}", info.protos.join(", "));
    }
    say!("models ({}):", info.models.len());
    for m in &info.models {
        say!("  {} ({}, {})", m.name, m.node_type, super::out::count(m.shapes, "shape"));
    }
    say!("humanoids ({}):", info.humanoids.len());
    for h in &info.humanoids {
        say!("  {} ({})", h.name, super::out::count(h.joints.len(), "joint"));
        for j in &h.joints {
            let def = j.def.as_deref().map(|d| format!(" [{d}]")).unwrap_or_default();
            say!("    {}{}{def}", "  ".repeat(j.depth), j.name);
        }
    }
    say!("motions ({}):", info.motions.len());
    for m in &info.motions {
        let plays = match (m.starts, m.ends) {
            (Some(a), Some(b)) => format!("plays {a}-{b} s"),
            (Some(a), None) => format!("plays from {a} s on"),
            _ => "waits to be started".to_string(),
        };
        say!(
            "  {}: {} s{}, {plays}, {}, {} -> {}",
            m.name,
            m.duration,
            if m.looping { " looping" } else { "" },
            super::out::count(m.keys, "key"),
            super::out::count(m.interpolators, "interpolator"),
            m.targets.join(", ")
        );
    }
    Ok(ExitCode::SUCCESS)
}

pub fn pose(
    source: &str,
    db: &DbArgs,
    motion_name: Option<&str>,
    time: f64,
    as_json: bool,
) -> Result<ExitCode, String> {
    if !time.is_finite() {
        return Err(format!("error: --time must be a finite number of seconds, not {time}"));
    }
    let p = super::source::read(source, db)?;
    let motions = motion::motions(&p.scene);
    let chosen = match motion_name {
        None => None,
        Some(name) => Some(motion::find_motion(&motions, &p.scene, name).ok_or_else(|| {
            let names: Vec<&str> = motions.iter().map(|m| m.name.as_str()).collect();
            let hint = vrml::error::suggest(name, names.iter().copied())
                .map(|s| format!("; did you mean {s}?"))
                .unwrap_or_default();
            format!(
                "error: {source} has no motion {name}{hint} (its motions: {})",
                if names.is_empty() { "none".into() } else { names.join(", ") }
            )
        })?),
    };
    let report = summary::pose(&p.scene, time, chosen);
    if as_json {
        return json(&report);
    }
    print_warnings(&p);
    let fmt3 = |p: [f64; 3]| format!("{:>10.5} {:>10.5} {:>10.5}", p[0], p[1], p[2]);
    say!("t = {time}{}", report.motion.as_deref().map(|m| format!(" (motion {m})")).unwrap_or_default());
    if !report.joints.is_empty() {
        say!("joints:");
        for j in &report.joints {
            say!("  {:<16} {}", j.name, fmt3(j.position));
        }
    }
    if !report.nodes.is_empty() {
        say!("nodes:");
        for n in &report.nodes {
            say!("  {:<24} {}", n.name, fmt3(n.position));
        }
    }
    Ok(ExitCode::SUCCESS)
}
