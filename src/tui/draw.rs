//! Drawing: reads the state and writes back only how many rows each list showed (its page, for PageUp
//! and PageDown, which depends on the terminal's height). The frame (tabs, the focused view beside the
//! preview, the command pane, the status bar), one function a view, and the popups.

use ratatui::Frame;
use ratatui::layout::{Constraint, Direction, Layout, Rect};
use ratatui::style::{Modifier, Style};
use ratatui::text::{Line, Span};
use ratatui::widgets::{Block, Borders, Clear, List, ListItem, ListState, Paragraph, Tabs, Wrap};

use super::app::{App, Mode, Tab};
use super::commands::{self, COMMANDS, Command, Scope};

use super::style::{ACCENT, DIM, ERROR, ON_ACCENT, PENDING, WINDOW};

/// The smallest terminal the layout fits in.
pub const MIN: (u16, u16) = (60, 16);

/// Draws the whole frame; returns where the preview's sixel picture goes, when it is one.
pub fn draw(f: &mut Frame, app: &mut App) -> Option<Rect> {
    let area = f.area();
    if area.width < MIN.0 || area.height < MIN.1 {
        let msg = format!(
            "animdb needs a terminal of at least {}×{} (this one is {}×{})",
            MIN.0, MIN.1, area.width, area.height
        );
        f.render_widget(Paragraph::new(msg).wrap(Wrap { trim: true }), area);
        return None;
    }
    let pane_h = if area.height >= 40 { 9 } else { 5 };
    let rows = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Length(1), Constraint::Min(5), Constraint::Length(pane_h), Constraint::Length(1)])
        .split(area);
    tabs(f, app, rows[0]);
    // Wide: the view and the preview side by side; narrow and tall enough: the preview below the view;
    // else (or with the preview turned off) the view alone.
    let (view_area, preview_area) = if !app.show_preview {
        (rows[1], None)
    } else if area.width >= 120 {
        let cols = Layout::default()
            .direction(Direction::Horizontal)
            .constraints([Constraint::Percentage(55), Constraint::Percentage(45)])
            .split(rows[1]);
        (cols[0], Some(cols[1]))
    } else if rows[1].height >= 16 {
        let parts = Layout::default()
            .direction(Direction::Vertical)
            .constraints([Constraint::Percentage(55), Constraint::Percentage(45)])
            .split(rows[1]);
        (parts[0], Some(parts[1]))
    } else {
        (rows[1], None)
    };
    match app.tab {
        Tab::Query => query(f, app, view_area),
        Tab::SceneGraph => graph(f, app, view_area),
        Tab::Vrml => vrml(f, app, view_area),
        Tab::Database => database(f, app, view_area),
        Tab::Metadata => metadata(f, app, view_area),
        Tab::Adjust => adjust(f, app, view_area),
        Tab::Timeline => timeline(f, app, view_area),
        Tab::Retarget => retarget(f, app, view_area),
        Tab::Mapping => mapping(f, app, view_area),
    }
    let picture = preview_area.and_then(|p| super::preview::draw(f, app, p));
    command_pane(f, app, rows[2]);
    status(f, app, rows[3]);
    match &app.mode {
        Mode::Help(at) => help(f, app, area, *at),
        Mode::ConfirmRemove { kind, name, users } => {
            let held = if users.is_empty() {
                String::new()
            } else {
                format!(" It is in {users}: after this it stays only in their scene graphs.")
            };
            let text = format!("Remove {} {name}, every version, from the database?{held} y / n", kind.as_str());
            popup(f, area, "Remove?", &text)
        }
        Mode::Pick(p) => picker(f, area, p),
        Mode::ConfirmSave { name, version, offered, motions } => {
            let also = if motions.is_empty() {
                String::new()
            } else {
                format!(" Its motions {motions} go in as their next versions too, where changed.")
            };
            let text = format!(
                "{name} is a scene of the library (version {version}). v: store this as its version {}; n: store it under a new name ({offered} offered). Esc: neither.{also}",
                version + 1
            );
            popup(f, area, "Save over a library scene?", &text)
        }
        Mode::ConfirmRestore { steps, when, .. } => {
            let ago = when
                .and_then(|w| w.elapsed().ok())
                .map(|d| format!(", the last {} ago", animdb_age(d)))
                .unwrap_or_default();
            let text = format!(
                "A session on this library did not end ({steps} steps{ago}: a closed terminal, a dropped connection?). Restore it? y / n (n sets it aside, :restore brings it back; Esc: decide at the next start)"
            );
            popup(f, area, "Restore?", &text)
        }
        Mode::ConfirmQuit => {
            popup(f, area, "Quit?", "The session has statements not saved (W: SAVE … TO DATABASE). Quit anyway? y / n")
        }
        _ => {}
    }
    make_inert(f.buffer_mut());
    super::style::paint(f.buffer_mut(), &app.theme.ui, app.depth);
    picture
}

