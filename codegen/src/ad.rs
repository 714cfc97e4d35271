//! Graph-level automatic differentiation: forward sweeps (one per seed direction), reverse sweeps
//! (one per adjoint weighting), structural sparsity, and Jacobians preaccumulated through chosen
//! intermediate nodes.
//!
//! Every sweep builds its tangent or adjoint nodes in the same hash-consed graph as the primal,
//! so what the derivative shares with the primal (and with other sweeps) is built once, and
//! whatever depends on parameters only lands in the emitter's precompute step like any other
//! node. A node whose inputs are all unseeded has a zero tangent and builds nothing: structural
//! zeros cost nothing.
//!
//! Seeds may sit on intermediate nodes: a seeded node counts as independent (the sweep does not
//! look behind it). [`SymMatrix::jacobian_through`] uses that to split `∂f/∂x` at a few "hub"
//! nodes `z` that many outputs depend on (`∂f/∂x = ∂f/∂x|_z + ∂f/∂z · dz/dx`), so the part of
//! the graph behind the hubs is differentiated once per hub instead of once per input.

use std::collections::{HashMap, HashSet};

use crate::graph::{Graph, Node, NodeId, Sym};
use crate::matrix::SymMatrix;

/// How a Jacobian's sweeps run: forward (one sweep per input column) or reverse (one sweep per
/// output row). The results are the same derivatives; the emitted operations differ.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Mode {
    Forward,
    Reverse,
}

impl Graph {
    fn zero_id(&self) -> NodeId {
        self.c(0.0)
    }

    /// Nodes reachable from `roots` without descending below `stops`, ascending (topological).
    fn cone(&self, roots: &[NodeId], stops: &HashSet<NodeId>) -> Vec<NodeId> {
        let mut seen = HashSet::new();
        let mut stack: Vec<NodeId> = roots.to_vec();
        while let Some(n) = stack.pop() {
            if !seen.insert(n) || stops.contains(&n) {
                continue;
            }
            let (a, b) = self.node(n).children();
            stack.extend([a, b].into_iter().flatten());
        }
        let mut v: Vec<NodeId> = seen.into_iter().collect();
        v.sort();
        v
    }

    /// The forward-mode rule of one node: its tangent from its children's tangents (`da`, `db`;
    /// the constant zero when a child is not active). The same construction as [`Sym::diff`],
    /// so a unit seed on a variable yields the very nodes of the symbolic derivative.
    pub(crate) fn tangent_rule(&self, n: NodeId, node: &Node, da: NodeId, db: NodeId) -> NodeId {
        use Node::*;
        match *node {
            Const(_) | Var(_) => self.zero_id(),
            Add(_, _) => self.add(da, db),
            Sub(_, _) => self.sub(da, db),
            Mul(a, b) => {
                let l = self.mul(da, b);
                let r = self.mul(a, db);
                self.add(l, r)
            }
            Div(_, b) => {
                // (a/b)' = a'/b − (a/b) b'/b
                let l = self.div(da, b);
                let qb = self.mul(n, db);
                let r = self.div(qb, b);
                self.sub(l, r)
            }
            Neg(_) => self.neg(da),
            Sin(a) => {
                let c = self.cos(a);
                self.mul(c, da)
            }
            Cos(a) => {
                let s = self.sin(a);
                let m = self.mul(s, da);
                self.neg(m)
            }
            Tan(a) => {
                // 1 / cos² keeps the derivative in terms the emitter already pairs (sin_cos).
                let c = self.cos(a);
                let c2 = self.powi(c, 2);
                self.div(da, c2)
            }
            Abs(a) => {
                let s = self.sign(a);
                self.mul(s, da)
            }
            Sign(_) => self.zero_id(),
            Sqrt(_) => {
                let two = self.c(2.0);
                let den = self.mul(two, n);
                self.div(da, den)
            }
            Powi(a, k) => {
                let p = self.powi(a, k - 1);
                let kc = self.c(k as f64);
                let kp = self.mul(kc, p);
                self.mul(kp, da)
            }
        }
    }

