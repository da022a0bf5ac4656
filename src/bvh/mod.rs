//! BVH motion capture: the reader, forward kinematics, and conversion to an H-Anim scene graph.

pub mod read;
pub mod scene;

pub use read::{Bvh, Channel, Joint, read_bytes, read_file};
pub use scene::{ToScene, to_scene};
