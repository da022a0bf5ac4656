//! Everything the command line prints goes through here: made inert ([`animdb::text::inert`]) so that
//! nothing from a file reaches the terminal raw, and written so that a closed pipe (`animdb ls | head
//! -1`) ends the program quietly with the status a pipe's end gives (141, as SIGPIPE would), and a
//! full disk or `> /dev/full` ends it with a message instead of a panic.

use std::io::Write;

/// The status of a program ended by a closed pipe, as shells report it (128 + SIGPIPE).
const CLOSED_PIPE: i32 = 141;

/// Ends the program on a failed write to `stream`: quietly for a closed pipe, else with a message.
pub fn fail(stream: &str, e: std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(CLOSED_PIPE);
    }
    // Standard error may be what failed; there is nowhere else to say it then.
    let _ = writeln!(std::io::stderr(), "error: cannot write to {stream}: {e}");
    std::process::exit(1);
}

/// A line on standard output, made inert.
pub fn line(args: std::fmt::Arguments) {
    let text = args.to_string();
    let mut out = std::io::stdout().lock();
    if let Err(e) = writeln!(out, "{}", animdb::text::inert(&text)) {
        fail("standard output", e);
    }
}

/// Lines made inert already, on standard output in one go.
pub fn block(text: &str) {
    let mut out = std::io::stdout().lock();
    if let Err(e) = out.write_all(text.as_bytes()).and_then(|_| out.flush()) {
        fail("standard output", e);
    }
}

/// A line on standard error, made inert.
pub fn note(args: std::fmt::Arguments) {
    let text = args.to_string();
    if let Err(e) = writeln!(std::io::stderr().lock(), "{}", animdb::text::inert(&text)) {
        fail("standard error", e);
    }
}

/// A file's content on standard output (`fmt`, `export -o -`, `run -o -`): as it is into a pipe or a
/// file, where it is data; made inert on a terminal, where it would act.
pub fn data(text: &str) {
    let mut out = std::io::stdout().lock();
    let shown = if std::io::IsTerminal::is_terminal(&out) { animdb::text::inert(text) } else { text.into() };
    if let Err(e) = out.write_all(shown.as_bytes()).and_then(|_| out.flush()) {
        fail("standard output", e);
    }
}

/// Standard output for a writer that streams (an animation's frames): a failed write ends the
/// program as [`fail`] does, the closed pipe quietly, the full disk with a message.
pub struct Failing<'a, W: Write>(pub &'a mut W);

impl<W: Write> Write for Failing<'_, W> {
    fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
        match self.0.write(b) {
            Ok(n) => Ok(n),
            Err(e) => fail("standard output", e),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self.0.flush() {
            Ok(()) => Ok(()),
            Err(e) => fail("standard output", e),
        }
    }
}

macro_rules! say {
    ($($t:tt)*) => { $crate::cli::out::line(format_args!($($t)*)) };
}

macro_rules! tell {
    ($($t:tt)*) => { $crate::cli::out::note(format_args!($($t)*)) };
}

pub(crate) use {say, tell};

/// `1 model`, `3 models`: a count with its noun in the number it takes.
pub fn count(n: usize, one: &str) -> String {
    let many = match one {
        _ if n == 1 => one.to_string(),
        "match" => "matches".into(),
        "was" => "were".into(),
        _ => format!("{one}s"),
    };
    format!("{n} {many}")
}
