//! Small hostile inputs that would take the machine: each shape is made here, given to the real
//! binary under an address-space limit and a deadline, and must end in time with a located error
//! (or a result), never an abort, a stack overflow or an exhausted memory.

mod common;

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use common::*;

/// The address space a command may take: far above what any of these needs done right, far below
/// what each took before it was bounded.
const MEMORY_KB: u64 = 1_536_000;
const DEADLINE: Duration = Duration::from_secs(10);
/// A script's: it may build up to the limits of what a script may build (a million nodes), and is
/// given the time and memory that takes in a debug build.
const SCRIPT_DEADLINE: Duration = Duration::from_secs(30);
const SCRIPT_PEAK_BYTES: u64 = 1_000_000_000;

struct Ran {
    ok: bool,
    out: String,
    err: String,
    took: Duration,
    /// Peak resident memory, in bytes.
    peak: u64,
}

/// The resident memory a command may reach, measured by the kernel for that process (`wait4`'s
/// rusage): what bounds these shapes is that they are refused early, not the address-space limit.
const PEAK_BYTES: u64 = 400_000_000;

/// `animdb ARGS` under [`MEMORY_KB`] of address space, killed at [`DEADLINE`] (a failure), its peak
/// memory within [`PEAK_BYTES`].
fn bounded(args: &[&str]) -> Ran {
    bounded_by(args, DEADLINE, PEAK_BYTES)
}