/// Nothing from a file reaches the terminal raw: a cell holding a control character (a DEF name with
/// an escape sequence, a C1 control, a bidirectional override) shows a visible stand-in for it. Every
/// string the views draw passes here, the one place they all meet.
fn make_inert(buf: &mut ratatui::buffer::Buffer) {
    for cell in buf.content.iter_mut() {
        if cell.symbol().chars().any(animdb::text::is_active) {
            let shown: String = cell
                .symbol()
                .chars()
                .map(|c| match c {
                    '\u{0}'..='\u{1f}' => char::from_u32(0x2400 + c as u32).unwrap_or('�'),
                    '\u{7f}' => '␡',
                    c if animdb::text::is_active(c) => '�',
                    c => c,
                })
                .collect();
            cell.set_symbol(&shown);
        }
    }
}

fn tabs(f: &mut Frame, app: &App, area: Rect) {
    let titles: Vec<Line> =
        Tab::ALL.iter().enumerate().map(|(k, t)| Line::from(format!("{} {}", k + 1, t.title()))).collect();
    let selected = Tab::ALL.iter().position(|t| *t == app.tab).unwrap_or(0);
    let tabs = Tabs::new(titles)
        .select(selected)
        .highlight_style(Style::default().fg(ACCENT).add_modifier(Modifier::BOLD | Modifier::REVERSED))
        .divider("│");
    f.render_widget(tabs, area);
}

/// A bordered pane. Its title often holds a name from a file: made inert here, since ratatui would
/// silently drop a control character rather than show it.
fn block(title: &str) -> Block<'static> {
    Block::default()
        .borders(Borders::ALL)
        .title(animdb::text::inert(title).into_owned())
        .border_style(Style::default().fg(DIM))
}

fn selected_style() -> Style {
    Style::default().add_modifier(Modifier::REVERSED)
}

fn query(f: &mut Frame, app: &mut App, area: Rect) {
    let n = super::views::query::QueryView::fields();
    let parts = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Length(n as u16 + 2), Constraint::Min(3)])
        .split(area);
    // A page moves over the results, the longer list.
    app.query.page = parts[1].height.saturating_sub(2) as usize;
    let q = &app.query;
    let form: Vec<ListItem> = (0..n)
        .map(|k| {
            let (label, value) = q.field(k);
            let shown = match (&app.mode, k == q.cursor) {
                (Mode::Prompt { text, then: super::app::Asked::QueryField(_) }, true) => format!("{text}▏"),
                _ => value,
            };
            ListItem::new(Line::from(vec![
                Span::styled(format!("{label:>18}  "), Style::default().fg(DIM)),
                Span::raw(shown),
            ]))
        })
        .collect();
    let mut state = ListState::default().with_selected((q.cursor < n).then_some(q.cursor));
    f.render_stateful_widget(
        List::new(form).block(block("Query: conditions")).highlight_style(selected_style()),
        parts[0],
        &mut state,
    );
    let title = match &q.error {
        Some(e) => format!("Results: {e}"),
        None => format!("Results: {} ranked", q.hits.len()),
    };
    let hits: Vec<ListItem> = q
        .hits
        .iter()
        .map(|h| {
            let inside = h.scene.as_ref().map(|s| format!("  in {s}")).unwrap_or_default();
            ListItem::new(format!(
                "{:.3}  {:<6} {}{inside}",
                h.score,
                h.object.kind.as_str(),
                animdb::text::inert_line(&h.object.name)
            ))
        })
        .collect();
    let mut state = ListState::default().with_selected(q.cursor.checked_sub(n));
    f.render_stateful_widget(
        List::new(hits).block(block(&title)).highlight_style(selected_style()),
        parts[1],
        &mut state,
    );
}

fn graph(f: &mut Frame, app: &mut App, area: Rect) {
    app.graph.page = area.height.saturating_sub(2) as usize;
    let g = &app.graph;
    let title = match &g.scene {
        Some(s) => format!("Scene Graph: {s}"),
        None => "Scene Graph: no scene yet (n: NEW SCENE, o: OPEN, or INSERT from the Query view)".into(),
    };
    let items: Vec<ListItem> =
        g.rows.iter().map(|r| ListItem::new(format!("{}{}", "  ".repeat(r.depth), r.label))).collect();
    let mut state = ListState::default().with_selected((!g.rows.is_empty()).then_some(g.cursor));
    f.render_stateful_widget(List::new(items).block(block(&title)).highlight_style(selected_style()), area, &mut state);
}

