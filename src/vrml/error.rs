//! Errors and warnings of the VRML reader, located by file, line and column.

use std::fmt;
use std::path::PathBuf;

use crate::diagnostic::{Diagnostic, Excerpt, Place};
use crate::scene::FieldType;

/// What went wrong, without where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SyntaxErrorKind {
    #[error("expected {expected}, found {found}")]
    Unexpected { expected: String, found: String },
    #[error("unexpected end of file: expected {expected}")]
    UnexpectedEof { expected: String },
    #[error("not a VRML97 file: the first line must start with `#VRML V2.0 utf8`, found `{found}`")]
    BadHeader { found: String },
    #[error("`USE {name}`: no node DEFined before this point has that name")]
    UnknownDef { name: String, suggestion: Option<String> },
    #[error("ROUTE names `{name}`, but no node DEFined before this point has that name")]
    UnknownRouteNode { name: String, suggestion: Option<String> },
    #[error("field `{field}` of {node} is an {field_type}: expected {expected}, found {found}", field_type = .field_type.name(), expected = .field_type.describe())]
    WrongFieldType { node: String, field: String, field_type: FieldType, found: String },
    #[error("`{field}` of {node} is an {access}, which takes no value in a node")]
    EventGivenValue { node: String, field: String, access: &'static str },
    #[error("unknown field type `{found}`")]
    UnknownFieldType { found: String, suggestion: Option<String> },
    #[error("string is not terminated: no closing `\"` before the end of the file")]
    UnterminatedString,
    #[error("integer `{text}` does not fit in 32 bits")]
    IntegerOverflow { text: String },
    #[error("number `{text}` is out of range: it reads as an infinity")]
    NumberOverflow { text: String },
    #[error("nodes nested deeper than {limit} levels")]
    TooDeep { limit: usize },
    #[error("more than {limit} nodes in one file")]
    TooManyNodes { limit: usize },
    #[error("{} for {count} nodes once their USEs are expanded, more than {limit} beyond the file's own", if *.together { "the nodes up to here stand" } else { "this node stands" })]
    TooManyInstances { count: u64, limit: u64, together: bool },
    #[error("gzip data expands past the limit of {limit} bytes")]
    GzipTooLarge { limit: u64 },
    #[error("corrupt gzip data: {reason}")]
    CorruptGzip { reason: String },
}

impl SyntaxErrorKind {
    /// A hint on how to fix the input, where there is one.
    pub fn help(&self) -> Option<String> {
        match self {
            SyntaxErrorKind::UnknownDef { suggestion: Some(s), .. }
            | SyntaxErrorKind::UnknownRouteNode { suggestion: Some(s), .. }
            | SyntaxErrorKind::UnknownFieldType { suggestion: Some(s), .. } => Some(format!("did you mean `{s}`?")),
            SyntaxErrorKind::UnknownDef { .. } | SyntaxErrorKind::UnknownRouteNode { .. } => {
                Some("a node must be named with DEF before USE or ROUTE can refer to it".into())
            }
            SyntaxErrorKind::BadHeader { found } if found.starts_with("#VRML V1.0") => {
                Some("this is VRML 1.0; animdb reads VRML97 (VRML 2.0)".into())
            }
            SyntaxErrorKind::BadHeader { found } if found.starts_with("#X3D") => {
                Some("this is X3D classic encoding; animdb reads VRML97".into())
            }
            SyntaxErrorKind::BadHeader { .. } => Some("a VRML97 file begins with the line `#VRML V2.0 utf8`".into()),
            SyntaxErrorKind::UnexpectedEof { .. } => Some("the file may be truncated".into()),
            SyntaxErrorKind::UnterminatedString => {
                Some("add the closing `\"`; inside a string write `\\\"` for a quote".into())
            }
            SyntaxErrorKind::TooDeep { .. } => {
                Some("this is far deeper than any real scene; the file may be corrupt".into())
            }
            SyntaxErrorKind::TooManyNodes { .. } => {
                Some("split the scene into several files (Inline), or check that the file is what it claims".into())
            }
            SyntaxErrorKind::TooManyInstances { .. } => Some(
                "a DEF used twice inside the next DEF, level after level, doubles each time: the file may be made to exhaust memory".into(),
            ),
            SyntaxErrorKind::NumberOverflow { .. } => {
                Some("VRML97's numbers are 32-bit floats: their magnitude is at most about 3.4e38".into())
            }
            SyntaxErrorKind::GzipTooLarge { .. } => Some("raise the limit only for a file you trust".into()),
            SyntaxErrorKind::CorruptGzip { .. } => Some("the file may be truncated or not gzip at all".into()),
            SyntaxErrorKind::WrongFieldType { field_type, .. } => {
                Some(format!("write {} {}", field_type.describe(), example(*field_type)))
            }
            _ => None,
        }
    }
}

