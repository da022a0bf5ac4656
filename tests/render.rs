//! The wireframe preview: sixel that decodes to exactly the pixels drawn (icy_sixel's decoder and
//! ImageMagick's), golden pictures of sample scenes, braille through the CLI, and the silhouette against
//! view3dscene's picture from the same viewpoint.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use animdb::render::camera::{Camera, parse_view};
use animdb::render::raster::Indexed;
use animdb::render::sixel::{self, SixelOptions};
use animdb::render::{Layers, Preview};
use animdb::scene::Scene;
use animdb::theme::Theme;
use common::{animdb, oracle, read_png, stderr, stdout};

/// Table 3's final scene on the sample library, or `None` (skipped) without `../shared`.
fn table3() -> Option<Scene> {
    let text = common::shared_script("table3.ops")?;
    let dir = tempfile::tempdir().unwrap();
    let db = std::cell::RefCell::new(common::sample_store(&dir));
    let s = common::run_on_sample(&db, &text);
    match s.get("Maggie_kickingDog_rollingBall") {
        Some(animdb::ops::session::Value::Graph(g)) => Some(g.clone()),
        _ => panic!("Table 3 made no final scene"),
    }
}

fn fitted(preview: &Preview, t: f64, view: &str, layers: &Layers) -> Camera {
    let (yaw, pitch) = parse_view(view).unwrap();
    let mut c = Camera { yaw, pitch, ..Camera::default() };
    c.fit(&preview.bounds(t, layers).unwrap());
    c
}

/// The picture's RGBA bytes as the decoder gives them: straight alpha, background 0 0 0 0 when
/// transparent.
fn expected_rgba(img: &Indexed, transparent: bool) -> Vec<u8> {
    img.pixels
        .iter()
        .flat_map(|&k| {
            if transparent && k == 0 {
                [0, 0, 0, 0]
            } else {
                let c = img.palette.colors[k as usize].0;
                [c[0], c[1], c[2], 255]
            }
        })
        .collect()
}

#[test]
fn sixel_decodes_to_exactly_the_pixels_drawn() {
    let Some(scene) = table3() else { return };
    let preview = Preview::new(&scene, &Theme::default().preview);
    let layers = Layers::standard();
    let camera = fitted(&preview, 1.5, "orbit:30,20", &layers);
    // An odd size: the last band is cut short and the width is no multiple of anything.
    let pixmap = preview.pixmap(1.5, &camera, &layers, 203, 151);
    let img = Indexed::of(&pixmap, &preview.palette);
    // The picture is the palette's colours only: the drawing made no colour the palette lacks.
    let drawn: Vec<u8> = pixmap.data().to_vec();
    assert_eq!(expected_rgba(&img, false), drawn, "every pixel drawn is a palette colour");
    assert!(img.pixels.iter().filter(|k| **k != 0).count() > 1000, "the scene is drawn");
    for transparent in [false, true] {
        let seq = sixel::encode(&img, SixelOptions { transparent, tmux: false });
        let back = icy_sixel::SixelImage::decode(&seq).unwrap();
        // icy_sixel makes room for a whole band of six rows once anything is drawn in it: rows below
        // the picture may be there, but nothing is drawn in them.
        assert_eq!(back.width, 203);
        assert!([151, 156].contains(&back.height), "{} rows", back.height);
        let (inside, below) = back.pixels.split_at(203 * 151 * 4);
        assert!(inside == expected_rgba(&img, transparent), "icy_sixel decodes (transparent: {transparent})");
        assert!(below.chunks(4).all(|p| p[3] == 0), "nothing is drawn below the picture");
    }
}