fn vrml(f: &mut Frame, app: &mut App, area: Rect) {
    let t = &mut app.text;
    t.page = area.height.saturating_sub(2) as usize;
    let keyword = Style::default().fg(ACCENT);
    let lines: Vec<Line> = t
        .lines
        .iter()
        .skip(t.top)
        .take(t.page)
        .map(|l| {
            // Colour by token: node types and keywords (capitalised words, DEF, USE, ROUTE, TO), the rest plain.
            let mut spans = Vec::new();
            for (k, w) in l.split(' ').enumerate() {
                if k > 0 {
                    spans.push(Span::raw(" "));
                }
                let hit = t.search.as_deref().is_some_and(|s| !s.is_empty() && w.contains(s));
                let style = if hit {
                    Style::default().fg(ON_ACCENT).bg(PENDING)
                } else if matches!(w, "DEF" | "USE" | "ROUTE" | "TO" | "PROTO" | "IS")
                    || w.starts_with(char::is_uppercase)
                {
                    keyword
                } else if w.starts_with('#') {
                    Style::default().fg(DIM)
                } else {
                    Style::default()
                };
                spans.push(Span::styled(w.to_string(), style));
            }
            Line::from(spans)
        })
        .collect();
    let title = format!("VRML Text: line {} of {}", (t.top + 1).min(t.lines.len()), t.lines.len());
    f.render_widget(Paragraph::new(lines).block(block(&title)), area);
}

fn database(f: &mut Frame, app: &mut App, area: Rect) {
    let cols = Layout::default()
        .direction(Direction::Horizontal)
        .constraints([Constraint::Percentage(45), Constraint::Percentage(55)])
        .split(area);
    app.db.page = cols[0].height.saturating_sub(2) as usize;
    let store = app.store;
    app.db.fresh(&*store.borrow());
    let d = &app.db;
    let kind = d.kind.map(|k| k.as_str()).unwrap_or("all");
    // Only the rows shown are made, the cursor's on the last when it is past the first page (as the
    // list would scroll to it): a library of 100,000 objects is not 100,000 rows a frame.
    let start = (d.cursor + 1).saturating_sub(d.page.max(1));
    let items: Vec<ListItem> =
        // A name's control characters shown escaped (`\u{1b}`): two names never look alike.
        d.objects
            .iter()
            .skip(start)
            .take(d.page.max(1))
            .map(|o| ListItem::new(format!("{:<6} {} v{}", o.kind.as_str(), animdb::text::inert_line(&o.name), o.version)))
            .collect();
    let mut state = ListState::default().with_selected((!d.objects.is_empty()).then_some(d.cursor - start));
    f.render_stateful_widget(
        List::new(items)
            .block(block(&format!("Database: {} {kind}", d.objects.len())))
            .highlight_style(selected_style()),
        cols[0],
        &mut state,
    );
    let mut lines: Vec<Line> = Vec::new();
    if let Some(o) = &d.detail {
        lines.push(Line::styled(
            format!("{} {} (version {} of {})", o.info.kind.as_str(), o.info.name, o.info.version, d.history.len()),
            Style::default().add_modifier(Modifier::BOLD),
        ));
        // Its versions first, newest on top: when, and how each was made (its provenance).
        let opens = if o.info.kind == animdb::db::Kind::Scene { " (o opens one)" } else { "" };
        lines.push(Line::styled(format!("versions{opens}:"), Style::default().fg(DIM)));
        let width = cols[1].width.saturating_sub(4) as usize;
        for (_, line) in &d.version_lines() {
            lines.push(Line::raw(format!("  {}", clip(&animdb::text::inert_line(line), width))));
        }
        for m in o.meta.iter().filter(|m| !animdb::db::provenance::is_provenance(&m.key)) {
            let origin = match m.origin {
                animdb::db::Origin::Own => "own",
                animdb::db::Origin::Derived => "derived",
                animdb::db::Origin::Propagated => "carried up",
            };
            lines.push(Line::from(vec![
                Span::raw(format!("  {:<12} {:<22} ", m.key, clip(&m.text, 22))),
                Span::styled(origin, Style::default().fg(DIM)),
            ]));
        }
        if d.held > super::views::database::CARRIED_SHOWN {
            lines.push(Line::styled(
                format!("  carried up from the {} objects it holds: a query finds them", d.held),
                Style::default().fg(DIM),
            ));
        }
        if !o.children.is_empty() {
            let mut held = o.children.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ");
            if d.held > o.children.len() {
                held.push_str(&format!(" and {} more", d.held - o.children.len()));
            }
            lines.push(Line::raw(format!("holds: {held}")));
        }
        if !o.parents.is_empty() {
            lines.push(Line::raw(format!(
                "in: {}",
                o.parents.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
            )));
        }
    }
    if !d.weights.is_empty() {
        let ws: Vec<String> = d.weights.iter().map(|(a, w)| format!("{a} {w}")).collect();
        lines.push(Line::styled(format!("query weights: {}", ws.join(", ")), Style::default().fg(DIM)));
    }
    f.render_widget(Paragraph::new(lines).block(block("Metadata")), cols[1]);
}

