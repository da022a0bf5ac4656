//! `animdb doctor`: what animdb finds about the terminal, the database and the configuration, and what
//! it will do with them; for a user whose preview looks wrong, or a bug report.

use std::io::IsTerminal;
use std::process::ExitCode;

use super::db::DbArgs;
use super::out::say;

/// What doctor found, by section, in the order found: printed as text, or as one JSON object of
/// objects (`doctor --json`).
#[derive(Default)]
struct Report {
    sections: Vec<(&'static str, Vec<(&'static str, String)>)>,
}

impl Report {
    fn section(&mut self, name: &'static str) {
        self.sections.push((name, Vec::new()));
    }

    fn item(&mut self, key: &'static str, value: impl Into<String>) {
        if let Some((_, items)) = self.sections.last_mut() {
            items.push((key, value.into()));
        }
    }

    fn print(&self, as_json: bool) -> Result<ExitCode, String> {
        if as_json {
            let object: serde_json::Map<String, serde_json::Value> = self
                .sections
                .iter()
                .map(|(name, items)| {
                    let inner =
                        items.iter().map(|(k, v)| (k.to_string(), serde_json::Value::String(v.clone()))).collect();
                    (name.to_string(), serde_json::Value::Object(inner))
                })
                .collect();
            return super::json::print(&object);
        }
        for (name, items) in &self.sections {
            say!("{name}");
            for (k, v) in items {
                match *k {
                    "note" => say!("  ({v})"),
                    _ => say!("  {k:<16} {v}"),
                }
            }
        }
        Ok(ExitCode::SUCCESS)
    }
}

fn env(name: &str) -> String {
    match std::env::var(name) {
        Ok(v) if !v.is_empty() => v,
        Ok(_) => "(empty)".into(),
        Err(_) => "(not set)".into(),
    }
}

pub fn doctor(args: &DbArgs, as_json: bool) -> Result<ExitCode, String> {
    let mut r = Report::default();
    r.section("terminal");
    for v in ["TERM", "COLORTERM", "NO_COLOR", "ANIMDB_PREVIEW"] {
        r.item(v, env(v));
    }
    let tmux = std::env::var_os("TMUX").is_some();
    let passthrough = tmux
        .then(|| std::process::Command::new("tmux").args(["show", "-gv", "allow-passthrough"]).output().ok())
        .flatten()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string());
    r.item(
        "tmux",
        match (tmux, passthrough) {
            (false, _) => "no".to_string(),
            (true, Some(p)) if !p.is_empty() => format!("yes (allow-passthrough {p})"),
            (true, _) => "yes".to_string(),
        },
    );
    let ssh = std::env::var("SSH_CONNECTION").ok().map(|c| format!("yes ({c})")).unwrap_or_else(|| "no".into());
    r.item("ssh", ssh);
    // The terminal is asked only where it will answer on the screen, never into a pipe or --json.
    if std::io::stdout().is_terminal() && !as_json {
        use animdb::render::terminal as t;
        let answer = crate::tty::ask(&[t::ASK_CELL_SIZE, t::ASK_ATTRIBUTES].concat(), t::attributes_complete);
        r.item(
            "answer",
            if answer.is_empty() {
                "none within half a second".into()
            } else {
                String::from_utf8_lossy(&answer).into_owned()
            },
        );
        r.item("sixel", if t::has_sixel(&answer) { "yes" } else { "no" });
        let size = crossterm::terminal::window_size().ok();
        let from_window = size
            .as_ref()
            .filter(|w| w.columns > 0 && w.width > 0)
            .map(|w| (w.width / w.columns, w.height / w.rows.max(1)));
        match t::cell_size(&answer).or(from_window) {
            Some((w, h)) => r.item("cell", format!("{w} × {h} pixels")),
            None => r.item("cell", "size not told"),
        }
        if let Some(w) = size {
            r.item("size", format!("{} × {} cells", w.columns, w.rows));
        }
        let preview = match crate::tui::graphics::Graphics::detect() {
            crate::tui::graphics::Graphics::Sixel { .. } => "sixel",
            crate::tui::graphics::Graphics::Braille => "braille",
        };
        r.item("preview", preview);
    } else {
        r.item("note", "standard output is not a terminal: no probe; the application's preview would be braille");
    }
    r.section("database");
    let location = super::db::location(args);
    if animdb::db::postgres::is_url(&location) {
        server_library(&mut r, &location);
    } else {
        file_library(&mut r, std::path::Path::new(&location));
    }
    configuration(&mut r);
    r.print(as_json)
}

