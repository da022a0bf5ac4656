//! Colour themes: the TOML files of `themes/`, embedded in the binary, and user themes that override
//! one of them key by key.

use serde::Deserialize;

use crate::diagnostic::{Diagnostic, Place, toml_place};

/// The built-in themes, by name; the first is the default.
const BUILTIN: &[(&str, &str)] = &[
    ("dark", include_str!("../themes/dark.toml")),
    ("light", include_str!("../themes/light.toml")),
    ("high-contrast", include_str!("../themes/high-contrast.toml")),
];

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Rgb(pub [u8; 3]);

impl Rgb {
    /// `#rrggbb`.
    pub fn parse(s: &str) -> Option<Rgb> {
        let h = s.strip_prefix('#')?;
        if h.len() != 6 || !h.bytes().all(|b| b.is_ascii_hexdigit()) {
            return None;
        }
        let byte = |k: usize| u8::from_str_radix(&h[k..k + 2], 16).ok();
        Some(Rgb([byte(0)?, byte(2)?, byte(4)?]))
    }

    /// The nearest colour sixel gives exactly in every terminal. Sixel colours are percentages; some
    /// decoders round percent p to the byte (255p + 50) / 100 (libsixel, ImageMagick, icy_sixel), others
    /// truncate to 255p / 100 (xterm). Both agree on the levels where 2.55p has a fraction under one
    /// half: about half of the 101, never more than 4/255 from any byte.
    pub fn sixel_exact(self) -> Rgb {
        Rgb(self.0.map(|c| {
            (0..=100u32)
                .filter(|p| p * 255 % 100 < 50)
                .map(|p| (p * 255 / 100) as u8)
                .min_by_key(|b| (*b as i32 - c as i32).abs())
                .unwrap_or(c)
        }))
    }
}

/// A byte as sixel's nearest percentage.
pub fn percent_of_byte(c: u8) -> u8 {
    ((c as u32 * 100 + 127) / 255) as u8
}

/// A sixel percentage as the byte terminals (xterm, libsixel, ImageMagick) decode it to.
pub fn byte_of_percent(p: u8) -> u8 {
    ((p.min(100) as u32 * 255 + 50) / 100) as u8
}

impl std::fmt::Display for Rgb {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.0[0], self.0[1], self.0[2])
    }
}

impl<'de> Deserialize<'de> for Rgb {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Rgb, D::Error> {
        let s = String::deserialize(d)?;
        Rgb::parse(&s).ok_or_else(|| serde::de::Error::custom(format!("`{s}` is not a colour (#rrggbb)")))
    }
}

/// The wireframe preview's colours.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PreviewColors {
    pub background: Rgb,
    pub grid: Rgb,
    pub axis_x: Rgb,
    pub axis_y: Rgb,
    pub axis_z: Rgb,
    pub geometry: Rgb,
    pub bone: Rgb,
    pub joint: Rgb,
    pub selected: Rgb,
    pub ghost: Rgb,
    pub target: Rgb,
}

/// The terminal application's colours around the preview: what each colour means, not where it goes.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UiColors {
    /// Keys, keywords, the current tab and scene.
    pub accent: Rgb,
    /// A change shown but not yet accepted, the playhead.
    pub pending: Rgb,
    pub error: Rgb,
    /// Labels, borders, notes: what is there to be read second.
    pub dim: Rgb,
    /// The background of a time window (the Timeline's), under text in the terminal's own colour.
    pub window: Rgb,
    /// Text on a ground of `accent` or `pending`.
    pub on_accent: Rgb,
}

#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Theme {
    pub name: String,
    pub ui: UiColors,
    pub preview: PreviewColors,
}

