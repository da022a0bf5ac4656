//! Command-line interface: argument parsing and printing; the work is done by the library.

use out::tell;
mod args;
mod complete;
mod copy;
mod db;
mod doctor;
mod files;
mod json;
mod lint;
mod motion;
mod ops;
mod out;
mod progress;
mod render;
mod source;

use std::path::PathBuf;
use std::process::ExitCode;

use args::{Cli, Command};
use clap::{CommandFactory, FromArgMatches};

/// The help or version clap made, on standard output: coloured by clap on a terminal, else written
/// so that a full disk or a closed pipe is said as every other output's is.
fn print_help(e: clap::Error) -> ExitCode {
    if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        let _ = e.print();
    } else {
        out::data(&e.render().to_string());
    }
    ExitCode::SUCCESS
}

pub fn run() -> ExitCode {
    complete::answer_if_asked();
    let parsed = Cli::command().try_get_matches().and_then(|m| Ok((Cli::from_arg_matches(&m)?, m)));
    let (cli, matches) = match parsed {
        Ok(parsed) => parsed,
        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {
            return print_help(e);
        }
        Err(e) => e.exit(),
    };
    // ANIMDB_DB in the environment is for the commands that open a database; only a --db written
    // before a command that opens none is a mistake.
    let on_line = |m: &clap::ArgMatches| m.value_source("db") == Some(clap::parser::ValueSource::CommandLine);
    let db_written = on_line(&matches) || cli.db.empty;
    // A --db written on the command line beats ANIMDB_DB, before the command or after it.
    let own_written = matches.subcommand().is_some_and(|(_, m)| m.try_get_raw("db").is_ok() && on_line(m));
    let result = dispatch(cli, matches.subcommand_name().unwrap_or_default(), db_written, own_written);
    match result {
        Ok(code) => code,
        Err(msg) => {
            tell!("{msg}");
            ExitCode::FAILURE
        }
    }
}

/// A command's own `--db` and `--empty`, or those given before the command (`animdb --db F ls`). What
/// the command line says beats what the environment says (`ANIMDB_DB` fills either `--db`): the
/// command's own `--db` if written, else one written before the command, else the environment's.
fn db_of(
    top: &db::DbArgs,
    command: &Command,
    name: &str,
    written: bool,
    own_written: bool,
) -> Result<db::DbArgs, String> {
    match command.db() {
        Some(own) => {
            let db = match (own_written, written && top.db.is_some()) {
                (true, _) => own.db.clone(),
                (false, true) => top.db.clone(),
                (false, false) => own.db.clone().or_else(|| top.db.clone()),
            };
            Ok(db::DbArgs { db, empty: own.empty || top.empty })
        }
        None if written => {
            Err(format!("error: `animdb {name}` does not open a database: --db and --empty have no effect on it"))
        }
        None => Ok(top.clone()),
    }
}

