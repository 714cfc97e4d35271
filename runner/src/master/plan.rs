//! What the master does at a communication point: per unit, the value references and value
//! columns of its calls ([`Plan`], one [`Group`] per type), the list of calls a run makes
//! ([`Call`]), and the calls themselves.

use super::Master;
use crate::error::RunnerError;
use crate::unit::{Unit, VarKind};

/// Value references of one type and the value columns they go to or come from, with the
/// buffer of the one get or set call per step (sized when the plan is made, so a step
/// allocates nothing).
#[derive(Debug, Default)]
pub(super) struct Group {
    pub(super) vrs: Vec<u32>,
    pub(super) cols: Vec<usize>,
    /// Real values of the call (Real groups).
    pub(super) reals: Vec<f64>,
    /// Integer and Boolean values of the call (the other groups).
    pub(super) ints: Vec<i32>,
    /// The first column when `cols` are consecutive columns: a Real call then reads from or
    /// writes to the value columns themselves, with no gather or scatter.
    pub(super) run_start: Option<usize>,
}

impl Group {
    pub(super) fn push(&mut self, vr: u32, col: usize) {
        self.vrs.push(vr);
        self.cols.push(col);
    }

    /// Size the call buffers to the value references and note whether the columns are one
    /// consecutive run.
    pub(super) fn size_buffers(&mut self) {
        self.reals = vec![0.0; self.vrs.len()];
        self.ints = vec![0; self.vrs.len()];
        self.run_start = self
            .cols
            .first()
            .copied()
            .filter(|&first| self.cols.iter().enumerate().all(|(k, &c)| c == first + k));
    }
}

#[derive(Debug, Default)]
pub(super) struct Typed {
    pub(super) real: Group,
    /// Integer and Enumeration.
    pub(super) integer: Group,
    pub(super) boolean: Group,
}

impl Typed {
    pub(super) fn size_buffers(&mut self) {
        self.real.size_buffers();
        self.integer.size_buffers();
        self.boolean.size_buffers();
    }

    /// No value reference of any type (the call is skipped).
    #[inline]
    pub(super) fn is_empty(&self) -> bool {
        self.real.vrs.is_empty() && self.integer.vrs.is_empty() && self.boolean.vrs.is_empty()
    }

    pub(super) fn group(&mut self, kind: VarKind) -> Option<&mut Group> {
        match kind {
            VarKind::Real => Some(&mut self.real),
            VarKind::Integer | VarKind::Enumeration => Some(&mut self.integer),
            VarKind::Boolean => Some(&mut self.boolean),
            VarKind::String => None,
        }
    }
}

/// What the master does for one unit, at its position in the execution order.
#[derive(Debug, Default)]
pub(super) struct Plan {
    pub(super) unit: usize,
    /// Outputs read at each communication point, into their value columns.
    pub(super) outputs: Typed,
    /// Inputs fed by units earlier in the order: set before reading this unit's outputs.
    pub(super) forward: Typed,
    /// Inputs fed by this unit or later ones: set after all outputs are read, before
    /// the `doStep`s.
    pub(super) backward: Typed,
}

/// Which of a plan's three call groups a [`Call`] makes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Which {
    Forward,
    Outputs,
    Backward,
}

/// One get or set of a communication point, listed from the plans when a run starts (so the
/// step loop makes only the calls that have values and goes straight to a Real call whose
/// columns are one run).
#[derive(Debug, Clone, Copy)]
pub(super) struct Call {
    pub(super) plan: usize,
    pub(super) unit: usize,
    pub(super) which: Which,
    /// The first value column when the group is Real values only, in consecutive columns.
    pub(super) real_run: Option<usize>,
}

