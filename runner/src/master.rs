//! The fixed-step master, Gauss–Seidel or Jacobi (see the crate docs for the schemes); the
//! connections it is given are [`crate::connect`]'s.

use std::collections::HashMap;
use std::fmt;
use std::path::Path;
use std::time::{Duration, Instant};

use crate::connect::Connection;
use crate::csv::CsvWriter;
use crate::error::RunnerError;
use crate::unit::{Causality, Unit, UnitState, VarKind};
use crate::warm::{self, WarmStarts};

mod plan;

use plan::{get_outputs, set_inputs, Group, Plan};

/// Receives the recorded values: the time and one value per [`Master::columns`] entry.
pub trait Recorder {
    fn record(&mut self, t: f64, values: &[f64]) -> Result<(), RunnerError>;

    /// The columns this recorder was made for, if it knows them: [`Master::run`] refuses to
    /// start when they are not [`Master::columns`] (a recorder made before a
    /// [`Master::record`] selection would otherwise file values under the wrong names).
    fn columns(&self) -> Option<&[String]> {
        None
    }
}

impl<F: FnMut(f64, &[f64])> Recorder for F {
    fn record(&mut self, t: f64, values: &[f64]) -> Result<(), RunnerError> {
        self(t, values);
        Ok(())
    }
}

/// An in-memory recording.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectory {
    pub columns: Vec<String>,
    pub time: Vec<f64>,
    pub rows: Vec<Vec<f64>>,
}

impl Trajectory {
    pub fn new(columns: Vec<String>) -> Trajectory {
        Trajectory {
            columns,
            ..Trajectory::default()
        }
    }

    /// The samples of one column (`unit.var`).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        self.rows.iter().map(|r| r.get(i).copied()).collect()
    }
}

impl Recorder for Trajectory {
    fn record(&mut self, t: f64, values: &[f64]) -> Result<(), RunnerError> {
        self.time.push(t);
        self.rows.push(values.to_vec());
        Ok(())
    }

    fn columns(&self) -> Option<&[String]> {
        Some(&self.columns)
    }
}

/// What a run did and what it cost.
#[derive(Debug, Clone)]
pub struct RunSummary {
    /// Communication steps (`doStep` calls per unit).
    pub steps: usize,
    pub start: f64,
    pub stop: f64,
    pub step: f64,
    /// Execution order (instance names).
    pub order: Vec<String>,
    pub coupling: Coupling,
    /// Setup and initialization of all units.
    pub init_wall: Duration,
    /// The stepping loop (output exchange, recording, `doStep`s).
    pub wall: Duration,
    /// Simulated seconds per wall-clock second of the stepping loop.
    pub realtime_factor: f64,
    /// Wall time of one master step (the loop's wall time over `steps`).
    pub step_cost: Duration,
    /// Ordering warnings (algebraic loops, explicit orders against dependencies).
    pub warnings: Vec<String>,
}

impl fmt::Display for RunSummary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "order:           {}", self.order.join(" -> "))?;
        writeln!(f, "coupling:        {}", self.coupling.name())?;
        writeln!(
            f,
            "steps:           {} (t = {} .. {}, h = {})",
            self.steps, self.start, self.stop, self.step
        )?;
        writeln!(
            f,
            "initialization:  {:.3} ms",
            self.init_wall.as_secs_f64() * 1e3
        )?;
        writeln!(f, "wall time:       {:.3} s", self.wall.as_secs_f64())?;
        writeln!(f, "realtime factor: {:.1}", self.realtime_factor)?;
        write!(
            f,
            "per master step: {:.2} µs",
            self.step_cost.as_secs_f64() * 1e6
        )?;
        for w in &self.warnings {
            write!(f, "\nwarning: {w}")?;
        }
        Ok(())
    }
}

/// A connection resolved to unit and variable indices.
#[derive(Debug, Clone, Copy)]
struct Resolved {
    /// Index into the connection list.
    conn: usize,
    from: usize,
    from_vr: u32,
    to: usize,
    to_vr: u32,
    kind: VarKind,
    feedthrough: bool,
}

/// An output the master reads: its unit (index into the unit list), value reference and type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Output {
    unit: usize,
    vr: u32,
    kind: VarKind,
}

/// How the inputs of a communication step are taken from the outputs (the crate docs give both
/// schemes step by step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Coupling {
    /// In execution order, a unit's inputs from earlier units are set before its outputs are
    /// read: a feed-through unit sees its sources' outputs of the same communication point.
    #[default]
    GaussSeidel,
    /// Every unit's outputs are read before any input is set: every input holds its source's
    /// output of the communication point, computed with that source's inputs of the point
    /// before (what masters that step their units in parallel do, libcosim and Ecos among
    /// them).
    Jacobi,
}

