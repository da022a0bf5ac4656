//! A wire onto pixels with tiny-skia: one-pixel lines without anti-aliasing, one path per ink, so every
//! pixel is exactly one of the palette's colours and the encoders need no colour quantising.

use tiny_skia::{Color, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

use super::camera::{Projected, Projector};
use super::wire::{Ink, Wire};
use crate::theme::{PreviewColors, Rgb};

/// The colours of a picture: index 0 is the background, then one per ink in [`Ink::ALL`] order.
#[derive(Debug, Clone, PartialEq)]
pub struct Palette {
    pub colors: Vec<Rgb>,
}

impl Palette {
    /// The theme's preview colours, each snapped to what sixel gives exactly.
    pub fn new(theme: &PreviewColors) -> Palette {
        let mut colors = vec![theme.background];
        colors.extend(Ink::ALL.iter().map(|ink| match ink {
            Ink::Grid => theme.grid,
            Ink::AxisX => theme.axis_x,
            Ink::AxisY => theme.axis_y,
            Ink::AxisZ => theme.axis_z,
            Ink::Ghost => theme.ghost,
            Ink::Geometry => theme.geometry,
            Ink::Bone => theme.bone,
            Ink::Joint => theme.joint,
            Ink::Selected => theme.selected,
            Ink::Target => theme.target,
        }));
        Palette { colors: colors.into_iter().map(Rgb::sixel_exact).collect() }
    }

    pub fn background(&self) -> Rgb {
        self.colors[0]
    }

    pub fn ink(&self, ink: Ink) -> Rgb {
        self.colors[1 + Ink::ALL.iter().position(|k| *k == ink).unwrap_or(0)]
    }
}

/// How a picture is drawn besides its wire.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Style {
    /// Fill the background with its colour (else leave it transparent).
    pub solid: bool,
    /// Side of a joint's or target's dot, in pixels (0: none).
    pub dot: u32,
}

impl Default for Style {
    fn default() -> Style {
        Style { solid: true, dot: 3 }
    }
}

fn color(c: Rgb) -> Color {
    Color::from_rgba8(c.0[0], c.0[1], c.0[2], 255)
}

/// Draws `wire` as `projector` sees it onto `pixmap`, cleared first.
pub fn draw(wire: &Wire, projector: &Projector, palette: &Palette, style: Style, pixmap: &mut Pixmap) {
    if style.solid {
        pixmap.fill(color(palette.background()));
    } else {
        pixmap.fill(Color::TRANSPARENT);
    }
    // Each point projected once; a line with an end behind the eye is cut where it crosses the near
    // plane instead.
    let views: Vec<_> = wire.points.iter().map(|p| projector.view(*p)).collect();
    let screen: Vec<Option<Projected>> = views.iter().map(|v| projector.screen(*v)).collect();
    let (w, h) = (pixmap.width() as f32, pixmap.height() as f32);
    // A line wholly off the picture on one side is not drawn at all (cheaper than clipping it).
    let off = |a: &Projected, b: &Projected| {
        (a.x < 0.0 && b.x < 0.0) || (a.y < 0.0 && b.y < 0.0) || (a.x > w && b.x > w) || (a.y > h && b.y > h)
    };
    let mut paths: Vec<PathBuilder> = Ink::ALL.iter().map(|_| PathBuilder::new()).collect();
    let slot = |ink: Ink| Ink::ALL.iter().position(|k| *k == ink).unwrap_or(0);
    for &(a, b, ink) in &wire.lines {
        let (a, b) = (a as usize, b as usize);
        let ends = match (screen[a], screen[b]) {
            (Some(pa), Some(pb)) => Some((pa, pb)),
            _ => projector.segment(wire.points[a], wire.points[b]),
        };
        let Some((pa, pb)) = ends else { continue };
        if off(&pa, &pb) || !(pa.x.is_finite() && pa.y.is_finite() && pb.x.is_finite() && pb.y.is_finite()) {
            continue;
        }
        let path = &mut paths[slot(ink)];
        path.move_to(pa.x, pa.y);
        path.line_to(pb.x, pb.y);
    }
    let mut dots: Vec<PathBuilder> = Ink::ALL.iter().map(|_| PathBuilder::new()).collect();
    if style.dot > 0 {
        let d = style.dot as f32;
        for &(i, ink) in &wire.dots {
            let Some(p) = screen[i as usize] else { continue };
            // On whole pixels, so that a dot is the same square wherever it falls.
            let (x, y) = ((p.x - d / 2.0).round(), (p.y - d / 2.0).round());
            if x + d < 0.0 || y + d < 0.0 || x > w || y > h {
                continue;
            }
            if let Some(r) = Rect::from_xywh(x, y, d, d) {
                dots[slot(ink)].push_rect(r);
            }
        }
    }
    let stroke = Stroke { width: 0.0, ..Stroke::default() };
    for (k, ink) in Ink::ALL.iter().enumerate() {
        let mut paint = Paint { anti_alias: false, ..Paint::default() };
        paint.set_color(color(palette.ink(*ink)));
        if let Some(path) = std::mem::take(&mut paths[k]).finish() {
            pixmap.stroke_path(&path, &paint, &stroke, Transform::identity(), None);
        }
        if let Some(path) = std::mem::take(&mut dots[k]).finish() {
            pixmap.fill_path(&path, &paint, tiny_skia::FillRule::Winding, Transform::identity(), None);
        }
    }
}

/// A picture as palette indices (0: background), what the terminal encoders take.
#[derive(Debug, Clone, PartialEq)]
pub struct Indexed {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<u8>,
    pub palette: Palette,
}

impl Indexed {
    /// Each pixel's palette index. A pixel of no palette colour (none when drawn by [`draw`]) takes the
    /// nearest one; a transparent pixel is the background.
    pub fn of(pixmap: &Pixmap, palette: &Palette) -> Indexed {
        let keys: Vec<u32> = palette.colors.iter().map(|c| u32::from_le_bytes([c.0[0], c.0[1], c.0[2], 255])).collect();
        let mut last = (u32::MAX, 0u8);
        let pixels = pixmap
            .data()
            .chunks_exact(4)
            .map(|px| {
                if px[3] == 0 {
                    return 0;
                }
                let key = u32::from_le_bytes([px[0], px[1], px[2], px[3]]);
                if key == last.0 {
                    return last.1;
                }
                let k = keys.iter().position(|k| *k == key).map(|k| k as u8).unwrap_or_else(|| nearest(palette, px));
                last = (key, k);
                k
            })
            .collect();
        Indexed { width: pixmap.width(), height: pixmap.height(), pixels, palette: palette.clone() }
    }

    /// A picture whose pixel (x, y) has the palette index `f(x, y)`.
    pub fn from_fn(width: u32, height: u32, palette: Palette, f: impl Fn(u32, u32) -> u8) -> Indexed {
        let pixels = (0..height).flat_map(|y| (0..width).map(move |x| (x, y))).map(|(x, y)| f(x, y)).collect();
        Indexed { width, height, pixels, palette }
    }

    pub fn at(&self, x: u32, y: u32) -> u8 {
        self.pixels[(y * self.width + x) as usize]
    }
}

fn nearest(palette: &Palette, px: &[u8]) -> u8 {
    let d = |c: &Rgb| (0..3).map(|k| (c.0[k] as i32 - px[k] as i32).pow(2)).sum::<i32>();
    palette.colors.iter().enumerate().skip(1).min_by_key(|(_, c)| d(c)).map(|(k, _)| k as u8).unwrap_or(0)
}
