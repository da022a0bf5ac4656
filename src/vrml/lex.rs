//! Tokens of the VRML97 classic encoding, as nom parsers over bytes.
//!
//! Whitespace in VRML97 includes commas and `#` comments. The number scanners are the hot path of the
//! reader (a mesh is mostly numbers), so they look at bytes directly and hand floats to `fast-float2`.

use nom::IResult;
use nom::bytes::complete::take_while;

use super::error::SyntaxErrorKind;

/// The reader's nom error: where (as the length of the input left) and what.
#[derive(Debug, Clone, PartialEq)]
pub struct PErr {
    pub rest_len: usize,
    pub kind: SyntaxErrorKind,
}

impl<'a> nom::error::ParseError<&'a [u8]> for PErr {
    fn from_error_kind(input: &'a [u8], kind: nom::error::ErrorKind) -> Self {
        PErr {
            rest_len: input.len(),
            kind: SyntaxErrorKind::Unexpected { expected: format!("{kind:?}").to_lowercase(), found: describe(input) },
        }
    }

    fn append(_: &'a [u8], _: nom::error::ErrorKind, other: Self) -> Self {
        other
    }
}

pub type PResult<'a, T> = IResult<&'a [u8], T, PErr>;

/// A recoverable error: the caller may try something else here.
pub fn soft<'a, T>(i: &'a [u8], expected: &str) -> PResult<'a, T> {
    Err(nom::Err::Error(PErr {
        rest_len: i.len(),
        kind: SyntaxErrorKind::Unexpected { expected: expected.into(), found: describe(i) },
    }))
}

/// A hard error: the input is wrong here.
pub fn hard<'a, T>(i: &'a [u8], kind: SyntaxErrorKind) -> PResult<'a, T> {
    Err(nom::Err::Failure(PErr { rest_len: i.len(), kind }))
}

pub fn expected<'a, T>(i: &'a [u8], what: &str) -> PResult<'a, T> {
    let at = skip_ws(i);
    if at.is_empty() {
        hard(at, SyntaxErrorKind::UnexpectedEof { expected: what.into() })
    } else {
        hard(at, SyntaxErrorKind::Unexpected { expected: what.into(), found: describe(at) })
    }
}

/// Turns a soft error into a hard one with a better description of what was expected.
pub fn commit<'a, T>(r: PResult<'a, T>, i: &'a [u8], what: &str) -> PResult<'a, T> {
    match r {
        Err(nom::Err::Error(_)) => expected(i, what),
        other => other,
    }
}

/// How the next token looks, for "found …" in messages.
pub fn describe(i: &[u8]) -> String {
    let i = skip_ws(i);
    let Some(&b) = i.first() else { return "end of file".into() };
    if b == b'"' {
        let end = i[1..].iter().position(|&c| c == b'"').map(|p| p + 2).unwrap_or(i.len()).min(40);
        return format!("`{}`", String::from_utf8_lossy(&i[..end]));
    }
    let n = if is_id_rest(b) || b == b'.' {
        i.iter().take_while(|&&c| is_id_rest(c) || c == b'.').count().min(40)
    } else {
        1
    };
    format!("`{}`", String::from_utf8_lossy(&i[..n.max(1)]))
}

#[inline]
pub fn skip_ws(i: &[u8]) -> &[u8] {
    let mut p = 0;
    while p < i.len() {
        match i[p] {
            b' ' | b'\t' | b'\r' | b'\n' | b',' => p += 1,
            b'#' => {
                while p < i.len() && i[p] != b'\n' && i[p] != b'\r' {
                    p += 1;
                }
            }
            _ => break,
        }
    }
    &i[p..]
}

#[inline]
pub fn is_id_rest(b: u8) -> bool {
    !(b <= 0x20 || matches!(b, b'"' | b'#' | b'\'' | b',' | b'.' | b'[' | b'\\' | b']' | b'{' | b'}' | 0x7f))
}