fn dispatch(cli: Cli, name: &str, db_written: bool, own_written: bool) -> Result<ExitCode, String> {
    let Some(command) = cli.command else {
        // On a terminal, animdb alone is the application; piped, it explains itself.
        if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
            return tui(&cli.db, None, None, None);
        }
        out::data(&Cli::command().render_help().to_string());
        return Ok(ExitCode::SUCCESS);
    };
    let db = db_of(&cli.db, &command, name, db_written, own_written)?;
    let kind = |k: Option<args::KindArg>| k.map(animdb::db::Kind::from);
    match command {
        Command::Tui { scene, keys, theme, .. } => tui(&db, scene, keys, theme),
        Command::Doctor { json, .. } => doctor::doctor(&db, json),
        Command::Check { files, quiet, json } => files::check(&files, quiet, json),
        Command::Fmt { file } => files::fmt(&file),
        Command::Info { source, json, .. } => files::info(&source, &db, json),
        Command::Pose { source, motion, time, json, .. } => files::pose(&source, &db, motion.as_deref(), time, json),
        Command::Lint { source, motion, max_turn, max_speed, floor, json, .. } => {
            lint::lint(&source, &db, lint::LintArgs { motion: motion.as_deref(), max_turn, max_speed, floor, json })
        }
        Command::Import { files, name, meta, scale, quiet, json, .. } => {
            db::import(&db, db::ImportArgs { files: &files, name, meta: &meta, scale, quiet, json })
        }
        Command::Ls { kind: k, json, .. } => db::ls(&db, kind(k), json),
        Command::Query { query, json, .. } => db::run_query(&db, &query, json),
        Command::Show { object, json, .. } => db::show(&db, &object.name, kind(object.kind), json),
        Command::Render {
            source,
            time,
            size,
            camera,
            ortho,
            frames,
            fps,
            output,
            sixel,
            braille,
            halfblocks,
            theme,
            transparent,
            color,
            select,
            motion,
            bare,
            fit_selection,
            ghost,
            target,
            trail,
            json,
            ..
        } => render::render(render::RenderArgs {
            source: &source,
            db: &db,
            time,
            size: size.as_deref(),
            camera: &camera,
            ortho,
            frames: frames.map(|n| n as usize),
            fps,
            output: match (sixel, braille, halfblocks, output.is_some()) {
                (true, _, _, _) => Some(render::Output::Sixel),
                (_, true, _, _) => Some(render::Output::Braille),
                (_, _, true, _) => Some(render::Output::Halfblocks),
                (_, _, _, true) => Some(render::Output::Png),
                _ => None,
            },
            file: output.as_deref(),
            theme: theme.as_deref(),
            transparent,
            color: color.as_deref(),
            select: select.as_deref(),
            motion: motion.as_deref(),
            bare,
            fit_selection,
            ghost: ghost.as_deref(),
            targets: &target,
            trail: trail.as_deref(),
            json,
        }),
        Command::Export { object, output, json, .. } => {
            db::export_cmd(&db, &object.name, kind(object.kind), &output, json)
        }
        Command::Rm { object, force, json, .. } => db::rm(&db, &object.name, kind(object.kind), force, json),
        Command::Weights { set, json, .. } => db::weights(&db, &set, json),
        Command::Run { scripts, output, scene, keep_clocks, json, check, quiet, .. } => ops::run(ops::RunArgs {
            scripts: &scripts,
            db: &db,
            output: output.as_deref(),
            scene: scene.as_deref(),
            keep_clocks,
            json,
            check,
            quiet,
        }),
        Command::Retarget {
            source, motion, target, end_effector, keep, contact, chain, hold, json, output, ..
        } => motion::retarget_cmd(motion::RetargetArgs {
            source: &source,
            db: &db,
            motion: &motion,
            target: &target,
            end_effector,
            keep: &keep,
            contact,
            chain,
            hold,
            json,
            output: &output,
        }),
        Command::Map { source, target, pairs, mirror, json, .. } => {
            motion::map_cmd((&source, &target), &db, &pairs, mirror, json)
        }
        Command::SampleDb { write: Some(write), json: as_json, .. } => match animdb::sample::write_dir(&write) {
            Ok(names) if as_json => {
                json::print(&serde_json::json!({ "dir": write.display().to_string(), "files": names }))
            }
            Ok(names) => {
                tell!("wrote {} files to {}", names.len(), write.display());
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => Err(format!("error: cannot write {}: {e}", write.display())),
        },
        Command::SampleDb { write: None, json, .. } => db::seed(&db, json),
        Command::Db { command: args::DbCommand::Copy { from, to, replace, json } } => {
            copy::copy(&from, &to, replace, json)
        }
        Command::Completions { shell } => complete::completions(shell),
        Command::Man { command, dir } => complete::man(&command, dir.as_deref()),
    }
}

fn tui(
    args: &db::DbArgs,
    scene: Option<String>,
    keys: Option<PathBuf>,
    theme: Option<String>,
) -> Result<ExitCode, String> {
    // A keymap or theme with a mistake stops before the terminal is taken over, so its error can be read.
    let config = directories::ProjectDirs::from("", "", "animdb").map(|d| d.config_dir().to_path_buf());
    let user_theme = config.as_ref().map(|d| d.join("theme.toml")).filter(|p| p.exists());
    let theme = theme.or(user_theme.map(|p| p.display().to_string()));
    let theme = render::theme(theme.as_deref())?;
    let default_keys = config.map(|d| d.join("keys.toml"));
    let keys = keys.or(default_keys.filter(|p| p.exists()));
    let keymap = match &keys {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("error: cannot read {}: {e}", p.display()))?;
            crate::tui::keymap::Keymap::from_toml(&text, &p.display().to_string()).map_err(|e| e.to_string())?
        }
        None => Default::default(),
    };
    use std::io::IsTerminal;
    if !std::io::stdin().is_terminal() || !std::io::stdout().is_terminal() {
        return Err(
            "error: the application needs a terminal for its input and output; to run statements from a script or a pipe, use `animdb run FILE` (or `run -`)".into(),
        );
    }
    let store = db::open(args)?;
    // The `:` line's history lives beside the database.
    let history = history_file(&db::location(args));
    crate::tui::run(store, scene, Some(history), keymap, theme)?;
    Ok(ExitCode::SUCCESS)
}

/// Where the `:` line's history of the library at `location` is kept: beside a library file; in the
/// user's data directory for a library on a server.
fn history_file(location: &str) -> PathBuf {
    if !animdb::db::postgres::is_url(location) {
        return PathBuf::from(location).with_extension("history");
    }
    let name: String = animdb::db::postgres::shown(location)
        .chars()
        .map(|c| if c.is_alphanumeric() || c == '.' || c == '_' { c } else { '%' })
        .collect();
    let dir = directories::ProjectDirs::from("", "", "animdb").map(|d| d.data_dir().join("history"));
    dir.unwrap_or_else(|| PathBuf::from(".")).join(format!("{name}.history"))
}
