//! The application's commands, each listed once: its name, default keys, where it applies and a line
//! of help. The status bar, the `?` help, the keymap ([`super::keymap`], which a file may override)
//! and the `:` line all read this list, so nothing about a key is written twice (gitui's way).

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

use super::app::Tab;

/// Where a command applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scope {
    /// In every view.
    Global,
    /// In one view.
    View(Tab),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Command {
    pub name: &'static str,
    /// Keys as written in the help and a keymap: `q`, `?`, `Enter`, `Esc`, `Tab`, `BackTab`, `Space`,
    /// `Up`, `Down`, `PageUp`, `PageDown`, `C-r` (Ctrl), one character otherwise.
    pub keys: &'static [&'static str],
    pub scope: Scope,
    pub help: &'static str,
    /// Shown in the status bar (the others only in `?`).
    pub status: bool,
}

const fn global(name: &'static str, keys: &'static [&'static str], help: &'static str, status: bool) -> Command {
    Command { name, keys, scope: Scope::Global, help, status }
}

const fn view(tab: Tab, name: &'static str, keys: &'static [&'static str], help: &'static str) -> Command {
    Command { name, keys, scope: Scope::View(tab), help, status: true }
}

pub const COMMANDS: &[Command] = &[
    view(Tab::Query, "edit_field", &["Enter"], "edit the field / use the result (INSERT, GET)"),
    view(Tab::Query, "target", &["t"], "choose where the result goes: scene, parent or model"),
    view(Tab::Query, "query_window", &["T"], "when the result shows or plays (frames; empty: always)"),
    view(Tab::Query, "kind", &["m"], "query models, motions or scenes"),
    view(Tab::Query, "weight", &["w"], "set how much an attribute weighs in the ranking (attribute=weight)"),
    view(Tab::Query, "clear_field", &["x"], "clear the field"),
    view(Tab::SceneGraph, "find", &["/"], "find a node by name"),
    view(Tab::SceneGraph, "delete", &["d"], "DELETE the node"),
    view(Tab::SceneGraph, "extract", &["e"], "EXTRACT the node as a model (asks a name)"),
    view(Tab::SceneGraph, "get", &["g"], "GET the motion (asks a name)"),
    view(Tab::SceneGraph, "insert_into", &["i"], "INSERT this scene or model into another (asks where)"),
    view(Tab::SceneGraph, "use_motion", &["U"], "USE a motion of the session on the node (asks which)"),
    view(Tab::SceneGraph, "disregard", &["D"], "DISREGARD the motion"),
    view(Tab::SceneGraph, "new_scene", &["n"], "NEW SCENE (asks a name)"),
    view(Tab::SceneGraph, "open", &["o"], "OPEN a stored scene (asks its name)"),
    view(Tab::SceneGraph, "choose", &["c"], "work on another scene, without a statement (asks its name)"),
    view(Tab::Metadata, "nudge_up", &["l", "Right"], "the field a step up"),
    view(Tab::Metadata, "nudge_down", &["h", "Left"], "the field a step down"),
    view(Tab::Metadata, "scale_all_up", &["L"], "all three scales a step up"),
    view(Tab::Metadata, "scale_all_down", &["H"], "all three scales a step down"),
    view(Tab::Metadata, "coarse", &["s"], "fine or coarse steps (1 cm / 10 cm, ×1.01 / ×1.1, 1° / 15°)"),
    view(Tab::Metadata, "type_value", &["="], "type the field's value"),
    view(Tab::Metadata, "pick_node", &["o"], "choose the node to edit"),
    view(Tab::Adjust, "nudge_up", &["l", "Right"], "the field a step up"),
    view(Tab::Adjust, "nudge_down", &["h", "Left"], "the field a step down"),
    view(Tab::Adjust, "coarse", &["s"], "fine or coarse steps"),
    view(Tab::Adjust, "type_value", &["="], "type the field's value"),
    view(Tab::Adjust, "pick_motion", &["o"], "choose the motion to adjust"),
    view(Tab::Timeline, "find", &["/"], "go to a motion's bar or a model's track, by name"),
    view(Tab::Timeline, "pick_session_motion", &["o"], "choose the session's motion the window puts in"),
    view(Tab::Timeline, "window_start_down", &["h", "Left"], "the window starts earlier"),
    view(Tab::Timeline, "window_start_up", &["l", "Right"], "the window starts later"),
    view(Tab::Timeline, "window_end_down", &["H"], "the window ends earlier"),
    view(Tab::Timeline, "window_end_up", &["L"], "the window ends later"),
    view(Tab::Timeline, "coarse", &["s"], "a frame or ten a step"),
    view(Tab::Timeline, "type_window", &["="], "type the window (from to, in frames)"),
    view(Tab::Timeline, "use_window", &["U"], "USE the chosen motion on the model over the window"),
    view(Tab::Timeline, "join_window", &["J"], "JOIN the chosen motion with the bar's motion over the window"),
    view(Tab::Timeline, "project_window", &["P"], "PROJECT the bar's motion to the window"),
    view(Tab::Retarget, "pick_retarget_motion", &["o"], "choose the motion to retarget"),
    view(Tab::Retarget, "pick_retarget_target", &["t"], "choose what the end effector reaches for"),
    view(Tab::Retarget, "pick_effector", &["e"], "choose the end effector (else it is inferred)"),
    view(Tab::Retarget, "effector_found", &["E"], "infer the end effector again"),
    view(Tab::Retarget, "nudge_up", &["l", "Right"], "the field a step up"),
    view(Tab::Retarget, "nudge_down", &["h", "Left"], "the field a step down"),
    view(Tab::Retarget, "coarse", &["s"], "fine or coarse steps (1 cm / 10 cm)"),
    view(Tab::Retarget, "type_value", &["="], "type the field's value"),
    view(Tab::Retarget, "contact_here", &["c"], "the contact is the playhead's time ([ ] { } scrub)"),
    view(Tab::Retarget, "contact_found", &["C"], "find the contact from the motion again"),
    view(Tab::Retarget, "hold", &["x"], "HOLD: keep the correction after the contact"),
    view(Tab::Retarget, "pick_keep", &["K"], "KEEP a joint below or above a height (choose it; none: no KEEP)"),
    view(Tab::Mapping, "pick_map_motion", &["o"], "choose the session's motion to map"),
    view(Tab::Mapping, "pick_map_model", &["t"], "choose the model it goes on"),
    view(Tab::Mapping, "pair_joint", &["p"], "choose the joint the channel goes to"),
    view(Tab::Mapping, "mirror", &["M"], "mirror: left goes to right"),
    view(Tab::Vrml, "search", &["/"], "search the text"),
    view(Tab::Vrml, "next_match", &["n"], "next match"),
    view(Tab::Vrml, "save_file", &["w"], "SAVE … TO FILE (asks a path)"),
    view(Tab::Database, "kind_filter", &["m"], "show scenes, models, motions or all"),
    view(Tab::Database, "save_db", &["W"], "SAVE the current scene TO DATABASE"),
    view(Tab::Database, "import", &["i"], "import a VRML97 or BVH file, or a folder of them (asks the path)"),
    view(Tab::Database, "attribute", &["e"], "set an attribute of the object (key=value; key= removes it)"),
    view(Tab::Database, "weight", &["w"], "set a query weight (attribute=weight)"),
    view(Tab::Database, "remove", &["r"], "remove the object, every version (asks first)"),
    global("accept", &["Enter"], "accept the pending statement", false),
    global("back", &["Esc"], "back out: close, cancel, discard the pending statement", false),
    global("up", &["k", "Up"], "move up", false),
    global("down", &["j", "Down"], "move down", false),
    global("page_up", &["PageUp"], "a page up", false),
    global("page_down", &["PageDown"], "a page down", false),
    global("next_view", &["Tab"], "next view", false),
    global("previous_view", &["BackTab"], "previous view", false),
    global("view_1", &["1"], "Query", false),
    global("view_2", &["2"], "Scene Graph", false),
    global("view_3", &["3"], "Model Metadata", false),
    global("view_4", &["4"], "Motion Adjustment", false),
    global("view_5", &["5"], "Timeline", false),
    global("view_6", &["6"], "Retarget", false),
    global("view_7", &["7"], "Motion Mapping", false),
    global("view_8", &["8"], "VRML Text", false),
    global("view_9", &["9"], "Database", false),
    global("save_as", &["a"], "SAVE AS: give the pending statement a result name", true),
    global("command_line", &[":"], "type statements of the language", true),
    global("write_script", &["X"], "write the session's statements to a script animdb run replays", false),
    global("undo", &["u"], "undo the last statement", true),
    global("redo", &["C-r"], "redo", false),
    global("restore", &[], ":restore offers back the sessions set aside (n at the restore offer)", false),
    global("play", &["Space"], "play / pause the preview", true),
    global("step_back", &["["], "a frame back", false),
    global("step_forward", &["]"], "a frame on", false),
    global("preview", &["p"], "show or hide the preview", false),
    global("orbit_left", &["<"], "turn the camera left", false),
    global("orbit_right", &[">"], "turn the camera right", false),
    global("zoom_in", &["+", "="], "zoom in", false),
    global("zoom_out", &["-"], "zoom out", false),
    global("fit", &["0"], "fit the view to the scene", false),
    global("scrub_back", &["{"], "a second back", false),
    global("scrub_forward", &["}"], "a second on", false),
    global("to_start", &["Home"], "back to the start", false),
    global("help", &["?"], "all the keys", true),
    global("quit", &["q"], "quit (asks when there are unsaved changes)", true),
];

/// Whether `key` (as written in [`Command::keys`]) is the key event `ev`.
pub fn matches(key: &str, ev: &KeyEvent) -> bool {
    let ctrl = ev.modifiers.contains(KeyModifiers::CONTROL);
    if let Some(c) = key.strip_prefix("C-") {
        return ctrl && matches!(ev.code, KeyCode::Char(k) if c.chars().eq(std::iter::once(k)));
    }
    if ctrl {
        return false;
    }
    match (key, ev.code) {
        ("Enter", KeyCode::Enter)
        | ("Esc", KeyCode::Esc)
        | ("Tab", KeyCode::Tab)
        | ("BackTab", KeyCode::BackTab)
        | ("Up", KeyCode::Up)
        | ("Down", KeyCode::Down)
        | ("Left", KeyCode::Left)
        | ("Right", KeyCode::Right)
        | ("PageUp", KeyCode::PageUp)
        | ("PageDown", KeyCode::PageDown)
        | ("Backspace", KeyCode::Backspace)
        | ("Home", KeyCode::Home)
        | ("End", KeyCode::End)
        | ("Space", KeyCode::Char(' ')) => true,
        (k, KeyCode::Char(c)) => k.chars().eq(std::iter::once(c)),
        _ => false,
    }
}

/// The command named `name` where `tab` is focused: the view's own, else a global one (the `:` line's
/// `undo`, `redo`, `help` …).
pub fn named(tab: Tab, name: &str) -> Option<&'static Command> {
    let find = |scope: Scope| COMMANDS.iter().find(|c| c.scope == scope && c.name.eq_ignore_ascii_case(name));
    find(Scope::View(tab)).or_else(|| find(Scope::Global))
}

/// The commands of the status bar in `tab`: the view's, then the global ones marked for it.
pub fn status(tab: Tab) -> impl Iterator<Item = &'static Command> {
    let own = COMMANDS.iter().filter(move |c| c.scope == Scope::View(tab));
    own.chain(COMMANDS.iter().filter(|c| c.scope == Scope::Global && c.status))
}
