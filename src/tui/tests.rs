//! The whole application drawn on ratatui's TestBackend, on the sample library, at 80×24 and 160×48:
//! each view, and the keys that make statements.

use std::cell::RefCell;

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};
use ratatui::Terminal;
use ratatui::backend::TestBackend;

use super::app::{App, Tab};
use animdb::db::library::Library;

fn store(dir: &tempfile::TempDir) -> RefCell<Library> {
    let mut s = animdb::db::SqliteStore::open(&dir.path().join("t.db"), true).unwrap();
    animdb::sample::seed(&mut s).unwrap();
    RefCell::new(Library::Sqlite(s))
}

fn screen(app: &mut App, w: u16, h: u16) -> String {
    let mut t = Terminal::new(TestBackend::new(w, h)).unwrap();
    t.draw(|f| {
        super::draw::draw(f, app);
    })
    .unwrap();
    let buf = t.backend().buffer();
    let mut out = String::new();
    for y in 0..h {
        for x in 0..w {
            out.push_str(buf[(x, y)].symbol());
        }
        out.push('\n');
    }
    out
}

fn keys(app: &mut App, text: &str) {
    for c in text.chars() {
        let code = match c {
            '\n' => KeyCode::Enter,
            '\u{1b}' => KeyCode::Esc,
            '\t' => KeyCode::Tab,
            c => KeyCode::Char(c),
        };
        app.key(KeyEvent::new(code, KeyModifiers::NONE));
    }
}

#[test]
fn every_view_at_two_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    app.run_text("OPEN Dog_Wagging");
    for (k, tab) in Tab::ALL.iter().enumerate() {
        app.tab = *tab;
        app.update_pending();
        for (w, h) in [(80, 24), (160, 48)] {
            insta::assert_snapshot!(
                format!("view_{}_{}_{w}x{h}", k + 1, tab.title().replace(' ', "_")),
                timeless(&screen(&mut app, w, h))
            );
        }
    }
}

/// A screen with its ages ("3 s ago") said as 0 s: the Database view reads the library when it is
/// first drawn, a second or more after the library was made on a loaded machine.
fn timeless(screen: &str) -> String {
    let mut out = String::new();
    let mut rest = screen;
    while let Some(at) = rest.find(" s ago") {
        let digits = rest[..at].len() - rest[..at].trim_end_matches(|c: char| c.is_ascii_digit()).len();
        out.push_str(&rest[..at - digits]);
        out.push_str(if digits > 0 { "0 s ago" } else { " s ago" });
        rest = &rest[at + " s ago".len()..];
    }
    out.push_str(rest);
    out
}

#[test]
fn the_help_and_a_terminal_too_small() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    keys(&mut app, "?");
    insta::assert_snapshot!("help_80x24", screen(&mut app, 80, 24));
    let small = screen(&mut app, 40, 10);
    assert!(small.contains("needs a terminal of at least"), "{small}");
}

#[test]
fn statements_made_by_keys_are_the_ones_typed() {
    // Table 3, lines 1 and 2, by keystrokes in the Scene Graph and Query views.
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut by_keys = App::new(&db, None);
    // Scene Graph: open Maggie_on_sofa, select the sofa, DELETE it, SAVE AS Maggie.
    keys(&mut by_keys, "2o");
    keys(&mut by_keys, "Maggie_on_sofa\n");
    assert_eq!(by_keys.current().map(|(n, _)| n.to_string()), Some("Maggie_on_sofa".into()));
    let sofa = by_keys.graph.rows.iter().position(|r| r.name.as_deref() == Some("sofa")).unwrap();
    for _ in 0..sofa {
        keys(&mut by_keys, "j");
    }
    keys(&mut by_keys, "d\u{1b}");
    assert!(by_keys.pending.is_none(), "Esc discards the pending DELETE");
    keys(&mut by_keys, "d");
    assert_eq!(by_keys.pending.as_ref().map(|p| p.text()), Some("DELETE sofa FROM Maggie_on_sofa".into()));
    keys(&mut by_keys, "aMaggie\n");
    // Query: models whose category is furniture; the bed goes in at ROOT.
    keys(&mut by_keys, "1\nfurniture\n");
    let bed = by_keys.query.hits.iter().position(|h| h.object.name == "bed").expect("the bed is found");
    for _ in 0..(super::views::query::QueryView::fields() - 1 + bed) {
        keys(&mut by_keys, "j");
    }
    let p = by_keys.pending.clone().unwrap_or_else(|| {
        panic!(
            "no pending INSERT: cursor {} of {} hits, {:?}",
            by_keys.query.cursor,
            by_keys.query.hits.len(),
            by_keys.message
        )
    });
    assert_eq!(p.text(), "INSERT bed TO Maggie PARENT ROOT");
    keys(&mut by_keys, "aMaggie_Bed\n");
    let texts: Vec<String> = by_keys.accepted.iter().map(|a| a.text.clone()).collect();
    let table3 =
        ["DELETE sofa FROM Maggie_on_sofa SAVE AS Maggie", "INSERT bed TO Maggie PARENT ROOT SAVE AS Maggie_Bed"];
    assert_eq!(texts, ["OPEN Maggie_on_sofa", table3[0], table3[1]]);
    // The same statements typed at the : line make the same scene.
    let mut typed = App::new(&db, None);
    keys(&mut typed, &format!(":OPEN Maggie_on_sofa; {}; {}\n", table3[0], table3[1]));
    let vrml = |a: &App| animdb::ops::generate::vrml(a.current().unwrap().1);
    assert_eq!(vrml(&by_keys), vrml(&typed));
    // Undo takes the last back.
    keys(&mut typed, "u");
    assert_eq!(typed.accepted.len(), 2);
    assert!(typed.unsaved);
}

#[test]
fn a_scene_chosen_to_work_on_takes_no_statement() {
    // Table 3, line 6, by keys: choose Croquet, select ball1, EXTRACT it as green_ball.
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    keys(&mut app, "2cCroquet\n");
    let ball = app.graph.rows.iter().position(|r| r.name.as_deref() == Some("ball1")).unwrap();
    for _ in 0..ball {
        keys(&mut app, "j");
    }
    keys(&mut app, "egreen_ball\n");
    let texts: Vec<String> = app.accepted.iter().map(|a| a.text.clone()).collect();
    assert_eq!(texts, ["EXTRACT ball1 FROM Croquet SAVE AS green_ball"]);
    assert_eq!(app.current().map(|(n, _)| n.to_string()), Some("green_ball".into()));
    keys(&mut app, "cNosuch\n");
    assert!(app.message.as_ref().is_some_and(|(m, e)| *e && m.contains("Nosuch")));
}

