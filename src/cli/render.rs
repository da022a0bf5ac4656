//! `render`: the wireframe preview of a file or a database object, as PNG, sixel, braille or half blocks.

use super::out::tell;
use std::io::{IsTerminal, Write};
use std::path::Path;
use std::process::ExitCode;

use animdb::render::camera::{Camera, Projection, parse_view};
use animdb::render::cells::ColorDepth;
use animdb::render::sixel::SixelOptions;
use animdb::render::wire::Ink;
use animdb::render::{Layers, Preview, cells, playback, sixel};
use animdb::scene::bounds::Bounds;
use animdb::scene::eval::EvalOptions;
use animdb::scene::{NodeId, Scene, edit, motion};
use animdb::theme::Theme;

use super::db::DbArgs;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Output {
    Png,
    Sixel,
    Braille,
    Halfblocks,
}

pub struct RenderArgs<'a> {
    pub source: &'a str,
    pub db: &'a DbArgs,
    pub time: f64,
    pub size: Option<&'a str>,
    pub camera: &'a str,
    pub ortho: bool,
    pub frames: Option<usize>,
    pub fps: f64,
    /// `None`: sixel where the terminal draws it, else braille.
    pub output: Option<Output>,
    pub file: Option<&'a Path>,
    pub theme: Option<&'a str>,
    pub transparent: bool,
    pub color: Option<&'a str>,
    pub select: Option<&'a str>,
    pub motion: Option<&'a str>,
    pub bare: bool,
    pub fit_selection: bool,
    pub ghost: Option<&'a str>,
    pub targets: &'a [String],
    pub trail: Option<&'a str>,
    pub json: bool,
}

fn scene_of(source: &str, db: &DbArgs) -> Result<Scene, String> {
    super::source::read(source, db).map(|p| p.scene)
}

/// The one node called `name` (a DEF name or a joint's name).
fn unique_node(scene: &Scene, name: &str, option: &str) -> Result<NodeId, String> {
    match edit::find_all(scene, None, name).as_slice() {
        [id] => Ok(*id),
        [] => {
            let mut names: Vec<&str> = scene.def_index().into_keys().collect();
            names.sort();
            let hint = animdb::vrml::error::suggest(name, names.iter().copied())
                .map(|s| format!("; did you mean {s}?"))
                .unwrap_or_default();
            Err(format!("error: {option}: no node named {name}{hint}"))
        }
        many => Err(format!("error: {option}: {} nodes are named {name}", many.len())),
    }
}

/// A built-in theme by name, or a theme file (partial: it names the keys it changes).
pub fn theme(arg: Option<&str>) -> Result<Theme, String> {
    match arg {
        None => Ok(Theme::default()),
        Some(t) if t.ends_with(".toml") || Path::new(t).is_file() => {
            let text = std::fs::read_to_string(t).map_err(|e| format!("error: cannot read {t}: {e}"))?;
            Theme::from_toml(&text, t).map_err(|e| e.to_string())
        }
        Some(name) => Theme::builtin(name).map_err(|e| e.to_string()),
    }
}

/// `WxH`.
fn size(arg: Option<&str>, default: (u32, u32)) -> Result<(u32, u32), String> {
    let Some(s) = arg else { return Ok(default) };
    let bad = || format!("error: --size {s}: expected WIDTHxHEIGHT, e.g. 640x480");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h): (u32, u32) = (w.trim().parse().map_err(|_| bad())?, h.trim().parse().map_err(|_| bad())?);
    let max = animdb::render::MAX_SIDE;
    if w == 0 || h == 0 || w > max || h > max {
        return Err(format!("error: --size {s}: each side from 1 to {max}"));
    }
    Ok((w, h))
}

fn union(a: Option<Bounds>, b: Option<Bounds>) -> Option<Bounds> {
    match (a, b) {
        (Some(a), Some(b)) => Some(Bounds { min: a.min.inf(&b.min), max: a.max.sup(&b.max) }),
        (a, b) => a.or(b),
    }
}

