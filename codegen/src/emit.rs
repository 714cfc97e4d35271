//! Emission of straight-line Rust in SSA form, through tera templates.
//!
//! For each [`Function`]:
//! 1. the nodes reachable from its outputs are collected (everything else is dead and never
//!    emitted);
//! 2. if the function takes a parameter vector, every reachable node that depends on parameters
//!    only is moved into a separate `<name>_precompute(params) -> [f64; K]` function, and the
//!    `K` values the run-time part needs are read back from that array (`pc`);
//! 3. the remaining nodes are emitted in arena (topological) order, one `let` per node, with
//!    `sin`/`cos` of the same argument fused into one `sin_cos()` call (the `f64` methods, or
//!    the free functions of [`Module::elementary`]).

use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;

use serde::Serialize;
use tera::{Context, Tera};

use crate::graph::{Graph, Node, NodeId, Sym, VarKind};

const MODULE_TEMPLATE: &str = include_str!("../templates/module.rs.tera");
const FUNCTION_TEMPLATE: &str = include_str!("../templates/function.rs.tera");

/// A run-time argument: a fixed-size `f64` array whose slots are the given variables.
#[derive(Clone)]
pub struct Argument {
    pub name: String,
    pub doc: String,
    pub vars: Vec<Sym>,
}

/// An output: a fixed-size `&mut [f64; N]` filled with the entries (row-major when a matrix).
///
/// Each emitted assignment is commented with the entry's position, what it is and the file and
/// line of the equation it comes from (the place where its source expression was
/// [`named`](Sym::named)).
#[derive(Clone)]
pub struct Output {
    pub name: String,
    pub doc: String,
    pub rows: usize,
    pub cols: usize,
    pub entries: Vec<Sym>,
    /// What each entry is, for its comment (`∂u_dot/∂v`); empty: the entry's own name.
    pub labels: Vec<String>,
    /// For each entry, the expression whose equation it comes from (a Jacobian entry cites the
    /// function it differentiates); empty: the entry itself.
    pub sources: Vec<Sym>,
}

impl Output {
    /// A column vector output.
    pub fn vector(name: &str, doc: &str, entries: Vec<Sym>) -> Self {
        let rows = entries.len();
        Self {
            name: name.into(),
            doc: doc.into(),
            rows,
            cols: 1,
            entries,
            labels: Vec::new(),
            sources: Vec::new(),
        }
    }

    /// A matrix output, stored row-major.
    pub fn matrix(name: &str, doc: &str, m: &crate::SymMatrix) -> Self {
        Self {
            name: name.into(),
            doc: doc.into(),
            rows: m.rows(),
            cols: m.cols(),
            entries: m.entries().to_vec(),
            labels: Vec::new(),
            sources: Vec::new(),
        }
    }

    /// The Jacobian `∂of/∂wrt` (row-major), each entry labelled `∂f_i/∂x_j` and citing the
    /// equation of `f_i`.
    pub fn jacobian(name: &str, doc: &str, of: &[Sym], wrt: &[Sym]) -> Self {
        Self::jacobian_matrix(name, doc, of, wrt, &crate::SymMatrix::jacobian(of, wrt))
    }

    /// [`Output::jacobian`] with the matrix computed by the caller (for example by
    /// [`SymMatrix::jacobian_through`](crate::SymMatrix::jacobian_through)): `m` is
    /// `∂of/∂wrt`, `of.len() × wrt.len()`.
    ///
    /// # Panics
    /// If `m` does not have that shape (a generator bug).
    pub fn jacobian_matrix(
        name: &str,
        doc: &str,
        of: &[Sym],
        wrt: &[Sym],
        m: &crate::SymMatrix,
    ) -> Self {
        assert_eq!(
            (m.rows(), m.cols()),
            (of.len(), wrt.len()),
            "Output::jacobian_matrix: shape"
        );
        let mut labels = Vec::with_capacity(of.len() * wrt.len());
        let mut sources = Vec::with_capacity(of.len() * wrt.len());
        for (i, f) in of.iter().enumerate() {
            let f_name = f.name().unwrap_or_else(|| {
                let text = f.to_text();
                if text.len() <= 20 {
                    text
                } else {
                    format!("f{i}")
                }
            });
            for x in wrt {
                labels.push(format!("∂{f_name}/∂{}", x.to_text()));
                sources.push(f.clone());
            }
        }
        Self {
            labels,
            sources,
            ..Self::matrix(name, doc, m)
        }
    }
}

