//! Properties of the preview's encoders and parsers, on random input: any picture's sixel decodes back
//! to it (icy_sixel's decoder), braille and half blocks have the cells they should, and the camera and
//! theme parsers never panic.

use animdb::render::camera::parse_view;
use animdb::render::cells;
use animdb::render::raster::{Indexed, Palette};
use animdb::render::sixel::{self, SixelOptions};
use animdb::theme::Theme;
use proptest::prelude::*;

fn picture(w: u32, h: u32, seed: &[u8], sparse: bool) -> Indexed {
    let palette = Palette::new(&Theme::default().preview);
    let n = palette.colors.len() as u8;
    Indexed::from_fn(w, h, palette, |x, y| {
        let b = seed[((y * w + x) as usize) % seed.len()];
        // Sparse pictures (most pixels background, as a wireframe's) and dense ones.
        if sparse && !b.is_multiple_of(5) { 0 } else { b % n }
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn any_picture_survives_sixel(
        w in 1u32..70, h in 1u32..40, seed in proptest::collection::vec(any::<u8>(), 1..300),
        sparse in any::<bool>(), transparent in any::<bool>(),
    ) {
        let img = picture(w, h, &seed, sparse);
        let seq = sixel::encode(&img, SixelOptions { transparent, tmux: false });
        let back = icy_sixel::SixelImage::decode(&seq).unwrap();
        prop_assert_eq!(back.width, w as usize);
        // The last band may be made whole by the decoder; nothing is drawn in what it adds.
        prop_assert!(back.height == h as usize || back.height == (h as usize).div_ceil(6) * 6);
        for y in 0..back.height as u32 {
            for x in 0..w {
                let got = &back.pixels[((y * w + x) * 4) as usize..][..4];
                if y >= h {
                    prop_assert_eq!(got[3], 0);
                    continue;
                }
                let k = img.at(x, y);
                if transparent && k == 0 {
                    prop_assert_eq!(got[3], 0, "({}, {}) stays transparent", x, y);
                } else {
                    let c = img.palette.colors[k as usize].0;
                    prop_assert_eq!(got, &[c[0], c[1], c[2], 255][..], "({}, {})", x, y);
                }
            }
        }
        // Inside tmux the sequence is the same, its escapes doubled.
        let wrapped = sixel::encode(&img, SixelOptions { transparent, tmux: true });
        prop_assert_eq!(wrapped.len(), seq.len() + 9 + seq.iter().filter(|b| **b == 0x1b).count());
    }

    #[test]
    fn text_cells_cover_the_picture(w in 1u32..50, h in 1u32..30, seed in proptest::collection::vec(any::<u8>(), 1..100)) {
        let img = picture(w, h, &seed, true);
        let b = cells::braille(&img, false);
        prop_assert_eq!((b.width as u32, b.height as u32), (w.div_ceil(2), h.div_ceil(4)));
        let drawn = img.pixels.iter().filter(|p| **p != 0).count();
        let dots: u32 = b.cells.iter().map(|c| if c.ch == ' ' { 0 } else { (c.ch as u32 - 0x2800).count_ones() }).sum();
        prop_assert_eq!(dots as usize, drawn, "one dot per pixel drawn");
        let hb = cells::halfblocks(&img, true);
        prop_assert_eq!((hb.width as u32, hb.height as u32), (w, h.div_ceil(2)));
        prop_assert_eq!(b.ansi().lines().count(), b.height as usize);
    }

    #[test]
    fn a_fitted_camera_sees_every_corner(
        min in proptest::array::uniform3(-1e4f64..1e4), size in proptest::array::uniform3(0.0f64..1e3),
        yaw in -7.0f64..7.0, pitch in -1.6f64..1.6, ortho in any::<bool>(), fov in 0.2f64..2.5,
        w in 16u32..400, h in 16u32..400,
    ) {
        use animdb::render::camera::{Camera, Projection};
        use animdb::scene::{bounds::Bounds, math::Vec3};
        let b = Bounds { min: Vec3::from(min), max: Vec3::from(min) + Vec3::from(size) };
        let projection = if ortho { Projection::Orthographic { height: 1.0 } } else { Projection::Perspective { fov } };
        let mut c = Camera { yaw, pitch, projection, ..Camera::default() };
        c.fit(&b);
        let p = c.projector(w, h);
        for k in 0..8 {
            let corner = Vec3::new(
                if k & 1 == 0 { b.min.x } else { b.max.x },
                if k & 2 == 0 { b.min.y } else { b.max.y },
                if k & 4 == 0 { b.min.z } else { b.max.z },
            );
            let s = p.project(corner);
            prop_assert!(s.is_some(), "corner {} behind the eye", k);
            let s = s.unwrap();
            prop_assert!((0.0..=w as f32).contains(&s.x) && (0.0..=h as f32).contains(&s.y), "{:?} in {}x{}", s, w, h);
        }
    }

    #[test]
    fn the_view_and_theme_parsers_never_panic(s in ".{0,40}", t in "(orbit:)?[-0-9.,e ]{0,12}") {
        let _ = parse_view(&s);
        let _ = parse_view(&t);
        let _ = Theme::from_toml(&s, "x.toml");
        let _ = Theme::from_toml(&format!("[preview]\n{s}"), "x.toml");
    }
}