impl Master {
    /// The calls of [`Master::exchange_outputs`] (in execution order, each unit's forward
    /// inputs, then its outputs) and of [`Master::set_backward`], empty groups left out.
    pub(super) fn calls(&self) -> (Vec<Call>, Vec<Call>) {
        let call = |p: usize, which: Which| {
            let plan = &self.plans[p];
            let typed = match which {
                Which::Forward => &plan.forward,
                Which::Outputs => &plan.outputs,
                Which::Backward => &plan.backward,
            };
            let real_only = typed.integer.vrs.is_empty() && typed.boolean.vrs.is_empty();
            (!typed.is_empty()).then_some(Call {
                plan: p,
                unit: plan.unit,
                which,
                real_run: typed.real.run_start.filter(|_| real_only),
            })
        };
        let exchange = (0..self.plans.len())
            .flat_map(|p| [call(p, Which::Forward), call(p, Which::Outputs)])
            .flatten()
            .collect();
        let backward = (0..self.plans.len())
            .filter_map(|p| call(p, Which::Backward))
            .collect();
        (exchange, backward)
    }

    /// Makes `calls` in order (what [`Master::calls`] listed).
    #[inline(always)]
    pub(super) fn make_calls(&mut self, calls: &[Call]) -> Result<(), RunnerError> {
        for c in calls {
            let plan = &mut self.plans[c.plan];
            let u = &self.units[c.unit];
            let typed = match c.which {
                Which::Forward => &mut plan.forward,
                Which::Outputs => &mut plan.outputs,
                Which::Backward => &mut plan.backward,
            };
            match (c.real_run, c.which) {
                (Some(start), Which::Outputs) => {
                    let vrs = &typed.real.vrs;
                    u.get_reals(vrs, &mut self.values[start..start + vrs.len()])?;
                }
                (Some(start), _) => {
                    let vrs = &typed.real.vrs;
                    u.set_reals(vrs, &self.values[start..start + vrs.len()])?;
                }
                (None, Which::Outputs) => get_outputs(u, typed, &mut self.values)?,
                (None, _) => set_inputs(u, typed, &self.values)?,
            }
        }
        Ok(())
    }
}

/// One set call per type: the group's values gathered from their columns into its buffer.
#[inline(always)]
pub(super) fn set_inputs(u: &Unit, g: &mut Typed, values: &[f64]) -> Result<(), RunnerError> {
    let r = &mut g.real;
    if let Some(start) = r.run_start {
        u.set_reals(&r.vrs, &values[start..start + r.vrs.len()])?;
    } else if !r.vrs.is_empty() {
        for (x, &c) in r.reals.iter_mut().zip(&r.cols) {
            *x = values[c];
        }
        u.set_reals(&r.vrs, &r.reals)?;
    }
    let i = &mut g.integer;
    if !i.vrs.is_empty() {
        for (x, &c) in i.ints.iter_mut().zip(&i.cols) {
            *x = values[c] as i32;
        }
        u.set_integers(&i.vrs, &i.ints)?;
    }
    let b = &mut g.boolean;
    if !b.vrs.is_empty() {
        for (x, &c) in b.ints.iter_mut().zip(&b.cols) {
            *x = i32::from(values[c] != 0.0);
        }
        u.set_booleans(&b.vrs, &b.ints)?;
    }
    Ok(())
}

/// One get call per type into the group's buffer, scattered to the value columns.
#[inline(always)]
pub(super) fn get_outputs(u: &Unit, g: &mut Typed, values: &mut [f64]) -> Result<(), RunnerError> {
    let r = &mut g.real;
    if let Some(start) = r.run_start {
        u.get_reals(&r.vrs, &mut values[start..start + r.vrs.len()])?;
    } else if !r.vrs.is_empty() {
        u.get_reals(&r.vrs, &mut r.reals)?;
        for (&c, &v) in r.cols.iter().zip(&r.reals) {
            values[c] = v;
        }
    }
    let i = &mut g.integer;
    if !i.vrs.is_empty() {
        u.get_integers(&i.vrs, &mut i.ints)?;
        for (&c, &v) in i.cols.iter().zip(&i.ints) {
            values[c] = f64::from(v);
        }
    }
    let b = &mut g.boolean;
    if !b.vrs.is_empty() {
        u.get_booleans(&b.vrs, &mut b.ints)?;
        for (&c, &v) in b.cols.iter().zip(&b.ints) {
            values[c] = if v != 0 { 1.0 } else { 0.0 };
        }
    }
    Ok(())
}