#[test]
fn the_database_view_imports_and_removes_after_asking() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    let file = dir.path().join("crate.wrl");
    std::fs::write(&file, "#VRML V2.0 utf8\nDEF Crate Transform { children Shape { geometry Box {} } }\n").unwrap();
    keys(&mut app, &format!("9i{}\n", file.display()));
    finish(&mut app);
    assert!(app.message.as_ref().is_some_and(|(m, e)| !e && m.contains("imported")), "{:?}", app.message);
    let k = app.db.objects.iter().position(|o| o.name == "Crate").expect("Crate is stored");
    for _ in 0..k {
        keys(&mut app, "j");
    }
    keys(&mut app, "wcategory=3\n");
    assert!(app.db.weights.iter().any(|(a, w)| a == "category" && *w == 3.0), "{:?}", app.db.weights);
    keys(&mut app, "wcategory\n");
    assert!(app.message.as_ref().is_some_and(|(_, e)| *e));
    keys(&mut app, "rn");
    assert!(app.db.objects.iter().any(|o| o.name == "Crate"), "n keeps it");
    // An attribute set on it is found by a query.
    keys(&mut app, "emood=cosy\n");
    assert!(app.message.as_ref().is_some_and(|(m, e)| !e && m.contains("mood = cosy")), "{:?}", app.message);
    let q = animdb::db::query::parse_query("QUERY MODEL WHERE mood = 'cosy'").unwrap();
    let hits = animdb::db::Store::query(&*db.borrow(), &q).unwrap();
    assert_eq!(hits.first().map(|h| h.object.name.as_str()), Some("Crate"));
    keys(&mut app, "esize=3\n");
    assert!(app.message.as_ref().is_some_and(|(m, e)| *e && m.contains("derived")), "{:?}", app.message);
    keys(&mut app, "ry");
    assert!(!app.db.objects.iter().any(|o| o.name == "Crate"), "y removes it");
    assert!(animdb::db::Store::find(&*db.borrow(), Some(animdb::db::Kind::Model), "Crate").unwrap().is_none());
}

/// Runs the work waiting (an import) to its end, as the loop does between keys.
fn finish(app: &mut App) {
    for _ in 0..10_000 {
        if app.wait_for_work().is_none() {
            return;
        }
        app.step();
    }
    panic!("the work never ends");
}

#[test]
fn a_folder_imports_a_file_a_turn_and_esc_stops_it() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    let lib = dir.path().join("lib");
    std::fs::create_dir_all(lib.join("more")).unwrap();
    for k in 0..5 {
        let body = format!("#VRML V2.0 utf8\nDEF Crate{k} Transform {{ children Shape {{ geometry Box {{}} }} }}\n");
        std::fs::write(lib.join(if k < 3 { format!("c{k}.wrl") } else { format!("more/c{k}.wrl") }), body).unwrap();
    }
    std::fs::write(lib.join("broken.wrl"), "#VRML V2.0 utf8\nTransform { children [ \n").unwrap();
    keys(&mut app, &format!("9i{}\n", lib.display()));
    assert!(app.wait_for_work().is_some());
    app.step();
    app.step();
    let (m, _) = app.message.clone().unwrap();
    assert!(m.starts_with("importing 2/6: c0.wrl"), "{m}");
    // A key between two files is answered: the view moves while the import goes on.
    let before = app.db.cursor;
    keys(&mut app, "j");
    assert!(app.wait_for_work().is_some());
    assert_eq!(app.db.cursor, before + 1);
    finish(&mut app);
    let (m, err) = app.message.clone().unwrap();
    assert!(err && m.starts_with("imported 5 of 6 files") && m.contains("1 failed") && m.contains("broken.wrl"), "{m}");
    let stored = |app: &App| app.db.objects.iter().filter(|o| o.name.starts_with("Crate")).count();
    assert_eq!(stored(&app), 5);
    // Esc stops the next one; what was stored stays.
    let again = dir.path().join("again");
    std::fs::create_dir_all(&again).unwrap();
    for k in 0..4 {
        std::fs::write(
            again.join(format!("d{k}.wrl")),
            format!("#VRML V2.0 utf8\nDEF Box{k} Shape {{ geometry Box {{}} }}\n"),
        )
        .unwrap();
    }
    keys(&mut app, &format!("i{}\n", again.display()));
    app.step();
    keys(&mut app, "\u{1b}");
    assert!(app.wait_for_work().is_none());
    let (m, _) = app.message.clone().unwrap();
    assert!(m.starts_with("imported 1 of 1 file") && m.contains("stopped, 3 not imported"), "{m}");
    assert_eq!(app.db.objects.iter().filter(|o| o.name.starts_with("Box")).count(), 1);
}

#[test]
fn a_failing_statement_says_where_and_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    keys(&mut app, ":DELETE sofa FROM Nosuch\n");
    let (m, err) = app.message.clone().unwrap();
    assert!(err && m.contains("Nosuch"), "{m}");
    assert!(app.accepted.is_empty());
    keys(&mut app, ":CROP walking BI 50\n");
    assert!(app.message.clone().unwrap().0.starts_with("1:14: error: expected BY"), "{:?}", app.message);
}

#[test]
fn the_line_completes_and_remembers() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let hist = dir.path().join("history");
    let mut app = App::new(&db, Some(hist.clone()));
    keys(&mut app, ":OPEN Maggie_on_s\t");
    assert!(
        matches!(&app.mode, super::app::Mode::Line { text, .. } if text == "OPEN Maggie_on_sofa "),
        "{:?}",
        app.mode
    );
    keys(&mut app, "\n");
    assert_eq!(std::fs::read_to_string(&hist).unwrap(), "OPEN Maggie_on_sofa \n");
    let mut again = App::new(&db, Some(hist));
    keys(&mut again, ":");
    again.key(KeyEvent::new(KeyCode::Up, KeyModifiers::NONE));
    assert!(matches!(&again.mode, super::app::Mode::Line { text, .. } if text == "OPEN Maggie_on_sofa "));
}

/// Tab reads the library's names starting so, not every name: past the first it reads, the word
/// stays as typed (what they all share is not known) and the message counts them all.
#[test]
fn a_word_many_names_start_with_is_counted_not_completed() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    if let Library::Sqlite(s) = &mut *db.borrow_mut() {
        let model = |k: usize| animdb::db::NewObject {
            kind: animdb::db::Kind::Model,
            name: format!("Crowd{k}"),
            vrml: "#VRML V2.0 utf8\nGroup { }\n".into(),
            nodes: Default::default(),
            channels: Vec::new(),
            meta: Vec::new(),
            children: Vec::new(),
        };
        animdb::db::Store::put_batch(s, (0..250).map(model).collect()).unwrap();
    }
    let mut app = App::new(&db, None);
    keys(&mut app, ":OPEN Crow\t");
    assert!(matches!(&app.mode, super::app::Mode::Line { text, .. } if text == "OPEN Crow"), "{:?}", app.mode);
    let (m, _) = app.message.clone().expect("the names are listed");
    assert!(m.starts_with("Crowd0  Crowd1  Crowd10") && m.ends_with("… and 238 more"), "{m}");
    // Fewer, and it completes as before.
    keys(&mut app, "d24\t");
    assert!(matches!(&app.mode, super::app::Mode::Line { text, .. } if text == "OPEN Crowd24"), "{:?}", app.mode);
    keys(&mut app, "9\t");
    assert!(matches!(&app.mode, super::app::Mode::Line { text, .. } if text == "OPEN Crowd249 "), "{:?}", app.mode);
}

