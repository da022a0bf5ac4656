//! The preview pane: the engine's wireframe of the current scene at the playhead, as braille cells in
//! the buffer (so ratatui's diff sends only what changed from one frame to the next), with the time.

use ratatui::Frame;
use ratatui::layout::Rect;
use ratatui::style::{Color, Style};
use ratatui::widgets::{Block, Borders};

use animdb::render::camera::Camera;
use animdb::render::{Layers, Preview, cells};

use super::app::App;

pub fn draw(f: &mut Frame, app: &App, area: Rect) {
    let title = match app.current() {
        Some((n, _)) => format!("Preview: {n}  {} {:.2} s", if app.playing { "▶" } else { "⏸" }, app.time),
        None => "Preview".into(),
    };
    let block = Block::default().borders(Borders::ALL).title(title).border_style(Style::default().fg(Color::DarkGray));
    let inner = block.inner(area);
    f.render_widget(block, area);
    let Some((_, scene)) = app.current() else { return };
    if inner.width < 2 || inner.height < 2 {
        return;
    }
    let theme = animdb::theme::Theme::default();
    let preview = Preview::new(scene, &theme.preview);
    let layers = Layers::standard();
    let mut camera = Camera { yaw: app.yaw, pitch: 20f64.to_radians(), ..Camera::default() };
    if let Some(b) = animdb::render::framing::framed(scene, &[app.time]) {
        camera.fit(&b);
    }
    let (w, h) = (inner.width as u32 * 2, inner.height as u32 * 4);
    let img = preview.indexed(app.time, &camera, &layers, w, h);
    let picture = cells::braille(&img, false);
    let buf = f.buffer_mut();
    for row in 0..picture.height.min(inner.height) {
        for col in 0..picture.width.min(inner.width) {
            let c = picture.get(col, row);
            if let Some(cell) = buf.cell_mut((inner.x + col, inner.y + row)) {
                cell.set_char(c.ch);
                if let Some(fg) = c.fg {
                    cell.set_fg(Color::Rgb(fg.0[0], fg.0[1], fg.0[2]));
                }
            }
        }
    }
}
