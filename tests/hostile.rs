//! Strings from files that would act on a terminal (escape sequences, OSC 52, BEL, NUL, C1 controls,
//! a right-to-left override) in DEF names, WorldInfo, metadata, file names and syntax errors: through
//! the command line, nothing of them reaches the output raw.

mod common;

use common::*;

/// The bytes a terminal would act on: ESC, BEL, NUL and the C1 controls (as UTF-8, C2 80–9F).
fn active(bytes: &[u8]) -> Vec<String> {
    let text = String::from_utf8_lossy(bytes);
    text.char_indices()
        .filter(|(_, c)| animdb::text::is_active(*c))
        .map(|(k, c)| format!("U+{:04X} at {k}", c as u32))
        .collect()
}

const HOSTILE: &str = "#VRML V2.0 utf8\n\
    WorldInfo { title \"pwn\u{1b}]0;owned\u{7}\" info [ \"clip\u{1b}]52;c;ZXZpbA==\u{7}\" ] }\n\
    DEF A\u{9b}2Jred Transform { children [ DEF B\u{202e}gnp Shape { geometry Box {} } ] }\n";

#[test]
fn hostile_names_and_text_through_every_command_come_out_inert() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("evil\u{1b}]0;x\u{7}.wrl");
    std::fs::write(&file, HOSTILE).unwrap();
    let db = dir.path().join("lib.db");
    let f = file.to_str().unwrap();
    let d = db.to_str().unwrap();
    let exported = dir.path().join("out\u{202e}.wrl").display().to_string();
    let evil_db = dir.path().join("lib\u{1b}[8;1;1t.db").display().to_string();
    // A statement naming what the language cannot name: its error echoes the line.
    let script = dir.path().join("s.ops");
    std::fs::write(&script, "OPEN evil\u{1b}]0;x\u{7}\n").unwrap();
    let script = script.display().to_string();
    // The file's own name, its names, its metadata, then a syntax error quoting the line.
    let runs: Vec<Vec<&str>> = vec![
        vec!["check", f],
        vec!["info", f],
        vec!["info", f, "--json"],
        vec!["pose", f, "--time", "0"],
        vec!["--db", d, "import", f, "--meta", "note=ring\u{7}bell"],
        vec!["--db", d, "ls"],
        vec!["--db", d, "query", "QUERY MODEL WHERE note = 'ring\u{7}bell'"],
        vec!["--db", d, "query", "QUERY SCENE", "--json"],
        vec!["--db", d, "show", "evil\u{1b}]0;x\u{7}"],
        vec!["--db", d, "show", "evil\u{1b}]0;x\u{7}", "--json"],
        vec!["--db", d, "export", "evil\u{1b}]0;x\u{7}", "-o", &exported],
        vec!["--db", d, "run", &script],
        vec!["--db", d, "weights"],
        vec!["--db", &evil_db, "doctor"],
        vec!["--db", d, "rm", "evil\u{1b}]0;x\u{7}"],
    ];
    for args in &runs {
        let o = animdb(args);
        let (out, err) = (active(&o.stdout), active(&o.stderr));
        assert!(out.is_empty() && err.is_empty(), "{args:?}: {out:?} {err:?}\n{}\n{}", stdout(&o), stderr(&o));
    }
    // `fmt` into a pipe is a file's content: the strings as they are (on a terminal, made inert).
    let o = animdb(&["fmt", f]);
    assert!(stdout(&o).contains("pwn\u{1b}]0;owned\u{7}"), "{}", stdout(&o));
    let broken = dir.path().join("broken.wrl");
    std::fs::write(&broken, "#VRML V2.0 utf8\nDEF A\u{1b}]0;pwned\u{7} Group { children [ \n").unwrap();
    let o = animdb(&["check", broken.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(active(&o.stderr).is_empty() && active(&o.stdout).is_empty(), "{}", stderr(&o));
    assert!(stderr(&o).contains("\\u{1b}]0;pwned\\u{7}"), "the line is echoed, made visible:\n{}", stderr(&o));
    // Not a VRML file at all: a GIF's bytes are not printed.
    let gif = dir.path().join("x.wrl");
    std::fs::write(&gif, b"GIF89a\x01\x00\x01\x00\x80\x00\x00\x1b[2J\x00\x00\x07").unwrap();
    let o = animdb(&["check", gif.to_str().unwrap()]);
    assert!(active(&o.stderr).is_empty() && active(&o.stdout).is_empty(), "{}", stderr(&o));
}

#[test]
fn a_closed_pipe_ends_quietly_and_a_full_disk_says_so() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lib.db");
    let bin = env!("CARGO_BIN_EXE_animdb");
    let d = db.display();
    let files = dir.path().join("sample");
    assert!(animdb(&["sample-db", "--write", files.to_str().unwrap()]).status.success());
    let w = files.join("Nancy_walking.wrl");
    let w = w.display();
    let script = dir.path().join("s.ops");
    std::fs::write(&script, "OPEN Bedroom\n").unwrap();
    let s = script.display();
    // Every command that prints to standard output.
    let mut commands = vec![
        format!("{bin} --db {d} ls"),
        format!("{bin} --db {d} ls --json"),
        format!("{bin} --db {d} show bed"),
        format!("{bin} --db {d} show Bedroom --json"),
        format!("{bin} --db {d} query 'QUERY MODEL'"),
        format!("{bin} --db {d} query 'QUERY MODEL' --json"),
        format!("{bin} --db {d} weights"),
        format!("{bin} --db {d} export Bedroom -o -"),
        format!("{bin} --db {d} run {s} -o -"),
        format!("{bin} --db {d} doctor"),
        format!("{bin} check {w}"),
        format!("{bin} fmt {w}"),
        format!("{bin} info {w}"),
        format!("{bin} info {w} --json"),
        format!("{bin} pose {w} --time 1"),
        format!("{bin} pose {w} --time 1 --json"),
        format!("{bin} render {w} --braille --size 80x40"),
        format!("{bin} render {w} --halfblocks --size 80x40"),
        format!("{bin} render {w} --sixel --size 80x40"),
        format!("{bin} render {w} -o - --size 80x40"),
        format!("{bin} --help"),
        format!("{bin} --version"),
        format!("{bin} ls --help"),
        // animdb alone, not on a terminal, explains itself.
        bin.to_string(),
    ];
    if let Some(f) = corpus_files("bvh", "bvh").first() {
        commands.push(format!("{bin} map {} {}", f.display(), f.display()));
    }
    for cmd in commands {
        // Many lines into a pipe closed after the first: no panic, no message.
        let sh =
            format!("for i in 1 2 3 4 5 6 7 8; do {cmd}; done | head -c 1 >/dev/null; {cmd} | head -1 > /dev/null");
        let o = std::process::Command::new("sh")
            .args(["-c", &format!("set -o pipefail 2>/dev/null; RUST_BACKTRACE=1 {sh}")])
            .output()
            .unwrap();
        let err = stderr(&o);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe") && !err.contains("backtrace"),
            "{cmd}: {err}"
        );
        let full = std::process::Command::new("sh").args(["-c", &format!("{cmd} > /dev/full")]).output().unwrap();
        assert_eq!(full.status.code(), Some(1), "{cmd}");
        assert!(
            stderr(&full).contains("cannot write to standard output: No space left on device"),
            "{cmd}: {}",
            stderr(&full)
        );
    }
}

