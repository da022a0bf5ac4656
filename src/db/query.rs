//! The ranked metadata query: `QUERY MODEL|MOTION|SCENE [WHERE cond {AND|OR cond}] [LIMIT n]`.
//!
//! Conditions: `attr = v`, `!=`, `<`, `<=`, `>`, `>=`, `attr LIKE 'pat%'`, `attr ~ 'fuzzy'`,
//! `attr BETWEEN a AND b`; parentheses group; AND binds tighter than OR. Strings take single or double
//! quotes; a bare word is a string too. This is the statement the Query view generates, and a statement
//! of the operation language.

use std::fmt;

use super::Kind;
use crate::vrml::error::suggest;

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Value {
    Number(f64),
    Text(String),
}

impl fmt::Display for Value {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Value::Number(n) => write!(f, "{n}"),
            Value::Text(s) => write!(f, "'{}'", s.replace('\'', "''")),
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Op {
    Eq,
    Ne,
    Lt,
    Le,
    Gt,
    Ge,
    Like,
    Fuzzy,
}

impl Op {
    pub fn symbol(self) -> &'static str {
        match self {
            Op::Eq => "=",
            Op::Ne => "!=",
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
            Op::Like => "LIKE",
            Op::Fuzzy => "~",
        }
    }
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Test {
    Compare(Op, Value),
    Between(f64, f64),
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Cond {
    pub attr: String,
    pub test: Test,
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Filter {
    Cond(Cond),
    And(Vec<Filter>),
    Or(Vec<Filter>),
}

#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Query {
    pub kind: Kind,
    pub filter: Option<Filter>,
    pub limit: Option<usize>,
}

impl fmt::Display for Cond {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.test {
            Test::Compare(op, v) => write!(f, "{} {} {}", self.attr, op.symbol(), v),
            Test::Between(a, b) => write!(f, "{} BETWEEN {a} AND {b}", self.attr),
        }
    }
}

impl fmt::Display for Filter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Filter::Cond(c) => write!(f, "{c}"),
            Filter::And(v) => {
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        f.write_str(" AND ")?;
                    }
                    match x {
                        Filter::Or(_) => write!(f, "({x})")?,
                        _ => write!(f, "{x}")?,
                    }
                }
                Ok(())
            }
            Filter::Or(v) => {
                for (k, x) in v.iter().enumerate() {
                    if k > 0 {
                        f.write_str(" OR ")?;
                    }
                    write!(f, "{x}")?;
                }
                Ok(())
            }
        }
    }
}

/// The canonical text of a query, as the Operation Generator shows it.
impl fmt::Display for Query {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "QUERY {}", self.kind.as_str().to_uppercase())?;
        if let Some(w) = &self.filter {
            write!(f, " WHERE {w}")?;
        }
        if let Some(n) = self.limit {
            write!(f, " LIMIT {n}")?;
        }
        Ok(())
    }
}