/// At most `n` characters of `s`, an ellipsis marking the cut.
/// An editing view's fields: label, value (the change), and what it stands at now where known; the
/// cursor's row highlighted, the step's size in the title.
fn fields_form(
    f: &mut Frame,
    area: Rect,
    title: String,
    fields: &super::views::fields::Fields,
    now: &[String],
    foot: Vec<Line>,
) {
    let items: Vec<ListItem> = fields
        .fields
        .iter()
        .enumerate()
        .map(|(k, fl)| {
            let style = if fl.changed() { Style::default().fg(PENDING) } else { Style::default() };
            ListItem::new(Line::from(vec![
                Span::styled(format!("{:>16}  ", fl.label), Style::default().fg(DIM)),
                Span::styled(format!("{:<14}", fl.shown()), style),
                Span::styled(now.get(k).cloned().unwrap_or_default(), Style::default().fg(DIM)),
            ]))
        })
        .collect();
    let title = format!("{title}  ({} steps)", if fields.coarse { "coarse" } else { "fine" });
    let parts = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Length(fields.fields.len() as u16 + 2), Constraint::Min(0)])
        .split(area);
    let mut state = ListState::default().with_selected(Some(fields.cursor));
    f.render_stateful_widget(
        List::new(items).block(block(&title)).highlight_style(selected_style()),
        parts[0],
        &mut state,
    );
    f.render_widget(Paragraph::new(foot).wrap(Wrap { trim: true }), parts[1]);
}

fn mapping(f: &mut Frame, app: &mut App, area: Rect) {
    app.mapping.page = area.height.saturating_sub(3) as usize;
    let m = &app.mapping;
    let (Some(motion), Some(model)) = (&m.motion, &m.model) else {
        let text = format!(
            "Choose the session's motion (o: {}) and the model it goes on (t: {}).",
            m.motion.as_deref().unwrap_or("none yet"),
            m.model.as_deref().unwrap_or("none yet")
        );
        return f.render_widget(Paragraph::new(text).block(block("Motion Mapping")).wrap(Wrap { trim: true }), area);
    };
    let dim = Style::default().fg(DIM);
    let items: Vec<ListItem> = m
        .rows
        .iter()
        .map(|r| {
            let (to, style) = match &r.target {
                Some((j, how)) => (format!("{j}  ({})", format!("{how:?}").to_lowercase()), Style::default()),
                None => ("— nothing of the model: left out".into(), Style::default().fg(ERROR)),
            };
            ListItem::new(Line::from(vec![
                Span::styled(format!("{:<22}", clip(&r.interpolator, 21)), dim),
                Span::raw(format!("{:<16} → ", clip(&r.source, 15))),
                Span::styled(to, style),
            ]))
        })
        .collect();
    let matched = m.rows.iter().filter(|r| r.target.is_some()).count();
    let title = format!(
        "Motion Mapping: {motion} on {model}  {matched} of {} channels{}",
        m.rows.len(),
        if m.mirror { ", mirrored" } else { "" }
    );
    let parts = Layout::default()
        .direction(Direction::Vertical)
        .constraints([Constraint::Min(3), Constraint::Length(1)])
        .split(area);
    let mut state = ListState::default().with_selected((!m.rows.is_empty()).then_some(m.cursor));
    f.render_stateful_widget(
        List::new(items).block(block(&title)).highlight_style(selected_style()),
        parts[0],
        &mut state,
    );
    f.render_widget(
        Paragraph::new(Line::styled(
            "o motion · t model · p pair the channel · M mirror · Esc the pairs back · Enter accept",
            dim,
        )),
        parts[1],
    );
}