#[test]
fn imagemagick_decodes_the_sixel_to_the_same_pixels() {
    let magick = Path::new("/usr/bin/convert");
    if !magick.exists() {
        assert!(std::env::var_os("ANIMDB_REQUIRE_ORACLES").is_none(), "ImageMagick's /usr/bin/convert is missing");
        eprintln!("skipped: /usr/bin/convert (ImageMagick) is not installed");
        return;
    }
    let Some(scene) = table3() else { return };
    let preview = Preview::new(&scene, &Theme::builtin("light").unwrap().preview);
    let layers =
        Layers { selected: animdb::scene::edit::find_all(&scene, None, "dog").first().copied(), ..Layers::standard() };
    let camera = fitted(&preview, 1.0, "side", &layers);
    let img = preview.indexed(1.0, &camera, &layers, 160, 120);
    let dir = tempfile::tempdir().unwrap();
    let six = dir.path().join("x.six");
    std::fs::write(&six, sixel::encode(&img, SixelOptions::default())).unwrap();
    let png = dir.path().join("x.png");
    // A plain PNG: ImageMagick 6.9 turns a decoded sixel into black when asked for png32.
    let run = Command::new(magick).arg(&six).arg(&png).output().unwrap();
    assert!(run.status.success(), "convert: {}", String::from_utf8_lossy(&run.stderr));
    let (w, h, rgba) = read_png(&png);
    assert_eq!((w, h), (160, 120));
    assert!(rgba == expected_rgba(&img, false), "ImageMagick decodes the sixel to the pixels drawn");
}

fn golden_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// Compares a picture with `tests/golden/NAME.png` (written afresh with `ANIMDB_BLESS=1`): at most 0.5%
/// of the pixels may differ, for floating-point differences between machines at line ends.
fn golden(name: &str, pixmap: &tiny_skia::Pixmap) {
    let path = golden_dir().join(format!("{name}.png"));
    if std::env::var_os("ANIMDB_BLESS").is_some() {
        std::fs::create_dir_all(golden_dir()).unwrap();
        pixmap.save_png(&path).unwrap();
        return;
    }
    assert!(path.exists(), "{} is missing: run the test with ANIMDB_BLESS=1 to write it", path.display());
    let (w, h, want) = read_png(&path);
    assert_eq!((w, h), (pixmap.width(), pixmap.height()), "{name}: size");
    let got = pixmap.data();
    let differ = want.chunks(4).zip(got.chunks(4)).filter(|(a, b)| a != b).count();
    if differ * 200 > (w * h) as usize {
        let out = std::env::temp_dir().join(format!("animdb-{name}-actual.png"));
        pixmap.save_png(&out).unwrap();
        panic!(
            "{name}: {differ} of {} pixels differ from {}; this run's picture: {}",
            w * h,
            path.display(),
            out.display()
        );
    }
}

#[test]
fn sample_scenes_match_their_golden_pictures() {
    let theme = Theme::default();
    let cases: [(&str, Scene, f64, &str); 3] = [
        ("dog_kicking_0.22s_side", animdb::sample::scenes::dog_kicking().1, 0.22, "side"),
        ("maggie_on_sofa_front", animdb::sample::scenes::maggie_on_sofa().1, 0.0, "front"),
        ("croquet_top", animdb::sample::scenes::croquet().1, 1.0, "top"),
    ];
    for (name, scene, t, view) in cases {
        let preview = Preview::new(&scene, &theme.preview);
        let layers = Layers::standard();
        let camera = fitted(&preview, t, view, &layers);
        golden(name, &preview.pixmap(t, &camera, &layers, 240, 180));
    }
    let Some(scene) = table3() else { return };
    let preview = Preview::new(&scene, &theme.preview);
    let layers = Layers::standard();
    for t in [0.5, 2.5] {
        let camera = fitted(&preview, 1.5, "orbit:30,20", &layers);
        golden(&format!("table3_{t}s"), &preview.pixmap(t, &camera, &layers, 320, 240));
    }
}

