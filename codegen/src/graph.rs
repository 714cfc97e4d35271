//! The expression graph: hash-consed nodes with folding at construction.
//!
//! Every node lives once in an arena; building `a * b` twice returns the same node, so common
//! subexpressions are shared by construction (no separate CSE pass). Constructors fold constants
//! and apply the usual identities (`x + 0`, `x * 1`, `x * 0`, `x − x`, `−(−x)`, …), and order the
//! operands of commutative operations, so `a * b` and `b * a` are one node.
//!
//! Children are always created before their parents, so arena order is a topological order: the
//! emitter relies on it.

use std::cell::RefCell;
use std::collections::HashMap;
use std::fmt;
use std::rc::Rc;

/// Index of a node in its graph's arena.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug, PartialOrd, Ord)]
pub struct NodeId(pub(crate) u32);

/// What a variable stands for; decides where the emitter reads it from and what may be
/// precomputed.
#[derive(Copy, Clone, PartialEq, Eq, Hash, Debug)]
pub enum VarKind {
    /// Constant for the lifetime of a model instance (vehicle coefficients): nodes that depend
    /// only on parameters are moved into the `precompute` step.
    Parameter,
    /// Changes every call (states, inputs).
    Runtime,
}

#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub(crate) enum Node {
    /// `f64` bits; `-0.0` is stored as `0.0`.
    Const(u64),
    Var(u32),
    Add(NodeId, NodeId),
    Sub(NodeId, NodeId),
    Mul(NodeId, NodeId),
    Div(NodeId, NodeId),
    Neg(NodeId),
    Sin(NodeId),
    Cos(NodeId),
    Tan(NodeId),
    Abs(NodeId),
    /// −1, 0 or +1 (0 at 0, unlike `f64::signum`).
    Sign(NodeId),
    Sqrt(NodeId),
    Powi(NodeId, i32),
}

impl Node {
    pub(crate) fn children(&self) -> (Option<NodeId>, Option<NodeId>) {
        use Node::*;
        match *self {
            Const(_) | Var(_) => (None, None),
            Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) => (Some(a), Some(b)),
            Neg(a) | Sin(a) | Cos(a) | Tan(a) | Abs(a) | Sign(a) | Sqrt(a) | Powi(a, _) => {
                (Some(a), None)
            }
        }
    }
}

#[derive(Clone, Debug)]
pub(crate) struct VarInfo {
    pub(crate) name: String,
    pub(crate) kind: VarKind,
}

#[derive(Default)]
pub(crate) struct Inner {
    pub(crate) nodes: Vec<Node>,
    index: HashMap<Node, NodeId>,
    pub(crate) vars: Vec<VarInfo>,
    pub(crate) var_nodes: Vec<NodeId>,
    /// Preferred names for nodes, used by the emitter instead of `tN`.
    pub(crate) names: HashMap<NodeId, String>,
    /// Where a named node was named (the equation's file and line), for the emitted comments.
    pub(crate) origins: HashMap<NodeId, &'static std::panic::Location<'static>>,
    derivatives: HashMap<(NodeId, u32), NodeId>,
}

/// A symbolic expression graph. Cheap to clone (shared handle).
#[derive(Clone, Default)]
pub struct Graph {
    pub(crate) inner: Rc<RefCell<Inner>>,
}

/// A symbolic expression: a node of a [`Graph`]. Arithmetic operators build new nodes.
#[derive(Clone)]
pub struct Sym {
    pub(crate) graph: Graph,
    pub(crate) id: NodeId,
}

impl fmt::Debug for Sym {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Sym({})", self.graph.to_text(self.id))
    }
}

fn canonical_bits(v: f64) -> u64 {
    if v == 0.0 {
        0.0f64.to_bits()
    } else {
        v.to_bits()
    }
}

impl Graph {
    pub fn new() -> Self {
        Self::default()
    }

    fn intern(&self, node: Node) -> NodeId {
        let mut g = self.inner.borrow_mut();
        if let Some(&id) = g.index.get(&node) {
            return id;
        }
        let id = NodeId(g.nodes.len() as u32);
        g.nodes.push(node.clone());
        g.index.insert(node, id);
        id
    }

    pub(crate) fn sym(&self, id: NodeId) -> Sym {
        Sym {
            graph: self.clone(),
            id,
        }
    }