#[test]
fn quit_asks_when_there_are_unsaved_changes() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    keys(&mut app, ":NEW SCENE s\n");
    keys(&mut app, "q");
    assert!(!app.quit && app.mode == super::app::Mode::ConfirmQuit);
    keys(&mut app, "n");
    assert!(!app.quit);
    keys(&mut app, "qy");
    assert!(app.quit);
}

#[test]
fn a_result_goes_where_the_picker_says_and_a_motion_is_got_and_used_at_once() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    // No scene yet: Enter on a result asks where it goes.
    keys(&mut app, "\nfurniture\n");
    let bed = app.query.hits.iter().position(|h| h.object.name == "bed").expect("the bed is found");
    for _ in 0..(super::views::query::QueryView::fields() - 1 + bed) {
        keys(&mut app, "j");
    }
    keys(&mut app, "\n");
    assert!(matches!(&app.mode, super::app::Mode::Pick(p) if p.items.iter().any(|i| i == "Maggie_on_sofa")));
    insta::assert_snapshot!("picker_scene_80x24", screen(&mut app, 80, 24));
    // Typing filters; the parent is picked among the scene's nodes.
    keys(&mut app, "sofa\n");
    assert!(
        matches!(&app.mode, super::app::Mode::Pick(p) if p.items[0] == "ROOT" && p.items.iter().any(|i| i == "dog_bed"))
    );
    keys(&mut app, "dog_bed\n");
    assert_eq!(app.pending.as_ref().map(|p| p.text()), Some("INSERT bed TO Maggie_on_sofa PARENT dog_bed".into()));
    assert!(app.pending.as_ref().is_some_and(|p| p.outcome.is_ok()), "{:?}", app.pending);
    keys(&mut app, "\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some("INSERT bed TO Maggie_on_sofa PARENT dog_bed"));

    // A motion: picked onto a model, it is a GET and a USE, named together, accepted together.
    let mut app = App::new(&db, None);
    keys(&mut app, "m\u{1b}");
    app.query.set_field(2, "wiping");
    app.refresh();
    keys(&mut app, &"j".repeat(super::views::query::QueryView::fields() - 1));
    keys(&mut app, "tMaggie_on_sofa\nMaggie\n");
    let p = app.pending.clone().expect("a GET and a USE pending");
    assert_eq!(p.text(), "GET wiping FROM Barmaid; USE wiping TO Maggie_on_sofa.Maggie");
    assert!(p.outcome.is_ok(), "{p:?}");
    keys(&mut app, "apetting\n");
    let texts: Vec<&str> = app.accepted.iter().map(|a| a.text.as_str()).collect();
    assert_eq!(texts, ["GET wiping FROM Barmaid", "USE wiping TO Maggie_on_sofa.Maggie SAVE AS petting"]);
    assert_eq!(app.journal.done.len(), 2);

    // When the second fails, the first is undone with it: nothing is half applied.
    let mut app = App::new(&db, None);
    app.accept_all(
        animdb::ops::parse_script("GET wiping FROM Barmaid\nUSE wiping TO Maggie_on_sofa.nobody")
            .unwrap()
            .into_iter()
            .map(|s| s.statement)
            .collect(),
    );
    assert!(app.accepted.is_empty() && app.journal.done.is_empty() && app.journal.undone.is_empty());
    assert!(app.message.as_ref().is_some_and(|(m, err)| *err && m.contains("nobody")), "{:?}", app.message);
}

#[test]
fn the_command_line_runs_commands_by_name() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    keys(&mut app, ":NEW SCENE A; NEW SCENE B\n");
    assert_eq!(app.accepted.len(), 2);
    keys(&mut app, ":undo\n");
    assert_eq!(app.accepted.len(), 1, ":undo takes the last statement back");
    keys(&mut app, ":redo\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some("NEW SCENE B"));
    keys(&mut app, ":help\n");
    assert_eq!(app.mode, super::app::Mode::Help(0));
    keys(&mut app, "x:re\t");
    assert!(
        matches!(&app.mode, super::app::Mode::Line { text, .. } if text.eq_ignore_ascii_case("re")),
        "redo, RETARGET … share re"
    );
    keys(&mut app, "do\n");
    assert_eq!(app.message.as_ref().map(|(m, _)| m.as_str()), Some("nothing to redo"));
}

#[test]
fn the_preview_zooms_turns_scrubs_and_fits_back() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    app.run_text("OPEN Dog_kicking");
    app.message = None;
    let first = screen(&mut app, 160, 48);
    keys(&mut app, "+");
    let closer = screen(&mut app, 160, 48);
    assert_ne!(first, closer, "zoomed in");
    keys(&mut app, "<f");
    assert_eq!(screen(&mut app, 160, 48), first, "f fits the view as it opened");
    keys(&mut app, "}");
    assert!((app.time - 1.0).abs() < 1e-9 || app.time < 1.0, "a second on, at most to the end");
    assert_ne!(screen(&mut app, 160, 48), first, "the picture is of another time");
    keys(&mut app, "{");
    assert_eq!(app.time, 0.0);
}

#[test]
fn the_help_scrolls_to_its_last_key() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    keys(&mut app, "?");
    let top = screen(&mut app, 80, 24);
    assert!(top.contains("j k scroll") && !top.contains("quit: asks"), "{top}");
    for _ in 0..80 {
        keys(&mut app, "j");
    }
    let bottom = screen(&mut app, 80, 24);
    assert!(bottom.contains("quit: asks when there are unsaved changes"), "the last command shows:\n{bottom}");
    keys(&mut app, "x");
    assert_eq!(app.mode, super::app::Mode::Normal);
}

/// The whole drawn buffer, styles and all (a moved highlight changes it).
fn frame(app: &mut App) -> ratatui::buffer::Buffer {
    let mut t = Terminal::new(TestBackend::new(160, 48)).unwrap();
    t.draw(|f| {
        super::draw::draw(f, app);
    })
    .unwrap();
    let mut b = t.backend().buffer().clone();
    // Ages ("7 s ago") as 0 s, as `timeless` says them: two apps made a second apart show the same.
    for y in 0..b.area.height {
        let row: Vec<String> = (0..b.area.width).map(|x| b[(x, y)].symbol().to_string()).collect();
        let text = row.concat();
        let Some(byte) = text.find(" s ago") else { continue };
        // The cell the text's byte is in (a cell may hold several bytes, or none after a wide one).
        let mut at = 0;
        let mut len = 0;
        while len < byte {
            len += row[at].len();
            at += 1;
        }
        let mut x = at;
        while x > 0 && row[x - 1].chars().all(|c| c.is_ascii_digit()) && !row[x - 1].is_empty() {
            x -= 1;
            b[(x as u16, y)].set_symbol(if x + 1 == at { "0" } else { " " });
        }
    }
    b
}

