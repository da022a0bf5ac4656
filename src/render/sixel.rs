//! Sixel output of an indexed picture.
//!
//! Written here rather than taken from icy_sixel: icy_sixel quantises every frame (Wu's algorithm and
//! dithering) to find a palette, which costs more than the whole frame should, and moves colours. A
//! wireframe has a dozen colours known beforehand, snapped to what sixel gives exactly, so the palette
//! is the theme's and each pixel's index is already known: encoding is one pass over the pixels.

use super::raster::Indexed;
use crate::theme::percent_of_byte;

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct SixelOptions {
    /// Leave background pixels undrawn, showing the terminal's own background.
    pub transparent: bool,
    /// Wrap for tmux, which passes a sequence on to the outer terminal only inside its passthrough.
    pub tmux: bool,
}

/// The image as a sixel sequence (DCS … ST): raster attributes, the palette, then six rows a band.
pub fn encode(img: &Indexed, opts: SixelOptions) -> Vec<u8> {
    let (w, h) = (img.width as usize, img.height as usize);
    let mut out = Vec::with_capacity(w * h / 8 + 256);
    // P2 = 1: pixels no colour sets stay as they are, so nothing is painted but what is sent.
    out.extend_from_slice(b"\x1bP0;1;0q");
    out.extend_from_slice(format!("\"1;1;{w};{h}").as_bytes());
    for (k, c) in img.palette.colors.iter().enumerate() {
        let [r, g, b] = c.0.map(percent_of_byte);
        out.extend_from_slice(format!("#{k};2;{r};{g};{b}").as_bytes());
    }
    let ncolors = img.palette.colors.len();
    let first = if opts.transparent { 1 } else { 0 };
    // Per colour, the six-bit column masks of the band being written.
    let mut masks = vec![0u8; ncolors * w];
    let mut used = vec![false; ncolors];
    for band in (0..h).step_by(6) {
        masks.iter_mut().for_each(|m| *m = 0);
        used.iter_mut().for_each(|u| *u = false);
        for dy in 0..6.min(h - band) {
            let row = &img.pixels[(band + dy) * w..(band + dy + 1) * w];
            for (x, &c) in row.iter().enumerate() {
                let c = c as usize;
                masks[c * w + x] |= 1 << dy;
                used[c] = true;
            }
        }
        let mut first_colour = true;
        for c in first..ncolors {
            if !used[c] {
                continue;
            }
            let m = &masks[c * w..(c + 1) * w];
            // Columns after the last one this colour sets need not be sent.
            let Some(end) = m.iter().rposition(|b| *b != 0) else { continue };
            if !first_colour {
                out.push(b'$');
            }
            first_colour = false;
            out.extend_from_slice(format!("#{c}").as_bytes());
            run_length(&m[..=end], &mut out);
        }
        // A graphics new line after the last band would start a band below the picture, which some
        // decoders count into its height.
        if band + 6 < h {
            out.push(b'-');
        }
    }
    out.extend_from_slice(b"\x1b\\");
    if opts.tmux { tmux_passthrough(&out) } else { out }
}

/// Sixel characters for column masks, with repeats of four or more as `!n`.
fn run_length(masks: &[u8], out: &mut Vec<u8>) {
    let mut k = 0;
    while k < masks.len() {
        let m = masks[k];
        let n = masks[k..].iter().take_while(|x| **x == m).count();
        let ch = b'?' + m;
        if n >= 4 {
            out.extend_from_slice(format!("!{n}").as_bytes());
            out.push(ch);
        } else {
            out.extend(std::iter::repeat_n(ch, n));
        }
        k += n;
    }
}

/// `ESC P tmux; …  ESC \` with every ESC inside doubled: tmux hands the inner sequence to the
/// terminal it runs in.
pub fn tmux_passthrough(seq: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(seq.len() + 16);
    out.extend_from_slice(b"\x1bPtmux;");
    for &b in seq {
        if b == 0x1b {
            out.push(0x1b);
        }
        out.push(b);
    }
    out.extend_from_slice(b"\x1b\\");
    out
}

/// The tallest image, in pixels, that drawn with its top at text row `row` (0-based) of a screen of
/// `rows` rows with cells `cell_height` pixels tall keeps clear of the last row. A terminal moves its
/// cursor below an image when it has drawn it; an image reaching the last row would make it scroll the
/// whole screen up. A multiple of six, since sixel draws six rows at a time.
pub fn max_height(row: u16, rows: u16, cell_height: u16) -> u32 {
    let free = rows.saturating_sub(1).saturating_sub(row) as u32 * cell_height as u32;
    free / 6 * 6
}

/// A sixel image put at text row `row`, column `col` (0-based) with the cursor put back where it was
/// afterwards: the screen around it is left as it was.
pub fn placed(seq: &[u8], row: u16, col: u16) -> Vec<u8> {
    let mut out = Vec::with_capacity(seq.len() + 24);
    out.extend_from_slice(format!("\x1b7\x1b[{};{}H", row + 1, col + 1).as_bytes());
    out.extend_from_slice(seq);
    out.extend_from_slice(b"\x1b8");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::raster::Palette;
    use crate::theme::Theme;

    fn image(w: u32, h: u32, f: impl Fn(u32, u32) -> u8) -> Indexed {
        Indexed::from_fn(w, h, Palette::new(&Theme::default().preview), f)
    }

    #[test]
    fn bands_runs_and_colours() {
        // One 8 × 7 picture: a line of colour 3 on row 0, colour 5 at (7, 6) in the second band.
        let img = image(8, 7, |x, y| {
            if y == 0 {
                3
            } else if (x, y) == (7, 6) {
                5
            } else {
                0
            }
        });
        let s = String::from_utf8(encode(&img, SixelOptions { transparent: true, tmux: false })).unwrap();
        let body = s.split_once("#10;2").unwrap().1.split_once('#').map(|(_, b)| b).unwrap();
        assert_eq!(body, "3!8@-#5!7?@\x1b\\");
        assert!(s.starts_with("\x1bP0;1;0q\"1;1;8;7#0;2;"));
    }

    #[test]
    fn tmux_doubles_every_escape() {
        assert_eq!(tmux_passthrough(b"\x1bPq#0\x1b\\"), b"\x1bPtmux;\x1b\x1bPq#0\x1b\x1b\\\x1b\\".to_vec());
    }

    #[test]
    fn an_image_at_the_bottom_stops_above_the_last_row() {
        assert_eq!(max_height(0, 24, 20), 460 / 6 * 6);
        assert_eq!(max_height(23, 24, 20), 0);
        assert_eq!(max_height(30, 24, 20), 0);
    }
}
