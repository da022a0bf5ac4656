//! The application over a slow link: the real binary in a pseudo-terminal (util-linux `script`),
//! whose output this benchmark reads at a fixed rate, so that the application's writes block as they
//! do when SSH or a slow network cannot carry more. Measured: the time from a key (`?`, the help)
//! to its answer on the screen while a scene plays, through a link of 1 MB/s, beside the same key
//! with the scene paused (the floor: nothing but the key's own frame to send). Printed: the bytes
//! a second of playback sends at the default size, sixel and braille, unthrottled and at 1 MB/s,
//! and how many pictures a second sixel playback got through.

#[path = "../tests/common/pty.rs"]
mod pty;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use pty::{Link, SIXEL_TERMINAL};

/// The application on Nancy_walking with the preview `preview`, its first frames and the probe's
/// answers out of the way.
fn open(cols: u16, rows: u16, rate: Option<f64>, preview: &str) -> Link {
    let l = Link::open(
        cols,
        rows,
        rate,
        SIXEL_TERMINAL,
        &format!("ANIMDB_PREVIEW={preview}"),
        &format!("tui {SCENE}"),
        b"Scene Graph:",
    );
    std::thread::sleep(Duration::from_millis(800));
    l
}

const SCENE: &str = "Nancy_walking";
const MB: f64 = 1_000_000.0;

fn link(c: &mut Criterion) {
    if !pty::available() {
        eprintln!("skipped: no script (util-linux)");
        return;
    }
    for (cols, rows) in [(80, 24), (160, 48)] {
        for preview in ["braille", "sixel"] {
            for rate in [None, Some(MB), Some(MB / 4.0)] {
                let l = open(cols, rows, rate, preview);
                let (bytes, pictures) = l.playback(4.0);
                let through = rate.map(|r| format!("{} kB/s", r / 1000.0)).unwrap_or("unthrottled".into());
                let pics = if preview == "sixel" { format!(", {pictures:.1} pictures/s") } else { String::new() };
                eprintln!("playback {cols}x{rows} {preview} {through}: {:.1} kB/s{pics}", bytes / 1000.0);
            }
        }
    }
    let mut g = c.benchmark_group("link");
    g.sample_size(10).warm_up_time(Duration::from_millis(100)).measurement_time(Duration::from_secs(8));
    for (rate, preview) in [(MB, "braille"), (MB, "sixel"), (MB / 4.0, "sixel")] {
        let l = open(160, 48, Some(rate), preview);
        let at = format!("{}kBps", rate / 1000.0);
        g.bench_function(format!("key_to_screen_{at}_paused_{preview}"), |b| {
            b.iter_custom(|n| (0..n).map(|_| l.help_latency()).sum())
        });
        l.key(b" ");
        std::thread::sleep(Duration::from_millis(500));
        g.bench_function(format!("key_to_screen_{at}_playing_{preview}"), |b| {
            b.iter_custom(|n| (0..n).map(|_| l.help_latency()).sum())
        });
    }
    g.finish();
}

criterion_group!(benches, link);
criterion_main!(benches);