pub fn render(a: RenderArgs) -> Result<ExitCode, String> {
    // The report is of a file: a picture on standard output leaves no room for it.
    if a.json && (a.output != Some(Output::Png) || a.file == Some(Path::new("-"))) {
        return Err("error: --json reports the PNG written with -o FILE; give -o a file".into());
    }
    if !a.time.is_finite() {
        return Err(format!("error: --time {}: expected a number of seconds", a.time));
    }
    let scene = scene_of(a.source, a.db)?;
    let theme = theme(a.theme)?;
    let (yaw, pitch) = parse_view(a.camera).map_err(|e| format!("error: --camera {e}"))?;
    let mut layers = if a.bare { Layers::default() } else { Layers::standard() };
    if let Some(name) = a.motion {
        let all = motion::motions(&scene);
        let m = motion::find_motion(&all, &scene, name).ok_or_else(|| {
            let hint = animdb::vrml::error::suggest(name, all.iter().map(|m| m.name.as_str()))
                .map(|s| format!("; did you mean {s}?"))
                .unwrap_or_default();
            format!("error: no motion named {name}{hint}")
        })?;
        layers.clocks = EvalOptions { solo: Some(m.sensor), context: None };
    }
    if let Some(name) = a.select {
        layers.selected = Some(unique_node(&scene, name, "--select")?);
    }
    for t in a.targets {
        let v: Vec<f64> = t
            .split(',')
            .map(|x| x.trim().parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| format!("error: --target {t}: expected X,Y,Z in metres"))?;
        let [x, y, z] = v.as_slice() else { return Err(format!("error: --target {t}: expected X,Y,Z in metres")) };
        layers.targets.push(animdb::scene::math::Vec3::new(*x, *y, *z));
    }
    // The ghost's scene lives as long as this command; its wire is taken at the frame's time below.
    let ghost_scene = a.ghost.map(|g| scene_of(g, a.db)).transpose()?;
    let times = match a.frames {
        None | Some(0) => vec![a.time],
        Some(n) => {
            let (start, end) = playback::span(&scene, &layers.clocks).unwrap_or((a.time, a.time));
            playback::spread(start, end, n)
        }
    };
    let mut preview = Preview::new(&scene, &theme.preview);
    preview.style.solid = !a.transparent;
    let ghost = ghost_scene.as_ref().map(|g| Preview::new(g, &theme.preview));
    if let Some(name) = a.trail {
        // The path over the whole of what plays, in the target's ink; the ghost's in its own.
        let (start, end) = playback::span(&scene, &layers.clocks).unwrap_or((a.time, a.time));
        let samples = playback::spread(start, end, 120);
        let node = unique_node(&scene, name, "--trail")?;
        layers.trails.push((preview.path_of(node, &samples, &layers.clocks), Ink::Target));
        if let (Some(g), Some(gs)) = (&ghost, &ghost_scene) {
            let gnode = unique_node(gs, name, "--trail (in the ghost)")?;
            layers.trails.push((g.path_of(gnode, &samples, &layers.clocks), Ink::Ghost));
        }
    }
    // What frame t draws besides the scene; `extent` sizes the grid.
    let layers_at = |t: f64, extent: Option<Bounds>| -> Layers {
        let mut l = layers.clone();
        l.extent = extent;
        l.ghost = ghost.as_ref().map(|g| g.scene_wire(t, &Layers { clocks: layers.clocks, ..Layers::default() }));
        l
    };
    let mut terminal = Terminal::of_stdout();
    let output = match a.output {
        Some(o) => o,
        None => {
            if !std::io::stdout().is_terminal() {
                return Err(
                    "error: standard output is no terminal: choose -o FILE.png, --sixel, --braille or --halfblocks"
                        .into(),
                );
            }
            terminal.ask()
        }
    };
    // Pixels for pictures; character cells for text, each cell two by four pixels (braille) or one by two.
    let (w, h) = match output {
        Output::Png => size(a.size, (640, 480))?,
        Output::Sixel => size(a.size, terminal.pixels.unwrap_or((640, 480)))?,
        Output::Braille => size(a.size, terminal.cells).map(|(w, h)| (w * 2, h * 4))?,
        Output::Halfblocks => size(a.size, terminal.cells).map(|(w, h)| (w, h * 2))?,
    };
    if w > animdb::render::MAX_SIDE || h > animdb::render::MAX_SIDE {
        return Err(format!("error: --size: {w}x{h} pixels is more than {} a side", animdb::render::MAX_SIDE));
    }
    // One camera for every frame, fitted to all of them, so that the view does not jump.
    let bounds = if a.fit_selection {
        if layers.selected.is_none() {
            return Err("error: --fit-selection needs --select NODE".into());
        }
        times.iter().map(|t| preview.selection_bounds(*t, &layers)).fold(None, union)
    } else {
        let ghosts = times.iter().map(|t| layers_at(*t, None).ghost.and_then(|g| g.bounds()));
        let trails = layers.trails.iter().map(|(path, _)| {
            let mut w = animdb::render::wire::Wire::default();
            path.windows(2).for_each(|p| w.line(p[0], p[1], Ink::Target));
            w.bounds()
        });
        // The scene's things, leaving out one that stands apart on its own (a kicked ball far away).
        let scene_box = animdb::render::framing::framed(&scene, &times)
            .or_else(|| times.iter().map(|t| preview.bounds(*t, &layers)).fold(None, union));
        std::iter::once(scene_box).chain(ghosts).chain(trails).fold(None, union)
    };
    let mut camera = Camera { yaw, pitch, ..Camera::default() };
    if a.ortho {
        camera.projection = Projection::Orthographic { height: 2.0 };
    }
    if let Some(b) = &bounds {
        camera.fit(b);
    }

    let stdout = std::io::stdout();
    let live = stdout.is_terminal();
    let mut out = stdout.lock();
    let write = |out: &mut std::io::StdoutLock, bytes: &[u8]| -> Result<(), String> {
        out.write_all(bytes).unwrap_or_else(|e| super::out::fail("standard output", e));
        Ok(())
    };
    match output {
        Output::Png => {
            let path = a.file.ok_or("error: -o needs a file name")?;
            // Each frame drawn as it is written: a long animation never all in memory.
            let bar = (times.len() > 1).then(|| super::progress::bar(times.len(), "frames"));
            let pictures = times.iter().map(|t| {
                let frame = preview.pixmap(*t, &camera, &layers_at(*t, bounds), w, h);
                if let Some(b) = &bar {
                    b.inc(1);
                }
                Ok(frame)
            });
            let encode = |to: &mut dyn std::io::Write, pictures| {
                animdb::render::png::encode_to(to, (w, h), times.len(), a.fps, pictures)
            };
            if path == Path::new("-") {
                encode(&mut super::out::Failing(&mut out), pictures).map_err(|e| format!("error: {e}"))?;
                return Ok(ExitCode::SUCCESS);
            }
            let mut failed = None;
            animdb::ops::journal::write_atomically_with(path, |f| {
                encode(f, pictures).map_err(|e| {
                    failed = Some(e.clone());
                    std::io::Error::other(e)
                })
            })
            .map_err(|e| {
                let said = failed.map(|f| animdb::ops::journal::explained(std::io::Error::other(f)).to_string());
                format!("error: cannot write {}: {}", path.display(), said.unwrap_or(e.to_string()))
            })?;
            if let Some(b) = bar {
                b.finish_and_clear();
            }
            // What the file holds, read back from it.
            let got = animdb::render::png::written(path)
                .map_err(|e| format!("error: {} does not read back as PNG: {e}", path.display()))?;
            if a.json {
                #[derive(serde::Serialize)]
                struct Drawn<'a> {
                    file: String,
                    #[serde(flatten)]
                    png: animdb::render::png::Written,
                    bytes: u64,
                    /// The scene times drawn, in seconds.
                    times: &'a [f64],
                }
                let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
                return super::json::print(&Drawn { file: path.display().to_string(), png: got, bytes, times: &times });
            }
            let what = match got.frames {
                1 => format!("t = {} s", times[0]),
                n => format!("{n} frames"),
            };
            tell!("wrote {} ({}x{}, {what})", path.display(), got.width, got.height);
        }
        Output::Sixel => {
            let opts = SixelOptions { transparent: a.transparent, tmux: std::env::var_os("TMUX").is_some() };
            if times.len() == 1 {
                let img = preview.indexed(times[0], &camera, &layers_at(times[0], bounds), w, h);
                write(&mut out, &sixel::encode(&img, opts))?;
                write(&mut out, b"\n")?;
                return Ok(ExitCode::SUCCESS);
            }
            // Room for the frames is made first (the screen scrolls now if it must, never under a
            // frame), then each is drawn there with the cursor put back, and the cursor goes below.
            let rows = h.div_ceil(terminal.cell_height);
            write(&mut out, format!("{}\x1b[{rows}A", "\n".repeat(rows as usize)).as_bytes())?;
            let playing = live.then(|| Playing::start(&mut out));
            for (k, t) in times.iter().enumerate() {
                let img = preview.indexed(*t, &camera, &layers_at(*t, bounds), w, h);
                write(&mut out, &[b"\x1b7".as_slice(), &sixel::encode(&img, opts), b"\x1b8"].concat())?;
                pace(&mut out, live && k + 1 < times.len(), a.fps);
                if playing.as_ref().is_some_and(Playing::stopped) {
                    break;
                }
            }
            write(&mut out, format!("\x1b[{rows}B\n").as_bytes())?;
            if let Some(p) = playing {
                return Ok(p.end(&mut out));
            }
        }
        Output::Braille | Output::Halfblocks => {
            let depth = match a.color {
                Some("truecolor") => ColorDepth::TrueColor,
                Some("256") => ColorDepth::Xterm256,
                Some(_) => ColorDepth::None,
                None => ColorDepth::from_env(
                    std::env::var("NO_COLOR").ok().as_deref(),
                    std::env::var("COLORTERM").ok().as_deref(),
                ),
            };
            let playing = (live && times.len() > 1).then(|| Playing::start(&mut out));
            for (k, t) in times.iter().enumerate() {
                let img = preview.indexed(*t, &camera, &layers_at(*t, bounds), w, h);
                let c = match output {
                    Output::Braille => cells::braille(&img, !a.transparent),
                    // Without colour a half block tells nothing by its colours: drawn by ink.
                    _ if depth == ColorDepth::None => cells::halfblocks_mono(&img),
                    _ => cells::halfblocks(&img, !a.transparent),
                };
                write(&mut out, c.ansi_in(depth).as_bytes())?;
                let last = k + 1 == times.len();
                if !last {
                    pace(&mut out, live, a.fps);
                    if playing.as_ref().is_some_and(Playing::stopped) {
                        break;
                    }
                    // Back up over this frame for the next one.
                    write(&mut out, format!("\x1b[{}A", c.height).as_bytes())?;
                }
            }
            if let Some(p) = playing {
                return Ok(p.end(&mut out));
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Frames playing on a terminal: the cursor hidden while they play (it would blink over the picture)
/// and shown again when they end, Ctrl-C included. The signal is taken as a request to stop between
/// frames rather than the end of the program, so no frame is left half written and the cursor always
/// comes back.
struct Playing {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    handlers: Vec<signal_hook::SigId>,
}

impl Playing {
    fn start(out: &mut std::io::StdoutLock) -> Playing {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let handlers = [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM]
            .into_iter()
            .filter_map(|sig| signal_hook::flag::register(sig, stop.clone()).ok())
            .collect();
        let _ = out.write_all(b"\x1b[?25l");
        Playing { stop, handlers }
    }

    fn stopped(&self) -> bool {
        self.stop.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The cursor back; the status of a program stopped by Ctrl-C (130) when it was.
    fn end(self, out: &mut std::io::StdoutLock) -> ExitCode {
        let stopped = self.stopped();
        drop(self);
        let _ = out.flush();
        if stopped { ExitCode::from(130) } else { ExitCode::SUCCESS }
    }
}

impl Drop for Playing {
    fn drop(&mut self) {
        for id in self.handlers.drain(..) {
            signal_hook::low_level::unregister(id);
        }
        // An error on the way out (a closed terminal) still gives the cursor back.
        let _ = std::io::stdout().write_all(b"\x1b[?25h");
    }
}

/// What the terminal on standard output is: its size in cells, and in pixels when it says.
struct Terminal {
    cells: (u32, u32),
    pixels: Option<(u32, u32)>,
    /// Pixels a text row is tall (a small guess when the terminal does not say: it makes more room
    /// than needed, never less).
    cell_height: u32,
}

impl Terminal {
    /// Asks the terminal whether it draws sixel, and its cell size when the window size left it out:
    /// sixel if it says so, braille if it does not or does not answer in half a second.
    fn ask(&mut self) -> Output {
        use animdb::render::terminal as t;
        let answer = crate::tty::ask(&[t::ASK_CELL_SIZE, t::ASK_ATTRIBUTES].concat(), t::attributes_complete);
        if let Some((cw, ch)) = t::cell_size(&answer) {
            self.cell_height = ch as u32;
            if self.pixels.is_none() {
                // `cells` leaves the last row out; the height keeps clear of it.
                let rows = self.cells.1 as u16 + 1;
                self.pixels = Some((self.cells.0 * cw as u32, sixel::max_height(0, rows, ch).max(6)));
            }
        }
        if t::has_sixel(&answer) { Output::Sixel } else { Output::Braille }
    }

    fn of_stdout() -> Terminal {
        let ws = std::io::stdout().is_terminal().then(crossterm::terminal::window_size).and_then(Result::ok);
        let Some(ws) = ws.filter(|w| w.rows > 1 && w.columns > 0) else {
            return Terminal { cells: (80, 24), pixels: None, cell_height: 8 };
        };
        // The last row stays free: a picture reaching it would scroll the screen.
        let rows = ws.rows as u32 - 1;
        let cell_height = if ws.height > 0 { (ws.height as u32 / ws.rows as u32).max(1) } else { 8 };
        let pixels = (ws.width > 0 && ws.height > 0)
            .then(|| (ws.width as u32, sixel::max_height(0, ws.rows, cell_height as u16).max(6)));
        Terminal { cells: (ws.columns as u32, rows), pixels, cell_height }
    }
}

/// On a terminal, frames are shown at their rate; into a file or a pipe they are written at once.
fn pace(out: &mut std::io::StdoutLock, live: bool, fps: f64) {
    if live {
        let _ = out.flush();
        std::thread::sleep(std::time::Duration::from_secs_f64(1.0 / fps.clamp(0.5, 120.0)));
    }
}
