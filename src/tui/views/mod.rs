//! One module a view: its own state, the statement it builds, and its draw function.

pub mod adjust;
pub mod database;
pub mod fields;
pub mod graph;
pub mod mapping;
pub mod metadata;
pub mod query;
pub mod retarget;
pub mod text;
pub mod timeline;

/// Where a list's cursor goes on a moving command (`up`, `down`, `page_up`, `page_down`, `top`,
/// `bottom`), among
/// `len` rows, a page being `page` rows; `None` for any other command.
pub fn moved(cursor: usize, name: &str, len: usize, page: usize) -> Option<usize> {
    let last = len.saturating_sub(1);
    Some(match name {
        "up" => cursor.saturating_sub(1),
        "down" => (cursor + 1).min(last),
        "page_up" => cursor.saturating_sub(page),
        "page_down" => (cursor + page).min(last),
        "top" => 0,
        "bottom" => last,
        _ => return None,
    })
}

/// Tab completion of the last word of a statement line: the one name that starts so, else as much as
/// all the names that start so share, and the names it could still be when it is ambiguous (for the
/// user to see). Names that start so in the case typed come first (`Sc` is the scene `Scene`, not the
/// keyword `SCENE`); a word no name starts so in its case completes without regard to case (`ins` →
/// `INSERT`). A name is written as stored.
pub fn completion(line: &str, names: &[String]) -> (String, Vec<String>) {
    let (head, prefix, seg) = split_completed(line);
    if seg.is_empty() {
        return (line.to_string(), Vec::new());
    }
    let exact: Vec<&String> = names.iter().filter(|n| n.starts_with(seg)).collect();
    let hits: Vec<&String> = if exact.is_empty() {
        let low = seg.to_lowercase();
        names.iter().filter(|n| n.to_lowercase().starts_with(&low)).collect()
    } else {
        exact
    };
    let Some(first) = hits.first() else { return (line.to_string(), Vec::new()) };
    // What they all share, in the first one's case (all share the case typed, where they match in it).
    let mut common: String = first.to_string();
    for h in &hits[1..] {
        let n = common.chars().zip(h.chars()).take_while(|(a, b)| a == b).count();
        common = common.chars().take(n).collect();
    }
    let listed = if hits.len() > 1 { hits.iter().map(|h| h.to_string()).collect() } else { Vec::new() };
    if common.chars().count() < seg.chars().count() {
        return (line.to_string(), listed);
    }
    let done = if hits.len() == 1 { format!("{common} ") } else { common };
    (format!("{head}{prefix}{done}"), listed)
}

/// What Tab completes on a statement line: the line before the last word, the last word's path up to
/// its last segment, and that segment (a path completes its last segment).
fn split_completed(line: &str) -> (&str, &str, &str) {
    let start = line.rfind(|c: char| c.is_whitespace() || c == '(' || c == ',').map(|k| k + 1).unwrap_or(0);
    let (head, word) = line.split_at(start);
    let (prefix, seg) = match word.rfind('.') {
        Some(k) => word.split_at(k + 1),
        None => ("", word),
    };
    (head, prefix, seg)
}

/// The part of a statement line that Tab completes: its last word's last segment.
pub fn completing(line: &str) -> &str {
    split_completed(line).2
}

/// Tab completion of a file path: the one entry of its folder that starts so (a folder gets its `/`),
/// else as much as the entries that start so share.
pub fn complete_path(text: &str) -> String {
    let (dir, stem) = match text.rfind('/') {
        Some(k) => text.split_at(k + 1),
        None => ("", text),
    };
    let listed = std::fs::read_dir(if dir.is_empty() { "." } else { dir });
    let names: Vec<String> = listed
        .map(|it| {
            it.flatten()
                .map(|e| {
                    let mut n = e.file_name().to_string_lossy().into_owned();
                    if e.file_type().is_ok_and(|t| t.is_dir()) {
                        n.push('/');
                    }
                    n
                })
                .filter(|n| n.starts_with(stem) && (!n.starts_with('.') || stem.starts_with('.')))
                .collect()
        })
        .unwrap_or_default();
    let Some(first) = names.first() else { return text.to_string() };
    let mut common = first.clone();
    for n in &names[1..] {
        let k = common.chars().zip(n.chars()).take_while(|(a, b)| a == b).count();
        common = common.chars().take(k).collect();
    }
    format!("{dir}{common}")
}

#[cfg(test)]
mod tests {
    use super::{complete_path, completion};

    fn complete(line: &str, names: &[String]) -> String {
        completion(line, names).0
    }

    #[test]
    fn a_path_completes_from_its_folder() {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("walk.wrl"), "").unwrap();
        std::fs::write(dir.path().join("walk.bvh"), "").unwrap();
        std::fs::create_dir(dir.path().join("scenes")).unwrap();
        let base = format!("{}/", dir.path().display());
        assert_eq!(complete_path(&format!("{base}sc")), format!("{base}scenes/"));
        assert_eq!(complete_path(&format!("{base}wa")), format!("{base}walk."));
        assert_eq!(complete_path(&format!("{base}walk.w")), format!("{base}walk.wrl"));
        assert_eq!(complete_path(&format!("{base}zz")), format!("{base}zz"));
    }

    #[test]
    fn the_last_word_completes() {
        let names: Vec<String> =
            ["CROP", "CHANGE", "Croquet", "Maggie_on_sofa", "Maggie_on_Bed"].map(String::from).into();
        assert_eq!(complete("del", &["DELETE".to_string()]), "DELETE ");
        assert_eq!(complete("INSERT bed TO Mag", &names), "INSERT bed TO Maggie_on_");
        assert_eq!(complete("GET x FROM Croquet.ba", &["ball1".to_string()]), "GET x FROM Croquet.ball1 ");
        assert_eq!(complete("zz", &names), "zz");
        // The case typed first: a stored name is not made a keyword, nor a keyword's case forced on it.
        let names: Vec<String> = ["SCENE", "Scene", "CROP", "Croquet", "Bedroom", "bed"].map(String::from).into();
        assert_eq!(complete("INSERT Nancy TO Sc", &names), "INSERT Nancy TO Scene ");
        assert_eq!(complete("OPEN Cro", &names), "OPEN Croquet ");
        assert_eq!(complete("crop", &names), "CROP ");
        assert_eq!(completion("cro", &names), ("cro".to_string(), vec!["CROP".to_string(), "Croquet".to_string()]));
        // Ambiguous: as far as they agree, and the candidates listed.
        let (line, listed) = completion("OPEN Be", &names);
        assert_eq!(line, "OPEN Bedroom ");
        assert!(listed.is_empty());
        let (line, listed) = completion("OPEN be", &names);
        assert_eq!((line.as_str(), listed.len()), ("OPEN bed ", 0));
        let (line, listed) = completion("OPEN B", &["Bedroom".to_string(), "Bowling_Alley".to_string()]);
        assert_eq!(line, "OPEN B");
        assert_eq!(listed, ["Bedroom", "Bowling_Alley"]);
    }
}