fn retarget(f: &mut Frame, app: &App, area: Rect) {
    let r = &app.retarget;
    let Some(motion) = &r.motion else {
        let text = "Select a motion (▶) in the Scene Graph view and press 6, or choose one here with o.";
        return f.render_widget(Paragraph::new(text).block(block("Retarget")).wrap(Wrap { trim: true }), area);
    };
    let dim = Style::default().fg(DIM);
    let row =
        |label: &str, value: String| Line::from(vec![Span::styled(format!("{label:>16}  "), dim), Span::raw(value)]);
    let mut foot = vec![
        row("reaches for", r.target.clone().unwrap_or_else(|| "? (t chooses)".into())),
        row("end effector", r.effector.clone().unwrap_or_else(|| "inferred (e chooses)".into())),
        row(
            "contact",
            r.contact.map(|c| format!("{c:.3} s")).unwrap_or_else(|| "found from the motion (c: the playhead)".into()),
        ),
        row("after it", if r.hold { "HOLD: the correction stays".into() } else { "the correction eases out".into() }),
        row(
            "keeps",
            r.keep.clone().map(|j| format!("{j} (K: another)")).unwrap_or_else(|| "nothing (K: a joint)".into()),
        ),
    ];
    // What the result measures, from the preview (how close the end effector comes, and when; how
    // it plays between its keys), first: on a small terminal it is what is kept in view.
    let mut notes = Vec::new();
    pending_notes(app, &mut notes);
    foot.splice(0..0, notes);
    foot.push(Line::styled(
        "o motion · t target · e effector · j k h l offset, chain · c contact here · x hold · Enter accept",
        dim,
    ));
    fields_form(f, area, format!("Retarget: {motion}"), &r.fields, &[], foot);
}

fn metadata(f: &mut Frame, app: &App, area: Rect) {
    let m = &app.metadata;
    let Some((scene, node)) = &m.target else {
        let text = "Select a node in the Scene Graph view and press Enter (or 3), or choose one here with o.";
        return f.render_widget(Paragraph::new(text).block(block("Model Metadata")).wrap(Wrap { trim: true }), area);
    };
    let now: Vec<String> = match m.now {
        Some((t, s, r)) => vec![
            format!("now at {:.3}", t[0]),
            format!("now at {:.3}", t[1]),
            format!("now at {:.3}", t[2]),
            format!("now ×{:.3}", s[0]),
            format!("now ×{:.3}", s[1]),
            format!("now ×{:.3}", s[2]),
            format!("now turned {:.1}° about", r[3]),
            format!("({:.2}, {:.2}, {:.2})", r[0], r[1], r[2]),
        ],
        None => Vec::new(),
    };
    let mut foot = vec![Line::styled(
        "j k field · h l (← →) a step · H L all scales · s step size · = type · Enter accept · Esc put back",
        Style::default().fg(DIM),
    )];
    if !m.stored.is_empty() {
        foot.push(Line::styled(format!("stored model {node}:"), Style::default().add_modifier(Modifier::BOLD)));
        for (k, v, origin) in &m.stored {
            foot.push(Line::from(vec![
                Span::styled(format!("{k:>16}  "), Style::default().fg(DIM)),
                Span::raw(clip(v, 40)),
                Span::styled(format!("  {origin}"), Style::default().fg(DIM)),
            ]));
        }
    }
    fields_form(f, area, format!("Model Metadata: {node} of {scene}"), &m.fields, &now, foot);
}

/// What the pending statement's preview measured (how close an end effector comes, how the result
/// plays between the keys), or why it fails: shown before Enter.
fn pending_notes(app: &App, foot: &mut Vec<Line<'static>>) {
    if let Some(p) = &app.pending {
        match &p.outcome {
            Ok(_) => foot.extend(p.notes.iter().map(|n| Line::styled(format!("  {n}"), Style::default().fg(PENDING)))),
            Err(e) => foot.push(Line::styled(format!("  {e}"), Style::default().fg(ERROR))),
        }
    }
}

fn adjust(f: &mut Frame, app: &App, area: Rect) {
    let a = &app.adjust;
    let Some(motion) = &a.target else {
        let text = "Select a motion (▶) in the Scene Graph view and press Enter (or 4), or choose one here with o.";
        return f.render_widget(Paragraph::new(text).block(block("Motion Adjustment")).wrap(Wrap { trim: true }), area);
    };
    let mut foot = Vec::new();
    if let (Some(d), Some(after)) = (a.duration, a.adjusted()) {
        foot.push(Line::from(format!("lasts {d:.3} s; adjusted {after:.3} s")));
    }
    // How the adjusted motion plays between its keys, against the motion before.
    pending_notes(app, &mut foot);
    foot.push(Line::styled(
        "j k field · h l (← →) a step · s step size · = type · Enter accept · Esc put back",
        Style::default().fg(DIM),
    ));
    fields_form(f, area, format!("Motion Adjustment: {motion}"), &a.fields, &[], foot);
}

