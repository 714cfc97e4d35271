//! A numeric evaluator of the graph: the independent check of the emitted code and of the
//! folding rules.

use std::collections::HashMap;

use crate::graph::{sign, Graph, Node, NodeId, Sym};

/// Evaluates expressions of one graph for given variable values.
///
/// Variables without a value evaluate to NaN, so a forgotten input shows up in every result
/// that depends on it.
pub fn evaluate(outputs: &[Sym], values: &[(&Sym, f64)]) -> Vec<f64> {
    let Some(first) = outputs.first() else {
        return Vec::new();
    };
    let graph: &Graph = first.graph();
    let mut var_values: HashMap<u32, f64> = HashMap::new();
    for (sym, v) in values {
        if let Node::Var(index) = graph.node(sym.id) {
            var_values.insert(index, *v);
        }
    }
    let max = outputs.iter().map(|o| o.id.0).max().unwrap_or(0) as usize;
    let mut vals = vec![f64::NAN; max + 1];
    for i in 0..=max {
        let at = |c: NodeId| vals[c.0 as usize];
        use Node::*;
        vals[i] = match graph.node(NodeId(i as u32)) {
            Const(b) => f64::from_bits(b),
            Var(v) => var_values.get(&v).copied().unwrap_or(f64::NAN),
            Add(a, b) => at(a) + at(b),
            Sub(a, b) => at(a) - at(b),
            Mul(a, b) => at(a) * at(b),
            Div(a, b) => at(a) / at(b),
            Neg(a) => -at(a),
            Sin(a) => at(a).sin(),
            Cos(a) => at(a).cos(),
            Tan(a) => at(a).tan(),
            Abs(a) => at(a).abs(),
            Sign(a) => sign(at(a)),
            Sqrt(a) => at(a).sqrt(),
            Powi(a, n) => at(a).powi(n),
        };
    }
    outputs.iter().map(|o| vals[o.id.0 as usize]).collect()
}
