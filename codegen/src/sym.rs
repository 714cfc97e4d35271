//! Operators and functions on [`Sym`], so physics reads like the equations.

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::graph::{Graph, NodeId, Sym};

impl Sym {
    /// The graph this expression belongs to.
    pub fn graph(&self) -> &Graph {
        &self.graph
    }

    fn lift(&self, v: f64) -> NodeId {
        self.graph.constant(v).id
    }

    fn un(&self, f: impl Fn(&Graph, NodeId) -> NodeId) -> Sym {
        let id = f(&self.graph, self.id);
        self.graph.sym(id)
    }

    pub fn sin(&self) -> Sym {
        self.un(Graph::sin)
    }
    pub fn cos(&self) -> Sym {
        self.un(Graph::cos)
    }
    pub fn tan(&self) -> Sym {
        self.un(Graph::tan)
    }
    pub fn abs(&self) -> Sym {
        self.un(Graph::abs)
    }
    /// −1, 0 or +1.
    pub fn sign(&self) -> Sym {
        self.un(Graph::sign)
    }
    pub fn sqrt(&self) -> Sym {
        self.un(Graph::sqrt)
    }
    pub fn powi(&self, n: i32) -> Sym {
        self.un(|g, a| g.powi(a, n))
    }

    /// Symbolic derivative with respect to a variable (memoised in the graph).
    ///
    /// # Panics
    /// If `var` is not a variable of this graph: a generator bug, reported at build time.
    pub fn diff(&self, var: &Sym) -> Sym {
        let v = match self.graph.node(var.id) {
            crate::graph::Node::Var(v) => v,
            _ => panic!("diff: {var:?} is not a variable"),
        };
        let id = self.graph.diff(self.id, v);
        self.graph.sym(id)
    }

    /// The constant value, if this expression folded to one.
    pub fn as_const(&self) -> Option<f64> {
        self.graph.const_value(self.id)
    }

    /// Whether this expression is the constant zero (a structural zero).
    pub fn is_zero(&self) -> bool {
        self.as_const() == Some(0.0)
    }

    /// Gives the node a preferred name in emitted code (`let nu_r_u = …;` instead of `t17`)
    /// and records the caller's file and line as the equation it comes from (emitted comments
    /// cite it). Returns `self` for chaining. Names are sanitised and made unique by the
    /// emitter; the first name a node gets is kept.
    #[track_caller]
    pub fn named(self, name: &str) -> Sym {
        let origin = std::panic::Location::caller();
        let is_leaf = matches!(
            self.graph.node(self.id),
            crate::graph::Node::Const(_) | crate::graph::Node::Var(_)
        );
        if !is_leaf {
            let mut g = self.graph.inner.borrow_mut();
            if let std::collections::hash_map::Entry::Vacant(e) = g.names.entry(self.id) {
                e.insert(name.to_string());
                g.origins.insert(self.id, origin);
            }
        }
        self
    }

    /// The preferred name of this node, if it has one.
    pub fn name(&self) -> Option<String> {
        self.graph.inner.borrow().names.get(&self.id).cloned()
    }

    /// Infix text of the expression.
    pub fn to_text(&self) -> String {
        self.graph.to_text(self.id)
    }
}

impl PartialEq for Sym {
    /// Structural identity: hash-consing makes equal expressions the same node.
    fn eq(&self, other: &Self) -> bool {
        std::rc::Rc::ptr_eq(&self.graph.inner, &other.graph.inner) && self.id == other.id
    }
}

macro_rules! binary_op {
    ($trait:ident, $method:ident, $graph_fn:ident) => {
        impl $trait<&Sym> for &Sym {
            type Output = Sym;
            fn $method(self, rhs: &Sym) -> Sym {
                let id = self.graph.$graph_fn(self.id, rhs.id);
                self.graph.sym(id)
            }
        }
        impl $trait<Sym> for Sym {
            type Output = Sym;
            fn $method(self, rhs: Sym) -> Sym {
                (&self).$method(&rhs)
            }
        }
        impl $trait<&Sym> for Sym {
            type Output = Sym;
            fn $method(self, rhs: &Sym) -> Sym {
                (&self).$method(rhs)
            }
        }
        impl $trait<Sym> for &Sym {
            type Output = Sym;
            fn $method(self, rhs: Sym) -> Sym {
                self.$method(&rhs)
            }
        }
        impl $trait<f64> for &Sym {
            type Output = Sym;
            fn $method(self, rhs: f64) -> Sym {
                let c = self.lift(rhs);
                let id = self.graph.$graph_fn(self.id, c);
                self.graph.sym(id)
            }
        }
        impl $trait<f64> for Sym {
            type Output = Sym;
            fn $method(self, rhs: f64) -> Sym {
                (&self).$method(rhs)
            }
        }
        impl $trait<&Sym> for f64 {
            type Output = Sym;
            fn $method(self, rhs: &Sym) -> Sym {
                let c = rhs.lift(self);
                let id = rhs.graph.$graph_fn(c, rhs.id);
                rhs.graph.sym(id)
            }
        }
        impl $trait<Sym> for f64 {
            type Output = Sym;
            fn $method(self, rhs: Sym) -> Sym {
                self.$method(&rhs)
            }
        }
    };
}

binary_op!(Add, add, add);
binary_op!(Sub, sub, sub);
binary_op!(Mul, mul, mul);
binary_op!(Div, div, div);

impl Neg for &Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        self.un(Graph::neg)
    }
}

impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        -&self
    }
}