    /// Forward mode, node level: the tangents of `roots` for the tangents `seeds` gives its
    /// nodes. `name_as(of)` names a new tangent node after the node it differentiates.
    fn forward_ids(
        &self,
        roots: &[NodeId],
        seeds: &HashMap<NodeId, NodeId>,
        name_as: &dyn Fn(&str) -> String,
    ) -> Vec<NodeId> {
        let stops: HashSet<NodeId> = seeds.keys().copied().collect();
        let zero = self.zero_id();
        let mut tangent: HashMap<NodeId, NodeId> = HashMap::new();
        for n in self.cone(roots, &stops) {
            if let Some(&s) = seeds.get(&n) {
                tangent.insert(n, s);
                continue;
            }
            let node = self.node(n);
            let (a, b) = node.children();
            let t = |c: Option<NodeId>| c.and_then(|c| tangent.get(&c).copied()).unwrap_or(zero);
            let (da, db) = (t(a), t(b));
            if da == zero && db == zero {
                continue;
            }
            let d = self.tangent_rule(n, &node, da, db);
            if d != zero {
                self.name_derivative(n, d, name_as);
                tangent.insert(n, d);
            }
        }
        roots
            .iter()
            .map(|r| tangent.get(r).copied().unwrap_or(zero))
            .collect()
    }

    /// Reverse mode, node level: `Σ_i weights[i] ∂roots[i]/∂wrt[j]` for every `j`, the nodes
    /// of `wrt` counting as independent.
    fn reverse_ids(&self, roots: &[NodeId], weights: &[NodeId], wrt: &[NodeId]) -> Vec<NodeId> {
        let stops: HashSet<NodeId> = wrt.iter().copied().collect();
        let zero = self.zero_id();
        let nodes = self.cone(roots, &stops);
        // Only nodes that depend on some `wrt` node pass adjoints on.
        let mut active: HashSet<NodeId> = HashSet::new();
        for &n in &nodes {
            let (a, b) = self.node(n).children();
            if stops.contains(&n) || [a, b].into_iter().flatten().any(|c| active.contains(&c)) {
                active.insert(n);
            }
        }
        let mut adj: HashMap<NodeId, NodeId> = HashMap::new();
        let acc = |adj: &mut HashMap<NodeId, NodeId>, c: NodeId, v: NodeId| {
            if v == zero || !active.contains(&c) {
                return;
            }
            let e = adj.entry(c).or_insert(zero);
            *e = self.add(*e, v);
        };
        for (&r, &w) in roots.iter().zip(weights) {
            acc(&mut adj, r, w);
        }
        for &n in nodes.iter().rev() {
            if stops.contains(&n) {
                continue;
            }
            let Some(&a) = adj.get(&n) else { continue };
            if a == zero {
                continue;
            }
            // Every parent has passed its part on: this is the adjoint's final value.
            self.name_derivative(n, a, &|name| format!("{name}_adj"));
            use Node::*;
            match self.node(n) {
                Const(_) | Var(_) | Sign(_) => {}
                Add(x, y) => {
                    acc(&mut adj, x, a);
                    acc(&mut adj, y, a);
                }
                Sub(x, y) => {
                    acc(&mut adj, x, a);
                    let m = self.neg(a);
                    acc(&mut adj, y, m);
                }
                Mul(x, y) => {
                    if active.contains(&x) {
                        let v = self.mul(a, y);
                        acc(&mut adj, x, v);
                    }
                    if active.contains(&y) {
                        let v = self.mul(a, x);
                        acc(&mut adj, y, v);
                    }
                }
                Div(x, y) => {
                    if active.contains(&x) {
                        let v = self.div(a, y);
                        acc(&mut adj, x, v);
                    }
                    if active.contains(&y) {
                        let an = self.mul(a, n);
                        let v = self.div(an, y);
                        let v = self.neg(v);
                        acc(&mut adj, y, v);
                    }
                }
                Neg(x) => {
                    let v = self.neg(a);
                    acc(&mut adj, x, v);
                }
                Sin(x) => {
                    let c = self.cos(x);
                    let v = self.mul(a, c);
                    acc(&mut adj, x, v);
                }
                Cos(x) => {
                    let s = self.sin(x);
                    let v = self.mul(a, s);
                    let v = self.neg(v);
                    acc(&mut adj, x, v);
                }
                Tan(x) => {
                    let c = self.cos(x);
                    let c2 = self.powi(c, 2);
                    let v = self.div(a, c2);
                    acc(&mut adj, x, v);
                }
                Abs(x) => {
                    let s = self.sign(x);
                    let v = self.mul(a, s);
                    acc(&mut adj, x, v);
                }
                Sqrt(x) => {
                    let two = self.c(2.0);
                    let den = self.mul(two, n);
                    let v = self.div(a, den);
                    acc(&mut adj, x, v);
                }
                Powi(x, k) => {
                    let p = self.powi(x, k - 1);
                    let kc = self.c(k as f64);
                    let kp = self.mul(kc, p);
                    let v = self.mul(a, kp);
                    acc(&mut adj, x, v);
                }
            }
        }
        wrt.iter()
            .map(|w| adj.get(w).copied().unwrap_or(zero))
            .collect()
    }