impl Coupling {
    /// The name `cosim --coupling` takes: `gauss-seidel` or `jacobi`.
    pub fn name(self) -> &'static str {
        match self {
            Coupling::GaussSeidel => "gauss-seidel",
            Coupling::Jacobi => "jacobi",
        }
    }
}

impl std::str::FromStr for Coupling {
    type Err = RunnerError;

    fn from_str(s: &str) -> Result<Coupling, RunnerError> {
        [Coupling::GaussSeidel, Coupling::Jacobi]
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                RunnerError::InvalidArgument(format!(
                    "unknown coupling '{s}' (gauss-seidel or jacobi)"
                ))
            })
    }
}

/// The fixed-step co-simulation master over a set of units (Gauss–Seidel unless
/// [`Master::set_coupling`] says Jacobi).
pub struct Master {
    units: Vec<Unit>,
    connections: Vec<Connection>,
    resolved: Vec<Resolved>,
    order: Vec<usize>,
    /// The recorded columns (`unit.var`).
    columns: Vec<String>,
    plans: Vec<Plan>,
    warnings: Vec<String>,
    /// One value per output read, a block per unit (see [`Master::plan`]).
    values: Vec<f64>,
    /// Where each column's value is in `values`.
    recorded: Group,
    coupling: Coupling,
    /// Inputs no unit feeds, set from a function of time at every communication point.
    driven: Vec<Driven>,
    ran: bool,
    warm: Option<WarmStarts>,
}

/// A function of time (s) that gives an input's value at each communication point.
pub type InputSignal = Box<dyn Fn(f64) -> f64 + Send + Sync>;

/// One unit's driven Real inputs: their value references, signals and a buffer for the values.
struct Driven {
    unit: usize,
    vrs: Vec<u32>,
    names: Vec<String>,
    signals: Vec<InputSignal>,
    values: Vec<f64>,
}