impl Filter {
    pub fn conds(&self) -> Vec<&Cond> {
        match self {
            Filter::Cond(c) => vec![c],
            Filter::And(v) | Filter::Or(v) => v.iter().flat_map(|f| f.conds()).collect(),
        }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QueryError {
    #[error("{line}:{col}: expected {expected}, found {found}")]
    Syntax { line: usize, col: usize, expected: String, found: String, help: Option<String> },
    #[error("unknown attribute `{name}`{}; the attributes are: {}", suggestion.as_ref().map(|s| format!(" (did you mean `{s}`?)")).unwrap_or_default(), known.join(", "))]
    UnknownAttribute { name: String, suggestion: Option<String>, known: Vec<String> },
    #[error("`{attr} {op}` compares numbers, but {value} is not one")]
    NotANumber { attr: String, op: &'static str, value: String },
}

impl QueryError {
    pub fn help(&self) -> Option<&str> {
        match self {
            QueryError::Syntax { help, .. } => help.as_deref(),
            _ => None,
        }
    }

    /// The error as [`crate::diagnostic`] shows it, in the query `text`.
    pub fn diagnostic(&self, text: &str) -> crate::diagnostic::Diagnostic {
        use crate::diagnostic::{Diagnostic, Excerpt, Place};
        match self {
            QueryError::Syntax { line, col, expected, found, help } => {
                let quoted = text.lines().nth(line.saturating_sub(1)).unwrap_or("");
                Diagnostic::error(format!("expected {expected}, found {found}"))
                    .origin("query")
                    .place(Place::at(*line, *col, Excerpt::whole(quoted)))
                    .help(help.clone())
            }
            other => Diagnostic::error(other.to_string()).origin("query"),
        }
    }
}

pub(crate) mod parse {
    use nom::IResult;
    use nom::Parser;
    use nom::branch::alt;
    use nom::bytes::complete::{tag, tag_no_case, take_while, take_while1};
    use nom::character::complete::{char, multispace0, satisfy};
    use nom::combinator::{opt, recognize};
    use nom::sequence::{pair, preceded};

    use super::*;

    pub type R<'a, T> = IResult<&'a str, T, nom::error::Error<&'a str>>;

    fn ws<'a, T>(
        p: impl Parser<&'a str, Output = T, Error = nom::error::Error<&'a str>>,
    ) -> impl Parser<&'a str, Output = T, Error = nom::error::Error<&'a str>> {
        preceded(multispace0, p)
    }

    /// A keyword, case-insensitively, not followed by a name character.
    pub fn kw<'a>(k: &'static str) -> impl FnMut(&'a str) -> R<'a, &'a str> {
        move |i: &'a str| {
            let (r, w) = ws(tag_no_case(k)).parse(i)?;
            if r.chars().next().is_some_and(|c| c.is_alphanumeric() || c == '_') {
                return Err(nom::Err::Error(nom::error::Error::new(i, nom::error::ErrorKind::Tag)));
            }
            Ok((r, w))
        }
    }

