//! The terminal application as a user meets it: the real binary in a real terminal (tmux), keys sent
//! to it, its screen read back; and `animdb` without a terminal explaining itself.

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

use common::tmux::Tmux;
use common::*;

#[test]
fn the_application_opens_makes_statements_and_quits() {
    let Some(_) = oracle("tmux") else { return };
    let dir = tempfile::tempdir().unwrap();
    let t = Tmux { socket: dir.path().join("tmux.sock") };
    let db = dir.path().join("lib.db");
    let cmd = format!("{} --db {}", env!("CARGO_BIN_EXE_animdb"), db.display());
    assert!(t.run(&["new-session", "-d", "-x", "100", "-y", "30", &cmd]).status.success());
    let s = t.wait_for("1 Query");
    assert!(s.contains("2 Scene Graph") && s.contains("Commands") && s.contains("Results"), "{s}");
    // A query typed in the form: ranked, scored results, and its QUERY pending.
    t.keys(&["Enter", "animal", "Enter"]);
    let s = t.wait_for("QUERY MODEL WHERE category = 'animal'");
    assert!(s.contains("1.000  model  dog") && s.contains("Results: 1 ranked"), "{s}");
    // A statement at the : line shows in the command pane; the status bar says the scene is unsaved.
    t.keys(&[":", "NEW SCENE Story", "Enter"]);
    let s = t.wait_for("1 NEW SCENE Story");
    assert!(s.contains("Story*"), "{s}");
    // In the Scene Graph view: a stored scene opened, and its sofa deleted, by keys.
    t.keys(&["2", "o", "Maggie_on_sofa", "Enter"]);
    t.wait_for("2 OPEN Maggie_on_sofa");
    t.keys(&["j", "j", "j", "d"]);
    let s = t.wait_for("▸ DELETE sofa FROM Maggie_on_sofa");
    assert!(s.contains("▸ DELETE sofa FROM Maggie_on_sofa"), "{s}");
    t.keys(&["Enter"]);
    let s = t.wait_for("3 DELETE sofa FROM Maggie_on_sofa");
    assert!(s.contains("3 DELETE sofa FROM Maggie_on_sofa"), "{s}");
    // q asks, since nothing is saved; y quits.
    t.keys(&["q"]);
    let s = t.wait_for("Quit?");
    assert!(s.contains("Quit anyway?"), "{s}");
    t.keys(&["y"]);
    let start = Instant::now();
    while t.alive() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(!t.alive(), "animdb did not quit");
}

#[test]
fn without_a_terminal_animdb_prints_its_help() {
    let o = animdb(&[]);
    assert!(o.status.success());
    let text = stdout(&o);
    assert!(text.contains("Usage") && text.contains("tui"), "{text}");
}

/// Pixels of the preview's background colour in the rectangle `x0..x1` × `y0..y1` of an RGB screen.
fn preview_background(shot: &(u32, u32, Vec<u8>), (x0, y0, x1, y1): (u32, u32, u32, u32)) -> usize {
    let (w, h, rgba) = shot;
    let bg = animdb::theme::Theme::default().preview.background.sixel_exact().0;
    (y0..y1.min(*h))
        .flat_map(|y| (x0..x1.min(*w)).map(move |x| ((y * w + x) * 4) as usize))
        .filter(|&k| rgba[k..k + 3] == bg)
        .count()
}

/// Pixels that differ between two screens in a rectangle.
fn changed(a: &(u32, u32, Vec<u8>), b: &(u32, u32, Vec<u8>), (x0, y0, x1, y1): (u32, u32, u32, u32)) -> usize {
    let w = a.0;
    (y0..y1)
        .flat_map(|y| (x0..x1).map(move |x| ((y * w + x) * 4) as usize))
        .filter(|&k| a.2[k..k + 3] != b.2[k..k + 3])
        .count()
}

#[test]
fn in_a_sixel_terminal_the_preview_shows_plays_and_leaves_nothing_behind() {
    let (Some(_), Some(_), Some(_), Some(_)) =
        (oracle("xterm"), oracle("xvfb-run"), oracle("import"), oracle("xdotool"))
    else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let app = format!("{} --db {}", env!("CARGO_BIN_EXE_animdb"), d.join("lib.db").display());
    let shot = |name: &str| format!("import -window root '{}'", d.join(format!("{name}.png")).display());
    // xterm as a VT340 (it answers that it draws sixel), 120 × 40 cells of 6 × 13 pixels: the preview
    // beside the view. Keys from xdotool; screenshots of the X screen at each step.
    let script = format!(
        "xterm -ti vt340 -fn 6x13 -geometry 120x40+0+0 -e {app} &\n\
         W=$(xdotool search --sync --class xterm | head -1); xdotool windowfocus --sync $W; sleep 3\n\
         xdotool type --delay 40 ':OPEN Dog_kicking'; xdotool key Return; sleep 1.5; {a}\n\
         xdotool key space; sleep 0.5; {b1}; sleep 0.4; {b2}; sleep 0.4; {b3}; xdotool key space\n\
         xdotool key p; sleep 1; {c}\n\
         xdotool key p; sleep 0.5; xdotool key 8; sleep 1; {vrml}\n\
         xdotool key question; sleep 1; {help}; xdotool key Escape; sleep 0.5\n\
         xdotool windowsize $W 600 520; sleep 2; {e}\n\
         xdotool key q; sleep 1; kill %1 2>/dev/null; true\n",
        a = shot("shown"),
        b1 = shot("playing1"),
        b2 = shot("playing2"),
        b3 = shot("playing3"),
        c = shot("hidden"),
        vrml = shot("vrml"),
        help = shot("help"),
        e = shot("resized"),
    );
    let _one_at_a_time = common::one_x_server();
    let run =
        Command::new("xvfb-run").args(["-a", "-s", "-screen 0 800x600x24", "sh", "-c", &script]).output().unwrap();
    let read = |name: &str| {
        let p = d.join(format!("{name}.png"));
        assert!(p.exists(), "no screenshot {name}: {}", String::from_utf8_lossy(&run.stderr));
        read_png(&p)
    };
    // 120 columns: the preview takes the right 45 % (x from about 400 px), below the tab row.
    let right = (400, 14, 720, 460);
    let shown = read("shown");
    let whole = (0, 0, 720, 520);
    assert!(preview_background(&shown, right) > 200 * 200, "the sixel preview shows the scene");
    let (p1, p2, p3) = (read("playing1"), read("playing2"), read("playing3"));
    assert!(preview_background(&p2, right) > 200 * 200, "the picture stays while playing");
    let inside = (410, 30, 710, 450);
    // The kick moves the dog from shot to shot (a loaded machine may draw fewer frames: any two differ).
    let most = [changed(&p1, &p2, inside), changed(&p2, &p3, inside), changed(&p1, &p3, inside)].into_iter().max();
    assert!(most > Some(100), "the picture changes while playing: {most:?}");
    assert_eq!(preview_background(&read("hidden"), whole), 0, "the preview hidden leaves no picture");
    assert!(preview_background(&read("vrml"), right) > 200 * 200, "another tab has the preview too");
    assert_eq!(preview_background(&read("help"), whole), 0, "a popup over the preview leaves no picture");
    // 100 × 40 cells after the resize: narrower than 120 the preview goes below the view, so nothing
    // of the picture may be left at the top right where it was.
    let resized = read("resized");
    assert_eq!(preview_background(&resized, (0, 0, 600, 200)), 0, "no stale picture after the resize");
    assert!(preview_background(&resized, (0, 200, 600, 520)) > 100 * 100, "the picture drawn where it moved");
}

