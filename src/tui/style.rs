//! The application's colours: draw functions name what a colour means ([`ACCENT`], [`PENDING`] …),
//! and [`paint`], run once on the finished frame, gives each the theme's colour in the depth the
//! terminal shows (24-bit, xterm's 256, or none under `NO_COLOR`). One pass, so no widget can draw a
//! colour the theme or `NO_COLOR` did not allow.

use ratatui::buffer::{Buffer, CellDiffOption};
use ratatui::style::{Color, Modifier};

use animdb::render::cells::{ColorDepth, xterm256};
use animdb::theme::{Rgb, UiColors};

/// A colour's meaning, held in a cell until [`paint`] replaces it. Indexed colours stand for them:
/// nothing else in the application draws an indexed colour.
#[derive(Clone, Copy)]
enum Role {
    Accent = 0,
    Pending,
    Error,
    Dim,
    Window,
    OnAccent,
}

const ROLE_BASE: u8 = 240;

const fn role(r: Role) -> Color {
    Color::Indexed(ROLE_BASE + r as u8)
}

pub const ACCENT: Color = role(Role::Accent);
pub const PENDING: Color = role(Role::Pending);
pub const ERROR: Color = role(Role::Error);
pub const DIM: Color = role(Role::Dim);
pub const WINDOW: Color = role(Role::Window);
pub const ON_ACCENT: Color = role(Role::OnAccent);

fn role_of(c: Color) -> Option<Role> {
    match c {
        Color::Indexed(n) if n >= ROLE_BASE => {
            [Role::Accent, Role::Pending, Role::Error, Role::Dim, Role::Window, Role::OnAccent]
                .get((n - ROLE_BASE) as usize)
                .copied()
        }
        _ => None,
    }
}

fn rgb_of(ui: &UiColors, r: Role) -> Rgb {
    match r {
        Role::Accent => ui.accent,
        Role::Pending => ui.pending,
        Role::Error => ui.error,
        Role::Dim => ui.dim,
        Role::Window => ui.window,
        Role::OnAccent => ui.on_accent,
    }
}

fn in_depth(c: Rgb, depth: ColorDepth) -> Color {
    match depth {
        ColorDepth::TrueColor => Color::Rgb(c.0[0], c.0[1], c.0[2]),
        ColorDepth::Xterm256 => Color::Indexed(xterm256(c)),
        ColorDepth::None => Color::Reset,
    }
}

/// Gives every cell of the frame its colours: roles become the theme's, 24-bit colours (the braille
/// preview's) come down to the terminal's depth. Without colour, what a colour said is said by a
/// modifier instead: a change pending or an error in bold, a ground of accent reversed, a time
/// window underlined.
pub fn paint(buf: &mut Buffer, ui: &UiColors, depth: ColorDepth) {
    for cell in buf.content.iter_mut() {
        if cell.diff_option == CellDiffOption::Skip {
            continue;
        }
        if depth == ColorDepth::None {
            let fg = role_of(cell.fg);
            let bg = role_of(cell.bg);
            let mut m = cell.modifier;
            if matches!(fg, Some(Role::Pending | Role::Error)) {
                m |= Modifier::BOLD;
            }
            match bg {
                Some(Role::Accent | Role::Pending) => m |= Modifier::REVERSED,
                Some(Role::Window) => m |= Modifier::UNDERLINED,
                _ => {}
            }
            cell.modifier = m;
            cell.fg = Color::Reset;
            cell.bg = Color::Reset;
            continue;
        }
        for c in [&mut cell.fg, &mut cell.bg] {
            *c = match *c {
                Color::Rgb(r, g, b) => in_depth(Rgb([r, g, b]), depth),
                other => match role_of(other) {
                    Some(r) => in_depth(rgb_of(ui, r), depth),
                    None => other,
                },
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ratatui::layout::Rect;
    use ratatui::style::Style;

    #[test]
    fn roles_take_the_themes_colours_in_the_terminals_depth() {
        let ui = animdb::theme::Theme::default().ui;
        let mut buf = Buffer::empty(Rect::new(0, 0, 3, 1));
        buf.set_string(0, 0, "a", Style::default().fg(ACCENT));
        buf.set_string(1, 0, "b", Style::default().fg(Color::Rgb(1, 2, 3)).bg(PENDING));
        buf.set_string(2, 0, "c", Style::default().fg(ERROR).bg(WINDOW));
        let mut t = buf.clone();
        paint(&mut t, &ui, ColorDepth::TrueColor);
        let a = ui.accent.0;
        assert_eq!(t[(0, 0)].fg, Color::Rgb(a[0], a[1], a[2]));
        assert_eq!(t[(1, 0)].fg, Color::Rgb(1, 2, 3));
        let mut x = buf.clone();
        paint(&mut x, &ui, ColorDepth::Xterm256);
        assert_eq!(x[(0, 0)].fg, Color::Indexed(xterm256(ui.accent)));
        assert_eq!(x[(1, 0)].fg, Color::Indexed(xterm256(Rgb([1, 2, 3]))));
        let mut n = buf.clone();
        paint(&mut n, &ui, ColorDepth::None);
        assert!(n.content.iter().all(|c| c.fg == Color::Reset && c.bg == Color::Reset));
        assert!(n[(1, 0)].modifier.contains(Modifier::REVERSED));
        assert!(n[(2, 0)].modifier.contains(Modifier::BOLD | Modifier::UNDERLINED));
        assert!(!n[(0, 0)].modifier.contains(Modifier::BOLD));
    }
}