    pub fn ident(i: &str) -> R<'_, &str> {
        ws(recognize(pair(
            satisfy(|c| c.is_alphabetic() || c == '_'),
            take_while(|c: char| c.is_alphanumeric() || c == '_'),
        )))
        .parse(i)
    }

    pub fn number(i: &str) -> R<'_, f64> {
        let (r, s) = ws(recognize((
            opt(alt((char('-'), char('+')))),
            take_while1(|c: char| c.is_ascii_digit() || c == '.'),
            opt((
                alt((char('e'), char('E'))),
                opt(alt((char('-'), char('+')))),
                take_while1(|c: char| c.is_ascii_digit()),
            )),
        )))
        .parse(i)?;
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok((r, v)),
            _ => Err(nom::Err::Error(nom::error::Error::new(i, nom::error::ErrorKind::Float))),
        }
    }

    /// `'…'` or `"…"`; the quote doubled stands for itself.
    pub fn quoted(i: &str) -> R<'_, String> {
        let (r, _) = multispace0(i)?;
        let Some(q) = r.chars().next().filter(|c| *c == '\'' || *c == '"') else {
            return Err(nom::Err::Error(nom::error::Error::new(i, nom::error::ErrorKind::Char)));
        };
        let mut out = String::new();
        let mut chars = r[1..].char_indices().peekable();
        while let Some((k, c)) = chars.next() {
            if c == q {
                if chars.peek().is_some_and(|(_, d)| *d == q) {
                    out.push(q);
                    chars.next();
                    continue;
                }
                return Ok((&r[1 + k + 1..], out));
            }
            out.push(c);
        }
        Err(nom::Err::Failure(nom::error::Error::new(r, nom::error::ErrorKind::Char)))
    }

    pub fn value(i: &str) -> R<'_, Value> {
        alt((number.map(Value::Number), quoted.map(Value::Text), ident.map(|s| Value::Text(s.to_string())))).parse(i)
    }

    fn op(i: &str) -> R<'_, Op> {
        ws(alt((
            tag("!=").map(|_| Op::Ne),
            tag("<>").map(|_| Op::Ne),
            tag("<=").map(|_| Op::Le),
            tag(">=").map(|_| Op::Ge),
            tag("=").map(|_| Op::Eq),
            tag("<").map(|_| Op::Lt),
            tag(">").map(|_| Op::Gt),
            tag("~").map(|_| Op::Fuzzy),
        )))
        .or(kw("LIKE").map(|_| Op::Like))
        .parse(i)
    }

    fn cond(i: &str) -> R<'_, Filter> {
        let (r, attr) = ident(i)?;
        let attr = attr.to_lowercase();
        if let Ok((r, _)) = kw("BETWEEN")(r) {
            let (r, a) = number(r)?;
            let (r, _) = kw("AND")(r)?;
            let (r, b) = number(r)?;
            return Ok((r, Filter::Cond(Cond { attr, test: Test::Between(a.min(b), a.max(b)) })));
        }
        let (r, op) = op(r)?;
        let (r, v) = value(r)?;
        Ok((r, Filter::Cond(Cond { attr, test: Test::Compare(op, v) })))
    }

    fn term(i: &str) -> R<'_, Filter> {
        if let Ok((r, _)) = ws(char::<&str, nom::error::Error<&str>>('(')).parse(i) {
            let (r, f) = or_expr(r)?;
            let (r, _) = ws(char(')')).parse(r)?;
            return Ok((r, f));
        }
        cond(i)
    }

    fn and_expr(i: &str) -> R<'_, Filter> {
        let (mut r, first) = term(i)?;
        let mut all = vec![first];
        while let Ok((r2, _)) = kw("AND")(r) {
            let (r3, t) = term(r2)?;
            all.push(t);
            r = r3;
        }
        Ok((r, if all.len() == 1 { all.pop().unwrap() } else { Filter::And(all) }))
    }

    pub fn or_expr(i: &str) -> R<'_, Filter> {
        let (mut r, first) = and_expr(i)?;
        let mut all = vec![first];
        while let Ok((r2, _)) = kw("OR")(r) {
            let (r3, t) = and_expr(r2)?;
            all.push(t);
            r = r3;
        }
        Ok((r, if all.len() == 1 { all.pop().unwrap() } else { Filter::Or(all) }))
    }
}

/// How deep parentheses may nest in a condition.
pub const MAX_NESTING: usize = 64;

/// Where the first parenthesis past [`MAX_NESTING`] deep opens, outside quoted strings.
fn too_deep(text: &str) -> Option<&str> {
    let mut depth = 0usize;
    let mut quote = None;
    for (k, c) in text.char_indices() {
        match (quote, c) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '\'' | '"') => quote = Some(c),
            (None, '(') => {
                depth += 1;
                if depth > MAX_NESTING {
                    return Some(&text[k..]);
                }
            }
            (None, ')') => depth = depth.saturating_sub(1),
            _ => {}
        }
    }
    None
}

/// Line and column (from 1) of `rest` within `src`.
fn line_col(src: &str, rest: &str) -> (usize, usize) {
    let off = src.len() - rest.len();
    let before = &src[..off];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map(|l| l.chars().count()).unwrap_or(0) + 1;
    (line, col)
}

fn found(rest: &str) -> String {
    let t = rest.trim_start();
    if t.is_empty() {
        "the end of the query".into()
    } else {
        format!("`{}`", t.split_whitespace().next().unwrap_or(t).chars().take(24).collect::<String>())
    }
}

/// Parses the text of a QUERY statement from `src` (after optional whitespace); returns the query and
/// what follows it. The operation language calls this for its QUERY statements.
pub fn parse_query_prefix(src: &str) -> Result<(Query, &str), QueryError> {
    parse_query_from(src, true)
}

