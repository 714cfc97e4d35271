//! The variable table: one `const` slice of [`Variable`] per model.
//!
//! Everything FMI needs to know about a variable lives here, and everything else is derived from
//! it: value-reference dispatch and type checks, which variables may be set in which state
//! ([`Variable::settable_in`]), `<ModelVariables>`/`<ModelStructure>` of `modelDescription.xml` and
//! the HTML documentation.
//!
//! The constructors are `const fn`s with FMI's defaults, and the modifiers chain:
//!
//! ```
//! use fmi_glue::{Variable, Initial};
//! const VARS: &[Variable] = &[
//!     Variable::real_input("thrust", 1, 0.0).unit("N").description("propeller thrust"),
//!     Variable::real_output("x", 2, 0.0).unit("m").depends_on(&[]),
//!     Variable::real_parameter("mass", 3, 30.5).unit("kg").min(0.0),
//!     Variable::real_parameter("gain", 4, 1.0).tunable(),
//!     Variable::integer_parameter("law", 5, 1).range(1, 3),
//!     Variable::string_parameter("waypoints", 6, "0,0,0"),
//! ];
//! assert!(fmi_glue::variables::validate_variables(VARS).is_ok());
//! ```
//!
//! Table rules (checked by [`validate_variables`], which the XML writer runs, and which
//! `fmi2Instantiate` / `fmi3Instantiate*` run once per table and process through
//! [`validate_variables_once`]):
//! value references are unique across the whole table (no aliases, no Real/Integer sharing a
//! number), names are unique, and the causality / variability / initial combination is one that
//! FMI 2.0 allows (tables 1 and 2 of section 2.2.7).

use std::collections::BTreeSet;
use std::sync::atomic::{AtomicU64, Ordering};

/// FMI value reference.
pub type ValueReference = u32;

/// FMI 2.0 `causality`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Independent parameter, set by the environment (needs a start value, initial exact).
    Parameter,
    /// Parameter computed by the FMU from other parameters during initialization.
    CalculatedParameter,
    /// Input, set by the environment.
    Input,
    /// Output, read by the environment.
    Output,
    /// Local variable, exposed for inspection only.
    Local,
    /// The independent variable (time). At most one.
    Independent,
}

impl Causality {
    /// The XML attribute value.
    pub const fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// FMI 2.0 `variability`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// May be changed by the environment between steps (parameters only).
    Tunable,
    /// Changes only at events / communication points.
    Discrete,
    /// May change continuously (Real only).
    Continuous,
}

impl Variability {
    /// The XML attribute value.
    pub const fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// FMI 2.0 `initial`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    /// Initialised with the start value.
    Exact,
    /// Start value is a guess, the FMU may change it during initialization.
    Approx,
    /// Computed by the FMU; no start value in the XML.
    Calculated,
}

impl Initial {
    /// The XML attribute value.
    pub const fn as_str(self) -> &'static str {
        match self {
            Initial::Exact => "exact",
            Initial::Approx => "approx",
            Initial::Calculated => "calculated",
        }
    }
}

/// The base type of a variable (which `fmi2Get*`/`fmi2Set*` family addresses it).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `fmi2Real` (f64).
    Real,
    /// `fmi2Integer` (i32).
    Integer,
    /// `fmi2Boolean`.
    Boolean,
    /// `fmi2String`.
    String,
}

impl VarType {
    /// The XML element name, also used in messages.
    pub const fn as_str(self) -> &'static str {
        match self {
            VarType::Real => "Real",
            VarType::Integer => "Integer",
            VarType::Boolean => "Boolean",
            VarType::String => "String",
        }
    }
}

/// Type and type-specific attributes. `start` is the value written to the XML where FMI wants one
/// (it is ignored for `initial = calculated`); the model's [`crate::CoSimModel::new`] must use the
/// same values (checked by [`crate::fmi2::check_start_values`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VarKind {
    /// Real variable.
    Real {
        /// Start value.
        start: f64,
        /// Unit name, declared in `<UnitDefinitions>` ([`STANDARD_UNITS`] or the model's extra units).
        unit: Option<&'static str>,
        /// Minimum (inclusive).
        min: Option<f64>,
        /// Maximum (inclusive).
        max: Option<f64>,
        /// Nominal value (> 0).
        nominal: Option<f64>,
    },
    /// Integer variable.
    Integer {
        /// Start value.
        start: i32,
        /// Minimum (inclusive).
        min: Option<i32>,
        /// Maximum (inclusive).
        max: Option<i32>,
    },
    /// Boolean variable.
    Boolean {
        /// Start value.
        start: bool,
    },
    /// String variable.
    String {
        /// Start value.
        start: &'static str,
    },
}

