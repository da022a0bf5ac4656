//! Pictures as text cells, for terminals without graphics: braille (2 × 4 dots a cell, one colour a
//! cell) and half blocks (two pixels a cell, one above the other, each its own colour).
//!
//! Made here from the drawn picture rather than with ratatui's canvas, which plots its own shapes into
//! braille: the preview's lines are already drawn (clipped, in their inks) by tiny-skia, and the text
//! must show exactly those pixels, in the CLI as in the TUI.

use super::raster::Indexed;
use crate::theme::Rgb;

/// One character cell: its character and colours (`None`: the terminal's own).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Cell {
    pub ch: char,
    pub fg: Option<Rgb>,
    pub bg: Option<Rgb>,
}

/// Rows of cells, what the TUI puts into a ratatui buffer and the CLI prints.
#[derive(Debug, Clone, PartialEq)]
pub struct Cells {
    pub width: u16,
    pub height: u16,
    pub cells: Vec<Cell>,
}

impl Cells {
    pub fn get(&self, col: u16, row: u16) -> Cell {
        self.cells[row as usize * self.width as usize + col as usize]
    }

    /// The characters alone, a line per row.
    pub fn text(&self) -> String {
        let mut s = String::with_capacity(self.cells.len() * 3 + self.height as usize);
        for row in self.cells.chunks(self.width.max(1) as usize) {
            s.extend(row.iter().map(|c| c.ch));
            s.push('\n');
        }
        s
    }

    /// The rows with 24-bit colour escapes, a line per row, colours reset at each line's end.
    pub fn ansi(&self) -> String {
        self.ansi_in(ColorDepth::TrueColor)
    }

    /// The rows with colour escapes of the given depth (none: the characters alone).
    pub fn ansi_in(&self, depth: ColorDepth) -> String {
        if depth == ColorDepth::None {
            return self.text();
        }
        let mut s = String::with_capacity(self.cells.len() * 8);
        for row in self.cells.chunks(self.width.max(1) as usize) {
            let mut pen: (Option<Rgb>, Option<Rgb>) = (None, None);
            for c in row {
                if (c.fg, c.bg) != pen {
                    use std::fmt::Write;
                    s.push_str("\x1b[0");
                    for (layer, colour) in [(38, c.fg), (48, c.bg)] {
                        match (colour, depth) {
                            (Some(Rgb([r, g, b])), ColorDepth::TrueColor) => {
                                let _ = write!(s, ";{layer};2;{r};{g};{b}");
                            }
                            (Some(rgb), _) => {
                                let _ = write!(s, ";{layer};5;{}", xterm256(rgb));
                            }
                            (None, _) => {}
                        }
                    }
                    s.push('m');
                    pen = (c.fg, c.bg);
                }
                s.push(c.ch);
            }
            s.push_str("\x1b[0m\n");
        }
        s
    }
}

/// How many colours the terminal shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColorDepth {
    /// 24-bit colour (`COLORTERM=truecolor`).
    TrueColor,
    /// xterm's 256 colours.
    Xterm256,
    /// No colour escapes at all.
    None,
}

impl ColorDepth {
    /// What the environment says: `NO_COLOR` set is none; `COLORTERM` of truecolor or 24bit is 24-bit;
    /// anything else gets xterm's 256, which nearly every terminal has.
    pub fn from_env(no_color: Option<&str>, colorterm: Option<&str>) -> ColorDepth {
        if no_color.is_some_and(|v| !v.is_empty()) {
            return ColorDepth::None;
        }
        match colorterm {
            Some(c) if c.eq_ignore_ascii_case("truecolor") || c.eq_ignore_ascii_case("24bit") => ColorDepth::TrueColor,
            _ => ColorDepth::Xterm256,
        }
    }
}

/// The nearest of xterm's 256 colours: the 6 × 6 × 6 cube (16–231) or the grey ramp (232–255).
pub fn xterm256(c: Rgb) -> u8 {
    const LEVELS: [i32; 6] = [0, 95, 135, 175, 215, 255];
    let near = |v: u8| (0..6).min_by_key(|&k| (LEVELS[k] - v as i32).abs()).unwrap_or(0);
    let [r, g, b] = c.0.map(near);
    let cube = [LEVELS[r], LEVELS[g], LEVELS[b]];
    let mean = (c.0.iter().map(|v| *v as i32).sum::<i32>() / 3).clamp(8, 238);
    let k = ((mean - 8 + 5) / 10).clamp(0, 23);
    let grey = 8 + 10 * k;
    let d = |p: [i32; 3]| (0..3).map(|i| (p[i] - c.0[i] as i32).pow(2)).sum::<i32>();
    if d([grey; 3]) < d(cube) { (232 + k) as u8 } else { (16 + 36 * r + 6 * g + b) as u8 }
}

