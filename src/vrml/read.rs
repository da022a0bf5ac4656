//! The VRML97 reader: bytes (plain or gzip) to a [`Scene`], with located errors and warnings.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use super::defs::Defs;
use super::error::{ReadError, SyntaxError, SyntaxErrorKind, Warning, locate, locate_all, suggest};
use super::lex::{
    PErr, PResult, commit, describe, expected, float32, float64, hard, ident, int32, peek, peek_number, peek_word,
    skip_ws, string, sym,
};
use super::{source, stream};
use crate::scene::{
    Access, Builtin, Field, FieldType, FieldValue, GenericItem, Image, InterfaceDecl, Node, NodeId, NodeKind, Proto,
    ProtoBody, ProtoId, Route, Scene, Statement, schema,
};

/// Limits that keep hostile input from exhausting memory or the stack.
#[derive(Debug, Clone)]
pub struct ReadOptions {
    /// Deepest nesting of nodes accepted.
    pub max_depth: usize,
    /// Largest size a gzip file may expand to.
    pub max_inflated: u64,
    /// Most nodes a file may hold: bytes are bounded, but a gzip of 815 KB inflates within them to
    /// forty million nodes, which memory is not.
    pub max_nodes: usize,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions { max_depth: 200, max_inflated: 512 << 20, max_nodes: 8_000_000 }
    }
}

/// A scene read from a file, with what was wrong in it but readable anyway.
#[derive(Debug, Clone)]
pub struct Parsed {
    pub scene: Scene,
    pub warnings: Vec<Warning>,
}

/// Reads a `.wrl` or gzip-compressed `.wrl(.gz)` file. Inline urls that name missing files give warnings.
pub fn read_file(path: &Path, opts: &ReadOptions) -> Result<Parsed, ReadError> {
    let file = std::fs::File::open(path).map_err(|source| ReadError::Io { path: path.to_path_buf(), source })?;
    read_from(file, Some(path), opts, true)
}

/// Reads the bytes of the file at `path` (already read), resolving Inline urls beside it.
pub fn read_bytes_at(bytes: &[u8], path: &Path, opts: &ReadOptions) -> Result<Parsed, ReadError> {
    read_from(bytes, Some(path), opts, true)
}

/// Reads VRML97 from bytes (gzip detected by its magic bytes); `origin` names the file in messages.
pub fn read_bytes(bytes: &[u8], origin: Option<&Path>, opts: &ReadOptions) -> Result<Parsed, ReadError> {
    read_from(bytes, origin, opts, false)
}

/// Reads VRML97 text held in memory.
pub fn read_str(text: &str) -> Result<Parsed, ReadError> {
    read_bytes(text.as_bytes(), None, &ReadOptions::default())
}

/// Reads VRML97 as it comes from `src` (gzip detected by its magic bytes), never holding more of the
/// text than the statements being read (see [`super::stream`]). With `inlines`, the Inline urls
/// that name files missing beside `origin` are warned about.
pub fn read_from(
    mut src: impl std::io::Read,
    origin: Option<&Path>,
    opts: &ReadOptions,
    inlines: bool,
) -> Result<Parsed, ReadError> {
    let file = origin.map(Path::to_path_buf);
    let at_start = |kind| {
        ReadError::Syntax(Box::new(SyntaxError {
            file: file.clone(),
            line: 1,
            col: 1,
            kind,
            excerpt: Default::default(),
        }))
    };
    let io = |source| ReadError::Io { path: file.clone().unwrap_or_else(|| "<input>".into()), source };
    // The gzip magic and the header line, with enough of the line to quote it: a file that is
    // not VRML97 (a binary, a video) is refused from its first bytes, not read to its first `}`.
    let mut head = [0u8; 1024];
    let mut got = 0;
    while got < head.len() {
        match src.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(io(e)),
        }
    }
    let head = &head[..got];
    let gzip = source::is_gzip(head);
    if !gzip && let Err(e) = header(head) {
        let (line, col, excerpt) = locate(head, 0);
        return Err(ReadError::Syntax(Box::new(SyntaxError { file, line, col, kind: e.kind, excerpt })));
    }
    let src = std::io::Read::chain(head, src);
    let (parsed, inline_sites) = if gzip {
        let inflated = flate2::read::MultiGzDecoder::new(src);
        parse_pieces(stream::Pieces::new(inflated, Some(opts.max_inflated)), file.clone(), opts).map_err(
            |e| match e {
                Failed::Read(e) => e,
                Failed::Stopped(stream::Stop::TooLarge) => {
                    at_start(SyntaxErrorKind::GzipTooLarge { limit: opts.max_inflated })
                }
                Failed::Stopped(stream::Stop::Io(e)) => {
                    at_start(SyntaxErrorKind::CorruptGzip { reason: e.to_string() })
                }
            },
        )?
    } else {
        parse_pieces(stream::Pieces::new(src, None), file.clone(), opts).map_err(|e| match e {
            Failed::Read(e) => e,
            Failed::Stopped(stream::Stop::Io(e)) => io(e),
            Failed::Stopped(stream::Stop::TooLarge) => unreachable!("plain text is read without a limit"),
        })?
    };
    let mut parsed = parsed;
    if inlines && let Some(path) = origin {
        check_inlines(&mut parsed, path, inline_sites);
    }
    Ok(parsed)
}

enum Failed {
    Read(ReadError),
    Stopped(stream::Stop),
}

/// An Inline and where it was written.
type InlineSites = Vec<(NodeId, Located)>;
type Located = (usize, usize, crate::diagnostic::Excerpt);