/// One scalar variable of the model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Variable {
    /// Variable name (unique). Names with `.` switch the XML to `variableNamingConvention="structured"`.
    pub name: &'static str,
    /// Value reference (unique in the whole table).
    pub value_reference: ValueReference,
    /// Causality.
    pub causality: Causality,
    /// Variability.
    pub variability: Variability,
    /// Type and type-specific attributes.
    pub kind: VarKind,
    /// Explicit `initial`; `None` means FMI's default for the causality/variability combination
    /// (see [`Variable::effective_initial`]).
    pub initial: Option<Initial>,
    /// Human-readable description (XML `description`, documentation page).
    pub description: &'static str,
    /// For outputs: the inputs (value references) this output depends on *directly* within a
    /// communication step (`<ModelStructure><Outputs>` `dependencies`). `None` = depends on all
    /// inputs (the attribute is omitted, FMI's conservative default); `Some(&[])` = depends on no
    /// input (no direct feed-through).
    pub depends_on: Option<&'static [ValueReference]>,
    /// For initial unknowns (outputs with initial approx/calculated, calculated parameters): the
    /// knowns they depend on during initialization. `None` = depends on all knowns.
    pub initial_depends_on: Option<&'static [ValueReference]>,
    /// For state derivatives (Model Exchange): the value reference of the continuous state this
    /// variable is the time derivative of (FMI 2 `derivative` = its index, FMI 3 `derivative` =
    /// its value reference). The order of such variables in the table is the order of the
    /// continuous-state vector.
    pub derivative: Option<ValueReference>,
}

#[allow(clippy::panic)] // const-fn builder misuse is a compile-time error in a `const` table
impl Variable {
    /// A variable with FMI defaults for everything optional.
    pub const fn new(
        name: &'static str,
        value_reference: ValueReference,
        causality: Causality,
        variability: Variability,
        kind: VarKind,
    ) -> Self {
        Variable {
            name,
            value_reference,
            causality,
            variability,
            kind,
            initial: None,
            description: "",
            depends_on: None,
            initial_depends_on: None,
            derivative: None,
        }
    }

    /// The time derivative of the continuous state `state` (a continuous Real local, initial
    /// calculated): `der(x)` in Model Exchange.
    pub const fn real_state_derivative(
        name: &'static str,
        vr: ValueReference,
        state: ValueReference,
    ) -> Self {
        let mut v = Self::real_local(name, vr, 0.0);
        v.derivative = Some(state);
        v
    }

    const fn real(start: f64) -> VarKind {
        VarKind::Real {
            start,
            unit: None,
            min: None,
            max: None,
            nominal: None,
        }
    }

    /// Continuous Real input.
    pub const fn real_input(name: &'static str, vr: ValueReference, start: f64) -> Self {
        Self::new(
            name,
            vr,
            Causality::Input,
            Variability::Continuous,
            Self::real(start),
        )
    }

    /// Continuous Real output (initial calculated by default; `start` only documents the value
    /// before initialization and is not written to the XML).
    pub const fn real_output(name: &'static str, vr: ValueReference, start: f64) -> Self {
        Self::new(
            name,
            vr,
            Causality::Output,
            Variability::Continuous,
            Self::real(start),
        )
    }

    /// Fixed Real parameter (initial exact).
    pub const fn real_parameter(name: &'static str, vr: ValueReference, start: f64) -> Self {
        Self::new(
            name,
            vr,
            Causality::Parameter,
            Variability::Fixed,
            Self::real(start),
        )
    }

    /// Continuous Real local variable (initial calculated).
    pub const fn real_local(name: &'static str, vr: ValueReference, start: f64) -> Self {
        Self::new(
            name,
            vr,
            Causality::Local,
            Variability::Continuous,
            Self::real(start),
        )
    }

    /// Discrete Integer output (initial calculated).
    pub const fn integer_output(name: &'static str, vr: ValueReference, start: i32) -> Self {
        Self::new(
            name,
            vr,
            Causality::Output,
            Variability::Discrete,
            VarKind::Integer {
                start,
                min: None,
                max: None,
            },
        )
    }

    /// Discrete Boolean output (initial calculated).
    pub const fn boolean_output(name: &'static str, vr: ValueReference, start: bool) -> Self {
        Self::new(
            name,
            vr,
            Causality::Output,
            Variability::Discrete,
            VarKind::Boolean { start },
        )
    }

    /// The independent variable (time, unit s).
    pub const fn independent_time(name: &'static str, vr: ValueReference) -> Self {
        Self::new(
            name,
            vr,
            Causality::Independent,
            Variability::Continuous,
            VarKind::Real {
                start: 0.0,
                unit: Some("s"),
                min: None,
                max: None,
                nominal: None,
            },
        )
    }

