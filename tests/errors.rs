//! Bad input: each kind of mistake gets a located message (file:line:col, what was expected, what was
//! found, a hint where there is one), and nothing panics.

mod common;

use std::io::Write;
use std::path::PathBuf;

use animdb::vrml::{self, ReadOptions, SyntaxErrorKind};
use common::*;

fn file(dir: &tempfile::TempDir, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

/// Runs `animdb check` on one file and returns its stderr, asserting that it failed.
fn check_fails(name: &str, bytes: &[u8]) -> String {
    let dir = tempfile::tempdir().unwrap();
    let p = file(&dir, name, bytes);
    let out = animdb(&["check", p.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1), "check should fail on {name}");
    assert!(stdout(&out).is_empty());
    stderr(&out).replace(&format!("{}/", dir.path().display()), "")
}

fn kind_of(text: &str) -> SyntaxErrorKind {
    vrml::read_str(text).unwrap_err().syntax().expect("a syntax error").kind.clone()
}

#[test]
fn truncated_file() {
    let err =
        check_fails("trunc.wrl", b"#VRML V2.0 utf8\nTransform {\n  children [\n    Shape { geometry Box { size 1 2");
    assert!(err.starts_with("trunc.wrl:4:36: error: unexpected end of file: expected the third of 3 numbers"), "{err}");
    assert!(err.contains("help: the file may be truncated"), "{err}");
    let err = check_fails("open.wrl", b"#VRML V2.0 utf8\nGroup {\n  children [\n    Shape { }\n  ]\n");
    assert!(
        err.contains("open.wrl:6:1: error: unexpected end of file: expected `}` closing the Group opened on line 2"),
        "{err}"
    );
}

#[test]
fn wrong_header() {
    let err = check_fails("v1.wrl", b"#VRML V1.0 ascii\nSeparator { }\n");
    assert!(err.starts_with("v1.wrl:1:1: error: not a VRML97 file"), "{err}");
    assert!(err.contains("found `#VRML V1.0 ascii`"), "{err}");
    assert!(err.contains("help: this is VRML 1.0"), "{err}");
    let err = check_fails("none.wrl", b"Group { }\n");
    assert!(err.contains("help: a VRML97 file begins with the line `#VRML V2.0 utf8`"), "{err}");
}

#[test]
fn header_with_junk_after_it_on_the_line_is_fine() {
    let p = vrml::read_str("#VRML V2.0 utf8 CosmoWorlds V1.0 \u{1}\u{2}junk\nGroup { }\n").unwrap();
    assert_eq!(p.scene.nodes.len(), 1);
}

#[test]
fn unbalanced_brackets() {
    let err = check_fails("unbal.wrl", b"#VRML V2.0 utf8\nGroup { children [ Shape { } }\n");
    assert!(err.starts_with("unbal.wrl:2:30: error: expected a node or `]` in children, found `}`"), "{err}");
    assert!(err.contains("2 | Group { children [ Shape { } }\n  |                              ^"), "{err}");
    let err = check_fails("extra.wrl", b"#VRML V2.0 utf8\nGroup { }\n}\n");
    assert!(err.starts_with("extra.wrl:3:1: error: expected a node, PROTO, EXTERNPROTO or ROUTE, found `}`"), "{err}");
}

#[test]
fn wrong_field_type() {
    let err = check_fails("type.wrl", b"#VRML V2.0 utf8\nTransform { translation \"abc\" }\n");
    assert!(
        err.starts_with("type.wrl:2:25: error: field `translation` of Transform is an SFVec3f: expected a 3D vector (3 numbers), found `\"abc\"`"),
        "{err}"
    );
    assert!(err.contains("help: write a 3D vector (3 numbers) (e.g. `0 1.5 0`)"), "{err}");
    assert!(matches!(kind_of("#VRML V2.0 utf8\nTimeSensor { loop true }"), SyntaxErrorKind::WrongFieldType { .. }));
    assert!(matches!(kind_of("#VRML V2.0 utf8\nSwitch { whichChoice 1.5 }"), SyntaxErrorKind::WrongFieldType { .. }));
    assert!(matches!(kind_of("#VRML V2.0 utf8\nShape { geometry 3 }"), SyntaxErrorKind::WrongFieldType { .. }));
    let err = check_fails("event.wrl", b"#VRML V2.0 utf8\nTransform { set_translation 1 2 3 }\n");
    assert!(err.contains("event.wrl:2:13: error: `set_translation` of Transform is an eventIn"), "{err}");
}

#[test]
fn use_of_unknown_def() {
    let err = check_fails("use.wrl", b"#VRML V2.0 utf8\nDEF Ball Transform { }\nGroup { children USE Bal }\n");
    assert!(
        err.starts_with("use.wrl:3:22: error: `USE Bal`: no node DEFined before this point has that name"),
        "{err}"
    );
    assert!(err.contains("help: did you mean `Ball`?"), "{err}");
    // A USE before its DEF is an error too, as in a browser.
    assert!(matches!(
        kind_of("#VRML V2.0 utf8\nGroup { children USE B }\nDEF B Group { }"),
        SyntaxErrorKind::UnknownDef { .. }
    ));
}

#[test]
fn route_of_unknown_def() {
    let err = check_fails(
        "route.wrl",
        b"#VRML V2.0 utf8\nDEF Ball Transform { }\nDEF T TimeSensor { }\nROUTE T.fraction_changed TO Bol.set_translation\n",
    );
    assert!(
        err.starts_with(
            "route.wrl:4:29: error: ROUTE names `Bol`, but no node DEFined before this point has that name"
        ),
        "{err}"
    );
    assert!(err.contains("help: did you mean `Ball`?"), "{err}");
}

#[test]
fn corrupt_gzip() {
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(b"#VRML V2.0 utf8\nGroup { children [ Shape { geometry Box { } } ] }\n").unwrap();
    let good = gz.finish().unwrap();
    let dir = tempfile::tempdir().unwrap();
    let ok = file(&dir, "good.wrl.gz", &good);
    assert!(animdb(&["check", ok.to_str().unwrap()]).status.success());
    let err = check_fails("bad.wrl.gz", &good[..good.len() - 12]);
    assert!(err.starts_with("error: bad.wrl.gz: corrupt gzip data"), "{err}");
}

#[test]
fn gzip_bomb_is_refused() {
    // 64 MiB of spaces compress to about 64 KiB; with a 1 MiB limit the reader stops early.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    gz.write_all(b"#VRML V2.0 utf8\n").unwrap();
    let chunk = vec![b' '; 1 << 20];
    for _ in 0..64 {
        gz.write_all(&chunk).unwrap();
    }
    let bomb = gz.finish().unwrap();
    let opts = ReadOptions { max_inflated: 1 << 20, ..ReadOptions::default() };
    let err = vrml::read_bytes(&bomb, None, &opts).unwrap_err();
    assert_eq!(err.syntax().unwrap().kind, SyntaxErrorKind::GzipTooLarge { limit: 1 << 20 });
}

#[test]
fn deep_nesting_is_refused_not_overflowed() {
    let n = 100_000;
    let text = format!("#VRML V2.0 utf8\n{}{}", "Group { children ".repeat(n), "}".repeat(n));
    // Run on a small stack, as test threads have, to show the limit holds well before it matters.
    let kind = std::thread::Builder::new().stack_size(1 << 20).spawn(move || kind_of(&text)).unwrap().join().unwrap();
    assert_eq!(kind, SyntaxErrorKind::TooDeep { limit: ReadOptions::default().max_depth });
    assert!(matches!(
        kind_of(&format!("#VRML V2.0 utf8\n{}", "[".repeat(100_000))),
        SyntaxErrorKind::Unexpected { .. }
    ));
}

#[test]
fn unterminated_string_points_at_its_start() {
    let err = check_fails("str.wrl", b"#VRML V2.0 utf8\nWorldInfo { title \"no end\n}\n");
    assert!(err.starts_with("str.wrl:2:19: error: string is not terminated"), "{err}");
}

#[test]
fn unknown_field_type_in_proto() {
    let err = check_fails("proto.wrl", b"#VRML V2.0 utf8\nPROTO P [ field SFVec3 x 0 0 0 ] { Group { } }\n");
    assert!(err.starts_with("proto.wrl:2:17: error: unknown field type `SFVec3`"), "{err}");
    assert!(err.contains("did you mean `SFVec3f`?"), "{err}");
}

#[test]
fn missing_file_is_an_io_error_naming_it() {
    let out = animdb(&["check", "/nonexistent/x.wrl"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr(&out).starts_with("error: /nonexistent/x.wrl: cannot read:"), "{}", stderr(&out));
}

#[test]
fn check_goes_on_after_a_bad_file() {
    let dir = tempfile::tempdir().unwrap();
    let bad = file(&dir, "bad.wrl", b"#VRML V2.0 utf8\nGroup {");
    let good = file(&dir, "good.wrl", b"#VRML V2.0 utf8\nGroup { }");
    let out = animdb(&["check", bad.to_str().unwrap(), good.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(stdout(&out).contains("good.wrl: ok:"), "{}", stdout(&out));
}

#[test]
fn browser_tolerances_give_warnings_not_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = file(
        &dir,
        "lenient.wrl",
        b"#VRML V2.0 utf8\n\
          Separator { Coordinate3 { point [ 0 0 0, 1 1 1 ] } DrawStyle { style LINES } }\n\
          DEF S Script { url \"javascript:\nfunction t(v) {\n  x = \\\"q\\\";\n}\n\" eventIn SFTime t }\n\
          Transform { rotation 0 0 0 1 }\n\
          Inline { url \"missing.wrl\" }\n\
          Transform { colour 1 0 0 }\n",
    );
    let parsed = vrml::read_file(&p, &ReadOptions::default()).unwrap();
    let msgs: Vec<String> = parsed
        .warnings
        .iter()
        .map(|w| located(&w.to_string()).replace(&format!("{}/", dir.path().display()), ""))
        .collect();
    let has = |s: &str| assert!(msgs.iter().any(|m| m.contains(s)), "no warning {s:?} in {msgs:#?}");
    has("lenient.wrl:2:1: warning: unknown node type Separator");
    has("unknown node type Coordinate3 (did you mean Coordinate?)");
    has("lenient.wrl:8:22: warning: rotation axis 0 0 0 has zero length");
    has("lenient.wrl:9:1: warning: Inline file missing.wrl not found");
    has("lenient.wrl:10:13: warning: Transform has no field colour");
    let script = parsed.scene.find_def("S").unwrap();
    assert!(parsed.scene.node(script).field("url").unwrap().as_str().unwrap().contains("x = \"q\";\n}"));
    // What was not understood is still written back.
    let again = vrml::read_str(&vrml::write(&parsed.scene)).unwrap();
    assert!(again.scene == parsed.scene);
}

/// A big file is read a run of whole statements at a time, not held whole: what is said of its far
/// lines, of a statement bigger than the runs and of a line longer than them, is said as of a small
/// file holding only that line.
#[test]
fn what_is_said_far_into_a_big_file_is_located_as_in_a_small_one() {
    let dir = tempfile::tempdir().unwrap();
    let plain =
        |k: usize| format!("DEF T{k} Transform {{ translation {k} 0 0 children Shape {{ geometry Box {{ }} }} }}\n");
    let odd = |k: usize| format!("DEF W{k} Transform {{ translation {k} 0 0 colour 1 0 0 }}\n");
    // A mesh of 3 MB: one statement bigger than a block.
    let mesh = format!(
        "Shape {{ geometry PointSet {{ coord Coordinate {{ point [ {} ] }} }} }}\n",
        "0.125 0.5 1, ".repeat(250_000)
    );
    // 2.5 MB of Transforms on one line, a warning near its end.
    let long: String = (0..30_000).map(|k| if k == 29_000 { odd(k) } else { plain(k) }.replace('\n', " ")).collect();
    let mut text = String::from("#VRML V2.0 utf8\n");
    let mut expected = Vec::new();
    let mut nodes = 0;
    for k in 0..120_000 {
        if k == 50_000 {
            text += &mesh;
            nodes += 3;
        }
        if k == 70_000 {
            expected.push((text.lines().count() + 1, long.find("colour").unwrap() + 1));
            text += &long;
            text += "\n";
            nodes += 29_999 * 3 + 1;
        }
        if k % 10_007 == 5 {
            let line = odd(k);
            expected.push((text.lines().count() + 1, line.find("colour").unwrap() + 1));
            text += &line;
            nodes += 1;
        } else {
            text += &plain(k);
            nodes += 3;
        }
    }
    assert!(text.len() > 12 << 20, "{} bytes", text.len());
    let p = file(&dir, "big.wrl", text.as_bytes());
    let parsed = vrml::read_file(&p, &ReadOptions::default()).unwrap();
    let got: Vec<(usize, usize)> = parsed.warnings.iter().map(|w| (w.line, w.col)).collect();
    assert_eq!(got, expected);
    // Each quotes its own line (of the long line, the part around the place).
    let lines: Vec<&str> = text.lines().collect();
    for w in &parsed.warnings {
        assert_eq!(w.excerpt, animdb::diagnostic::Excerpt::of_line(lines[w.line - 1].as_bytes(), 0, w.col - 1));
        assert!(w.message.starts_with("Transform has no field colour"), "{}", w.message);
    }
    assert_eq!(parsed.scene.nodes.len(), nodes);
    // The same text gzipped is read the same way, as it inflates.
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(text.as_bytes()).unwrap();
    let z = file(&dir, "big.wrl.gz", &gz.finish().unwrap());
    let inflated = vrml::read_file(&z, &ReadOptions::default()).unwrap();
    assert!(inflated.scene == parsed.scene);
    assert_eq!(inflated.warnings.iter().map(|w| (w.line, w.col)).collect::<Vec<_>>(), expected);
    // An error far in is located as a warning is.
    let broken = text.replacen(
        "DEF T100000 Transform { translation 100000 0 0",
        "DEF T100000 Transform { translation 100000 0",
        1,
    );
    let line = broken.lines().position(|l| l.starts_with("DEF T100000 ")).unwrap() + 1;
    let err = vrml::read_bytes(broken.as_bytes(), None, &ReadOptions::default()).unwrap_err();
    let e = err.syntax().unwrap();
    assert_eq!((e.line, e.col), (line, "DEF T100000 Transform { translation 100000 0 ".len() + 1), "{err}");
    assert!(err.to_string().contains("children"), "the line is quoted: {err}");
}