#[expect(clippy::zombie_processes, reason = "reaped by wait4, in rusage::wait")]
fn bounded_by(args: &[&str], deadline: Duration, peak_bytes: u64) -> Ran {
    use std::io::Read;
    let start = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(format!("ulimit -v {MEMORY_KB}; exec \"$0\" \"$@\""))
        .arg(env!("CARGO_BIN_EXE_animdb"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read as it comes, so that a command with much to say is not stopped by a full pipe.
    let drain = |mut r: Box<dyn Read + Send>| {
        std::thread::spawn(move || {
            let mut s = String::new();
            r.read_to_string(&mut s).unwrap();
            s
        })
    };
    let out = drain(Box::new(child.stdout.take().unwrap()));
    let err = drain(Box::new(child.stderr.take().unwrap()));
    // The shell execs animdb: the child waited for is animdb.
    let ended = loop {
        if let Some(e) = rusage::wait(&child, false) {
            break e;
        }
        if start.elapsed() > deadline {
            let _ = child.kill();
            panic!("animdb {args:?} ran past {deadline:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let took = start.elapsed();
    let (out, err) = (out.join().unwrap(), err.join().unwrap());
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation") && !err.contains("overflow"),
        "animdb {args:?} broke: {err}"
    );
    let Some(code) = ended.code else { panic!("animdb {args:?} was killed by a signal\n{err}") };
    let peak = ended.peak;
    assert!(peak <= peak_bytes, "animdb {args:?} took {peak} bytes, more than {peak_bytes}");
    Ran { ok: code == 0, out, err: common::located(&err), took, peak }
}

/// A located error: `FILE:LINE:COL: error: …` naming `what`.
fn located(r: &Ran, file: &Path, what: &str) {
    assert!(!r.ok, "accepted: {}", r.out);
    let f = file.display().to_string();
    assert!(r.err.contains(&format!("{f}:")) && r.err.contains(": error: "), "not located: {}", r.err);
    assert!(r.err.contains(what), "{what:?} not said: {}", r.err);
}

fn db(dir: &tempfile::TempDir) -> String {
    dir.path().join("lib.db").display().to_string()
}

#[test]
fn protos_nested_ten_thousand_deep_are_refused_where_they_go_too_deep() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("#VRML V2.0 utf8\n");
    for k in 0..10_000 {
        text += &format!("PROTO P{k} [] {{\n");
    }
    text += "Group {}\n";
    text += &"}\n".repeat(10_000);
    let file = dir.path().join("deep.wrl");
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    let d = db(&dir);
    for args in [vec!["check", f], vec!["info", f], vec!["render", f, "-o", "/dev/null"], vec!["--db", &d, "import", f]]
    {
        located(&bounded(&args), &file, "nested deeper than 200");
    }
}

#[test]
fn a_query_of_ten_thousand_parentheses_is_refused_at_the_one_too_deep() {
    let dir = tempfile::tempdir().unwrap();
    let q = format!("QUERY MODEL WHERE {}name = 'a'{}", "(".repeat(10_000), ")".repeat(10_000));
    let d = db(&dir);
    let r = bounded(&["--db", &d, "query", &q]);
    assert!(!r.ok && r.err.contains("query:1:83: error: expected at most 64 parentheses"), "{}", r.err);
    let script = dir.path().join("q.ops");
    std::fs::write(&script, format!("{q}\n")).unwrap();
    let r = bounded(&["--db", &d, "run", script.to_str().unwrap()]);
    assert!(!r.ok && r.err.contains("at most 64 parentheses"), "{}", r.err);
    // Parentheses as a person writes them still read.
    let r = bounded(&["--db", &d, "query", "QUERY MODEL WHERE ((name = 'dog') OR (name ~ 'ball'))"]);
    assert!(r.ok && r.out.contains("dog"), "{}", r.err);
}

/// `DEF Ln Transform { children [ USE Ln-1 USE Ln-1 ] }`, `levels` of them.
fn doubling(levels: usize) -> String {
    let mut text = String::from("#VRML V2.0 utf8\nDEF L0 Transform { children Shape { geometry Box {} } }\n");
    for k in 1..=levels {
        text += &format!("DEF L{k} Transform {{ children [ USE L{} USE L{} ] }}\n", k - 1, k - 1);
    }
    text
}

#[test]
fn uses_that_double_level_after_level_are_refused_before_they_are_expanded() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("doubling.wrl");
    std::fs::write(&file, doubling(20)).unwrap();
    assert!(std::fs::metadata(&file).unwrap().len() < 1500);
    let f = file.to_str().unwrap();
    let d = db(&dir);
    for args in [
        vec!["check", f],
        vec!["render", f, "--braille", "--size", "40x20"],
        vec!["--db", &d, "import", f],
        vec!["pose", f, "--time", "0"],
    ] {
        let r = bounded(&args);
        located(&r, &file, "once their USEs are expanded");
        assert!(r.took < Duration::from_secs(5), "{args:?} took {:?}", r.took);
    }
    // Sharing within the budget is drawn: ten levels are 4,000 nodes.
    let small = dir.path().join("ten.wrl");
    std::fs::write(&small, doubling(10)).unwrap();
    let r = bounded(&["render", small.to_str().unwrap(), "--braille", "--size", "40x20", "--color", "none"]);
    assert!(r.ok, "{}", r.err);
}

#[test]
fn a_bvh_header_claiming_a_billion_frames_costs_what_the_file_holds() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from(
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
    );
    // Many joints: the claim times the channels is what a reader sized by the header allocates.
    for k in 0..150 {
        text += &format!(
            " JOINT j{k}\n {{\n  OFFSET 0 0.1 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  End Site\n  {{\n   OFFSET 0 0.1 0\n  }}\n }}\n"
        );
    }
    text += "}\nMOTION\nFrames: 1000000000\nFrame Time: 0.033\n";
    for _ in 0..3 {
        text += &"0 ".repeat(906);
        text += "\n";
    }
    let file = dir.path().join("claims.bvh");
    std::fs::write(&file, text).unwrap();
    let f = file.to_str().unwrap();
    let d = db(&dir);
    for args in [vec!["info", f], vec!["--db", &d, "import", f]] {
        located(&bounded(&args), &file, "frame 4 of 1000000000");
    }
}

#[test]
fn a_use_of_a_forty_thousand_character_name_is_said_without_a_table_of_its_square() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("long.wrl");
    let name = "B".repeat(40_000);
    std::fs::write(&file, format!("#VRML V2.0 utf8\nDEF {name}C Transform {{}}\nGroup {{ children USE {name} }}\n"))
        .unwrap();
    let r = bounded(&["check", file.to_str().unwrap()]);
    located(&r, &file, "no node DEFined before this point");
    assert!(r.took < Duration::from_secs(5), "{:?}", r.took);
}

#[test]
fn numbers_that_read_as_infinities_are_refused_where_they_stand() {
    let dir = tempfile::tempdir().unwrap();
    let wrl = dir.path().join("inf.wrl");
    std::fs::write(&wrl, "#VRML V2.0 utf8\nTransform { translation 1e39 0 0 }\n").unwrap();
    let r = bounded(&["check", wrl.to_str().unwrap()]);
    located(&r, &wrl, "out of range");
    assert!(r.err.contains(":2:25:"), "{}", r.err);
    let bvh = dir.path().join("inf.bvh");
    std::fs::write(
        &bvh,
        "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 3 Xposition Yposition Zposition\n End Site\n {\n  OFFSET 0 1 0\n }\n}\nMOTION\nFrames: 2\nFrame Time: 0.1\n0 0 0\n0 1e999 0\n",
    )
    .unwrap();
    let d = db(&dir);
    let r = bounded(&["--db", &d, "import", bvh.to_str().unwrap()]);
    located(&r, &bvh, "out of range");
    // Nothing half stored.
    let r = bounded(&["--db", &d, "ls", "--kind", "motion"]);
    assert!(!r.out.contains("inf"), "{}", r.out);
}