    /// Real parameter computed by the model during initialization (fixed, initial calculated).
    pub const fn real_calculated_parameter(name: &'static str, vr: ValueReference) -> Self {
        Self::new(
            name,
            vr,
            Causality::CalculatedParameter,
            Variability::Fixed,
            Self::real(0.0),
        )
    }

    /// Fixed Integer parameter.
    pub const fn integer_parameter(name: &'static str, vr: ValueReference, start: i32) -> Self {
        Self::new(
            name,
            vr,
            Causality::Parameter,
            Variability::Fixed,
            VarKind::Integer {
                start,
                min: None,
                max: None,
            },
        )
    }

    /// Fixed Boolean parameter.
    pub const fn boolean_parameter(name: &'static str, vr: ValueReference, start: bool) -> Self {
        Self::new(
            name,
            vr,
            Causality::Parameter,
            Variability::Fixed,
            VarKind::Boolean { start },
        )
    }

    /// Fixed String parameter.
    pub const fn string_parameter(
        name: &'static str,
        vr: ValueReference,
        start: &'static str,
    ) -> Self {
        Self::new(
            name,
            vr,
            Causality::Parameter,
            Variability::Fixed,
            VarKind::String { start },
        )
    }

    /// Make the variable discrete (changes only at communication points).
    pub const fn discrete(mut self) -> Self {
        self.variability = Variability::Discrete;
        self
    }

    /// Make a parameter tunable (settable between communication steps).
    pub const fn tunable(mut self) -> Self {
        self.variability = Variability::Tunable;
        self
    }

    /// Make the variable fixed.
    pub const fn fixed(mut self) -> Self {
        self.variability = Variability::Fixed;
        self
    }

    /// Set the explicit `initial` attribute.
    pub const fn initial(mut self, initial: Initial) -> Self {
        self.initial = Some(initial);
        self
    }

    /// Set the description.
    pub const fn description(mut self, description: &'static str) -> Self {
        self.description = description;
        self
    }

    /// Output dependencies on inputs, see [`Variable::depends_on`](Variable#structfield.depends_on).
    pub const fn depends_on(mut self, inputs: &'static [ValueReference]) -> Self {
        self.depends_on = Some(inputs);
        self
    }

    /// Initialization dependencies, see the field of the same name.
    pub const fn initial_depends_on(mut self, knowns: &'static [ValueReference]) -> Self {
        self.initial_depends_on = Some(knowns);
        self
    }

    /// Unit of a Real variable (compile error in a const table if not Real).
    pub const fn unit(mut self, unit: &'static str) -> Self {
        match &mut self.kind {
            VarKind::Real { unit: u, .. } => *u = Some(unit),
            _ => panic!("unit() on a non-Real variable"),
        }
        self
    }

    /// Minimum of a Real variable.
    pub const fn min(mut self, min: f64) -> Self {
        match &mut self.kind {
            VarKind::Real { min: m, .. } => *m = Some(min),
            _ => panic!("min() on a non-Real variable (use range() for Integer)"),
        }
        self
    }

    /// Maximum of a Real variable.
    pub const fn max(mut self, max: f64) -> Self {
        match &mut self.kind {
            VarKind::Real { max: m, .. } => *m = Some(max),
            _ => panic!("max() on a non-Real variable (use range() for Integer)"),
        }
        self
    }

    /// Nominal value of a Real variable.
    pub const fn nominal(mut self, nominal: f64) -> Self {
        match &mut self.kind {
            VarKind::Real { nominal: n, .. } => *n = Some(nominal),
            _ => panic!("nominal() on a non-Real variable"),
        }
        self
    }

    /// Range of an Integer variable.
    pub const fn range(mut self, min: i32, max: i32) -> Self {
        match &mut self.kind {
            VarKind::Integer {
                min: lo, max: hi, ..
            } => {
                *lo = Some(min);
                *hi = Some(max);
            }
            _ => panic!("range() on a non-Integer variable"),
        }
        self
    }

    /// Base type.
    pub const fn var_type(&self) -> VarType {
        match self.kind {
            VarKind::Real { .. } => VarType::Real,
            VarKind::Integer { .. } => VarType::Integer,
            VarKind::Boolean { .. } => VarType::Boolean,
            VarKind::String { .. } => VarType::String,
        }
    }

    /// The `initial` in force: the explicit one, or FMI 2.0's default for the
    /// causality/variability combination. `None` for inputs and the independent variable (which
    /// have no `initial`).
    pub const fn effective_initial(&self) -> Option<Initial> {
        if let Some(i) = self.initial {
            return Some(i);
        }
        default_initial(self.causality, self.variability)
    }

