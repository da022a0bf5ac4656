//! A small popup list to choose from (a scene, a parent node, a model): typing filters it, the arrows
//! move, Enter chooses, Esc backs out.

use crossterm::event::{KeyCode, KeyEvent, KeyModifiers};

/// What a choice is for.
#[derive(Debug, Clone, PartialEq)]
pub enum Picked {
    /// The scene a Query result goes into.
    Scene,
    /// The node of `scene` a model or scene is inserted under.
    Parent {
        scene: String,
    },
    /// The model of `scene` a motion is used on.
    Model {
        scene: String,
    },
    /// The node of `scene` the Model Metadata view edits.
    Node {
        scene: String,
    },
    /// The motion the Motion Adjustment view adjusts.
    Motion,
    /// The scene the Scene Graph's scene is inserted into, then its parent there.
    InsertInto {
        object: String,
    },
    InsertUnder {
        object: String,
        scene: String,
    },
    /// The Motion Mapping view's motion, model, and the joint a channel goes to.
    MapMotion,
    MapModel,
    MapJoint,
    /// The Retarget view's motion, target object and end effector.
    RetargetMotion,
    RetargetTarget,
    Effector,
    KeepJoint,
    /// The motion of the session the Timeline's window puts in.
    TimelineMotion,
    /// The motion used on the Scene Graph's selected node.
    UseOn {
        node: Vec<String>,
    },
    /// The version of a stored scene to open, from the lines offered (version, line).
    Version {
        scene: String,
        lines: Vec<(u32, String)>,
    },
    /// The one motion a model just inserted keeps of the several it brought (`owner`: `Scene.model`);
    /// the others are DISREGARDed.
    KeepOnly {
        owner: String,
        motions: Vec<String>,
    },
}

#[derive(Debug, Clone, PartialEq)]
pub struct Picker {
    pub title: String,
    pub items: Vec<String>,
    pub filter: String,
    /// Among the items the filter keeps.
    pub cursor: usize,
    pub then: Picked,
}

/// What a key did to the picker.
pub enum Outcome {
    Open(Picker),
    Chosen(String, Picked),
    Cancelled,
}

/// How many characters the first run of `want`'s letters in order spans in `item`: the tighter, the
/// likelier meant.
fn span(item: &str, want: &[char]) -> usize {
    let chars: Vec<char> = item.chars().collect();
    let (mut at, mut first) = (0, None);
    for w in want {
        match chars[at..].iter().position(|c| c == w) {
            Some(k) => {
                first.get_or_insert(at + k);
                at += k + 1;
            }
            None => return usize::MAX,
        }
    }
    at - first.unwrap_or(0)
}

impl Picker {
    pub fn new(title: impl Into<String>, items: Vec<String>, then: Picked) -> Picker {
        Picker { title: title.into(), items, filter: String::new(), cursor: 0, then }
    }

    /// The items the filter keeps: those holding its letters in order (case-insensitive); the one
    /// it names exactly first, then those it starts, those where it starts a part of the name (after
    /// `_` or `.`: `r_wr` in `Barmaid_r_wrist`), those that hold it whole, then the rest, the tightest
    /// first.
    pub fn shown(&self) -> Vec<&str> {
        let f: Vec<char> = self.filter.to_lowercase().chars().collect();
        let low = self.filter.to_lowercase();
        let mut kept: Vec<&str> = self
            .items
            .iter()
            .filter(|i| {
                let mut want = f.iter().peekable();
                for c in i.to_lowercase().chars() {
                    if want.peek() == Some(&&c) {
                        want.next();
                    }
                }
                want.peek().is_none()
            })
            .map(String::as_str)
            .collect();
        if !low.is_empty() {
            // A stable sort: within each rank the list keeps its own order.
            kept.sort_by_key(|i| {
                let i = i.to_lowercase();
                let part = i.match_indices(&low).any(|(k, _)| k == 0 || matches!(i.as_bytes()[k - 1], b'_' | b'.'));
                let rank = if i == low {
                    0
                } else if i.starts_with(&low) {
                    1
                } else if part {
                    2
                } else if i.contains(&low) {
                    3
                } else {
                    4
                };
                (rank, if rank == 4 { span(&i, &f) } else { 0 })
            });
        }
        kept
    }

    pub fn key(mut self, ev: KeyEvent) -> Outcome {
        let ctrl = ev.modifiers.contains(KeyModifiers::CONTROL);
        let n = self.shown().len();
        match ev.code {
            KeyCode::Esc => return Outcome::Cancelled,
            KeyCode::Enter => {
                return match self.shown().get(self.cursor) {
                    Some(s) => Outcome::Chosen(s.to_string(), self.then),
                    None => Outcome::Open(self),
                };
            }
            KeyCode::Up => self.cursor = self.cursor.saturating_sub(1),
            KeyCode::Char('p') if ctrl => self.cursor = self.cursor.saturating_sub(1),
            KeyCode::Down => self.cursor = (self.cursor + 1).min(n.saturating_sub(1)),
            KeyCode::Char('n') if ctrl => self.cursor = (self.cursor + 1).min(n.saturating_sub(1)),
            _ => {
                if super::edit::edit(&mut self.filter, &ev) {
                    self.cursor = 0;
                }
            }
        }
        Outcome::Open(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(c: KeyCode) -> KeyEvent {
        KeyEvent::new(c, KeyModifiers::NONE)
    }

    #[test]
    fn typing_filters_and_enter_chooses_what_is_shown() {
        let p = Picker::new("into", vec!["Maggie".into(), "Maggie_Bed".into(), "Croquet".into()], Picked::Scene);
        let Outcome::Open(p) = p.key(key(KeyCode::Char('m'))).then_open().key(key(KeyCode::Char('b'))) else {
            panic!("still open")
        };
        assert_eq!(p.shown(), vec!["Maggie_Bed"]);
        assert!(matches!(p.key(key(KeyCode::Enter)), Outcome::Chosen(s, Picked::Scene) if s == "Maggie_Bed"));
        let p = Picker::new("into", vec!["a".into()], Picked::Scene);
        let Outcome::Open(p) = p.key(key(KeyCode::Char('z'))) else { panic!() };
        assert!(p.shown().is_empty());
        assert!(matches!(p.key(key(KeyCode::Enter)), Outcome::Open(_)), "nothing to choose stays open");
        let p = Picker::new("into", vec!["a".into()], Picked::Scene);
        assert!(matches!(p.key(key(KeyCode::Esc)), Outcome::Cancelled));
    }

    #[test]
    fn what_the_filter_starts_a_part_of_comes_before_what_merely_holds_its_letters() {
        let effectors = ["Barmaid_l_wrist", "Barmaid_r_elbow", "Barmaid_r_wrist", "Barmaid_r_shoulder"];
        let mut p = Picker::new("effector", effectors.map(String::from).into(), Picked::Effector);
        p.filter = "r_wr".into();
        assert_eq!(p.shown().first(), Some(&"Barmaid_r_wrist"), "{:?}", p.shown());
        p.filter = "lwr".into();
        assert_eq!(p.shown().first(), Some(&"Barmaid_l_wrist"), "{:?}", p.shown());
    }

    impl Outcome {
        fn then_open(self) -> Picker {
            match self {
                Outcome::Open(p) => p,
                _ => panic!("closed"),
            }
        }
    }
}