/// The first `n` statements of Table 3, in their canonical text (line 13 holds two).
fn table3(n: usize) -> Option<Vec<String>> {
    let script = shared_script("table3.ops")?;
    let stmts = animdb::ops::parse_script(&script).expect("Table 3 parses");
    Some(stmts.into_iter().take(n).map(|s| s.statement.to_string()).collect())
}

#[test]
fn table3_by_keys_is_table3_typed_and_q_leaves_the_terminal_as_it_was() {
    let (Some(_), Some(lines)) = (oracle("tmux"), table3(6)) else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let bin = env!("CARGO_BIN_EXE_animdb");
    let db = d.join("lib.db");
    let t = Tmux { socket: d.join("tmux.sock") };
    // The shell records the terminal's modes after animdb quits.
    let cmd = format!("{bin} --db {}; stty -a > {}; sleep 60", db.display(), d.join("stty").display());
    assert!(t.run(&["new-session", "-d", "-x", "200", "-y", "60", &cmd]).status.success());
    t.wait_for("1 Query");
    // 1: work on Maggie_on_sofa (no statement), find the sofa, DELETE it, SAVE AS Maggie.
    t.keys(&["2", "c", "Maggie_on_sofa", "Enter", "/", "sofa", "Enter", "d"]);
    t.wait_for("▸ DELETE sofa FROM Maggie_on_sofa");
    t.keys(&["a", "Maggie", "Enter"]);
    t.wait_for(&format!("1 {}", lines[0]));
    // 2: the Query form, name ~ bed, the first result, SAVE AS Maggie_Bed.
    t.keys(&["1", "j", "Enter", "bed", "Enter"]);
    t.wait_for("name ~ 'bed'");
    // Down past the form's fields to the first result.
    let s = t.press_until("j", "▸ INSERT bed TO Maggie PARENT ROOT", 20);
    assert!(s.contains("▸ INSERT bed TO Maggie PARENT ROOT"), "{s}");
    t.keys(&["a", "Maggie_Bed", "Enter"]);
    t.wait_for(&format!("2 {}", lines[1]));
    // 3: typed.
    t.keys(&[":", &lines[2], "Enter"]);
    t.wait_for("3 EDIT bed");
    // 4: scenes named like Dog_Wagging: the first goes into the current scene, SAVE AS Maggie_on_Bed_dog.
    // Up to the top of the form (the kind), down to the name.
    t.press_until("k", "▸ QUERY MODEL WHERE name ~ 'bed'", 20);
    t.keys(&["k", "k", "k", "k", "k", "k", "k", "k", "k", "k", "j", "j"]);
    t.keys(&["m", "m", "Enter", "BSpace", "BSpace", "BSpace", "Dog_Wagging", "Enter"]);
    t.wait_for("name ~ 'Dog_Wagging'");
    let s = t.press_until("j", "▸ INSERT Dog_Wagging TO Maggie_on_Bed PARENT ROOT", 20);
    assert!(s.contains("▸ INSERT Dog_Wagging TO Maggie_on_Bed PARENT ROOT"), "{s}");
    t.keys(&["a", "Maggie_on_Bed_dog", "Enter"]);
    t.wait_for(&format!("4 {}", lines[3]));
    // 5: typed.
    t.keys(&[":", &lines[4], "Enter"]);
    t.wait_for("5 EDIT Dog_Wagging");
    // 6: work on Croquet, find ball1, EXTRACT it as green_ball.
    t.keys(&["2", "c", "Croquet", "Enter", "/", "ball1", "Enter", "e", "green_ball", "Enter"]);
    let s = t.wait_for(&format!("6 {}", lines[5]));
    // The command pane holds exactly Table 3's lines 1 to 6, in order, and no other statement.
    let pane: Vec<String> = s
        .lines()
        .skip_while(|l| !l.starts_with("┌Commands"))
        .skip(1)
        .take_while(|l| !l.starts_with('└'))
        .filter_map(|l| {
            let l = l.trim_start_matches(['│', ' ']).trim_end_matches(['│', ' ']);
            let (n, rest) = l.split_once(' ')?;
            n.parse::<usize>().ok().map(|_| rest.trim().to_string())
        })
        .collect();
    assert_eq!(pane, lines, "{s}");
    // The scene they make, saved from the VRML view.
    let by_keys = d.join("by_keys.wrl");
    t.keys(&["c", "Maggie_on_Bed_dog", "Enter", "8", "w", &by_keys.display().to_string(), "Enter"]);
    t.wait_for("7 SAVE");

    // The same six typed at the : line, in another run.
    let typed_t = Tmux { socket: d.join("tmux2.sock") };
    let cmd = format!("{bin} --db {}", d.join("lib2.db").display());
    assert!(typed_t.run(&["new-session", "-d", "-x", "200", "-y", "60", &cmd]).status.success());
    typed_t.wait_for("1 Query");
    let typed = d.join("typed.wrl");
    typed_t.keys(&[":", &lines.join("; "), "Enter"]);
    typed_t.wait_for("6 EXTRACT");
    typed_t.keys(&["2", "c", "Maggie_on_Bed_dog", "Enter", "8", "w", &typed.display().to_string(), "Enter"]);
    typed_t.wait_for("7 SAVE");
    let read = |p: &std::path::Path| {
        let start = Instant::now();
        while !p.exists() && start.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(100));
        }
        std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
    };
    let (a, b) = (read(&by_keys), read(&typed));
    assert!(a.contains("DEF Dog_Wagging") || a.contains("dog"), "the dog is in the scene");
    assert_eq!(a, b, "the scene made by keys writes the VRML the typed statements write");

    // q asks (nothing is saved to the database), y quits; the terminal is as it was.
    t.keys(&["q", "y"]);
    let stty = d.join("stty");
    let start = Instant::now();
    while !stty.exists() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_millis(200));
    let modes = std::fs::read_to_string(&stty).expect("animdb quit");
    assert!(
        modes.contains(" icanon") && modes.contains(" echo ") && !modes.contains("-icanon"),
        "raw mode left: {modes}"
    );
    let state =
        String::from_utf8_lossy(&t.run(&["display", "-p", "#{alternate_on} #{cursor_flag}"]).stdout).into_owned();
    assert_eq!(state.trim(), "0 1", "the alternate screen left and the cursor shown");
}