    /// Whether the XML carries a `start` attribute for this variable.
    pub const fn has_start(&self) -> bool {
        match self.causality {
            Causality::Independent => false,
            Causality::Input | Causality::Parameter => true,
            _ => !matches!(self.effective_initial(), Some(Initial::Calculated)),
        }
    }

    /// Whether `fmi2Set*` may address this variable in `phase` (FMI 2.0 section 4.2.4 / 3.2.3):
    /// before initialization every non-constant variable with initial exact or approx, and
    /// inputs; in initialization mode initial-exact variables and inputs; while stepping only
    /// inputs and tunable parameters.
    pub fn settable_in(&self, phase: SetPhase) -> Result<(), String> {
        let what = || {
            format!(
                "variable \"{}\" (causality {}, variability {}{})",
                self.name,
                self.causality.as_str(),
                self.variability.as_str(),
                match self.effective_initial() {
                    Some(i) => format!(", initial {}", i.as_str()),
                    None => String::new(),
                }
            )
        };
        if self.variability == Variability::Constant {
            return Err(format!("{} is a constant and cannot be set", what()));
        }
        if self.can_be_set_in(phase) {
            Ok(())
        } else {
            Err(format!("{} cannot be set {}", what(), phase.describe()))
        }
    }

    /// [`Variable::settable_in`] without the message (what the setters check per value).
    pub fn can_be_set_in(&self, phase: SetPhase) -> bool {
        if self.variability == Variability::Constant {
            return false;
        }
        match phase {
            SetPhase::Instantiated => {
                self.causality == Causality::Input
                    || matches!(
                        self.effective_initial(),
                        Some(Initial::Exact | Initial::Approx)
                    )
            }
            SetPhase::Initialization => {
                self.causality == Causality::Input
                    || matches!(self.effective_initial(), Some(Initial::Exact))
            }
            SetPhase::Stepping => {
                self.causality == Causality::Input
                    || (self.causality == Causality::Parameter
                        && self.variability == Variability::Tunable)
            }
            SetPhase::ContinuousTime => {
                self.causality == Causality::Input && self.variability == Variability::Continuous
            }
        }
    }
}

/// Life-cycle phase for [`Variable::settable_in`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    /// After `fmi2Instantiate`, before `fmi2EnterInitializationMode`.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    Initialization,
    /// After initialization (step complete / step mode; Model Exchange event mode).
    Stepping,
    /// Model Exchange continuous-time mode: only continuous inputs.
    ContinuousTime,
}

impl SetPhase {
    /// Every phase.
    pub const ALL: [SetPhase; 4] = [
        SetPhase::Instantiated,
        SetPhase::Initialization,
        SetPhase::Stepping,
        SetPhase::ContinuousTime,
    ];

    /// This phase's bit in a set of phases.
    pub const fn bit(self) -> u8 {
        1 << self as u8
    }

    fn describe(self) -> &'static str {
        match self {
            SetPhase::Instantiated => "before initialization",
            SetPhase::Initialization => "in initialization mode",
            SetPhase::Stepping => {
                "after initialization (only inputs and tunable parameters can be set)"
            }
            SetPhase::ContinuousTime => {
                "in continuous-time mode (only continuous inputs can be set)"
            }
        }
    }
}

/// FMI 2.0's default `initial` (section 2.2.7, table 2). `None`: no `initial` allowed.
pub const fn default_initial(c: Causality, v: Variability) -> Option<Initial> {
    match (c, v) {
        (Causality::Input | Causality::Independent, _) => None,
        (Causality::Parameter, _) => Some(Initial::Exact),
        (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
        (_, Variability::Constant) => Some(Initial::Exact),
        (Causality::Output | Causality::Local, _) => Some(Initial::Calculated),
    }
}

/// The `initial` values FMI 2.0 allows for a causality/variability combination (empty: the
/// attribute must be absent).
pub const fn allowed_initials(c: Causality, v: Variability) -> &'static [Initial] {
    use Initial::*;
    match (c, v) {
        (Causality::Input | Causality::Independent, _) => &[],
        (Causality::Parameter, _) => &[Exact],
        (Causality::CalculatedParameter, _) => &[Calculated, Approx],
        (_, Variability::Constant) => &[Exact],
        (Causality::Output, _) => &[Calculated, Exact],
        (Causality::Local, Variability::Fixed | Variability::Tunable) => &[Calculated, Approx],
        (Causality::Local, _) => &[Calculated, Exact, Approx],
    }
}

/// Whether FMI 2.0 allows the causality/variability combination (section 2.2.7, table 1).
pub const fn combination_allowed(c: Causality, v: Variability) -> bool {
    use Variability::*;
    match c {
        Causality::Parameter | Causality::CalculatedParameter => matches!(v, Fixed | Tunable),
        Causality::Input => matches!(v, Discrete | Continuous),
        Causality::Output => matches!(v, Constant | Discrete | Continuous),
        Causality::Local => true,
        Causality::Independent => matches!(v, Continuous),
    }
}