    /// Names a new derivative node after the node it differentiates (`name_as(name)`), citing
    /// the same equation, unless the node has a name already (hash-consing may return a node
    /// that an equation named).
    fn name_derivative(&self, of: NodeId, derivative: NodeId, name_as: &dyn Fn(&str) -> String) {
        if matches!(self.node(derivative), Node::Const(_) | Node::Var(_)) {
            return;
        }
        let mut g = self.inner.borrow_mut();
        let Some(name) = g.names.get(&of).cloned() else {
            return;
        };
        if g.names.contains_key(&derivative) {
            return;
        }
        g.names.insert(derivative, name_as(&name));
        if let Some(&origin) = g.origins.get(&of) {
            g.origins.insert(derivative, origin);
        }
    }

    /// Forward mode: the tangents of `outputs` along one direction, `seeds` giving the tangent
    /// of each seeded node (`(x, ẋ)`; an intermediate node counts as independent). Tangent
    /// nodes of named expressions are named `{name}_{suffix}` (`tau_surge_dir` for the suffix
    /// `dir`), so a reader sees which sweep a value belongs to.
    ///
    /// ```
    /// use codegen::{Graph, VarKind, evaluate};
    /// let g = Graph::new();
    /// let (x, y) = (g.var("x", VarKind::Runtime), g.var("y", VarKind::Runtime));
    /// let (vx, vy) = (g.var("vx", VarKind::Runtime), g.var("vy", VarKind::Runtime));
    /// let f = x.sin() * &y;
    /// // J v = cos(x) y vx + sin(x) vy
    /// let jv = g.forward(&[f], &[(x.clone(), vx.clone()), (y.clone(), vy.clone())], "v");
    /// let at = [(&x, 0.3), (&y, 2.0), (&vx, 1.5), (&vy, -1.0)];
    /// let want = 0.3f64.cos() * 2.0 * 1.5 - 0.3f64.sin();
    /// assert!((evaluate(&jv, &at)[0] - want).abs() < 1e-15);
    /// ```
    pub fn forward(&self, outputs: &[Sym], seeds: &[(Sym, Sym)], suffix: &str) -> Vec<Sym> {
        let roots: Vec<NodeId> = outputs.iter().map(|o| o.id).collect();
        let seeds: HashMap<NodeId, NodeId> = seeds.iter().map(|(n, t)| (n.id, t.id)).collect();
        let name_as = |name: &str| format!("{name}_{suffix}");
        self.forward_ids(&roots, &seeds, &name_as)
            .into_iter()
            .map(|id| self.sym(id))
            .collect()
    }