/// What the statements of the file build, run after run, with warnings located as each run ends
/// (while its lines are held).
fn parse_pieces<R: std::io::Read>(
    mut pieces: stream::Pieces<R>,
    file: Option<PathBuf>,
    opts: &ReadOptions,
) -> Result<(Parsed, InlineSites), Failed> {
    let mut st = State::new(opts.max_depth);
    st.max_nodes = opts.max_nodes;
    let mut warnings = Vec::new();
    let mut inline_sites = Vec::new();
    let mut first = true;
    while pieces.fill().map_err(Failed::Stopped)? {
        let (text, run, (_, line0)) = (pieces.text(), pieces.run(), pieces.origin());
        let place = |off: usize| {
            let (line, col, excerpt) = locate(text, off);
            (line + line0 - 1, col, excerpt)
        };
        let located = |e: PErr| {
            let (line, col, excerpt) = place(run.end - e.rest_len.min(run.end));
            Failed::Read(ReadError::Syntax(Box::new(SyntaxError {
                file: file.clone(),
                line,
                col,
                kind: e.kind,
                excerpt,
            })))
        };
        let mut body = &text[run.clone()];
        if std::mem::take(&mut first) {
            body = header(body).map_err(&located)?;
        }
        let mut r = Reader { src: &text[..run.end], line0, st: &mut st };
        match r.statements(body, None) {
            Ok((_, stmts)) => r.st.scene.statements.extend(stmts),
            Err(nom::Err::Error(e)) | Err(nom::Err::Failure(e)) => return Err(located(e)),
            Err(nom::Err::Incomplete(_)) => {
                return Err(located(PErr {
                    rest_len: 0,
                    kind: SyntaxErrorKind::UnexpectedEof { expected: "more input".into() },
                }));
            }
        }
        let offsets: Vec<usize> = st.warnings.iter().map(|(off, _)| *off).collect();
        let places = locate_all(text, &offsets);
        for ((line, col, excerpt), (_, message)) in places.into_iter().zip(std::mem::take(&mut st.warnings)) {
            warnings.push(Warning { file: file.clone(), line: line + line0 - 1, col, message, excerpt });
        }
        inline_sites.extend(std::mem::take(&mut st.inline_sites).into_iter().map(|(id, off)| (id, place(off))));
        pieces.advance();
    }
    if first {
        // Nothing at all: the header is missing.
        return Err(Failed::Read(ReadError::Syntax(Box::new(SyntaxError {
            file,
            line: 1,
            col: 1,
            kind: SyntaxErrorKind::BadHeader { found: String::new() },
            excerpt: Default::default(),
        }))));
    }
    Ok((Parsed { scene: st.scene, warnings }, inline_sites))
}

fn check_inlines(parsed: &mut Parsed, path: &Path, sites: InlineSites) {
    let dir = path.parent().unwrap_or(Path::new("."));
    for (id, (line, col, excerpt)) in sites {
        let urls: Vec<String> = parsed
            .scene
            .field_value(id, "url")
            .map(|v| v.as_strings().into_iter().map(str::to_string).collect())
            .unwrap_or_default();
        let local: Vec<&String> = urls.iter().filter(|u| !u.contains("://") || u.starts_with("file:")).collect();
        if local.is_empty() {
            continue;
        }
        if !local.iter().any(|u| dir.join(u.trim_start_matches("file://")).exists()) {
            parsed.warnings.push(Warning {
                file: Some(path.to_path_buf()),
                line,
                col,
                message: format!("Inline file {} not found; the Inline stays empty", local[0]),
                excerpt,
            });
        }
    }
}

fn header(src: &[u8]) -> Result<&[u8], PErr> {
    let src_nobom = src.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(src);
    if src_nobom.starts_with(b"#VRML V2.0 utf8") {
        let rest = &src_nobom[15..];
        // Anything after the header on its line is a comment (exporters put their name there).
        let end = rest.iter().position(|&b| b == b'\n' || b == b'\r').unwrap_or(rest.len());
        return Ok(&rest[end..]);
    }
    let first_line: String = String::from_utf8_lossy(&src_nobom[..src_nobom.len().min(40)])
        .lines()
        .next()
        .unwrap_or("")
        .chars()
        .filter(|c| !c.is_control())
        .collect();
    Err(PErr { rest_len: src.len(), kind: SyntaxErrorKind::BadHeader { found: first_line } })
}

#[derive(Default)]
struct Scope {
    defs: Defs,
    protos: HashMap<String, ProtoId>,
    /// The interface of the PROTO whose body this scope is, for checking `IS`.
    interface: Option<Vec<InterfaceDecl>>,
}

/// What reading the file has built so far, kept from one run of statements to the next.
struct State {
    scene: Scene,
    /// Warnings of the run being read, at offsets in its text.
    warnings: Vec<(usize, String)>,
    depth: usize,
    max_depth: usize,
    scopes: Vec<Scope>,
    inline_sites: Vec<(NodeId, usize)>,
    /// Unknown node types already warned about (once per type is enough).
    unknown_types: std::collections::HashSet<String>,
    /// By node: how many nodes it stands for once every USE below it is expanded (itself included),
    /// as drawing and evaluating the scene will place them.
    /// (Within the budget, a count fits in 32 bits.)
    instances: Vec<u32>,
    /// The same for the body of each PROTO.
    proto_instances: Vec<u64>,
    /// What the top-level statements read so far stand for together.
    top_total: u64,
    /// The fields of the nodes being read, innermost last.
    fields: Vec<Field>,
    max_nodes: usize,
}

