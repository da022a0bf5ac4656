//! One renderer for every error and warning of every input language (issue 16): the message, then
//! `--> origin:line:col`, the line quoted with the place marked, then the help. The real binary.

mod common;

use std::path::Path;

use common::{animdb, stderr_raw};

/// The parts of a full diagnostic, in the order they must come.
struct Shape<'a> {
    head: &'a str,
    at: &'a str,
    quoted: &'a str,
    help: Option<&'a str>,
}

fn assert_shape(text: &str, s: &Shape) {
    let lines: Vec<&str> = text.lines().collect();
    let head = lines.iter().position(|l| l.starts_with(s.head)).unwrap_or_else(|| panic!("no {:?} in\n{text}", s.head));
    assert!(
        lines[head + 1].trim_start().starts_with(&format!("--> {}", s.at)),
        "the place follows the message:\n{text}"
    );
    let quoted = lines.iter().position(|l| l.contains(" | ") && l.contains(s.quoted)).expect("the line quoted");
    assert!(quoted > head + 1, "{text}");
    let mark = lines[quoted + 1];
    assert!(mark.trim_start().starts_with('|') && mark.contains('^'), "a mark under the line:\n{text}");
    if let Some(h) = s.help {
        let help = lines.iter().position(|l| l.trim_start().starts_with(&format!("= help: {h}"))).expect("a help");
        assert!(help > quoted + 1, "the help comes after the snippet:\n{text}");
    }
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

#[test]
fn every_input_language_is_drawn_alike() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let db = d.join("lib.db");
    let db = db.to_str().unwrap();
    assert!(animdb(&["ls", "--db", db]).status.success());

    let f = write(d, "use.wrl", "#VRML V2.0 utf8\nDEF Ball Shape { }\nGroup { children USE Bal }\n");
    let e = stderr_raw(&animdb(&["check", &f]));
    assert_shape(
        &e,
        &Shape {
            head: "error: `USE Bal`",
            at: &format!("{f}:3:22"),
            quoted: "children USE Bal",
            help: Some("did you mean `Ball`?"),
        },
    );

    let f = write(d, "bad.bvh", "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Xposition Yposition Wrong\n}\n");
    let e = stderr_raw(&animdb(&["check", &f]));
    assert_shape(
        &e,
        &Shape { head: "error: expected a channel", at: &format!("{f}:5:"), quoted: "CHANNELS 3", help: None },
    );

    let f = write(d, "p.ops", "QUERY MODEL WHERE category = 'animal'\nCROP walking BI 50\n");
    let e = stderr_raw(&animdb(&["run", &f, "--db", db]));
    assert_shape(
        &e,
        &Shape { head: "error: expected BY", at: &format!("{f}:2:14"), quoted: "CROP walking BI 50", help: None },
    );

    let f = write(d, "x.ops", "EDIT nosuch POSITION (1, 0, 0) OF Croquet\n");
    let e = stderr_raw(&animdb(&["run", &f, "--db", db]));
    assert_shape(
        &e,
        &Shape { head: "error: no node named nosuch", at: &format!("{f}:1:6"), quoted: "EDIT nosuch", help: None },
    );
    assert!(e.contains("= note: in: EDIT nosuch"), "{e}");

    // A query: the caret under the place, the help after it (it came first, and without a caret).
    let e = stderr_raw(&animdb(&["query", "MODEL WHERE size <", "--db", db]));
    assert_shape(
        &e,
        &Shape {
            head: "error: expected a condition",
            at: "query:1:19",
            quoted: "MODEL WHERE size <",
            help: Some("a condition is"),
        },
    );

    let keys = write(d, "keys.toml", "[global]\nundo = \"u\"\n[scene_graph]\ndelet = \"x\"\n");
    let e = stderr_raw(&animdb(&["tui", "--keys", &keys, "--db", db]));
    assert_shape(
        &e,
        &Shape { head: "error: no command delet", at: &format!("{keys}:4:1"), quoted: "delet = \"x\"", help: None },
    );

    let theme = write(d, "mine.toml", "[preview]\nbonee = \"#ff0000\"\n");
    let e = stderr_raw(&animdb(&["render", "Croquet", "--theme", &theme, "--braille", "--db", db]));
    assert_shape(
        &e,
        &Shape { head: "error: [preview] has no key bonee", at: &format!("{theme}:2:1"), quoted: "bonee", help: None },
    );
    let theme = write(d, "broken.toml", "[preview\nbone = 1\n");
    let e = stderr_raw(&animdb(&["render", "Croquet", "--theme", &theme, "--braille", "--db", db]));
    assert_shape(&e, &Shape { head: "error: ", at: &format!("{theme}:1:"), quoted: "[preview", help: None });
}

#[test]
fn a_long_line_is_marked_at_its_column_not_at_a_cut() {
    let dir = tempfile::tempdir().unwrap();
    let pad = "Transform { } ".repeat(40);
    let f = write(dir.path(), "long.wrl", &format!("#VRML V2.0 utf8\n{pad}Transform {{ translation 1 2 oops }}\n"));
    let col = pad.chars().count() + "Transform { translation 1 2 ".len() + 1;
    let e = stderr_raw(&animdb(&["check", &f]));
    assert!(e.contains(&format!("--> {f}:2:{col}")), "{e}");
    let lines: Vec<&str> = e.lines().collect();
    let quoted = lines.iter().position(|l| l.starts_with("2 | ")).expect("the line quoted");
    let caret = lines[quoted + 1].find('^').expect("a mark");
    assert_eq!(&lines[quoted][caret..caret + 4], "oops", "the mark is under the place:\n{e}");
    assert!(lines.iter().all(|l| l.chars().count() <= 110), "a long line is cut to the terminal:\n{e}");
}

#[test]
fn warnings_quote_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "w.wrl", "#VRML V2.0 utf8\nTransform { rotation 0 0 0 1 }\n");
    let e = stderr_raw(&animdb(&["check", &f]));
    assert_shape(
        &e,
        &Shape {
            head: "warning: rotation axis 0 0 0",
            at: &format!("{f}:2:22"),
            quoted: "rotation 0 0 0 1",
            help: None,
        },
    );
    // --json gives each on one line.
    let o = animdb(&["check", &f, "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = v[0]["warnings"][0].as_str().unwrap();
    assert_eq!(w, format!("{f}:2:22: warning: rotation axis 0 0 0 has zero length; read as no rotation"));
}