#[test]
fn a_keymap_with_a_mistake_is_said_before_the_terminal_is_taken() {
    let dir = tempfile::tempdir().unwrap();
    let keys = dir.path().join("keys.toml");
    std::fs::write(&keys, "[global]\nundo = \"C-z\"\n[scene_graph]\ndelet = \"x\"\n").unwrap();
    let db = dir.path().join("lib.db");
    let o = animdb(&["--db", db.to_str().unwrap(), "tui", "--keys", keys.to_str().unwrap()]);
    assert!(!o.status.success());
    let err = stderr(&o);
    assert!(err.contains("keys.toml:4:1: error: no command delet in [scene_graph]; did you mean delete?"), "{err}");
    assert!(!db.exists(), "nothing is made before the keymap is read");
}

#[test]
fn at_80x24_and_200x60_every_view_is_reachable_and_the_keys_are_listed() {
    let Some(_) = oracle("tmux") else { return };
    let dir = tempfile::tempdir().unwrap();
    let bin = env!("CARGO_BIN_EXE_animdb");
    let views = [
        "Query: conditions",
        "Scene Graph: Dog_kicking",
        "Model Metadata",
        "Motion Adjustment",
        "Timeline: Dog_kicking",
        "Retarget",
        "Motion Mapping",
        "VRML Text: line 1 of",
        "Database: ",
    ];
    for (w, h) in [(80, 24), (200, 60)] {
        let t = Tmux { socket: dir.path().join(format!("tmux{w}.sock")) };
        let db = dir.path().join(format!("lib{w}.db"));
        let cmd = format!("{bin} --db {} tui Dog_kicking", db.display());
        assert!(t.run(&["new-session", "-d", "-x", &w.to_string(), "-y", &h.to_string(), &cmd]).status.success());
        t.wait_for("Scene Graph: Dog_kicking");
        // By number, then round again by Tab.
        for (k, title) in views.iter().enumerate() {
            t.keys(&[&(k + 1).to_string()]);
            let s = t.wait_for(title);
            assert!(s.contains(title), "{w}×{h}, view {}:\n{s}", k + 1);
        }
        // Tab after the last view comes round to the first; BackTab goes back.
        t.keys(&["Tab"]);
        let s = t.wait_for(views[0]);
        assert!(s.contains(views[0]), "{w}×{h}: Tab from the last view:\n{s}");
        t.keys(&["BTab"]);
        let s = t.wait_for(views[8]);
        assert!(s.contains(views[8]), "{w}×{h}: BackTab from the first view:\n{s}");
        // The help lists the view's keys and the global ones, scrolled where it does not fit.
        t.keys(&["2", "?"]);
        let s = t.wait_for("Keys");
        assert!(s.contains("DELETE: the node") && s.contains("everywhere"), "{w}×{h}:\n{s}");
        if h < 40 {
            assert!(s.contains("j k scroll"), "{s}");
        }
        t.keys(&["Escape", "q"]);
        let start = Instant::now();
        while t.alive() && start.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(100));
        }
        assert!(!t.alive(), "{w}×{h}: q quits (nothing unsaved)");
    }
}

/// User and system CPU time of a process so far, in clock ticks.
fn cpu_ticks(pid: &str) -> u64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // After the command name in parentheses: state is field 3, utime 14 and stime 15.
    let rest = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = rest.split_whitespace().collect();
    f.get(11).and_then(|u| u.parse::<u64>().ok()).unwrap_or(0)
        + f.get(12).and_then(|s| s.parse::<u64>().ok()).unwrap_or(0)
}

#[test]
fn an_idle_application_draws_nothing_and_uses_no_cpu() {
    let Some(_) = oracle("tmux") else { return };
    let dir = tempfile::tempdir().unwrap();
    let t = Tmux { socket: dir.path().join("tmux.sock") };
    let out = dir.path().join("sent");
    let cmd =
        format!("exec {} --db {} tui Dog_kicking", env!("CARGO_BIN_EXE_animdb"), dir.path().join("lib.db").display());
    assert!(t.run(&["new-session", "-d", "-x", "160", "-y", "48", &cmd]).status.success());
    t.wait_for("Scene Graph: Dog_kicking");
    // Everything the application sends to its terminal from now on.
    assert!(t.run(&["pipe-pane", "-o", &format!("cat >> '{}'", out.display())]).status.success());
    let pid = String::from_utf8_lossy(&t.run(&["display", "-p", "#{pane_pid}"]).stdout).trim().to_string();
    std::thread::sleep(Duration::from_millis(500));
    let sent = |p: &std::path::Path| std::fs::metadata(p).map(|m| m.len()).unwrap_or(0);
    let (bytes, ticks) = (sent(&out), cpu_ticks(&pid));
    std::thread::sleep(Duration::from_secs(2));
    assert_eq!(sent(&out), bytes, "two idle seconds sent nothing");
    assert!(cpu_ticks(&pid) <= ticks + 1, "two idle seconds used {} ticks of CPU", cpu_ticks(&pid) - ticks);
    // A key draws (the check can fail): the frame it changes is sent.
    t.keys(&["j"]);
    std::thread::sleep(Duration::from_millis(500));
    assert!(sent(&out) > bytes, "a key is answered with a frame");
    // Playing sends frames until paused.
    t.keys(&["Space"]);
    std::thread::sleep(Duration::from_millis(1000));
    let playing = sent(&out);
    t.keys(&["Space"]);
    std::thread::sleep(Duration::from_millis(300));
    let paused = sent(&out);
    assert!(paused > bytes + 24 * 100, "a played second sends frames: {} bytes", paused - bytes);
    std::thread::sleep(Duration::from_millis(1000));
    assert_eq!(sent(&out), paused, "paused, it is idle again ({playing} while playing)");
}