/// Braille dot bits of the 2 × 4 dots of a cell, by (column, row): Unicode numbers the dots 1–3 down
/// the left, 4–6 down the right, then 7 and 8 below.
const DOT: [[u32; 4]; 2] = [[0x01, 0x02, 0x04, 0x40], [0x08, 0x10, 0x20, 0x80]];

/// The picture in braille, `img.width / 2` × `img.height / 4` cells (rounded up): a dot for each pixel
/// that is not background, the cell coloured by the ink most of its dots have (the later ink of two
/// as many: selection and targets are drawn over the rest). `solid`: cells get the background colour.
pub fn braille(img: &Indexed, solid: bool) -> Cells {
    let (w, h) = (img.width as usize, img.height as usize);
    let (cw, ch) = (w.div_ceil(2), h.div_ceil(4));
    let bg = solid.then(|| img.palette.background());
    let blank = Cell { ch: ' ', fg: None, bg };
    let mut cells = vec![blank; cw * ch];
    for cy in 0..ch {
        let rows: Vec<&[u8]> = (cy * 4..(cy * 4 + 4).min(h)).map(|y| &img.pixels[y * w..(y + 1) * w]).collect();
        for cx in 0..cw {
            // The inks of the cell's dots, in dot order; most cells of a wireframe have none.
            let mut inks = [0u8; 8];
            let mut n = 0;
            let mut bits = 0u32;
            for (dy, row) in rows.iter().enumerate() {
                for (dx, dots) in DOT.iter().enumerate() {
                    let x = cx * 2 + dx;
                    if x < w && row[x] != 0 {
                        bits |= dots[dy];
                        inks[n] = row[x];
                        n += 1;
                    }
                }
            }
            if n == 0 {
                continue;
            }
            let inks = &inks[..n];
            let count = |k: u8| inks.iter().filter(|i| **i == k).count();
            // The ink most dots have; of two as many, the later one.
            let ink = inks.iter().copied().max_by_key(|k| (count(*k), *k)).unwrap_or(0);
            cells[cy * cw + cx] = Cell {
                ch: char::from_u32(0x2800 + bits).unwrap_or(' '),
                fg: Some(img.palette.colors[ink as usize]),
                bg,
            };
        }
    }
    Cells { width: cw as u16, height: ch as u16, cells }
}

/// The picture in half blocks, `img.width` × `img.height / 2` cells: `▀` in the upper pixel's colour
/// over the lower pixel's. Background pixels show the terminal's background unless `solid`.
pub fn halfblocks(img: &Indexed, solid: bool) -> Cells {
    let (w, h) = (img.width as usize, img.height as usize);
    let rows = h.div_ceil(2);
    let colour = |k: u8| if k == 0 && !solid { None } else { Some(img.palette.colors[k as usize]) };
    let mut cells = Vec::with_capacity(w * rows);
    for r in 0..rows {
        for x in 0..w {
            let top = img.pixels[2 * r * w + x];
            let bottom = if 2 * r + 1 < h { img.pixels[(2 * r + 1) * w + x] } else { 0 };
            let cell = match (colour(top), colour(bottom)) {
                (None, None) => Cell { ch: ' ', fg: None, bg: None },
                (None, Some(b)) => Cell { ch: '▄', fg: Some(b), bg: None },
                (t, b) => Cell { ch: '▀', fg: t, bg: b },
            };
            cells.push(cell);
        }
    }
    Cells { width: w as u16, height: rows as u16, cells }
}

