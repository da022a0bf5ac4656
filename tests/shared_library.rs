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