fn parse_query_from(src: &str, keyword: bool) -> Result<(Query, &str), QueryError> {
    use parse::*;
    let fail = |rest: &str, expected: &str, help: Option<&str>| {
        let rest_t = rest.trim_start();
        let (line, col) = line_col(src, rest_t);
        QueryError::Syntax {
            line,
            col,
            expected: expected.into(),
            found: found(rest_t),
            help: help.map(str::to_string),
        }
    };
    let kinds = if keyword { "MODEL, MOTION or SCENE" } else { "QUERY, MODEL, MOTION or SCENE" };
    let r = match kw("QUERY")(src) {
        Ok((r, _)) => r,
        Err(_) if !keyword => src,
        Err(_) => return Err(fail(src, "QUERY", None)),
    };
    let (r, kind_word) = ident(r).map_err(|_| fail(r, kinds, None))?;
    let Some(kind) = Kind::parse(kind_word).or_else(|| Kind::parse(kind_word.trim_end_matches(['s', 'S']))) else {
        let at = &src[src.len() - r.len() - kind_word.len()..];
        return Err(fail(at, kinds, None));
    };
    let mut r = r;
    let mut filter = None;
    if let Ok((r2, _)) = kw("WHERE")(r) {
        // The parser descends a level a parenthesis: a bound before it starts, not a stack overflow.
        if let Some(at) = too_deep(r2) {
            return Err(fail(
                at,
                &format!("at most {MAX_NESTING} parentheses one inside another"),
                Some("a condition needs few parentheses: AND binds before OR"),
            ));
        }
        match or_expr(r2) {
            Ok((r3, f)) => {
                filter = Some(f);
                r = r3;
            }
            Err(nom::Err::Error(e)) | Err(nom::Err::Failure(e)) => {
                let help = if e.input.trim_start().starts_with(['\'', '"']) {
                    Some("close the string with the quote it opened with")
                } else {
                    Some(
                        "a condition is `attribute op value`, op one of = != < <= > >= LIKE ~, or `attribute BETWEEN a AND b`",
                    )
                };
                return Err(fail(e.input, "a condition", help));
            }
            Err(nom::Err::Incomplete(_)) => return Err(fail("", "a condition", None)),
        }
    }
    let mut limit = None;
    if let Ok((r2, _)) = kw("LIMIT")(r) {
        let (r3, n) = number(r2).map_err(|_| fail(r2, "a number after LIMIT", None))?;
        if n < 0.0 || n.fract() != 0.0 {
            return Err(fail(r2, "a whole number after LIMIT", None));
        }
        limit = Some(n as usize);
        r = r3;
    }
    Ok((Query { kind, filter, limit }, r))
}

/// Parses a whole QUERY statement (a trailing `;` is allowed).
pub fn parse_query(src: &str) -> Result<Query, QueryError> {
    whole(src, true)
}

/// A query as a person types it on the command line: the QUERY keyword may be left out
/// (`MODEL WHERE size < 1`).
pub fn parse_query_loosely(src: &str) -> Result<Query, QueryError> {
    whole(src, false)
}

fn whole(src: &str, keyword: bool) -> Result<Query, QueryError> {
    let (q, rest) = parse_query_from(src, keyword)?;
    let rest_t = rest.trim_start();
    let rest_t = rest_t.strip_prefix(';').unwrap_or(rest_t).trim_start();
    if !rest_t.is_empty() {
        let (line, col) = line_col(src, rest_t);
        let expected = if q.filter.is_some() { "AND, OR, LIMIT or the end" } else { "WHERE, LIMIT or the end" };
        return Err(QueryError::Syntax { line, col, expected: expected.into(), found: found(rest_t), help: None });
    }
    Ok(q)
}

