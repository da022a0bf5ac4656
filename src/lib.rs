//! animdb: build new 3D animations by reusing the models and motions of an animation database.
//!
//! This library is the engine; it knows nothing of terminals. The `animdb` binary (CLI, and later the
//! TUI) is a thin layer over it.
//!
//! - [`scene`]: the scene graph (VRML97 nodes, PROTOs, ROUTEs, H-Anim), motions, and time evaluation.
//! - [`vrml`]: reading VRML97 (plain or gzip) with located errors, and writing canonical VRML97.
//! - [`render`]: the wireframe preview (camera, tiny-skia drawing, sixel / braille / half-block output).
//! - [`theme`]: colour themes, built in (`themes/`) and overridden by the user.

pub mod bvh;
pub mod db;
pub mod decimal;
pub mod diagnostic;
pub mod ik;
pub mod lint;
pub mod load;
pub mod mapping;
pub mod ops;
pub mod render;
pub mod sample;
pub mod scene;
pub mod text;
pub mod theme;
pub mod vrml;

pub use scene::Scene;