/// WCAG's contrast ratio of two colours (1 to 21), from their relative luminances.
pub fn contrast(a: Rgb, b: Rgb) -> f64 {
    let luminance = |c: Rgb| {
        let lin = |v: u8| {
            let v = v as f64 / 255.0;
            if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
        };
        0.2126 * lin(c.0[0]) + 0.7152 * lin(c.0[1]) + 0.0722 * lin(c.0[2])
    };
    let (x, y) = (luminance(a), luminance(b));
    (x.max(y) + 0.05) / (x.min(y) + 0.05)
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ThemeError {
    #[error("{}", self.diagnostic())]
    Unknown { name: String, suggestion: Option<String> },
    #[error("{}", self.diagnostic())]
    Invalid { origin: String, message: String, place: Option<Box<Place>> },
}

impl ThemeError {
    pub fn diagnostic(&self) -> Diagnostic {
        match self {
            ThemeError::Unknown { name, suggestion } => {
                Diagnostic::error(format!("no theme named {name}")).help(Some(match suggestion {
                    Some(s) => format!("did you mean {s}?"),
                    None => format!("the themes are {}", Theme::names().collect::<Vec<_>>().join(", ")),
                }))
            }
            ThemeError::Invalid { origin, message, place } => {
                let d = Diagnostic::error(message.clone()).origin(origin.clone());
                match place {
                    Some(p) => d.place((**p).clone()),
                    None => d,
                }
            }
        }
    }
}

impl Theme {
    pub fn names() -> impl Iterator<Item = &'static str> {
        BUILTIN.iter().map(|(n, _)| *n)
    }

    /// A built-in theme.
    pub fn builtin(name: &str) -> Result<Theme, ThemeError> {
        let text = BUILTIN.iter().find(|(n, _)| *n == name).map(|(_, t)| *t).ok_or_else(|| ThemeError::Unknown {
            name: name.to_string(),
            suggestion: crate::vrml::error::suggest(name, Theme::names()),
        })?;
        // The embedded files are checked by a test; a broken one is a bug of the build, said as such.
        toml::from_str(text).map_err(|e| ThemeError::Invalid {
            origin: format!("themes/{name}.toml"),
            place: toml_place::of_error(text, &e).map(Box::new),
            message: e.message().to_string(),
        })
    }

    /// A user theme: `base = "NAME"` (dark by default) overridden by every key the text gives. `origin`
    /// (the file's path) starts each error message.
    pub fn from_toml(text: &str, origin: &str) -> Result<Theme, ThemeError> {
        let invalid = |message: String, place: Option<Place>| ThemeError::Invalid {
            origin: origin.to_string(),
            message,
            place: place.map(Box::new),
        };
        // Parsed by itself first, so that a mistake is located in the user's own text.
        let user: toml::Table =
            toml::from_str(text).map_err(|e| invalid(e.message().to_string(), toml_place::of_error(text, &e)))?;
        let base_name = match user.get("base") {
            None => "dark",
            Some(toml::Value::String(s)) => s.as_str(),
            Some(_) => {
                return Err(invalid(
                    "base must be the name of a theme".into(),
                    Some(toml_place::of_key(text, Some(""), "base")),
                ));
            }
        };
        let base_text =
            BUILTIN.iter().find(|(n, _)| *n == base_name).map(|(_, t)| *t).ok_or_else(|| ThemeError::Unknown {
                name: base_name.to_string(),
                suggestion: crate::vrml::error::suggest(base_name, Theme::names()),
            })?;
        let mut merged: toml::Table = toml::from_str(base_text).map_err(|e| invalid(e.message().to_string(), None))?;
        if !user.contains_key("name") {
            merged.insert("name".into(), toml::Value::String(format!("{base_name} (modified)")));
        }
        for (key, value) in user {
            match (key.as_str(), value) {
                ("base", _) => {}
                ("name", v) => {
                    merged.insert(key, v);
                }
                (section, toml::Value::Table(t)) if merged.get(section).is_some_and(toml::Value::is_table) => {
                    let Some(toml::Value::Table(into)) = merged.get_mut(section) else { unreachable!() };
                    for (k, v) in t {
                        if !into.contains_key(&k) {
                            let known: Vec<&str> = into.keys().map(String::as_str).collect();
                            let hint = crate::vrml::error::suggest(&k, known.iter().copied())
                                .map(|s| format!("; did you mean {s}?"))
                                .unwrap_or_default();
                            let place = toml_place::of_key(text, Some(section), &k);
                            return Err(invalid(format!("[{section}] has no key {k}{hint}"), Some(place)));
                        }
                        into.insert(k, v);
                    }
                }
                (other, _) => {
                    let known: Vec<&str> = merged.keys().map(String::as_str).chain(["base"]).collect();
                    let hint = crate::vrml::error::suggest(other, known.iter().copied())
                        .map(|s| format!("; did you mean {s}?"))
                        .unwrap_or_default();
                    let place = toml_place::of_key(text, Some(""), other);
                    return Err(invalid(format!("a theme has no key {other}{hint}"), Some(place)));
                }
            }
        }
        merged.try_into().map_err(|e: toml::de::Error| invalid(e.message().to_string(), None))
    }
}