fn example(t: FieldType) -> &'static str {
    match t {
        FieldType::SFVec3f => "(e.g. `0 1.5 0`)",
        FieldType::SFRotation => "(e.g. `0 1 0 1.57`)",
        FieldType::SFColor => "(e.g. `0.8 0.2 0.2`)",
        FieldType::SFBool => "(in capitals)",
        FieldType::SFString | FieldType::MFString => "(in double quotes)",
        _ => "",
    }
}

/// A located syntax error.
#[derive(Debug, Clone, PartialEq)]
pub struct SyntaxError {
    pub file: Option<PathBuf>,
    pub line: usize,
    pub col: usize,
    pub kind: SyntaxErrorKind,
    /// The line the error is on, for showing it with the place marked.
    pub excerpt: Excerpt,
}

fn origin(file: &Option<PathBuf>) -> String {
    file.as_ref().map(|p| p.display().to_string()).unwrap_or_else(|| "<input>".into())
}

impl SyntaxError {
    pub fn location(&self) -> String {
        format!("{}:{}:{}", origin(&self.file), self.line, self.col)
    }

    pub fn diagnostic(&self) -> Diagnostic {
        let d = Diagnostic::error(self.kind.to_string()).origin(origin(&self.file)).help(self.kind.help());
        // A file refused before its first line (not gzip, not VRML) has no line worth quoting.
        if self.excerpt.text.is_empty() && self.line == 1 && self.col == 1 {
            return d;
        }
        d.place(Place::at(self.line, self.col, self.excerpt.clone()))
    }
}

impl fmt::Display for SyntaxError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.diagnostic().fmt(f)
    }
}

impl std::error::Error for SyntaxError {}

/// Why a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadError {
    #[error("{}", Diagnostic::error(format!("cannot read: {source}")).origin(path.display().to_string()))]
    Io { path: PathBuf, source: std::io::Error },
    #[error("{0}")]
    Syntax(Box<SyntaxError>),
}

impl ReadError {
    pub fn syntax(&self) -> Option<&SyntaxError> {
        match self {
            ReadError::Syntax(e) => Some(e),
            ReadError::Io { .. } => None,
        }
    }

    pub fn diagnostic(&self) -> Diagnostic {
        match self {
            ReadError::Syntax(e) => e.diagnostic(),
            ReadError::Io { path, source } => {
                Diagnostic::error(format!("cannot read: {source}")).origin(path.display().to_string())
            }
        }
    }
}

/// Something wrong in a file that a VRML browser reads anyway.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Warning {
    pub file: Option<PathBuf>,
    pub line: usize,
    pub col: usize,
    pub message: String,
    /// The line it is on.
    #[serde(skip)]
    pub excerpt: Excerpt,
}

impl Warning {
    pub fn diagnostic(&self) -> Diagnostic {
        let d = Diagnostic::warning(self.message.clone()).origin(origin(&self.file));
        d.place(Place::at(self.line, self.col, self.excerpt.clone()))
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.diagnostic().fmt(f)
    }
}

/// Line and column (both from 1, columns in characters) of a byte offset, and its line.
pub fn locate(src: &[u8], offset: usize) -> (usize, usize, Excerpt) {
    let offset = offset.min(src.len());
    let before = &src[..offset];
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let line_start = before.iter().rposition(|&b| b == b'\n').map(|p| p + 1).unwrap_or(0);
    let col = String::from_utf8_lossy(&src[line_start..offset]).chars().count() + 1;
    (line, col, Excerpt::of_line(src, line_start, offset))
}

