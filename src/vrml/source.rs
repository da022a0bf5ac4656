//! Raw input: plain text, or gzip recognised by its magic bytes and inflated up to a limit.

use std::borrow::Cow;
use std::io::Read;

use super::error::SyntaxErrorKind;

pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&[0x1f, 0x8b])
}

/// The text of a file: as it is, or inflated when it is gzip. A gzip stream that would expand past
/// `limit` bytes is refused rather than read into memory.
pub fn inflate(bytes: &[u8], limit: u64) -> Result<Cow<'_, [u8]>, SyntaxErrorKind> {
    if !is_gzip(bytes) {
        return Ok(Cow::Borrowed(bytes));
    }
    let mut out = Vec::new();
    let decoder = flate2::read::MultiGzDecoder::new(bytes);
    decoder
        .take(limit.saturating_add(1))
        .read_to_end(&mut out)
        .map_err(|e| SyntaxErrorKind::CorruptGzip { reason: e.to_string() })?;
    if out.len() as u64 > limit {
        return Err(SyntaxErrorKind::GzipTooLarge { limit });
    }
    Ok(Cow::Owned(out))
}
