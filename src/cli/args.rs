//! The command line's grammar, once: parsing, `-h` / `--help`, the shell completions and the man page
//! are all generated from these definitions, so none of them can disagree with another.
//!
//! A doc comment's first paragraph is the short help (`-h`); the whole comment is the long one
//! (`--help`), which ends with examples.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};
use clap_complete::engine::ArgValueCompleter;

use super::complete::{db_names, db_names_or_files};
use super::db::DbArgs;

#[derive(Parser)]
#[command(
    name = "animdb",
    version,
    about = "Build new 3D animations by reusing the models and motions of an animation database",
    long_about = "Build new 3D animations by reusing the models and motions of an animation database.\n\n\
        On a terminal, `animdb` alone opens the application on the database (the sample library the \
        first time). The commands below do the same work from scripts: read and check VRML97 and BVH \
        files, store them, query them, run statements of the operation language, retarget, render.",
    after_long_help = "Examples:\n  \
        animdb                                   # the terminal application\n  \
        animdb query \"MODEL WHERE category = 'furniture'\"\n  \
        animdb run table3.ops -o out.wrl\n  \
        animdb render Croquet --braille\n\n\
        `animdb COMMAND --help` says more about each command; `animdb man` prints the manual page."
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Option<Command>,
    /// The database the application opens (with no command).
    #[command(flatten)]
    pub db: DbArgs,
}

/// What `--kind` names: the three kinds of object a database stores.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum KindArg {
    /// A whole scene: models placed in it and the motions that play there.
    Scene,
    /// A geometric model (a figure, a piece of furniture).
    Model,
    /// A motion: interpolators, their clock and the joints they drive.
    Motion,
}

impl From<KindArg> for animdb::db::Kind {
    fn from(k: KindArg) -> Self {
        match k {
            KindArg::Scene => animdb::db::Kind::Scene,
            KindArg::Model => animdb::db::Kind::Model,
            KindArg::Motion => animdb::db::Kind::Motion,
        }
    }
}

/// Which stored object a command is about (`show`, `export`, `rm`).
#[derive(clap::Args)]
pub struct ObjectArgs {
    /// The object's name (`animdb ls` lists them).
    #[arg(value_name = "NAME", add = ArgValueCompleter::new(db_names))]
    pub name: String,
    /// Which object, where a scene, a model and a motion share the name.
    #[arg(long, value_enum)]
    pub kind: Option<KindArg>,
}

