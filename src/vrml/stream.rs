//! The text of a file a run of whole top-level statements at a time.
//!
//! A 200 MB file of Transforms held whole while its scene graph is built costs its size again on top
//! of the graph. The file is read in blocks instead, and the reader is handed what lies before the
//! last `}` that closes a top-level statement: every top-level node and PROTO ends with such a brace,
//! and no token holds a brace outside a string or a comment, so what comes before it is a sequence of
//! whole statements (the ROUTEs and USEs between two of them included). What has been read is dropped,
//! back to the start of its line so that columns and quoted lines stay right. A file that never
//! returns to the top level (one mesh) is held whole, as it was before.

use std::io::Read;
use std::ops::Range;

/// How much is read at a time.
const BLOCK: usize = 1 << 20;

/// The bytes that change what the scan is inside: comments, strings, braces and brackets.
static SPECIAL: [bool; 256] = {
    let mut t = [false; 256];
    let mut k = 0;
    while k < 6 {
        t[b"#\"{}[]"[k] as usize] = true;
        k += 1;
    }
    t
};

/// Why the text stopped coming.
#[derive(Debug)]
pub enum Stop {
    Io(std::io::Error),
    /// More than the limit given (an inflating gzip).
    TooLarge,
}

/// Where the scan of the bytes read stands: inside how many braces and brackets, a string, a comment.
#[derive(Debug, Default, Clone, Copy)]
struct Scan {
    depth: u32,
    string: bool,
    escape: bool,
    comment: bool,
}

pub struct Pieces<R> {
    src: R,
    buf: Vec<u8>,
    /// Where `buf[0]` is in the whole text: its offset and its line (it always starts a line).
    start: usize,
    line: usize,
    /// `buf[..scanned]` has been scanned; the statements before `cut` are whole; `buf[..pos]` has been
    /// read by the reader.
    scanned: usize,
    cut: usize,
    pos: usize,
    scan: Scan,
    eof: bool,
    limit: Option<u64>,
    total: u64,
}

impl<R: Read> Pieces<R> {
    /// `limit`: the most bytes the text may have (`None`: as many as there are).
    pub fn new(src: R, limit: Option<u64>) -> Self {
        // The header line is a comment: a brace in it is not the end of a statement.
        let scan = Scan { comment: true, ..Scan::default() };
        Pieces {
            src,
            buf: Vec::new(),
            start: 0,
            line: 1,
            scanned: 0,
            cut: 0,
            pos: 0,
            scan,
            eof: false,
            limit,
            total: 0,
        }
    }

    /// Reads until there is a run of whole statements not yet handed out; `false` at the end.
    pub fn fill(&mut self) -> Result<bool, Stop> {
        loop {
            if self.cut > self.pos {
                return Ok(true);
            }
            if self.eof {
                self.cut = self.buf.len();
                return Ok(self.cut > self.pos);
            }
            self.read_block()?;
        }
    }

    fn read_block(&mut self) -> Result<(), Stop> {
        let old = self.buf.len();
        // `read_to_end` fills the room it reserves without zeroing it first.
        let n = match (&mut self.src).take(BLOCK as u64).read_to_end(&mut self.buf) {
            Ok(n) => n,
            Err(e) => {
                self.buf.truncate(old);
                return Err(Stop::Io(e));
            }
        };
        self.total += n as u64;
        if self.limit.is_some_and(|l| self.total > l) {
            return Err(Stop::TooLarge);
        }
        if n == 0 {
            self.eof = true;
        }
        self.scan_new();
        Ok(())
    }

    /// Scans what was read since the last scan. The reader is fast (a mesh is read at hundreds of
    /// megabytes a second), so the scan skips what cannot matter: runs of ordinary bytes through a
    /// table, and the insides of comments and strings with `memchr`.
    fn scan_new(&mut self) {
        let mut s = self.scan;
        let bytes = &self.buf[..];
        let mut k = self.scanned;
        while k < bytes.len() {
            if s.comment {
                match memchr::memchr2(b'\n', b'\r', &bytes[k..]) {
                    Some(p) => (k, s.comment) = (k + p + 1, false),
                    None => k = bytes.len(),
                }
                continue;
            }
            if s.string {
                if s.escape {
                    (k, s.escape) = (k + 1, false);
                    continue;
                }
                match memchr::memchr2(b'"', b'\\', &bytes[k..]) {
                    Some(p) if bytes[k + p] == b'"' => (k, s.string) = (k + p + 1, false),
                    Some(p) => (k, s.escape) = (k + p + 1, true),
                    None => k = bytes.len(),
                }
                continue;
            }
            while k < bytes.len() && !SPECIAL[bytes[k] as usize] {
                k += 1;
            }
            let Some(&b) = bytes.get(k) else { break };
            match b {
                b'#' => s.comment = true,
                b'"' => s.string = true,
                b'{' | b'[' => s.depth = s.depth.saturating_add(1),
                b']' => s.depth = s.depth.saturating_sub(1),
                _ => {
                    s.depth = s.depth.saturating_sub(1);
                    if s.depth == 0 {
                        self.cut = k + 1;
                    }
                }
            }
            k += 1;
        }
        self.scan = s;
        self.scanned = bytes.len();
    }