/// Checks that every attribute a query names is one the database knows.
pub fn check_attributes(q: &Query, known: &[String]) -> Result<(), QueryError> {
    for c in q.filter.iter().flat_map(|f| f.conds()) {
        if !known.iter().any(|k| k == &c.attr) {
            return Err(QueryError::UnknownAttribute {
                name: c.attr.clone(),
                suggestion: suggest(&c.attr, known.iter().map(String::as_str)),
                known: known.to_vec(),
            });
        }
        if let Test::Compare(op @ (Op::Lt | Op::Le | Op::Gt | Op::Ge), Value::Text(t)) = &c.test {
            return Err(QueryError::NotANumber { attr: c.attr.clone(), op: op.symbol(), value: format!("'{t}'") });
        }
    }
    Ok(())
}

/// How similar two texts are, from 0 to 1 (0: not a match): the whole query inside the text counts
/// high; else the text, or one of its words, within the query's typo budget ([`typo_budget`]) of it,
/// by edit distance.
pub fn similarity(text: &str, query: &str) -> f64 {
    similarity_lower(&text.to_lowercase(), &query.to_lowercase())
}

/// [`similarity`] of texts already in lower case.
pub fn similarity_lower(t: &str, q: &str) -> f64 {
    FuzzyTerm::new(q).similarity(t)
}

/// How many edits (a character added, left out, changed, or two swapped) a `~` term of `len`
/// characters forgives: one per four characters, and at least one, so that a one-letter typo of any
/// word is found, and a short term does not match every other short word.
pub fn typo_budget(len: usize) -> usize {
    (len / 4).max(1)
}

/// A `~` term made ready to be compared with many texts, with the edit distance computed bit-parallel
/// (Hyyrö 2003, optimal string alignment) for an ASCII term of at most 64 characters.
pub struct FuzzyTerm {
    q: String,
    len: usize,
    budget: usize,
    /// Bit j set where the term's j-th byte is that byte (ASCII terms only).
    peq: Option<Box<[u64; 128]>>,
}

impl FuzzyTerm {
    /// The term, in lower case.
    pub fn new(lower: &str) -> FuzzyTerm {
        let len = lower.chars().count();
        let peq = (lower.is_ascii() && (1..=64).contains(&len)).then(|| {
            let mut t = Box::new([0u64; 128]);
            for (j, b) in lower.bytes().enumerate() {
                t[b as usize] |= 1 << j;
            }
            t
        });
        FuzzyTerm { q: lower.to_string(), len, budget: typo_budget(len), peq }
    }

    pub fn text(&self) -> &str {
        &self.q
    }

    /// How many padded trigrams ([`padded_trigrams`]) every text this term matches shares with it, at
    /// least: each edit spoils at most four of the term's (a swap touches two letters), and a text that
    /// contains the term has all its inner ones. Zero where no count can rule a text out.
    pub fn shared_trigrams(&self) -> usize {
        let by_edits = (self.len + 2).saturating_sub(4 * self.budget);
        by_edits.min(self.len.saturating_sub(2))
    }

    fn distance(&self, w: &str) -> usize {
        match &self.peq {
            Some(peq) if w.is_ascii() => osa_bits(peq, self.len, w.as_bytes()),
            _ => crate::vrml::error::edit_distance(w, &self.q),
        }
    }

    /// The similarity of `t` (in lower case) and the term; see [`similarity`].
    pub fn similarity(&self, t: &str) -> f64 {
        if self.q.is_empty() {
            return 0.0;
        }
        if t == self.q {
            return 1.0;
        }
        if t.contains(self.q.as_str()) {
            return 0.8 + 0.2 * self.len as f64 / t.chars().count().max(1) as f64;
        }
        let score = |w: &str| {
            let wl = if w.is_ascii() { w.len() } else { w.chars().count() };
            // An edit distance is at least the difference in length.
            if wl.abs_diff(self.len) > self.budget {
                return 0.0;
            }
            let d = self.distance(w);
            if d > self.budget { 0.0 } else { 1.0 - d as f64 / wl.max(self.len) as f64 }
        };
        let whole = score(t);
        let words = t.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty() && w.len() < t.len());
        whole.max(words.map(score).fold(0.0, f64::max) * 0.95)
    }
}