/// Whether the variable itself is an initial unknown: outputs with initial approx/calculated,
/// calculated parameters, and state derivatives with initial approx/calculated. (States that are
/// not outputs are added by [`initial_unknowns`], which sees the whole table.)
pub const fn is_initial_unknown(v: &Variable) -> bool {
    let not_exact = matches!(
        v.effective_initial(),
        Some(Initial::Approx | Initial::Calculated)
    );
    match v.causality {
        Causality::Output => not_exact,
        Causality::CalculatedParameter => true,
        _ => v.derivative.is_some() && not_exact,
    }
}

/// `(derivative index, state index)` pairs (0-based indices into `vars`), in table order of the
/// derivatives: the continuous-state vector of Model Exchange.
pub fn state_derivatives(vars: &[Variable]) -> Vec<(usize, usize)> {
    vars.iter()
        .enumerate()
        .filter_map(|(i, v)| {
            let s = v.derivative?;
            let j = vars.iter().position(|w| w.value_reference == s)?;
            Some((i, j))
        })
        .collect()
}

/// Indices (0-based, table order) of the initial unknowns: [`is_initial_unknown`] plus the
/// continuous states with initial approx/calculated (FMI 2.0 section 3.3.1 / FMI 3.0 section
/// 2.4.8: the list is the same for ME and CS when the XML declares both).
pub fn initial_unknowns(vars: &[Variable]) -> Vec<usize> {
    let states: BTreeSet<usize> = state_derivatives(vars).into_iter().map(|p| p.1).collect();
    vars.iter()
        .enumerate()
        .filter(|(i, v)| {
            is_initial_unknown(v)
                || (states.contains(i)
                    && matches!(
                        v.effective_initial(),
                        Some(Initial::Approx | Initial::Calculated)
                    ))
        })
        .map(|(i, _)| i)
        .collect()
}

/// The tables that passed [`validate_variables`] in this process, each as its address and
/// length (see [`table_key`]); 0 is an empty slot. Plain atomics: nothing to release at unload.
static VALID_TABLES: [AtomicU64; 4] = [const { AtomicU64::new(0) }; 4];

/// A table's address (below 2⁴⁸ on every x86-64 and AArch64 process) and length (below 2¹⁶)
/// in one word, so that a slot is read and written whole; `None` for any other table, which is
/// then validated every time. A table is a `'static` slice of immutable data, so the same
/// address and length are the same table for as long as the library that holds it is loaded
/// (and these slots live in that library too).
fn table_key(vars: &'static [Variable]) -> Option<u64> {
    let address = vars.as_ptr() as usize as u64;
    let len = vars.len() as u64;
    (address < 1 << 48 && len < 1 << 16).then_some(address << 16 | len)
}

/// [`validate_variables`], remembered per table: what `fmi2Instantiate` and
/// `fmi3Instantiate*` run on every call, where the full check of a unit's table (a few hundred
/// rows and their dependencies) would cost more than the rest of an instantiation. A table
/// that fails is checked again on every call (and so reported every time); one that passes is
/// remembered in one of a few slots (a process holding more valid tables than slots checks
/// the others every time).
pub fn validate_variables_once(vars: &'static [Variable]) -> Result<(), Vec<String>> {
    let key = table_key(vars);
    if let Some(k) = key {
        if VALID_TABLES.iter().any(|s| s.load(Ordering::Acquire) == k) {
            return Ok(());
        }
    }
    validate_variables(vars)?;
    if let Some(k) = key {
        for slot in &VALID_TABLES {
            match slot.compare_exchange(0, k, Ordering::AcqRel, Ordering::Acquire) {
                Ok(_) => break,
                Err(held) if held == k => break,
                Err(_) => {}
            }
        }
    }
    Ok(())
}

/// Whether [`validate_variables_once`] has remembered `vars` as valid (for the tests).
#[doc(hidden)]
pub fn table_remembered(vars: &'static [Variable]) -> bool {
    table_key(vars).is_some_and(|k| VALID_TABLES.iter().any(|s| s.load(Ordering::Acquire) == k))
}