/// The tracks on a ruler: a bar a motion (dashed on where a loop goes on), the window shaded across
/// every row, the playhead a line.
fn timeline(f: &mut Frame, app: &mut App, area: Rect) {
    use super::views::timeline::{FPS, Item};
    // Less the ruler, the footer and the border.
    app.timeline.page = area.height.saturating_sub(4) as usize;
    let t = &app.timeline;
    let (a, b) = t.window;
    let chosen = t.chosen.as_deref().map(|m| format!("  putting in {m}")).unwrap_or_default();
    let title = format!(
        "Timeline: {}  window {a}–{b} ({:.2}–{:.2} s, {} a step){chosen}",
        t.scene.as_deref().unwrap_or("no scene"),
        a as f64 / FPS,
        b as f64 / FPS,
        if t.coarse { "ten frames" } else { "a frame" }
    );
    let outer = block(&title);
    let inner = outer.inner(area);
    f.render_widget(outer, area);
    if inner.width < 30 || inner.height < 3 {
        return;
    }
    const LABEL: u16 = 20;
    let width = (inner.width - LABEL) as usize;
    let span = t.span();
    let col = |secs: f64| ((secs / span) * width as f64).floor().clamp(0.0, width as f64 - 1.0) as usize;
    let (w0, w1) = (col(a as f64 / FPS), col(b as f64 / FPS));
    let play = col(app.time);
    let shade = |k: usize| if (w0..=w1).contains(&k) { Style::default().bg(WINDOW) } else { Style::default() };
    let mark = |k: usize, c: char, style: Style| {
        let style = if k == play { style.fg(PENDING) } else { style };
        Span::styled(if k == play && c == ' ' { '│' } else { c }.to_string(), style.patch(shade(k)))
    };
    let mut lines = Vec::new();
    // The ruler: a tick and the seconds at each whole second.
    let mut ruler = vec![Span::styled(format!("{:<w$}", "seconds", w = LABEL as usize), Style::default().fg(DIM))];
    let mut k = 0;
    while k < width {
        let secs = k as f64 / width as f64 * span;
        let next = (k + 1) as f64 / width as f64 * span;
        if secs.floor() != next.floor() || k == 0 {
            let label = format!("{}", next.floor() as i64);
            ruler.push(Span::styled(format!("┊{label}"), Style::default().fg(DIM)));
            k += 1 + label.len();
        } else {
            ruler.push(mark(k, ' ', Style::default()));
            k += 1;
        }
    }
    lines.push(Line::from(ruler));
    let items = t.items();
    for (n, item) in items.iter().enumerate() {
        let selected = n == t.cursor;
        let label_style = if selected { selected_style() } else { Style::default() };
        let mut spans = Vec::new();
        match *item {
            Item::Track(k) => {
                spans.push(Span::styled(
                    format!("{:<w$}", clip(&t.tracks[k].model, 19), w = LABEL as usize),
                    label_style,
                ));
                spans.extend((0..width).map(|c| mark(c, ' ', Style::default())));
            }
            Item::Bar(k, j) => {
                let bar = &t.tracks[k].bars[j];
                spans.push(Span::styled(
                    format!("  {:<w$}", clip(&bar.motion, 17), w = LABEL as usize - 2),
                    label_style,
                ));
                let (s, once) = (col(bar.start), if bar.end.is_finite() { bar.end } else { bar.start + bar.cycle });
                let e = col(once);
                for c in 0..width {
                    let ch = if (s..=e).contains(&c) {
                        '━'
                    } else if !bar.end.is_finite() && c > e {
                        '┅'
                    } else {
                        ' '
                    };
                    spans.push(mark(c, ch, Style::default().fg(ACCENT)));
                }
            }
        }
        lines.push(Line::from(spans));
    }
    if items.is_empty() {
        lines.push(Line::styled("no model in this scene", Style::default().fg(DIM)));
    }
    lines.push(Line::styled(
        "j k row · h l window start · H L end · s step · = type it · o motion · U USE · J JOIN · P PROJECT · Enter accept",
        Style::default().fg(DIM),
    ));
    let skip = t.cursor.saturating_sub(inner.height.saturating_sub(3) as usize);
    let shown: Vec<Line> =
        lines.iter().take(1).cloned().chain(lines.iter().skip(1 + skip).cloned()).take(inner.height as usize).collect();
    f.render_widget(Paragraph::new(shown), inner);
}

fn clip(s: &str, n: usize) -> String {
    if s.chars().count() <= n { s.to_string() } else { s.chars().take(n - 1).chain(['…']).collect() }
}

