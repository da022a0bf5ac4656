//! Asking the terminal a question (Device Attributes, the cell size) and reading its answer, for the
//! `render` command and the application alike.

use std::io::{Read, Write};
use std::time::{Duration, Instant};

/// How long a terminal has to answer: one that never does (a pipe, a dumb terminal) costs no more.
const PATIENCE: Duration = Duration::from_millis(500);

/// Writes `query` to the controlling terminal in raw mode and collects what it answers until `done`
/// says the answer is whole, or [`PATIENCE`] has gone. Raw mode is left as it was found.
///
/// The reading waits with poll(2) rather than in a thread: a thread blocked in a read of the terminal
/// would take the first key the user types afterwards from the application.
pub fn ask(query: &[u8], done: fn(&[u8]) -> bool) -> Vec<u8> {
    let Ok(mut tty) = std::fs::OpenOptions::new().read(true).write(true).open("/dev/tty") else { return Vec::new() };
    let was_raw = crossterm::terminal::is_raw_mode_enabled().unwrap_or(false);
    if !was_raw && crossterm::terminal::enable_raw_mode().is_err() {
        return Vec::new();
    }
    let mut answer = Vec::new();
    if tty.write_all(query).and_then(|_| tty.flush()).is_ok() {
        let until = Instant::now() + PATIENCE;
        while !done(&answer) {
            let left = until.saturating_duration_since(Instant::now());
            if left.is_zero() || !readable(&tty, left) {
                break;
            }
            let mut buf = [0u8; 256];
            match tty.read(&mut buf) {
                Ok(n) if n > 0 => answer.extend_from_slice(&buf[..n]),
                _ => break,
            }
        }
    }
    if !was_raw {
        let _ = crossterm::terminal::disable_raw_mode();
    }
    answer
}

fn readable(tty: &std::fs::File, within: Duration) -> bool {
    use rustix::event::{PollFd, PollFlags, Timespec, poll};
    let timeout = Timespec { tv_sec: within.as_secs() as _, tv_nsec: within.subsec_nanos() as _ };
    let mut fds = [PollFd::new(tty, PollFlags::IN)];
    matches!(poll(&mut fds, Some(&timeout)), Ok(n) if n > 0)
}