/// A key as the command list writes it, as crossterm reports it.
fn event_of(key: &str) -> KeyEvent {
    let plain = |code| KeyEvent::new(code, KeyModifiers::NONE);
    match key {
        "Enter" => plain(KeyCode::Enter),
        "Esc" => plain(KeyCode::Esc),
        "Tab" => plain(KeyCode::Tab),
        "BackTab" => KeyEvent::new(KeyCode::BackTab, KeyModifiers::SHIFT),
        "Space" => plain(KeyCode::Char(' ')),
        "Up" => plain(KeyCode::Up),
        "Down" => plain(KeyCode::Down),
        "Left" => plain(KeyCode::Left),
        "Right" => plain(KeyCode::Right),
        "PageUp" => plain(KeyCode::PageUp),
        "PageDown" => plain(KeyCode::PageDown),
        "Home" => plain(KeyCode::Home),
        "End" => plain(KeyCode::End),
        "Backspace" => plain(KeyCode::Backspace),
        k if k.starts_with("C-") => KeyEvent::new(KeyCode::Char(k[2..].chars().next().unwrap()), KeyModifiers::CONTROL),
        k => plain(KeyCode::Char(k.chars().next().unwrap())),
    }
}

#[test]
fn every_key_of_the_help_does_something_to_the_screen() {
    use super::commands::{COMMANDS, Scope};
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    for cmd in COMMANDS {
        let tab = match (cmd.scope, cmd.name) {
            (Scope::View(t), _) => t,
            (
                _,
                "back" | "accept" | "save_as" | "up" | "down" | "page_up" | "page_down" | "top" | "bottom" | "view_1",
            ) => Tab::SceneGraph,
            _ => Tab::Query,
        };
        let mut app = App::new(&db, None);
        app.run_text("OPEN Dog_kicking");
        app.tab = tab;
        app.update_pending();
        // What the command needs to have something to act on.
        let setup = match cmd.name {
            "up" | "page_up" | "top" => "jjjjjjjjjjjj",
            "back" | "accept" | "save_as" => "d",
            "next_match" => "/Transform\n",
            "undo" => ":NEW SCENE X\n",
            "redo" => ":NEW SCENE X\nu",
            "step_back" | "scrub_back" | "to_start" => "}",
            "fit" => "+",
            "get" | "disregard" => "/▶ kicking\n",
            "clear_field" => "\nanimal\n",
            "target" => "jjjjjjj",
            _ if cmd.scope == Scope::View(Tab::Metadata) => "2/dog\n3",
            _ if cmd.scope == Scope::View(Tab::Adjust) => "2/▶ kicking\n4",
            "effector_found" => "2/▶ kicking\n6e\n",
            "contact_found" => "2/▶ kicking\n6c",
            _ if cmd.scope == Scope::View(Tab::Retarget) => "2/▶ kicking\n6",
            "pair_joint" | "mirror" => "2/▶ kicking\nykick\n7okick\ntDog_kicking.dog\n",
            _ => "",
        };
        keys(&mut app, setup);
        app.message = None;
        let before = frame(&mut app);
        for key in app.keymap.keys(cmd).to_vec() {
            let mut again = App::new(&db, None);
            again.run_text("OPEN Dog_kicking");
            again.tab = tab;
            again.update_pending();
            keys(&mut again, setup);
            again.message = None;
            assert_eq!(frame(&mut again), before, "the same start for every key of {}", cmd.name);
            again.key(event_of(&key));
            assert!(
                again.quit || frame(&mut again) != before,
                "{key} ({}: {}) changed nothing; row {:?}, message {:?}",
                cmd.name,
                cmd.help,
                again.graph.rows.get(again.graph.cursor),
                again.message
            );
        }
    }
}

#[test]
fn the_query_form_takes_any_attribute_and_previews_the_result() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    let other = super::views::query::QueryView::fields() - 1;
    // A name with a quote is quoted right, and shows as typed when edited again.
    app.query.set_field(2, "o'brien");
    assert!(app.query.text().contains("name ~ 'o''brien'"), "{}", app.query.text());
    assert_eq!(app.query.field(2).1, "o'brien");
    app.query.set_field(2, "");
    app.query.set_field(other, "category = 'animal' OR category = 'ball'");
    app.refresh();
    assert!(app.query.error.is_none(), "{:?}", app.query.error);
    let names: Vec<&str> = app.query.hits.iter().map(|h| h.object.name.as_str()).collect();
    assert!(names.contains(&"dog") && names.iter().any(|n| n.contains("ball")), "{names:?}");
    app.query.set_field(other, "nosuch = 3");
    app.refresh();
    assert!(app.query.error.as_ref().is_some_and(|e| e.contains("nosuch")), "{:?}", app.query.error);
    // The selected result is what the preview draws: a motion plays on its model.
    app.query.set_field(other, "");
    keys(&mut app, "m\u{1b}");
    app.query.set_field(2, "kicking");
    app.refresh();
    keys(&mut app, &"j".repeat(other));
    assert_eq!(app.query.selected().map(|h| h.object.name.as_str()), Some("kicking"));
    assert_eq!(app.previewed().map(|(n, _)| n), Some("kicking"));
    let s = screen(&mut app, 160, 48);
    assert!(s.contains("Preview: kicking"), "{s}");
    assert!(s.chars().filter(|c| ('\u{2801}'..='\u{28ff}').contains(c)).count() > 100, "the dog is drawn:\n{s}");
    // Elsewhere the preview is the scene worked on.
    keys(&mut app, "2");
    assert_eq!(app.previewed().map(|(n, _)| n), None);
}

/// Table 3's first `n` statements.
fn table3(n: usize) -> Vec<String> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scripts/table3.ops");
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let stmts = animdb::ops::parse_script(&text).unwrap_or_default();
    stmts.into_iter().take(n).map(|s| s.statement.to_string()).collect()
}