/// The paper's Operation Generator made visible: the accepted statements, numbered as the journal has
/// them, and the pending one, with what it would do.
fn command_pane(f: &mut Frame, app: &App, area: Rect) {
    let inner_h = area.height.saturating_sub(2) as usize;
    let mut lines: Vec<Line> = Vec::new();
    for (k, a) in app.accepted.iter().enumerate() {
        let note = a.notes.first().map(|n| format!("   → {n}")).unwrap_or_default();
        lines.push(Line::from(vec![
            Span::styled(format!("{:>3} ", k + 1), Style::default().fg(DIM)),
            Span::raw(a.text.clone()),
            Span::styled(note, Style::default().fg(DIM)),
        ]));
    }
    if let Some(p) = &app.pending {
        let (tail, style) = match &p.outcome {
            _ if p.previewing => ("   (previewing…)".to_string(), Style::default().fg(DIM)),
            Ok(made) => {
                (format!("   (Enter: accept → {})", made.lines().next().unwrap_or("")), Style::default().fg(DIM))
            }
            Err(e) => {
                let said = animdb::diagnostic::Diagnostic::error(e.as_str()).render(animdb::diagnostic::Form::Line);
                (format!("   {said}"), Style::default().fg(ERROR))
            }
        };
        lines.push(Line::from(vec![
            Span::styled(format!("  ▸ {}", p.text()), Style::default().fg(PENDING)),
            Span::styled(tail, style),
        ]));
    }
    let mut bottom = match &app.mode {
        Mode::Line { text, .. } => {
            Some(Line::from(vec![Span::styled(":", Style::default().fg(ACCENT)), Span::raw(format!("{text}▏"))]))
        }
        Mode::Prompt { text, then } if !matches!(then, super::app::Asked::QueryField(_)) => {
            Some(Line::from(format!("{}: {text}▏", then.label())))
        }
        _ => None,
    };
    // The message shows above a line being typed (what Tab found, a name it could be), or alone.
    let said = app
        .message
        .as_ref()
        .map(|(m, err)| Line::styled(m.clone(), Style::default().fg(if *err { ERROR } else { DIM })));
    match (said, bottom.is_some()) {
        (Some(m), true) => lines.push(m),
        (Some(m), false) => bottom = Some(m),
        (None, _) => {}
    }
    // Lines wrap rather than run off the pane's edge (a long statement, an error and its help); the
    // newest are shown whole, the line being typed or the message last.
    let inner_w = area.width.saturating_sub(2);
    let height = |l: &Line| Paragraph::new(l.clone()).wrap(Wrap { trim: false }).line_count(inner_w);
    let mut room = inner_h.saturating_sub(bottom.as_ref().map_or(0, height));
    let mut shown: Vec<Line> = Vec::new();
    for l in lines.into_iter().rev() {
        let h = height(&l);
        // The newest line shows even taller than the room left: its start, at least.
        if room == 0 || (h > room && !shown.is_empty()) {
            break;
        }
        room = room.saturating_sub(h);
        shown.insert(0, l);
    }
    shown.extend(bottom);
    f.render_widget(Paragraph::new(shown).wrap(Wrap { trim: false }).block(block("Commands")), area);
}

/// The focused view's keys, from the command list, and the session's state. What does not fit is left
/// out whole, never cut: the list's order is the order of use, and `? keys  q quit` always ends it.
fn status(f: &mut Frame, app: &App, area: Rect) {
    let scene = match app.current() {
        Some((n, _)) => {
            let n = animdb::text::inert(n);
            let short: String =
                if n.chars().count() > 24 { n.chars().take(23).chain(['…']).collect() } else { n.into() };
            format!("{short}{}", if app.unsaved { "*" } else { "" })
        }
        None => "no scene".into(),
    };
    let mut spans = vec![Span::styled(format!(" {scene} "), Style::default().fg(ON_ACCENT).bg(ACCENT)), Span::raw(" ")];
    // Said before anything is tried: a library this user may not write takes no SAVE … TO DATABASE.
    if app.store.borrow().read_only() {
        spans.push(Span::styled("read-only library ", Style::default().fg(PENDING)));
    }
    let used: usize = spans.iter().map(|s| s.width()).sum();
    let item = |c: &'static Command| {
        // The first key only: `?` lists them all.
        let key = app.keymap.keys(c).first().cloned().unwrap_or_default();
        let width = Span::raw(format!("{key} {}  ", c.hint())).width();
        (c, key, width)
    };
    let (tail, middle): (Vec<_>, Vec<_>) =
        commands::status(app.tab).map(item).partition(|(c, _, _)| matches!(c.name, "help" | "quit"));
    let mut room = (area.width as usize).saturating_sub(used + tail.iter().map(|(_, _, w)| w).sum::<usize>());
    let mut shown = Vec::new();
    for it in middle {
        if it.2 <= room {
            room -= it.2;
            shown.push(it);
        }
    }
    for (c, key, _) in shown.into_iter().chain(tail) {
        spans.push(Span::styled(key, Style::default().fg(ACCENT)));
        spans.push(Span::raw(format!(" {}  ", c.hint())));
    }
    f.render_widget(Paragraph::new(Line::from(spans)), area);
}

