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
            "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() AND pid <> pg_backend_pid() AND xact_start IS NOT NULL AND backend_type = 'client backend'",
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

/// A line without its "3 s ago": the time it says stays.
fn without_age(line: &str) -> String {
    match line.find(" ago") {
        Some(end) => {
            let start = line[..end].rfind("  ").unwrap_or(0);
            format!("{}{}", &line[..start], &line[end + 4..])
        }
        None => line.to_string(),
    }
}

/// Rows of each table of an SQLite library, counted by SQL.
fn rows_of(file: &std::path::Path) -> Vec<i64> {
    let c = rusqlite::Connection::open(file).unwrap();
    ["object", "node", "channel", "contains", "meta", "meta_key", "weight"]
        .iter()
        .map(|t| c.query_row(&format!("SELECT COUNT(*) FROM {t}"), [], |r| r.get(0)).unwrap())
        .collect()
}

#[test]
fn db_copy_moves_a_library_to_a_server_and_back() {
    let Some(server) = Server::new() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.db"), dir.path().join("b.db"));
    let (a_s, b_s, url) = (a.to_str().unwrap(), b.to_str().unwrap(), server.url.as_str());
    for args in [vec!["weights", "category=2.5"], vec!["rm", "Tennis", "--kind", "scene"]] {
        let mut args = args.clone();
        args.extend(["--db", a_s]);
        assert!(animdb(&args).status.success(), "{args:?}");
    }
    let want = rows_of(&a);

    let o = animdb(&["db", "copy", a_s, url]);
    assert!(o.status.success(), "{}", stderr(&o));
    let said = stderr(&o);
    let expected = format!(
        "copied {} objects ({} versions) from {a_s} to {}: {} nodes, {} channels, {} containments, {} metadata rows, {} metadata keys and {} weights, each read back",
        want[0],
        want[0],
        animdb::db::postgres::shown(url),
        want[1],
        want[2],
        want[3],
        want[4],
        want[5],
        want[6]
    );
    assert!(said.contains(&expected), "{said}\nwanted: {expected}");
    assert!(!said.contains(":animdb@"), "the password shows: {said}");

    let o = animdb(&["db", "copy", url, b_s, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j: serde_json::Value = serde_json::from_str(&stdout(&o)).unwrap();
    let counts: Vec<i64> = ["versions", "nodes", "channels", "contains", "meta", "keys", "weights"]
        .iter()
        .map(|k| j[k].as_i64().unwrap())
        .collect();
    assert_eq!(counts, want, "{j}");
    assert_eq!(rows_of(&b), want);
    for args in [vec!["ls"], vec!["weights"], vec!["show", "dog"], vec!["query", "MODEL WHERE category ~ 'animl'"]] {
        let on = |db: &str| {
            let mut a = args.clone();
            a.extend(["--db", db]);
            // How long ago a version was stored moves on between two runs; when it was does not.
            stdout(&animdb(&a)).lines().map(without_age).collect::<Vec<_>>().join("\n")
        };
        assert_eq!(on(url), on(a_s), "{args:?}");
        assert_eq!(on(b_s), on(a_s), "{args:?}");
    }

    // Into a library that holds objects: refused, and it is left as it was.
    let listed = stdout(&animdb(&["ls", "--db", url]));
    let o = animdb(&["db", "copy", a_s, url]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains(&format!("holds {} object versions already", want[0])), "{}", stderr(&o));
    assert!(stderr(&o).contains("help: --replace"), "{}", stderr(&o));
    assert_eq!(stdout(&animdb(&["ls", "--db", url])), listed);
    // With --replace: the sample library (seeded in a new file) takes its place.
    let seeded = dir.path().join("seeded.db");
    assert!(animdb(&["ls", "--db", seeded.to_str().unwrap()]).status.success());
    let o = animdb(&["db", "copy", seeded.to_str().unwrap(), url, "--replace"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&animdb(&["ls", "--db", url])), stdout(&animdb(&["ls", "--db", seeded.to_str().unwrap()])));
    assert_ne!(stdout(&animdb(&["ls", "--db", url])), listed, "Tennis is back");

    // From a database animdb never used: said, and nothing is made on either side.
    let unused = common::pg::fresh_database(&server.admin);
    let unused_url = common::pg::url_of(&server.admin, &unused);
    let c = dir.path().join("c.db");
    let o = animdb(&["db", "copy", &unused_url, c.to_str().unwrap()]);
    assert!(!o.status.success() && stderr(&o).contains("holds no animdb library"), "{}", stderr(&o));
    assert!(!c.exists(), "a library was made for a copy that failed");
    let mut client = postgres::Client::connect(&unused_url, postgres::NoTls).unwrap();
    let made: bool = client.query_one("SELECT to_regclass('animdb_schema') IS NOT NULL", &[]).unwrap().get(0);
    assert!(!made, "animdb's tables were made in a database it only read");
    drop(client);
    let mut admin = postgres::Client::connect(&server.admin, postgres::NoTls).unwrap();
    admin.batch_execute(&format!("DROP DATABASE {unused} WITH (FORCE)")).unwrap();
}

/// The application goes on when the server ends its connections (a restart): the next query is
/// answered on a new one, and no error is shown.
#[test]
fn the_application_goes_on_when_the_server_ends_its_connections() {
    let Some(server) = Server::new() else { return };
    if !common::pty::available() {
        return;
    }
    assert!(animdb(&["ls", "--db", &server.url]).status.success());
    let app = common::pty::Link::open(110, 30, None, &[], "", &format!("--db {} tui", server.url), b"1 Query");
    // Both of its connections (the application's and its watcher's) once open.
    let mut admin = postgres::Client::connect(&server.admin, postgres::NoTls).unwrap();
    let pids = |admin: &mut postgres::Client| -> Vec<i32> {
        let rows = admin
            .query(
                "SELECT pid FROM pg_stat_activity WHERE datname = $1 AND backend_type = 'client backend'",
                &[&server.name],
            )
            .unwrap();
        rows.iter().map(|r| r.get(0)).collect()
    };
    let began = std::time::Instant::now();
    while pids(&mut admin).len() < 2 && began.elapsed() < std::time::Duration::from_secs(10) {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let ended = pids(&mut admin);
    assert_eq!(ended.len(), 2, "the application and its watcher are connected");
    for pid in &ended {
        admin.execute("SELECT pg_terminate_backend($1)", &[pid]).unwrap();
    }
    while pids(&mut admin).iter().any(|p| ended.contains(p)) {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let from = app.len();
    app.key(b"\r");
    std::thread::sleep(std::time::Duration::from_millis(200));
    app.key(b"animal\r");
    let answered = app.wait_from(from, "accept → 1.000 model dog".as_bytes(), std::time::Duration::from_secs(20));
    let shown = String::from_utf8_lossy(&app.bytes()[from..]).into_owned();
    assert!(answered.is_some(), "no answer after the server ended the connections: {shown}");
    assert!(!shown.contains("connection"), "{shown}");
    app.key(b"q");
}