/// Check a variable table against the FMI 2.0 rules and this crate's table rules. Returns every
/// problem found, each as a sentence naming the variable.
pub fn validate_variables(vars: &[Variable]) -> Result<(), Vec<String>> {
    let mut errors = Vec::new();
    let mut names = BTreeSet::new();
    let mut vrs = BTreeSet::new();
    let mut independents = 0;
    let by_vr = |vr: ValueReference| vars.iter().find(|v| v.value_reference == vr);
    for v in vars {
        let n = v.name;
        if n.is_empty() || n.chars().any(|c| c.is_control()) {
            errors.push(format!(
                "variable name {n:?} is empty or contains control characters"
            ));
        }
        if !names.insert(n) {
            errors.push(format!("variable name \"{n}\" is used twice"));
        }
        if !vrs.insert(v.value_reference) {
            errors.push(format!(
                "value reference {} of \"{n}\" is used twice (aliases are not supported)",
                v.value_reference
            ));
        }
        if !combination_allowed(v.causality, v.variability) {
            errors.push(format!(
                "\"{n}\": causality {} with variability {} is not allowed by FMI 2.0",
                v.causality.as_str(),
                v.variability.as_str()
            ));
        }
        if v.variability == Variability::Continuous && v.var_type() != VarType::Real {
            errors.push(format!(
                "\"{n}\": only Real variables can be continuous (use discrete)"
            ));
        }
        if v.causality == Causality::Independent {
            independents += 1;
            if v.var_type() != VarType::Real {
                errors.push(format!("\"{n}\": the independent variable must be Real"));
            }
        }
        if let Some(i) = v.initial {
            if !allowed_initials(v.causality, v.variability).contains(&i) {
                errors.push(format!(
                    "\"{n}\": initial=\"{}\" is not allowed for causality {} / variability {}",
                    i.as_str(),
                    v.causality.as_str(),
                    v.variability.as_str()
                ));
            }
        }
        let need_start = v.has_start();
        match v.kind {
            VarKind::Real {
                start,
                unit,
                min,
                max,
                nominal,
            } => {
                if need_start && !start.is_finite() {
                    errors.push(format!("\"{n}\": start value {start} is not finite"));
                }
                if min.is_some_and(f64::is_nan) || max.is_some_and(f64::is_nan) {
                    errors.push(format!("\"{n}\": min/max is NaN"));
                }
                if let (Some(lo), Some(hi)) = (min, max) {
                    if lo > hi {
                        errors.push(format!("\"{n}\": min {lo} > max {hi}"));
                    }
                }
                if need_start
                    && (min.is_some_and(|lo| start < lo) || max.is_some_and(|hi| start > hi))
                {
                    errors.push(format!("\"{n}\": start {start} outside [min, max]"));
                }
                if let Some(nom) = nominal {
                    if !(nom.is_finite() && nom > 0.0) {
                        errors.push(format!("\"{n}\": nominal {nom} must be finite and > 0"));
                    }
                }
                if let Some(u) = unit {
                    if u.is_empty() {
                        errors.push(format!("\"{n}\": empty unit name"));
                    }
                }
            }
            VarKind::Integer { start, min, max } => {
                if let (Some(lo), Some(hi)) = (min, max) {
                    if lo > hi {
                        errors.push(format!("\"{n}\": min {lo} > max {hi}"));
                    }
                }
                if need_start
                    && (min.is_some_and(|lo| start < lo) || max.is_some_and(|hi| start > hi))
                {
                    errors.push(format!("\"{n}\": start {start} outside [min, max]"));
                }
            }
            VarKind::Boolean { .. } => {}
            VarKind::String { start } => {
                if start.contains('\0') {
                    errors.push(format!("\"{n}\": start string contains NUL"));
                }
            }
        }
        if let Some(deps) = v.depends_on {
            // A state derivative (Model Exchange) depends on inputs and continuous states; an
            // output, at a communication point, on inputs only.
            let derivative = v.derivative.is_some();
            if v.causality != Causality::Output && !derivative {
                errors.push(format!(
                    "\"{n}\": depends_on is only meaningful for outputs and state derivatives \
                     (use initial_depends_on)"
                ));
            }
            let is_state =
                |k: &Variable| vars.iter().any(|w| w.derivative == Some(k.value_reference));
            let mut seen = BTreeSet::new();
            for &d in deps {
                if !seen.insert(d) {
                    errors.push(format!("\"{n}\": dependency {d} listed twice"));
                }
                match by_vr(d) {
                    None => errors.push(format!("\"{n}\": dependency {d} is not in the table")),
                    Some(k) if matches!(k.causality, Causality::Input | Causality::Independent) => {}
                    Some(k) if derivative && is_state(k) => {}
                    Some(k) if derivative => errors.push(format!(
                        "\"{n}\": dependency \"{}\" is neither an input nor a continuous state",
                        k.name
                    )),
                    Some(k) => errors.push(format!(
                        "\"{n}\": dependency \"{}\" is not an input (outputs can only depend on inputs)",
                        k.name
                    )),
                }
            }
        }
        if let Some(deps) = v.initial_depends_on {
            if !is_initial_unknown(v) {
                errors.push(format!(
                    "\"{n}\": initial_depends_on is only meaningful for initial unknowns \
                     (outputs with initial approx/calculated, calculated parameters)"
                ));
            }
            let mut seen = BTreeSet::new();
            for &d in deps {
                if !seen.insert(d) {
                    errors.push(format!("\"{n}\": initial dependency {d} listed twice"));
                }
                match by_vr(d) {
                    None => errors.push(format!(
                        "\"{n}\": initial dependency {d} is not in the table"
                    )),
                    Some(k)
                        if !(matches!(k.causality, Causality::Input | Causality::Independent)
                            || matches!(k.effective_initial(), Some(Initial::Exact))) =>
                    {
                        errors.push(format!(
                            "\"{n}\": initial dependency \"{}\" is not a known in initialization \
                             (input, independent, or initial exact)",
                            k.name
                        ))
                    }
                    Some(_) => {}
                }
            }
        }
    }
    if independents > 1 {
        errors.push("more than one independent variable".to_string());
    }
    let mut states = BTreeSet::new();
    for v in vars.iter().filter(|v| v.derivative.is_some()) {
        let n = v.name;
        let s = v.derivative.unwrap_or_default();
        if v.var_type() != VarType::Real || v.variability != Variability::Continuous {
            errors.push(format!(
                "\"{n}\": a state derivative must be a continuous Real variable"
            ));
        }
        match by_vr(s) {
            None => errors.push(format!(
                "\"{n}\": derivative of {s}, which is not in the table"
            )),
            Some(k)
                if k.var_type() != VarType::Real
                    || k.variability != Variability::Continuous
                    || k.value_reference == v.value_reference =>
            {
                errors.push(format!(
                    "\"{n}\": the state \"{}\" must be another continuous Real variable",
                    k.name
                ))
            }
            Some(k) if k.derivative.is_some() => errors.push(format!(
                "\"{n}\": the state \"{}\" is itself a derivative (only first-order states)",
                k.name
            )),
            Some(_) => {}
        }
        if !states.insert(s) {
            errors.push(format!("\"{n}\": state {s} has two derivatives"));
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors)
    }
}