fn help(f: &mut Frame, app: &App, area: Rect, at: u16) {
    let mut lines: Vec<Line> = Vec::new();
    let show = |lines: &mut Vec<Line>, scope: Scope| {
        for c in COMMANDS.iter().filter(|c| c.scope == scope) {
            lines.push(Line::from(vec![
                Span::styled(format!("{:>10}  ", app.keymap.keys(c).join(" ")), Style::default().fg(ACCENT)),
                // The name a keymap file and the `:` line know it by.
                Span::styled(format!("{:<15} ", c.name), Style::default().fg(DIM)),
                Span::raw(c.help),
            ]));
        }
    };
    lines.push(Line::styled(format!("{} view", app.tab.title()), Style::default().add_modifier(Modifier::BOLD)));
    show(&mut lines, Scope::View(app.tab));
    lines.push(Line::styled("everywhere", Style::default().add_modifier(Modifier::BOLD)));
    show(&mut lines, Scope::Global);
    let w = area.width.min(100);
    let h = (lines.len() as u16 + 2).min(area.height);
    let r = Rect { x: area.x + (area.width - w) / 2, y: area.y + (area.height - h) / 2, width: w, height: h };
    // Scrolled no further than the last line at the bottom.
    let at = at.min((lines.len() as u16 + 2).saturating_sub(h));
    let title =
        if h < lines.len() as u16 + 2 { "Keys (j k scroll, any other key closes)" } else { "Keys (any key closes)" };
    f.render_widget(Clear, r);
    f.render_widget(Paragraph::new(lines).scroll((at, 0)).block(block(title)), r);
}

/// The picker: its filter on the first line, the items it keeps below.
fn picker(f: &mut Frame, area: Rect, p: &super::picker::Picker) {
    let shown = p.shown();
    // Wide enough for its title (what the choice does), within the screen.
    let title = format!("{} · ↑↓ C-n C-p move", p.title);
    let w = area.width.min((Span::raw(title.as_str()).width() as u16 + 4).max(50));
    let h = (shown.len() as u16 + 4).clamp(5, area.height.saturating_sub(2).max(5)).min(area.height);
    let r = Rect { x: area.x + (area.width - w) / 2, y: area.y + (area.height - h) / 2, width: w, height: h };
    f.render_widget(Clear, r);
    // Typing filters, so the letters j and k do too: the title says what moves.
    let b = block(&title);
    let inner = b.inner(r);
    f.render_widget(b, r);
    let filter =
        Line::from(vec![Span::styled("filter: ", Style::default().fg(DIM)), Span::raw(format!("{}▏", p.filter))]);
    f.render_widget(Paragraph::new(filter), Rect { height: 1, ..inner });
    let list_area = Rect { y: inner.y + 1, height: inner.height.saturating_sub(1), ..inner };
    let items: Vec<ListItem> = if shown.is_empty() {
        vec![ListItem::new(Line::styled(
            "nothing matches (Backspace widens the filter, Esc backs out)",
            Style::default().fg(DIM),
        ))]
    } else {
        shown.iter().map(|s| ListItem::new(s.to_string())).collect()
    };
    let mut state = ListState::default().with_selected((!shown.is_empty()).then_some(p.cursor));
    f.render_stateful_widget(List::new(items).highlight_style(selected_style()), list_area, &mut state);
}

/// A duration as a person says it: 40 s, 12 min, 3 h, 2 days.
fn animdb_age(d: std::time::Duration) -> String {
    let s = d.as_secs();
    match s {
        0..120 => format!("{s} s"),
        120..7200 => format!("{} min", s / 60),
        7200..172800 => format!("{} h", s / 3600),
        _ => format!("{} days", s / 86400),
    }
}

/// A popup as tall as its text wrapped to its width (within the screen), so that the question it ends
/// with is never cut off.
fn popup(f: &mut Frame, area: Rect, title: &str, text: &str) {
    let w = area.width.min(64);
    let para = Paragraph::new(text).wrap(Wrap { trim: true });
    let h = (para.line_count(w.saturating_sub(2)) as u16 + 2).min(area.height);
    let r = Rect { x: area.x + (area.width - w) / 2, y: area.y + (area.height - h) / 2, width: w, height: h };
    f.render_widget(Clear, r);
    f.render_widget(para.block(block(title)), r);
}