/// The trigrams of a text and of each of its words, each padded with two marks at both ends: what a `~`
/// term's candidates are found by ([`FuzzyTerm::shared_trigrams`]).
pub fn padded_trigrams(t: &str) -> Vec<[char; 3]> {
    const PAD: char = '\u{1}';
    let mut out = Vec::new();
    let mut add = |w: &str| {
        let c: Vec<char> = [PAD, PAD].into_iter().chain(w.chars()).chain([PAD, PAD]).collect();
        out.extend(c.windows(3).map(|g| [g[0], g[1], g[2]]));
    };
    add(t);
    for w in t.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty() && w.len() < t.len()) {
        add(w);
    }
    out.sort_unstable();
    out.dedup();
    out
}

/// The optimal-string-alignment distance between a pattern of `m` ASCII bytes (given by its match
/// masks) and `t`, one machine word per text byte (Hyyrö, "A bit-vector algorithm for computing
/// Levenshtein and Damerau edit distances", 2003).
fn osa_bits(peq: &[u64; 128], m: usize, t: &[u8]) -> usize {
    let top = 1u64 << (m - 1);
    let mask = if m == 64 { u64::MAX } else { (1u64 << m) - 1 };
    let (mut vp, mut vn, mut d0_prev, mut pm_prev) = (mask, 0u64, 0u64, 0u64);
    let mut score = m;
    for &c in t {
        let pm = peq[c as usize];
        let tr = (((!d0_prev) & pm) << 1) & pm_prev;
        let d0 = ((((pm & vp).wrapping_add(vp)) ^ vp) | pm | vn | tr) & mask;
        let hp = (vn | !(d0 | vp)) & mask;
        let hn = d0 & vp;
        if hp & top != 0 {
            score += 1;
        } else if hn & top != 0 {
            score -= 1;
        }
        let hp = (hp << 1) | 1;
        let hn = hn << 1;
        vp = (hn | !(d0 | hp)) & mask;
        vn = hp & d0;
        d0_prev = d0;
        pm_prev = pm;
    }
    score
}

/// How well one stored value meets a condition, from 0 (not at all) to 1.
pub fn degree(test: &Test, text: &str, num: Option<f64>) -> f64 {
    let num = num.or_else(|| text.trim().parse::<f64>().ok());
    let yes = |b: bool| if b { 1.0 } else { 0.0 };
    match test {
        Test::Between(a, b) => yes(num.is_some_and(|n| n >= *a && n <= *b)),
        Test::Compare(op, Value::Number(v)) => match (op, num) {
            (Op::Eq, Some(n)) => yes((n - v).abs() <= 1e-9 * v.abs().max(1.0)),
            (Op::Ne, Some(n)) => yes((n - v).abs() > 1e-9 * v.abs().max(1.0)),
            (Op::Lt, Some(n)) => yes(n < *v),
            (Op::Le, Some(n)) => yes(n <= *v),
            (Op::Gt, Some(n)) => yes(n > *v),
            (Op::Ge, Some(n)) => yes(n >= *v),
            (Op::Fuzzy, Some(n)) => (1.0 - (n - v).abs() / v.abs().max(n.abs()).max(1e-9)).max(0.0),
            (Op::Like, _) => yes(like(text, &v.to_string())),
            _ => 0.0,
        },
        Test::Compare(op, Value::Text(v)) => match op {
            Op::Eq => yes(text.eq_ignore_ascii_case(v) || text.to_lowercase() == v.to_lowercase()),
            Op::Ne => yes(text.to_lowercase() != v.to_lowercase()),
            Op::Like => yes(like(text, v)),
            Op::Fuzzy => similarity(text, v),
            _ => 0.0,
        },
    }
}

