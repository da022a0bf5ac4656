//! The readers never panic, on any input: random bytes, and real files damaged at random (the VRML and
//! BVH corpus, the paper's scripts). Whatever a reader accepts goes out again as text that reads back:
//! a VRML scene as the same scene, a BVH's scene as VRML, a statement printed as the same statement.
//! Every error is located. Each target runs a bounded number of cases in `cargo test`.

mod common;

use animdb::ops::session::Value;
use animdb::vrml::{self, ReadOptions};
use proptest::prelude::*;

fn read_never_panics_and_round_trips(bytes: &[u8]) {
    let opts = ReadOptions { max_inflated: 1 << 22, ..ReadOptions::default() };
    if let Ok(parsed) = vrml::read_bytes(bytes, None, &opts) {
        let text = vrml::write(&parsed.scene);
        let again = vrml::read_str(&text).unwrap_or_else(|e| panic!("written text does not read back: {e}\n{text}"));
        assert!(again.scene == parsed.scene, "round trip changed the scene:\n{text}");
        preview_never_panics(&parsed.scene);
    }
}

/// Whatever the reader accepts, the preview draws (or draws nothing) without panicking.
fn preview_never_panics(scene: &animdb::Scene) {
    use animdb::render::{Layers, Preview, camera::Camera, cells, sixel};
    let preview = Preview::new(scene, &animdb::theme::Theme::default().preview);
    let layers = Layers::standard();
    for t in [0.0, 1.3] {
        let mut camera = Camera::default();
        if let Some(b) = preview.bounds(t, &layers) {
            camera.fit(&b);
        }
        let img = preview.indexed(t, &camera, &layers, 24, 16);
        let _ = sixel::encode(&img, Default::default());
        let _ = cells::braille(&img, true);
    }
}

/// Tokens that matter to the grammar, so that damage reaches deep into the parser.
const TOKENS: &[&str] = &[
    "{",
    "}",
    "[",
    "]",
    "\"",
    "\\",
    "#",
    ",",
    ".",
    "DEF ",
    "USE ",
    "ROUTE ",
    " TO ",
    "IS ",
    "PROTO ",
    "EXTERNPROTO ",
    "NULL",
    "TRUE",
    "FALSE",
    "0x",
    "-",
    "1e40",
    "1e-45",
    " 1.5 ",
    "Transform ",
    "Group { children [ ",
    "\n",
    "\u{0}",
    "\u{ff}",
    "field SFNode x ",
    "eventIn SFTime t ",
    "Script { ",
    "Joint { ",
];

#[derive(Debug, Clone)]
enum Damage {
    Flip(usize, u8),
    Insert(usize, usize),
    Delete(usize, usize),
    Truncate(usize),
}

fn damage() -> impl Strategy<Value = Damage> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(p, b)| Damage::Flip(p, b)),
        (any::<usize>(), 0..TOKENS.len()).prop_map(|(p, t)| Damage::Insert(p, t)),
        (any::<usize>(), 1usize..64).prop_map(|(p, n)| Damage::Delete(p, n)),
        any::<usize>().prop_map(Damage::Truncate),
    ]
}

fn apply(v: Vec<u8>, ds: &[Damage]) -> Vec<u8> {
    apply_with(v, ds, TOKENS)
}

/// Damage with `tokens` of the language the bytes are in.
fn apply_with(mut v: Vec<u8>, ds: &[Damage], tokens: &[&str]) -> Vec<u8> {
    for d in ds {
        if v.is_empty() {
            break;
        }
        match *d {
            Damage::Flip(p, b) => {
                let p = p % v.len();
                v[p] = b;
            }
            Damage::Insert(p, t) => {
                let p = p % (v.len() + 1);
                v.splice(p..p, tokens[t % tokens.len()].bytes());
            }
            Damage::Delete(p, n) => {
                let p = p % v.len();
                let e = (p + n).min(v.len());
                v.drain(p..e);
            }
            Damage::Truncate(p) => v.truncate(p % v.len()),
        }
    }
    v
}

