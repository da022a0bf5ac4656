//! Raw input: plain text, or gzip recognised by its magic bytes (inflated as it is read, in
//! [`super::read::read_from`]).

pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b])
}