#[derive(Subcommand)]
pub enum Command {
    /// Read VRML97 and BVH files and report each on one line, or where it is wrong (exit 1 if any fails).
    ///
    /// A file that reads prints `FILE: ok:` and what it holds; one that does not prints the error,
    /// located at its line and column with the line quoted. Warnings (a field a node type does not
    /// have, a ROUTE to nothing) are printed before the summary unless -q is given.
    #[command(after_long_help = "Examples:\n  animdb check scene.wrl walk.bvh\n  zcat big.wrl.gz | animdb check -")]
    Check {
        /// VRML97 (.wrl, .wrl.gz) or BVH files; `-` reads standard input.
        #[arg(required = true, value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
        files: Vec<PathBuf>,
        /// Do not print warnings.
        #[arg(long, short)]
        quiet: bool,
        /// Print one JSON array, an object a file, instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
    },
    /// Print a VRML97 file in canonical form (a BVH file comes out as an H-Anim scene).
    #[command(after_long_help = "Example:\n  animdb fmt messy.wrl > tidy.wrl")]
    Fmt {
        /// A VRML97 (.wrl, .wrl.gz) or BVH file; `-` reads standard input.
        #[arg(value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
        file: PathBuf,
    },
    /// Models, humanoids with their joint hierarchy, and motions of a file or a stored object.
    #[command(
        after_long_help = "Examples:\n  animdb info scene.wrl\n  animdb info walk.bvh --json | jq '.motions[].duration'"
    )]
    Info {
        /// A VRML97 (.wrl, .wrl.gz) or BVH file (`-` reads standard input), or the name of a scene,
        /// model or motion in the database.
        #[arg(value_name = "FILE|NAME", add = ArgValueCompleter::new(db_names_or_files))]
        source: String,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// World position of every joint and named node at time T.
    #[command(
        after_long_help = "Examples:\n  animdb pose walk.bvh --time 0.5\n  animdb pose scene.wrl --motion wave --time 1 --json"
    )]
    Pose {
        /// A VRML97 (.wrl, .wrl.gz) or BVH file (`-` reads standard input), or the name of a scene,
        /// model or motion in the database.
        #[arg(value_name = "FILE|NAME", add = ArgValueCompleter::new(db_names_or_files))]
        source: String,
        /// Play only this motion, started at time 0 (its name or its TimeSensor's DEF name).
        #[arg(long, value_name = "NAME")]
        motion: Option<String>,
        /// Time in seconds on the scene clock (or the motion's clock with --motion); may be negative.
        #[arg(long, short, allow_negative_numbers = true, value_name = "SECONDS")]
        time: f64,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Play every motion as a browser does (at 120 Hz, between the keys) and say what looks wrong.
    ///
    /// A bone that turns more than --max-turn degrees in 1/120 s, a joint faster than --max-speed,
    /// a jump at a loop's wrap, a foot's sole more than 1 cm below the floor (y = 0, or --floor).
    /// Exits 1 when anything is found, so that a script or CI can stop on it.
    #[command(after_long_help = "Examples:\n  animdb lint out.wrl\n  animdb lint wiping --json\n  \
        animdb lint walk.bvh --motion Walk --max-turn 8")]
    Lint {
        /// A VRML97 (.wrl, .wrl.gz) or BVH file (`-` reads standard input), or the name of a scene,
        /// model or motion in the database.
        #[arg(value_name = "FILE|NAME", add = ArgValueCompleter::new(db_names_or_files))]
        source: String,
        /// Judge only this motion, played by itself from 0 (its name or its TimeSensor's DEF name);
        /// by default each motion by itself, and then the whole scene on its own clocks.
        #[arg(long, value_name = "NAME")]
        motion: Option<String>,
        /// The most a bone may turn in one step of 1/120 s, in degrees.
        #[arg(long, value_name = "DEGREES", default_value_t = animdb::lint::Limits::ALONE.turn)]
        max_turn: f64,
        /// The fastest a joint or a moving object may go, in m/s.
        #[arg(long, value_name = "M/S", default_value_t = animdb::lint::Limits::ALONE.speed)]
        max_speed: f64,
        /// The floor's height, in metres.
        #[arg(long, allow_negative_numbers = true, value_name = "Y", default_value_t = 0.0)]
        floor: f64,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Store VRML97 (.wrl, .wrl.gz) and BVH files in the database: a scene, its models and its motions each.
    ///
    /// Each file becomes a scene; each model in it (a top-level Transform or Humanoid) and each motion
    /// (a TimeSensor with the interpolators it drives) is stored as an object of its own, with metadata
    /// derived from it and carried up into the scene. A name already there gets a new version.
    #[command(after_long_help = "Examples:\n  \
        animdb import room.wrl\n  \
        animdb import walk.bvh --name walk --meta category=locomotion --meta mood=calm\n  \
        animdb import mocap/*.bvh --scale 0.01")]
    Import {
        /// VRML97 (.wrl, .wrl.gz) or BVH files.
        #[arg(required = true, value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
        files: Vec<PathBuf>,
        /// The scene's name (default: the file's name without its extension); one file only.
        #[arg(long, value_name = "NAME")]
        name: Option<String>,
        /// Metadata for everything imported, as key=value (repeatable).
        #[arg(long = "meta", value_name = "KEY=VALUE")]
        meta: Vec<String>,
        /// BVH units to metres (default: detected from the skeleton's height).
        #[arg(long, value_name = "FACTOR")]
        scale: Option<f64>,
        /// Print only errors: no warnings, no line a file.
        #[arg(long, short)]
        quiet: bool,
        /// Print one JSON array, an object a file, instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// List the objects of the database (newest versions).
    #[command(after_long_help = "Examples:\n  animdb ls\n  animdb ls --kind motion --json")]
    Ls {
        /// Only objects of this kind.
        #[arg(long, value_enum)]
        kind: Option<KindArg>,
        /// Print one JSON array instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Ranked metadata query: [QUERY] MODEL|MOTION|SCENE [WHERE cond {AND|OR cond}] [LIMIT n].
    ///
    /// Each result is scored by how well its metadata meets the conditions, each attribute weighted
    /// (`animdb weights`); a condition may be missed by a little and still rank. Conditions compare
    /// an attribute with a value (`size < 1`, `category = 'animal'`, `name ~ 'chair'`).
    #[command(after_long_help = "Examples:\n  \
        animdb query \"MODEL WHERE category = 'furniture' AND size < 1\"\n  \
        animdb query \"QUERY MOTION WHERE duration > 2 LIMIT 5\" --json")]
    Query {
        /// The query, in quotes (the QUERY keyword may be left out).
        #[arg(value_name = "QUERY")]
        query: String,
        /// Print one JSON array instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// An object's metadata, containment, channels and history.
    #[command(after_long_help = "Examples:\n  animdb show Croquet\n  animdb show walk --kind motion --json")]
    Show {
        #[command(flatten)]
        object: ObjectArgs,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Write an object as a VRML97 file (a scene, a model, or a motion playing on its model).
    #[command(
        after_long_help = "Examples:\n  animdb export Croquet -o croquet.wrl\n  animdb export walk --kind motion -o - | animdb check -"
    )]
    Export {
        #[command(flatten)]
        object: ObjectArgs,
        /// The file to write (`-` for standard output).
        #[arg(short, long, value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
        output: PathBuf,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Remove an object and all its versions.
    #[command(after_long_help = "Example:\n  animdb rm old_walk --kind motion")]
    Rm {
        #[command(flatten)]
        object: ObjectArgs,
        /// Remove it even where stored scenes or models contain it (they keep their scene graphs).
        #[arg(long)]
        force: bool,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Show the metadata weights of the ranked query, or set some (attribute=weight).
    #[command(after_long_help = "Examples:\n  animdb weights\n  animdb weights category=3 size=0.5")]
    Weights {
        /// attribute=weight pairs to set before the weights are shown (a weight of 0 ignores the attribute).
        #[arg(value_name = "ATTRIBUTE=WEIGHT")]
        set: Vec<String>,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Run statements of the operation language (files, or `-` for standard input).
    ///
    /// Statements run in order, each on what the earlier ones made; the first error stops them all
    /// and nothing of the failing statement is kept. Table 3 of the paper runs as it is written.
    #[command(after_long_help = "Examples:\n  \
        animdb run table3.ops -o party.wrl\n  \
        echo \"QUERY MODEL WHERE category = 'animal' LIMIT 1\" | animdb run -\n  \
        animdb run edit.ops --check          # parse only, print each statement canonically")]
    Run {
        /// Script files of statements; `-` reads standard input.
        #[arg(required = true, value_name = "SCRIPT", value_hint = clap::ValueHint::FilePath)]
        scripts: Vec<PathBuf>,
        /// Write this scene of the session (default: the last scene a statement made) as VRML97, its
        /// motions on one master clock (`-` for standard output).
        #[arg(short, long, value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
        output: Option<PathBuf>,
        /// The scene to write with -o (a name a statement gave with SAVE AS).
        #[arg(long, value_name = "NAME")]
        scene: Option<String>,
        /// Write each motion on its own TimeSensor, as the database keeps them (for reuse, where the
        /// master clock is for playing).
        #[arg(long, requires = "output")]
        keep_clocks: bool,
        /// Print what each statement did as JSON (docs/JSON.md).
        #[arg(long)]
        json: bool,
        /// Only parse, and print each statement's canonical text.
        #[arg(long)]
        check: bool,
        /// Print only errors and what was stored or written, not each statement and its result.
        #[arg(long, short)]
        quiet: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Retarget a motion: its end effector reaches a new target at the contact frame (inverse kinematics).
    ///
    /// The joints of the chain above the end effector turn, by the damped least-squares solution of
    /// the paper's eq. (1), so that the end effector reaches the target; --keep adds secondary tasks
    /// solved in the null space of the first. What the result reaches is measured on the file written.
    #[command(after_long_help = "Examples:\n  \
        animdb retarget reach.wrl --motion reach --target 0.1,1.2,0.3 -o reached.wrl\n  \
        animdb retarget walk.bvh --motion walk --target 0,0.1,-0.5 --keep hips:above:0.8 --contact 0.5 -o step.wrl")]
    Retarget {
        /// A VRML97 (.wrl, .wrl.gz) or BVH file holding the motion and its model, or the name of a
        /// stored scene or motion.
        #[arg(value_name = "FILE|NAME", add = ArgValueCompleter::new(db_names_or_files))]
        source: String,
        /// The motion to retarget (its name or its TimeSensor's DEF name; `animdb info FILE` lists them).
        #[arg(long, value_name = "NAME")]
        motion: String,
        /// Where the end effector goes: X,Y,Z in metres.
        #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
        target: String,
        /// The end-effector joint (default: the limb end that travels most).
        #[arg(long, value_name = "JOINT")]
        end_effector: Option<String>,
        /// Keep a joint below or above a height in metres: JOINT:below:H or JOINT:above:H (repeatable).
        #[arg(long, value_name = "JOINT:below|above:H")]
        keep: Vec<String>,
        /// Fraction of the motion at which the target is reached, above 0 and at most 1 (default: the
        /// furthest reach; for a loop, the frame closest to the target).
        #[arg(long, value_name = "FRACTION")]
        contact: Option<f64>,
        /// How many joints above the end effector turn.
        #[arg(long, default_value_t = 2, value_name = "N")]
        chain: usize,
        /// Keep the correction after the contact instead of easing it out.
        #[arg(long)]
        hold: bool,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        /// The VRML97 file to write (`-` for standard output).
        #[arg(short, long, value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
        output: PathBuf,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Pair the joints of two skeletons by name (H-Anim, CMU, Mixamo aliases) and list what stayed unmatched.
    #[command(
        after_long_help = "Examples:\n  animdb map walk.bvh figure.wrl\n  animdb map a.bvh b.bvh --mirror --pair LeftHand=r_wrist --json"
    )]
    Map {
        /// The skeleton whose motion would be carried over: a VRML97 or BVH file, or a stored name.
        #[arg(value_name = "SOURCE", add = ArgValueCompleter::new(db_names_or_files))]
        source: String,
        /// The skeleton it would be carried to: a VRML97 or BVH file, or a stored name.
        #[arg(value_name = "TARGET", add = ArgValueCompleter::new(db_names_or_files))]
        target: String,
        /// An explicit pair SOURCE=TARGET, overriding the automatic ones (repeatable).
        #[arg(long = "pair", value_name = "SOURCE=TARGET")]
        pairs: Vec<String>,
        /// Pair left with right.
        #[arg(long)]
        mirror: bool,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Draw a file or a database object as a wireframe: a PNG (an animated one with --frames), or sixel,
    /// braille or half blocks on the terminal (by default sixel where the terminal draws it, else braille).
    #[command(
        group(clap::ArgGroup::new("format").args(["output", "sixel", "braille", "halfblocks"])),
        after_long_help = "Examples:\n  \
            animdb render Croquet --braille\n  \
            animdb render walk.bvh --frames 40 -o walk.png\n  \
            animdb render scene.wrl --time 2 --camera front --select hand --trail hand --sixel"
    )]
    Render {
        /// A VRML97 or BVH file, or the name of a scene, model or motion in the database.
        #[arg(value_name = "FILE|NAME", add = ArgValueCompleter::new(db_names_or_files))]
        source: String,
        /// Seconds on the scene clock (with --motion: on the motion's own).
        #[arg(long, short, default_value_t = 0.0, allow_negative_numbers = true, value_name = "SECONDS")]
        time: f64,
        /// WIDTHxHEIGHT: pixels for PNG and sixel (default 640x480), character cells for braille and
        /// half blocks (default 80x24).
        #[arg(long, value_name = "WxH")]
        size: Option<String>,
        /// front, side, top, or orbit:YAW,PITCH in degrees; the camera is fitted to the scene.
        #[arg(long, default_value = "orbit:30,20", allow_hyphen_values = true, value_name = "VIEW")]
        camera: String,
        /// Orthographic projection instead of perspective.
        #[arg(long)]
        ortho: bool,
        /// N frames spread over the scene's duration, in one stream (an animated PNG with -o).
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..=10_000), value_name = "N")]
        frames: Option<u32>,
        /// Frames per second when playing --frames on the terminal or in the animated PNG.
        #[arg(long, default_value_t = 10.0, value_name = "FPS")]
        fps: f64,
        /// Write a PNG file (`-` for standard output).
        #[arg(short, long, value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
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
        #[arg(long, value_name = "NAME|FILE")]
        theme: Option<String>,
        /// Leave the background undrawn.
        #[arg(long)]
        transparent: bool,
        /// Colours of braille and half blocks (default: what COLORTERM and NO_COLOR say).
        #[arg(long, value_parser = ["truecolor", "256", "none"])]
        color: Option<String>,
        /// Draw this node (a DEF name or joint name) and what is below it in the selection's colour.
        #[arg(long, value_name = "NODE")]
        select: Option<String>,
        /// Play only this motion, started at time 0.
        #[arg(long, value_name = "NAME")]
        motion: Option<String>,
        /// Without the ground grid and axes.
        #[arg(long)]
        bare: bool,
        /// Fit the camera to the --select node instead of the whole scene.
        #[arg(long, requires = "select")]
        fit_selection: bool,
        /// Another file or object drawn underneath in the ghost's colour (the motion before an edit).
        #[arg(long, value_name = "FILE|NAME", add = ArgValueCompleter::new(db_names_or_files))]
        ghost: Option<String>,
        /// Mark an IK target at X,Y,Z in metres (repeatable).
        #[arg(long, allow_hyphen_values = true, value_name = "X,Y,Z")]
        target: Vec<String>,
        /// Draw the path this node (a joint, say) takes over the scene's duration; with --ghost, the
        /// ghost's path too.
        #[arg(long, value_name = "NODE")]
        trail: Option<String>,
        /// With -o FILE: print what the PNG holds, read back from it, as JSON (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// What animdb finds about this terminal, the database and the configuration, and what it will use.
    ///
    /// The terminal's size, colours and graphics (sixel asked of the terminal itself, tmux and SSH
    /// seen through), the database's path, schema version and contents, the keymap and theme files
    /// found: what to paste into a bug report, or read when the preview is not what you expected.
    #[command(after_long_help = "Examples:\n  animdb doctor\n  animdb doctor --db studio.db --json")]
    Doctor {
        /// Print one JSON object, an object a section, instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Open the terminal application (what `animdb` alone does on a terminal), on a scene if named.
    #[command(after_long_help = "Examples:\n  animdb tui Croquet\n  animdb tui --db studio.db --theme light")]
    Tui {
        /// A stored scene, or a VRML97 or BVH file, to open first.
        #[arg(value_name = "SCENE|FILE", add = ArgValueCompleter::new(db_names_or_files))]
        scene: Option<String>,
        /// A keymap file (TOML) overriding the default keys; by default the config directory's
        /// keys.toml (e.g. ~/.config/animdb/keys.toml) when there is one.
        #[arg(long, value_name = "FILE", value_hint = clap::ValueHint::FilePath)]
        keys: Option<PathBuf>,
        /// The preview's colours: a built-in theme (dark, light, high-contrast) or a theme file; by
        /// default the config directory's theme.toml when there is one.
        #[arg(long, value_name = "NAME|FILE")]
        theme: Option<String>,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Work on whole libraries: copy one between an SQLite file and a PostgreSQL server.
    ///
    /// A library is an SQLite file (the default, and `--db FILE`) or a database on a PostgreSQL
    /// server (`--db postgres://USER@HOST/DB`). `db copy` moves one whole from either to the other.
    #[command(after_long_help = "Examples:\n  \
        animdb db copy ~/.local/share/animdb/animdb.db postgres://anna@db.studio/library\n  \
        animdb db copy --help")]
    Db {
        #[command(subcommand)]
        command: DbCommand,
    },
    /// Write the sample library (VRML files and catalog) that the binary embeds, or store it.
    #[command(
        group(clap::ArgGroup::new("what").required(true).args(["write", "seed"])),
        after_long_help = "Examples:\n  animdb sample-db --write sample_db/\n  animdb sample-db --seed --db studio.db"
    )]
    SampleDb {
        /// Write its files (VRML97 and catalog.toml) to DIR.
        #[arg(long, value_name = "DIR", value_hint = clap::ValueHint::DirPath)]
        write: Option<PathBuf>,
        /// Store it in the database (--db): names already there get a new version.
        #[arg(long)]
        seed: bool,
        /// Print what was written or stored as JSON (docs/JSON.md).
        #[arg(long)]
        json: bool,
        #[command(flatten)]
        db: DbArgs,
    },
    /// Print the shell's completion script: names from the database are completed too.
    ///
    /// The script calls animdb back as you press Tab, so that what it completes (commands, flags,
    /// --kind values, the names of stored objects) is always that of the animdb installed.
    #[command(after_long_help = "Install:\n  \
        bash: animdb completions bash > ~/.local/share/bash-completion/completions/animdb\n  \
        zsh:  animdb completions zsh > \"${fpath[1]}/_animdb\"\n  \
        fish: animdb completions fish > ~/.config/fish/completions/animdb.fish")]
    Completions {
        /// The shell to complete for.
        #[arg(value_enum, value_name = "SHELL")]
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff), of animdb or of one of its commands, or write them all to a folder.
    #[command(
        after_long_help = "Examples:\n  animdb man | man -l -\n  animdb man import | man -l -\n  animdb man db copy | man -l -\n  animdb man --dir ~/.local/share/man/man1"
    )]
    Man {
        /// A command whose page to print, as typed after animdb (`import`, `db copy`; default:
        /// animdb's own page).
        #[arg(value_name = "COMMAND")]
        command: Vec<String>,
        /// Write animdb.1 and a page a command (animdb-import.1, animdb-db-copy.1 …) into DIR.
        #[arg(long, value_name = "DIR", value_hint = clap::ValueHint::DirPath, conflicts_with = "command")]
        dir: Option<PathBuf>,
    },
}

#[derive(Subcommand)]
pub enum DbCommand {
    /// Copy a library whole into an empty one: an SQLite file to a PostgreSQL server, or back.
    ///
    /// Every version of every object (with who stored it and when), its scene graph, what contains
    /// what, every metadata row, the metadata keys and the weights are copied, ids kept. The copy
    /// is read back from TO before it is committed: it is there whole, or not at all. TO must hold
    /// no object (a new file, made empty, not seeded; a server database animdb has not used),
    /// unless --replace is given.
    #[command(after_long_help = "Examples:
  \
        animdb db copy ~/.local/share/animdb/animdb.db postgres://anna@db.studio/library\n  \
        animdb db copy postgres://anna@db.studio/library backup.db")]
    Copy {
        /// The library to copy: a database file or a postgres:// URL.
        #[arg(value_name = "FROM", value_hint = clap::ValueHint::FilePath)]
        from: String,
        /// Where to copy it: a new database file or the postgres:// URL of an empty database.
        #[arg(value_name = "TO", value_hint = clap::ValueHint::FilePath)]
        to: String,
        /// Replace what TO holds with the copy (in the copy's transaction: a copy that fails leaves
        /// TO as it was). Without it, a TO that holds objects is refused.
        #[arg(long)]
        replace: bool,
        /// Print one JSON object instead of text (docs/JSON.md).
        #[arg(long)]
        json: bool,
    },
}

impl Command {
    /// The database options of a command that opens one (`None` for one that never does).
    pub fn db(&self) -> Option<&DbArgs> {
        match self {
            Command::Import { db, .. }
            | Command::Ls { db, .. }
            | Command::Query { db, .. }
            | Command::Show { db, .. }
            | Command::Export { db, .. }
            | Command::Rm { db, .. }
            | Command::Weights { db, .. }
            | Command::Run { db, .. }
            | Command::Render { db, .. }
            | Command::Doctor { db, .. }
            | Command::Tui { db, .. }
            | Command::SampleDb { db, .. }
            | Command::Info { db, .. }
            | Command::Pose { db, .. }
            | Command::Lint { db, .. }
            | Command::Retarget { db, .. }
            | Command::Map { db, .. } => Some(db),
            // `db copy` names both of its libraries.
            Command::Check { .. }
            | Command::Fmt { .. }
            | Command::Completions { .. }
            | Command::Man { .. }
            | Command::Db { .. } => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every argument of every command says what it is for: `-h` would show a bare name otherwise.
    #[test]
    fn every_argument_has_help() {
        fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
            for a in cmd.get_arguments() {
                let id = a.get_id().as_str();
                if id == "help" || id == "version" {
                    continue;
                }
                if a.get_help().is_none() {
                    missing.push(format!("{path} {id}"));
                }
            }
            for sub in cmd.get_subcommands() {
                if sub.get_name() == "help" {
                    continue;
                }
                if sub.get_about().is_none() {
                    missing.push(format!("{path} {} (the command)", sub.get_name()));
                }
                walk(sub, &format!("{path} {}", sub.get_name()), missing);
            }
        }
        let mut cmd = Cli::command();
        cmd.build();
        let mut missing = Vec::new();
        walk(&cmd, "animdb", &mut missing);
        assert!(missing.is_empty(), "arguments without help: {missing:?}");
    }

    #[test]
    fn definition_is_consistent() {
        Cli::command().debug_assert();
    }

    /// `--db` is on exactly the commands that open a database, and [`Command::db`] says which.
    #[test]
    fn db_only_where_a_database_is_opened() {
        let cmd = Cli::command();
        for sub in cmd.get_subcommands() {
            let name = sub.get_name();
            let has = sub.get_arguments().any(|a| a.get_id() == "db");
            let mut words = vec!["animdb", name];
            // The smallest valid command line of each, so that it parses.
            let extra: &[&str] = match name {
                "check" | "fmt" | "info" | "import" | "run" => &["x"],
                "pose" => &["x", "--time", "0"],
                "query" | "show" | "rm" | "render" | "lint" => &["x"],
                "export" => &["x", "-o", "y"],
                "retarget" => &["x", "--motion", "m", "--target", "0,0,0", "-o", "y"],
                "map" => &["x", "y"],
                "sample-db" => &["--seed"],
                "completions" => &["bash"],
                "db" => &["copy", "a.db", "b.db"],
                _ => &[],
            };
            if name == "help" {
                continue;
            }
            words.extend(extra);
            let parsed = Cli::try_parse_from(&words).unwrap_or_else(|e| panic!("{words:?}: {e}"));
            let opens = parsed.command.as_ref().and_then(|c| c.db()).is_some();
            assert_eq!(has, opens, "{name}: --db is there: {has}, opens a database: {opens}");
        }
    }

    #[test]
    fn negative_numbers_are_values() {
        let c = Cli::try_parse_from(["animdb", "pose", "f.wrl", "--time", "-1"]).unwrap();
        assert!(matches!(c.command, Some(Command::Pose { time, .. }) if time == -1.0));
        let c = Cli::try_parse_from(["animdb", "render", "f.wrl", "-t", "-0.5"]).unwrap();
        assert!(matches!(c.command, Some(Command::Render { time, .. }) if time == -0.5));
    }

    #[test]
    fn kind_is_a_closed_set() {
        let e = Cli::try_parse_from(["animdb", "ls", "--kind", "scenes"]).err().unwrap().to_string();
        assert!(e.contains("possible values: scene, model, motion"), "{e}");
    }
}
