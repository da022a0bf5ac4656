//! The operation language of the paper: statements that edit query results (INSERT, DELETE, EXTRACT,
//! EDIT; GET, USE … MAP, JOIN, DISREGARD, PROJECT; CROP, DUPLICATE, CHANGE SPEED, RETARGET; SAVE AS), as
//! AST values with a canonical printer and a nom parser. Every user action is one of these values.

pub mod ast;
pub mod generate;
pub mod journal;
pub mod limits;
pub mod lineage;
pub mod parse;
pub mod print;
pub mod script;
pub mod seam;
pub mod session;
pub mod strike;
pub mod timing;

pub use ast::{JoinWith, Keep, Path, Statement, Time, Window};
pub use parse::{Located, ParseError, parse_script};

/// The words of the language besides those a statement starts with ([`parse::STARTS`]).
const OTHER_WORDS: &[&str] = &[
    "MAP",
    "SPEED",
    "SCENE",
    "AS",
    "TO",
    "FROM",
    "OF",
    "PARENT",
    "ROOT",
    "WHEN",
    "WITH",
    "BY",
    "POSITION",
    "SIZE",
    "ORIENTATION",
    "EFFECTOR",
    "KEEP",
    "BELOW",
    "ABOVE",
    "CONTACT",
    "CHAIN",
    "HOLD",
    "FILE",
    "DATABASE",
    "VERSION",
    "MODEL",
    "MOTION",
    "WHERE",
    "AND",
    "OR",
    "LIMIT",
    "BETWEEN",
    "LIKE",
    "translation",
];

/// Every word of the language, as a statement line completes them.
pub fn keywords() -> impl Iterator<Item = &'static str> {
    parse::STARTS.iter().chain(OTHER_WORDS).copied()
}