/// A constant emitted beside the functions (tables the build computes from data files).
#[derive(Clone)]
pub struct Constant {
    pub name: String,
    pub doc: String,
    pub value: ConstValue,
}

/// The value of a [`Constant`], laid out by the module template.
#[derive(Clone)]
pub enum ConstValue {
    /// `[f64; N]`, one value a line with a comment (for example the parameter's name).
    F64Array(Vec<(f64, String)>),
    /// `&str`; text longer than a line continues on the next after a `break_after` character.
    Str { text: String, break_after: char },
    /// `&[&str]`.
    StrList(Vec<String>),
    /// `&[&str]`, one value a line with a comment (for example what the name means).
    CommentedStrList(Vec<(String, String)>),
    /// `&[item_type]` of tuples, each field given as Rust source (`"\"name\""`, `12`); a tuple
    /// that does not fit on one line gets a line per field, as rustfmt lays it out.
    TupleList {
        item_type: String,
        items: Vec<Vec<String>>,
    },
}

/// A whole generated module: header comment, functions, constants and, if `stats_name` is
/// set, a table of each function's [`Stats`] under that name.
#[derive(Clone, Default)]
pub struct Module {
    pub header: String,
    pub functions: Vec<Function>,
    pub constants: Vec<Constant>,
    pub stats_name: Option<String>,
    /// The path of a module whose free functions `sin_cos`, `sin`, `cos` and `tan` (of one
    /// `f64`) the emitted code calls (`crate::trig::sin_cos(x)`), so that its user chooses the
    /// implementation in one place; `None`: the methods of `f64` (`x.sin_cos()`).
    pub elementary: Option<String>,
}

/// One generated function.
#[derive(Clone)]
pub struct Function {
    pub name: String,
    pub doc: String,
    /// The parameter vector, if the function has a precompute step. Its variables must be of
    /// kind [`VarKind::Parameter`].
    pub params: Option<Argument>,
    pub inputs: Vec<Argument>,
    pub outputs: Vec<Output>,
}

/// Operation counts of an emitted function (the cost model the docs and benchmarks quote).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Stats {
    /// `let` statements in the precompute function.
    pub precompute_ops: usize,
    /// Values handed from precompute to the run-time function.
    pub precomputed_values: usize,
    /// `let` statements in the run-time function (fused `sin_cos` counts once).
    pub runtime_ops: usize,
}

/// Emitted lines are kept within this many columns (rustfmt's default).
const WIDTH: usize = 100;
/// rustfmt lays an array out on one line only up to this width (its `array_width`, 60 % of
/// the line width).
const ARRAY_WIDTH: usize = 60;
const INDENT: &str = "    ";

#[derive(Serialize)]
struct FnView {
    name: String,
    doc: Vec<String>,
    args: Vec<String>,
    /// Arguments one per line (the signature does not fit on one line).
    wrap_args: bool,
    lines: Vec<String>,
}

#[derive(Serialize)]
struct PrecomputeView {
    name: String,
    len: usize,
    const_name: String,
    params_len: usize,
    /// `params` on a line of its own (the signature does not fit on one line).
    wrap_signature: bool,
    lines: Vec<String>,
    /// The returned values on one line, when they fit.
    values_inline: Option<String>,
    values: Vec<Item>,
}

#[derive(Serialize)]
struct Item {
    text: String,
    comment: String,
}

#[derive(Serialize)]
struct ConstView {
    doc: Vec<String>,
    name: String,
    ty: String,
    /// The whole value, when it is laid out on the declaration's line.
    inline: Option<String>,
    open: String,
    items: Vec<Item>,
    close: String,
}

/// Errors are generator bugs or template errors; build scripts report them and stop.
#[derive(Debug)]
pub struct EmitError(pub String);

impl std::fmt::Display for EmitError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for EmitError {}

fn tera_error(e: tera::Error) -> EmitError {
    let mut msg = e.to_string();
    let mut source = std::error::Error::source(&e);
    while let Some(s) = source {
        let _ = write!(msg, ": {s}");
        source = s.source();
    }
    EmitError(msg)
}

/// Renders a module of functions only (see [`emit`]).
pub fn emit_module(
    header: &str,
    functions: &[Function],
) -> Result<(String, Vec<(String, Stats)>), EmitError> {
    emit(&Module {
        header: header.into(),
        functions: functions.to_vec(),
        ..Module::default()
    })
}