/// Line, column and line of each of many offsets, in one pass over `src`: the warnings of a big file
/// are located in time linear in its size, not in its size times their number.
pub fn locate_all(src: &[u8], offsets: &[usize]) -> Vec<(usize, usize, Excerpt)> {
    let mut order: Vec<usize> = (0..offsets.len()).collect();
    order.sort_by_key(|&k| offsets[k]);
    let mut out = vec![(1, 1, Excerpt::default()); offsets.len()];
    let (mut at, mut line, mut line_start) = (0usize, 1usize, 0usize);
    for k in order {
        let off = offsets[k].min(src.len());
        for (p, &b) in src[at..off].iter().enumerate() {
            if b == b'\n' {
                line += 1;
                line_start = at + p + 1;
            }
        }
        at = off;
        let col = String::from_utf8_lossy(&src[line_start..off]).chars().count() + 1;
        out[k] = (line, col, Excerpt::of_line(src, line_start, off));
    }
    out
}

/// The closest of `candidates` to `name`, if it is close enough to be a likely typo.
pub fn suggest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<String> {
    // A name is a typo of another only within a third of its length, so the lengths must be that
    // close: others are not measured. And names past a line's length are not typed by hand: the
    // table of a distance is their product, which an 80 KB file could make gigabytes.
    const LONGEST: usize = 128;
    let n = name.chars().count();
    if n > LONGEST {
        return None;
    }
    let lower = name.to_lowercase();
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        let m = c.chars().count();
        if m > LONGEST || n.abs_diff(m) > n.max(m).div_ceil(3) {
            continue;
        }
        let d = edit_distance(&lower, &c.to_lowercase());
        if best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.filter(|(d, c)| *d <= name.chars().count().max(c.chars().count()).div_ceil(3)).map(|(_, c)| c.to_string())
}

/// Edit distance counting a swap of two neighbouring characters as one edit (optimal string alignment),
/// since that is the commonest typo.
pub fn edit_distance(a: &str, b: &str) -> usize {
    if a.is_ascii() && b.is_ascii() && b.len() < 64 {
        return osa_ascii(a.as_bytes(), b.as_bytes());
    }
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    osa(&a, &b)
}

fn osa<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        d[i * w] = i;
    }
    for (j, cell) in d.iter_mut().enumerate().take(w) {
        *cell = j;
    }
    for i in 1..=a.len() {
        for j in 1..=b.len() {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1).min(d[(i - 1) * w + j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(d[(i - 2) * w + j - 2] + 1);
            }
            d[i * w + j] = v;
        }
    }
    d[a.len() * w + b.len()]
}

/// The same on short ASCII strings, in three rows on the stack (the ranked query's hot path).
fn osa_ascii(a: &[u8], b: &[u8]) -> usize {
    let n = b.len();
    let (mut r2, mut r1, mut r0) = ([0usize; 64], [0usize; 64], [0usize; 64]);
    for (j, c) in r1.iter_mut().enumerate().take(n + 1) {
        *c = j;
    }
    for i in 1..=a.len() {
        r0[0] = i;
        for j in 1..=n {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            let mut v = (r1[j] + 1).min(r0[j - 1] + 1).min(r1[j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                v = v.min(r2[j - 2] + 1);
            }
            r0[j] = v;
        }
        r2 = r1;
        r1 = r0;
    }
    r1[n]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn many_offsets_are_located_as_one_at_a_time_would() {
        let src = "ab\ncdé\n\nxyz".as_bytes();
        let offsets = [12, 0, 5, 3, 8, 9, 2];
        let one: Vec<(usize, usize, Excerpt)> = offsets.iter().map(|&o| locate(src, o)).collect();
        assert_eq!(locate_all(src, &offsets), one);
    }

    #[test]
    fn a_suggestion_is_looked_for_only_among_names_of_a_near_length() {
        assert_eq!(suggest("Bal", ["Ball", "Basketball"]).as_deref(), Some("Ball"));
        let long = "B".repeat(40_000);
        assert_eq!(suggest(&long, [long.as_str()]), None, "past a line's length no table is made");
    }
}