#[test]
fn what_a_script_builds_is_bounded_and_every_number_it_writes_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let d = db(&dir);
    // The library made (and seeded) first, outside the deadline.
    assert!(animdb(&["--db", &d, "ls"]).status.success());
    let run = |name: &str, text: &str| {
        let f = dir.path().join(name);
        std::fs::write(&f, text).unwrap();
        let out = dir.path().join(format!("{name}.wrl"));
        let args = ["--db", &d, "run", f.to_str().unwrap(), "-o", out.to_str().unwrap()];
        (bounded_by(&args, SCRIPT_DEADLINE, SCRIPT_PEAK_BYTES), f)
    };
    let w = "Dog_Wagging.dog.wagging";
    for (name, text, said) in [
        (
            "dup.ops",
            format!("OPEN Dog_Wagging\nDUPLICATE {w} BY 100\nDUPLICATE {w} BY 1000\n"),
            ":3:1: error: the result would have 3193000 keys, more than the 1000000",
        ),
        (
            "speed.ops",
            format!("OPEN Dog_Wagging\nCHANGE SPEED {w} BY 1e-307\n"),
            ":2:1: error: the result would last 1.2e307 s, longer than the 1e6 s",
        ),
        (
            "join.ops",
            format!("OPEN Dog_Wagging\nJOIN {w} WITH translation (1e308, 1e308, 0)\n"),
            ":2:1: error: the result would hold a number that is not finite (inf)",
        ),
        (
            // A scene inserted into itself doubles: refused before the statement that would pass
            // the limit builds anything.
            "insert.ops",
            format!("OPEN Croquet\n{}", "INSERT Croquet TO Croquet\n".repeat(20)),
            ":16:1: error: the result would have 1605",
        ),
        (
            "window.ops",
            format!("OPEN Dog_Wagging\nPROJECT {w} WHEN (2s, 30)\n"),
            ":2:33: error: the window ends (1 s) before it starts (2 s)",
        ),
    ] {
        let (r, f) = run(name, &text);
        assert!(!r.ok, "{name} ran: {}", r.out);
        assert!(r.err.contains(&format!("{}{said}", f.display())), "{name}: {}", r.err);
        if name == "insert.ops" {
            assert!(r.err.contains(" nodes, more than the 1000000 a scene may have"), "{}", r.err);
        }
        // The statement is named, in the exponent form a person wrote.
        assert!(!r.err.contains("0.000000000000"), "{name}: {}", r.err);
    }
}

/// A BVH whose joints form one chain `n` long, a frame of zeros.
fn chain(n: usize) -> String {
    let mut text = String::from(
        "HIERARCHY\nROOT j0\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n",
    );
    for k in 1..n {
        text += &format!("JOINT j{k}\n{{\n OFFSET 0 0.01 0\n CHANNELS 3 Zrotation Xrotation Yrotation\n");
    }
    text += "End Site\n{\n OFFSET 0 0.01 0\n}\n";
    text += &"}\n".repeat(n);
    text += &format!("MOTION\nFrames: 1\nFrame Time: 0.1\n{}\n", "0 ".repeat(6 + 3 * (n - 1)));
    text
}

#[test]
fn what_is_stored_from_a_bvh_is_read_back_and_what_could_not_be_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = db(&dir);
    let longest = dir.path().join("longest.bvh");
    std::fs::write(&longest, chain(animdb::bvh::read::MAX_CHAIN)).unwrap();
    let r = bounded(&["--db", &d, "--empty", "import", longest.to_str().unwrap()]);
    assert!(r.ok, "{}", r.err);
    // Exported as a motion on its model, the file reads back and draws.
    let out = dir.path().join("back.wrl");
    let r = bounded(&["--db", &d, "export", "longest", "--kind", "motion", "-o", out.to_str().unwrap()]);
    assert!(r.ok, "{}", r.err);
    let r = bounded(&["check", out.to_str().unwrap()]);
    assert!(r.ok, "the stored chain does not read back: {}", r.err);
    let r = bounded(&["render", out.to_str().unwrap(), "--braille", "--size", "40x20", "--color", "none"]);
    assert!(r.ok, "{}", r.err);
    // One joint more is refused where it goes too deep, and nothing is stored.
    let over = dir.path().join("over.bvh");
    std::fs::write(&over, chain(animdb::bvh::read::MAX_CHAIN + 1)).unwrap();
    let r = bounded(&["--db", &d, "import", over.to_str().unwrap()]);
    located(&r, &over, "nested deeper than 190");
    assert!(!bounded(&["--db", &d, "ls"]).out.contains("over"));
}