/// Exponents of the SI base units plus factor/offset (FMI 2.0 `<BaseUnit>`):
/// `value_in_base = factor * value + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaseUnit {
    /// Exponent of kilogram.
    pub kg: i8,
    /// Exponent of metre.
    pub m: i8,
    /// Exponent of second.
    pub s: i8,
    /// Exponent of ampere.
    pub a: i8,
    /// Exponent of kelvin.
    pub k: i8,
    /// Exponent of mole.
    pub mol: i8,
    /// Exponent of candela.
    pub cd: i8,
    /// Exponent of radian.
    pub rad: i8,
    /// Scale factor to the base unit.
    pub factor: f64,
    /// Offset to the base unit.
    pub offset: f64,
}

impl BaseUnit {
    /// Dimensionless, factor 1.
    pub const ONE: BaseUnit = BaseUnit {
        kg: 0,
        m: 0,
        s: 0,
        a: 0,
        k: 0,
        mol: 0,
        cd: 0,
        rad: 0,
        factor: 1.0,
        offset: 0.0,
    };

    /// Mechanical units: kg^kg m^m s^s rad^rad.
    pub const fn mech(kg: i8, m: i8, s: i8, rad: i8) -> BaseUnit {
        BaseUnit {
            kg,
            m,
            s,
            rad,
            ..BaseUnit::ONE
        }
    }

    /// Same dimensions, scaled.
    pub const fn scaled(self, factor: f64) -> BaseUnit {
        BaseUnit { factor, ..self }
    }
}

/// A unit for `<UnitDefinitions>`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    /// Name as used in the `unit` attribute of variables.
    pub name: &'static str,
    /// Definition in SI base units.
    pub base: BaseUnit,
}

impl Unit {
    /// A unit.
    pub const fn new(name: &'static str, base: BaseUnit) -> Unit {
        Unit { name, base }
    }
}