impl Default for Theme {
    fn default() -> Theme {
        Theme::builtin(BUILTIN[0].0).expect("the default theme reads")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_builtin_theme_reads() {
        for name in Theme::names() {
            let t = Theme::builtin(name).unwrap();
            assert_eq!(t.name, name);
        }
    }

    /// The default theme is read on terminals of either background: every colour of its text reads
    /// at WCAG's 4.5:1 on black and on white alike, and the terminal's own text (white or black) on
    /// its window ground; the preview draws its own ground.
    #[test]
    fn the_default_theme_reads_on_light_and_dark_backgrounds() {
        let ui = Theme::default().ui;
        let (black, white) = (Rgb([0, 0, 0]), Rgb([255, 255, 255]));
        for (role, c) in [
            ("accent", ui.accent),
            ("pending", ui.pending),
            ("error", ui.error),
            ("dim", ui.dim),
            ("window", ui.window),
        ] {
            for ground in [black, white] {
                let r = contrast(c, ground);
                assert!(r >= 4.5, "{role} {c} against {ground}: {r:.2}");
            }
        }
        for ground in [ui.accent, ui.pending] {
            assert!(contrast(ui.on_accent, ground) >= 4.5, "on_accent on {ground}");
        }
        // The measure itself: black on white is 21, a colour on itself 1.
        assert!((contrast(black, white) - 21.0).abs() < 1e-9 && contrast(ui.dim, ui.dim) == 1.0);
    }

    #[test]
    fn a_user_theme_overrides_key_by_key() {
        let t = Theme::from_toml("base = \"light\"\n[preview]\nbone = \"#ff8800\"\n", "mine.toml").unwrap();
        let light = Theme::builtin("light").unwrap();
        assert_eq!(t.preview.bone, Rgb([0xff, 0x88, 0x00]));
        assert_eq!(t.preview.grid, light.preview.grid);
        assert_eq!(t.name, "light (modified)");
    }

    #[test]
    fn mistakes_are_named_with_a_suggestion() {
        let e = Theme::from_toml("[preview]\nbonee = \"#ff8800\"\n", "mine.toml").unwrap_err();
        assert_eq!(
            e.diagnostic().render(crate::diagnostic::Form::Line),
            "mine.toml:2:1: error: [preview] has no key bonee; did you mean bone?"
        );
        assert!(e.to_string().contains("2 | bonee = \"#ff8800\"\n  | ^^^^^"), "{e}");
        let e = Theme::from_toml("[preview]\nbone = \"orange\"\n", "mine.toml").unwrap_err().to_string();
        assert!(e.contains("`orange` is not a colour"), "{e}");
        let e = Theme::from_toml("base = \"drak\"\n", "mine.toml").unwrap_err().to_string();
        assert_eq!(e, "error: no theme named drak\n |\n = help: did you mean dark?");
        let e = Theme::from_toml("[preview\n", "mine.toml").unwrap_err().to_string();
        assert!(e.starts_with("error: ") && e.contains("--> mine.toml:1:"), "{e}");
    }

    #[test]
    fn sixel_exact_colours_survive_percentages_rounded_or_truncated() {
        for c in 0..=255u8 {
            let e = Rgb([c, c, c]).sixel_exact().0[0];
            assert!((e as i32 - c as i32).abs() <= 4, "{c} → {e}");
            let p = percent_of_byte(e) as u32;
            assert_eq!(byte_of_percent(p as u8), e, "rounded");
            assert_eq!((p * 255 / 100) as u8, e, "truncated");
        }
    }
}
