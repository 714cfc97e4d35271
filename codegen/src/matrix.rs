//! Small dense symbolic matrices (row-major), enough for 6×6 rigid-body algebra.
//!
//! Entries that fold to constant zero stay structural zeros, so products of sparse matrices
//! cost only their non-zero terms in the emitted code.

use std::ops::{Add, Mul, Neg, Sub};

use crate::graph::{Graph, Sym};

/// A `rows × cols` matrix of expressions, row-major.
#[derive(Clone, Debug)]
pub struct SymMatrix {
    rows: usize,
    cols: usize,
    data: Vec<Sym>,
}

impl SymMatrix {
    /// From row-major entries.
    ///
    /// # Panics
    /// If `data.len() != rows * cols` (a generator bug).
    pub fn from_vec(rows: usize, cols: usize, data: Vec<Sym>) -> Self {
        assert_eq!(
            data.len(),
            rows * cols,
            "SymMatrix::from_vec: wrong entry count"
        );
        Self { rows, cols, data }
    }

    /// From a function of (row, column).
    pub fn from_fn(rows: usize, cols: usize, mut f: impl FnMut(usize, usize) -> Sym) -> Self {
        let mut data = Vec::with_capacity(rows * cols);
        for i in 0..rows {
            for j in 0..cols {
                data.push(f(i, j));
            }
        }
        Self { rows, cols, data }
    }

    pub fn zeros(g: &Graph, rows: usize, cols: usize) -> Self {
        Self::from_fn(rows, cols, |_, _| g.constant(0.0))
    }

    pub fn identity(g: &Graph, n: usize) -> Self {
        Self::from_fn(n, n, |i, j| g.constant(if i == j { 1.0 } else { 0.0 }))
    }

    /// A column vector.
    pub fn column(entries: Vec<Sym>) -> Self {
        let n = entries.len();
        Self::from_vec(n, 1, entries)
    }

    /// The cross-product matrix `S(a)` of a 3-vector: `S(a) b = a × b`.
    pub fn skew(a: &[Sym]) -> Self {
        assert_eq!(a.len(), 3, "skew needs a 3-vector");
        let g = a[0].graph().clone();
        let z = g.constant(0.0);
        Self::from_vec(
            3,
            3,
            vec![
                z.clone(),
                -&a[2],
                a[1].clone(),
                a[2].clone(),
                z.clone(),
                -&a[0],
                -&a[1],
                a[0].clone(),
                z,
            ],
        )
    }

    /// Assembles a matrix from a grid of blocks (each row of blocks must agree in height, each
    /// column in width).
    pub fn from_blocks(blocks: &[&[&SymMatrix]]) -> Self {
        let heights: Vec<usize> = blocks.iter().map(|row| row[0].rows).collect();
        let widths: Vec<usize> = blocks[0].iter().map(|b| b.cols).collect();
        let rows = heights.iter().sum();
        let cols = widths.iter().sum();
        let mut data = Vec::with_capacity(rows * cols);
        for (bi, brow) in blocks.iter().enumerate() {
            for r in 0..heights[bi] {
                for (bj, block) in brow.iter().enumerate() {
                    assert_eq!(block.rows, heights[bi], "from_blocks: ragged block row");
                    assert_eq!(block.cols, widths[bj], "from_blocks: ragged block column");
                    for c in 0..block.cols {
                        data.push(block.get(r, c).clone());
                    }
                }
            }
        }
        Self { rows, cols, data }
    }

    pub fn rows(&self) -> usize {
        self.rows
    }

    pub fn cols(&self) -> usize {
        self.cols
    }

    pub fn get(&self, i: usize, j: usize) -> &Sym {
        &self.data[i * self.cols + j]
    }

    pub fn set(&mut self, i: usize, j: usize, v: Sym) {
        self.data[i * self.cols + j] = v;
    }

    /// Row-major entries.
    pub fn entries(&self) -> &[Sym] {
        &self.data
    }

    fn graph(&self) -> Graph {
        self.data[0].graph().clone()
    }

    /// The block of `rows × cols` entries starting at `(i, j)`.
    pub fn block(&self, i: usize, j: usize, rows: usize, cols: usize) -> Self {
        Self::from_fn(rows, cols, |r, c| self.get(i + r, j + c).clone())
    }

    pub fn transpose(&self) -> Self {
        Self::from_fn(self.cols, self.rows, |i, j| self.get(j, i).clone())
    }