impl State {
    fn new(max_depth: usize) -> Self {
        State {
            scene: Scene::default(),
            warnings: Vec::new(),
            depth: 0,
            max_depth,
            scopes: vec![Scope::default()],
            inline_sites: Vec::new(),
            unknown_types: Default::default(),
            instances: Vec::new(),
            proto_instances: Vec::new(),
            top_total: 0,
            fields: Vec::new(),
            max_nodes: ReadOptions::default().max_nodes,
        }
    }
}

/// Reads one run of statements: `src` ends where the run does (offsets are counted from its start).
struct Reader<'a> {
    src: &'a [u8],
    /// The line `src` starts on.
    line0: usize,
    st: &'a mut State,
}

/// How many instances a file may make through USE beyond its own nodes: `DEF L20 Transform {
/// children [ USE L19 USE L19 ] }` and so on down doubles at each level, and twenty levels of 1.5 KB
/// are two million; evaluating or drawing them would take the machine.
pub const MAX_EXTRA_INSTANCES: u64 = 1_000_000;

impl<'a> Reader<'a> {
    fn instances_of(&self, id: NodeId) -> u64 {
        self.st.instances.get(id.0 as usize).map_or(1, |&n| u64::from(n))
    }

    /// Past the budget of instances, an error at the node that went past it.
    fn within_budget<'i>(&self, at: &'i [u8], count: u64, together: bool) -> PResult<'i, ()> {
        let limit = self.st.scene.nodes.len() as u64 + MAX_EXTRA_INSTANCES;
        if count > limit {
            return hard(at, SyntaxErrorKind::TooManyInstances { count, limit: MAX_EXTRA_INSTANCES, together });
        }
        Ok((at, ()))
    }

    fn offset(&self, i: &[u8]) -> usize {
        self.src.len() - skip_ws(i).len()
    }

    fn warn(&mut self, i: &[u8], msg: String) {
        let off = self.offset(i);
        self.st.warnings.push((off, msg));
    }

    fn scope(&mut self) -> &mut Scope {
        self.st.scopes.last_mut().expect("there is always a scope")
    }

    fn lookup_proto(&self, name: &str) -> Option<ProtoId> {
        self.st.scopes.iter().rev().find_map(|s| s.protos.get(name).copied())
    }

    /// Statements up to the end of input, or up to (not including) the byte `until`.
    fn statements(&mut self, mut i: &'a [u8], until: Option<u8>) -> PResult<'a, Vec<Statement>> {
        let mut out = Vec::new();
        // What these statements' nodes stand for together: a file of many `USE` of one big node
        // (the top level's counted on from the runs read before).
        let mut total = if until.is_none() { self.st.top_total } else { 0 };
        loop {
            i = skip_ws(i);
            match (i.first(), until) {
                (None, None) => {
                    self.st.top_total = total;
                    return Ok((i, out));
                }
                (None, Some(c)) => return expected(i, &format!("`{}`", c as char)),
                (Some(&b), Some(c)) if b == c => return Ok((i, out)),
                _ => {}
            }
            let (rest, s) = self.statement(i)?;
            if let Statement::Node(n) = &s {
                total = total.saturating_add(self.instances_of(*n));
                self.within_budget(i, total, true)?;
            }
            out.push(s);
            i = rest;
        }
    }

    fn statement(&mut self, i: &'a [u8]) -> PResult<'a, Statement> {
        let (rest, word) = commit(ident(i), i, "a node, PROTO, EXTERNPROTO or ROUTE")?;
        match word {
            b"PROTO" => self.proto(rest).map(|(r, p)| (r, Statement::Proto(p))),
            b"EXTERNPROTO" => self.externproto(rest).map(|(r, p)| (r, Statement::Proto(p))),
            b"ROUTE" => self.route(rest).map(|(r, rt)| (r, Statement::Route(Box::new(rt)))),
            _ => self.node_statement(i).map(|(r, n)| (r, Statement::Node(n))),
        }
    }

    /// `DEF name Node { … }`, `USE name` or `Node { … }`.
    fn node_statement(&mut self, i: &'a [u8]) -> PResult<'a, NodeId> {
        let (rest, word) = commit(ident(i), i, "a node")?;
        match word {
            b"USE" => {
                let (rest2, name) = commit(ident(rest), rest, "the DEF name after USE")?;
                let name = String::from_utf8_lossy(name);
                let defs = &self.st.scopes.last().expect("there is always a scope").defs;
                match defs.get(&self.st.scene, &name) {
                    Some(id) => Ok((rest2, id)),
                    None => {
                        let suggestion = suggest(&name, defs.names(&self.st.scene));
                        hard(skip_ws(rest), SyntaxErrorKind::UnknownDef { name: name.into_owned(), suggestion })
                    }
                }
            }
            b"DEF" => {
                let (rest2, name) = commit(ident(rest), rest, "a name after DEF")?;
                let name = String::from_utf8_lossy(name);
                let (rest3, id) = self.node(rest2, Some(name.into_owned()))?;
                let st = &mut *self.st;
                st.scopes.last_mut().expect("there is always a scope").defs.insert(&st.scene, id);
                Ok((rest3, id))
            }
            _ => self.node(i, None),
        }
    }

    fn node(&mut self, i: &'a [u8], def: Option<String>) -> PResult<'a, NodeId> {
        // Nesting is bounded by `max_depth`, but a debug build's frames are large and callers' threads
        // may have small stacks: grow the stack on the heap rather than overflow it.
        stacker::maybe_grow(64 * 1024, 1024 * 1024, || self.node_inner(i, def))
    }

    fn node_inner(&mut self, i: &'a [u8], def: Option<String>) -> PResult<'a, NodeId> {
        let start = skip_ws(i);
        let (rest, tname) = commit(ident(i), i, "a node type")?;
        let tname = String::from_utf8_lossy(tname).into_owned();
        let kind = if let Some(p) = self.lookup_proto(&tname) {
            NodeKind::Proto(p)
        } else if let Some(b) = Builtin::from_name(&tname) {
            NodeKind::Builtin(b)
        } else {
            if matches!(tname.as_str(), "IS" | "TO" | "NULL" | "TRUE" | "FALSE") {
                return expected(start, "a node type");
            }
            if self.st.unknown_types.insert(tname.clone()) {
                let known = Builtin::ALL.iter().map(|b| b.name());
                let hint = suggest(&tname, known).map(|s| format!(" (did you mean {s}?)")).unwrap_or_default();
                self.warn(
                    start,
                    format!("unknown node type {tname}{hint}: not VRML97 and not declared by a PROTO; kept as written"),
                );
            }
            NodeKind::Unknown
        };
        let open = skip_ws(rest);
        let Ok((mut i, ())) = sym(b'{')(open) else {
            return expected(open, &format!("`{{` after the node type {tname}"));
        };
        self.st.depth += 1;
        if self.st.depth > self.st.max_depth {
            return hard(start, SyntaxErrorKind::TooDeep { limit: self.st.max_depth });
        }
        if self.st.scene.nodes.len() >= self.st.max_nodes {
            return hard(start, SyntaxErrorKind::TooManyNodes { limit: self.st.max_nodes });
        }
        let mut node = Node::new(&tname, kind);
        // The fields go on a stack shared by the nodes being read, and into a list of their exact
        // number once the node ends: a list grown field by field and then shrunk left a hole in the
        // heap for every node, 25% more memory for a file of small nodes.
        let first_field = self.st.fields.len();
        node.def = def.map(Into::into);
        // The node takes its id before its children do, so ids follow the order of the file.
        let id = self.st.scene.add_node(Node::new("Group", NodeKind::Builtin(Builtin::Group)));
        let (mut inner, mut decls) = (Vec::new(), Vec::new());
        if kind == NodeKind::Builtin(Builtin::Inline) {
            self.st.inline_sites.push((id, self.offset(start)));
        }
        loop {
            i = skip_ws(i);
            if i.first() == Some(&b'}') {
                i = &i[1..];
                break;
            }
            if i.is_empty() {
                let (line, _, _) = locate(self.src, self.offset(start));
                let line = line + self.line0 - 1;
                return expected(i, &format!("`}}` closing the {tname} opened on line {line}"));
            }
            let (rest, fname) = commit(ident(i), i, &format!("a field of {tname} or `}}`"))?;
            match fname {
                b"ROUTE" => {
                    let (r, rt) = self.route(rest)?;
                    inner.push(Statement::Route(Box::new(rt)));
                    i = r;
                    continue;
                }
                b"PROTO" => {
                    let (r, p) = self.proto(rest)?;
                    inner.push(Statement::Proto(p));
                    i = r;
                    continue;
                }
                b"EXTERNPROTO" => {
                    let (r, p) = self.externproto(rest)?;
                    inner.push(Statement::Proto(p));
                    i = r;
                    continue;
                }
                _ => {}
            }
            if kind == NodeKind::Builtin(Builtin::Script)
                && let Some(access) = Access::from_keyword(fname)
            {
                let (r, d) = self.decl(rest, access, true, true)?;
                decls.push(d);
                i = r;
                continue;
            }
            // Open Inventor lists a node's children bare, without a field name (`Separator { Cube { } }`).
            if node.kind == NodeKind::Unknown && (peek(rest, b'{') || fname == b"DEF" || fname == b"USE") {
                let (r, child) = self.node_statement(i)?;
                self.st.fields.push(Field::new("", FieldValue::Node(Some(child))));
                i = r;
                continue;
            }
            let fname_s = String::from_utf8_lossy(fname);
            let (r, mut value) = self.field_value(rest, i, &node, &decls, &fname_s)?;
            value.shrink_to_fit();
            self.st.fields.push(Field::new(&fname_s, value));
            i = r;
        }
        self.st.depth -= 1;
        node.fields = self.st.fields.split_off(first_field).into_boxed_slice();
        node.set_body(decls, inner);
        let mut count = 1u64;
        for f in &node.fields {
            f.value.for_each_node(|c| count = count.saturating_add(self.instances_of(c)));
        }
        if let NodeKind::Proto(p) = kind {
            count = count.saturating_add(self.st.proto_instances.get(p.0 as usize).copied().unwrap_or(0));
        }
        self.within_budget(start, count, false)?;
        let at = id.0 as usize;
        if self.st.instances.len() <= at {
            self.st.instances.resize(at + 1, 1);
        }
        self.st.instances[at] = u32::try_from(count).unwrap_or(u32::MAX);
        self.st.scene.set_node(id, node);
        if matches!(kind, NodeKind::Builtin(b) if b.is_interpolator()) {
            self.check_interpolator(id, start);
        }
        Ok((i, id))
    }

    /// The value of field `fname` of `node`, typed by the node type's interface.
    /// `decls` is the interface a Script has declared so far.
    fn field_value(
        &mut self,
        i: &'a [u8],
        at: &'a [u8],
        node: &Node,
        decls: &[InterfaceDecl],
        fname: &str,
    ) -> PResult<'a, FieldValue> {
        if peek_word(i, b"IS") {
            let (r, _) = ident(i)?;
            let (r, target) = commit(ident(r), r, "an interface field name after IS")?;
            let target = String::from_utf8_lossy(target).into_owned();
            match self.st.scopes.last().and_then(|s| s.interface.as_ref()) {
                None => self.warn(at, format!("`{fname} IS {target}` outside a PROTO body")),
                Some(iface) if !iface.iter().any(|d| d.name == target) => {
                    let names: Vec<String> = iface.iter().map(|d| d.name.clone()).collect();
                    let hint = suggest(&target, names.iter().map(String::as_str))
                        .map(|s| format!(" (did you mean {s}?)"))
                        .unwrap_or_default();
                    self.warn(at, format!("`IS {target}`: the PROTO declares no such field{hint}"))
                }
                _ => {}
            }
            return Ok((r, FieldValue::Is(target)));
        }
        let decl = match node.kind {
            NodeKind::Builtin(b) => schema::decl(b, fname).map(|d| (d.access, d.field_type)),
            NodeKind::Proto(p) => self.st.scene.proto(p).decl(fname).map(|d| (d.access, d.field_type)),
            NodeKind::Unknown => None,
        }
        .or_else(|| decls.iter().find(|d| d.name == fname).map(|d| (d.access, d.field_type)));
        // `set_x` and `x_changed` are the events of an exposedField x: they take no value either.
        let implied = || {
            let base = crate::scene::eval::event_base(fname);
            let exposed = match node.kind {
                NodeKind::Builtin(b) => schema::decl(b, base).map(|d| d.access),
                NodeKind::Proto(p) => self.st.scene.proto(p).decl(base).map(|d| d.access),
                NodeKind::Unknown => None,
            };
            (base != fname && exposed == Some(Access::ExposedField)).then(|| {
                (if fname.starts_with("set_") { Access::EventIn } else { Access::EventOut }, FieldType::SFBool)
            })
        };
        match decl.or_else(implied) {
            Some((access @ (Access::EventIn | Access::EventOut), _)) => hard(
                skip_ws(at),
                SyntaxErrorKind::EventGivenValue {
                    node: node.type_name().to_string(),
                    field: fname.into(),
                    access: access.keyword(),
                },
            ),
            Some((_, ft)) => self.value(i, ft, node.type_name(), fname),
            None => {
                if node.kind != NodeKind::Unknown {
                    let names: Vec<String> = match node.kind {
                        NodeKind::Builtin(b) => schema::interface(b).iter().map(|d| d.name.clone()).collect(),
                        NodeKind::Proto(p) => self.st.scene.proto(p).interface.iter().map(|d| d.name.clone()).collect(),
                        NodeKind::Unknown => Vec::new(),
                    };
                    let hint = suggest(fname, names.iter().map(String::as_str))
                        .map(|s| format!(" (did you mean {s}?)"))
                        .unwrap_or_default();
                    self.warn(at, format!("{} has no field {fname}{hint}; kept as written", node.type_name()));
                }
                self.generic(i)
            }
        }
    }

    /// A value of a declared type.
    fn value(&mut self, i: &'a [u8], ft: FieldType, node: &str, field: &str) -> PResult<'a, FieldValue> {
        let wrong = |i: &'a [u8]| -> PResult<'a, FieldValue> {
            if skip_ws(i).is_empty() {
                return hard(
                    i,
                    SyntaxErrorKind::UnexpectedEof { expected: format!("a value for {field}: {}", ft.describe()) },
                );
            }
            hard(
                skip_ws(i),
                SyntaxErrorKind::WrongFieldType {
                    node: node.into(),
                    field: field.into(),
                    field_type: ft,
                    found: describe(i),
                },
            )
        };
        macro_rules! sf {
            ($p:expr) => {
                match $p(i) {
                    Ok(ok) => Ok(ok),
                    Err(nom::Err::Error(_)) => return wrong(i),
                    Err(e) => Err(e),
                }
            };
        }
        macro_rules! mf {
            ($elem:expr, $ctor:path) => {{
                let mut out = Vec::new();
                if let Ok((mut r, ())) = sym(b'[')(i) {
                    loop {
                        r = skip_ws(r);
                        if r.first() == Some(&b']') {
                            break Ok((&r[1..], $ctor(out)));
                        }
                        match $elem(r) {
                            Ok((r2, v)) => {
                                out.push(v);
                                r = r2;
                            }
                            Err(nom::Err::Error(_)) if out.is_empty() => return wrong(r),
                            Err(nom::Err::Error(_)) => {
                                return commit(soft_err(r), r, &format!("another value of {field} or `]`"));
                            }
                            Err(e) => return Err(e),
                        }
                    }
                } else {
                    match $elem(i) {
                        Ok((r, v)) => Ok((r, $ctor(vec![v]))),
                        Err(nom::Err::Error(_)) => wrong(i),
                        Err(e) => Err(e),
                    }
                }
            }};
        }
        match ft {
            FieldType::SFBool => sf!(boolean).map(|(r, v)| (r, FieldValue::Bool(v))),
            FieldType::SFFloat => sf!(float32).map(|(r, v)| (r, FieldValue::Float(v))),
            FieldType::SFTime => sf!(float64).map(|(r, v)| (r, FieldValue::Time(v))),
            FieldType::SFInt32 => sf!(int32).map(|(r, v)| (r, FieldValue::Int32(v))),
            FieldType::SFString => sf!(string).map(|(r, v)| (r, FieldValue::String(v))),
            FieldType::SFVec2f => sf!(vec2).map(|(r, v)| (r, FieldValue::Vec2f(v))),
            FieldType::SFVec3f => sf!(vec3).map(|(r, v)| (r, FieldValue::Vec3f(v))),
            FieldType::SFColor => sf!(vec3).map(|(r, v)| (r, FieldValue::Color(v))),
            FieldType::SFRotation => {
                let (r, v) = sf!(rotation)?;
                self.check_axis(i, &[v]);
                Ok((r, FieldValue::Rotation(v)))
            }
            FieldType::SFImage => self.image(i).or_else(|e| match e {
                nom::Err::Error(_) => wrong(i),
                e => Err(e),
            }),
            FieldType::SFNode => {
                if peek_word(i, b"NULL") {
                    let (r, _) = ident(i)?;
                    return Ok((r, FieldValue::Node(None)));
                }
                match ident(i) {
                    Ok(_) => self.node_statement(i).map(|(r, id)| (r, FieldValue::Node(Some(id)))),
                    Err(_) => wrong(i),
                }
            }
            FieldType::MFNode => {
                if let Ok((mut r, ())) = sym(b'[')(i) {
                    let mut out = Vec::new();
                    loop {
                        r = skip_ws(r);
                        if r.first() == Some(&b']') {
                            return Ok((&r[1..], FieldValue::MNode(out.into())));
                        }
                        if ident(r).is_err() {
                            return expected(r, &format!("a node or `]` in {field}"));
                        }
                        let (r2, id) = self.node_statement(r)?;
                        out.push(id);
                        r = r2;
                    }
                }
                if peek_word(i, b"NULL") {
                    let (r, _) = ident(i)?;
                    return Ok((r, FieldValue::MNode(Default::default())));
                }
                match ident(i) {
                    Ok(_) => {
                        self.node_statement(i).map(|(r, id)| (r, FieldValue::MNode(crate::scene::NodeList::One(id))))
                    }
                    Err(_) => wrong(i),
                }
            }
            FieldType::MFFloat => mf!(float32, FieldValue::MFloat),
            FieldType::MFInt32 => mf!(int32, FieldValue::MInt32),
            FieldType::MFTime => mf!(float64, FieldValue::MTime),
            FieldType::MFString => mf!(string, FieldValue::MString),
            FieldType::MFVec2f => mf!(vec2, FieldValue::MVec2f),
            FieldType::MFVec3f => mf!(vec3, FieldValue::MVec3f),
            FieldType::MFColor => mf!(vec3, FieldValue::MColor),
            FieldType::MFRotation => {
                let (r, v) = mf!(rotation, FieldValue::MRotation)?;
                if let FieldValue::MRotation(rs) = &v {
                    self.check_axis(i, rs);
                }
                Ok((r, v))
            }
        }
    }

    fn check_axis(&mut self, at: &[u8], rs: &[[f32; 4]]) {
        if let Some(r) = rs.iter().find(|r| r[0] == 0.0 && r[1] == 0.0 && r[2] == 0.0) {
            self.warn(at, format!("rotation axis {} {} {} has zero length; read as no rotation", r[0], r[1], r[2]));
        }
    }

    fn image(&mut self, i: &'a [u8]) -> PResult<'a, FieldValue> {
        let (r, w) = int32(i)?;
        let (r, h) = commit(int32(r), r, "the image height")?;
        let (mut r, c) = commit(int32(r), r, "the number of components")?;
        if w < 0 || h < 0 || !(0..=4).contains(&c) {
            return expected(i, "an image size `width height components` (components 0 to 4)");
        }
        let n = (w as u64) * (h as u64);
        let mut pixels = Vec::new();
        for _ in 0..n {
            let (r2, p) = commit(int32(r), r, &format!("{n} pixel values"))?;
            pixels.push(p as u32);
            r = r2;
        }
        Ok((r, FieldValue::Image(Box::new(Image { width: w as u32, height: h as u32, components: c as u32, pixels }))))
    }

    /// A value nobody declared a type for, read by its shape.
    fn generic(&mut self, i: &'a [u8]) -> PResult<'a, FieldValue> {
        if let Ok((mut r, ())) = sym(b'[')(i) {
            let mut items = Vec::new();
            loop {
                r = skip_ws(r);
                if r.first() == Some(&b']') {
                    return Ok((&r[1..], FieldValue::Generic { items, bracketed: true }));
                }
                let (r2, item) = self.generic_item(r)?;
                items.push(item);
                r = r2;
            }
        }
        let (mut r, first) = self.generic_item(i)?;
        let mut items = vec![first];
        if matches!(items[0], GenericItem::Number(_)) {
            while peek_number(r) {
                let (r2, v) = float64(r)?;
                items.push(GenericItem::Number(v));
                r = r2;
            }
        }
        Ok((r, FieldValue::Generic { items, bracketed: false }))
    }

    fn generic_item(&mut self, i: &'a [u8]) -> PResult<'a, GenericItem> {
        if peek(i, b'"') {
            return string(i).map(|(r, s)| (r, GenericItem::String(s)));
        }
        if peek_number(i) {
            return float64(i).map(|(r, v)| (r, GenericItem::Number(v)));
        }
        let Ok((r, w)) = ident(i) else {
            return expected(i, "a value");
        };
        match w {
            b"TRUE" => Ok((r, GenericItem::Bool(true))),
            b"FALSE" => Ok((r, GenericItem::Bool(false))),
            b"NULL" => Ok((r, GenericItem::Null)),
            b"USE" | b"DEF" => self.node_statement(i).map(|(r, id)| (r, GenericItem::Node(id))),
            _ if peek(r, b'{') => self.node_statement(i).map(|(r, id)| (r, GenericItem::Node(id))),
            _ => Ok((r, GenericItem::Word(String::from_utf8_lossy(w).into_owned()))),
        }
    }

    /// One interface declaration: `access type name [value]`.
    fn decl(&mut self, i: &'a [u8], access: Access, with_values: bool, allow_is: bool) -> PResult<'a, InterfaceDecl> {
        let (r, tname) = commit(ident(i), i, "a field type such as SFVec3f")?;
        let tname_s = String::from_utf8_lossy(tname).into_owned();
        let Some(ft) = FieldType::from_name(&tname_s) else {
            let suggestion = suggest(&tname_s, FieldType::ALL.iter().map(|t| t.name()));
            return hard(skip_ws(i), SyntaxErrorKind::UnknownFieldType { found: tname_s, suggestion });
        };
        let (r, name) = commit(ident(r), r, "the name of the field")?;
        let name = String::from_utf8_lossy(name).into_owned();
        if allow_is && peek_word(r, b"IS") {
            let (r, _) = ident(r)?;
            let (r, target) = commit(ident(r), r, "an interface field name after IS")?;
            let target = String::from_utf8_lossy(target).into_owned();
            return Ok((r, InterfaceDecl { access, field_type: ft, name, value: Some(FieldValue::Is(target)) }));
        }
        let has_value = with_values && matches!(access, Access::Field | Access::ExposedField);
        let (r, value) = if has_value {
            let (r, v) = self.value(r, ft, "the interface", &name)?;
            (r, Some(v))
        } else {
            (r, None)
        };
        Ok((r, InterfaceDecl { access, field_type: ft, name, value }))
    }

    fn interface(&mut self, i: &'a [u8], with_values: bool) -> PResult<'a, Vec<InterfaceDecl>> {
        let Ok((mut r, ())) = sym(b'[')(i) else {
            return expected(i, "`[` opening the interface declarations");
        };
        let mut out = Vec::new();
        loop {
            r = skip_ws(r);
            if r.first() == Some(&b']') {
                return Ok((&r[1..], out));
            }
            let (r2, kw) = commit(ident(r), r, "field, exposedField, eventIn, eventOut or `]`")?;
            let Some(access) = Access::from_keyword(kw) else {
                return expected(r, "field, exposedField, eventIn, eventOut or `]`");
            };
            let (r3, d) = self.decl(r2, access, with_values, false)?;
            out.push(d);
            r = r3;
        }
    }

    fn proto_name(&mut self, i: &'a [u8]) -> PResult<'a, String> {
        let (r, name) = commit(ident(i), i, "the PROTO's name")?;
        Ok((r, String::from_utf8_lossy(name).into_owned()))
    }

    fn proto(&mut self, i: &'a [u8]) -> PResult<'a, ProtoId> {
        let start = skip_ws(i);
        let (r, name) = self.proto_name(i)?;
        let (r, iface) = self.interface(r, true)?;
        let Ok((r, ())) = sym(b'{')(r) else {
            return expected(r, &format!("`{{` opening the body of PROTO {name}"));
        };
        // A PROTO's body nests as a node does, and counts against the same limit: PROTOs declared
        // inside PROTOs ten thousand deep are as much a danger to the stack as nodes are.
        self.st.depth += 1;
        if self.st.depth > self.st.max_depth {
            return hard(start, SyntaxErrorKind::TooDeep { limit: self.st.max_depth });
        }
        self.st.scopes.push(Scope { interface: Some(iface.clone()), ..Scope::default() });
        let body = stacker::maybe_grow(64 * 1024, 1024 * 1024, || self.statements(r, Some(b'}')));
        self.st.scopes.pop();
        self.st.depth -= 1;
        let (r, stmts) = body?;
        let r = &skip_ws(r)[1..];
        // An instance is drawn as its body's first node.
        let body_count = stmts
            .iter()
            .find_map(|s| match s {
                Statement::Node(n) => Some(self.instances_of(*n)),
                _ => None,
            })
            .unwrap_or(0);
        let id = self.register_proto(Proto { name, interface: iface, body: ProtoBody::Inline(stmts) });
        if self.st.proto_instances.len() <= id.0 as usize {
            self.st.proto_instances.resize(id.0 as usize + 1, 0);
        }
        self.st.proto_instances[id.0 as usize] = body_count;
        Ok((r, id))
    }

    fn externproto(&mut self, i: &'a [u8]) -> PResult<'a, ProtoId> {
        let (r, name) = self.proto_name(i)?;
        let (r, iface) = self.interface(r, false)?;
        let (r, urls) = self.value(r, FieldType::MFString, &format!("EXTERNPROTO {name}"), "url")?;
        let urls = match urls {
            FieldValue::MString(v) => v,
            _ => Vec::new(),
        };
        Ok((r, self.register_proto(Proto { name, interface: iface, body: ProtoBody::Extern(urls) })))
    }

    fn register_proto(&mut self, p: Proto) -> ProtoId {
        let name = p.name.clone();
        self.st.scene.protos.push(p);
        let id = ProtoId((self.st.scene.protos.len() - 1) as u32);
        self.scope().protos.insert(name, id);
        id
    }

    /// `ROUTE node.eventOut TO node.eventIn` (after the keyword).
    fn route(&mut self, i: &'a [u8]) -> PResult<'a, Route> {
        let (r, (from, from_field)) = self.route_end(i, "the source node of the ROUTE")?;
        let Ok((r, kw)) = ident(r) else { return expected(r, "TO") };
        if kw != b"TO" {
            return expected(r, "TO");
        }
        let (r, (to, to_field)) = self.route_end(r, "the destination node of the ROUTE")?;
        for (id, field, at) in [(from, &from_field, i), (to, &to_field, r)] {
            let node = self.st.scene.node(id);
            if node.kind == NodeKind::Unknown {
                continue;
            }
            let base = crate::scene::eval::event_base(field);
            if self.st.scene.decl_of(id, field).is_none() && self.st.scene.decl_of(id, base).is_none() {
                let msg = format!("ROUTE: {} has no field or event {field}", node.type_name());
                self.warn(at, msg);
            }
        }
        Ok((r, Route { from, from_field, to, to_field }))
    }

    fn route_end(&mut self, i: &'a [u8], what: &str) -> PResult<'a, (NodeId, String)> {
        let (r, name) = commit(ident(i), i, what)?;
        let name_s = String::from_utf8_lossy(name).into_owned();
        let Ok((r, ())) = sym(b'.')(r) else {
            return expected(r, &format!("`.` and an event name after {name_s}"));
        };
        let (r, field) = commit(ident(r), r, "an event name")?;
        let defs = &self.st.scopes.last().expect("there is always a scope").defs;
        let Some(id) = defs.get(&self.st.scene, &name_s) else {
            let suggestion = suggest(&name_s, defs.names(&self.st.scene));
            return hard(skip_ws(i), SyntaxErrorKind::UnknownRouteNode { name: name_s, suggestion });
        };
        Ok((r, (id, String::from_utf8_lossy(field).into_owned())))
    }

    /// An interpolator whose key and keyValue counts differ is played on the shorter of the two, as
    /// browsers do; say so.
    fn check_interpolator(&mut self, id: NodeId, at: &[u8]) {
        let scene = &self.st.scene;
        let keys = scene.field_value(id, "key").map(|v| v.len()).unwrap_or(0);
        let values = scene.field_value(id, "keyValue").map(|v| v.len()).unwrap_or(0);
        let coordinates =
            matches!(scene.node(id).builtin(), Some(Builtin::CoordinateInterpolator | Builtin::NormalInterpolator));
        let per_key = if coordinates && keys > 0 { values / keys } else { 1 };
        let mismatch = if coordinates { keys > 0 && !values.is_multiple_of(keys) } else { keys != values };
        if mismatch {
            let name = scene.node(id).def.map(str::to_string).unwrap_or_else(|| scene.node(id).type_name().to_string());
            let used = keys.min(values / per_key.max(1));
            self.warn(at, format!("{name} has {keys} keys but {values} keyValues; the first {used} of each are used"));
        }
    }
}

fn soft_err<'a>(i: &'a [u8]) -> PResult<'a, FieldValue> {
    super::lex::soft(i, "a value")
}

fn boolean(i: &[u8]) -> PResult<'_, bool> {
    match ident(i) {
        Ok((r, b"TRUE")) => Ok((r, true)),
        Ok((r, b"FALSE")) => Ok((r, false)),
        _ => super::lex::soft(i, "TRUE or FALSE"),
    }
}

fn vec2(i: &[u8]) -> PResult<'_, [f32; 2]> {
    let (r, x) = float32(i)?;
    let (r, y) = commit(float32(r), r, "the second number of a 2D vector")?;
    Ok((r, [x, y]))
}

fn vec3(i: &[u8]) -> PResult<'_, [f32; 3]> {
    let (r, x) = float32(i)?;
    let (r, y) = commit(float32(r), r, "the second of 3 numbers")?;
    let (r, z) = commit(float32(r), r, "the third of 3 numbers")?;
    Ok((r, [x, y, z]))
}

fn rotation(i: &[u8]) -> PResult<'_, [f32; 4]> {
    let (r, x) = float32(i)?;
    let (r, y) = commit(float32(r), r, "the axis y of a rotation (x y z angle)")?;
    let (r, z) = commit(float32(r), r, "the axis z of a rotation (x y z angle)")?;
    let (r, a) = commit(float32(r), r, "the angle of a rotation (x y z angle)")?;
    Ok((r, [x, y, z, a]))
}

/// Reads the built-in node table (`scene/schema.txt`): `Name [ interface ]` entries.
pub fn parse_schema(text: &str) -> Result<Vec<(String, Vec<InterfaceDecl>)>, String> {
    let src = text.as_bytes();
    let mut st = State::new(8);
    let mut r = Reader { src, line0: 1, st: &mut st };
    let mut i = src;
    let mut out = Vec::new();
    loop {
        i = skip_ws(i);
        if i.is_empty() {
            return Ok(out);
        }
        let step = (|| {
            let (rest, name) = ident(i)?;
            let (rest, iface) = r.interface(rest, true)?;
            Ok::<_, nom::Err<PErr>>((rest, (String::from_utf8_lossy(name).into_owned(), iface)))
        })();
        match step {
            Ok((rest, entry)) => {
                out.push(entry);
                i = rest;
            }
            Err(_) => return Err(format!("schema.txt: bad entry near {:?}", describe(i))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_of_more_nodes_than_the_limit_is_refused_at_the_first_too_many() {
        let text = format!("#VRML V2.0 utf8\n{}", "Group {}\n".repeat(50));
        let opts = ReadOptions { max_nodes: 40, ..ReadOptions::default() };
        let Err(ReadError::Syntax(e)) = read_bytes(text.as_bytes(), None, &opts) else { panic!("read") };
        assert_eq!((e.line, e.col), (42, 1), "{e}");
        assert!(matches!(e.kind, SyntaxErrorKind::TooManyNodes { limit: 40 }));
        assert!(read_bytes(text.as_bytes(), None, &ReadOptions { max_nodes: 50, ..opts }).is_ok());
    }
}
