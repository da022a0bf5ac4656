//! The terminal application (ratatui on crossterm): one state ([`app::App`]), commands from keys
//! ([`commands`], the one list that the status bar, the help and the key lookup read), an update
//! function ([`app::App::key`]), and a draw function a view ([`draw`]). It draws only when something
//! changed or while playing, so an idle application uses no CPU. Everything a user does to a scene is a
//! statement of the language, run by the engine's session and journal.

pub mod app;
pub mod commands;
pub mod draw;
mod edit;
pub mod graphics;
pub mod keymap;
mod picker;
pub mod preview;
mod style;
mod typed;
mod views;
pub mod worker;

use std::cell::RefCell;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crossterm::event::{self, Event, KeyEventKind};

use animdb::db::library::Library;

/// How often an idle application looks whether another process changed the library.
const WATCH: Duration = Duration::from_secs(2);

/// Frames a second while playing.
const FPS: f64 = 24.0;

/// Runs the application on `store` until the user quits, opening `scene` first if given.
pub fn run(
    store: Library,
    scene: Option<String>,
    history: Option<PathBuf>,
    keymap: keymap::Keymap,
    theme: animdb::theme::Theme,
) -> Result<(), String> {
    let store = RefCell::new(store);
    let mut app = app::App::new(&store, history);
    app.keymap = keymap;
    app.theme = theme;
    app.depth = animdb::render::cells::ColorDepth::from_env(
        std::env::var("NO_COLOR").ok().as_deref(),
        std::env::var("COLORTERM").ok().as_deref(),
    );
    let location = store.borrow().location();
    app.worker = Some(worker::Worker::start(location_of(&store.borrow())));
    app.keep_sessions(sessions_of(&location));
    if let Some(s) = scene.filter(|_| app.mode == app::Mode::Normal) {
        // A file is read into the session; anything else names a stored scene.
        let st = if std::path::Path::new(&s).is_file() {
            animdb::ops::ast::Statement::OpenFile { file: s, save_as: None }
        } else {
            animdb::ops::ast::Statement::Open {
                scene: animdb::ops::ast::Path(s.split('.').map(str::to_string).collect()),
                version: None,
            }
        };
        app.accept(st);
        app.tab = app::Tab::SceneGraph;
        // The Query view's QUERY was pending as it opened: the Scene Graph's is, now.
        app.update_pending();
    }
    // ratatui::init enters raw mode and the alternate screen, and restores the terminal on a panic
    // before the panic is printed.
    let mut terminal = ratatui::try_init().map_err(|e| {
        ratatui::restore();
        format!("error: cannot take the terminal: {e}")
    })?;
    // A program killed before it could leave the alternate screen leaves its last frame there; the diff
    // of the first frame would take it for blank.
    let _ = terminal.clear();
    // Asked once, in raw mode, before the loop reads keys: the answer must not be taken for keys.
    let (graphics, typed) = graphics::Graphics::detect_keeping_keys();
    app.graphics = graphics;
    for k in typed::keys(&typed) {
        app.key(k);
    }
    // Asked to stop (kill's SIGTERM), the application leaves the terminal as it found it and keeps
    // the session's log, so the next start offers it back. A closed terminal's SIGHUP keeps its
    // default, the end of the program: there is no terminal left to restore, and crossterm, reading
    // a terminal that is gone, would spin on its end of file and never come back to look at a flag.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let _ = signal_hook::flag::register(signal_hook::consts::SIGTERM, stop.clone());
    watch_for_hangup();
    let result = event_loop(&mut terminal, &mut app, &stop);
    ratatui::restore();
    if stop.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(
            "animdb: stopped by a signal; the session is kept, and the next animdb on this library offers it back"
                .into(),
        );
    }
    if result.is_ok() {
        app.end_session();
    }
    result
}

/// Ends the program when its terminal is gone (a dropped connection) even where SIGHUP does not end
/// it (`nohup`, a parent that ignores it): crossterm would read the end of file of a terminal that
/// is gone again and again, at full speed, for ever. A terminal hung up answers every request with
/// EIO. The session's log stays for the next start to offer back.
fn watch_for_hangup() {
    let _ = std::thread::Builder::new().name("hangup".into()).spawn(|| {
        loop {
            std::thread::sleep(Duration::from_secs(1));
            if rustix::termios::tcgetattr(std::io::stdin()).is_err() {
                std::process::exit(129);
            }
        }
    });
}

/// Where the worker opens the library again: a file by its path, a server by its URL (with the
/// password the user gave, which [`Library::location`] leaves out).
fn location_of(lib: &Library) -> String {
    match lib {
        Library::Sqlite(s) => s.path().display().to_string(),
        Library::Postgres(p) => p.full_url().to_string(),
    }
}