    pub fn scale(&self, s: &Sym) -> Self {
        Self::from_fn(self.rows, self.cols, |i, j| self.get(i, j) * s)
    }

    /// Entry-wise map.
    pub fn map(&self, mut f: impl FnMut(&Sym) -> Sym) -> Self {
        Self::from_fn(self.rows, self.cols, |i, j| f(self.get(i, j)))
    }

    /// Names every entry `{base}_{i}{j}` (`m_eta_11`; `{base}_{i}` for a column,
    /// `{base}_{i}_{j}` when an index has two digits) and records the caller's line as their equation (see [`Sym::named`]).
    #[track_caller]
    pub fn named(self, base: &str) -> Self {
        let wide = self.rows > 10 || self.cols > 10;
        let mut out = self;
        for i in 0..out.rows {
            for j in 0..out.cols {
                let name = if out.cols == 1 {
                    format!("{base}_{i}")
                } else if wide {
                    format!("{base}_{i}_{j}")
                } else {
                    format!("{base}_{i}{j}")
                };
                let e = out.get(i, j).clone().named(&name);
                out.set(i, j, e);
            }
        }
        out
    }

    /// Entry-wise derivative with respect to a variable.
    pub fn diff(&self, var: &Sym) -> Self {
        self.map(|e| e.diff(var))
    }

    /// Inverse of a symmetric positive-definite matrix by Gauss–Jordan elimination without
    /// pivoting (safe for SPD matrices: every pivot is positive). All work stays symbolic; for a
    /// matrix of parameters it lands in the precompute step.
    pub fn inverse_spd(&self) -> Self {
        assert_eq!(self.rows, self.cols, "inverse of a non-square matrix");
        let n = self.rows;
        let g = self.graph();
        let mut a = self.clone();
        let mut inv = Self::identity(&g, n);
        for k in 0..n {
            let pivot = a.get(k, k).clone();
            let recip = 1.0 / &pivot;
            for j in 0..n {
                let v = a.get(k, j) * &recip;
                a.set(k, j, v);
                let w = inv.get(k, j) * &recip;
                inv.set(k, j, w);
            }
            for i in 0..n {
                if i == k || a.get(i, k).is_zero() {
                    continue;
                }
                let f = a.get(i, k).clone();
                for j in 0..n {
                    let v = a.get(i, j) - &(&f * a.get(k, j));
                    a.set(i, j, v);
                    let w = inv.get(i, j) - &(&f * inv.get(k, j));
                    inv.set(i, j, w);
                }
            }
        }
        inv
    }

    /// The Jacobian of a column of expressions with respect to variables.
    pub fn jacobian(outputs: &[Sym], vars: &[Sym]) -> Self {
        Self::from_fn(outputs.len(), vars.len(), |i, j| outputs[i].diff(&vars[j]))
    }
}

impl Mul<&SymMatrix> for &SymMatrix {
    type Output = SymMatrix;
    fn mul(self, rhs: &SymMatrix) -> SymMatrix {
        assert_eq!(
            self.cols, rhs.rows,
            "matrix product: inner dimensions differ"
        );
        let g = self.graph();
        SymMatrix::from_fn(self.rows, rhs.cols, |i, j| {
            let mut acc = g.constant(0.0);
            for k in 0..self.cols {
                let (a, b) = (self.get(i, k), rhs.get(k, j));
                if a.is_zero() || b.is_zero() {
                    continue;
                }
                acc = acc + a * b;
            }
            acc
        })
    }
}

impl Add<&SymMatrix> for &SymMatrix {
    type Output = SymMatrix;
    fn add(self, rhs: &SymMatrix) -> SymMatrix {
        assert_eq!(
            (self.rows, self.cols),
            (rhs.rows, rhs.cols),
            "matrix sum: shapes differ"
        );
        SymMatrix::from_fn(self.rows, self.cols, |i, j| self.get(i, j) + rhs.get(i, j))
    }
}

impl Sub<&SymMatrix> for &SymMatrix {
    type Output = SymMatrix;
    fn sub(self, rhs: &SymMatrix) -> SymMatrix {
        assert_eq!(
            (self.rows, self.cols),
            (rhs.rows, rhs.cols),
            "matrix difference: shapes differ"
        );
        SymMatrix::from_fn(self.rows, self.cols, |i, j| self.get(i, j) - rhs.get(i, j))
    }
}

impl Neg for &SymMatrix {
    type Output = SymMatrix;
    fn neg(self) -> SymMatrix {
        self.map(|e| -e)
    }
}