#[inline]
pub fn is_id_first(b: u8) -> bool {
    is_id_rest(b) && !(b.is_ascii_digit() || b == b'+' || b == b'-')
}

/// An identifier (node type, DEF name, field name, keyword).
pub fn ident(i: &[u8]) -> PResult<'_, &[u8]> {
    let i = skip_ws(i);
    match i.first() {
        Some(&b) if is_id_first(b) => take_while(is_id_rest)(i),
        _ => soft(i, "a name"),
    }
}

/// A single punctuation byte such as `{` or `]`.
pub fn sym(c: u8) -> impl Fn(&[u8]) -> PResult<'_, ()> {
    move |i: &[u8]| {
        let i = skip_ws(i);
        match i.first() {
            Some(&b) if b == c => Ok((&i[1..], ())),
            _ => soft(i, &format!("`{}`", c as char)),
        }
    }
}

/// Whether the input (after whitespace) starts with the byte `c`.
#[inline]
pub fn peek(i: &[u8], c: u8) -> bool {
    skip_ws(i).first() == Some(&c)
}

/// Whether the input (after whitespace) starts with the keyword `kw` as a whole word.
pub fn peek_word(i: &[u8], kw: &[u8]) -> bool {
    let i = skip_ws(i);
    i.starts_with(kw) && i.get(kw.len()).is_none_or(|&b| !is_id_rest(b))
}

/// Length of the number token at the start of `i`: `[+-]? (d+ [. d*] | . d+) ([eE] [+-]? d+)?`.
#[inline]
fn number_len(i: &[u8]) -> usize {
    let mut p = 0;
    if matches!(i.first(), Some(b'+' | b'-')) {
        p = 1;
    }
    let int_start = p;
    while p < i.len() && i[p].is_ascii_digit() {
        p += 1;
    }
    let mut digits = p - int_start;
    if p < i.len() && i[p] == b'.' {
        let frac_start = p + 1;
        let mut q = frac_start;
        while q < i.len() && i[q].is_ascii_digit() {
            q += 1;
        }
        digits += q - frac_start;
        if digits > 0 {
            p = q;
        }
    }
    if digits == 0 {
        return 0;
    }
    if p < i.len() && (i[p] == b'e' || i[p] == b'E') {
        let mut q = p + 1;
        if q < i.len() && (i[q] == b'+' || i[q] == b'-') {
            q += 1;
        }
        let exp_start = q;
        while q < i.len() && i[q].is_ascii_digit() {
            q += 1;
        }
        if q > exp_start {
            p = q;
        }
    }
    p
}

/// Whether a number starts here (after whitespace).
pub fn peek_number(i: &[u8]) -> bool {
    number_len(skip_ws(i)) > 0
}

pub fn float32(i: &[u8]) -> PResult<'_, f32> {
    float(i)
}

pub fn float64(i: &[u8]) -> PResult<'_, f64> {
    float(i)
}

fn float<T: fast_float2::FastFloat + Copy + Into<f64>>(i: &[u8]) -> PResult<'_, T> {
    let i = skip_ws(i);
    let n = number_len(i);
    if n == 0 {
        return soft(i, "a number");
    }
    match fast_float2::parse::<T, _>(&i[..n]) {
        // Kept, an infinity would be written out as no VRML reader (this one included) takes back.
        Ok(v) if !Into::<f64>::into(v).is_finite() => {
            hard(i, SyntaxErrorKind::NumberOverflow { text: String::from_utf8_lossy(&i[..n.min(40)]).into_owned() })
        }
        Ok(v) => Ok((&i[n..], v)),
        Err(_) => soft(i, "a number"),
    }
}