/// SQL LIKE: `%` any run, `_` any one character, case-insensitive.
pub fn like(text: &str, pattern: &str) -> bool {
    fn go(t: &[char], p: &[char]) -> bool {
        match p.first() {
            None => t.is_empty(),
            Some('%') => (0..=t.len()).any(|k| go(&t[k..], &p[1..])),
            Some('_') => !t.is_empty() && go(&t[1..], &p[1..]),
            Some(c) => t.first() == Some(c) && go(&t[1..], &p[1..]),
        }
    }
    let t: Vec<char> = text.to_lowercase().chars().collect();
    let p: Vec<char> = pattern.to_lowercase().chars().collect();
    go(&t, &p)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The definition of `~`, written plainly: what the prepared term must answer.
    fn by_definition(t: &str, q: &str) -> f64 {
        use crate::vrml::error::edit_distance;
        let (n, budget) = (q.chars().count(), typo_budget(q.chars().count()));
        if t == q {
            return 1.0;
        }
        if t.contains(q) {
            return 0.8 + 0.2 * n as f64 / t.chars().count() as f64;
        }
        let score = |w: &str| {
            let d = edit_distance(w, q);
            if d > budget { 0.0 } else { 1.0 - d as f64 / w.chars().count().max(n) as f64 }
        };
        let words = t.split(|c: char| !c.is_alphanumeric()).filter(|w| !w.is_empty() && w.len() < t.len());
        score(t).max(words.map(score).fold(0.0, f64::max) * 0.95)
    }

    proptest::proptest! {
        // The bit-parallel scorer the index uses is the definition, on any texts: short words, typos,
        // swaps, words split by punctuation, non-ASCII.
        #[test]
        fn the_prepared_term_scores_by_the_definition(t in "[a-cé _-]{0,14}", q in "[a-cé]{1,9}") {
            let (want, got) = (by_definition(&t, &q), FuzzyTerm::new(&q).similarity(&t));
            proptest::prop_assert!((want - got).abs() < 1e-12, "{t:?} ~ {q:?}: {want} vs {got}");
        }

        #[test]
        fn the_bit_parallel_distance_is_the_table_s(a in "[abcd]{0,70}", b in "[abcd]{1,64}") {
            let term = FuzzyTerm::new(&b);
            proptest::prop_assert_eq!(term.distance(&a), crate::vrml::error::edit_distance(&a, &b));
        }

        // The candidates the index takes (by shared padded trigrams) hold every text the term matches.
        #[test]
        fn every_match_shares_the_trigrams_the_index_asks_for(t in "[a-e _]{0,16}", q in "[a-e]{1,12}") {
            let term = FuzzyTerm::new(&q);
            if term.similarity(&t) > 0.0 {
                let (tg, qg) = (padded_trigrams(&t), padded_trigrams(&q));
                let shared = qg.iter().filter(|g| tg.binary_search(g).is_ok()).count();
                proptest::prop_assert!(shared >= term.shared_trigrams(), "{t:?} ~ {q:?}: {shared}");
            }
        }
    }

    #[test]
    fn one_letter_typos_of_short_words_match() {
        for (t, q) in
            [("animal", "anmal"), ("animal", "animl"), ("animal", "naimal"), ("dog", "dgo"), ("human", "hman")]
        {
            assert!(FuzzyTerm::new(q).similarity(t) > 0.0, "{t} ~ {q}");
        }
        assert!((similarity("Animal", "animl") - (1.0 - 1.0 / 6.0)).abs() < 1e-12);
        // Two typos in five letters are past the budget.
        assert_eq!(similarity("animal", "anmla"), 0.0);
    }

    #[test]
    fn the_command_line_may_leave_out_the_keyword() {
        let full = parse_query("QUERY MODEL WHERE size < 1 LIMIT 3").unwrap();
        assert_eq!(parse_query_loosely("model where size < 1 limit 3").unwrap(), full);
        assert_eq!(parse_query_loosely("QUERY MODEL WHERE size < 1 LIMIT 3").unwrap(), full);
        // Errors stay located in the text as typed.
        match parse_query_loosely("MODLE WHERE size < 1") {
            Err(QueryError::Syntax { line: 1, col: 1, expected, .. }) => assert!(expected.contains("QUERY, MODEL")),
            other => panic!("{other:?}"),
        }
        // A statement of the language still needs it.
        assert!(parse_query("MODEL WHERE size < 1").is_err());
    }

    #[test]
    fn parses_and_prints() {
        let q = parse_query("query model where Category = \"animal\" and (size < 1 or name ~ 'dgo') limit 5;").unwrap();
        assert_eq!(q.to_string(), "QUERY MODEL WHERE category = 'animal' AND (size < 1 OR name ~ 'dgo') LIMIT 5");
        assert_eq!(parse_query(&q.to_string()).unwrap(), q);
        let q = parse_query("QUERY MOTION WHERE duration BETWEEN 3 AND 1").unwrap();
        assert_eq!(q.to_string(), "QUERY MOTION WHERE duration BETWEEN 1 AND 3");
        let q = parse_query("QUERY SCENE WHERE name LIKE 'Dog%' OR keywords = kick").unwrap();
        assert_eq!(q.to_string(), "QUERY SCENE WHERE name LIKE 'Dog%' OR keywords = 'kick'");
        assert_eq!(
            parse_query("QUERY scene WHERE name = 'it''s'").unwrap().to_string(),
            "QUERY SCENE WHERE name = 'it''s'"
        );
    }

    #[test]
    fn located_errors() {
        let e = parse_query("QUERY MODEL WHERE size <").unwrap_err();
        assert!(e.to_string().starts_with("1:25: expected a condition"), "{e}");
        let e = parse_query("QUERY THING").unwrap_err();
        assert_eq!(e.to_string(), "1:7: expected MODEL, MOTION or SCENE, found `THING`");
        let e = parse_query("QUERY MODEL WHERE name = 'x' LIMT 3").unwrap_err();
        assert_eq!(e.to_string(), "1:30: expected AND, OR, LIMIT or the end, found `LIMT`");
        let e = parse_query("QUERY MODEL WHERE name = 'x").unwrap_err();
        assert!(e.help().unwrap().contains("close the string"), "{e:?}");
    }

    #[test]
    fn unknown_attributes_are_listed() {
        let q = parse_query("QUERY MODEL WHERE colour = 'red'").unwrap();
        let known: Vec<String> = ["color", "name", "size"].iter().map(|s| s.to_string()).collect();
        let e = check_attributes(&q, &known).unwrap_err();
        assert_eq!(
            e.to_string(),
            "unknown attribute `colour` (did you mean `color`?); the attributes are: color, name, size"
        );
    }

    #[test]
    fn degrees() {
        let t =
            |s: &str| parse_query(&format!("QUERY MODEL WHERE {s}")).unwrap().filter.unwrap().conds()[0].test.clone();
        assert_eq!(degree(&t("size < 2"), "1.5", Some(1.5)), 1.0);
        assert_eq!(degree(&t("size < 2"), "2.5", Some(2.5)), 0.0);
        assert_eq!(degree(&t("name = 'DOG'"), "dog", None), 1.0);
        assert_eq!(degree(&t("name LIKE 'do%'"), "Dog_Wagging", None), 1.0);
        assert!(degree(&t("name ~ 'waging'"), "wagging", None) > 0.8);
        // Two edits in six letters are past the budget of one.
        assert_eq!(degree(&t("name ~ 'wagign'"), "wagging", None), 0.0);
        assert_eq!(degree(&t("name ~ 'zebra'"), "wagging", None), 0.0);
        assert!(degree(&t("name ~ 'ball'"), "green_ball", None) > 0.8);
    }
}