/// The picture in half blocks without colour (`NO_COLOR`): a half is drawn where its pixel has ink,
/// so the lines show by their shape (`█` both, `▀` the upper, `▄` the lower), not as a field of `▀`.
pub fn halfblocks_mono(img: &Indexed) -> Cells {
    let (w, h) = (img.width as usize, img.height as usize);
    let rows = h.div_ceil(2);
    let mut cells = Vec::with_capacity(w * rows);
    for r in 0..rows {
        for x in 0..w {
            let top = img.pixels[2 * r * w + x] != 0;
            let bottom = 2 * r + 1 < h && img.pixels[(2 * r + 1) * w + x] != 0;
            let ch = match (top, bottom) {
                (true, true) => '█',
                (true, false) => '▀',
                (false, true) => '▄',
                (false, false) => ' ',
            };
            cells.push(Cell { ch, fg: None, bg: None });
        }
    }
    Cells { width: w as u16, height: rows as u16, cells }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::raster::Palette;

    #[test]
    fn half_blocks_without_colour_draw_the_ink_only() {
        // Ink on the top row at x 0, on both rows at x 1, on the bottom row at x 2, none at x 3.
        let img = image(4, 2, |x, y| match (x, y) {
            (0, 0) | (1, _) | (2, 1) => 5,
            _ => 0,
        });
        assert_eq!(halfblocks_mono(&img).text(), "▀█▄ \n");
        assert_eq!(halfblocks(&img, true).text(), "▀▀▀▀\n", "in colour every cell is ▀, its colours telling");
    }
    use crate::theme::Theme;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> Indexed {
        Indexed::from_fn(w, h, Palette::new(&Theme::default().preview), f)
    }

    #[test]
    fn known_lines_give_known_braille() {
        // A horizontal line on the top pixel row, a vertical line down the left pixel column, and a
        // diagonal, each over two cells.
        let top = braille(&image(4, 4, |_, y| (y == 0) as u8 * 6), false);
        assert_eq!(top.text(), "⠉⠉\n");
        let left = braille(&image(2, 8, |x, _| (x == 0) as u8 * 6), false);
        assert_eq!(left.text(), "⡇\n⡇\n");
        let diagonal = braille(&image(4, 4, |x, y| (x == y) as u8 * 6), false);
        assert_eq!(diagonal.text(), "⠑⢄\n");
        assert_eq!(top.get(0, 0).fg, Some(top_palette(6)));
        assert_eq!(braille(&image(2, 4, |_, _| 0), false).text(), " \n");
    }

    fn top_palette(k: usize) -> Rgb {
        Palette::new(&Theme::default().preview).colors[k]
    }

    #[test]
    fn a_cell_takes_the_ink_most_of_its_dots_have() {
        let img = image(2, 4, |x, y| if y == 3 && x == 1 { 9 } else { 6 });
        assert_eq!(braille(&img, true).get(0, 0).fg, Some(top_palette(6)));
        assert_eq!(braille(&img, true).get(0, 0).bg, Some(top_palette(0)));
        let even = image(2, 4, |_, y| if y < 2 { 9 } else { 6 });
        assert_eq!(braille(&even, false).get(0, 0).fg, Some(top_palette(9)), "the later ink wins a tie");
    }

    #[test]
    fn colours_in_fewer_bits() {
        assert_eq!(xterm256(Rgb([255, 0, 0])), 196);
        assert_eq!(xterm256(Rgb([0, 0, 0])), 16);
        assert_eq!(xterm256(Rgb([128, 128, 128])), 244);
        assert_eq!(xterm256(Rgb([255, 255, 255])), 231);
        assert_eq!(xterm256(Rgb([95, 135, 175])), 16 + 36 + 12 + 3);
        let c = braille(&image(4, 4, |_, y| (y == 0) as u8 * 6), true);
        assert!(c.ansi_in(ColorDepth::Xterm256).contains(";38;5;"));
        assert!(!c.ansi_in(ColorDepth::Xterm256).contains(";38;2;"));
        assert_eq!(c.ansi_in(ColorDepth::None), "⠉⠉\n");
        assert_eq!(ColorDepth::from_env(None, Some("truecolor")), ColorDepth::TrueColor);
        assert_eq!(ColorDepth::from_env(None, None), ColorDepth::Xterm256);
        assert_eq!(ColorDepth::from_env(Some("1"), Some("24bit")), ColorDepth::None);
    }

    #[test]
    fn half_blocks_pair_pixels() {
        let img = image(2, 3, |x, y| match (x, y) {
            (0, 0) => 6,
            (1, 1) => 7,
            (0, 2) => 8,
            _ => 0,
        });
        let c = halfblocks(&img, false);
        assert_eq!((c.width, c.height), (2, 2));
        assert_eq!(c.get(0, 0), Cell { ch: '▀', fg: Some(top_palette(6)), bg: None });
        assert_eq!(c.get(1, 0), Cell { ch: '▄', fg: Some(top_palette(7)), bg: None });
        assert_eq!(c.get(0, 1).ch, '▀');
        assert_eq!(c.get(1, 1).ch, ' ');
        assert!(c.ansi().contains("\x1b[0;38;2;"));
    }
}
