//! The operation language of the paper: statements that edit query results (INSERT, DELETE, EXTRACT,
//! EDIT; GET, USE … MAP, JOIN, DISREGARD, PROJECT; CROP, DUPLICATE, CHANGE SPEED, RETARGET; SAVE AS), as
//! AST values with a canonical printer and a nom parser. Every user action is one of these values.

pub mod ast;
pub mod generate;
pub mod journal;
pub mod parse;
pub mod print;
pub mod script;
pub mod session;
pub mod timing;

pub use ast::{JoinWith, Keep, Path, Statement, Time, Window};
pub use parse::{Located, ParseError, parse_script};