    /// Reverse mode: `wᵀ ∂outputs/∂wrt`, one sweep for the adjoint weights `weights` (one per
    /// output); the nodes of `wrt` count as independent (they may be intermediate nodes). The
    /// adjoint of a named expression is named `{name}_adj` (`tau_surge_adj`).
    ///
    /// # Panics
    /// If `weights` and `outputs` differ in length (a generator bug).
    pub fn reverse(&self, outputs: &[Sym], weights: &[Sym], wrt: &[Sym]) -> Vec<Sym> {
        assert_eq!(
            outputs.len(),
            weights.len(),
            "reverse: one weight per output"
        );
        let roots: Vec<NodeId> = outputs.iter().map(|o| o.id).collect();
        let w: Vec<NodeId> = weights.iter().map(|o| o.id).collect();
        let wrt: Vec<NodeId> = wrt.iter().map(|o| o.id).collect();
        self.reverse_ids(&roots, &w, &wrt)
            .into_iter()
            .map(|id| self.sym(id))
            .collect()
    }

    /// Structural dependence: `pattern[i][j]` is whether `outputs[i]` can depend on `inputs[j]`
    /// (a path exists in the graph; folding has already removed what cancels structurally).
    pub fn sparsity(&self, outputs: &[Sym], inputs: &[Sym]) -> Vec<Vec<bool>> {
        let index: HashMap<NodeId, usize> =
            inputs.iter().enumerate().map(|(j, s)| (s.id, j)).collect();
        let stops: HashSet<NodeId> = index.keys().copied().collect();
        let roots: Vec<NodeId> = outputs.iter().map(|o| o.id).collect();
        let mut deps: HashMap<NodeId, Vec<bool>> = HashMap::new();
        for n in self.cone(&roots, &stops) {
            let mut row = vec![false; inputs.len()];
            if let Some(&j) = index.get(&n) {
                row[j] = true;
            } else {
                let (a, b) = self.node(n).children();
                for c in [a, b].into_iter().flatten() {
                    if let Some(d) = deps.get(&c) {
                        for (r, &x) in row.iter_mut().zip(d) {
                            *r |= x;
                        }
                    }
                }
            }
            deps.insert(n, row);
        }
        roots.iter().map(|r| deps[r].clone()).collect()
    }
}

impl SymMatrix {
    /// The Jacobian `∂outputs/∂wrt` by graph-level AD: one forward sweep per column (unit seed
    /// on `wrt[j]`, named `d_{name}_d{wrt}` as [`Sym::diff`] names them) or one reverse sweep
    /// per row (unit weight on `outputs[i]`). Structurally zero entries are the constant zero.
    /// `wrt` may hold intermediate nodes; they count as independent.
    pub fn jacobian_ad(outputs: &[Sym], wrt: &[Sym], mode: Mode) -> Self {
        let Some(g) = outputs.first().map(|o| o.graph().clone()) else {
            return Self::from_vec(0, wrt.len(), Vec::new());
        };
        Self::jacobian_blocked(&g, outputs, wrt, &[], mode)
    }