#[test]
fn the_cli_draws_braille_that_changes_with_time() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("kick.wrl");
    std::fs::write(&file, animdb::vrml::write(&animdb::sample::scenes::dog_kicking().1)).unwrap();
    let f = file.to_str().unwrap();
    let at = |t: &str| {
        let o = animdb(&[
            "render",
            f,
            "--braille",
            "--size",
            "60x20",
            "--camera",
            "side",
            "-t",
            t,
            "--bare",
            "--color",
            "truecolor",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    let (a, b) = (at("0"), at("0.22"));
    assert_eq!(a.lines().count(), 20);
    let text = |s: &str| -> String { s.chars().filter(|c| ('\u{2800}'..='\u{28ff}').contains(c)).collect() };
    assert!(text(&a).chars().count() > 30, "the dog is drawn in braille: {a}");
    assert_ne!(text(&a), text(&b), "the paw moves between 0 s and 0.22 s");
    // Escapes give each cell its colour, and every line ends with the colours reset.
    assert!(a.contains("\x1b[0;38;2;") && a.lines().all(|l| l.ends_with("\x1b[0m")));
    // In xterm's 256 colours, or none.
    let o = animdb(&["render", f, "--braille", "--size", "60x20", "--color", "256"]);
    assert!(stdout(&o).contains(";38;5;") && !stdout(&o).contains(";38;2;"));
    let o = animdb(&["render", f, "--braille", "--size", "60x20", "--color", "none"]);
    assert!(!stdout(&o).contains('\x1b') && stdout(&o).lines().count() == 20);
}

#[test]
fn the_cli_writes_png_and_animated_png_and_says_what_is_wrong() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("kick.wrl");
    std::fs::write(&file, animdb::vrml::write(&animdb::sample::scenes::dog_kicking().1)).unwrap();
    let f = file.to_str().unwrap();
    let png = dir.path().join("one.png");
    let o = animdb(&["render", f, "--size", "120x90", "-o", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(read_png(&png).0, 120);
    let o = animdb(&["render", f, "--size", "32x24", "-o", "-"]);
    assert!(o.status.success() && o.stdout.starts_with(b"\x89PNG\r\n"), "a PNG on standard output");
    let apng = dir.path().join("many.png");
    let o = animdb(&["render", f, "--frames", "5", "-o", apng.to_str().unwrap(), "--size", "80x60"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&apng).unwrap()));
    let reader = decoder.read_info().unwrap();
    assert_eq!(reader.info().animation_control().map(|a| a.num_frames), Some(5));
    // A theme file over a built-in one; a mistake in it is named.
    let mine = dir.path().join("mine.toml");
    std::fs::write(&mine, "base = \"light\"\n[preview]\nbone = \"#ff0000\"\n").unwrap();
    let o = animdb(&["render", f, "--theme", mine.to_str().unwrap(), "--size", "32x24", "-o", "-"]);
    assert!(o.status.success(), "{}", stderr(&o));
    std::fs::write(&mine, "[preview]\nbonee = \"#ff0000\"\n").unwrap();
    let o = animdb(&["render", f, "--theme", mine.to_str().unwrap(), "--braille"]);
    assert!(
        stderr(&o).contains("mine.toml:2:1: error: [preview] has no key bonee; did you mean bone?"),
        "{}",
        stderr(&o)
    );
    // A database object by name (a new database is seeded with the sample library).
    let db = dir.path().join("sample.db");
    let o = animdb(&["render", "Dog_kicking", "--db", db.to_str().unwrap(), "--braille", "--size", "40x12"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 12);
    let o = animdb(&["render", "Dog_kiking", "--db", db.to_str().unwrap(), "--braille"]);
    assert!(stderr(&o).contains("did you mean Dog_kicking?"), "{}", stderr(&o));
    // A ghost, a target and the camera on the selection.
    let o = animdb(&[
        "render",
        f,
        "--ghost",
        f,
        "--target",
        "0,0.3,0.5",
        "--select",
        "fl_shoulder",
        "--fit-selection",
        "--braille",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Inside tmux the picture is wrapped for its passthrough.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_animdb"))
        .args(["render", f, "--sixel", "--size", "64x48"])
        .env("TMUX", "/tmp/tmux-0/default,1,0")
        .output()
        .unwrap();
    assert!(o.stdout.starts_with(b"\x1bPtmux;\x1b\x1bP0;1;0q"), "{:?}", String::from_utf8_lossy(&o.stdout[..20]));
    // A sixel stream of frames: one DCS each.
    let o = animdb(&["render", f, "--frames", "3", "--sixel", "--size", "64x48"]);
    assert_eq!(o.stdout.windows(2).filter(|w| w == b"\x1bP").count(), 3);
    for (args, says) in [
        (vec!["render", f, "--camera", "back", "--sixel"], "expected front, side, top or orbit:YAW,PITCH"),
        (vec!["render", f, "--size", "64", "--sixel"], "expected WIDTHxHEIGHT"),
        (vec!["render", "no_such_thing", "--sixel", "--empty"], "neither a file nor an object"),
        (vec!["render", f, "--theme", "drak", "--sixel"], "did you mean dark?"),
        (vec!["render", f, "--select", "nobody", "--sixel"], "no node named nobody"),
        (vec!["render", f, "--time", "nan", "--sixel"], "--time NaN: expected a number of seconds"),
        (vec!["render", f, "--trail", "fl_wirst", "--sixel"], "did you mean"),
        (vec!["render", f], "standard output is no terminal: choose -o FILE.png, --sixel, --braille or --halfblocks"),
        (vec!["render", f, "--target", "1,2", "--sixel"], "--target 1,2: expected X,Y,Z"),
    ] {
        let mut full = args.clone();
        let db = dir.path().join("empty.db");
        full.extend(["--db", db.to_str().unwrap()]);
        let o = animdb(&full);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(stderr(&o).contains(says), "{args:?}: {}", stderr(&o));
    }
}

/// The box around the pixels that differ from the top-left one (the background): x0, y0, x1, y1.
fn silhouette(w: u32, h: u32, rgba: &[u8]) -> (u32, u32, u32, u32) {
    let bg = &rgba[0..3];
    let mut b = (w, h, 0, 0);
    for y in 0..h {
        for x in 0..w {
            let k = ((y * w + x) * 4) as usize;
            if &rgba[k..k + 3] != bg {
                b = (b.0.min(x), b.1.min(y), b.2.max(x), b.3.max(y));
            }
        }
    }
    b
}

#[test]
fn the_silhouette_agrees_with_view3dscene_from_the_same_viewpoint() {
    let Some(_) = oracle("view3dscene") else { return };
    let dir = tempfile::tempdir().unwrap();
    let theme = Theme::default();
    // An Extrusion along a bent spine, scaled and turned, beside an ElevationGrid: the geometries
    // whose points animdb works out itself.
    let grids = animdb::vrml::read_str(
        "#VRML V2.0 utf8\n\
         Shape { geometry Extrusion { spine [0 0 0, 0 1 0, 0.8 1.6 0, 1.8 1.8 0.5] \
           crossSection [0.3 0, 0 0.2, -0.3 0, 0 -0.2, 0.3 0] scale [1 1, 0.8 0.8, 0.6 1.2, 0.4 0.4] \
           orientation [0 1 0 0, 0 1 0 0.4, 0 1 0 0.8, 0 1 0 1.2] } }\n\
         Transform { translation -2 0 -1 children Shape { geometry ElevationGrid { xDimension 4 zDimension 3 \
           xSpacing 0.4 zSpacing 0.5 height [0 0.2 0.5 0.1, 0.3 0.9 0.4 0, 0 0.1 0.2 0.6] } } }",
    )
    .unwrap()
    .scene;
    let mut cases = vec![
        ("dog".to_string(), animdb::sample::scenes::dog_kicking().1, 0.22, "orbit:60,15"),
        ("croquet".to_string(), animdb::sample::scenes::croquet().1, 0.0, "orbit:-30,25"),
        ("grids".to_string(), grids.clone(), 0.0, "orbit:25,20"),
        ("grids_above".to_string(), grids, 0.0, "orbit:-70,60"),
    ];
    // Table 3's final scene as the session holds it, against view3dscene playing the VRML animdb writes
    // for it (on one master clock): the ball by the dog, then rolled away.
    if let Some(t3) = table3() {
        cases.push(("table3_1.2s".into(), t3.clone(), 1.2, "orbit:30,20"));
        cases.push(("table3_2.8s".into(), t3, 2.8, "orbit:-20,30"));
    }
    for (name, scene, t, view) in cases {
        let preview = Preview::new(&scene, &theme.preview);
        let layers = Layers::default();
        let camera = fitted(&preview, t, view, &layers);
        // The same scene with the camera's viewpoint first (the one a browser binds) and a black sky.
        let (pos, ori, fov) = camera.viewpoint();
        let text = animdb::ops::generate::vrml(&scene);
        let (header, rest) = text.split_once('\n').unwrap();
        let file = dir.path().join(format!("{name}.wrl"));
        std::fs::write(
            &file,
            format!(
                "{header}\nViewpoint {{ position {} {} {} orientation {} {} {} {} fieldOfView {fov} }}\n\
                 Background {{ skyColor 0 0 0 }}\nNavigationInfo {{ headlight TRUE }}\n{rest}",
                pos[0], pos[1], pos[2], ori[0], ori[1], ori[2], ori[3]
            ),
        )
        .unwrap();
        let (w, h, theirs) = common::view3dscene(&file, t, &dir.path().join(format!("{name}.png"))).unwrap();
        let ours = preview.pixmap(t, &camera, &layers, w, h);
        let a = silhouette(w, h, &theirs);
        let b = silhouette(w, h, ours.data());
        // Within 3% of the picture's width on every side.
        let tol = (w as f64 * 0.03).ceil() as i64;
        let d = [a.0 as i64 - b.0 as i64, a.1 as i64 - b.1 as i64, a.2 as i64 - b.2 as i64, a.3 as i64 - b.3 as i64];
        assert!(
            d.iter().all(|d| d.abs() <= tol),
            "{name}: view3dscene's silhouette {a:?}, animdb's {b:?} (tolerance {tol} px)"
        );
        eprintln!("{name}: view3dscene {a:?}, animdb {b:?}");
        assert!(a.2 > a.0 + 20 && a.3 > a.1 + 20, "{name}: view3dscene drew the scene: {a:?}");
    }
}

#[test]
fn selection_ghost_and_target_are_drawn_in_their_colours() {
    let scene = animdb::sample::scenes::dog_kicking().1;
    let theme = Theme::default();
    let preview = Preview::new(&scene, &theme.preview);
    let count = |layers: &Layers, camera: &Camera, ink: animdb::render::wire::Ink| {
        let img = preview.indexed(0.2, camera, layers, 200, 150);
        let k = img.palette.colors.iter().position(|c| *c == img.palette.ink(ink)).unwrap() as u8;
        img.pixels.iter().filter(|p| **p == k).count()
    };
    use animdb::render::wire::Ink;
    let plain = Layers::standard();
    let camera = fitted(&preview, 0.2, "side", &plain);
    assert_eq!(count(&plain, &camera, Ink::Selected), 0);
    assert_eq!(count(&plain, &camera, Ink::Ghost), 0);

    // The front left leg selected: its bones and shapes change colour, and the selection's box is the
    // leg's, well inside the dog's.
    let leg = animdb::scene::edit::find_all(&scene, None, "fl_shoulder");
    let selected = Layers { selected: leg.first().copied(), ..Layers::standard() };
    assert!(count(&selected, &camera, Ink::Selected) > 50);
    let (sel, all) = (preview.selection_bounds(0.2, &selected).unwrap(), preview.bounds(0.2, &selected).unwrap());
    assert!(sel.size().norm() < all.size().norm() * 0.6, "{sel:?} in {all:?}");
    let mut close = camera;
    close.fit(&sel);
    assert!(count(&selected, &close, Ink::Selected) > count(&selected, &camera, Ink::Selected) * 2, "fitted closer");

    // The motion at another time as the ghost, and an IK target whose centre is drawn where the camera
    // puts it.
    let target = animdb::scene::math::Vec3::new(0.1, 0.25, 0.5);
    let layers = Layers { ghost: Some(preview.scene_wire(0.0, &plain)), targets: vec![target], ..Layers::standard() };
    assert!(count(&layers, &camera, Ink::Ghost) > 50);
    let img = preview.indexed(0.2, &camera, &layers, 200, 150);
    let at = camera.projector(200, 150).project(target).unwrap();
    assert_eq!(img.palette.colors[img.at(at.x as u32, at.y as u32) as usize], img.palette.ink(Ink::Target));

    // The paw's path over the kick, as the motion's own pose report gives it, drawn as a trail.
    let paw = animdb::scene::edit::find_all(&scene, None, "fl_wrist")[0];
    let times = animdb::render::playback::spread(0.0, 1.5, 16);
    let path = preview.path_of(paw, &times, &Default::default());
    let report = animdb::scene::summary::pose(&scene, 0.9, None);
    let at_09 = report.joints.iter().find(|j| j.name == "fl_wrist").unwrap().position;
    let k = times.iter().position(|t| (*t - 0.9).abs() < 1e-9).unwrap();
    assert!((path[k] - animdb::scene::math::Vec3::new(at_09[0], at_09[1], at_09[2])).norm() < 1e-6);
    let rise = path.iter().map(|p| p.y).fold(f64::MIN, f64::max) - path[0].y;
    assert!(rise > 0.1, "the paw goes up {rise} m");
    let layers = Layers { trails: vec![(path, Ink::Target)], ..Layers::default() };
    let w = preview.wire(0.2, &layers);
    assert_eq!(w.lines.iter().filter(|l| l.2 == Ink::Target).count(), 15);
}

#[test]
fn every_corpus_file_is_drawn_and_its_motion_shows() {
    let files: Vec<PathBuf> =
        [common::corpus_files("vrml", "wrl"), common::corpus_files("bvh", "bvh")].into_iter().flatten().collect();
    let theme = Theme::default();
    for f in files {
        let scene = animdb::load::read_scene(&f, &Default::default()).unwrap().parsed.scene;
        // Motions in the wild mostly wait for a TouchSensor: each file's longest motion is played alone.
        let motions = animdb::scene::motion::motions(&scene);
        let first = motions.iter().max_by(|a, b| a.duration.total_cmp(&b.duration)).map(|m| m.sensor);
        let layers =
            Layers { clocks: animdb::scene::eval::EvalOptions { solo: first, context: None }, ..Layers::default() };
        let preview = Preview::new(&scene, &theme.preview);
        let (_, end) = animdb::render::playback::span(&scene, &layers.clocks).unwrap_or((0.0, 0.0));
        // A third of the way: some motions in the wild are back where they started halfway.
        let times = [0.0, end / 3.0];
        // One camera for both times, seeing where everything goes.
        let mut camera = Camera { yaw: 0.6, pitch: 0.3, ..Camera::default() };
        let boxes: Vec<_> = times
            .iter()
            .map(|t| preview.bounds(*t, &layers).unwrap_or_else(|| panic!("{}: nothing to draw at {t}", f.display())))
            .collect();
        let b = animdb::scene::bounds::Bounds {
            min: boxes[0].min.inf(&boxes[1].min),
            max: boxes[0].max.sup(&boxes[1].max),
        };
        camera.fit(&b);
        let mut pictures = Vec::new();
        for t in times {
            let img = preview.indexed(t, &camera, &layers, 96, 72);
            let drawn = img.pixels.iter().filter(|p| **p != 0).count();
            assert!(drawn > 10, "{}: {drawn} pixels drawn at {t} s", f.display());
            pictures.push(img.pixels);
        }
        if first.is_some() && end > 0.0 {
            assert!(pictures[0] != pictures[1], "{}: the motion shows", f.display());
        }
    }
}

#[test]
fn the_grid_stays_put_during_playback_when_given_an_extent() {
    // A ball rolling 10 m.
    let scene = animdb::vrml::read_str(
        "#VRML V2.0 utf8\nDEF T TimeSensor { cycleInterval 2 }\n\
         DEF P PositionInterpolator { key [0 1] keyValue [0 0.1 0, 10 0.1 0] }\n\
         DEF Ball Transform { children Shape { geometry Sphere { radius 0.1 } } }\n\
         ROUTE T.fraction_changed TO P.set_fraction\nROUTE P.value_changed TO Ball.set_translation",
    )
    .unwrap()
    .scene;
    let preview = Preview::new(&scene, &Theme::default().preview);
    use animdb::render::wire::Ink;
    let grid = |t: f64, layers: &Layers| -> Vec<[i64; 6]> {
        let w = preview.wire(t, layers);
        let q = |v: f64| (v * 1000.0).round() as i64;
        w.lines
            .iter()
            .filter(|l| l.2 == Ink::Grid)
            .map(|l| {
                let (a, b) = (w.points[l.0 as usize], w.points[l.1 as usize]);
                [q(a.x), q(a.y), q(a.z), q(b.x), q(b.y), q(b.z)]
            })
            .collect()
    };
    let (start, end) = animdb::render::playback::span(&scene, &Default::default()).unwrap();
    let free = Layers::standard();
    assert!(grid(start, &free) != grid(end, &free), "a grid sized to each frame moves with the ball");
    let all = [start, end].map(|t| preview.bounds(t, &free).unwrap());
    let extent = animdb::scene::bounds::Bounds { min: all[0].min.inf(&all[1].min), max: all[0].max.sup(&all[1].max) };
    let fixed = Layers { extent: Some(extent), ..Layers::standard() };
    assert_eq!(grid(start, &fixed), grid(end, &fixed));
}
