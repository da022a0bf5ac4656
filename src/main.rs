//! The `animdb` command: a thin layer over the engine in the library.

mod cli;
mod tty;
mod tui;

fn main() -> std::process::ExitCode {
    // Past `ulimit -f` a write fails (EFBIG) instead of the kernel killing the process mid-file with
    // SIGXFSZ: the half-written temporary file is removed and the user told why.
    let _ = signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)),
    );
    cli::run()
}
