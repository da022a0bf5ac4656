//! `run`: statements of the operation language, from files or standard input.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use animdb::ops::journal::Journal;
use animdb::ops::parse_script;
use animdb::ops::session::{Session, Value};

use super::db::{DbArgs, open};

fn read_source(p: &Path) -> Result<(String, String), String> {
    if p == Path::new("-") {
        let mut s = String::new();
        std::io::stdin().read_to_string(&mut s).map_err(|e| format!("error: cannot read standard input: {e}"))?;
        return Ok(("<stdin>".into(), s));
    }
    let text = std::fs::read_to_string(p).map_err(|e| format!("{}: error: cannot read: {e}", p.display()))?;
    Ok((p.display().to_string(), text))
}

pub struct RunArgs<'a> {
    pub scripts: &'a [PathBuf],
    pub db: &'a DbArgs,
    pub output: Option<&'a Path>,
    pub scene: Option<&'a str>,
    pub keep_clocks: bool,
    pub json: bool,
    pub check: bool,
}

#[derive(serde::Serialize)]
struct Ran {
    file: String,
    line: usize,
    col: usize,
    statement: String,
    result: Option<String>,
    error: Option<String>,
}

pub fn run(a: RunArgs) -> Result<ExitCode, String> {
    let mut parsed = Vec::new();
    for p in a.scripts {
        let (name, text) = read_source(p)?;
        let stmts = parse_script(&text).map_err(|e| {
            let help = e.help.as_ref().map(|h| format!("\n  = help: {h}")).unwrap_or_default();
            let line_text = text.lines().nth(e.line.saturating_sub(1)).unwrap_or("");
            format!(
                "{name}:{}:{}: error: expected {}, found {}\n  | {line_text}{help}",
                e.line, e.col, e.expected, e.found
            )
        })?;
        parsed.extend(stmts.into_iter().map(|s| (name.clone(), s)));
    }
    if a.check {
        for (_, s) in &parsed {
            println!("{}", s.statement);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let store = std::cell::RefCell::new(open(a.db)?);
    let mut session = Session::new(&store);
    let mut journal = Journal::default();
    let mut log = Vec::new();
    let mut failed = false;
    let mut last_scene: Option<String> = None;
    for (file, s) in parsed {
        let text = s.statement.to_string();
        match journal.run(&mut session, s.statement.clone()) {
            Ok(made) => {
                if matches!(session.get(&made), Some(Value::Graph(_))) {
                    last_scene = Some(made.clone());
                }
                if !a.json {
                    println!("{text}\n  -> {made}");
                    for n in &session.notes {
                        println!("     {n}");
                    }
                }
                log.push(Ran { file, line: s.line, col: s.col, statement: text, result: Some(made), error: None });
            }
            Err(e) => {
                if !a.json {
                    eprintln!("{file}:{}:{}: error: {text}\n  {e}", s.line, s.col);
                }
                log.push(Ran {
                    file,
                    line: s.line,
                    col: s.col,
                    statement: text,
                    result: None,
                    error: Some(e.to_string()),
                });
                failed = true;
                break;
            }
        }
    }
    if a.json {
        println!("{}", serde_json::to_string_pretty(&log).map_err(|e| e.to_string())?);
    }
    if let Some(out) = a.output {
        let name =
            a.scene.map(str::to_string).or(last_scene).ok_or("error: no scene to write: no statement made one")?;
        let Some(Value::Graph(g)) = session.get(&name) else {
            return Err(format!("error: the session has no scene named {name}"));
        };
        let text = if a.keep_clocks { animdb::vrml::write(g) } else { animdb::ops::generate::vrml(g) };
        std::fs::write(out, text).map_err(|e| format!("error: cannot write {}: {e}", out.display()))?;
        eprintln!("wrote scene {name} to {}", out.display());
    }
    Ok(if failed { ExitCode::FAILURE } else { ExitCode::SUCCESS })
}