fn corpus() -> Vec<Vec<u8>> {
    common::corpus_files("vrml", "wrl").iter().map(|p| std::fs::read(p).unwrap()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        read_never_panics_and_round_trips(&bytes);
    }

    #[test]
    fn random_bytes_after_a_good_header(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        let mut v = b"#VRML V2.0 utf8\n".to_vec();
        v.extend(bytes);
        read_never_panics_and_round_trips(&v);
    }

    #[test]
    fn random_tokens(toks in proptest::collection::vec(0..TOKENS.len(), 0..64)) {
        let mut v = b"#VRML V2.0 utf8\n".to_vec();
        for t in toks {
            v.extend(TOKENS[t].bytes());
        }
        read_never_panics_and_round_trips(&v);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn damaged_corpus_files(which in any::<usize>(), ds in proptest::collection::vec(damage(), 1..8)) {
        let files = corpus();
        if files.is_empty() {
            return Ok(());
        }
        let v = apply(files[which % files.len()].clone(), &ds);
        read_never_panics_and_round_trips(&v);
    }

    #[test]
    fn damaged_gzip(which in any::<usize>(), ds in proptest::collection::vec(damage(), 1..4)) {
        use std::io::Write;
        let files = corpus();
        if files.is_empty() {
            return Ok(());
        }
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(&files[which % files.len()]).unwrap();
        let v = apply(gz.finish().unwrap(), &ds);
        read_never_panics_and_round_trips(&v);
    }
}

/// Byte ranges of the numbers in a file (outside strings and comments, roughly: enough for damage).
fn number_spans(v: &[u8]) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < v.len() {
        let c = v[i];
        let prev_ok = i == 0 || matches!(v[i - 1], b' ' | b'\t' | b'\n' | b'\r' | b',' | b'[');
        if prev_ok && (c.is_ascii_digit() || c == b'-' || c == b'.') {
            let s = i;
            while i < v.len() && (v[i].is_ascii_alphanumeric() || matches!(v[i], b'.' | b'-' | b'+')) {
                i += 1;
            }
            out.push((s, i));
        } else {
            i += 1;
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Damage that keeps files valid: other numbers, comments and line breaks between tokens. These
    /// nearly always read, so the write-and-read-back property is tried on real, large scenes.
    #[test]
    fn reworded_corpus_files(
        which in any::<usize>(),
        picks in proptest::collection::vec((any::<usize>(), prop_oneof![
            any::<i16>().prop_map(|n| n.to_string()),
            any::<f32>().prop_filter("finite", |x| x.is_finite()).prop_map(|x| format!("{x:e}")),
            (-1e6f64..1e6).prop_map(|x| x.to_string()),
        ]), 1..40),
        comments in proptest::collection::vec(any::<usize>(), 0..10),
    ) {
        let files = corpus();
        if files.is_empty() {
            return Ok(());
        }
        let mut v = files[which % files.len()].clone();
        let spans = number_spans(&v);
        let mut edits: Vec<(usize, usize, Vec<u8>)> = picks
            .iter()
            .map(|(k, text)| {
                let (s, e) = spans[k % spans.len()];
                // An integer stays an integer (index fields take nothing else).
                let int = !v[s..e].iter().any(|b| matches!(b, b'.' | b'e' | b'E'));
                let text = if int { (text.len() % 7).to_string() } else { text.clone() };
                (s, e, text.into_bytes())
            })
            .collect();
        for c in comments {
            let (s, _) = spans[c % spans.len()];
            edits.push((s, s, b"# a comment, {[\"\n ".to_vec()));
        }
        edits.sort_by_key(|e| std::cmp::Reverse(e.0));
        edits.dedup_by_key(|e| e.0);
        for (s, e, text) in edits {
            v.splice(s..e, text);
        }
        read_never_panics_and_round_trips(&v);
    }
}

/// BVH tokens, so that damage reaches the hierarchy, the channels and the frames.
const BVH_TOKENS: &[&str] = &[
    "HIERARCHY\n",
    "ROOT ",
    "JOINT ",
    "End Site\n",
    "OFFSET ",
    "CHANNELS ",
    "6 ",
    "3 ",
    "Xposition ",
    "Zrotation ",
    "{\n",
    "}\n",
    "MOTION\n",
    "Frames: ",
    "Frame Time: ",
    "1e999 ",
    "-0 ",
    "nan ",
    "1000000000 ",
    " 2.5",
    "\n",
    "\t",
    "\u{0}",
    "\u{ff}",
];

/// Whatever the BVH reader accepts becomes a scene whose VRML reads back as that scene.
fn bvh_never_panics_and_reads_back(bytes: &[u8]) {
    let Ok(bvh) = animdb::bvh::read_bytes(bytes, None) else { return };
    let conv = animdb::bvh::to_scene(&bvh, &animdb::bvh::ToScene { name: "fuzz".into(), scale: None });
    let text = vrml::write(&conv.scene);
    let again = vrml::read_str(&text).unwrap_or_else(|e| panic!("an accepted BVH's scene does not read back: {e}"));
    // The same scene, not the same arena: the reader numbers nodes in the order the text has them.
    assert!(vrml::write(&again.scene) == text, "an accepted BVH's scene changed on the way back");
}

fn bvh_corpus() -> Vec<Vec<u8>> {
    common::corpus_files("bvh", "bvh").iter().map(|p| std::fs::read(p).unwrap()).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn bvh_random_tokens(toks in proptest::collection::vec(0..BVH_TOKENS.len(), 0..80)) {
        let mut v = b"HIERARCHY\nROOT Hips\n{\n".to_vec();
        for t in toks {
            v.extend(BVH_TOKENS[t].bytes());
        }
        bvh_never_panics_and_reads_back(&v);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn damaged_bvh_corpus_files(which in any::<usize>(), ds in proptest::collection::vec(damage(), 1..8)) {
        let files = bvh_corpus();
        if files.is_empty() {
            return Ok(());
        }
        let v = apply_with(files[which % files.len()].clone(), &ds, BVH_TOKENS);
        bvh_never_panics_and_reads_back(&v);
    }
}

/// Words and signs of the operation language.
const OPS_TOKENS: &[&str] = &[
    "INSERT ",
    "DELETE ",
    "EXTRACT ",
    "EDIT ",
    "GET ",
    "USE ",
    "JOIN ",
    "CROP ",
    "DUPLICATE ",
    "RETARGET ",
    "CHANGE SPEED ",
    "QUERY ",
    "OPEN ",
    "SAVE ",
    " TO ",
    " FROM ",
    " OF ",
    " WITH ",
    " BY ",
    " MAP ",
    " PARENT ROOT",
    " SAVE AS ",
    " WHEN ",
    " POSITION ",
    " SIZE ",
    " ORIENTATION ",
    " TO DATABASE",
    "(",
    ")",
    "[",
    "]",
    ", ",
    ".",
    "s",
    "%",
    "-",
    "1e308",
    "5e-324",
    "0",
    "12",
    "\n",
    "-- ",
    "\"",
    "~",
    "=",
    " AND ",
    " OR ",
    "Maggie",
    "Croquet",
    "\u{202e}",
    "\u{0}",
    "\t",
];

/// A script either parses, and each statement printed parses as the same statement (the command
/// pane and the journal show and replay that text), or it fails at a line and column inside it.
fn script_never_panics(text: &str) -> Option<Vec<animdb::ops::parse::Located>> {
    match animdb::ops::parse_script(text) {
        Ok(stmts) => {
            for s in &stmts {
                let printed = s.statement.to_string();
                let again = animdb::ops::parse_script(&printed)
                    .unwrap_or_else(|e| panic!("{printed:?} (printed from {:?}) does not parse: {e}", s.text));
                assert_eq!(again.len(), 1, "{printed:?}");
                assert_eq!(again[0].statement, s.statement, "{printed:?} is not what {:?} said", s.text);
            }
            Some(stmts)
        }
        Err(e) => {
            let lines = text.split('\n').count();
            assert!(e.line >= 1 && e.line <= lines && e.col >= 1, "not located inside the script: {e}");
            None
        }
    }
}

fn scripts() -> Vec<String> {
    ["table3.ops", "section2.ops", "fragments.ops"].iter().filter_map(|f| common::shared_script(f)).collect()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn script_random_tokens(toks in proptest::collection::vec(0..OPS_TOKENS.len(), 0..40)) {
        let text: String = toks.iter().map(|t| OPS_TOKENS[*t]).collect();
        script_never_panics(&text);
    }

    #[test]
    fn damaged_scripts(which in any::<usize>(), ds in proptest::collection::vec(damage(), 1..6)) {
        let files = scripts();
        if files.is_empty() {
            return Ok(());
        }
        let v = apply_with(files[which % files.len()].clone().into_bytes(), &ds, OPS_TOKENS);
        script_never_panics(&String::from_utf8_lossy(&v));
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// Damaged Table 3 that still parses runs on the sample library: each statement does what it says
    /// or is refused, and whatever the session holds afterwards is written as VRML that reads back.
    #[test]
    fn damaged_table3_runs_or_is_refused(ds in proptest::collection::vec(damage(), 1..4)) {
        let Some(table3) = common::shared_script("table3.ops") else { return Ok(()) };
        let v = apply_with(table3.into_bytes(), &ds, OPS_TOKENS);
        let Some(stmts) = script_never_panics(&String::from_utf8_lossy(&v)) else { return Ok(()) };
        let dir = tempfile::tempdir().unwrap();
        let db = std::cell::RefCell::new(common::sample_store(&dir));
        let mut session = animdb::ops::session::Session::new(&db);
        // Damage can turn a name into a path: nothing is written.
        session.dry = true;
        for st in &stmts {
            let _ = session.execute(&st.statement);
        }
        for (name, value) in &session.results {
            let scene = match &**value {
                Value::Graph(s) => s,
                Value::Motion(m) => &m.scene,
            };
            let text = vrml::write(scene);
            vrml::read_str(&text).unwrap_or_else(|e| panic!("{name} does not read back: {e}\n{text}"));
        }
    }
}

/// Words and signs of a theme file.
const THEME_TOKENS: &[&str] = &[
    "[ui]\n",
    "[preview]\n",
    "base = ",
    "name = ",
    "accent = ",
    "\"#ff8800\"",
    "\"#12\"",
    "\"dark\"",
    "\"nosuch\"",
    " = ",
    "=",
    "\"",
    "[",
    "]",
    "{",
    "}",
    "\n",
    "1e999",
    "-1",
    "true",
    "é",
    "\u{0}",
];

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    /// A theme file damaged at random reads or is refused with a message that starts with the file.
    #[test]
    fn damaged_themes(which in 0usize..3, ds in proptest::collection::vec(damage(), 1..6)) {
        let name = ["dark", "light", "high-contrast"][which];
        let text = std::fs::read(format!("{}/themes/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap();
        let v = apply_with(text, &ds, THEME_TOKENS);
        match animdb::theme::Theme::from_toml(&String::from_utf8_lossy(&v), "mine.toml") {
            Ok(_) => {}
            Err(animdb::theme::ThemeError::Invalid { origin, .. }) => prop_assert_eq!(origin, "mine.toml"),
            // `base = "…"` naming no theme: said by that name, with a suggestion where one is near.
            Err(animdb::theme::ThemeError::Unknown { .. }) => {}
        }
    }
}