impl fmt::Debug for Master {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Master")
            .field("units", &self.units)
            .field("connections", &self.connections)
            .field("order", &self.order())
            .field("columns", &self.columns)
            .field("coupling", &self.coupling)
            .field("warnings", &self.warnings)
            .field(
                "driven",
                &self
                    .driven
                    .iter()
                    .map(|d| (self.units[d.unit].name(), &d.names))
                    .collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Master {
    /// Wires the units and orders them from the FMUs' declared output dependencies: a
    /// unit comes after every unit that feeds one of its direct-feedthrough inputs. An
    /// algebraic loop (or undeclared dependencies, which count as "all inputs") is broken
    /// at the unit that comes first in `units`, with a warning (see [`Master::warnings`]).
    /// Every numeric output is recorded until [`Master::record`] selects some.
    pub fn new(units: Vec<Unit>, connections: Vec<Connection>) -> Result<Master, RunnerError> {
        Master::build(units, connections, None)
    }

    /// Like [`Master::new`] with an explicit execution order (every instance name once).
    /// Connections into direct-feedthrough inputs from later units produce warnings.
    pub fn with_order(
        units: Vec<Unit>,
        connections: Vec<Connection>,
        order: &[&str],
    ) -> Result<Master, RunnerError> {
        let mut idx = Vec::with_capacity(order.len());
        for name in order {
            let i = units
                .iter()
                .position(|u| u.name() == *name)
                .ok_or_else(|| RunnerError::UnitNotFound {
                    name: (*name).to_owned(),
                })?;
            if idx.contains(&i) {
                return Err(RunnerError::InvalidArgument(format!(
                    "unit '{name}' appears twice in the order"
                )));
            }
            idx.push(i);
        }
        if idx.len() != units.len() {
            return Err(RunnerError::InvalidArgument(format!(
                "the order names {} of {} units",
                idx.len(),
                units.len()
            )));
        }
        Master::build(units, connections, Some(idx))
    }

    fn build(
        units: Vec<Unit>,
        connections: Vec<Connection>,
        order: Option<Vec<usize>>,
    ) -> Result<Master, RunnerError> {
        for (i, u) in units.iter().enumerate() {
            if units.iter().take(i).any(|o| o.name() == u.name()) {
                return Err(RunnerError::InvalidArgument(format!(
                    "two units are named '{}'",
                    u.name()
                )));
            }
        }
        let resolved = resolve(&units, &connections)?;
        let mut warnings = Vec::new();
        let order = match order {
            Some(order) => order,
            None => dependency_order(&units, &resolved, &mut warnings),
        };
        let mut master = Master {
            units,
            connections,
            resolved,
            order,
            columns: Vec::new(),
            plans: Vec::new(),
            warnings,
            values: Vec::new(),
            recorded: Group::default(),
            coupling: Coupling::GaussSeidel,
            driven: Vec::new(),
            ran: false,
            warm: None,
        };
        master.warnings.extend(master.feedthrough_warnings());
        master.record_all();
        Ok(master)
    }

    /// Drives the Real input `unit.input`, which no connection feeds, with `signal`: at every
    /// communication point `t_k`, before the units' outputs are read (and once at the start
    /// time in initialization mode), the input is set to `signal(t_k)` and held over the step,
    /// as a connected input holds its source's value. For a time-varying environment (the
    /// ocean current of a mission) that no unit computes. Refused: an unknown unit or
    /// variable, one that is not a Real input, one a connection feeds or already driven, and
    /// a master that has run. A signal value the unit refuses (a NaN) fails the run.
    pub fn drive(
        &mut self,
        unit: &str,
        input: &str,
        signal: impl Fn(f64) -> f64 + Send + Sync + 'static,
    ) -> Result<(), RunnerError> {
        if self.ran {
            return Err(RunnerError::State {
                unit: unit.to_owned(),
                message: "cannot drive an input of a master that has run".into(),
            });
        }
        let ui = self
            .units
            .iter()
            .position(|u| u.name() == unit)
            .ok_or_else(|| RunnerError::UnitNotFound {
                name: unit.to_owned(),
            })?;
        let var = self.units[ui].variable(input)?;
        if var.causality != Causality::Input || var.kind != VarKind::Real {
            return Err(RunnerError::InvalidArgument(format!(
                "{unit}.{input} is a {:?} {:?}, not a Real input: only those can be driven",
                var.kind, var.causality
            )));
        }
        let vr = var.value_reference;
        if self.resolved.iter().any(|r| r.to == ui && r.to_vr == vr) {
            return Err(RunnerError::InvalidArgument(format!(
                "{unit}.{input} is fed by a connection and cannot be driven too"
            )));
        }
        let group = match self.driven.iter().position(|d| d.unit == ui) {
            Some(i) => &mut self.driven[i],
            None => {
                self.driven.push(Driven {
                    unit: ui,
                    vrs: Vec::new(),
                    names: Vec::new(),
                    signals: Vec::new(),
                    values: Vec::new(),
                });
                self.driven.last_mut().expect("just pushed")
            }
        };
        if group.vrs.contains(&vr) {
            return Err(RunnerError::InvalidArgument(format!(
                "{unit}.{input} is driven already"
            )));
        }
        group.vrs.push(vr);
        group.names.push(input.to_owned());
        group.signals.push(Box::new(signal));
        group.values.push(0.0);
        Ok(())
    }

    /// Sets every driven input to its signal's value at `t`.
    fn set_driven(&mut self, t: f64) -> Result<(), RunnerError> {
        for d in &mut self.driven {
            for (value, signal) in d.values.iter_mut().zip(&d.signals) {
                *value = signal(t);
            }
            self.units[d.unit].set_reals(&d.vrs, &d.values)?;
        }
        Ok(())
    }

    /// Records every numeric output of every unit (units in the order given to the
    /// constructor, each in model-description order): the default.
    pub fn record_all(&mut self) {
        let mut recorded = Vec::new();
        for (ui, u) in self.units.iter().enumerate() {
            for o in u.outputs().filter(|o| o.kind.is_numeric()) {
                let name = format!("{}.{}", u.name(), o.name);
                let output = Output {
                    unit: ui,
                    vr: o.value_reference,
                    kind: o.kind,
                };
                recorded.push((name, output));
            }
        }
        self.plan(recorded);
    }

    /// Records only these columns, `unit.var` for numeric outputs, in this order (an empty
    /// selection records nothing). At each communication point the master then reads just
    /// these outputs and those connected to an input, so a caller that needs a few columns
    /// does not pay for every output of every unit; connected values flow as before and the
    /// recorded values are those of [`Master::record_all`], bit for bit. An unknown unit or
    /// variable, a variable that is not an output, a String output or a column named twice
    /// is an error, and the previous selection stays.
    pub fn record<S: AsRef<str>>(&mut self, columns: &[S]) -> Result<(), RunnerError> {
        if self.ran {
            return Err(RunnerError::State {
                unit: self.order().join(","),
                message: "this master has already run; choose the recorded columns before".into(),
            });
        }
        let mut recorded: Vec<(String, Output)> = Vec::with_capacity(columns.len());
        for column in columns {
            let column = column.as_ref();
            let output = self.output_named(column)?;
            if recorded.iter().any(|(name, _)| name == column) {
                return Err(RunnerError::InvalidArgument(format!(
                    "column '{column}' is recorded twice"
                )));
            }
            recorded.push((column.to_owned(), output));
        }
        self.plan(recorded);
        Ok(())
    }

    /// Chooses the coupling scheme (Gauss–Seidel by default); the recorded columns stay. The
    /// execution order is kept: under Jacobi it is only the order of the calls.
    pub fn set_coupling(&mut self, coupling: Coupling) -> Result<(), RunnerError> {
        if self.ran {
            return Err(RunnerError::State {
                unit: self.order().join(","),
                message: "this master has already run; choose the coupling before".into(),
            });
        }
        let mut recorded = Vec::with_capacity(self.columns.len());
        for column in &self.columns {
            recorded.push((column.clone(), self.output_named(column)?));
        }
        self.coupling = coupling;
        self.plan(recorded);
        Ok(())
    }

    /// Warm starts from `store` ([`WarmStarts`]; Gauss–Seidel only): in [`Master::run`], a unit
    /// whose inputs are all fed by earlier units is restored from a state in `store` saved
    /// after an initialization with the same start values, experiment and inputs (instead of
    /// `fmi2ExitInitializationMode` and the unit's own work in it), or, when there is none, is
    /// initialized and its state is added. The results are the same either way.
    pub fn set_warm_starts(&mut self, store: WarmStarts) {
        self.warm = Some(store);
    }

    /// The coupling scheme of [`Master::run`].
    pub fn coupling(&self) -> Coupling {
        self.coupling
    }

    /// The numeric output a column name (`unit.var`) stands for. A unit name may contain
    /// dots, so every unit whose name and a dot begin the column is tried.
    fn output_named(&self, column: &str) -> Result<Output, RunnerError> {
        let mut unit_found = None;
        for (ui, u) in self.units.iter().enumerate() {
            let Some(var) = column
                .strip_prefix(u.name())
                .and_then(|rest| rest.strip_prefix('.'))
            else {
                continue;
            };
            let Ok(v) = u.variable(var) else {
                unit_found.get_or_insert((ui, var));
                continue;
            };
            if v.causality != Causality::Output {
                return Err(RunnerError::InvalidArgument(format!(
                    "cannot record '{column}': it is {:?}, not an output",
                    v.causality
                )));
            }
            if !v.kind.is_numeric() {
                return Err(RunnerError::InvalidArgument(format!(
                    "cannot record '{column}': String outputs are not recorded"
                )));
            }
            return Ok(Output {
                unit: ui,
                vr: v.value_reference,
                kind: v.kind,
            });
        }
        Err(match unit_found {
            Some((ui, var)) => RunnerError::VariableNotFound {
                unit: self.units[ui].name().to_owned(),
                name: var.to_owned(),
            },
            None => match column.split_once('.') {
                Some((unit, _)) => RunnerError::UnitNotFound {
                    name: unit.to_owned(),
                },
                None => RunnerError::InvalidArgument(format!(
                    "cannot record '{column}': a column is UNIT.VARIABLE"
                )),
            },
        })
    }

    /// Lays out the values and what each unit reads and is given at each communication
    /// point. Each unit's outputs are one block (units in the constructor's order): first
    /// those feeding an input, in connection order, then the other recorded ones, in column
    /// order if the recorded values are then one run, else in value-reference order. So a unit's outputs are read, and a unit's inputs fed by one other unit are set,
    /// as one run of values (no gather or scatter) whenever the types allow, and the recorded
    /// values are gathered once per point (or are a run themselves, as when every output is
    /// recorded).
    fn plan(&mut self, recorded: Vec<(String, Output)>) {
        let mut blocks: Vec<Vec<Output>> = vec![Vec::new(); self.units.len()];
        let connected = self.resolved.iter().map(|r| Output {
            unit: r.from,
            vr: r.from_vr,
            kind: r.kind,
        });
        for o in connected {
            let block = &mut blocks[o.unit];
            if !block.iter().any(|b| b.vr == o.vr && b.kind == o.kind) {
                block.push(o);
            }
        }
        let fed: Vec<usize> = blocks.iter().map(Vec::len).collect();
        for (_, o) in &recorded {
            let block = &mut blocks[o.unit];
            if !block.iter().any(|b| b.vr == o.vr && b.kind == o.kind) {
                block.push(*o);
            }
        }
        // Keyed by the type too: FMI 2 numbers value references per type.
        let slots = |blocks: &[Vec<Output>]| -> HashMap<(usize, u32, VarKind), usize> {
            let outputs = blocks.iter().flatten();
            outputs
                .enumerate()
                .map(|(slot, o)| ((o.unit, o.vr, o.kind), slot))
                .collect()
        };
        let mut slot_of = slots(&blocks);
        let recorded_slots: Vec<usize> = recorded
            .iter()
            .map(|(_, o)| slot_of[&(o.unit, o.vr, o.kind)])
            .collect();
        let recorded_run = match recorded_slots.first() {
            Some(&first) => recorded_slots
                .iter()
                .enumerate()
                .all(|(k, &slot)| slot == first + k),
            None => true,
        };
        // Unless the recorded values are one run as laid out (as when every output is
        // recorded), the recorded ones in value-reference order: a unit that keeps its outputs
        // in value-reference order then reads them in fewer stretches (the recording gathers
        // them in column order all the same).
        if !recorded_run {
            for (block, &fed) in blocks.iter_mut().zip(&fed) {
                block[fed..].sort_by_key(|o| o.vr);
            }
            slot_of = slots(&blocks);
        }
        let n_values = slot_of.len();
        let mut columns = Vec::with_capacity(recorded.len());
        let mut record = Group::default();
        for (name, o) in recorded {
            columns.push(name);
            record.push(o.vr, slot_of[&(o.unit, o.vr, o.kind)]);
        }
        record.size_buffers();
        let position = self.positions();
        let mut plans = Vec::with_capacity(self.order.len());
        for &ui in &self.order {
            let mut plan = Plan {
                unit: ui,
                ..Plan::default()
            };
            for o in &blocks[ui] {
                if let Some(g) = plan.outputs.group(o.kind) {
                    g.push(o.vr, slot_of[&(ui, o.vr, o.kind)]);
                }
            }
            for r in self.resolved.iter().filter(|r| r.to == ui) {
                // Jacobi: no input is set before the outputs of its point are read.
                let typed =
                    if self.coupling == Coupling::GaussSeidel && position[r.from] < position[ui] {
                        &mut plan.forward
                    } else {
                        &mut plan.backward
                    };
                if let Some(g) = typed.group(r.kind) {
                    g.push(r.to_vr, slot_of[&(r.from, r.from_vr, r.kind)]);
                }
            }
            plan.outputs.size_buffers();
            plan.forward.size_buffers();
            plan.backward.size_buffers();
            plans.push(plan);
        }
        self.values = vec![0.0; n_values];
        self.columns = columns;
        self.recorded = record;
        self.plans = plans;
    }

    /// The recorded values at this point, in column order.
    #[inline]
    fn record_values(&mut self) -> &[f64] {
        let r = &mut self.recorded;
        match r.run_start {
            Some(start) => &self.values[start..start + r.cols.len()],
            None => {
                for (x, &c) in r.reals.iter_mut().zip(&r.cols) {
                    *x = self.values[c];
                }
                &r.reals
            }
        }
    }

    /// Each unit's place in the execution order (indexed like the unit list).
    fn positions(&self) -> Vec<usize> {
        let mut position = vec![0; self.units.len()];
        for (p, &u) in self.order.iter().enumerate() {
            position[u] = p;
        }
        position
    }

    /// Connections into a direct-feedthrough input from a unit that does not come before it.
    fn feedthrough_warnings(&self) -> Vec<String> {
        let position = self.positions();
        let mut warnings = Vec::new();
        for &ui in &self.order {
            let u = &self.units[ui];
            for r in self.resolved.iter().filter(|r| r.to == ui) {
                if position[r.from] >= position[ui] && r.feedthrough {
                    warnings.push(format!(
                        "connection {} feeds a direct-feedthrough input of '{}' but does not come before it: \
                         '{}' reads its outputs with that input from the previous communication point",
                        self.connections[r.conn],
                        u.name(),
                        u.name()
                    ));
                }
            }
        }
        warnings
    }

    pub fn units(&self) -> &[Unit] {
        &self.units
    }

    pub fn unit(&self, name: &str) -> Result<&Unit, RunnerError> {
        self.units
            .iter()
            .find(|u| u.name() == name)
            .ok_or_else(|| RunnerError::UnitNotFound {
                name: name.to_owned(),
            })
    }

    pub fn into_units(self) -> Vec<Unit> {
        self.units
    }

    pub fn connections(&self) -> &[Connection] {
        &self.connections
    }

    /// The execution order (instance names).
    pub fn order(&self) -> Vec<&str> {
        self.order.iter().map(|&i| self.units[i].name()).collect()
    }

    /// The recorded columns, `unit.var`: every numeric output of every unit (units in the
    /// order given to the constructor), or the [`Master::record`] selection. The time is not
    /// a column.
    pub fn columns(&self) -> &[String] {
        &self.columns
    }

    /// An empty in-memory recording with [`Master::columns`].
    pub fn trajectory(&self) -> Trajectory {
        Trajectory::new(self.columns.clone())
    }

    /// Ordering warnings found while wiring.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Runs from `start` to `stop` with communication step `step`, recording
    /// [`Master::columns`] at every communication point including both ends (`steps + 1`
    /// records), then terminates the units. A master runs once. A recorder that names its
    /// columns ([`Recorder::columns`]) must name these.
    pub fn run<R: Recorder + ?Sized>(
        &mut self,
        start: f64,
        stop: f64,
        step: f64,
        recorder: &mut R,
    ) -> Result<RunSummary, RunnerError> {
        let steps = step_count(start, stop, step)?;
        if self.ran {
            return Err(RunnerError::State {
                unit: self.order().join(","),
                message: "this master has already run; load the units again".into(),
            });
        }
        if let Some(columns) = recorder.columns() {
            if columns != self.columns.as_slice() {
                return Err(RunnerError::InvalidArgument(format!(
                    "the recorder was made for the columns [{}], the master records [{}]",
                    columns.join(", "),
                    self.columns.join(", ")
                )));
            }
        }
        for u in &self.units {
            if u.state() != UnitState::Instantiated {
                return Err(RunnerError::State {
                    unit: u.name().to_owned(),
                    message: format!("cannot run: the unit is {:?}", u.state()),
                });
            }
        }
        self.ran = true;

        let init_start = Instant::now();
        for &ui in &self.order {
            let u = &mut self.units[ui];
            u.setup_experiment(start, Some(stop))?;
            u.enter_initialization()?;
        }
        // Gauss–Seidel: one pass in initialization mode, so that inputs computed from other
        // units' initial outputs are in place when initialization ends. Jacobi: as many
        // passes as units, which carries a value along any chain of feed-through units, so
        // both schemes start from the same consistent point (libcosim and Ecos iterate so).
        let passes = match self.coupling {
            Coupling::GaussSeidel => 1,
            Coupling::Jacobi => self.units.len(),
        };
        self.set_driven(start)?;
        let warm = match self.coupling {
            Coupling::GaussSeidel => self.warm.clone(),
            Coupling::Jacobi => None,
        };
        let mut to_store = Vec::new();
        if let Some(store) = &warm {
            self.warm_initialization_pass(store, start, stop, &mut to_store)?;
            self.set_backward()?;
        } else {
            for _ in 0..passes {
                self.exchange_outputs()?;
                self.set_backward()?;
            }
        }
        for &ui in &self.order {
            // A unit restored from a warm start is initialized already.
            if self.units[ui].state() == UnitState::InitializationMode {
                self.units[ui].exit_initialization()?;
            }
        }
        if let Some(store) = &warm {
            for (ui, key) in to_store {
                store.insert(key, self.units[ui].save_state()?);
            }
        }
        let init_wall = init_start.elapsed();

        // The step loop's calls, in the order of `exchange_outputs` and `set_backward`.
        let (exchange, backward) = self.calls();
        let stepped: Vec<usize> = self.plans.iter().map(|p| p.unit).collect();
        let loop_start = Instant::now();
        for k in 0..=steps {
            let t = if k == steps {
                stop
            } else {
                start + k as f64 * step
            };
            if !self.driven.is_empty() {
                self.set_driven(t)?;
            }
            self.make_calls(&exchange)?;
            recorder.record(t, self.record_values())?;
            if k == steps {
                break;
            }
            self.make_calls(&backward)?;
            for &ui in &stepped {
                self.units[ui].step(t, step)?;
            }
        }
        let wall = loop_start.elapsed();

        for &ui in &self.order {
            self.units[ui].terminate()?;
        }

        let secs = wall.as_secs_f64();
        Ok(RunSummary {
            steps,
            start,
            stop,
            step,
            order: self.order().iter().map(|s| s.to_string()).collect(),
            coupling: self.coupling,
            init_wall,
            wall,
            realtime_factor: if secs > 0.0 {
                (stop - start) / secs
            } else {
                f64::INFINITY
            },
            step_cost: if steps > 0 {
                wall / u32::try_from(steps).unwrap_or(u32::MAX)
            } else {
                Duration::ZERO
            },
            warnings: self.warnings.clone(),
        })
    }

    /// [`Master::run`] into a CSV file with a `time` column and [`Master::columns`].
    pub fn run_to_csv(
        &mut self,
        start: f64,
        stop: f64,
        step: f64,
        path: &Path,
    ) -> Result<RunSummary, RunnerError> {
        let mut csv = CsvWriter::create(path, &self.columns)?;
        let summary = self.run(start, stop, step, &mut csv)?;
        csv.finish()?;
        Ok(summary)
    }

    /// In execution order: set the unit's forward inputs, then read its outputs.
    fn exchange_outputs(&mut self) -> Result<(), RunnerError> {
        for plan in &mut self.plans {
            let u = &self.units[plan.unit];
            if !plan.forward.is_empty() {
                set_inputs(u, &mut plan.forward, &self.values)?;
            }
            if !plan.outputs.is_empty() {
                get_outputs(u, &mut plan.outputs, &mut self.values)?;
            }
        }
        Ok(())
    }

    /// The Gauss–Seidel initialization pass with warm starts: a unit whose inputs are all set
    /// before its outputs are read (no backward inputs) is restored from `store` when a state
    /// has its key (its start values, the experiment, these inputs), else noted in `to_store`
    /// to be saved once initialized.
    fn warm_initialization_pass(
        &mut self,
        store: &WarmStarts,
        start: f64,
        stop: f64,
        to_store: &mut Vec<(usize, Vec<u8>)>,
    ) -> Result<(), RunnerError> {
        for plan in &mut self.plans {
            let u = &mut self.units[plan.unit];
            if !plan.forward.is_empty() {
                set_inputs(u, &mut plan.forward, &self.values)?;
            }
            if plan.backward.is_empty() {
                let f = &plan.forward;
                let inputs = [&f.real, &f.integer, &f.boolean]
                    .into_iter()
                    .flat_map(|g| g.cols.iter().map(|&c| self.values[c]));
                let key = warm::key(u, start, stop, inputs);
                match store.get(&key) {
                    Some(saved) => u.restore_state(&saved)?,
                    None if !store.is_full() => to_store.push((plan.unit, key)),
                    None => {}
                }
            }
            if !plan.outputs.is_empty() {
                get_outputs(u, &mut plan.outputs, &mut self.values)?;
            }
        }
        Ok(())
    }

    /// Set every unit's backward inputs from the values of this communication point.
    fn set_backward(&mut self) -> Result<(), RunnerError> {
        for plan in self.plans.iter_mut().filter(|p| !p.backward.is_empty()) {
            set_inputs(&self.units[plan.unit], &mut plan.backward, &self.values)?;
        }
        Ok(())
    }
}

/// The number of steps of `step` from `start` to `stop`; `stop - start` must be a whole
/// number of steps (to 1e-6 of a step).
pub(crate) fn step_count(start: f64, stop: f64, step: f64) -> Result<usize, RunnerError> {
    if !(start.is_finite() && stop.is_finite() && step.is_finite()) {
        return Err(RunnerError::InvalidArgument(
            "start, stop and step must be finite".into(),
        ));
    }
    if step <= 0.0 {
        return Err(RunnerError::InvalidArgument(format!(
            "the step must be positive (got {step})"
        )));
    }
    if stop < start {
        return Err(RunnerError::InvalidArgument(format!(
            "stop ({stop}) is before start ({start})"
        )));
    }
    let n = ((stop - start) / step).round();
    if n > 1e12 {
        return Err(RunnerError::InvalidArgument(format!(
            "{n} steps are too many"
        )));
    }
    if ((start + n * step) - stop).abs() > 1e-6 * step {
        return Err(RunnerError::InvalidArgument(format!(
            "stop - start = {} is not a whole number of steps of {step}",
            stop - start
        )));
    }
    Ok(n as usize)
}

fn resolve(units: &[Unit], connections: &[Connection]) -> Result<Vec<Resolved>, RunnerError> {
    let find = |name: &str| {
        units
            .iter()
            .position(|u| u.name() == name)
            .ok_or_else(|| RunnerError::UnitNotFound {
                name: name.to_owned(),
            })
    };
    let mut out: Vec<Resolved> = Vec::with_capacity(connections.len());
    let mut fed: HashMap<(usize, String), &Connection> = HashMap::new();
    for (conn, c) in connections.iter().enumerate() {
        let from = find(&c.from_unit)?;
        let to = find(&c.to_unit)?;
        let src = units[from].variable(&c.from_var)?;
        let dst = units[to].variable(&c.to_var)?;
        if src.causality != Causality::Output {
            return Err(RunnerError::Connection(format!(
                "{c}: '{}.{}' is not an output (it is {:?})",
                c.from_unit, c.from_var, src.causality
            )));
        }
        if dst.causality != Causality::Input {
            return Err(RunnerError::Connection(format!(
                "{c}: '{}.{}' is not an input (it is {:?})",
                c.to_unit, c.to_var, dst.causality
            )));
        }
        if src.kind != dst.kind {
            return Err(RunnerError::TypeMismatch {
                unit: c.to_unit.clone(),
                name: c.to_var.clone(),
                expected: src.kind,
                actual: dst.kind,
            });
        }
        if !src.kind.is_numeric() {
            return Err(RunnerError::Connection(format!(
                "{c}: String connections are not supported"
            )));
        }
        if let Some(previous) = fed.insert((to, c.to_var.clone()), c) {
            return Err(RunnerError::Connection(format!(
                "input '{}.{}' is fed twice ({previous} and {c})",
                c.to_unit, c.to_var
            )));
        }
        out.push(Resolved {
            conn,
            from,
            from_vr: src.value_reference,
            to,
            to_vr: dst.value_reference,
            kind: dst.kind,
            feedthrough: units[to].has_direct_feedthrough(&c.to_var),
        });
    }
    Ok(out)
}

/// Kahn's algorithm over "`a` feeds a direct-feedthrough input of `b`" edges, taking the
/// ready unit that comes first in `units`; a cycle is broken at its first unit in
/// `units`, with a warning.
fn dependency_order(
    units: &[Unit],
    resolved: &[Resolved],
    warnings: &mut Vec<String>,
) -> Vec<usize> {
    let n = units.len();
    let mut preds: Vec<Vec<usize>> = vec![Vec::new(); n];
    for r in resolved.iter().filter(|r| r.feedthrough && r.from != r.to) {
        if !preds[r.to].contains(&r.from) {
            preds[r.to].push(r.from);
        }
    }
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    while order.len() < n {
        let ready = (0..n).find(|&u| !placed[u] && preds[u].iter().all(|&p| placed[p]));
        let next = match ready {
            Some(u) => u,
            None => {
                let remaining: Vec<&str> = (0..n)
                    .filter(|&u| !placed[u])
                    .map(|u| units[u].name())
                    .collect();
                let first = (0..n).find(|&u| !placed[u]).unwrap_or(0);
                warnings.push(format!(
                    "algebraic loop (or undeclared output dependencies) among units [{}]: \
                     breaking it at '{}', whose outputs use inputs from the previous \
                     communication point",
                    remaining.join(", "),
                    units[first].name()
                ));
                first
            }
        };
        placed[next] = true;
        order.push(next);
    }
    order
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_count_needs_a_whole_number_of_positive_steps() {
        assert_eq!(step_count(0.0, 400.0, 0.02).unwrap(), 20_000);
        assert_eq!(step_count(0.0, 1.0, 0.1).unwrap(), 10);
        assert_eq!(step_count(2.0, 2.0, 0.1).unwrap(), 0);
        assert_eq!(step_count(-1.0, 1.0, 0.5).unwrap(), 4);
        for (start, stop, step) in [
            (0.0, 1.0, 0.3),
            (0.0, 1.0, 0.0),
            (0.0, 1.0, -0.1),
            (1.0, 0.0, 0.1),
            (0.0, f64::INFINITY, 0.1),
            (0.0, 1.0, f64::NAN),
            (0.0, 1e9, 1e-9),
        ] {
            assert!(
                matches!(
                    step_count(start, stop, step),
                    Err(RunnerError::InvalidArgument(_))
                ),
                "{start} {stop} {step}"
            );
        }
    }

    #[test]
    fn trajectory_records_rows_and_finds_columns() {
        let mut t = Trajectory::new(vec!["a.x".into(), "b.y".into()]);
        t.record(0.0, &[1.0, 2.0]).unwrap();
        t.record(0.5, &[3.0, 4.0]).unwrap();
        assert_eq!(t.time, [0.0, 0.5]);
        assert_eq!(t.column("b.y"), Some(vec![2.0, 4.0]));
        assert_eq!(t.column("c.z"), None);
    }
}
