//! Command-line interface: argument parsing and printing; the work is done by the library.

mod files;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "animdb",
    version,
    about = "Build new 3D animations by reusing the models and motions of an animation database"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Read VRML97 files and report each on one line, or where it is wrong (exit 1 if any fails).
    Check {
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// Do not print warnings.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Print a VRML97 file in canonical form.
    Fmt { file: PathBuf },
    /// Models, humanoids with their joint hierarchy, and motions of a VRML97 file.
    Info {
        file: PathBuf,
        #[arg(long)]
        json: bool,
    },
    /// World position of every joint and named node at time T.
    Pose {
        file: PathBuf,
        /// Play only this motion, started at time 0 (its name or its TimeSensor's DEF name).
        #[arg(long)]
        motion: Option<String>,
        /// Time in seconds on the scene clock (or the motion's clock with --motion).
        #[arg(long, short)]
        time: f64,
        #[arg(long)]
        json: bool,
    },
}

pub fn run() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => {
            // Until the terminal UI lands, running animdb bare explains itself.
            let _ = Cli::command().print_help();
            return ExitCode::SUCCESS;
        }
        Some(Command::Check { files, quiet }) => files::check(&files, quiet),
        Some(Command::Fmt { file }) => files::fmt(&file),
        Some(Command::Info { file, json }) => files::info(&file, json),
        Some(Command::Pose { file, motion, time, json }) => files::pose(&file, motion.as_deref(), time, json),
    };
    match result {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}