/// Where the sessions on the library at `location` are kept while they run: the user's own data
/// directory (each user of a shared library has their own), a folder named after the library's path
/// or URL, a log a session in it.
fn sessions_of(location: &str) -> animdb::ops::journal::Sessions {
    let shown = match std::fs::canonicalize(location) {
        Ok(p) => p.to_string_lossy().into_owned(),
        Err(_) => location.to_string(),
    };
    let name: String =
        shown.chars().map(|c| if c.is_alphanumeric() || c == '.' || c == '_' { c } else { '%' }).collect();
    let dir = directories::ProjectDirs::from("", "", "animdb").map(|d| d.data_dir().join("sessions"));
    let dir = dir.unwrap_or_else(|| PathBuf::from("."));
    animdb::ops::journal::Sessions { legacy: Some(dir.join(format!("{name}.log"))), dir: dir.join(name) }
}

fn event_loop(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut app::App,
    stop: &std::sync::atomic::AtomicBool,
) -> Result<(), String> {
    let frame = Duration::from_secs_f64(1.0 / FPS);
    let mut last = Instant::now();
    let mut overlay = graphics::Overlay::default();
    let mut last_watch = Instant::now();
    let mut pace = Pace::new(frame);
    app.watch_database();
    while !app.quit && !stop.load(std::sync::atomic::Ordering::Relaxed) {
        if app.dirty {
            let start = Instant::now();
            frame_out(terminal, app, &mut overlay).map_err(|e| format!("error: drawing: {e}"))?;
            pace.drawn(start.elapsed());
            app.dirty = false;
        }
        // Idle, the loop sleeps until a key; playing, it wakes for the next frame.
        // Busy (an import, a preview), it looks for a key before the next piece of work.
        let wait = if let Some(w) = app.wait_for_work() {
            w
        } else if app.playing {
            pace.every.saturating_sub(last.elapsed())
        } else {
            // Idle, it wakes now and then only to look whether another process changed the library.
            WATCH
        };
        if event::poll(wait).map_err(|e| format!("error: reading the terminal: {e}"))? {
            match event::read().map_err(|e| format!("error: reading the terminal: {e}"))? {
                Event::Key(k) if k.kind != KeyEventKind::Release => app.key(k),
                // The terminal cleared itself: the picture is sent again with the next frame.
                Event::Resize(..) => {
                    overlay.cleared();
                    app.dirty = true;
                }
                _ => {}
            }
        }
        app.step();
        if last_watch.elapsed() >= WATCH {
            app.watch_database();
            last_watch = Instant::now();
        }
        if app.playing && last.elapsed() >= pace.every {
            // The playhead follows the clock: a frame not drawn is a frame dropped, not one late.
            app.tick(last.elapsed().as_secs_f64());
            last = Instant::now();
        } else if !app.playing {
            last = Instant::now();
        }
    }
    Ok(())
}

/// How often playback draws. A frame's writing blocks once the terminal's side (a slow link, SSH)
/// has all it can hold; drawing again at once would keep that queue full, and a key's answer would
/// wait behind pictures. So the next frame waits twice as long as the last took to go out, and a
/// slow link is remembered for a while (the pace eases back a tenth a frame), since the writes that
/// follow a drained queue do not block and would say nothing: playback takes about half the link,
/// the queue drains between frames, and the frames the link cannot carry are dropped (the playhead
/// keeps the clock's time). What this cannot see is a queue beyond the terminal's device (SSH's
/// own buffers on a congested network).
struct Pace {
    frame: Duration,
    every: Duration,
}

impl Pace {
    fn new(frame: Duration) -> Pace {
        Pace { frame, every: frame }
    }

    fn drawn(&mut self, took: Duration) {
        // Not slower than a few frames a second, however slow the link: playback still shows motion.
        self.every = (took * 2).max(self.every.mul_f64(0.9)).clamp(self.frame, Duration::from_millis(500));
    }
}

/// Draws a frame: ratatui's diff of the cells, then the sixel picture over the cells it skipped. A
/// picture whose place changed leaves the old one on cells the diff believes blank: the screen is
/// cleared and drawn whole first.
fn frame_out(
    terminal: &mut ratatui::DefaultTerminal,
    app: &mut app::App,
    overlay: &mut graphics::Overlay,
) -> std::io::Result<()> {
    let mut at = None;
    terminal.draw(|f| at = draw::draw(f, app))?;
    if overlay.must_clear(at) {
        terminal.clear()?;
        overlay.cleared();
        terminal.draw(|f| at = draw::draw(f, app))?;
    }
    overlay.wanted(at);
    if let Some(at) = at
        && let Some(seq) = preview::sixel(app, at)
    {
        overlay.show(terminal.backend_mut(), at, seq)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests;
