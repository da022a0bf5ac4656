//! One preview frame of Table 3's final scene, end to end: evaluate at t, build the wire, rasterize with
//! tiny-skia, encode. At 640 × 480 as sixel, at 160 × 48 cells as braille; and icy_sixel encoding the
//! same picture, as the peer.

mod common;

use std::hint::black_box;

use animdb::render::camera::Camera;
use animdb::render::raster::Indexed;
use animdb::render::sixel::{self, SixelOptions};
use animdb::render::{Layers, Preview, cells};
use criterion::{Criterion, criterion_group, criterion_main};

fn table3() -> Option<animdb::Scene> {
    let text = common::table3_script()?;
    let dir = tempfile::tempdir().unwrap();
    let store = common::sample_store(&dir);
    let mut s = animdb::ops::session::Session::new(&store);
    for st in animdb::ops::parse_script(&text).unwrap() {
        s.execute(&st.statement).unwrap();
    }
    match s.get("Maggie_kickingDog_rollingBall") {
        Some(animdb::ops::session::Value::Graph(g)) => Some(g.clone()),
        _ => panic!("no final scene"),
    }
}

fn render(c: &mut Criterion) {
    let Some(scene) = table3() else { return };
    let theme = animdb::theme::Theme::default();
    let preview = Preview::new(&scene, &theme.preview);
    let layers = Layers::standard();
    let mut camera = Camera { yaw: 0.5, pitch: 0.35, ..Camera::default() };
    camera.fit(&preview.bounds(1.5, &layers).unwrap());
    // Frames at times spread over the scene's three seconds, as playback asks for them.
    let times: Vec<f64> = (0..90).map(|k| k as f64 / 30.0).collect();
    let next = {
        let mut k = 0;
        move || {
            k = (k + 1) % times.len();
            times[k]
        }
    };

    let mut pixmap = tiny_skia::Pixmap::new(640, 480).unwrap();
    preview.draw(1.5, &camera, &layers, &mut pixmap);
    let img = Indexed::of(&pixmap, &preview.palette);
    let ours = sixel::encode(&img, SixelOptions::default());
    let rgba = pixmap.data().to_vec();
    let peer = icy_sixel::SixelImage::from_rgba(rgba.clone(), 640, 480).encode().unwrap();
    let mut small = tiny_skia::Pixmap::new(320, 192).unwrap();
    preview.draw(1.5, &camera, &layers, &mut small);
    let b = cells::braille(&Indexed::of(&small, &preview.palette), true);
    let w = preview.wire(1.5, &layers);
    eprintln!(
        "a frame: {} lines, {} dots; bytes: animdb sixel {} (640x480), icy_sixel {}, braille 160x48 {} (with colours)",
        w.lines.len(),
        w.dots.len(),
        ours.len(),
        peer.len(),
        b.ansi().len()
    );

    let mut g = c.benchmark_group("preview_frame");
    let mut t = next.clone();
    g.bench_function("sixel_640x480", |bch| {
        bch.iter(|| {
            preview.draw(t(), &camera, &layers, &mut pixmap);
            let img = Indexed::of(&pixmap, &preview.palette);
            black_box(sixel::encode(&img, SixelOptions::default()))
        })
    });
    let mut t = next.clone();
    g.bench_function("braille_160x48", |bch| {
        bch.iter(|| {
            preview.draw(t(), &camera, &layers, &mut small);
            let img = Indexed::of(&small, &preview.palette);
            black_box(cells::braille(&img, true).ansi())
        })
    });
    let mut t = next.clone();
    g.bench_function("evaluate_and_wire", |bch| bch.iter(|| black_box(preview.wire(t(), &layers))));
    g.finish();

    let mut g = c.benchmark_group("sixel_encode_640x480");
    g.bench_function("animdb", |bch| bch.iter(|| black_box(sixel::encode(&img, SixelOptions::default()))));
    g.bench_function("icy_sixel", |bch| {
        bch.iter(|| black_box(icy_sixel::SixelImage::from_rgba(rgba.clone(), 640, 480).encode().unwrap()))
    });
    g.finish();
}

criterion_group!(benches, render);
criterion_main!(benches);