    /// What is held: the run handed out and the bytes around it (for quoting its lines).
    pub fn text(&self) -> &[u8] {
        &self.buf
    }

    /// The run of whole statements to read next, in [`Pieces::text`].
    pub fn run(&self) -> Range<usize> {
        self.pos..self.cut
    }

    /// The offset and line of `text()[0]` in the whole text.
    pub fn origin(&self) -> (usize, usize) {
        (self.start, self.line)
    }

    /// The run has been read: its bytes are let go, but for the start of the line it ends on.
    pub fn advance(&mut self) {
        self.pos = self.cut;
        let keep = memchr::memrchr(b'\n', &self.buf[..self.pos]).map_or(0, |p| p + 1);
        self.line += memchr::memchr_iter(b'\n', &self.buf[..keep]).count();
        self.start += keep;
        self.buf.drain(..keep);
        self.pos -= keep;
        self.cut -= keep;
        self.scanned -= keep;
        if self.buf.capacity() > 4 * BLOCK && self.buf.len() < BLOCK {
            // A statement bigger than a block made the buffer grow: give it back once read.
            self.buf.shrink_to(2 * BLOCK);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The runs handed out, each as text.
    fn runs(text: &str) -> Vec<String> {
        let mut p = Pieces::new(text.as_bytes(), None);
        let mut out = Vec::new();
        while p.fill().unwrap() {
            out.push(String::from_utf8(p.text()[p.run()].to_vec()).unwrap());
            p.advance();
        }
        out
    }

    #[test]
    fn runs_end_after_a_top_level_brace_and_cover_the_text() {
        let text = "#VRML V2.0 utf8 { not a brace }\nDEF A Group { children [ Shape { } ] }\nROUTE A.x TO B.y\n";
        assert_eq!(runs(text).concat(), text);
        // Within one block everything up to the last top-level brace is one run, the rest another.
        assert_eq!(
            runs(text),
            ["#VRML V2.0 utf8 { not a brace }\nDEF A Group { children [ Shape { } ] }", "\nROUTE A.x TO B.y\n"]
        );
    }

    #[test]
    fn braces_in_strings_and_comments_do_not_end_a_statement() {
        let text = "#VRML V2.0 utf8\nWorldInfo { info [ \"}\\\"}\" ] # }\n title \"}\" }";
        assert_eq!(runs(text), [text]);
        // A node in a PROTO's interface is inside its brackets: the PROTO goes on to its body.
        let text = "#VRML V2.0 utf8\nPROTO P [ field SFNode x Group { } ] { Group { } }";
        assert_eq!(runs(text), [text]);
    }

    #[test]
    fn a_big_text_comes_in_runs_each_of_whole_statements_and_lines_are_counted() {
        let line = "DEF T Transform { children Shape { geometry Box { } } }\n";
        let n = 3 * BLOCK / line.len();
        let text = format!("#VRML V2.0 utf8\n{}", line.repeat(n));
        let mut p = Pieces::new(text.as_bytes(), None);
        let mut pieces = 0;
        while p.fill().unwrap() {
            let (start, line_no) = p.origin();
            let run = &p.text()[p.run()];
            let whole = &text.as_bytes()[start + p.run().start..start + p.run().end];
            assert_eq!(run, whole);
            assert_eq!(line_no, 1 + text.as_bytes()[..start].iter().filter(|&&b| b == b'\n').count());
            assert!(p.text().len() <= 2 * BLOCK, "held {} bytes", p.text().len());
            pieces += 1;
            p.advance();
        }
        assert!(pieces >= 3, "{pieces}");
    }

    #[test]
    fn more_than_the_limit_stops() {
        let mut p = Pieces::new(&b"#VRML V2.0 utf8\nGroup { }"[..], Some(10));
        assert!(matches!(p.fill(), Err(Stop::TooLarge)));
    }
}