    pub(crate) fn node(&self, id: NodeId) -> Node {
        self.inner.borrow().nodes[id.0 as usize].clone()
    }

    pub(crate) fn len(&self) -> usize {
        self.inner.borrow().nodes.len()
    }

    /// A new variable. Names must be unique and valid Rust identifiers (the emitter uses them).
    pub fn var(&self, name: &str, kind: VarKind) -> Sym {
        let index = {
            let g = self.inner.borrow();
            assert!(
                !g.vars.iter().any(|v| v.name == name),
                "variable `{name}` declared twice"
            );
            g.vars.len() as u32
        };
        self.inner.borrow_mut().vars.push(VarInfo {
            name: name.to_string(),
            kind,
        });
        let id = self.intern(Node::Var(index));
        self.inner.borrow_mut().var_nodes.push(id);
        self.sym(id)
    }

    /// A constant.
    pub fn constant(&self, v: f64) -> Sym {
        let id = self.intern(Node::Const(canonical_bits(v)));
        self.sym(id)
    }

    pub(crate) fn const_value(&self, id: NodeId) -> Option<f64> {
        match self.inner.borrow().nodes[id.0 as usize] {
            Node::Const(bits) => Some(f64::from_bits(bits)),
            _ => None,
        }
    }

    pub(crate) fn var_kind(&self, var: u32) -> VarKind {
        self.inner.borrow().vars[var as usize].kind
    }

    pub(crate) fn var_name(&self, var: u32) -> String {
        self.inner.borrow().vars[var as usize].name.clone()
    }

    fn is_const(&self, id: NodeId, v: f64) -> bool {
        self.const_value(id) == Some(v)
    }

    pub(crate) fn c(&self, v: f64) -> NodeId {
        self.intern(Node::Const(canonical_bits(v)))
    }

