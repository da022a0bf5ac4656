//! Command-line interface: argument parsing and printing; the work is done by the library.

use out::tell;
mod db;
mod doctor;
mod files;
mod motion;
mod ops;
mod out;
mod render;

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
        /// Fraction of the motion at which the target is reached (default: the furthest reach; for a
        /// loop, the frame closest to the target).
        #[arg(long)]
        contact: Option<f64>,
        /// How many joints above the end effector turn.
        #[arg(long, default_value_t = 2)]
        chain: usize,
        /// Keep the correction after the contact instead of easing it out.
        #[arg(long)]
        hold: bool,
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
    /// Draw a file or a database object as a wireframe: a PNG (an animated one with --frames), or sixel,
    /// braille or half blocks on the terminal (by default sixel where the terminal draws it, else braille).
    #[command(group(clap::ArgGroup::new("format").args(["output", "sixel", "braille", "halfblocks"])))]
    Render {
        /// A VRML97 or BVH file, or the name of a scene, model or motion in the database.
        source: String,
        /// Seconds on the scene clock (with --motion: on the motion's own).
        #[arg(long, short, default_value_t = 0.0, allow_hyphen_values = true)]
        time: f64,
        /// WIDTHxHEIGHT: pixels for PNG and sixel (default 640x480), character cells for braille and
        /// half blocks (default 80x24).
        #[arg(long)]
        size: Option<String>,
        /// front, side, top, or orbit:YAW,PITCH in degrees; the camera is fitted to the scene.
        #[arg(long, default_value = "orbit:30,20")]
        camera: String,
        /// Orthographic projection instead of perspective.
        #[arg(long)]
        ortho: bool,
        /// N frames spread over the scene's duration, in one stream (an animated PNG with -o).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10_000))]
        frames: Option<u32>,
        /// Frames per second when playing --frames on the terminal or in the animated PNG.
        #[arg(long, default_value_t = 10.0)]
        fps: f64,
        /// Write a PNG file (`-` for standard output).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Write sixel graphics to standard output (wrapped for tmux inside tmux).
        #[arg(long)]
        sixel: bool,
        /// Write braille characters with 24-bit colours to standard output.
        #[arg(long)]
        braille: bool,
        /// Write half-block characters with 24-bit colours to standard output.
        #[arg(long)]
        halfblocks: bool,
        /// A built-in theme (dark, light, high-contrast) or a theme file (.toml).
        #[arg(long)]
        theme: Option<String>,
        /// Leave the background undrawn.
        #[arg(long)]
        transparent: bool,
        /// Colours of braille and half blocks: truecolor, 256 or none (default: what COLORTERM and
        /// NO_COLOR say).
        #[arg(long, value_parser = ["truecolor", "256", "none"])]
        color: Option<String>,
        /// Draw this node (a DEF name or joint name) and what is below it in the selection's colour.
        #[arg(long)]
        select: Option<String>,
        /// Play only this motion, started at time 0.
        #[arg(long)]
        motion: Option<String>,
        /// Without the ground grid and axes.
        #[arg(long)]
        bare: bool,
        /// Fit the camera to the --select node instead of the whole scene.
        #[arg(long, requires = "select")]
        fit_selection: bool,
        /// Another file or object drawn underneath in the ghost's colour (the motion before an edit).
        #[arg(long)]
        ghost: Option<String>,
        /// Mark an IK target at X,Y,Z (repeatable).
        #[arg(long, allow_hyphen_values = true)]
        target: Vec<String>,
        /// Draw the path this node (a joint, say) takes over the scene's duration; with --ghost, the
        /// ghost's path too.
        #[arg(long)]
        trail: Option<String>,
    },
    /// What animdb finds about this terminal, the database and the configuration, and what it will use.
    Doctor,
    /// Open the terminal application (what `animdb` alone does on a terminal), on a scene if named.
    Tui {
        /// A stored scene, or a VRML97 or BVH file, to open first.
        scene: Option<String>,
        /// A keymap file (TOML) overriding the default keys; by default the config directory's
        /// keys.toml (e.g. ~/.config/animdb/keys.toml) when there is one.
        #[arg(long, value_name = "FILE")]
        keys: Option<PathBuf>,
        /// The preview's colours: a built-in theme (dark, light, high-contrast) or a theme file; by
        /// default the config directory's theme.toml when there is one.
        #[arg(long, value_name = "NAME|FILE")]
        theme: Option<String>,
    },
    /// Write the sample library (VRML files and catalog) that the binary embeds.
    #[command(group(clap::ArgGroup::new("what").required(true).args(["write", "seed"])))]
    SampleDb {
        /// Write its files (VRML97 and catalog.toml) to DIR.
        #[arg(long, value_name = "DIR")]
        write: Option<PathBuf>,
        /// Store it in the database (--db): names already there get a new version.
        #[arg(long)]
        seed: bool,
    },
}

/// The help or version clap made, on standard output: coloured by clap on a terminal, else written
/// so that a full disk or a closed pipe is said as every other output's is.
fn print_help(e: clap::Error) -> ExitCode {
    if std::io::IsTerminal::is_terminal(&std::io::stdout()) {
        let _ = e.print();
    } else {
        out::data(&e.render().to_string());
    }
    ExitCode::SUCCESS
}

