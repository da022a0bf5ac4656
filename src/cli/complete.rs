//! Shell completion and the manual page, both generated from the definitions of [`super::args`].
//!
//! Completion is dynamic (clap_complete's `CompleteEnv`): the script a shell sources calls animdb
//! back on Tab with `ANIMDB_COMPLETE=SHELL`, so names of stored objects can be completed, which a
//! static script cannot know, and the script never goes stale when animdb is upgraded.

use std::ffi::OsStr;
use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use clap::CommandFactory;
use clap_complete::engine::{CompletionCandidate, PathCompleter, ValueCompleter};
use clap_complete::env::{CompleteEnv, Shells};

use super::args::Cli;

/// The variable that turns a run of animdb into a completion request.
const VAR: &str = "ANIMDB_COMPLETE";

/// Answers a completion request and exits, when this run is one; returns at once otherwise.
pub fn answer_if_asked() {
    CompleteEnv::with_factory(Cli::command).var(VAR).complete();
}

/// `animdb completions SHELL`: the registration script, naming this very binary as the completer.
pub fn completions(shell: clap_complete::Shell) -> Result<ExitCode, String> {
    let name = shell.to_string();
    let shells = Shells::builtins();
    let completer = shells.completer(&name).ok_or_else(|| format!("error: animdb cannot complete for {name}"))?;
    let exe = std::env::current_exe().map(|p| p.display().to_string()).unwrap_or_else(|_| "animdb".into());
    let mut script = Vec::new();
    completer.write_registration(VAR, "animdb", "animdb", &exe, &mut script).map_err(|e| format!("error: {e}"))?;
    super::out::data(&String::from_utf8_lossy(&script));
    Ok(ExitCode::SUCCESS)
}

/// The names of the objects of the database completion would use: `ANIMDB_DB` (a file or a server),
/// else the user's default. Opened for reading; a database file that is not there is not made.
fn stored_names(current: &str) -> Vec<CompletionCandidate> {
    let location = std::env::var("ANIMDB_DB").unwrap_or_else(|_| super::db::default_db_path().display().to_string());
    if !animdb::db::postgres::is_url(&location) && !std::path::Path::new(&location).is_file() {
        return Vec::new();
    }
    let Ok(store) = animdb::db::library::Library::open(&location, false) else { return Vec::new() };
    let Ok(list) = animdb::db::Store::list(&store, None) else { return Vec::new() };
    let mut seen = std::collections::BTreeMap::new();
    // A name holding control characters would reach the shell's line raw (an escape sequence the
    // terminal obeys): it is not offered; `animdb ls` shows it escaped.
    for o in list.iter().filter(|o| o.name.starts_with(current) && !o.name.chars().any(char::is_control)) {
        seen.entry(o.name.clone()).or_insert(o.kind);
    }
    seen.into_iter().map(|(name, kind)| CompletionCandidate::new(name).help(Some(kind.as_str().into()))).collect()
}

pub fn db_names(current: &OsStr) -> Vec<CompletionCandidate> {
    current.to_str().map(stored_names).unwrap_or_default()
}

/// Files where a file may be named, and stored names beside them.
pub fn db_names_or_files(current: &OsStr) -> Vec<CompletionCandidate> {
    let mut out = PathCompleter::any().complete(current);
    out.extend(db_names(current));
    out
}

/// `animdb man [COMMAND]`, or every page into `--dir`.
pub fn man(command: &[String], dir: Option<&Path>) -> Result<ExitCode, String> {
    let mut cmd = Cli::command().disable_help_subcommand(true);
    cmd.build();
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir).map_err(|e| format!("error: cannot create {}: {e}", dir.display()))?;
        let written = write_pages(&cmd, dir).map_err(|e| format!("error: writing into {}: {e}", dir.display()))?;
        super::out::tell!("wrote {} manual pages to {}", written, dir.display());
        return Ok(ExitCode::SUCCESS);
    }
    let mut page = cmd;
    for name in command {
        let names: Vec<String> = page.get_subcommands().map(|s| s.get_name().to_string()).collect();
        let Some(sub) = page.find_subcommand(name).cloned() else {
            let hint = animdb::vrml::error::suggest(name, names.iter().map(String::as_str))
                .map(|s| format!("; did you mean {s}?"))
                .unwrap_or_default();
            let words = page.get_bin_name().unwrap_or("animdb").to_string();
            return Err(format!("error: `{words}` has no command {name}{hint}"));
        };
        page = sub;
    }
    let mut roff = Vec::new();
    clap_mangen::Man::new(page).render(&mut roff).map_err(|e| format!("error: {e}"))?;
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(&roff).and_then(|_| out.flush()) {
        super::out::fail("standard output", e);
    }
    Ok(ExitCode::SUCCESS)
}

/// The page of `cmd` and of each command under it, as clap_mangen names them (animdb-db-copy.1);
/// returns how many files were written.
fn write_pages(cmd: &clap::Command, dir: &Path) -> std::io::Result<usize> {
    let mut written = 0;
    for sub in cmd.get_subcommands().filter(|s| !s.is_hide_set()) {
        written += write_pages(sub, dir)?;
    }
    clap_mangen::Man::new(cmd.clone()).generate_to(dir)?;
    Ok(written + 1)
}