    pub(crate) fn add(&self, a: NodeId, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.const_value(a), self.const_value(b)) {
            return self.c(x + y);
        }
        if self.is_const(a, 0.0) {
            return b;
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if a == b {
            let two = self.c(2.0);
            return self.mul(two, a);
        }
        match (self.node(a), self.node(b)) {
            (_, Node::Neg(nb)) => return self.sub(a, nb),
            (Node::Neg(na), _) => return self.sub(b, na),
            _ => {}
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    pub(crate) fn sub(&self, a: NodeId, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.const_value(a), self.const_value(b)) {
            return self.c(x - y);
        }
        if a == b {
            return self.c(0.0);
        }
        if self.is_const(b, 0.0) {
            return a;
        }
        if self.is_const(a, 0.0) {
            return self.neg(b);
        }
        if let Node::Neg(nb) = self.node(b) {
            return self.add(a, nb);
        }
        self.intern(Node::Sub(a, b))
    }

    pub(crate) fn mul(&self, a: NodeId, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.const_value(a), self.const_value(b)) {
            return self.c(x * y);
        }
        if self.is_const(a, 0.0) || self.is_const(b, 0.0) {
            return self.c(0.0);
        }
        if self.is_const(a, 1.0) {
            return b;
        }
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(a, -1.0) {
            return self.neg(b);
        }
        if self.is_const(b, -1.0) {
            return self.neg(a);
        }
        match (self.node(a), self.node(b)) {
            (Node::Neg(na), Node::Neg(nb)) => return self.mul(na, nb),
            (Node::Neg(na), _) => {
                let m = self.mul(na, b);
                return self.neg(m);
            }
            (_, Node::Neg(nb)) => {
                let m = self.mul(a, nb);
                return self.neg(m);
            }
            _ => {}
        }
        if a == b {
            return self.powi(a, 2);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    pub(crate) fn div(&self, a: NodeId, b: NodeId) -> NodeId {
        if let (Some(x), Some(y)) = (self.const_value(a), self.const_value(b)) {
            if y != 0.0 {
                return self.c(x / y);
            }
        }
        if self.is_const(a, 0.0) {
            return self.c(0.0);
        }
        if self.is_const(b, 1.0) {
            return a;
        }
        if self.is_const(b, -1.0) {
            return self.neg(a);
        }
        if a == b {
            return self.c(1.0);
        }
        self.intern(Node::Div(a, b))
    }

    pub(crate) fn neg(&self, a: NodeId) -> NodeId {
        if let Some(x) = self.const_value(a) {
            return self.c(-x);
        }
        match self.node(a) {
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    fn unary(&self, a: NodeId, f: fn(f64) -> f64, make: fn(NodeId) -> Node) -> NodeId {
        if let Some(x) = self.const_value(a) {
            return self.c(f(x));
        }
        self.intern(make(a))
    }

    pub(crate) fn sin(&self, a: NodeId) -> NodeId {
        if let Node::Neg(x) = self.node(a) {
            let s = self.sin(x);
            return self.neg(s);
        }
        self.unary(a, f64::sin, Node::Sin)
    }

    pub(crate) fn cos(&self, a: NodeId) -> NodeId {
        if let Node::Neg(x) = self.node(a) {
            return self.cos(x);
        }
        self.unary(a, f64::cos, Node::Cos)
    }

    pub(crate) fn tan(&self, a: NodeId) -> NodeId {
        self.unary(a, f64::tan, Node::Tan)
    }

    pub(crate) fn abs(&self, a: NodeId) -> NodeId {
        match self.node(a) {
            Node::Neg(x) => self.abs(x),
            Node::Abs(_) => a,
            _ => self.unary(a, f64::abs, Node::Abs),
        }
    }

    pub(crate) fn sign(&self, a: NodeId) -> NodeId {
        self.unary(a, sign, Node::Sign)
    }

    pub(crate) fn sqrt(&self, a: NodeId) -> NodeId {
        self.unary(a, f64::sqrt, Node::Sqrt)
    }

    pub(crate) fn powi(&self, a: NodeId, n: i32) -> NodeId {
        if n == 0 {
            return self.c(1.0);
        }
        if n == 1 {
            return a;
        }
        if let Some(x) = self.const_value(a) {
            return self.c(x.powi(n));
        }
        if let Node::Powi(x, m) = self.node(a) {
            if let Some(k) = m.checked_mul(n) {
                return self.powi(x, k);
            }
        }
        self.intern(Node::Powi(a, n))
    }

    /// Memoised symbolic derivative of node `e` with respect to variable index `var`.
    pub(crate) fn diff(&self, e: NodeId, var: u32) -> NodeId {
        if let Some(&d) = self.inner.borrow().derivatives.get(&(e, var)) {
            return d;
        }
        // Iterative post-order so deep graphs cannot overflow the stack.
        let mut stack = vec![(e, false)];
        while let Some((n, expanded)) = stack.pop() {
            if self.inner.borrow().derivatives.contains_key(&(n, var)) {
                continue;
            }
            let node = self.node(n);
            if !expanded {
                stack.push((n, true));
                let (a, b) = node.children();
                for c in [a, b].into_iter().flatten() {
                    if !self.inner.borrow().derivatives.contains_key(&(c, var)) {
                        stack.push((c, false));
                    }
                }
                continue;
            }
            let d = |c: Option<NodeId>| match c {
                Some(c) => self.inner.borrow().derivatives[&(c, var)],
                None => self.c(0.0),
            };
            let (a, b) = node.children();
            let result = match node {
                Node::Var(v) => self.c(if v == var { 1.0 } else { 0.0 }),
                _ => self.tangent_rule(n, &node, d(a), d(b)),
            };
            self.inherit_name(n, result, var);
            self.inner.borrow_mut().derivatives.insert((n, var), result);
        }
        self.inner.borrow().derivatives[&(e, var)]
    }

    /// A derivative node takes its name from the node it differentiates (`tau_heave` →
    /// `d_tau_heave_dw`) and cites the same equation, unless it already has a name of its own
    /// (hash-consing may return a node that some equation named).
    fn inherit_name(&self, of: NodeId, derivative: NodeId, var: u32) {
        if matches!(self.node(derivative), Node::Const(_) | Node::Var(_)) {
            return;
        }
        let var_name = self.var_name(var);
        let mut g = self.inner.borrow_mut();
        let Some(name) = g.names.get(&of).cloned() else {
            return;
        };
        if g.names.contains_key(&derivative) {
            return;
        }
        g.names.insert(derivative, format!("d_{name}_d{var_name}"));
        if let Some(&origin) = g.origins.get(&of) {
            g.origins.insert(derivative, origin);
        }
    }

    /// Which variables each node (transitively) depends on, as a flag "only parameters or
    /// constants" per node, for the reachable set. Indexed by arena position.
    pub(crate) fn parameter_only_flags(&self) -> Vec<bool> {
        let g = self.inner.borrow();
        let mut flags = Vec::with_capacity(g.nodes.len());
        for node in &g.nodes {
            let f = match *node {
                Node::Const(_) => true,
                Node::Var(v) => g.vars[v as usize].kind == VarKind::Parameter,
                _ => {
                    let (a, b) = node.children();
                    [a, b].into_iter().flatten().all(|c| flags[c.0 as usize])
                }
            };
            flags.push(f);
        }
        flags
    }

    /// A readable infix rendering of an expression (for tests and debugging).
    pub fn to_text(&self, id: NodeId) -> String {
        use Node::*;
        match self.node(id) {
            Const(b) => format!("{}", f64::from_bits(b)),
            Var(v) => self.var_name(v),
            Add(a, b) => format!("({} + {})", self.to_text(a), self.to_text(b)),
            Sub(a, b) => format!("({} - {})", self.to_text(a), self.to_text(b)),
            Mul(a, b) => format!("{} * {}", self.to_text(a), self.to_text(b)),
            Div(a, b) => format!("{} / ({})", self.to_text(a), self.to_text(b)),
            Neg(a) => format!("-({})", self.to_text(a)),
            Sin(a) => format!("sin({})", self.to_text(a)),
            Cos(a) => format!("cos({})", self.to_text(a)),
            Tan(a) => format!("tan({})", self.to_text(a)),
            Abs(a) => format!("abs({})", self.to_text(a)),
            Sign(a) => format!("sign({})", self.to_text(a)),
            Sqrt(a) => format!("sqrt({})", self.to_text(a)),
            Powi(a, n) => format!("({})^{n}", self.to_text(a)),
        }
    }

    /// Number of nodes in the arena (all ever built, reachable or not).
    pub fn node_count(&self) -> usize {
        self.len()
    }

    /// Replaces variables by other expressions (for example parameters by their numeric values
    /// to "bake" a vehicle in), rebuilding and refolding everything that depends on them.
    pub fn substitute(&self, roots: &[Sym], map: &[(Sym, Sym)]) -> Vec<Sym> {
        let mut memo: HashMap<NodeId, NodeId> =
            map.iter().map(|(from, to)| (from.id, to.id)).collect();
        let n = self.len();
        // Arena order is topological, so one forward sweep over the prefix that the roots use
        // suffices.
        let max = roots
            .iter()
            .map(|r| r.id.0 as usize)
            .max()
            .unwrap_or(0)
            .min(n);
        for i in 0..=max.min(n.saturating_sub(1)) {
            let id = NodeId(i as u32);
            if memo.contains_key(&id) {
                continue;
            }
            let m = |c: NodeId| memo[&c];
            use Node::*;
            let new = match self.node(id) {
                Const(_) | Var(_) => id,
                Add(a, b) => self.add(m(a), m(b)),
                Sub(a, b) => self.sub(m(a), m(b)),
                Mul(a, b) => self.mul(m(a), m(b)),
                Div(a, b) => self.div(m(a), m(b)),
                Neg(a) => self.neg(m(a)),
                Sin(a) => self.sin(m(a)),
                Cos(a) => self.cos(m(a)),
                Tan(a) => self.tan(m(a)),
                Abs(a) => self.abs(m(a)),
                Sign(a) => self.sign(m(a)),
                Sqrt(a) => self.sqrt(m(a)),
                Powi(a, k) => self.powi(m(a), k),
            };
            memo.insert(id, new);
            // A rebuilt node keeps the name and equation of the node it replaces.
            if new != id && !matches!(self.node(new), Const(_) | Var(_)) {
                let mut g = self.inner.borrow_mut();
                if let Some(name) = g.names.get(&id).cloned() {
                    if let std::collections::hash_map::Entry::Vacant(e) = g.names.entry(new) {
                        e.insert(name);
                        if let Some(&origin) = g.origins.get(&id) {
                            g.origins.insert(new, origin);
                        }
                    }
                }
            }
        }
        roots.iter().map(|r| self.sym(memo[&r.id])).collect()
    }
}

/// −1, 0 or +1: the sign function the graph and the emitted code use.
pub fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        0.0
    }
}