pub fn run() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if matches!(e.kind(), clap::error::ErrorKind::DisplayHelp | clap::error::ErrorKind::DisplayVersion) => {
            return print_help(e);
        }
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        // On a terminal, animdb alone is the application; piped, it explains itself.
        None if std::io::IsTerminal::is_terminal(&std::io::stdout()) => tui(&cli.db, None, None, None),
        None => {
            out::data(&Cli::command().render_help().to_string());
            return ExitCode::SUCCESS;
        }
        Some(Command::Tui { scene, keys, theme }) => tui(&cli.db, scene, keys, theme),
        Some(Command::Doctor) => doctor::doctor(&cli.db),
        Some(Command::Check { files, quiet }) => files::check(&files, quiet),
        Some(Command::Fmt { file }) => files::fmt(&file),
        Some(Command::Info { file, json }) => files::info(&file, json),
        Some(Command::Pose { file, motion, time, json }) => files::pose(&file, motion.as_deref(), time, json),
        Some(Command::Import { files, name, meta, scale }) => db::import(&cli.db, &files, name, &meta, scale),
        Some(Command::Ls { kind, json }) => db::ls(&cli.db, &kind, json),
        Some(Command::Query { query, json }) => db::run_query(&cli.db, &query, json),
        Some(Command::Show { name, kind, json }) => db::show(&cli.db, &name, &kind, json),
        Some(Command::Render {
            source,
            time,
            size,
            camera,
            ortho,
            frames,
            fps,
            output,
            sixel,
            braille,
            halfblocks,
            theme,
            transparent,
            color,
            select,
            motion,
            bare,
            fit_selection,
            ghost,
            target,
            trail,
        }) => render::render(render::RenderArgs {
            source: &source,
            db: &cli.db,
            time,
            size: size.as_deref(),
            camera: &camera,
            ortho,
            frames: frames.map(|n| n as usize),
            fps,
            output: match (sixel, braille, halfblocks, output.is_some()) {
                (true, _, _, _) => Some(render::Output::Sixel),
                (_, true, _, _) => Some(render::Output::Braille),
                (_, _, true, _) => Some(render::Output::Halfblocks),
                (_, _, _, true) => Some(render::Output::Png),
                _ => None,
            },
            file: output.as_deref(),
            theme: theme.as_deref(),
            transparent,
            color: color.as_deref(),
            select: select.as_deref(),
            motion: motion.as_deref(),
            bare,
            fit_selection,
            ghost: ghost.as_deref(),
            targets: &target,
            trail: trail.as_deref(),
        }),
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
        Some(Command::Retarget { file, motion, target, end_effector, keep, contact, chain, hold, output }) => {
            motion::retarget_cmd(motion::RetargetArgs {
                file: &file,
                motion: &motion,
                target: &target,
                end_effector,
                keep: &keep,
                contact,
                chain,
                hold,
                output: &output,
            })
        }
        Some(Command::Map { source, target, pairs, mirror, json }) => {
            motion::map_cmd(&source, &target, &pairs, mirror, json)
        }
        Some(Command::SampleDb { write: Some(write), .. }) => match animdb::sample::write_dir(&write) {
            Ok(names) => {
                tell!("wrote {} files to {}", names.len(), write.display());
                Ok(ExitCode::SUCCESS)
            }
            Err(e) => Err(format!("error: cannot write {}: {e}", write.display())),
        },
        Some(Command::SampleDb { write: None, .. }) => db::seed(&cli.db),
    };
    match result {
        Ok(code) => code,
        Err(msg) => {
            tell!("{msg}");
            ExitCode::FAILURE
        }
    }
}

fn tui(
    args: &db::DbArgs,
    scene: Option<String>,
    keys: Option<PathBuf>,
    theme: Option<String>,
) -> Result<ExitCode, String> {
    // A keymap or theme with a mistake stops before the terminal is taken over, so its error can be read.
    let config = directories::ProjectDirs::from("", "", "animdb").map(|d| d.config_dir().to_path_buf());
    let user_theme = config.as_ref().map(|d| d.join("theme.toml")).filter(|p| p.exists());
    let theme = theme.or(user_theme.map(|p| p.display().to_string()));
    let theme = render::theme(theme.as_deref())?;
    let default_keys = config.map(|d| d.join("keys.toml"));
    let keys = keys.or(default_keys.filter(|p| p.exists()));
    let keymap = match &keys {
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| format!("error: cannot read {}: {e}", p.display()))?;
            crate::tui::keymap::Keymap::from_toml(&text, &p.display().to_string()).map_err(|e| format!("error: {e}"))?
        }
        None => Default::default(),
    };
    use std::io::IsTerminal;
    if !std::io::stdin().is_terminal() || !std::io::stdout().is_terminal() {
        return Err(
            "error: the application needs a terminal for its input and output; to run statements from a script or a pipe, use `animdb run FILE` (or `run -`)".into(),
        );
    }
    let store = db::open(args)?;
    // The `:` line's history lives beside the database.
    let history = args.db.clone().unwrap_or_else(db::default_db_path).with_extension("history");
    crate::tui::run(store, scene, Some(history), keymap, theme)?;
    Ok(ExitCode::SUCCESS)
}