    /// `∂outputs/∂wrt` along the paths that avoid `blocked` (whose nodes are held fixed).
    fn jacobian_blocked(
        g: &Graph,
        outputs: &[Sym],
        wrt: &[Sym],
        blocked: &[Sym],
        mode: Mode,
    ) -> Self {
        let zero = g.zero_id();
        let one = g.c(1.0);
        let roots: Vec<NodeId> = outputs.iter().map(|o| o.id).collect();
        let mut data = vec![g.constant(0.0); outputs.len() * wrt.len()];
        let cols = wrt.len();
        match mode {
            Mode::Forward => {
                for (j, x) in wrt.iter().enumerate() {
                    let mut seeds: HashMap<NodeId, NodeId> =
                        blocked.iter().map(|b| (b.id, zero)).collect();
                    seeds.insert(x.id, one);
                    let x_name = seed_name(g, x);
                    let name_as = |name: &str| format!("d_{name}_d{x_name}");
                    for (i, t) in g
                        .forward_ids(&roots, &seeds, &name_as)
                        .into_iter()
                        .enumerate()
                    {
                        data[i * cols + j] = g.sym(t);
                    }
                }
            }
            Mode::Reverse => {
                let mut targets: Vec<NodeId> = wrt.iter().map(|w| w.id).collect();
                targets.extend(blocked.iter().map(|b| b.id));
                for i in 0..outputs.len() {
                    let w: Vec<NodeId> = (0..outputs.len())
                        .map(|k| if k == i { one } else { zero })
                        .collect();
                    let adj = g.reverse_ids(&roots, &w, &targets);
                    for j in 0..cols {
                        data[i * cols + j] = g.sym(adj[j]);
                    }
                }
            }
        }
        Self::from_vec(outputs.len(), cols, data)
    }

    /// `∂outputs/∂wrt` preaccumulated through `hubs`: intermediate nodes that carry most of the
    /// dependence on `wrt` (for example relative velocities that every force term uses). With
    /// each hub's total derivative `dz/dx` (itself through the hubs it depends on),
    /// `∂f/∂x = ∂f/∂x|_z + ∂f/∂z · dz/dx`, where `∂f/∂x|_z` follows only the paths that avoid
    /// the hubs. The graph behind the hubs is differentiated once per hub, not once per input,
    /// and a factor `∂f/∂z` that depends on parameters only is precomputed. Equal to
    /// [`SymMatrix::jacobian_ad`] up to the order of operations.
    pub fn jacobian_through(outputs: &[Sym], wrt: &[Sym], hubs: &[Sym], mode: Mode) -> Self {
        let Some(g) = outputs.first().map(|o| o.graph().clone()) else {
            return Self::from_vec(0, wrt.len(), Vec::new());
        };
        let mut hubs: Vec<Sym> = hubs.to_vec();
        hubs.sort_by_key(|h| h.id);
        hubs.dedup_by_key(|h| h.id);
        // Total derivatives of the hubs, in topological order (a hub sees only earlier ones).
        let mut hub_rows: Vec<SymMatrix> = Vec::new();
        for k in 0..hubs.len() {
            let row = Self::chain(&g, &hubs[k..=k], wrt, &hubs[..k], &hub_rows, mode);
            hub_rows.push(row);
        }
        Self::chain(&g, outputs, wrt, &hubs, &hub_rows, mode)
    }

    /// `∂f/∂x|_hubs + Σ_h ∂f/∂h|_hubs · dh/dx` with `hub_rows[h] = dh/dx` (1 × n each).
    fn chain(
        g: &Graph,
        outputs: &[Sym],
        wrt: &[Sym],
        hubs: &[Sym],
        hub_rows: &[SymMatrix],
        mode: Mode,
    ) -> Self {
        let direct = Self::jacobian_blocked(g, outputs, wrt, hubs, mode);
        if hubs.is_empty() {
            return direct;
        }
        // Each hub on its own: the others are held fixed, or a path through two hubs would be
        // counted twice.
        let local = Self::jacobian_blocked(g, outputs, hubs, hubs, mode);
        Self::from_fn(outputs.len(), wrt.len(), |i, j| {
            let mut acc = direct.get(i, j).clone();
            for (h, row) in hub_rows.iter().enumerate() {
                let (a, b) = (local.get(i, h), row.get(0, j));
                if a.is_zero() || b.is_zero() {
                    continue;
                }
                acc = acc + a * b;
            }
            acc
        })
    }
}

/// The name a seed gets in derivative names: the variable's, or the node's preferred name.
fn seed_name(g: &Graph, x: &Sym) -> String {
    match g.node(x.id) {
        Node::Var(v) => g.var_name(v),
        _ => x.name().unwrap_or_else(|| format!("n{}", x.id.0)),
    }
}