#[test]
fn a_dash_is_standard_input_and_output() {
    use std::io::Write;
    let text = "#VRML V2.0 utf8\nDEF X Transform { children Shape { geometry Box {} } }\n";
    for cmd in ["fmt", "check", "info"] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_animdb"))
            .args([cmd, "-"])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        child.stdin.take().unwrap().write_all(text.as_bytes()).unwrap();
        let o = child.wait_with_output().unwrap();
        assert!(o.status.success(), "{cmd} -: {}", stderr(&o));
        let out = stdout(&o);
        assert!(out.contains('X') || out.contains("3 nodes"), "{cmd}: {out}");
    }
    // run -o - writes the scene to standard output, not to a file named -.
    let dir = tempfile::tempdir().unwrap();
    let script = dir.path().join("s.ops");
    std::fs::write(&script, "OPEN Dog_kicking\n").unwrap();
    let db = dir.path().join("lib.db");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_animdb"))
        .current_dir(dir.path())
        .args(["--db", db.to_str().unwrap(), "run", script.to_str().unwrap(), "-o", "-"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).starts_with("#VRML V2.0 utf8"));
    assert!(!dir.path().join("-").exists());
}

#[test]
fn the_application_without_a_terminal_says_what_to_use_instead() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lib.db");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_animdb"))
        .args(["--db", db.to_str().unwrap(), "tui"])
        .stdin(std::process::Stdio::null())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(err.contains("needs a terminal") && err.contains("animdb run"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