/// Renders a whole module through the templates: the header, the `sign` helper, every function
/// (with its precompute step), the constants and the statistics table. Returns the source text
/// and the statistics of each function.
pub fn emit(module: &Module) -> Result<(String, Vec<(String, Stats)>), EmitError> {
    let mut tera = Tera::default();
    tera.add_raw_template("module.rs", MODULE_TEMPLATE)
        .map_err(tera_error)?;
    tera.add_raw_template("function.rs", FUNCTION_TEMPLATE)
        .map_err(tera_error)?;

    let mut rendered = Vec::new();
    let mut stats = Vec::new();
    for f in &module.functions {
        let (pre, main, st) = lower(f, module.elementary.as_deref())?;
        let mut ctx = Context::new();
        ctx.insert("precompute", &pre);
        ctx.insert("function", &main);
        rendered.push(tera.render("function.rs", &ctx).map_err(tera_error)?);
        stats.push((f.name.clone(), st));
    }
    let mut constants: Vec<ConstView> = Vec::new();
    if let Some(name) = &module.stats_name {
        let rows = stats
            .iter()
            .map(|(f, s)| Item {
                text: format!(
                    "({f:?}, {}, {}, {})",
                    s.precompute_ops, s.precomputed_values, s.runtime_ops
                ),
                comment: String::new(),
            })
            .collect();
        constants.push(list_view(
            wrap_words(
                "Operation counts of the generated functions: (name, precompute lets, \
                 precomputed values, run-time lets).",
                WIDTH - 4,
            ),
            name,
            "&[(&str, usize, usize, usize)]",
            ("&[", "]"),
            rows,
        ));
    }
    constants.extend(module.constants.iter().map(const_view));
    let mut ctx = Context::new();
    ctx.insert("header", &wrap_words(&module.header, WIDTH - 3));
    ctx.insert("functions", &rendered);
    ctx.insert("constants", &constants);
    let mut text = tera.render("module.rs", &ctx).map_err(tera_error)?;
    // One newline at the end, as rustfmt writes it, whatever the template's last block was.
    text.truncate(text.trim_end().len());
    text.push('\n');
    Ok((text, stats))
}

/// Splits text into lines of at most `width` characters at spaces (explicit line breaks are
/// kept; a single word longer than `width` stays whole).
fn wrap_words(text: &str, width: usize) -> Vec<String> {
    let mut out = Vec::new();
    for para in text.lines() {
        let mut line = String::new();
        for word in para.split(' ').filter(|w| !w.is_empty()) {
            if !line.is_empty() && line.chars().count() + 1 + word.chars().count() > width {
                out.push(std::mem::take(&mut line));
            }
            if !line.is_empty() {
                line.push(' ');
            }
            line.push_str(word);
        }
        out.push(line);
    }
    out
}