#[test]
fn rendering_more_frames_takes_more_time_not_more_memory() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("spin.wrl");
    std::fs::write(
        &scene,
        "#VRML V2.0 utf8\nDEF T Transform { children Shape { geometry Box { size 1 1 1 } } }\n\
         DEF C TimeSensor { cycleInterval 4 loop TRUE }\n\
         DEF R OrientationInterpolator { key [0 0.5 1] keyValue [0 1 0 0, 0 1 0 3.14, 0 1 0 6.28] }\n\
         ROUTE C.fraction_changed TO R.set_fraction\nROUTE R.value_changed TO T.set_rotation\n",
    )
    .unwrap();
    let render = |frames: usize| {
        let out = dir.path().join(format!("f{frames}.png"));
        let frames = frames.to_string();
        let args =
            ["render", scene.to_str().unwrap(), "--frames", &frames, "--size", "600x600", "-o", out.to_str().unwrap()];
        let r = bounded_by(&args, SCRIPT_DEADLINE, PEAK_BYTES);
        assert!(r.ok, "{}", r.err);
        assert!(std::fs::metadata(&out).unwrap().len() > 0);
        r.peak
    };
    let (few, many) = (render(8), render(40));
    // Held, the 32 frames more would be 46 MB of pixels; streamed, they cost nothing.
    assert!(many < few + 12_000_000, "8 frames peaked at {few} bytes, 40 at {many}");
}

/// A file of `lines` written a line at a time: the test process never holds it, for a child's peak
/// memory as the kernel counts it starts from the peak of the process that started it (an exec
/// keeps the larger of the two).
fn written(path: &Path, first: &str, lines: usize, line: impl Fn(usize) -> String) -> u64 {
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    std::io::Write::write_all(&mut out, first.as_bytes()).unwrap();
    for k in 0..lines {
        std::io::Write::write_all(&mut out, line(k).as_bytes()).unwrap();
    }
    drop(out);
    std::fs::metadata(path).unwrap().len()
}

/// Issue 15's bound, on a file of the densest shape (three nodes and four fields a line of 100
/// bytes): what `check` holds grows by less than three times what the file grows by (8 MB against
/// 4 MB, so that what the program holds whatever its input drops out). It reads the file a run of
/// statements at a time and keeps the scene graph by columns; holding the text whole took one time
/// more, the graph node by node (48 bytes a node, a heap block for its fields) three more.
#[test]
fn checking_a_big_file_takes_less_than_three_times_its_size() {
    let dir = tempfile::tempdir().unwrap();
    let line = |k: usize| {
        format!(
            "DEF T{k} Transform {{ translation {} {} 0 children Shape {{ geometry Box {{ size 0.5 0.5 0.5 }} }} }}\n",
            k % 1000,
            k / 1000
        )
    };
    let peak = |lines: usize| {
        let f = dir.path().join(format!("t{lines}.wrl"));
        let size = written(&f, "#VRML V2.0 utf8\n", lines, line);
        let r = bounded_by(&["check", f.to_str().unwrap()], SCRIPT_DEADLINE, PEAK_BYTES);
        assert!(r.ok, "{}", r.err);
        (size, r.peak)
    };
    let ((small, less), (big, more)) = (peak(40_000), peak(80_000));
    let ratio = (more - less) as f64 / (big - small) as f64;
    assert!(ratio < 3.0, "{} bytes more of text took {} bytes more: {ratio:.2} times", big - small, more - less);
}

/// A file that is not VRML97 at all is refused from its first bytes: 64 MB of something else on
/// one line is not read to its end first (the reader holds whole statements, and such a file
/// never ends one).
#[test]
fn a_big_file_that_is_not_vrml_is_refused_from_its_first_line() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("video.wrl");
    let size = written(&f, "", 4_000_000, |_| "RIFF not a scene ".to_string());
    let r = bounded(&["check", f.to_str().unwrap()]);
    located(&r, &f, "not a VRML97 file");
    assert!(r.err.contains("found `RIFF not a scene"), "{}", r.err);
    assert!(r.peak < size / 2, "{} bytes to refuse {size}", r.peak);
}
