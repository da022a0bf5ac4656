//! Command-line interface: argument parsing and printing; the work is done by the library.

mod db;
mod files;
mod motion;
mod ops;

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
    #[command(flatten)]
    db: db::DbArgs,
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
    /// Store VRML97 (.wrl, .wrl.gz) and BVH files in the database: a scene, its models and its motions each.
    Import {
        #[arg(required = true)]
        files: Vec<PathBuf>,
        /// The scene's name (default: the file's name without its extension).
        #[arg(long)]
        name: Option<String>,
        /// Metadata for everything imported, as key=value (repeatable).
        #[arg(long = "meta", value_name = "KEY=VALUE")]
        meta: Vec<String>,
        /// BVH units to metres (default: detected from the skeleton's height).
        #[arg(long)]
        scale: Option<f64>,
    },
    /// List the objects of the database (newest versions).
    Ls {
        /// Only scenes, models or motions.
        #[arg(long)]
        kind: Option<String>,
        #[arg(long)]
        json: bool,
    },
    /// Ranked metadata query: QUERY MODEL|MOTION|SCENE [WHERE cond {AND|OR cond}] [LIMIT n].
    Query {
        query: String,
        #[arg(long)]
        json: bool,
    },
    /// An object's metadata, containment, channels and history.
    Show {
        name: String,
        #[arg(long)]
        kind: Option<String>,
        #[arg(long)]
        json: bool,
    },
    /// Write an object as a VRML97 file (a scene, a model, or a motion playing on its model).
    Export {
        name: String,
        #[arg(long)]
        kind: Option<String>,
        /// The file to write (`-` for standard output).
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Remove an object and all its versions.
    Rm {
        name: String,
        #[arg(long)]
        kind: Option<String>,
    },
    /// Show the metadata weights of the ranked query, or set some (attribute=weight).
    Weights { set: Vec<String> },
    /// Run statements of the operation language (files, or `-` for standard input).
    Run {
        #[arg(required = true)]
        scripts: Vec<PathBuf>,
        /// Write this scene of the session (default: the last scene a statement made) as VRML97, its
        /// motions on one master clock.
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// The scene to write with -o.
        #[arg(long)]
        scene: Option<String>,
        /// Write each motion on its own TimeSensor, as the database keeps them (for reuse, where the
        /// master clock is for playing).
        #[arg(long, requires = "output")]
        keep_clocks: bool,
        /// Print what each statement did as JSON.
        #[arg(long)]
        json: bool,
        /// Only parse, and print each statement's canonical text.
        #[arg(long)]
        check: bool,
    },
    /// Retarget a motion: its end effector reaches a new target at the contact frame (inverse kinematics).
    Retarget {
        file: PathBuf,
        #[arg(long)]
        motion: String,
        /// Where the end effector goes: X,Y,Z in metres.
        #[arg(long, allow_hyphen_values = true)]
        target: String,
        /// The end-effector joint (default: the limb end that travels most).
        #[arg(long)]
        end_effector: Option<String>,
        /// Keep a joint below or above a height: JOINT:below:H (repeatable).
        #[arg(long)]
        keep: Vec<String>,
        /// Fraction of the motion at which the target is reached (default 1, the end).
        #[arg(long)]
        contact: Option<f64>,
        /// How many joints above the end effector turn.
        #[arg(long, default_value_t = 2)]
        chain: usize,
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Pair the joints of two skeletons by name (H-Anim, CMU, Mixamo aliases) and list what stayed unmatched.
    Map {
        source: PathBuf,
        target: PathBuf,
        /// An explicit pair SOURCE=TARGET, overriding the automatic ones (repeatable).
        #[arg(long = "pair")]
        pairs: Vec<String>,
        /// Pair left with right.
        #[arg(long)]
        mirror: bool,
        #[arg(long)]
        json: bool,
    },
    /// Write the sample library (VRML files and catalog) that the binary embeds.
    SampleDb {
        #[arg(long, value_name = "DIR")]
        write: PathBuf,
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
        Some(Command::Import { files, name, meta, scale }) => db::import(&cli.db, &files, name, &meta, scale),
        Some(Command::Ls { kind, json }) => db::ls(&cli.db, &kind, json),
        Some(Command::Query { query, json }) => db::run_query(&cli.db, &query, json),
        Some(Command::Show { name, kind, json }) => db::show(&cli.db, &name, &kind, json),
        Some(Command::Export { name, kind, output }) => db::export_cmd(&cli.db, &name, &kind, &output),
        Some(Command::Rm { name, kind }) => db::rm(&cli.db, &name, &kind),
        Some(Command::Weights { set }) => db::weights(&cli.db, &set),
        Some(Command::Run { scripts, output, scene, keep_clocks, json, check }) => ops::run(ops::RunArgs {
            scripts: &scripts,
            db: &cli.db,
            output: output.as_deref(),
            scene: scene.as_deref(),
            keep_clocks,
            json,
            check,
        }),
        Some(Command::Retarget { file, motion, target, end_effector, keep, contact, chain, output }) => {
            motion::retarget_cmd(motion::RetargetArgs {
                file: &file,
                motion: &motion,
                target: &target,
                end_effector,
                keep: &keep,
                contact,
                chain,
                output: &output,
            })
        }
        Some(Command::Map { source, target, pairs, mirror, json }) => {
            motion::map_cmd(&source, &target, &pairs, mirror, json)
        }
        Some(Command::SampleDb { write }) => match animdb::sample::write_dir(&write) {
            Ok(names) => {
                eprintln!("wrote {} files to {}", names.len(), write.display());
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => Err(format!("error: cannot write {}: {e}", write.display())),
        },
    };
    match result {
        Ok(code) => code,
        Err(msg) => {
            eprintln!("{msg}");
            ExitCode::FAILURE
        }
    }
}