/// A constant whose value is a list: on the declaration's line when it fits and has no
/// comments, otherwise one item a line with the comments aligned (as rustfmt lays lists out).
fn list_view(
    doc: Vec<String>,
    name: &str,
    ty: &str,
    (open, close): (&str, &str),
    mut items: Vec<Item>,
) -> ConstView {
    let inline = format!(
        "{open}{}{close}",
        items
            .iter()
            .map(|i| i.text.as_str())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let head = format!("pub const {name}: {ty} = ");
    // `+ 1`: the `;`.
    let fits = head.chars().count() + inline.chars().count() < WIDTH
        && inline.len() - open.len() - close.len() <= ARRAY_WIDTH;
    let commented = items.iter().any(|i| !i.comment.is_empty());
    if fits && !commented {
        items.clear();
    } else {
        align_comments(&mut items);
    }
    ConstView {
        doc,
        name: name.into(),
        ty: ty.into(),
        inline: items.is_empty().then_some(inline),
        open: open.into(),
        items,
        close: close.into(),
    }
}

/// Pads `text,` so that the items' trailing comments start in one column.
fn align_comments(items: &mut [Item]) {
    let width = items
        .iter()
        .filter(|i| !i.comment.is_empty())
        .map(|i| i.text.chars().count())
        .max()
        .unwrap_or(0);
    for i in items.iter_mut().filter(|i| !i.comment.is_empty()) {
        let pad = width - i.text.chars().count();
        i.text.push(',');
        i.text.push_str(&" ".repeat(pad + 1));
        i.text.push_str("// ");
        i.text.push_str(&i.comment);
        i.comment.clear();
    }
    for i in items.iter_mut() {
        if !i.text.contains("//") {
            i.text.push(',');
        }
    }
}

fn const_view(c: &Constant) -> ConstView {
    let doc = wrap_words(&c.doc, WIDTH - 4);
    match &c.value {
        ConstValue::F64Array(values) => list_view(
            doc,
            &c.name,
            &format!("[f64; {}]", values.len()),
            ("[", "]"),
            values
                .iter()
                .map(|(v, comment)| Item {
                    text: format!("{v:?}"),
                    comment: comment.clone(),
                })
                .collect(),
        ),
        ConstValue::StrList(values) => list_view(
            doc,
            &c.name,
            "&[&str]",
            ("&[", "]"),
            values
                .iter()
                .map(|v| Item {
                    text: format!("{v:?}"),
                    comment: String::new(),
                })
                .collect(),
        ),
        ConstValue::CommentedStrList(values) => list_view(
            doc,
            &c.name,
            "&[&str]",
            ("&[", "]"),
            values
                .iter()
                .map(|(v, comment)| Item {
                    text: format!("{v:?}"),
                    comment: comment.clone(),
                })
                .collect(),
        ),
        ConstValue::TupleList { item_type, items } => list_view(
            doc,
            &c.name,
            &format!("&[{item_type}]"),
            ("&[", "]"),
            items
                .iter()
                .map(|fields| {
                    let inner = fields.join(", ");
                    let one = format!("({inner})");
                    // rustfmt keeps a tuple on one line while its fields fit its call width
                    // (60) and the line fits (`+ 1`: the `,` after the tuple).
                    let text = if inner.chars().count() <= ARRAY_WIDTH
                        && INDENT.len() + one.chars().count() < WIDTH
                    {
                        one
                    } else {
                        let mut t = String::from("(\n");
                        for f in fields {
                            t.push_str(&format!("{INDENT}{INDENT}{f},\n"));
                        }
                        t.push_str(INDENT);
                        t.push(')');
                        t
                    };
                    Item {
                        text,
                        comment: String::new(),
                    }
                })
                .collect(),
        ),
        ConstValue::Str { text, break_after } => {
            let head_len = format!("pub const {}: &str = ", c.name).len();
            ConstView {
                doc,
                name: c.name.clone(),
                ty: "&str".into(),
                inline: Some(continued_str(text, *break_after, WIDTH - head_len)),
                open: String::new(),
                items: Vec::new(),
                close: String::new(),
            }
        }
    }
}

/// A string literal that continues over lines (`\` at a line's end skips the break and the
/// next line's indentation), broken after `break_after` so that each line fits.
fn continued_str(text: &str, break_after: char, first_room: usize) -> String {
    let escaped = |s: &str| {
        let d = format!("{s:?}");
        d[1..d.len() - 1].to_string()
    };
    let mut pieces: Vec<String> = Vec::new();
    let mut piece = String::new();
    for ch in text.chars() {
        piece.push(ch);
        if ch == break_after {
            pieces.push(escaped(&piece));
            piece.clear();
        }
    }
    if !piece.is_empty() || pieces.is_empty() {
        pieces.push(escaped(&piece));
    }
    let mut lines: Vec<String> = vec![String::from("\"")];
    for p in pieces {
        let room = if lines.len() == 1 {
            first_room
        } else {
            WIDTH - INDENT.len()
        };
        let last = lines.last_mut().expect("at least one line");
        // +3: the closing quote, `;` and a possible continuation backslash.
        if last.chars().count() + p.chars().count() + 3 > room && last.len() > 1 {
            last.push('\\');
            lines.push(format!("{INDENT}{p}"));
        } else {
            last.push_str(&p);
        }
    }
    let mut out = lines.join("\n");
    out.push('"');
    out
}

/// `let name = expr;`, or rustfmt's break after `=` when that does not fit.
fn let_line(pattern: &str, expr: &str) -> String {
    let one = format!("let {pattern} = {expr};");
    if INDENT.len() + one.chars().count() <= WIDTH {
        one
    } else {
        // The template indents every line of the body once more.
        format!("let {pattern} =\n{INDENT}{expr};")
    }
}

/// Name table for one emitted function body.
struct Names {
    taken: HashSet<String>,
    of: HashMap<NodeId, String>,
    counter: usize,
    /// Prefix of unnamed temporaries: `p` in precompute, `t` at run time.
    prefix: char,
}

impl Names {
    fn new(prefix: char, reserved: &[&str]) -> Self {
        Self {
            taken: reserved.iter().map(|s| s.to_string()).collect(),
            of: HashMap::new(),
            counter: 0,
            prefix,
        }
    }

    fn fresh(&mut self, wish: Option<&str>) -> String {
        let base = match wish {
            Some(w) => sanitize(w),
            None => {
                self.counter += 1;
                format!("{}{}", self.prefix, self.counter)
            }
        };
        let mut name = base.clone();
        let mut k = 2;
        while self.taken.contains(&name) {
            name = format!("{base}_{k}");
            k += 1;
        }
        self.taken.insert(name.clone());
        name
    }
}

/// Lower-case identifier from a free-form name (`M_eta[1][2]` -> `m_eta_1_2`).
fn sanitize(s: &str) -> String {
    let mut out = String::new();
    for ch in s.chars() {
        if ch.is_ascii_alphanumeric() {
            out.push(ch.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    let out = out.trim_matches('_').to_string();
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        format!("v_{out}")
    } else {
        out
    }
}

fn literal(v: f64) -> String {
    if v.is_nan() {
        "f64::NAN".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "f64::INFINITY".into()
        } else {
            "f64::NEG_INFINITY".into()
        }
    } else {
        let s = format!("{v:?}");
        if v < 0.0 {
            format!("({s})")
        } else {
            s
        }
    }
}

/// Nodes reachable from `roots`, as a sorted list (arena order = topological order).
fn reachable(graph: &Graph, roots: impl IntoIterator<Item = NodeId>) -> Vec<NodeId> {
    let mut seen = HashSet::new();
    let mut stack: Vec<NodeId> = roots.into_iter().collect();
    while let Some(n) = stack.pop() {
        if !seen.insert(n) {
            continue;
        }
        let (a, b) = graph.node(n).children();
        stack.extend([a, b].into_iter().flatten());
    }
    let mut v: Vec<NodeId> = seen.into_iter().collect();
    v.sort();
    v
}

/// Renders the body of one part (precompute or run-time): `let` lines for `nodes`, in order.
/// `leaf` gives the expression of a node that is read, not computed (variables, precomputed
/// values); constants are inlined.
fn body_lines(
    graph: &Graph,
    nodes: &[NodeId],
    names: &mut Names,
    leaf: &dyn Fn(NodeId) -> Option<String>,
    leaf_hint: &dyn Fn(NodeId) -> Option<String>,
    elementary: Option<&str>,
    lines: &mut Vec<String>,
) -> usize {
    // `x.sin()` or `path::sin(x)`.
    let call = |f: &str, arg: &str| match elementary {
        Some(path) => format!("{path}::{f}({arg})"),
        None => format!("{arg}.{f}()"),
    };
    let mut preferred: HashMap<NodeId, String> = graph.inner.borrow().names.clone();
    preferred.extend(term_names(graph, nodes, &preferred, leaf));
    // sin and cos of the same argument, to fuse into one sin_cos call.
    let mut sin_of = HashMap::new();
    let mut cos_of = HashMap::new();
    for &n in nodes {
        match graph.node(n) {
            Node::Sin(a) => {
                sin_of.insert(a, n);
            }
            Node::Cos(a) => {
                cos_of.insert(a, n);
            }
            _ => {}
        }
    }
    let mut ops = 0;
    let mut fused_done = HashSet::new();
    for &n in nodes {
        let node = graph.node(n);
        if let Node::Const(_) = node {
            continue;
        }
        if let Some(expr) = leaf(n) {
            let hint = leaf_hint(n).unwrap_or_else(|| expr_name_hint(graph, n, &preferred));
            let name = names.fresh(Some(&hint));
            lines.push(let_line(&name, &expr));
            names.of.insert(n, name);
            continue;
        }
        let r = |c: NodeId| -> String {
            match graph.const_value(c) {
                Some(v) => literal(v),
                None => names.of[&c].clone(),
            }
        };
        // Fused sin_cos.
        let fuse_arg = match node {
            Node::Sin(a) if cos_of.contains_key(&a) => Some(a),
            Node::Cos(a) if sin_of.contains_key(&a) => Some(a),
            _ => None,
        };
        if let Some(a) = fuse_arg {
            if !fused_done.insert(a) {
                continue;
            }
            let (s, c) = (sin_of[&a], cos_of[&a]);
            let arg = r(a);
            let sn = names.fresh(Some(
                &preferred.get(&s).cloned().unwrap_or(format!("sin_{arg}")),
            ));
            let cn = names.fresh(Some(
                &preferred.get(&c).cloned().unwrap_or(format!("cos_{arg}")),
            ));
            lines.push(let_line(&format!("({sn}, {cn})"), &call("sin_cos", &arg)));
            names.of.insert(s, sn);
            names.of.insert(c, cn);
            ops += 1;
            continue;
        }
        use Node::*;
        let expr = match node {
            Add(a, b) => format!("{} + {}", r(a), r(b)),
            Sub(a, b) => format!("{} - {}", r(a), r(b)),
            Mul(a, b) => format!("{} * {}", r(a), r(b)),
            Div(a, b) => format!("{} / {}", r(a), r(b)),
            Neg(a) => format!("-{}", r(a)),
            Sin(a) => call("sin", &r(a)),
            Cos(a) => call("cos", &r(a)),
            Tan(a) => call("tan", &r(a)),
            Abs(a) => format!("{}.abs()", r(a)),
            Sign(a) => format!("sign({})", r(a)),
            Sqrt(a) => format!("{}.sqrt()", r(a)),
            Powi(a, 2) => format!("{0} * {0}", r(a)),
            Powi(a, k) => format!("{}.powi({k})", r(a)),
            Const(_) | Var(_) => {
                return usize::MAX; // unreachable: leaves are handled above
            }
        };
        let name = names.fresh(preferred.get(&n).map(String::as_str));
        lines.push(let_line(&name, &expr));
        names.of.insert(n, name);
        ops += 1;
    }
    ops
}

/// Names for unnamed terms that belong to one named expression: a node whose only consumer in
/// this body is (a term of) `u_dot` becomes `u_dot_t1`, `u_dot_t2`, … in emission order, so a
/// reader sees which equation each temporary is part of. Shared nodes keep anonymous names.
fn term_names(
    graph: &Graph,
    nodes: &[NodeId],
    named: &HashMap<NodeId, String>,
    leaf: &dyn Fn(NodeId) -> Option<String>,
) -> HashMap<NodeId, String> {
    let in_body: HashSet<NodeId> = nodes.iter().copied().collect();
    let mut parents: HashMap<NodeId, Vec<NodeId>> = HashMap::new();
    for &n in nodes {
        if leaf(n).is_some() {
            continue;
        }
        let (a, b) = graph.node(n).children();
        for c in [a, b].into_iter().flatten() {
            if in_body.contains(&c) {
                let ps = parents.entry(c).or_default();
                if !ps.contains(&n) {
                    ps.push(n);
                }
            }
        }
    }
    // Parents come after their children, so one reverse sweep sees each parent's root first.
    let mut root: HashMap<NodeId, String> = HashMap::new();
    for &n in nodes.iter().rev() {
        if let Some(name) = named.get(&n) {
            root.insert(n, name.clone());
            continue;
        }
        let node = graph.node(n);
        if leaf(n).is_some() || matches!(node, Node::Const(_) | Node::Sin(_) | Node::Cos(_)) {
            continue;
        }
        if let Some([p]) = parents.get(&n).map(Vec::as_slice) {
            if let Some(r) = root.get(p).cloned() {
                root.insert(n, r);
            }
        }
    }
    let mut counters: HashMap<String, usize> = HashMap::new();
    let mut out = HashMap::new();
    for &n in nodes {
        if named.contains_key(&n) {
            continue;
        }
        if let Some(r) = root.get(&n) {
            let k = counters.entry(r.clone()).or_insert(0);
            *k += 1;
            out.insert(n, format!("{r}_t{k}"));
        }
    }
    out
}

fn expr_name_hint(graph: &Graph, n: NodeId, preferred: &HashMap<NodeId, String>) -> String {
    match graph.node(n) {
        Node::Var(v) => graph.var_name(v),
        _ => preferred.get(&n).cloned().unwrap_or_else(|| "pc".into()),
    }
}

fn entry_label(out: &Output, i: usize) -> String {
    if out.cols == 1 {
        format!("{}[{}]", out.name, i)
    } else {
        format!("{}[{}][{}]", out.name, i / out.cols, i % out.cols)
    }
}

/// `m_eta[1][1], model/build/physics.rs:412` or `dfdx[6][7] = ∂u_dot/∂v, …:377`: the entry,
/// what it is when that is not already the assigned name, and the line of its equation.
/// `with_label: false` leaves out what the entry is, for lines where the whole does not fit.
fn entry_comment(graph: &Graph, out: &Output, i: usize, with_label: bool) -> String {
    let mut text = entry_label(out, i);
    if let Some(label) = out.labels.get(i).filter(|_| with_label) {
        text.push_str(" = ");
        text.push_str(label);
    }
    let source = out.sources.get(i).unwrap_or(&out.entries[i]);
    match graph.inner.borrow().origins.get(&source.id) {
        Some(origin) => {
            let _ = write!(
                text,
                ", {}:{}",
                normalise_path(origin.file()),
                origin.line()
            );
        }
        None if graph.const_value(source.id).is_some() && out.labels.get(i).is_none() => {
            text.push_str(", constant");
        }
        None => {}
    }
    text
}

/// `model/tests/../build/physics.rs` → `model/build/physics.rs`, with `/` separators.
fn normalise_path(path: &str) -> String {
    let mut parts: Vec<&str> = Vec::new();
    for part in path.split(['/', '\\']) {
        match part {
            "." | "" => {}
            ".." if parts.last().is_some_and(|p| *p != "..") => {
                parts.pop();
            }
            _ => parts.push(part),
        }
    }
    parts.join("/")
}

fn lower(
    f: &Function,
    elementary: Option<&str>,
) -> Result<(Option<PrecomputeView>, FnView, Stats), EmitError> {
    let graph = match f.outputs.iter().flat_map(|o| o.entries.iter()).next() {
        Some(s) => s.graph().clone(),
        None => return Err(EmitError(format!("function `{}` has no outputs", f.name))),
    };
    let roots: Vec<NodeId> = f
        .outputs
        .iter()
        .flat_map(|o| o.entries.iter().map(|e| e.id))
        .collect();
    let live = reachable(&graph, roots.iter().copied());
    let param_only = graph.parameter_only_flags();

    // Where each variable is read from.
    let mut var_slot: HashMap<NodeId, String> = HashMap::new();
    for arg in &f.inputs {
        for (i, v) in arg.vars.iter().enumerate() {
            var_slot.insert(v.id, format!("{}[{i}]", arg.name));
        }
    }
    if let Some(p) = &f.params {
        for (i, v) in p.vars.iter().enumerate() {
            if let Node::Var(k) = graph.node(v.id) {
                if graph.var_kind(k) != VarKind::Parameter {
                    return Err(EmitError(format!(
                        "`{}`: parameter slot {i} is not a parameter variable",
                        f.name
                    )));
                }
            }
            var_slot.insert(v.id, format!("params[{i}]"));
        }
    }
    for &n in &live {
        if let Node::Var(k) = graph.node(n) {
            if !var_slot.contains_key(&n) {
                return Err(EmitError(format!(
                    "`{}` uses variable `{}`, which is in none of its arguments",
                    f.name,
                    graph.var_name(k)
                )));
            }
        }
    }

    let split = f.params.is_some();
    let is_pre = |n: NodeId| split && param_only[n.0 as usize] && graph.const_value(n).is_none();

    // Boundary: precomputable nodes that the run-time part reads (or that are outputs).
    let mut boundary: Vec<NodeId> = Vec::new();
    if split {
        let mut set = HashSet::new();
        for &n in &live {
            if is_pre(n) {
                continue;
            }
            let (a, b) = graph.node(n).children();
            for c in [a, b].into_iter().flatten() {
                if is_pre(c) {
                    set.insert(c);
                }
            }
        }
        for &r in &roots {
            if is_pre(r) {
                set.insert(r);
            }
        }
        boundary = set.into_iter().collect();
        boundary.sort();
    }
    let boundary_index: HashMap<NodeId, usize> =
        boundary.iter().enumerate().map(|(i, &n)| (n, i)).collect();

    let mut stats = Stats::default();
    let const_name = format!("{}_PRECOMPUTED_LEN", f.name.to_ascii_uppercase());
    let mut pre_names: HashMap<NodeId, String> = HashMap::new();
    let pre_view = if split {
        let pre_nodes = reachable(&graph, boundary.iter().copied());
        let mut names = Names::new('p', &["params", "sign"]);
        let mut lines = Vec::new();
        let leaf = |n: NodeId| var_slot.get(&n).cloned();
        stats.precompute_ops = body_lines(
            &graph,
            &pre_nodes,
            &mut names,
            &leaf,
            &|_| None,
            elementary,
            &mut lines,
        );
        let values: Vec<String> = boundary.iter().map(|n| names.of[n].clone()).collect();
        pre_names = boundary
            .iter()
            .copied()
            .zip(values.iter().cloned())
            .collect();
        stats.precomputed_values = boundary.len();
        let params_len = f.params.as_ref().map_or(0, |p| p.vars.len());
        let name = format!("{}_precompute", f.name);
        let signature =
            format!("pub fn {name}(params: &[f64; {params_len}]) -> [f64; {const_name}] {{");
        let inline = format!("[{}]", values.join(", "));
        Some(PrecomputeView {
            name,
            len: boundary.len(),
            const_name: const_name.clone(),
            params_len,
            wrap_signature: signature.chars().count() > WIDTH,
            lines,
            values_inline: (inline.chars().count() <= ARRAY_WIDTH).then_some(inline),
            values: {
                let mut items: Vec<Item> = values
                    .iter()
                    .enumerate()
                    .map(|(k, v)| Item {
                        text: v.clone(),
                        comment: format!("pc[{k}]"),
                    })
                    .collect();
                align_comments(&mut items);
                items
            },
        })
    } else {
        None
    };

    // Run-time part: every live node that is not precomputed, plus the boundary reads.
    let main_nodes: Vec<NodeId> = live
        .iter()
        .copied()
        .filter(|&n| !is_pre(n) || boundary_index.contains_key(&n))
        .collect();
    let mut reserved: Vec<&str> = vec!["pc", "sign"];
    reserved.extend(f.inputs.iter().map(|a| a.name.as_str()));
    reserved.extend(f.outputs.iter().map(|o| o.name.as_str()));
    let mut names = Names::new('t', &reserved);
    let mut lines = Vec::new();
    let leaf = |n: NodeId| -> Option<String> {
        if let Some(&k) = boundary_index.get(&n) {
            return Some(format!("pc[{k}]"));
        }
        if matches!(graph.node(n), Node::Var(_)) {
            return var_slot.get(&n).cloned();
        }
        None
    };
    let hint = |n: NodeId| pre_names.get(&n).cloned();
    stats.runtime_ops = body_lines(
        &graph,
        &main_nodes,
        &mut names,
        &leaf,
        &hint,
        elementary,
        &mut lines,
    );
    for out in &f.outputs {
        for (i, e) in out.entries.iter().enumerate() {
            let value = match graph.const_value(e.id) {
                Some(v) => literal(v),
                None => names.of[&e.id].clone(),
            };
            let assignment = format!("{}[{i}] = {value};", out.name);
            let fits = |c: &str| {
                INDENT.len() + assignment.chars().count() + 4 + c.chars().count() <= WIDTH
            };
            let full = entry_comment(&graph, out, i, true);
            let short = entry_comment(&graph, out, i, false);
            if fits(&full) {
                lines.push(format!("{assignment} // {full}"));
            } else if fits(&short) {
                lines.push(format!("{assignment} // {short}"));
            } else {
                // On a line of its own; an empty line first, or rustfmt would align it with
                // the trailing comment above as if it continued that one.
                lines.push(String::new());
                lines.push(format!("// {full}"));
                lines.push(assignment);
            }
        }
    }

    let mut args = Vec::new();
    let mut doc: Vec<String> = wrap_words(&f.doc, WIDTH - 4);
    doc.push(String::new());
    doc.push("# Arguments".into());
    let mut arg_doc = |text: String| doc.extend(wrap_words(&text, WIDTH - 4));
    for a in &f.inputs {
        args.push(format!("{}: &[f64; {}]", a.name, a.vars.len()));
        arg_doc(format!("- `{}`: {}", a.name, a.doc));
    }
    if split {
        args.push(format!("pc: &[f64; {const_name}]"));
        arg_doc(format!(
            "- `pc`: the values of `{}_precompute(params)`",
            f.name
        ));
    }
    for o in &f.outputs {
        args.push(format!("{}: &mut [f64; {}]", o.name, o.entries.len()));
        let shape = if o.cols == 1 {
            format!("{} entries", o.rows)
        } else {
            format!("{}×{}, row-major", o.rows, o.cols)
        };
        arg_doc(format!("- `{}` ({shape}): {}", o.name, o.doc));
    }
    let signature = format!("pub fn {}({}) {{", f.name, args.join(", "));
    let wrap_args = signature.chars().count() > WIDTH;
    Ok((
        pre_view,
        FnView {
            name: f.name.clone(),
            doc,
            args,
            wrap_args,
            lines,
        },
        stats,
    ))
}