#[test]
fn a_file_given_to_tui_is_opened_without_storing_it() {
    let Some(_) = oracle("tmux") else { return };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("crates.wrl");
    std::fs::write(&file, "#VRML V2.0 utf8\nDEF Crate Transform { children Shape { geometry Box {} } }\n").unwrap();
    let t = Tmux { socket: dir.path().join("tmux.sock") };
    let db = dir.path().join("lib.db");
    let cmd = format!("{} --db {} tui {}", env!("CARGO_BIN_EXE_animdb"), db.display(), file.display());
    assert!(t.run(&["new-session", "-d", "-x", "120", "-y", "40", &cmd]).status.success());
    let s = t.wait_for("Scene Graph: crates");
    assert!(s.contains("1 OPEN FILE '") && s.contains("Crate  Transform"), "{s}");
    assert!(!s.contains("crates*"), "opening changes nothing to save:\n{s}");
    t.keys(&["q"]);
    let start = Instant::now();
    while t.alive() && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(100));
    }
    let o = animdb(&["--db", db.to_str().unwrap(), "ls"]);
    assert!(!stdout(&o).contains("Crate"), "nothing stored:\n{}", stdout(&o));
}

/// The world positions `animdb pose` reports for a file at time `t`, by DEF name.
fn poses_of(file: &std::path::Path, t: f64) -> Vec<(String, Vec<f64>)> {
    let o = animdb(&["pose", file.to_str().unwrap(), "--time", &t.to_string(), "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mut out: Vec<(String, Vec<f64>)> = v
        .as_object()
        .unwrap()
        .values()
        .filter_map(|x| x.as_array())
        .flatten()
        .filter_map(|n| {
            let name = n.get("def").and_then(|d| d.as_str()).or_else(|| n.get("name")?.as_str())?.to_string();
            let p = n.get("position")?.as_array()?.iter().filter_map(|x| x.as_f64()).collect();
            Some((name, p))
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// Types `keys` (tests/keys) into the real binary in tmux, writes the session's statements and the
/// current scene, and checks them against `animdb run` of the paper's `script`: the same statements but
/// for `own_way` (those a view writes its own way), and the same poses within 1e-6 m at ten times.
/// `scene`: the scene the keys session writes with `w` (its current one), written by `run --scene`.
fn by_keys_in_a_terminal(keys: &str, script: &str, scene: &str, own_way: &[usize]) {
    let Some(_) = oracle("tmux") else { return };
    let Some(text) = shared_script(script) else { return };
    let lines: Vec<String> =
        animdb::ops::parse_script(&text).unwrap().into_iter().map(|s| s.statement.to_string()).collect();
    let n = lines.len();
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let t = Tmux { socket: d.join("tmux.sock") };
    let cmd = format!("{} --db {}", env!("CARGO_BIN_EXE_animdb"), d.join("lib.db").display());
    assert!(t.run(&["new-session", "-d", "-x", "200", "-y", "60", &cmd]).status.success());
    t.wait_for("1 Query");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    t.type_script(&std::fs::read_to_string(root.join("tests/keys").join(keys)).unwrap());
    let last = format!("{n:>3} ");
    let s = t.wait_within(&format!("{last}{}", lines[n - 1].split(' ').next().unwrap()), 300);
    assert!(s.contains(&last), "the last statement in the pane:\n{s}");
    // The session's statements, as the pane numbers them, and the scene as the VRML view saves it.
    let (ops, wrl) = (d.join("by_keys.ops"), d.join("by_keys.wrl"));
    t.type_script(&format!("X{}<Enter>8w{}<Enter>", ops.display(), wrl.display()));
    let saved = format!("{:>3} SAVE", n + 1);
    let s = t.wait_within(&saved, 60);
    assert!(s.contains(&saved), "{s}");
    let made: Vec<String> = std::fs::read_to_string(&ops).unwrap().lines().map(str::to_string).collect();
    assert_eq!(made.len(), n, "{made:#?}");
    for (k, (m, l)) in made.iter().zip(&lines).enumerate() {
        if !own_way.contains(&k) {
            assert_eq!(m, l, "statement {}", k + 1);
        }
    }
    // What `animdb run` writes of the paper's script, played: the same poses at ten times.
    let reference = d.join("ref.wrl");
    let db2 = d.join("lib2.db");
    let paper = root.join("../shared/scripts").join(script);
    let (db2, paper, written) = (db2.to_str().unwrap(), paper.to_str().unwrap(), reference.to_str().unwrap());
    let o = animdb(&["--db", db2, "run", paper, "-o", written, "--scene", scene]);
    assert!(o.status.success(), "{}", stderr(&o));
    for k in 0..10 {
        let time = k as f64 * 0.3;
        let (a, b) = (poses_of(&wrl, time), poses_of(&reference, time));
        assert_eq!(a.len(), b.len(), "at {time} s");
        for ((na, pa), (nb, pb)) in a.iter().zip(&b) {
            assert_eq!(na, nb);
            let dist = pa.iter().zip(pb).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            assert!(dist < 1e-6, "{na} at {time} s: {pa:?} against {pb:?}");
        }
    }
    // And the script the keys made replays to the same scene.
    let replayed = d.join("replayed.wrl");
    let db3 = d.join("lib3.db");
    let (db3, ops, replayed_to) = (db3.to_str().unwrap(), ops.to_str().unwrap(), replayed.to_str().unwrap());
    let o = animdb(&["--db", db3, "run", ops, "-o", replayed_to, "--scene", scene]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(poses_of(&replayed, 1.5), poses_of(&wrl, 1.5));
}

#[test]
fn all_of_table3_by_keystrokes_in_a_terminal_makes_what_animdb_run_makes() {
    // The EDIT without its unchanged POSITION and SIZE, the USE without the MAP that pairs a joint with
    // itself, the RETARGET naming the motion by the model it moves.
    by_keys_in_a_terminal("table3.keys", "table3.ops", "Maggie_kickingDog_rollingBall", &[2, 10, 11]);
}

#[test]
fn section2_by_keystrokes_in_a_terminal_makes_what_animdb_run_makes() {
    // The CROP and the JOIN name their motion from its scene (Andy_in_room.Andy.walking1,
    // Nancy.Nancy.walking) where the paper leaves the scene to the current one.
    by_keys_in_a_terminal("section2.keys", "section2.ops", "Nancy", &[3, 4]);
}

/// The pid of the program a tmux pane runs.
fn pane_pid(t: &Tmux) -> String {
    String::from_utf8_lossy(&t.run(&["display", "-p", "#{pane_pid}"]).stdout).trim().to_string()
}

/// The animdb a shell in `t` runs.
fn animdb_in(t: &Tmux) -> String {
    let pid = pane_pid(t);
    let child =
        String::from_utf8_lossy(&Command::new("pgrep").args(["-P", &pid]).output().unwrap().stdout).trim().to_string();
    if child.is_empty() { pid } else { child }
}

/// Two sessions on one library keep a log each (issue 28): a running one is never offered to another,
/// and after both are killed each comes back whole, on its own; the offer's question is never cut off,
/// and only y or n decides it.
#[test]
fn two_sessions_on_one_library_each_come_back_on_their_own() {
    let Some(_) = oracle("tmux") else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cmd = format!(
        "XDG_DATA_HOME={} {} --db {}",
        d.join("data").display(),
        env!("CARGO_BIN_EXE_animdb"),
        d.join("lib.db").display()
    );
    let (a, b) = (Tmux { socket: d.join("a.sock") }, Tmux { socket: d.join("b.sock") });
    for (t, scene) in [(&a, "First"), (&b, "Second")] {
        assert!(t.run(&["new-session", "-d", "-x", "120", "-y", "40", "sh"]).status.success());
        t.keys(&[&cmd, "Enter"]);
        let s = t.wait_for("1 Query");
        // The other session is running: it is not offered as one that did not end.
        assert!(!s.contains("Restore?"), "{s}");
        t.keys(&[":", &format!("NEW SCENE {scene}"), "Enter"]);
        t.wait_for(&format!("1 NEW SCENE {scene}"));
    }
    for t in [&a, &b] {
        assert!(Command::new("kill").args(["-KILL", &animdb_in(t)]).status().unwrap().success());
    }
    std::thread::sleep(Duration::from_millis(500));
    let mut got = Vec::new();
    for (k, t) in [&a, &b].into_iter().enumerate() {
        t.keys(&["stty sane", "C-j"]);
        std::thread::sleep(Duration::from_millis(300));
        t.keys(&[&cmd, "C-j"]);
        // The whole text, to its last words: the popup is as tall as it.
        let s = t.wait_for("the next start)");
        assert!(s.contains("(1 steps") && s.contains("Restore it? y") && s.contains("the next start)"), "{s}");
        // Space is no answer: the offer stays.
        t.keys(&["Space"]);
        std::thread::sleep(Duration::from_millis(300));
        assert!(t.screen().contains("Restore it? y"), "Space decided:\n{}", t.screen());
        t.keys(&["y"]);
        let s = t.wait_for("restored 1 statements");
        if k == 0 {
            assert!(s.contains("1 more session did not end"), "{s}");
        }
        let scene = ["First", "Second"].into_iter().find(|n| s.contains(&format!("1 NEW SCENE {n}")));
        got.push(scene.unwrap_or_else(|| panic!("no scene restored:\n{s}")));
    }
    got.sort();
    assert_eq!(got, ["First", "Second"], "each session came back on its own");
    for t in [&a, &b] {
        t.keys(&["q", "y"]);
    }
}

#[test]
fn a_killed_or_hung_up_session_is_offered_back_whole() {
    let Some(_) = oracle("tmux") else { return };
    for signal in ["KILL", "HUP", "TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let t = Tmux { socket: d.join("tmux.sock") };
        let cmd = format!(
            "XDG_DATA_HOME={} {} --db {}",
            d.join("data").display(),
            env!("CARGO_BIN_EXE_animdb"),
            d.join("lib.db").display()
        );
        // A shell that stays when animdb goes, to start it again in.
        assert!(t.run(&["new-session", "-d", "-x", "160", "-y", "48", "sh"]).status.success());
        t.keys(&[&cmd, "Enter"]);
        t.wait_for("1 Query");
        t.keys(&[":", "OPEN Maggie_on_sofa; DELETE sofa FROM Maggie_on_sofa SAVE AS Maggie; NEW SCENE Other", "Enter"]);
        t.wait_for("3 NEW SCENE Other");
        let pid = pane_pid(&t);
        let animdb_pid = String::from_utf8_lossy(&Command::new("pgrep").args(["-P", &pid]).output().unwrap().stdout)
            .trim()
            .to_string();
        let victim = if animdb_pid.is_empty() { pid.clone() } else { animdb_pid };
        assert!(Command::new("kill").args([&format!("-{signal}"), &victim]).status().unwrap().success());
        std::thread::sleep(Duration::from_millis(500));
        if signal == "TERM" {
            // Asked to stop, it leaves the terminal as it found it, saying the session is kept.
            let start = Instant::now();
            while t.run(&["display", "-p", "#{alternate_on}"]).stdout.starts_with(b"1") {
                assert!(start.elapsed() < Duration::from_secs(5), "still on the alternate screen after TERM");
                std::thread::sleep(Duration::from_millis(100));
            }
            let s = t.wait_for("the session is kept");
            assert!(s.contains("the session is kept"), "{s}");
        }
        // Started again on the same library: the offer, and everything back. (The killed program left
        // the terminal raw: Enter's return is no newline to the shell until `stty sane`.)
        t.keys(&["stty sane", "C-j"]);
        std::thread::sleep(Duration::from_millis(300));
        t.keys(&[&cmd, "C-j"]);
        // The offer's whole text, not its title alone: a capture may fall in the middle of a frame.
        let s = t.wait_for("(3 steps");
        assert!(s.contains("did not end") && s.contains("(3 steps"), "{signal}: {s}");
        // The popup is as tall as its text: the question is never cut off, nor what follows it.
        let whole = |s: &str| s.contains("Restore it?") && s.contains("the next start)");
        assert!(whole(&s), "{signal}: {s}");
        if signal == "KILL" {
            // Only y and n answer: Space does nothing, Esc leaves it for the next start.
            t.keys(&["Space"]);
            std::thread::sleep(Duration::from_millis(300));
            let s = t.screen();
            assert!(whole(&s), "Space kept the offer:\n{s}");
            t.keys(&["Escape"]);
            let s = t.wait_for("offered again at the next start");
            assert!(s.contains("offered again at the next start"), "{s}");
            t.keys(&["q"]);
            let start = Instant::now();
            while t.screen().contains("1 Query") && start.elapsed() < Duration::from_secs(10) {
                std::thread::sleep(Duration::from_millis(100));
            }
            t.keys(&[&cmd, "C-j"]);
            let s = t.wait_for("(3 steps");
            assert!(whole(&s), "offered again after Esc:\n{s}");
        }
        t.keys(&["y"]);
        let s = t.wait_for("restored 3 statements");
        for line in ["1 OPEN Maggie_on_sofa", "2 DELETE sofa FROM Maggie_on_sofa SAVE AS Maggie", "3 NEW SCENE Other"] {
            assert!(s.contains(line), "{signal}: {line}:\n{s}");
        }
        assert!(s.contains("Other*"), "{signal}: the current scene, unsaved:\n{s}");
        // The undo history too: u takes the third back, and the log knows it.
        t.keys(&["u"]);
        let s = t.wait_for("undone: NEW SCENE Other");
        assert!(s.contains("Maggie*"), "{s}");
        // A clean quit ends the session: no offer the next time.
        t.keys(&["q", "y"]);
        std::thread::sleep(Duration::from_millis(500));
        t.keys(&[&cmd, "C-j"]);
        let s = t.wait_for("1 Query");
        assert!(!s.contains("Restore?"), "{signal}: {s}");
        t.keys(&["q"]);
    }
}

#[test]
fn doctor_says_what_it_finds_and_what_it_will_use() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lib.db");
    assert!(animdb(&["--db", db.to_str().unwrap(), "ls"]).status.success());
    let o = animdb(&["--db", db.to_str().unwrap(), "doctor"]);
    let text = stdout(&o);
    assert!(o.status.success());
    let schema = format!("schema           version {}", animdb::db::schema::latest_version());
    for want in [
        "TERM",
        "NO_COLOR",
        "tmux",
        "ssh",
        "not a terminal",
        &schema,
        "integrity        ok",
        "objects          37",
        "keymap",
    ] {
        assert!(text.contains(want), "{want}:\n{text}");
    }
    // On a terminal it asks, and says what the preview will be.
    let Some(_) = oracle("tmux") else { return };
    let t = Tmux { socket: dir.path().join("tmux.sock") };
    let cmd = format!("{} --db {} doctor; sleep 30", env!("CARGO_BIN_EXE_animdb"), db.display());
    assert!(t.run(&["new-session", "-d", "-x", "120", "-y", "40", &cmd]).status.success());
    let s = t.wait_for("configuration");
    assert!(
        s.contains("tmux             yes")
            && s.contains("preview          braille")
            && s.contains("sixel            no"),
        "{s}"
    );
}

#[test]
fn a_theme_that_is_not_there_is_said_before_the_terminal_is_taken() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lib.db");
    let o = animdb(&["--db", db.to_str().unwrap(), "tui", "--theme", "lihgt"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("error: no theme named lihgt\n |\n = help: did you mean light?"), "{}", stderr(&o));
    let file = dir.path().join("mine.toml");
    std::fs::write(&file, "base = \"light\"\n[preview]\nbackground = \"#zz0000\"\n").unwrap();
    let o = animdb(&["--db", db.to_str().unwrap(), "tui", "--theme", file.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("mine.toml") && stderr(&o).contains("#zz0000"), "{}", stderr(&o));
    assert!(!db.exists(), "nothing is made before the theme is read");
}

/// Debian's OpenSSH server on a loopback port, with a host key and a user key made for the test and
/// nothing of the machine's own configuration; killed when dropped.
struct Sshd {
    child: std::process::Child,
    port: u16,
    dir: std::path::PathBuf,
}

impl Sshd {
    fn start(dir: &std::path::Path) -> Option<Sshd> {
        let sshd = std::path::Path::new("/usr/sbin/sshd");
        if !sshd.exists() || oracle("ssh").is_none() || oracle("ssh-keygen").is_none() {
            assert!(std::env::var_os("ANIMDB_REQUIRE_ORACLES").is_none(), "sshd is missing (openssh-server)");
            eprintln!("skipped: no OpenSSH server (openssh-server)");
            return None;
        }
        for key in ["host", "id"] {
            let st = Command::new("ssh-keygen")
                .args(["-q", "-t", "ed25519", "-N", ""])
                .arg("-f")
                .arg(dir.join(key))
                .status()
                .unwrap();
            assert!(st.success());
        }
        std::fs::copy(dir.join("id.pub"), dir.join("authorized_keys")).unwrap();
        // A port the system had free a moment ago.
        let port = std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
        let d = dir.display();
        let config = format!(
            "Port {port}\nListenAddress 127.0.0.1\nHostKey {d}/host\nAuthorizedKeysFile {d}/authorized_keys\n\
             PasswordAuthentication no\nKbdInteractiveAuthentication no\nPubkeyAuthentication yes\n\
             PermitRootLogin prohibit-password\nStrictModes no\nUsePAM no\nPidFile {d}/sshd.pid\n"
        );
        std::fs::write(dir.join("sshd_config"), config).unwrap();
        // The privilege separation directory sshd insists on (made by the package's service, which
        // does not run here).
        let _ = std::fs::create_dir_all("/run/sshd");
        let child = Command::new(sshd)
            .arg("-D")
            .arg("-f")
            .arg(dir.join("sshd_config"))
            .arg("-E")
            .arg(dir.join("sshd.log"))
            .spawn()
            .unwrap();
        let start = Instant::now();
        while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
            assert!(start.elapsed() < Duration::from_secs(10), "sshd did not listen");
            std::thread::sleep(Duration::from_millis(50));
        }
        Some(Sshd { child, port, dir: dir.to_path_buf() })
    }

    /// The ssh command line that runs `remote` on this server as the current user.
    fn ssh(&self, tty: bool, remote: &str) -> String {
        let d = self.dir.display();
        let user = String::from_utf8_lossy(&Command::new("id").arg("-un").output().unwrap().stdout).trim().to_string();
        format!(
            "ssh {} -i {d}/id -p {} -o StrictHostKeyChecking=no -o UserKnownHostsFile={d}/known -o BatchMode=yes -o LogLevel=ERROR {user}@127.0.0.1 '{remote}'",
            if tty { "-tt" } else { "-T" },
            self.port
        )
    }
}

impl Drop for Sshd {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Whether a process whose command line holds `text` is running.
fn running(text: &str) -> bool {
    Command::new("pgrep").args(["-f", text]).output().map(|o| o.status.success()).unwrap_or(false)
}

#[test]
fn over_a_real_ssh_connection_a_killed_client_leaves_the_session_to_restore() {
    let Some(_) = oracle("tmux") else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let Some(sshd) = Sshd::start(d) else { return };
    let db = d.join("lib.db");
    let remote =
        format!("XDG_DATA_HOME={} {} --db {}", d.join("data").display(), env!("CARGO_BIN_EXE_animdb"), db.display());
    // Through ssh, doctor knows it is on the far side of a connection.
    let out = Command::new("sh").args(["-c", &sshd.ssh(false, &format!("{remote} doctor"))]).output().unwrap();
    let said = stdout(&out);
    assert!(said.contains("ssh              yes (127.0.0.1"), "{}\n{said}", stderr(&out));

    let t = Tmux { socket: d.join("tmux.sock") };
    assert!(t.run(&["new-session", "-d", "-x", "160", "-y", "48", "sh"]).status.success());
    let connect = sshd.ssh(true, &remote);
    t.keys(&[&connect, "Enter"]);
    let s = t.wait_within("1 Query", 20);
    assert!(s.contains("1 Query"), "{s}");
    t.keys(&[":", "OPEN Maggie_on_sofa; DELETE sofa FROM Maggie_on_sofa SAVE AS Maggie; NEW SCENE Other", "Enter"]);
    t.wait_for("3 NEW SCENE Other");
    t.keys(&["u"]);
    t.wait_for("undone: NEW SCENE Other");

    // The connection goes as a dropped link takes it: the client killed, no goodbye to the server.
    let pane = pane_pid(&t);
    let client = String::from_utf8_lossy(&Command::new("pgrep").args(["-P", &pane, "ssh"]).output().unwrap().stdout)
        .trim()
        .to_string();
    assert!(!client.is_empty(), "no ssh client under the pane");
    assert!(Command::new("kill").args(["-KILL", &client]).status().unwrap().success());
    // The server hangs up on the far side's application, which ends.
    let start = Instant::now();
    while running(&format!("--db {}", db.display())) {
        assert!(start.elapsed() < Duration::from_secs(15), "animdb outlived its connection");
        std::thread::sleep(Duration::from_millis(100));
    }

    // Connected again: the offer, and the workspace back with its undo history.
    t.keys(&["stty sane", "C-j"]);
    std::thread::sleep(Duration::from_millis(300));
    t.keys(&[&connect, "C-j"]);
    let s = t.wait_within("(4 steps", 20);
    assert!(s.contains("did not end") && s.contains("(4 steps"), "{s}");
    t.keys(&["y"]);
    let s = t.wait_for("restored 2 statements");
    for line in ["1 OPEN Maggie_on_sofa", "2 DELETE sofa FROM Maggie_on_sofa SAVE AS Maggie"] {
        assert!(s.contains(line), "{line}:\n{s}");
    }
    assert!(!s.contains("3 NEW SCENE Other") && s.contains("Maggie*"), "{s}");
    // What was undone before the drop can be redone after it.
    t.keys(&["C-r"]);
    let s = t.wait_for("3 NEW SCENE Other");
    assert!(s.contains("3 NEW SCENE Other") && s.contains("Other*"), "{s}");
    t.keys(&["q", "y"]);
    let start = Instant::now();
    while running(&format!("--db {}", db.display())) && start.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(!running(&format!("--db {}", db.display())), "animdb did not quit");
}

#[test]
fn braille_frames_hide_the_cursor_while_they_play_and_ctrl_c_gives_it_back() {
    let Some(_) = oracle("tmux") else { return };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let files = d.join("sample");
    assert!(animdb(&["sample-db", "--write", files.to_str().unwrap()]).status.success());
    let t = Tmux { socket: d.join("tmux.sock") };
    assert!(t.run(&["new-session", "-d", "-x", "100", "-y", "40", "sh"]).status.success());
    let cursor = || String::from_utf8_lossy(&t.run(&["display", "-p", "#{cursor_flag}"]).stdout).trim().to_string();
    assert_eq!(cursor(), "1");
    let play = format!(
        "{} render {} --braille --frames 400 --fps 20; echo status=$?",
        env!("CARGO_BIN_EXE_animdb"),
        files.join("Nancy_walking.wrl").display()
    );
    t.keys(&[&play, "Enter"]);
    let start = Instant::now();
    while !t.screen().chars().any(|c| ('\u{2801}'..='\u{28ff}').contains(&c)) {
        assert!(start.elapsed() < Duration::from_secs(20), "no frame came:\n{}", t.screen());
        std::thread::sleep(Duration::from_millis(100));
    }
    std::thread::sleep(Duration::from_millis(300));
    assert_eq!(cursor(), "0", "the cursor shows while the frames play:\n{}", t.screen());
    t.keys(&["C-c"]);
    let s = t.wait_for("status=");
    assert!(s.contains("status=130"), "{s}");
    assert_eq!(cursor(), "1", "the cursor stayed hidden after Ctrl-C");
    // Played to its end, the same.
    let short = play.replace("--frames 400", "--frames 5");
    t.keys(&["clear", "Enter", &short, "Enter"]);
    let s = t.wait_for("status=0");
    assert!(s.contains("status=0"), "{s}");
    assert_eq!(cursor(), "1");
}

#[test]
fn a_terminal_that_never_answers_costs_a_short_wait_and_no_key() {
    if !pty::available() {
        return;
    }
    // A terminal that answers nothing: the probe waits out its patience.
    let l = pty::Link::open(120, 40, None, &[], "", "tui", b"");
    let asked = l.wait_for(b"\x1b[c", Duration::from_secs(30)).expect("the application asked the terminal");
    // Typed while the application waits for the answer that never comes.
    l.key(b"?");
    let shown = l.wait_for(b"Keys (", Duration::from_secs(20));
    let shown = shown.expect("the key typed during the probe was lost");
    let waited = shown.duration_since(asked);
    assert!(waited < Duration::from_secs(3), "the probe cost {waited:?}");
    l.key(b"?q");
}

/// What in `bytes` a terminal would act on that the application's own drawing does not send: any
/// BEL, NUL, C1 control, bidirectional override, and any escape that is not a control sequence of
/// digits and semicolons (ratatui's cursor moves, colours and modes). Hostile text that made it
/// through raw shows here: its OSC (`ESC ]`), its C1 CSI (U+009B), its BEL.
fn foreign_controls(bytes: &[u8]) -> Vec<String> {
    let text = String::from_utf8_lossy(bytes);
    let chars: Vec<char> = text.chars().collect();
    let mut bad = Vec::new();
    let mut k = 0;
    while k < chars.len() {
        let c = chars[k];
        if c == '\u{1b}' {
            let mut end = k + 2;
            let ok = chars.get(k + 1) == Some(&'[') && {
                while end < chars.len() && (chars[end].is_ascii_digit() || ";?".contains(chars[end])) {
                    end += 1;
                }
                chars.get(end).is_some_and(|f| f.is_ascii_alphabetic())
            };
            if !ok {
                bad.push(format!("ESC {:?} at {k}", chars[k + 1..(k + 8).min(chars.len())].iter().collect::<String>()));
            }
            k = end.max(k + 1);
            continue;
        }
        if animdb::text::is_active(c) {
            bad.push(format!("U+{:04X} at {k}", c as u32));
        }
        k += 1;
    }
    bad
}

/// The colours the control sequences of `bytes` set (SGR 30–38, 40–48, 90–107); 39 and 49, the
/// terminal's own colours, are none.
fn colours_set(bytes: &[u8]) -> Vec<String> {
    let text = String::from_utf8_lossy(bytes);
    let mut found = Vec::new();
    for part in text.split("\u{1b}[").skip(1) {
        let end = part.find(|c: char| c.is_ascii_alphabetic()).unwrap_or(part.len());
        if part[end..].starts_with('m') {
            for p in part[..end].split(';') {
                if let Ok(n) = p.parse::<u32>()
                    && matches!(n, 30..=38 | 40..=48 | 90..=97 | 100..=107)
                {
                    found.push(part[..end].to_string());
                    break;
                }
            }
        }
    }
    found
}

/// A library whose scene, model, motion, joints, WorldInfo, metadata and file name all hold strings
/// that would act on a terminal; returns the hostile file.
fn hostile_library(dir: &std::path::Path, db: &std::path::Path) -> std::path::PathBuf {
    let files = dir.join("sample");
    assert!(animdb(&["sample-db", "--write", files.to_str().unwrap()]).status.success());
    let text = std::fs::read_to_string(files.join("Nancy_walking.wrl")).unwrap();
    let text = text
        .replacen(
            "#VRML V2.0 utf8\n",
            "#VRML V2.0 utf8\nWorldInfo { title \"t\u{1b}]0;owned\u{7}\" info [ \"\u{1b}]52;c;ZXZpbA==\u{7}\" ] }\n",
            1,
        )
        .replace("name \"Nancy\"", "name \"Nancy\u{1b}[8;1;1t\u{7}\"")
        .replace("Nancy", "Nan\u{9b}2Jcy\u{202e}")
        .replace("walking", "walk\u{9b}8;1;1ting");
    let file = dir.join("evil\u{1b}]0;x\u{7}.wrl");
    std::fs::write(&file, text).unwrap();
    let o = animdb(&[
        "--db",
        db.to_str().unwrap(),
        "import",
        file.to_str().unwrap(),
        "--meta",
        "note=ring\u{7}bell\u{1b}[8;1;1t",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    file
}

/// Every view of the application, in a pseudo-terminal, on the hostile library and file: each
/// visited, its list walked, its help shown; then quit. Everything the terminal was sent.
fn every_view_raw(env: &str) -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("lib.db");
    let file = hostile_library(dir.path(), &db);
    let l = pty::Link::open(
        160,
        48,
        None,
        &[],
        &format!("ANIMDB_PREVIEW=braille {env}"),
        &format!("--db {} tui '{}'", db.display(), file.display()),
        // Without colour, the blank between the words is a cell the first frame skips.
        b"Graph:",
    );
    for view in b"123456789" {
        l.key(&[*view]);
        std::thread::sleep(Duration::from_millis(150));
        for _ in 0..4 {
            l.key(b"j");
            std::thread::sleep(Duration::from_millis(60));
        }
        l.key(b"?");
        std::thread::sleep(Duration::from_millis(150));
        l.key(b"?");
        std::thread::sleep(Duration::from_millis(100));
    }
    // Played a moment: the preview's title carries the scene's name.
    l.key(b"2 ");
    std::thread::sleep(Duration::from_millis(500));
    l.key(b" qy");
    let _ = l.wait_for(b"\x1b[?1049l", Duration::from_secs(10));
    let seen = l.len();
    assert!(seen > 10_000, "the application drew little: {seen} bytes");
    l.bytes()
}

#[test]
fn hostile_strings_through_every_view_reach_the_terminal_inert() {
    if !pty::available() {
        return;
    }
    let raw = every_view_raw("");
    let bad = foreign_controls(&raw);
    assert!(bad.is_empty(), "{} foreign controls, the first: {:?}", bad.len(), &bad[..bad.len().min(5)]);
    // The strings are there, shown as visible escapes.
    let text = String::from_utf8_lossy(&raw);
    assert!(text.contains("\\u{9b}"), "the C1 control is shown as an escape");
    // The check sees what it is for: the hostile bytes themselves fail it.
    assert!(!foreign_controls("a\u{1b}]0;x\u{7}b\u{9b}2J".as_bytes()).is_empty());
    assert!(foreign_controls(b"\x1b[1;2H\x1b[38;5;30;49m\x1b[?25l").is_empty());
}

#[test]
fn no_color_gives_the_whole_application_without_colour() {
    if !pty::available() {
        return;
    }
    let with = every_view_raw("COLORTERM=truecolor");
    assert!(!colours_set(&with).is_empty(), "the check sees colours where there are some");
    let without = every_view_raw("NO_COLOR=1");
    let set = colours_set(&without);
    assert!(set.is_empty(), "{} colours set under NO_COLOR, the first: {:?}", set.len(), &set[..set.len().min(5)]);
}

#[test]
fn a_terminal_that_goes_away_ends_the_application_even_where_sighup_is_ignored() {
    let Some(_) = oracle("tmux") else { return };
    for ignored in [false, true] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        let db = d.join("lib.db");
        let t = Tmux { socket: d.join("tmux.sock") };
        // `trap '' HUP` before exec: the program starts with SIGHUP ignored, as under nohup.
        let cmd = format!(
            "{}XDG_DATA_HOME={} exec {} --db {}",
            if ignored { "trap '' HUP; " } else { "" },
            d.join("data").display(),
            env!("CARGO_BIN_EXE_animdb"),
            db.display()
        );
        assert!(t.run(&["new-session", "-d", "-x", "120", "-y", "40", "sh", "-c", &cmd]).status.success());
        t.wait_for("1 Query");
        let pid = pane_pid(&t);
        assert!(t.run(&["kill-server"]).status.success());
        // Gone within a few seconds, not spinning on the end of file of a terminal that is no more.
        let start = Instant::now();
        while std::path::Path::new(&format!("/proc/{pid}")).exists()
            && !std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default().contains(") Z ")
        {
            assert!(start.elapsed() < Duration::from_secs(10), "ignored {ignored}: animdb outlived its terminal");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}
