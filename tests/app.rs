//! The terminal application as a user meets it: the real binary in a real terminal (tmux), keys sent
//! to it, its screen read back; and `animdb` without a terminal explaining itself.

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

use common::*;

struct Tmux {
    socket: std::path::PathBuf,
}

impl Tmux {
    fn run(&self, args: &[&str]) -> std::process::Output {
        Command::new("tmux").arg("-S").arg(&self.socket).args(args).output().unwrap()
    }

    fn screen(&self) -> String {
        String::from_utf8_lossy(&self.run(&["capture-pane", "-p"]).stdout).into_owned()
    }

    /// The screen once it shows `what` (or what it shows after 10 s).
    fn wait_for(&self, what: &str) -> String {
        let start = Instant::now();
        loop {
            let s = self.screen();
            if s.contains(what) || start.elapsed() > Duration::from_secs(10) {
                return s;
            }
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    fn keys(&self, keys: &[&str]) {
        for k in keys {
            assert!(self.run(&["send-keys", k]).status.success());
            std::thread::sleep(Duration::from_millis(60));
        }
    }

    fn alive(&self) -> bool {
        self.run(&["has-session"]).status.success()
    }
}

impl Drop for Tmux {
    fn drop(&mut self) {
        let _ = self.run(&["kill-server"]);
    }
}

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
