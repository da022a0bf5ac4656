//! The `animdb` command: a thin layer over the engine in the library.

mod cli;
mod tty;
mod tui;

fn main() -> std::process::ExitCode {
    cli::run()
}