/// A decimal or `0x` hexadecimal integer. Hex values up to 0xFFFFFFFF are accepted (SFImage pixels) and
/// wrap into the i32 range as VRML97 intends.
pub fn int32(i: &[u8]) -> PResult<'_, i32> {
    let i = skip_ws(i);
    let (neg, mut p) = match i.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    if i.len() > p + 1 && i[p] == b'0' && (i[p + 1] == b'x' || i[p + 1] == b'X') {
        let start = p + 2;
        let mut q = start;
        let mut v: u64 = 0;
        while q < i.len() && i[q].is_ascii_hexdigit() {
            v = v.saturating_mul(16).saturating_add((i[q] as char).to_digit(16).unwrap_or(0) as u64);
            q += 1;
        }
        if q == start {
            return soft(i, "an integer");
        }
        if v > u32::MAX as u64 {
            return hard(i, SyntaxErrorKind::IntegerOverflow { text: String::from_utf8_lossy(&i[..q]).into() });
        }
        let v = v as u32 as i32;
        return Ok((&i[q..], if neg { v.wrapping_neg() } else { v }));
    }
    let start = p;
    let mut v: i64 = 0;
    while p < i.len() && i[p].is_ascii_digit() {
        v = v.saturating_mul(10).saturating_add((i[p] - b'0') as i64);
        p += 1;
    }
    if p == start {
        return soft(i, "an integer");
    }
    if p < i.len() && matches!(i[p], b'.' | b'e' | b'E') {
        return soft(i, "an integer");
    }
    let v = if neg { -v } else { v };
    if v < i32::MIN as i64 || v > i32::MAX as i64 {
        return hard(i, SyntaxErrorKind::IntegerOverflow { text: String::from_utf8_lossy(&i[..p]).into() });
    }
    Ok((&i[p..], v as i32))
}

/// A double-quoted string; `\"` and `\\` are the escapes. Strings may span lines.
pub fn string(i: &[u8]) -> PResult<'_, String> {
    let i = skip_ws(i);
    if i.first() != Some(&b'"') {
        return soft(i, "a string");
    }
    let mut out = Vec::new();
    let mut p = 1;
    let mut run = 1;
    while p < i.len() {
        match i[p] {
            b'\\' if p + 1 < i.len() => {
                out.extend_from_slice(&i[run..p]);
                out.push(i[p + 1]);
                p += 2;
                run = p;
            }
            b'"' => {
                out.extend_from_slice(&i[run..p]);
                let s = match String::from_utf8(out) {
                    Ok(s) => s,
                    Err(e) => String::from_utf8_lossy(e.as_bytes()).into_owned(),
                };
                return Ok((&i[p + 1..], s));
            }
            _ => p += 1,
        }
    }
    hard(i, SyntaxErrorKind::UnterminatedString)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(float32(b" .5 ").unwrap().1, 0.5);
        assert_eq!(float32(b"-3.").unwrap().1, -3.0);
        assert_eq!(float32(b"1e3,").unwrap().1, 1000.0);
        assert_eq!(float32(b"+2.5E-1]").unwrap().1, 0.25);
        assert!(float32(b"-x").is_err());
        assert!(float32(b".").is_err());
        assert_eq!(int32(b"0xFF").unwrap().1, 255);
        assert_eq!(int32(b"0xFFFFFFFF").unwrap().1, -1);
        assert_eq!(int32(b"-12 ").unwrap().1, -12);
        assert!(int32(b"1.5").is_err());
        assert!(matches!(int32(b"99999999999"), Err(nom::Err::Failure(_))));
    }

    #[test]
    fn strings_and_comments() {
        assert_eq!(string(b" \"a\\\"b\" ").unwrap().1, "a\"b");
        assert_eq!(string(b"\"line\nnext\"").unwrap().1, "line\nnext");
        assert!(matches!(string(b"\"open"), Err(nom::Err::Failure(_))));
        assert_eq!(skip_ws(b" , # c\n x"), b"x");
        assert_eq!(ident(b" hanim_l_hip.x").unwrap(), (&b".x"[..], &b"hanim_l_hip"[..]));
        assert!(ident(b"2abc").is_err());
    }
}
