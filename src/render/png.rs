//! Frames as PNG: one picture, or several as an animated PNG (APNG) that plays in a web browser.

use tiny_skia::Pixmap;

/// Straight (not premultiplied) RGBA bytes of a picture.
fn rgba(p: &Pixmap) -> Vec<u8> {
    p.pixels()
        .iter()
        .flat_map(|c| {
            let c = c.demultiply();
            [c.red(), c.green(), c.blue(), c.alpha()]
        })
        .collect()
}

/// One PNG of each frame in turn, shown `1 / fps` seconds each and looping; a single frame is a plain
/// PNG. Every frame must be of the first one's size.
pub fn encode(frames: &[Pixmap], fps: f64) -> Result<Vec<u8>, String> {
    let first = frames.first().ok_or("no frames to write")?;
    let mut out = Vec::new();
    encode_to(&mut out, (first.width(), first.height()), frames.len(), fps, frames.iter().cloned().map(Ok))?;
    Ok(out)
}

/// The same, written to `out` as the frames come: `count` frames of `size`, each made only when it
/// is written, so that ten thousand frames of 2000 × 2000 take the memory of one. A frame that
/// cannot be made ends the writing with its error.
pub fn encode_to<W: std::io::Write>(
    out: W,
    (w, h): (u32, u32),
    count: usize,
    fps: f64,
    frames: impl Iterator<Item = Result<Pixmap, String>>,
) -> Result<(), String> {
    if count == 0 {
        return Err("no frames to write".into());
    }
    let mut enc = ::png::Encoder::new(out, w, h);
    enc.set_color(::png::ColorType::Rgba);
    enc.set_depth(::png::BitDepth::Eight);
    let err = |e: ::png::EncodingError| e.to_string();
    if count > 1 {
        enc.set_animated(count as u32, 0).map_err(err)?;
        // The delay as a fraction of a second, in thousandths.
        let ms = (1000.0 / if fps > 0.0 { fps } else { 30.0 }).round().clamp(1.0, 65535.0) as u16;
        enc.set_frame_delay(ms, 1000).map_err(err)?;
    }
    let mut writer = enc.write_header().map_err(err)?;
    let mut written = 0;
    for f in frames.take(count) {
        let f = f?;
        if (f.width(), f.height()) != (w, h) {
            return Err(format!("frames of {}x{} and {w}x{h} in one animation", f.width(), f.height()));
        }
        writer.write_image_data(&rgba(&f)).map_err(err)?;
        written += 1;
    }
    if written != count {
        return Err(format!("{written} frames of the {count} announced"));
    }
    writer.finish().map_err(err)
}

/// What a PNG file holds, read from the file: for reports of what was written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Written {
    pub width: u32,
    pub height: u32,
    /// 1 for a still picture.
    pub frames: u32,
}

/// Reads the header of the PNG at `path` (and its animation control, if any).
pub fn written(path: &std::path::Path) -> Result<Written, String> {
    let file = std::fs::File::open(path).map_err(|e| e.to_string())?;
    let reader = png::Decoder::new(std::io::BufReader::new(file)).read_info().map_err(|e| e.to_string())?;
    let info = reader.info();
    let frames = info.animation_control().map_or(1, |a| a.num_frames);
    Ok(Written { width: info.width, height: info.height, frames })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn what_is_written_is_read_back() {
        let dir = tempfile::tempdir().unwrap();
        for count in [1usize, 3] {
            let path = dir.path().join(format!("{count}.png"));
            let frames = (0..count).map(|_| Ok(Pixmap::new(8, 5).unwrap()));
            encode_to(std::fs::File::create(&path).unwrap(), (8, 5), count, 10.0, frames).unwrap();
            assert_eq!(written(&path).unwrap(), Written { width: 8, height: 5, frames: count as u32 });
        }
    }
}