/// A library on a PostgreSQL server: where, whether it answers, its schema and contents.
fn server_library(r: &mut Report, url: &str) {
    r.item("server", animdb::db::postgres::shown(url));
    match animdb::db::postgres::PgStore::open(url) {
        Ok(s) => {
            let version = s.schema_version().map(|v| v.to_string()).unwrap_or_else(|e| e.to_string());
            r.item(
                "schema",
                format!("version {version} (this animdb knows up to {})", animdb::db::postgres::latest_version()),
            );
            let objects =
                animdb::db::Store::list(&s, None).map(|l| l.len().to_string()).unwrap_or_else(|e| e.to_string());
            r.item("objects", objects);
        }
        Err(e) => r.item("note", e.to_string()),
    }
}

fn file_library(r: &mut Report, path: &std::path::Path) {
    r.item("path", path.display().to_string());
    match std::fs::metadata(path) {
        Ok(m) => {
            r.item("size", format!("{} bytes", m.len()));
            match animdb::db::schema::open_for_reading(path) {
                Ok(c) => {
                    r.item(
                        "access",
                        if !animdb::db::schema::read_only_file(path) {
                            "read and write"
                        } else {
                            "read only (you may not write the file or its folder)"
                        },
                    );
                    let version: i64 = c.query_row("PRAGMA user_version", [], |r| r.get(0)).unwrap_or(-1);
                    r.item(
                        "schema",
                        format!("version {version} (this animdb knows up to {})", animdb::db::schema::latest_version()),
                    );
                    let check: String =
                        c.query_row("PRAGMA quick_check", [], |r| r.get(0)).unwrap_or_else(|e| e.to_string());
                    r.item("integrity", check);
                    let objects: i64 =
                        c.query_row("SELECT count(*) FROM object WHERE latest = 1", [], |r| r.get(0)).unwrap_or(-1);
                    r.item("objects", objects.to_string());
                }
                Err(e) => r.item("note", format!("cannot be read: {e}")),
            }
        }
        Err(_) => r.item("note", "not made yet: the first run makes it and stores the sample library"),
    }
}

fn configuration(r: &mut Report) {
    r.section("configuration");
    let config = directories::ProjectDirs::from("", "", "animdb").map(|d| d.config_dir().to_path_buf());
    match &config {
        Some(dir) => {
            r.item("directory", dir.display().to_string());
            let keys = dir.join("keys.toml");
            let read = std::fs::read_to_string(&keys).ok();
            r.item(
                "keymap",
                match read {
                    None => "the default keys (no keys.toml)".to_string(),
                    Some(text) => match crate::tui::keymap::Keymap::from_toml(&text, &keys.display().to_string()) {
                        Ok(_) => format!("{} (read)", keys.display()),
                        Err(e) => e.render(animdb::diagnostic::Form::Line),
                    },
                },
            );
        }
        None => r.item("note", "no configuration directory on this system"),
    }
    let user_theme = config.as_ref().map(|d| d.join("theme.toml")).filter(|p| p.exists());
    r.item(
        "theme",
        match &user_theme {
            None => format!("{} (the default; no theme.toml)", animdb::theme::Theme::default().name),
            Some(p) => match super::render::theme(Some(&p.display().to_string())) {
                Ok(t) => format!("{} ({} read)", t.name, p.display()),
                Err(e) => e,
            },
        },
    );
    let depth = animdb::render::cells::ColorDepth::from_env(
        std::env::var("NO_COLOR").ok().as_deref(),
        std::env::var("COLORTERM").ok().as_deref(),
    );
    r.item(
        "colours",
        match depth {
            animdb::render::cells::ColorDepth::TrueColor => "24-bit (COLORTERM)",
            animdb::render::cells::ColorDepth::Xterm256 => "xterm's 256 (COLORTERM does not say truecolor)",
            animdb::render::cells::ColorDepth::None => "none (NO_COLOR)",
        },
    );
}
