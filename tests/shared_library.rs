//! The command line and the application on a library kept on a PostgreSQL server (`--db
//! postgres://…`): the same commands, the same answers as on a file. A real server (`ANIMDB_TEST_PG`).

mod common;

use std::process::Command;

use common::{animdb, stderr, stdout};

/// A new database on the test server, dropped after the test.
struct Server {
    admin: String,
    name: String,
    url: String,
}

impl Server {
    fn new() -> Option<Server> {
        let admin = common::pg::server()?;
        let name = common::pg::fresh_database(&admin);
        let url = common::pg::url_of(&admin, &name);
        Some(Server { admin, name, url })
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Ok(mut c) = postgres::Client::connect(&self.admin, postgres::NoTls) {
            let _ = c.batch_execute(&format!("DROP DATABASE IF EXISTS {} WITH (FORCE)", self.name));
        }
    }
}

#[test]
fn every_command_answers_on_a_server_as_on_a_file() {
    let Some(server) = Server::new() else { return };
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("lib.db");
    let (url, file) = (server.url.as_str(), file.to_str().unwrap());
    // A library animdb has never used is made and seeded, as a new file is.
    for args in [
        vec!["ls"],
        vec!["ls", "--kind", "motion"],
        vec!["query", "MODEL WHERE category = 'animal' OR size < 0.5"],
        vec!["show", "dog"],
        vec!["weights"],
    ] {
        let on = |db: &str| {
            let mut a = args.clone();
            a.extend(["--db", db]);
            let o = animdb(&a);
            assert!(o.status.success(), "{a:?}: {}", stderr(&o));
            // Times differ between the two libraries; what they hold does not.
            stdout(&o).lines().filter(|l| !l.contains(" ago")).collect::<Vec<_>>().join("\n")
        };
        assert_eq!(on(url), on(file), "{args:?}");
    }
    // Written through one client, seen by the next.
    let Some(nancy) = common::nancy() else { return };
    let o = animdb(&["import", nancy.to_str().unwrap(), "--name", "walker", "--db", url]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&animdb(&["ls", "--kind", "scene", "--db", url])).contains("walker"));
    let o = animdb(&["rm", "walker", "--kind", "scene", "--db", url]);
    assert!(o.status.success() && stderr(&o).contains("removed scene walker (1 version)"), "{}", stderr(&o));
    // The password never shows.
    let o = animdb(&["doctor", "--db", url]);
    assert!(stdout(&o).contains("objects") && !stdout(&o).contains(":animdb@"), "{}", stdout(&o));
}

#[test]
fn the_application_opens_on_a_server() {
    let Some(server) = Server::new() else { return };
    if !common::pty::available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // Prepared by the command line first: the application then finds the library made.
    assert!(animdb(&["ls", "--db", &server.url]).status.success());
    let cmd = format!(
        "stty rows 30 cols 110; exec env XDG_DATA_HOME={} {} tui Croquet --db '{}'",
        dir.path().display(),
        env!("CARGO_BIN_EXE_animdb"),
        server.url
    );
    let o = Command::new("sh").arg("-c").arg(format!("printf q | script -qec \"{cmd}\" /dev/null")).output().unwrap();
    let shown = String::from_utf8_lossy(&o.stdout);
    assert!(shown.contains("Scene Graph") && shown.contains("ball1"), "{shown}");
    // The session log and the `:` history live in the user's data directory, not beside a URL.
    assert!(!std::path::Path::new("postgres:").exists());
}

/// A file of `n` top-level models: an import long enough to be killed in the middle of.
fn many_models(dir: &std::path::Path, n: usize) -> std::path::PathBuf {
    let mut text = String::from("#VRML V2.0 utf8\n");
    for k in 0..n {
        text += &format!("DEF M{k} Transform {{ translation {k} 0 0 children Shape {{ geometry Box {{ }} }} }}\n");
    }
    let p = dir.join("many.wrl");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_client_killed_in_the_middle_of_a_write_leaves_nothing_of_it() {
    let Some(server) = Server::new() else { return };
    let dir = tempfile::tempdir().unwrap();
    assert!(animdb(&["ls", "--db", &server.url]).status.success());
    let before = stdout(&animdb(&["ls", "--db", &server.url])).lines().count();
    let file = many_models(dir.path(), 4000);
    let mut child = Command::new(env!("CARGO_BIN_EXE_animdb"))
        .args(["import", file.to_str().unwrap(), "-q", "--db", &server.url])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Killed once its transaction is open on the server (or when it has ended, if it was quicker).
    let mut watch = postgres::Client::connect(&server.url, postgres::NoTls).unwrap();
    let writing = |c: &mut postgres::Client| -> i64 {
        c.query_one(
            "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() AND pid <> pg_backend_pid() AND xact_start IS NOT NULL",
            &[],
        )
        .unwrap()
        .get(0)
    };
    let start = std::time::Instant::now();
    let mut caught = false;
    while start.elapsed() < std::time::Duration::from_secs(30) {
        if writing(&mut watch) > 0 {
            caught = true;
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    // The server ends the dead client's transaction: nothing of it stays.
    let start = std::time::Instant::now();
    while writing(&mut watch) > 0 && start.elapsed() < std::time::Duration::from_secs(20) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let after = stdout(&animdb(&["ls", "--db", &server.url])).lines().count();
    let stored = after - before;
    // All of the file (its scene and as many models as a scene stores apart), or nothing.
    assert!(stored == 0 || stored > 4000, "{stored} objects of a write that was killed");
    eprintln!("killed {} its transaction: {stored} objects stored", if caught { "in" } else { "after" });
    if caught {
        assert_eq!(stored, 0, "killed in its transaction, the import left {stored} objects");
    }
    let o = animdb(&["check", file.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
}