/// Units every model can use without declaring them (only used ones go into the XML).
pub const STANDARD_UNITS: &[Unit] = &[
    Unit::new("1", BaseUnit::ONE),
    Unit::new("m", BaseUnit::mech(0, 1, 0, 0)),
    Unit::new("rad", BaseUnit::mech(0, 0, 0, 1)),
    Unit::new(
        "deg",
        BaseUnit::mech(0, 0, 0, 1).scaled(std::f64::consts::PI / 180.0),
    ),
    Unit::new("s", BaseUnit::mech(0, 0, 1, 0)),
    Unit::new("1/s", BaseUnit::mech(0, 0, -1, 0)),
    Unit::new("m/s", BaseUnit::mech(0, 1, -1, 0)),
    Unit::new("rad/s", BaseUnit::mech(0, 0, -1, 1)),
    Unit::new("m/s2", BaseUnit::mech(0, 1, -2, 0)),
    Unit::new("rad/s2", BaseUnit::mech(0, 0, -2, 1)),
    Unit::new("kg", BaseUnit::mech(1, 0, 0, 0)),
    Unit::new("kg.m2", BaseUnit::mech(1, 2, 0, 0)),
    Unit::new("kg/m", BaseUnit::mech(1, -1, 0, 0)),
    Unit::new("kg/m3", BaseUnit::mech(1, -3, 0, 0)),
    Unit::new("kg/s", BaseUnit::mech(1, 0, -1, 0)),
    Unit::new("kg.m", BaseUnit::mech(1, 1, 0, 0)),
    Unit::new("kg.m/s", BaseUnit::mech(1, 1, -1, 0)),
    Unit::new("kg.m2/s", BaseUnit::mech(1, 2, -1, 0)),
    Unit::new("N", BaseUnit::mech(1, 1, -2, 0)),
    Unit::new("N.m", BaseUnit::mech(1, 2, -2, 0)),
    Unit::new("N/rad", BaseUnit::mech(1, 1, -2, -1)),
    Unit::new("N.m/rad", BaseUnit::mech(1, 2, -2, -1)),
    Unit::new("Pa", BaseUnit::mech(1, -1, -2, 0)),
];

/// Find a unit by name in the model's extra units, then in [`STANDARD_UNITS`].
pub fn find_unit<'a>(extra: &'a [Unit], name: &str) -> Option<&'a Unit> {
    extra
        .iter()
        .chain(STANDARD_UNITS.iter())
        .find(|u| u.name == name)
}

/// FMI 3.0 requires exactly one independent variable. For a table that declares none, the FMI 3
/// `modelDescription.xml` adds `time` (Float64, unit s, causality independent) under this value
/// reference — 0 if the table does not use it, else one more than the largest — and the FMI 3
/// glue answers `fmi3GetFloat64` of it with the instance's time. `None` if the table has an
/// independent variable of its own (the model then handles it, as in FMI 2).
pub fn implicit_time_vr(vars: &[Variable]) -> Option<ValueReference> {
    if vars.iter().any(|v| v.causality == Causality::Independent) {
        return None;
    }
    if vars.iter().all(|v| v.value_reference != 0) {
        Some(0)
    } else {
        vars.iter()
            .map(|v| v.value_reference)
            .max()
            .map(|m| m.saturating_add(1))
    }
}

/// A unit's typed table: from `static ROWS: [Row; N]` (each row a struct with a `variable:
/// Variable` field and whatever says where its value lives), defines `pub static VARIABLES`
/// (the variable table the XML, the docs and the glue's checks read), a dense value-reference
/// index and `fn row(vr) -> Option<&'static Row>`, so a unit's get/set/serialisation dispatch on
/// its rows without counting.
///
/// ```ignore
/// static ROWS: [Row; N_VARIABLES] = rows();
/// fmi_glue::variable_rows!(Row, ROWS, N_VARIABLES);
/// ```
#[macro_export]
macro_rules! variable_rows {
    ($row:ty, $rows:ident, $n:expr) => {
        /// The variable table: the single source of value references, the XML and the docs.
        pub static VARIABLES: [$crate::Variable; $n] = {
            let mut v = [$crate::Variable::real_input("", 0, 0.0); $n];
            let mut k = 0;
            while k < $n {
                v[k] = $rows[k].variable;
                k += 1;
            }
            v
        };

        /// The largest value reference of the table.
        const MAX_VR: usize = {
            let mut m = 0;
            let mut k = 0;
            while k < $n {
                let r = $rows[k].variable.value_reference as usize;
                if r > m {
                    m = r;
                }
                k += 1;
            }
            m
        };

        /// Value reference → position in the rows (`u16::MAX`: none).
        static ROW_OF_VR: [u16; MAX_VR + 1] = {
            let mut a = [u16::MAX; MAX_VR + 1];
            let mut k = 0;
            while k < $n {
                a[$rows[k].variable.value_reference as usize] = k as u16;
                k += 1;
            }
            a
        };

        /// The row of value reference `r`.
        fn row(r: u32) -> Option<&'static $row> {
            let k = *ROW_OF_VR.get(r as usize)?;
            $rows.get(k as usize)
        }

        /// The row at table position `position`, where the glue found value reference `r`
        /// (`CoSimModel::get_real_at`): the rows are the table, so no second lookup; looked
        /// up by `r` should the two ever disagree.
        #[allow(dead_code)]
        #[inline]
        fn row_at(position: usize, r: u32) -> Option<&'static $row> {
            match $rows.get(position) {
                Some(row) if row.variable.value_reference == r => Some(row),
                _ => row(r),
            }
        }
    };
}