/// The world position of every named node at ten times over the first three seconds.
fn poses(s: &animdb::scene::Scene) -> Vec<(String, [f64; 3])> {
    let mut out = Vec::new();
    for k in 0..10 {
        let t = k as f64 * 0.3;
        let ev = animdb::scene::eval::evaluate(s, t, &Default::default());
        let names = s.def_index();
        for p in ev.placements() {
            if let Some((name, _)) = names.iter().find(|(_, id)| **id == p.node) {
                let m = p.world;
                out.push((format!("{name}@{t}"), [m[(0, 3)], m[(1, 3)], m[(2, 3)]]));
            }
        }
    }
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

/// The scene `app` works on is the one `lines` typed at the `:` line make: the same poses.
fn same_as_typed(app: &App, db: &RefCell<Library>, lines: &[String]) {
    let mut typed = App::new(db, None);
    typed.run_text(&lines.join("; "));
    same_poses(app.current().unwrap().1, typed.current().unwrap().1);
}

fn same_poses(a: &animdb::scene::Scene, b: &animdb::scene::Scene) {
    let (pa, pb) = (poses(a), poses(b));
    assert_eq!(pa.len(), pb.len());
    for ((na, xa), (nb, xb)) in pa.iter().zip(&pb) {
        assert_eq!(na, nb);
        let d = (0..3).map(|k| (xa[k] - xb[k]).abs()).fold(0.0, f64::max);
        assert!(d < 1e-6, "{na}: {xa:?} against {xb:?}");
    }
}

#[test]
fn the_metadata_view_nudges_previews_puts_back_and_accepts_one_edit() {
    let lines = table3(3);
    if lines.len() < 3 {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    app.run_text(&format!("{}; {}", lines[0], lines[1]));
    // The bed in the Scene Graph, Enter: the Model Metadata view on it.
    keys(&mut app, "2/bed\n\n");
    assert_eq!(app.tab, Tab::Metadata);
    assert_eq!(app.metadata.target, Some(("Maggie_Bed".into(), "bed".into())));
    // The stored model of that name, with its metadata, is shown beside the form.
    assert!(
        app.metadata.stored.iter().any(|(k, v, o)| k == "category" && v == "furniture" && *o == "own"),
        "{:?}",
        app.metadata.stored
    );
    assert!(screen(&mut app, 160, 48).contains("stored model bed:"));
    app.message = None;
    let before = screen(&mut app, 160, 48);
    // Down to the angle; one degree about x.
    keys(&mut app, "jjjjjjjl");
    assert_eq!(app.pending.as_ref().map(|p| p.text()), Some("EDIT bed ORIENTATION (1, 0, 0, 1) OF Maggie_Bed".into()));
    // Ten degrees more make a turn the preview shows before anything is accepted.
    keys(&mut app, "llllllllll");
    let nudged = screen(&mut app, 160, 48);
    let preview = |s: &str| s.lines().map(|l| l.chars().skip(88).collect::<String>()).collect::<Vec<_>>().join("\n");
    assert_ne!(preview(&nudged), preview(&before), "the preview follows the nudge");
    assert!(app.accepted.len() == 2, "nothing accepted yet");
    // Esc puts it back exactly.
    keys(&mut app, "\u{1b}");
    assert!(app.pending.is_none());
    app.message = None;
    assert_eq!(preview(&screen(&mut app, 160, 48)), preview(&before));
    // One degree again, named as Table 3 names it.
    keys(&mut app, "laMaggie_on_Bed\n");
    assert_eq!(
        app.accepted.last().map(|a| a.text.as_str()),
        Some("EDIT bed ORIENTATION (1, 0, 0, 1) OF Maggie_Bed SAVE AS Maggie_on_Bed")
    );
    // The paper's statement, with its unchanged POSITION and SIZE, puts everything in the same place.
    same_as_typed(&app, &db, &lines);
}

#[test]
fn the_adjust_view_crops_a_motion_of_the_session_and_speeds_up_one_of_a_scene() {
    let lines = table3(22);
    if lines.len() < 22 {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    app.run_text(&lines[..9].join("; "));
    // Line 10: CROP petting BY 10, the motion chosen in the view, the percentage typed.
    keys(&mut app, "4o");
    keys(&mut app, "petting\n");
    assert_eq!(app.adjust.target.as_deref(), Some("petting"));
    keys(&mut app, "=");
    for _ in 0..3 {
        app.key(KeyEvent::new(KeyCode::Backspace, KeyModifiers::NONE));
    }
    keys(&mut app, "10\n");
    assert_eq!(app.pending.as_ref().map(|p| p.text()), Some("CROP petting BY 10".into()));
    keys(&mut app, "\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some("CROP petting BY 10"));
    // Lines 11 to 18 typed; then 19 to 21 by keys: 0.6 m further along x and 0.4 up, twice as fast,
    // twice over, accepted together.
    app.run_text(&lines[10..19].join("; "));
    keys(&mut app, "2/▶ rolling\n\n");
    assert_eq!(app.tab, Tab::Adjust);
    assert_eq!(app.adjust.target.as_deref(), Some("Maggie_kickingDog_rollingBall.green_ball.rolling"));
    let backspace = |app: &mut App| app.key(KeyEvent::new(KeyCode::Backspace, KeyModifiers::NONE));
    keys(&mut app, "j=");
    backspace(&mut app);
    keys(&mut app, "0.6\nj=");
    backspace(&mut app);
    keys(&mut app, "0.4\njjsljsl");
    let p = app.pending.clone().unwrap();
    assert_eq!(p.text(), format!("{}; {}; {}", lines[19], lines[20], lines[21]));
    assert!(p.outcome.is_ok(), "{p:?}");
    keys(&mut app, "\n");
    let texts: Vec<&str> = app.accepted.iter().map(|a| a.text.as_str()).collect();
    assert_eq!(&texts[texts.len() - 3..], &[lines[19].as_str(), lines[20].as_str(), lines[21].as_str()]);
    let mut typed = App::new(&db, None);
    typed.run_text(&lines.join("; "));
    let a = animdb::ops::generate::vrml(app.current().unwrap().1);
    let b = animdb::ops::generate::vrml(typed.current().unwrap().1);
    assert_eq!(a, b, "the same scene as Table 3 typed");
}

#[test]
fn the_scene_graph_inserts_its_scene_elsewhere_and_uses_a_motion_on_a_node() {
    let lines = table3(22);
    if lines.len() < 22 {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    // Line 7: the green ball just extracted goes into the scene with the dog.
    app.run_text(&lines[..6].join("; "));
    keys(&mut app, "2iMaggie_on_Bed_dog\n");
    assert!(matches!(&app.mode, super::app::Mode::Pick(p) if p.items[0] == "ROOT"));
    keys(&mut app, "\n");
    assert_eq!(
        app.pending.as_ref().map(|p| p.text()),
        Some("INSERT green_ball TO Maggie_on_Bed_dog PARENT ROOT".into())
    );
    keys(&mut app, "aMaggie_on_Bed_with_dog_ball\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some(lines[6].as_str()));
    // Line 13's second statement: the falling motion on the green ball.
    app.run_text(&lines[7..13].join("; "));
    keys(&mut app, "2/green_ball\nU");
    assert!(matches!(&app.mode, super::app::Mode::Pick(p) if p.items.contains(&"falling".to_string())));
    keys(&mut app, "falling\n");
    assert_eq!(app.pending.as_ref().map(|p| p.text()), Some("USE falling TO Maggie_pettingDog.green_ball".into()));
    keys(&mut app, "aMaggie_pettingDog_fallingBall\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some(lines[13].as_str()));
    // With no motion in the session, U says how to get one.
    let mut fresh = App::new(&db, None);
    fresh.run_text("OPEN Dog_kicking");
    keys(&mut fresh, "2/dog\nU");
    assert!(fresh.message.as_ref().is_some_and(|(m, e)| *e && m.contains("GET one first")), "{:?}", fresh.message);
}

#[test]
fn the_timeline_joins_and_uses_over_a_window_as_table3_does() {
    let lines = table3(22);
    if lines.len() < 22 {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    let backspaces = |app: &mut App, n: usize| {
        for _ in 0..n {
            app.key(KeyEvent::new(KeyCode::Backspace, KeyModifiers::NONE));
        }
    };
    let select = |app: &mut App, what: &dyn Fn(&App, super::views::timeline::Item) -> bool| {
        keys(app, &"k".repeat(40));
        for _ in 0..40 {
            let item = app.timeline.items()[app.timeline.cursor];
            if what(app, item) {
                return;
            }
            keys(app, "j");
        }
        panic!("not in the timeline: {:?}", app.timeline.tracks);
    };
    use super::views::timeline::Item;
    // Line 15: kicking blended into the dog's wagging from frame 50 to 60.
    app.run_text(&lines[..15].join("; "));
    keys(&mut app, "5okicking\n");
    select(&mut app, &|a, i| matches!(i, Item::Bar(t, b) if a.timeline.tracks[t].bars[b].motion == "wagging"));
    keys(&mut app, "=");
    backspaces(&mut app, 12);
    keys(&mut app, "50 60\nJ");
    let p = app.pending.clone().expect("a JOIN pending");
    assert!(
        p.text().starts_with("JOIN kicking WITH Maggie_pettingDog_fallingBall.")
            && p.text().ends_with(".wagging WHEN (50, 60)"),
        "{}",
        p.text()
    );
    assert!(p.outcome.is_ok(), "{p:?}");
    keys(&mut app, "aMaggie_kickingDog.kicking_wagging\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some(lines[15].as_str()));
    // Line 18: rolling on the green ball from frame 60 to 90.
    app.run_text(&lines[16..18].join("; "));
    keys(&mut app, "5orolling\n");
    select(&mut app, &|a, i| matches!(i, Item::Track(t) if a.timeline.tracks[t].model == "green_ball"));
    keys(&mut app, "=");
    backspaces(&mut app, 12);
    keys(&mut app, "60 90\nU");
    assert_eq!(
        app.pending.as_ref().map(|p| p.text()),
        Some("USE rolling TO Maggie_kickingDog.green_ball WHEN (60, 90)".into())
    );
    keys(&mut app, "aMaggie_kickingDog_rollingBall\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some(lines[18].as_str()));
    app.run_text(&lines[19..].join("; "));
    same_as_typed(&app, &db, &lines);
    insta::assert_snapshot!("timeline_160x48", screen(&mut app, 160, 48));
}

#[test]
fn the_retarget_view_makes_table3s_two_retargets_and_shows_what_they_reach() {
    let lines = table3(22);
    if lines.len() < 22 {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    // Line 12: the petting hand to the dog's back, 10 cm along x and 30 cm up from its origin.
    app.run_text(&lines[..11].join("; "));
    keys(&mut app, "6oMaggie_pettingDog.Maggie.petting\ntdog\nsljlll");
    let p = app.pending.clone().expect("a RETARGET pending");
    assert_eq!(p.text(), "RETARGET Maggie_pettingDog.Maggie.petting TO dog (0.1, 0.3, 0)");
    assert!(p.outcome.is_ok(), "{p:?}");
    assert!(p.notes.iter().any(|n| n.contains("reaches") || n.contains("short")), "what it reaches: {:?}", p.notes);
    // The hand's path before and after, and the point on the dog's back it is sent to.
    assert_eq!(app.trails.len(), 2);
    assert_ne!(app.trails[0].0, app.trails[1].0, "the path changes");
    let dog = app.current().unwrap().1.find_def("dog").unwrap();
    let theme = animdb::theme::Theme::default().preview;
    let at =
        animdb::render::Preview::new(app.current().unwrap().1, &theme).path_of(dog, &[app.time], &Default::default())
            [0];
    let marker = app.marker.expect("a marker");
    assert!((marker - at - animdb::scene::math::Vec3::new(0.1, 0.3, 0.0)).norm() < 1e-9);
    let s = screen(&mut app, 160, 48);
    assert!(s.contains("Retarget: Maggie_pettingDog.Maggie.petting") && s.contains("reaches for"), "{s}");
    keys(&mut app, "aMaggie_pettingDog.petting\n");
    assert_eq!(
        app.accepted.last().map(|a| a.text.as_str()),
        Some("RETARGET Maggie_pettingDog.Maggie.petting TO dog (0.1, 0.3, 0) SAVE AS Maggie_pettingDog.petting")
    );
    // Line 16: the kick to the top of the green ball.
    app.run_text(&lines[12..16].join("; "));
    keys(&mut app, "6oMaggie_kickingDog.dog.kicking_wagging\ntgreen_ball\nsljlll\n");
    assert_eq!(app.accepted.last().map(|a| a.text.as_str()), Some(lines[16].as_str()));
    app.run_text(&lines[17..].join("; "));
    same_as_typed(&app, &db, &lines);
}

#[test]
fn in_the_retarget_view_a_setting_without_a_target_says_so_and_a_prompt_clears_with_ctrl_u() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    app.run_text("OPEN Dog_kicking");
    keys(&mut app, "6oDog_kicking.dog.kicking\nl");
    assert!(app.pending.is_none());
    let said = app.message.clone().expect("a word on the setting");
    assert!(said.0.contains("choose what it reaches for (t)") && !said.1, "{said:?}");
    keys(&mut app, "tnothing\nl");
    assert_eq!(
        app.pending.as_ref().map(|p| p.text()),
        Some("RETARGET Dog_kicking.dog.kicking TO nothing (0.02, 0, 0)".into())
    );
    // A prompt offers the value there; Ctrl-U clears it, so what is typed is the value.
    keys(&mut app, "\u{1b}jjjjj=");
    app.key(KeyEvent::new(KeyCode::Char('u'), KeyModifiers::CONTROL));
    keys(&mut app, "0.4\n");
    let p = app.pending.as_ref().map(|p| p.text()).unwrap_or_default();
    assert!(p.contains("(0, 0, 0)"), "{p}");
    assert_eq!(app.retarget.fields.selected().map(|f| f.shown()), Some("0.4 m".to_string()));
}

#[test]
fn the_mapping_view_pairs_channels_and_uses_the_motion_through_the_map() {
    let lines = table3(22);
    if lines.len() < 22 {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    // Line 11: petting on Maggie, who sits on the bed beside the dog.
    app.run_text(&lines[..10].join("; "));
    keys(&mut app, "7opetting\ntMaggie_on_Bed_with_dog_ball.Maggie\n");
    assert!(!app.mapping.rows.is_empty());
    assert!(
        app.mapping.rows.iter().all(|r| r.target.as_ref().is_some_and(|(j, _)| *j == r.source)),
        "H-Anim to H-Anim: the same names"
    );
    assert_eq!(
        app.pending.as_ref().map(|p| p.text()),
        Some("USE petting TO Maggie_on_Bed_with_dog_ball.Maggie".into())
    );
    // Mirrored, every channel goes to the other side, and the statement says so in its MAP.
    keys(&mut app, "M");
    let shoulder = app.mapping.rows.iter().find(|r| r.source == "r_shoulder").unwrap();
    assert_eq!(shoulder.target.as_ref().map(|(j, _)| j.as_str()), Some("l_shoulder"));
    let p = app.pending.clone().unwrap();
    assert!(
        p.text().contains(
            "MAP petting.r_shoulderXOI.OrientationInterpolator TO Maggie.l_shoulderXOI.OrientationInterpolator"
        ),
        "{}",
        p.text()
    );
    assert!(p.outcome.is_ok(), "{p:?}");
    insta::assert_snapshot!("mapping_mirrored_160x48", screen(&mut app, 160, 48));
    // Esc puts the pairs back; one channel paired by hand.
    keys(&mut app, "\u{1b}");
    assert_eq!(
        app.pending.as_ref().map(|p| p.text()),
        Some("USE petting TO Maggie_on_Bed_with_dog_ball.Maggie".into())
    );
    keys(&mut app, "aMaggie_pettingDog\n");
    let mut typed = App::new(&db, None);
    typed.run_text(&lines[..11].join("; "));
    same_poses(app.current().unwrap().1, typed.current().unwrap().1);
}

#[path = "../../tests/common/keys.rs"]
mod keyscript;

/// Types a keystroke script.
fn type_script(app: &mut App, script: &str) {
    use keyscript::Key;
    for k in keyscript::parse(script) {
        let code = match k {
            Key::Char(c) => KeyCode::Char(c),
            Key::Enter => KeyCode::Enter,
            Key::Esc => KeyCode::Esc,
            Key::Tab => KeyCode::Tab,
            Key::Backspace => KeyCode::Backspace,
        };
        app.key(KeyEvent::new(code, KeyModifiers::NONE));
    }
}

#[test]
fn all_of_table3_by_keys_makes_table3s_scene() {
    let lines = table3(22);
    if lines.len() < 22 {
        return;
    }
    let script = include_str!("../../tests/keys/table3.keys");
    assert_eq!(keyscript::meant(script), 22);
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    type_script(&mut app, script);
    let made: Vec<&str> = app.accepted.iter().map(|a| a.text.as_str()).collect();
    assert_eq!(made.len(), 22, "{made:#?}\n{:?}", app.message);
    // Three are written as the views write them, each meaning what the paper's does: the EDIT without
    // its unchanged POSITION and SIZE, the USE without the MAP that pairs a joint with itself, the
    // RETARGET naming the motion by the model it moves.
    let differs = [2, 10, 11];
    for (k, (m, l)) in made.iter().zip(&lines).enumerate() {
        if !differs.contains(&k) {
            assert_eq!(m, l, "statement {}", k + 1);
        }
    }
    assert_eq!(made[2], "EDIT bed ORIENTATION (1, 0, 0, 1) OF Maggie_Bed SAVE AS Maggie_on_Bed");
    same_as_typed(&app, &db, &lines);
}

#[test]
fn section2_by_keys_makes_section2s_scenes() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/scripts/section2.ops");
    let Ok(text) = std::fs::read_to_string(path) else { return };
    let script = include_str!("../../tests/keys/section2.keys");
    assert_eq!(keyscript::meant(script), 5);
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    type_script(&mut app, script);
    let made: Vec<&str> = app.accepted.iter().map(|a| a.text.as_str()).collect();
    assert_eq!(made.len(), 5, "{made:#?}\n{:?}", app.message);
    let mut typed = App::new(&db, None);
    typed.run_text(&text);
    assert_eq!(typed.accepted.len(), 5, "{:?}", typed.message);
    let lines: Vec<&str> = typed.accepted.iter().map(|a| a.text.as_str()).collect();
    assert_eq!(&made[..3], &lines[..3]);
    for name in ["Andy_in_room", "Nancy"] {
        let scene = |a: &App| match a.session.get(name) {
            Some(animdb::ops::session::Value::Graph(g)) => g.clone(),
            _ => panic!("no {name}"),
        };
        same_poses(&scene(&app), &scene(&typed));
    }
}

/// The preview pane's part of a 160 × 48 screen.
fn preview_of(app: &mut App) -> String {
    let s = screen(app, 160, 48);
    s.lines().take(38).map(|l| l.chars().skip(88).collect::<String>()).collect::<Vec<_>>().join("\n")
}

#[test]
fn every_editing_view_previews_a_change_before_enter_and_esc_puts_it_back() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    // Each: the keys that open the view on something, and a change to it.
    let cases: [(&str, &str, &str, &str); 5] = [
        ("Model Metadata", "Dog_kicking", "2/dog\n\n", "jsll"),
        ("Motion Adjustment", "Dog_kicking", "2/kicking\n\n", "jsll"),
        ("Timeline", "Dog_kicking", "5/kicking\n", "slllP"),
        ("Retarget", "Dog_kicking", "2/kicking\n6tnothing\n", "jsllll"),
        // Her sitting mirrored: her left leg does what her right did.
        ("Motion Mapping", "Maggie_on_sofa", "2/sitting\nysit\n7osit\ntMaggie_on_sofa.Maggie\n", "M"),
    ];
    for (view, scene, open, change) in cases {
        let mut app = App::new(&db, None);
        app.run_text(&format!("OPEN {scene}"));
        app.time = 0.5;
        keys(&mut app, open);
        app.message = None;
        let before = preview_of(&mut app);
        let pending_before = app.pending.as_ref().map(|p| p.text());
        keys(&mut app, change);
        let p = app.pending.clone().unwrap_or_else(|| panic!("{view}: nothing pending"));
        assert!(p.outcome.is_ok(), "{view}: {p:?}");
        assert_ne!(Some(p.text()), pending_before, "{view}: the change is a statement");
        assert_ne!(preview_of(&mut app), before, "{view}: the preview shows the change before Enter");
        keys(&mut app, "\u{1b}");
        app.message = None;
        assert_eq!(preview_of(&mut app), before, "{view}: Esc puts it back exactly");
        assert_eq!(app.pending.as_ref().map(|p| p.text()), pending_before, "{view}");
    }
}

#[test]
fn each_editing_view_with_a_failing_statement() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    // What each view is asked that cannot be: the error is shown where the statement is pending.
    let cases: [(&str, &str); 5] = [
        // The bed of a scene that two undos take away, moved all the same.
        ("metadata", ":NEW SCENE Room; INSERT bed TO Room PARENT ROOT\n2/bed\n\njluu"),
        // A dog's kick on the bed, which has no joints to move.
        ("timeline", "2/kicking\nykick\n5okick\n/sofa\nU"),
        // A ball's fall retargeted: the ball has no limb to reach with.
        ("retarget", "2cTennis\n/falling\n6tcourt\nl"),
        // A kick mapped onto a model without a skeleton.
        ("mapping", "2/kicking\nykick\n7okick\ntMaggie_on_sofa.sofa\n"),
        // A motion cropped to nothing: the value is refused, the field kept.
        ("adjust", "2/kicking\n\n=\u{8}\u{8}\u{8}0\n"),
    ];
    for (view, keys_) in cases {
        let mut app = App::new(&db, None);
        app.run_text("OPEN Maggie_on_sofa; INSERT Dog_kicking TO Maggie_on_sofa PARENT ROOT");
        for c in keys_.chars() {
            let code = match c {
                '\n' => KeyCode::Enter,
                '\u{8}' => KeyCode::Backspace,
                c => KeyCode::Char(c),
            };
            app.key(KeyEvent::new(code, KeyModifiers::NONE));
        }
        let failing =
            app.pending.as_ref().is_some_and(|p| p.outcome.is_err()) || app.message.as_ref().is_some_and(|(_, e)| *e);
        let s = screen(&mut app, 160, 48);
        assert!(failing || s.contains("error"), "{view}: nothing failed:\n{s}");
        insta::assert_snapshot!(format!("failing_{view}_160x48"), s);
    }
}

#[test]
fn names_that_would_act_on_the_terminal_are_drawn_inert() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let file = dir.path().join("evil.wrl");
    std::fs::write(
        &file,
        "#VRML V2.0 utf8\nWorldInfo { title \"t\u{1b}]0;owned\u{7}\" }\nDEF A\u{9b}2Jred Transform { children [ DEF B\u{202e}gnp Shape { geometry Box {} } ] }\n",
    )
    .unwrap();
    let mut app = App::new(&db, None);
    app.run_text(&format!("OPEN FILE '{}' SAVE AS evil", file.display()));
    for tab in [Tab::SceneGraph, Tab::Vrml, Tab::Metadata] {
        app.tab = tab;
        app.update_pending();
        let mut t = Terminal::new(TestBackend::new(160, 48)).unwrap();
        t.draw(|f| {
            super::draw::draw(f, &mut app);
        })
        .unwrap();
        let buf = t.backend().buffer();
        let raw: Vec<&str> =
            buf.content.iter().map(|c| c.symbol()).filter(|s| s.chars().any(animdb::text::is_active)).collect();
        assert!(raw.is_empty(), "{tab:?}: {raw:?}");
    }
    app.tab = Tab::Vrml;
    assert!(screen(&mut app, 160, 48).contains("t\\u{1b}]0;owned\\u{7}"), "shown, visibly");
    app.tab = Tab::SceneGraph;
    assert!(screen(&mut app, 160, 48).contains("A\\u{9b}2Jred"), "a DEF name too");
}

#[test]
fn a_change_another_process_makes_shows_in_the_views() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    assert!(!app.watch_database(), "the first look sees nothing new");
    assert!(!app.watch_database());
    // Another connection, as another animdb would have, stores a model.
    let mut other = animdb::db::SqliteStore::open(&dir.path().join("t.db"), false).unwrap();
    let file = dir.path().join("crate.wrl");
    std::fs::write(&file, "#VRML V2.0 utf8\nDEF Crate Transform { children Shape { geometry Box {} } }\n").unwrap();
    animdb::db::import::import_file(&mut other, &file, &Default::default()).unwrap();
    assert!(app.watch_database(), "the commit is seen");
    assert!(app.query.hits.iter().any(|h| h.object.name == "Crate"), "the Query view shows it");
    // The Database view reads the library again when it is next shown.
    app.tab = Tab::Database;
    assert!(screen(&mut app, 160, 48).contains("Crate"), "the Database view shows it");
    assert!(app.query.hits.iter().any(|h| h.object.name == "Crate"), "so does the Query view");
    // The application's own writes are its own: nothing to notice.
    keys(&mut app, "9emood=cosy\n");
    assert!(!app.watch_database());
}

#[test]
fn the_theme_colours_the_preview() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    app.run_text("OPEN Dog_kicking");
    let dark = frame(&mut app);
    app.theme = animdb::theme::Theme::builtin("light").unwrap();
    let light = frame(&mut app);
    assert_ne!(dark, light, "the same picture in the other theme's inks");
}

#[test]
fn a_second_enter_does_not_put_the_same_result_in_twice() {
    let dir = tempfile::tempdir().unwrap();
    let db = store(&dir);
    let mut app = App::new(&db, None);
    keys(&mut app, ":OPEN Bedroom\n");
    keys(&mut app, "1\nhuman\n");
    let andy = app.query.hits.iter().position(|h| h.object.name == "Andy").expect("Andy is found");
    for _ in 0..(super::views::query::QueryView::fields() - 1 + andy) {
        keys(&mut app, "j");
    }
    assert_eq!(
        app.pending.as_ref().map(|p| p.text()),
        Some("INSERT Andy TO Bedroom PARENT ROOT".into()),
        "cursor {} of {} hits, {:?}",
        app.query.cursor,
        app.query.hits.len(),
        app.message
    );
    keys(&mut app, "\n");
    assert!(app.pending.is_none(), "after the accept the INSERT is still pending: {:?}", app.pending.map(|p| p.text()));
    keys(&mut app, "\n");
    let texts: Vec<String> = app.accepted.iter().map(|a| a.text.clone()).collect();
    assert_eq!(texts, ["OPEN Bedroom", "INSERT Andy TO Bedroom PARENT ROOT"], "Enter twice");
    // Moving on and back stages it again, for a second Andy on purpose.
    let at = app.query.cursor;
    keys(&mut app, "jk");
    assert_eq!(app.query.cursor, at);
    assert_eq!(
        app.pending.as_ref().map(|p| p.text()),
        Some("INSERT Andy TO Bedroom PARENT ROOT".into()),
        "{:?} {:?}",
        app.query.selected().map(|h| h.object.name.clone()),
        app.message
    );
}
