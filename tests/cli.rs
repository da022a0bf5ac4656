//! The command line's conventions (issue 16): help, completions, the man page, where a database is
//! opened and where none is made. Each runs the real binary.

mod common;

use std::path::Path;
use std::process::Command;

use common::{animdb, stderr, stdout};

const BIN: &str = env!("CARGO_BIN_EXE_animdb");

/// A database seeded with the sample library, in its own folder.
fn sample_db(dir: &tempfile::TempDir) -> std::path::PathBuf {
    let db = dir.path().join("lib.db");
    let o = animdb(&["ls", "--db", db.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    db
}

fn subcommands() -> Vec<String> {
    let help = stdout(&animdb(&["--help"]));
    let section = help.split("Commands:").nth(1).expect("a Commands section").split("Options:").next().unwrap();
    section
        .lines()
        .filter_map(|l| {
            l.strip_prefix("  ").filter(|r| !r.starts_with(' '))?.split_whitespace().next().map(str::to_string)
        })
        .filter(|c| c != "help")
        .collect()
}

#[test]
fn short_help_is_short_and_long_help_has_examples() {
    let commands = subcommands();
    assert!(commands.len() >= 19, "{commands:?}");
    for c in &commands {
        let short = stdout(&animdb(&[c, "-h"]));
        let long = stdout(&animdb(&[c, "--help"]));
        assert!(short.starts_with(char::is_uppercase), "{c} -h: {short}");
        assert_ne!(long, short, "{c}: --help says no more than -h");
        assert!(long.contains("Example") || long.contains("Install:"), "{c} --help has no examples:\n{long}");
        assert!(!short.contains("Example"), "{c} -h shows the examples");
    }
}

#[test]
fn help_wraps_to_the_terminal_width() {
    for width in ["60", "120"] {
        let o = Command::new(BIN).args(["render", "--help"]).env("COLUMNS", width).output().unwrap();
        let text = stdout(&o);
        let w: usize = width.parse().unwrap();
        let longest = text.lines().map(|l| l.chars().count()).max().unwrap();
        assert!(longest <= w, "a line of {longest} characters at COLUMNS={width}");
    }
}

#[test]
fn kind_values_are_listed_and_checked() {
    let help = stdout(&animdb(&["ls", "--help"]));
    for k in ["scene", "model", "motion"] {
        assert!(help.contains(k), "{help}");
    }
    let o = animdb(&["ls", "--kind", "modle"]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("invalid value 'modle'") && e.contains("model"), "{e}");
}

#[test]
fn negative_time_is_a_value() {
    let Some(nancy) = common::nancy() else { return };
    let o = animdb(&["pose", nancy.to_str().unwrap(), "--time", "-1"]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn db_flags_only_where_a_database_is_opened() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("x.db");
    let o = animdb(&["--db", db.to_str().unwrap(), "fmt", "nothing.wrl"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("does not open a database"), "{}", stderr(&o));
    let o = animdb(&["check", "x.wrl", "--db", db.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2), "check takes no --db: {}", stderr(&o));
    assert!(!db.exists());
    // Given before the command or after it, --db reaches a command that opens one.
    let o = animdb(&["--db", db.to_str().unwrap(), "ls", "--kind", "scene"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(db.exists());
}

#[test]
fn a_command_that_fails_before_the_database_makes_none() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("x.db");
    for args in [&["render", "nosuch.wrl", "--braille"][..], &["render", "some/dir/walk.bvh", "-o", "x.png"]] {
        let mut a = args.to_vec();
        a.extend(["--db", db.to_str().unwrap()]);
        let o = animdb(&a);
        assert_eq!(o.status.code(), Some(1), "{a:?}");
        assert!(stderr(&o).contains("cannot read"), "{}", stderr(&o));
        assert!(!db.exists(), "{a:?} made a database");
    }
    let o = animdb(&["run", "nosuch.ops", "--db", db.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(!db.exists(), "run of a missing script made a database");
}

#[test]
fn empty_on_an_existing_database_says_it_does_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let o = animdb(&["ls", "--empty", "--db", db.to_str().unwrap()]);
    assert!(o.status.success());
    assert!(stderr(&o).contains("--empty has no effect"), "{}", stderr(&o));
    assert!(stdout(&o).contains("Croquet"), "the database is kept whole");
}

/// What bash would offer after the words typed, through the script `completions bash` prints.
fn bash_complete(script: &Path, db: &Path, words: &[&str]) -> Vec<String> {
    let line = words.join(" ");
    let cword = words.len() - 1;
    let array: Vec<String> = words.iter().map(|w| format!("'{w}'")).collect();
    let program = format!(
        "source '{}'; COMP_WORDS=({}); COMP_CWORD={cword}; COMP_LINE='{line}'; COMP_POINT={}; COMP_TYPE=9; \
         _clap_complete_animdb animdb '{}' '{}'; printf '%s\\n' \"${{COMPREPLY[@]}}\"",
        script.display(),
        array.join(" "),
        line.len(),
        words[cword],
        words[cword.saturating_sub(1)]
    );
    let o = Command::new("bash").args(["--norc", "-c", &program]).env("ANIMDB_DB", db).output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    stdout(&o).lines().map(str::to_string).filter(|l| !l.is_empty()).collect()
}

#[test]
fn bash_completes_commands_flags_kinds_and_stored_names() {
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let script = dir.path().join("animdb.bash");
    let o = animdb(&["completions", "bash"]);
    assert!(o.status.success());
    std::fs::write(&script, &o.stdout).unwrap();

    let got = bash_complete(&script, &db, &["animdb", "re"]);
    assert!(got.contains(&"render".into()) && got.contains(&"retarget".into()), "{got:?}");
    let got = bash_complete(&script, &db, &["animdb", "ls", "--kind", "mo"]);
    assert_eq!(got, ["model", "motion"]);
    let got = bash_complete(&script, &db, &["animdb", "show", "Cr"]);
    assert_eq!(got, ["Croquet"]);
    let got = bash_complete(&script, &db, &["animdb", "export", "wa"]);
    assert!(got.contains(&"wagging".into()) && got.contains(&"walking".into()), "{got:?}");
    let got = bash_complete(&script, &db, &["animdb", "render", "--ja"]);
    assert!(got.is_empty(), "{got:?}");
    // No database there: nothing offered, and none made.
    let none = dir.path().join("none.db");
    assert!(bash_complete(&script, &none, &["animdb", "show", "Cr"]).is_empty());
    assert!(!none.exists());
}

#[test]
fn fish_completes_stored_names() {
    let Some(fish) = common::oracle("fish") else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let script = dir.path().join("animdb.fish");
    std::fs::write(&script, animdb(&["completions", "fish"]).stdout).unwrap();
    let o = Command::new(fish)
        .args(["--no-config", "-c", &format!("source '{}'; complete -C 'animdb show Cro'", script.display())])
        .env("ANIMDB_DB", &db)
        .output()
        .unwrap();
    let got = stdout(&o);
    assert!(got.lines().any(|l| l.starts_with("Croquet")), "{got}{}", stderr(&o));
}

#[test]
fn zsh_script_reads_and_asks_animdb_for_names() {
    let Some(zsh) = common::oracle("zsh") else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let script = dir.path().join("_animdb");
    std::fs::write(&script, animdb(&["completions", "zsh"]).stdout).unwrap();
    let o = Command::new(&zsh).arg("-n").arg(&script).output().unwrap();
    assert!(o.status.success(), "zsh cannot read the script: {}", stderr(&o));
    // The call the script makes on Tab, with the words zsh passes.
    let o = Command::new(BIN)
        .args(["--", "animdb", "show", "Cr"])
        .env("ANIMDB_COMPLETE", "zsh")
        .env("_CLAP_COMPLETE_INDEX", "2")
        .env("_CLAP_IFS", "\n")
        .env("ANIMDB_DB", &db)
        .output()
        .unwrap();
    assert_eq!(stdout(&o).lines().map(|l| l.split(':').next().unwrap()).collect::<Vec<_>>(), ["Croquet"]);
}

#[test]
fn man_pages_for_animdb_and_each_command() {
    let page = stdout(&animdb(&["man"]));
    assert!(page.contains(".TH animdb 1"), "{}", &page[..page.len().min(200)]);
    for c in subcommands() {
        assert!(page.contains(&c.replace('-', "\\-")), "the page lists {c}");
    }
    let o = animdb(&["man", "import"]);
    assert!(o.status.success());
    let import = stdout(&o);
    assert!(import.contains(".TH animdb-import 1") && import.contains("\\-\\-meta"), "{import}");
    let o = animdb(&["man", "improt"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("did you mean import?"), "{}", stderr(&o));

    let dir = tempfile::tempdir().unwrap();
    let o = animdb(&["man", "--dir", dir.path().to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let written = std::fs::read_dir(dir.path()).unwrap().count();
    assert!(stderr(&o).contains(&format!("wrote {written} manual pages")), "{}", stderr(&o));
    for c in subcommands() {
        assert!(dir.path().join(format!("animdb-{c}.1")).exists(), "a page for {c}");
    }
    // And for the commands under a command, which `man` also prints as they are typed.
    assert!(dir.path().join("animdb-db-copy.1").exists());
    assert!(stdout(&animdb(&["man", "db", "copy"])).contains(".TH animdb-db-copy 1"));
    // The page reads as a manual page: groff formats it without a warning.
    if let Some(groff) = common::oracle("groff") {
        let o = Command::new(groff)
            .args(["-man", "-Tutf8", "-ww"])
            .arg(dir.path().join("animdb-render.1"))
            .output()
            .unwrap();
        assert!(o.status.success() && o.stderr.is_empty(), "{}", stderr(&o));
        assert!(stdout(&o).contains("wireframe"));
    }
}

#[test]
fn query_results_on_stdout_the_query_on_stderr_and_no_match_exits_1() {
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let db = db.to_str().unwrap();
    let o = animdb(&["query", "model where category = 'animal'", "--db", db]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 1, "only results on stdout: {}", stdout(&o));
    assert!(stdout(&o).contains("dog"));
    assert!(stderr(&o).contains("QUERY MODEL WHERE category = 'animal'") && stderr(&o).contains("1 match"));
    let o = animdb(&["query", "QUERY MODEL WHERE category = 'nothing'", "--db", db]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stdout(&o), "");
    assert!(stderr(&o).contains("no matches"));
    // A mistake is an error (2 would be a usage error of the command line itself).
    let o = animdb(&["query", "MODLE WHERE size < 1", "--db", db]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("QUERY, MODEL, MOTION or SCENE"), "{}", stderr(&o));
}

#[test]
fn ls_sorts_names_without_case_and_keeps_its_columns() {
    let Some(nancy) = common::nancy() else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let db = db.to_str().unwrap();
    let long = "a_scene_with_a_name_much_longer_than_the_column_was";
    let o = animdb(&["import", nancy.to_str().unwrap(), "--name", long, "--db", db]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains(&format!("stored scene {long} v1, 2 models, 4 motions")), "{}", stderr(&o));
    let text = stdout(&animdb(&["ls", "--kind", "motion", "--db", db]));
    let names: Vec<&str> = text.lines().map(|l| l.split_whitespace().nth(1).unwrap()).collect();
    let mut sorted = names.clone();
    sorted.sort_by_key(|n| n.to_lowercase());
    assert_eq!(names, sorted);
    let text = stdout(&animdb(&["ls", "--db", db]));
    let at: Vec<usize> = text.lines().map(|l| l.find(" v1 ").or(l.find(" v2 ")).unwrap()).collect();
    assert!(at.windows(2).all(|w| w[0] == w[1]), "the version column moves:\n{text}");
    assert!(text.contains("duration=1.2 s"), "{text}");
}

#[test]
fn run_says_what_it_kept_and_writes_the_scene_named_last() {
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let db = db.to_str().unwrap();
    let script = dir.path().join("s.ops");
    std::fs::write(
        &script,
        "INSERT Andy TO Scene PARENT room SAVE AS Andy_in_room\n\
         GET walking FROM Nancy SAVE AS walking1\n\
         USE walking1 TO Andy_in_room.Andy\n\
         JOIN Nancy.walking WITH translation (0, 0, 20)\n",
    )
    .unwrap();
    let s = script.to_str().unwrap();
    let o = animdb(&["run", s, "--db", db]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("nothing was stored or written") && stderr(&o).contains("-o FILE"), "{}", stderr(&o));
    let out = dir.path().join("o.wrl");
    let o = animdb(&["run", s, "-o", out.to_str().unwrap(), "--db", db]);
    assert!(stderr(&o).contains(&format!("wrote scene Andy_in_room to {}", out.display())), "{}", stderr(&o));
    assert!(!stderr(&o).contains("nothing was stored"));
    let o = animdb(&["run", s, "-q", "-o", out.to_str().unwrap(), "--db", db]);
    assert_eq!(stdout(&o), "", "-q prints no statement");
    assert_eq!(stderr(&o).trim(), format!("wrote scene Andy_in_room to {}", out.display()));
    let o = animdb(&["run", s, "-o", out.to_str().unwrap(), "--scene", "Nancy", "--db", db]);
    assert!(stderr(&o).contains("wrote scene Nancy to"), "{}", stderr(&o));
    let o = animdb(&["run", s, "-o", out.to_str().unwrap(), "--scene", "Nobody", "--db", db]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("its scenes: Andy_in_room"), "{}", stderr(&o));
    // SAVE … TO DATABASE is said as stored.
    std::fs::write(&script, "INSERT Andy TO Scene PARENT room SAVE AS kept_scene\nSAVE kept_scene TO DATABASE\n")
        .unwrap();
    let o = animdb(&["run", s, "--db", db]);
    assert!(stderr(&o).contains("stored scene kept_scene in the database"), "{}", stderr(&o));
}

#[test]
fn show_prints_its_history() {
    let Some(nancy) = common::nancy() else { return };
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let db = db.to_str().unwrap();
    let f = nancy.to_str().unwrap();
    animdb(&["import", f, "--name", "twice", "--db", db]);
    animdb(&["import", f, "--name", "twice", "--meta", "mood=calm", "--db", db]);
    let text = stdout(&animdb(&["show", "twice", "--kind", "scene", "--db", db]));
    assert!(text.contains("(version 2 of 2)"), "{text}");
    let history: Vec<&str> = text.lines().skip_while(|l| *l != "history:").skip(1).collect();
    assert_eq!(history.len(), 2, "{text}");
    assert!(history[0].trim_start().starts_with("v1") && history[1].contains("(newest)"), "{text}");
    assert!(text.contains("mood           calm") && text.contains("(own)"), "{text}");
}

#[test]
fn info_pose_retarget_and_map_take_stored_names() {
    let dir = tempfile::tempdir().unwrap();
    let db = sample_db(&dir);
    let db = db.to_str().unwrap();
    let o = animdb(&["info", "Nancy_walking", "--db", db]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("walking: 1.2 s"), "{}", stdout(&o));
    let o = animdb(&["pose", "Nancy_walking", "--time", "0.3", "--db", db]);
    assert!(o.status.success() && stdout(&o).contains("HumanoidRoot"), "{}", stderr(&o));
    let o = animdb(&["map", "Nancy", "Andy", "--db", db]);
    assert!(o.status.success() && stdout(&o).contains("sacroiliac -> sacroiliac  (name)"), "{}", stdout(&o));
    let out = dir.path().join("r.wrl");
    let o = animdb(&[
        "retarget",
        "Nancy_walking",
        "--motion",
        "walking",
        "--target",
        "0.3,1,0.2",
        "-o",
        out.to_str().unwrap(),
        "--db",
        db,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("mm from the target"));
    let o = animdb(&["info", "Nancy_walkin", "--db", db]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("did you mean Nancy_walking?"), "{}", stderr(&o));
}

/// `cmd` run by sh inside a pseudo-terminal (util-linux `script`): what the terminal shows.
fn on_a_terminal(cmd: &str) -> Option<String> {
    if !common::pty::available() {
        return None;
    }
    let o = Command::new("script").args(["-qec", cmd, "/dev/null"]).output().unwrap();
    Some(String::from_utf8_lossy(&o.stdout).into_owned())
}

#[test]
fn progress_on_a_terminal_and_nothing_extra_into_a_pipe() {
    let files = common::corpus_files("bvh", "bvh");
    if files.len() < 2 {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("p.db");
    let list: Vec<&str> = files.iter().map(|f| f.to_str().unwrap()).collect();
    let cmd = format!("{BIN} import {} --empty --db {}", list.join(" "), db.display());
    let Some(shown) = on_a_terminal(&cmd) else { return };
    let n = files.len();
    assert!(shown.contains(&format!("/{n} files")), "no progress bar on a terminal:\n{shown}");
    assert!(shown.contains(&format!("[{n}/{n}]")), "{shown}");

    // Piped: the lines alone, no bar, no escape sequence.
    let o =
        Command::new(BIN).args(["import"]).args(&list).args(["--db"]).arg(dir.path().join("q.db")).output().unwrap();
    let e = stderr(&o);
    assert!(!e.contains('\u{1b}') && !e.contains(" files "), "{e:?}");
    assert_eq!(e.lines().filter(|l| l.starts_with('[')).count(), n, "{e}");
    // -q: errors only.
    let o = animdb(&["import", list[0], "-q", "--db", dir.path().join("r.db").to_str().unwrap()]);
    assert!(o.status.success());
    assert_eq!(stderr(&o), "");

    // render --frames into a file: a bar over the frames on a terminal.
    let Some(nancy) = common::nancy() else { return };
    let png = dir.path().join("w.png");
    let cmd = format!("{BIN} render {} --frames 30 --size 320x240 -o {}", nancy.display(), png.display());
    let shown = on_a_terminal(&cmd).unwrap();
    assert!(shown.contains("/30 frames"), "{shown}");
    assert!(shown.contains("wrote"), "{shown}");
}

#[test]
fn an_import_of_files_that_are_not_there_makes_no_database() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("x.db");
    let o = animdb(&["import", "nosuch.wrl", "other.bvh", "--db", db.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    let e = stderr(&o);
    assert!(e.contains("nosuch.wrl: cannot read") && e.contains("other.bvh: cannot read"), "{e}");
    assert!(e.contains("2 of 2 files not imported"), "{e}");
    assert!(!db.exists(), "a database was made for nothing");
}

/// A `--db` on the command line beats `ANIMDB_DB`, written before the command or after it (issue 28):
/// the environment's library is never opened, nor made.
#[test]
fn a_db_on_the_command_line_beats_the_environment_wherever_it_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let env_db = dir.path().join("env.db");
    let line_db = dir.path().join("line.db");
    let out = dir.path().join("andy.wrl");
    let (line, o) = (line_db.to_str().unwrap(), out.to_str().unwrap());
    let commands: [&[&str]; 8] = [
        &["ls"],
        &["query", "MODEL LIMIT 1"],
        &["show", "Andy"],
        &["weights"],
        &["doctor"],
        &["lint", "walking"],
        &["export", "Andy", "-o", o],
        &["sample-db", "--seed"],
    ];
    for args in commands {
        for before in [true, false] {
            let mut all: Vec<&str> = Vec::new();
            if before {
                all.extend(["--db", line]);
            }
            all.extend(args);
            if !before {
                all.extend(["--db", line]);
            }
            let run = Command::new(env!("CARGO_BIN_EXE_animdb")).args(&all).env("ANIMDB_DB", &env_db).output().unwrap();
            assert!(run.status.success(), "animdb {}: {}", all.join(" "), String::from_utf8_lossy(&run.stderr));
            assert!(!env_db.exists(), "animdb {} opened ANIMDB_DB's library", all.join(" "));
            assert!(line_db.exists(), "animdb {} did not open --db's library", all.join(" "));
        }
    }
    // doctor says which it uses.
    let run = Command::new(env!("CARGO_BIN_EXE_animdb"))
        .args(["--db", line, "doctor"])
        .env("ANIMDB_DB", &env_db)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&run.stdout).contains(line), "{}", String::from_utf8_lossy(&run.stdout));
}

/// `weights` lists every weight the library has, a user's own attributes' too (issue 28).
#[test]
fn weights_list_the_attributes_a_user_weighed() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("w.db");
    let db = db.to_str().unwrap();
    let file = dir.path().join("b.wrl");
    std::fs::write(&file, "#VRML V2.0 utf8\nDEF b Transform { children Shape { geometry Box {} } }\n").unwrap();
    let o = animdb(&["--db", db, "import", file.to_str().unwrap(), "--meta", "mood=playful"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = animdb(&["--db", db, "weights", "mood=3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).lines().any(|l| l.starts_with("mood ") && l.contains(" 3 ")), "{}", stdout(&o));
    let o = animdb(&["--db", db, "weights", "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let mood = v.as_array().unwrap().iter().find(|w| w["attribute"] == "mood").expect("mood is listed");
    assert_eq!(mood["weight"], 3.0);
}

/// Past `ulimit -f` a write says so in one line and exits 1, leaving no temporary file behind, where the
/// kernel's SIGXFSZ used to kill the process mute (issue 28).
#[test]
fn a_file_size_limit_is_said_and_leaves_nothing_behind() {
    let dir = tempfile::tempdir().unwrap();
    let scene = Path::new(env!("CARGO_MANIFEST_DIR")).join("sample_db/Barmaid_wiping_table.wrl");
    let out = dir.path().join("r.png");
    let program = format!(
        "ulimit -f 4; exec '{}' render '{}' -o '{}'",
        env!("CARGO_BIN_EXE_animdb"),
        scene.display(),
        out.display()
    );
    let o = Command::new("bash").args(["--norc", "-c", &program]).output().unwrap();
    let said = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{said}");
    assert_eq!(said.trim().lines().count(), 1, "{said}");
    assert!(said.contains("cannot write") && said.contains("the file size limit (ulimit -f) is reached"), "{said}");
    let left: Vec<String> =
        std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Two imports of one new file at once: one stores it, the other finds it stored and says unchanged,
/// so that scripts counting versions count right (issue 28).
#[test]
fn of_two_imports_of_one_file_at_once_one_stores_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("l.db");
    let db = db.to_str().unwrap();
    let o = animdb(&["--db", db, "--empty", "ls"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for round in 0..8 {
        let file = dir.path().join("box.wrl");
        std::fs::write(
            &file,
            format!(
                "#VRML V2.0 utf8\nDEF box Transform {{ children Shape {{ geometry Box {{ size {round}.5 1 1 }} }} }}\n"
            ),
        )
        .unwrap();
        let spawn = || {
            Command::new(env!("CARGO_BIN_EXE_animdb"))
                .args(["--db", db, "import", file.to_str().unwrap(), "--json"])
                .stdout(std::process::Stdio::piped())
                .stderr(std::process::Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn(), spawn());
        let mut statuses: Vec<String> = [a, b]
            .into_iter()
            .map(|c| {
                let o = c.wait_with_output().unwrap();
                assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                v[0]["status"].as_str().unwrap().to_string()
            })
            .collect();
        statuses.sort();
        assert_eq!(statuses, ["stored", "unchanged"], "round {round}");
    }
}

/// A stored name holding an escape sequence never reaches the shell's line raw (issue 28): completion
/// leaves it out, and `ls` shows it escaped.
#[test]
fn a_name_with_control_characters_is_never_offered_raw() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("l.db");
    let file = dir.path().join("evil.wrl");
    std::fs::write(&file, "#VRML V2.0 utf8\nDEF box Transform { children Shape { geometry Box {} } }\n").unwrap();
    let name = "ev\u{1b}]0;owned\u{7}il";
    let o = animdb(&["--db", db.to_str().unwrap(), "--empty", "import", file.to_str().unwrap(), "--name", name]);
    assert!(o.status.success(), "{}", stderr(&o));
    let script = dir.path().join("animdb.bash");
    std::fs::write(&script, animdb(&["completions", "bash"]).stdout).unwrap();
    let got = bash_complete(&script, &db, &["animdb", "show", "ev"]);
    assert!(got.iter().all(|c| !c.contains('\u{1b}') && !c.contains('\u{7}')), "{got:?}");
    let o = animdb(&["--db", db.to_str().unwrap(), "--empty", "import", file.to_str().unwrap(), "--name", "everyday"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let got = bash_complete(&script, &db, &["animdb", "show", "ev"]);
    assert_eq!(got, ["everyday"], "only the name that can be typed is offered");
    let ls = animdb(&["--db", db.to_str().unwrap(), "ls"]);
    let out = stdout(&ls);
    assert!(!out.contains('\u{1b}') && out.contains("ev\\u{1b}]0;owned\\u{7}il"), "{out}");
}
