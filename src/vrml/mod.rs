//! VRML97 in and out: the reader (nom, gzip, located errors) and the canonical writer.

mod defs;
pub mod error;
pub mod lex;
pub mod read;
pub mod source;
pub mod stream;
pub mod write;

pub use error::{ReadError, SyntaxError, SyntaxErrorKind, Warning};
pub use read::{Parsed, ReadOptions, read_bytes, read_bytes_at, read_file, read_from, read_str};
pub use write::{write, write_node};
