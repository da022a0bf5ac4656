//! The README's first session, run as it is written: every line of it, in an empty folder, with the
//! `animdb` this test builds. The application's line runs on a pseudo-terminal and is quit with `q`.

mod common;

use std::process::Command;

/// The shell lines between the README's first-session markers.
fn first_session() -> String {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let block = readme
        .split("<!-- first-session -->")
        .nth(1)
        .and_then(|rest| rest.split("<!-- /first-session -->").next())
        .expect("the README marks its first session");
    let code = block.split("```sh\n").nth(1).and_then(|b| b.split("```").next()).expect("a sh block");
    code.to_string()
}

#[test]
fn the_first_session_runs_as_written() {
    if !common::pty::available() {
        if std::env::var_os("ANIMDB_REQUIRE_ORACLES").is_some() {
            panic!("util-linux script is needed for the application's line");
        }
        return;
    }
    let script = first_session();
    assert!(script.lines().count() >= 12, "{script}");
    for step in ["animdb import", "animdb query", "animdb run", "animdb render", "animdb tui"] {
        assert!(script.contains(step), "the first session shows `{step}`");
    }
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_animdb");
    // `animdb` is this build; the application (which needs a terminal) gets one of its own, is sent
    // `q`, and what it drew is kept to be looked at.
    let prelude = format!(
        r#"set -euo pipefail
animdb() {{
  if [ "${{1:-}}" = tui ]; then
    printf q | script -qec "stty rows 30 cols 110; exec $(printf '%q ' '{bin}' "$@")" /dev/null > tui.log
  else
    '{bin}' "$@"
  fi
}}
"#
    );
    let o = Command::new("bash")
        .arg("-c")
        .arg(format!("{prelude}{script}"))
        .current_dir(dir.path())
        .env("ANIMDB_DB", dir.path().join("lib.db"))
        .env("XDG_DATA_HOME", dir.path().join("data"))
        .env("XDG_CONFIG_HOME", dir.path().join("config"))
        .env("TERM", "xterm-256color")
        .output()
        .unwrap();
    let (out, err) = (common::stdout(&o), common::stderr(&o));
    assert!(o.status.success(), "the first session stopped:\n{out}\n{err}");
    // Each step did what the README says it does.
    assert!(out.contains("model  dog"), "{out}");
    let ranked: Vec<&str> = out.lines().filter(|l| l.trim_start().starts_with("1. ")).collect();
    assert!(!ranked.is_empty(), "the query finds something:\n{out}");
    assert!(err.contains("stored scene puppy v1"), "{err}");
    assert!(out.contains("\"name\": \"puppy\""), "{out}");
    assert!(
        err.contains("stored scene andy_walks in the database") && err.contains("wrote scene andy_walks to andy.wrl")
    );
    assert!(out.contains("andy.wrl: ok:") && out.contains("17 joints, 1 motion"), "{out}");
    let (w, h, _) = common::read_png(&dir.path().join("andy.png"));
    assert_eq!((w, h), (320, 240));
    assert!(out.contains('\u{2800}') || out.chars().any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)), "braille drawn");
    let tui = std::fs::read(dir.path().join("tui.log")).unwrap();
    let tui = String::from_utf8_lossy(&tui);
    assert!(tui.contains("Query") && tui.contains("Scene Graph") && tui.contains("andy_walks"), "{tui}");
}
