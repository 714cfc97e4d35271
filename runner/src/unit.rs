//! One FMU, loaded and instantiated as an FMI 2.0 Co-Simulation slave.

use std::cell::Cell;
use std::collections::{HashMap, VecDeque};
use std::fmt;
use std::mem::ManuallyDrop;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use std::ffi::CString;

use fmi_rs::fmi2::PLATFORM;
use fmi_rs::model_description::fmi2 as md;
use fmi_rs::model_description::{peek_fmi_major_version, FMIMajorVersion, ModelDescriptionError};

use crate::cache::{self, Extracted};
use crate::error::RunnerError;
use crate::fmi2::{self, Instance, InstantiateArgs, InstantiateError, Status};

type ValueReference = u32;
const FMI2_TRUE: i32 = 1;
const FMI2_FALSE: i32 = 0;

/// How many of the FMU's most recent log messages an error carries.
pub const MESSAGES_ATTACHED: usize = 50;
/// How many log messages a unit keeps (older ones are dropped first).
const MESSAGES_KEPT: usize = 10_000;

/// The FMI 2.0 base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarKind {
    Real,
    Integer,
    Boolean,
    String,
    /// Read and written through the Integer functions.
    Enumeration,
}

impl VarKind {
    /// Whether values of this kind are recorded and can be connected (everything but
    /// String; Integer, Boolean and Enumeration are carried as `f64`).
    pub fn is_numeric(self) -> bool {
        !matches!(self, VarKind::String)
    }
}

/// FMI 2.0 causality.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// One scalar variable of a unit, as declared in its `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    pub name: String,
    pub kind: VarKind,
    pub causality: Causality,
    pub variability: Variability,
    pub value_reference: u32,
    pub start: Option<String>,
    pub description: Option<String>,
    /// For outputs: the inputs this output depends on *directly* (within one
    /// communication point), from `ModelStructure/Outputs`. `None` when the FMU does not
    /// declare them, which FMI 2.0 defines as "depends on every input". Always `None`
    /// for non-outputs.
    pub dependencies: Option<Vec<String>>,
    /// Whether `initial` is `exact` or `approx` (the start value may be set before
    /// initialization).
    pub start_settable: bool,
}

/// A message the FMU sent through the FMI logger callback.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogMessage {
    /// `fmi2OK`, `fmi2Warning`, `fmi2Error`, ...
    pub status: String,
    pub category: String,
    pub message: String,
}

impl fmt::Display for LogMessage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}] [{}] {}", self.status, self.category, self.message)
    }
}

/// Which FMU log messages are also written to stderr (all are kept in the unit).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Echo {
    Nothing,
    /// Messages logged with `fmi2Warning` or worse.
    Problems,
    All,
}

/// Options for [`Unit::load_with`].
#[derive(Debug, Clone, Copy)]
pub struct LoadOptions {
    /// The `loggingOn` argument of `fmi2Instantiate`.
    pub logging_on: bool,
    pub echo: Echo,
}

impl Default for LoadOptions {
    fn default() -> Self {
        LoadOptions {
            logging_on: true,
            echo: Echo::Problems,
        }
    }
}

/// Life-cycle state of a unit (the FMI 2.0 Co-Simulation state machine, coarsened).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnitState {
    /// After `fmi2Instantiate`: parameters and start values may be set.
    Instantiated,
    /// Between `fmi2EnterInitializationMode` and `fmi2ExitInitializationMode`.
    InitializationMode,
    /// Ready to step.
    Initialized,
    Terminated,
    /// A call returned `fmi2Error`: only freeing the instance is allowed.
    Failed,
    /// A call returned `fmi2Fatal`: not even freeing is allowed; the instance is leaked.
    Fatal,
}

/// Collects the FMU's log messages (called from the FMI logger callback).
struct UnitLogger {
    unit: String,
    echo: Echo,
    messages: Mutex<VecDeque<LogMessage>>,
}

impl UnitLogger {
    fn log_message(&self, status: Status, category: &str, message: &str) {
        let entry = LogMessage {
            status: status.name(),
            category: category.to_owned(),
            message: message.trim_end().to_owned(),
        };
        let echo = match self.echo {
            Echo::Nothing => false,
            Echo::Problems => status != Status::Ok,
            Echo::All => true,
        };
        if echo {
            // Called from the FMU through C: never panic (eprintln! would on a closed stderr).
            use std::io::Write as _;
            let _ = writeln!(std::io::stderr().lock(), "[{}] {entry}", self.unit);
        }
        let mut guard = self.messages.lock().unwrap_or_else(|e| e.into_inner());
        if guard.len() >= MESSAGES_KEPT {
            guard.pop_front();
        }
        guard.push_back(entry);
    }
}

/// One loaded and instantiated FMU (FMI 2.0 Co-Simulation).
///
/// The FMU's files are those of [`Fmu::open`] (the extraction cache's entry, or a private
/// temporary directory that lives as long as the unit). Dropping the unit terminates an
/// initialised instance, frees it (`fmi2FreeInstance`), unloads the binary and removes a private
/// directory; after `fmi2Fatal` the instance and its binary are leaked instead, since FMI 2.0
/// allows no further call.
pub struct Unit {
    // Dropped by hand (see `Drop`): leaked after fmi2Fatal. The unpacked files outlive it.
    fmu: ManuallyDrop<Instance>,
    name: String,
    logger: Arc<UnitLogger>,
    state: Cell<UnitState>,
    time: Cell<Option<f64>>,
    files: Arc<Unpacked>,
    /// Every value set before initialization (value reference, type, bits), in order: with
    /// the unit's content and its inputs at initialization, what its post-initialization state
    /// is a function of (the key of a warm start, [`crate::WarmStarts`]).
    start_log: Vec<u8>,
}

/// A unit's state serialized after initialization (`fmi2SerializeFMUstate`), restored into
/// another instance of the same FMU by [`Unit::restore_state`].
#[derive(Clone)]
pub struct SavedState {
    bytes: Vec<u8>,
    time: Option<f64>,
}

impl SavedState {
    /// The serialized bytes' length.
    pub fn len(&self) -> usize {
        self.bytes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }
}

/// An FMU unpacked and read once, instantiated any number of times ([`Fmu::instantiate`]):
/// the extracted directory, the model description's variables and the binary, kept loaded
/// for as long as the `Fmu` or one of its units lives (so a many-run study unzips, parses and
/// links each unit once, not once per run). Cloning is cheap (shared).
#[derive(Clone)]
pub struct Fmu {
    files: Arc<Unpacked>,
}

struct Unpacked {
    path: PathBuf,
    model_name: String,
    guid: String,
    variables: Vec<Variable>,
    by_name: HashMap<String, usize>,
    default_step: Option<f64>,
    binary: PathBuf,
    resources: Option<PathBuf>,
    // Declared before `_dir`: fields drop in order, so the binary is unloaded before a private
    // directory is removed (a cache entry stays). Instances load the same file, so the library
    // (and its statics) stays mapped between the runs of a study.
    _library: libloading::Library,
    _dir: Extracted,
}

fn convert_causality(c: md::Causality) -> Causality {
    match c {
        md::Causality::Parameter => Causality::Parameter,
        md::Causality::CalculatedParameter => Causality::CalculatedParameter,
        md::Causality::Input => Causality::Input,
        md::Causality::Output => Causality::Output,
        md::Causality::Local => Causality::Local,
        md::Causality::Independent => Causality::Independent,
    }
}

fn convert_variability(v: md::Variability) -> Variability {
    match v {
        md::Variability::Constant => Variability::Constant,
        md::Variability::Fixed => Variability::Fixed,
        md::Variability::Tunable => Variability::Tunable,
        md::Variability::Discrete => Variability::Discrete,
        md::Variability::Continuous => Variability::Continuous,
    }
}

fn kind_of(t: &md::VariableType) -> VarKind {
    match t {
        md::VariableType::Real { .. } => VarKind::Real,
        md::VariableType::Integer { .. } => VarKind::Integer,
        md::VariableType::Boolean { .. } => VarKind::Boolean,
        md::VariableType::String { .. } => VarKind::String,
        md::VariableType::Enumeration { .. } => VarKind::Enumeration,
    }
}

/// The variable table of a model description, with each output's direct input
/// dependencies resolved to names.
fn variables_of(model: &md::ModelDescription) -> Vec<Variable> {
    let mut deps: HashMap<u32, Option<Vec<u32>>> = HashMap::new();
    for unknown in &model.outputs {
        deps.insert(unknown.index, unknown.dependencies.clone());
    }
    let mut variables = Vec::with_capacity(model.modelVariables.len());
    for (i, v) in model.modelVariables.iter().enumerate() {
        let causality = convert_causality(v.causality);
        let dependencies = if causality == Causality::Output {
            let index = u32::try_from(i).ok().and_then(|i| i.checked_add(1));
            match index.and_then(|index| deps.get(&index)) {
                Some(Some(list)) => Some(
                    list.iter()
                        .filter_map(|&j| model.variable_by_index(j).ok())
                        .filter(|d| d.causality == md::Causality::Input)
                        .map(|d| d.name.clone())
                        .collect(),
                ),
                // Declared without `dependencies`, or (invalidly) not listed at all.
                _ => None,
            }
        } else {
            None
        };
        variables.push(Variable {
            name: v.name.clone(),
            kind: kind_of(&v.variableType),
            causality,
            variability: convert_variability(v.variability),
            value_reference: v.valueReference,
            start: v.variableType.start().clone(),
            description: v.description.clone(),
            dependencies,
            start_settable: matches!(v.initial, Some(md::Initial::Exact | md::Initial::Approx)),
        });
    }
    variables
}

/// Instance names become CSV column prefixes and `--set unit.var` prefixes.
fn check_instance_name(name: &str) -> Result<(), RunnerError> {
    let ok = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(RunnerError::InvalidArgument(format!(
            "instance name '{name}' must be non-empty and use only ASCII letters, digits, '_' and '-'"
        )))
    }
}

impl Fmu {
    /// Unzips the FMU (once per archive content: later opens of the same bytes, in any
    /// process, use the extracted copy in the cache, see [`cache_root`](crate::cache_root);
    /// else into a temporary directory removed when the last user is gone), parses its
    /// `modelDescription.xml` and loads the platform binary; errors say why it is not a usable
    /// FMI 2.0 Co-Simulation FMU.
    pub fn open(fmu_path: &Path) -> Result<Fmu, RunnerError> {
        let path = fmu_path.to_path_buf();
        if !fmu_path.exists() {
            return Err(RunnerError::FileNotFound { path });
        }
        if !fmu_path.is_file() {
            return Err(RunnerError::NotAnFmu {
                path,
                reason: "not a regular file".into(),
            });
        }
        let dir = cache::extract(fmu_path).map_err(|e| match e {
            cache::ExtractError::Io(source) => RunnerError::Io {
                path: Some(path.clone()),
                source,
            },
            cache::ExtractError::Zip(e) => RunnerError::NotAnFmu {
                path: path.clone(),
                reason: format!("cannot extract it as a ZIP archive ({e})"),
            },
        })?;
        let md_path = dir.path().join("modelDescription.xml");
        if !md_path.is_file() {
            return Err(RunnerError::NotAnFmu {
                path,
                reason: "the archive has no modelDescription.xml".into(),
            });
        }
        match peek_fmi_major_version(&md_path) {
            Ok(FMIMajorVersion::V2) => {}
            Ok(FMIMajorVersion::V3) => {
                return Err(RunnerError::Unsupported {
                    path,
                    reason: "it is an FMI 3.0 FMU; only FMI 2.0 is supported".into(),
                })
            }
            Err(
                e @ (ModelDescriptionError::UnsupportedVersion(_)
                | ModelDescriptionError::UnknownVersion(_)),
            ) => {
                return Err(RunnerError::Unsupported {
                    path,
                    reason: format!("{e}; only FMI 2.0 is supported"),
                })
            }
            Err(e) => {
                return Err(RunnerError::NotAnFmu {
                    path,
                    reason: format!("bad modelDescription.xml: {e}"),
                })
            }
        }
        let model =
            md::ModelDescription::from_path(&md_path).map_err(|e| RunnerError::NotAnFmu {
                path: path.clone(),
                reason: format!("bad modelDescription.xml: {e}"),
            })?;
        let Some(cs) = model.coSimulation.as_ref() else {
            return Err(RunnerError::Unsupported {
                path,
                reason: "the FMU has no Co-Simulation interface".into(),
            });
        };
        let binary = dir.path().join("binaries").join(PLATFORM).join(format!(
            "{}{}",
            cs.modelIdentifier,
            fmi_rs::SHARED_LIBRARY_EXTENSION
        ));
        if !binary.is_file() {
            return Err(RunnerError::Unsupported {
                path,
                reason: format!(
                    "no binary for platform {PLATFORM} (binaries/{PLATFORM}/{}{})",
                    cs.modelIdentifier,
                    fmi_rs::SHARED_LIBRARY_EXTENSION
                ),
            });
        }
        let variables = variables_of(&model);
        let mut by_name = HashMap::with_capacity(variables.len());
        for (i, v) in variables.iter().enumerate() {
            if by_name.insert(v.name.clone(), i).is_some() {
                return Err(RunnerError::NotAnFmu {
                    path,
                    reason: format!("variable name '{}' is declared twice", v.name),
                });
            }
        }
        // SAFETY: loading an FMU binary runs its initialisers, which is what loading any FMU
        // means; the instances load the same file again (the loader shares it).
        let library =
            unsafe { libloading::Library::new(&binary) }.map_err(|e| RunnerError::Load {
                path: path.clone(),
                reason: format!("cannot load {}: {e}", binary.display()),
            })?;
        let default_step = model
            .defaultExperiment
            .as_ref()
            .and_then(|d| d.stepSize.as_deref())
            .and_then(|s| s.trim().parse().ok());
        let resources = dir.path().join("resources");
        Ok(Fmu {
            files: Arc::new(Unpacked {
                path,
                model_name: model.modelName.clone(),
                guid: model.guid.clone(),
                variables,
                by_name,
                default_step,
                binary,
                resources: resources.is_dir().then_some(resources),
                _library: library,
                _dir: dir,
            }),
        })
    }

    /// The `.fmu` file.
    pub fn path(&self) -> &Path {
        &self.files.path
    }

    /// Calls `fmi2Instantiate` (Co-Simulation) on the loaded binary: a new, independent unit.
    pub fn instantiate(
        &self,
        instance_name: &str,
        options: LoadOptions,
    ) -> Result<Unit, RunnerError> {
        check_instance_name(instance_name)?;
        let files = &self.files;
        let path = files.path.clone();
        let logger = Arc::new(UnitLogger {
            unit: instance_name.to_owned(),
            echo: options.echo,
            messages: Mutex::new(VecDeque::new()),
        });
        let sink = Arc::clone(&logger);
        let fmu = Instance::instantiate(InstantiateArgs {
            binary: &files.binary,
            instance_name,
            guid: &files.guid,
            resource_url: files.resources.as_deref().and_then(fmi2::directory_url),
            logging_on: options.logging_on,
            log: Box::new(move |status, category, message| {
                sink.log_message(status, category, message)
            }),
        })
        .map_err(|e| match e {
            InstantiateError::Null => RunnerError::Instantiate {
                unit: instance_name.to_owned(),
                messages: drain_messages(&logger),
            },
            InstantiateError::Load(reason) => RunnerError::Load {
                path: path.clone(),
                reason,
            },
        })?;
        Ok(Unit {
            fmu: ManuallyDrop::new(fmu),
            name: instance_name.to_owned(),
            logger,
            state: Cell::new(UnitState::Instantiated),
            time: Cell::new(None),
            files: Arc::clone(files),
            start_log: Vec::new(),
        })
    }
}

impl Unit {
    /// Loads an FMU with the default [`LoadOptions`] (logging on, warnings and errors
    /// echoed to stderr).
    pub fn load(fmu_path: &Path, instance_name: &str) -> Result<Unit, RunnerError> {
        Unit::load_with(fmu_path, instance_name, LoadOptions::default())
    }

    /// Unzips the FMU, parses its `modelDescription.xml`, loads the platform binary and
    /// calls `fmi2Instantiate` (Co-Simulation): [`Fmu::open`] then [`Fmu::instantiate`].
    pub fn load_with(
        fmu_path: &Path,
        instance_name: &str,
        options: LoadOptions,
    ) -> Result<Unit, RunnerError> {
        check_instance_name(instance_name)?;
        Fmu::open(fmu_path)?.instantiate(instance_name, options)
    }

    /// The instance name.    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The `.fmu` file this unit was loaded from.
    pub fn path(&self) -> &Path {
        &self.files.path
    }

    /// `modelName` from the model description.
    pub fn model_name(&self) -> &str {
        &self.files.model_name
    }

    /// `DefaultExperiment/@stepSize`, when given.
    pub fn default_step(&self) -> Option<f64> {
        self.files.default_step
    }

    pub fn state(&self) -> UnitState {
        self.state.get()
    }

    /// Every variable, in model-description order.
    pub fn variables(&self) -> &[Variable] {
        &self.files.variables
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Result<&Variable, RunnerError> {
        self.files
            .by_name
            .get(name)
            .and_then(|&i| self.files.variables.get(i))
            .ok_or_else(|| RunnerError::VariableNotFound {
                unit: self.name.clone(),
                name: name.to_owned(),
            })
    }

    pub fn inputs(&self) -> impl Iterator<Item = &Variable> {
        self.files
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Input)
    }

    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.files
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    /// Whether some output depends directly on this input (undeclared dependencies count
    /// as "depends on all inputs").
    pub fn has_direct_feedthrough(&self, input: &str) -> bool {
        self.outputs().any(|o| match &o.dependencies {
            None => true,
            Some(list) => list.iter().any(|d| d == input),
        })
    }

    /// The messages the FMU logged so far (those attached to a returned error are no
    /// longer here).
    pub fn messages(&self) -> Vec<LogMessage> {
        let guard = self
            .logger
            .messages
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        guard.iter().cloned().collect()
    }

    /// Ok and Warning pass; anything else moves the unit to Failed or Fatal and is the error
    /// (inline: it is on every call of a step, and a status that passes costs one compare).
    #[inline]
    fn check(&self, call: &'static str, status: Status) -> Result<(), RunnerError> {
        match status {
            Status::Ok | Status::Warning => Ok(()),
            other => Err(self.failed(call, other)),
        }
    }

    #[cold]
    #[inline(never)]
    fn failed(&self, call: &'static str, other: Status) -> RunnerError {
        match other {
            Status::Fatal => self.state.set(UnitState::Fatal),
            Status::Error | Status::Invalid(_) => self.state.set(UnitState::Failed),
            Status::Discard | Status::Pending | Status::Ok | Status::Warning => {}
        }
        RunnerError::Fmi {
            unit: self.name.clone(),
            call,
            status: other.name(),
            time: self.time.get(),
            messages: drain_messages(&self.logger),
        }
    }

    fn state_error(&self, message: String) -> RunnerError {
        RunnerError::State {
            unit: self.name.clone(),
            message,
        }
    }

    #[inline(always)]
    fn require_usable(&self, what: &str) -> Result<(), RunnerError> {
        match self.state.get() {
            UnitState::Failed | UnitState::Fatal | UnitState::Terminated => {
                Err(self.unusable(what))
            }
            _ => Ok(()),
        }
    }

    #[cold]
    #[inline(never)]
    fn unusable(&self, what: &str) -> RunnerError {
        self.state_error(format!("cannot {what}: the unit is {:?}", self.state.get()))
    }

    fn typed(&self, name: &str, kinds: &[VarKind]) -> Result<&Variable, RunnerError> {
        let v = self.variable(name)?;
        if kinds.contains(&v.kind) {
            Ok(v)
        } else {
            Err(RunnerError::TypeMismatch {
                unit: self.name.clone(),
                name: name.to_owned(),
                expected: kinds.first().copied().unwrap_or(VarKind::Real),
                actual: v.kind,
            })
        }
    }

    /// Checks that the variable may be set in the current state (FMI 2.0, section 4.2.4:
    /// inputs always, tunable parameters until termination, fixed parameters and other
    /// `exact`/`approx` start values only before initialization ends).
    fn settable(&self, name: &str, kinds: &[VarKind]) -> Result<u32, RunnerError> {
        self.require_usable("set a variable")?;
        let v = self.typed(name, kinds)?;
        let before_init = matches!(
            self.state.get(),
            UnitState::Instantiated | UnitState::InitializationMode
        );
        let refuse = |reason: &'static str| RunnerError::NotSettable {
            unit: self.name.clone(),
            name: name.to_owned(),
            causality: v.causality,
            reason,
        };
        if v.variability == Variability::Constant {
            return Err(refuse("it is a constant"));
        }
        match v.causality {
            Causality::Input => {}
            Causality::Parameter => {
                if v.variability != Variability::Tunable && !before_init {
                    return Err(refuse(
                        "a fixed parameter can only be set before initialization ends",
                    ));
                }
            }
            Causality::Local => {
                if !v.start_settable || !before_init {
                    return Err(refuse(
                        "a local variable can only get a start value (initial = exact or approx) before initialization",
                    ));
                }
            }
            Causality::Output | Causality::CalculatedParameter | Causality::Independent => {
                return Err(refuse("it is computed by the FMU"));
            }
        }
        Ok(v.value_reference)
    }

    pub fn get_real(&self, name: &str) -> Result<f64, RunnerError> {
        let vr = self.typed(name, &[VarKind::Real])?.value_reference;
        let mut out = [0.0];
        self.get_reals(&[vr], &mut out)?;
        Ok(out[0])
    }

    /// Integer or Enumeration.
    pub fn get_integer(&self, name: &str) -> Result<i32, RunnerError> {
        let vr = self
            .typed(name, &[VarKind::Integer, VarKind::Enumeration])?
            .value_reference;
        let mut out = [0];
        self.get_integers(&[vr], &mut out)?;
        Ok(out[0])
    }

    pub fn get_boolean(&self, name: &str) -> Result<bool, RunnerError> {
        let vr = self.typed(name, &[VarKind::Boolean])?.value_reference;
        let mut out = [0];
        self.get_booleans(&[vr], &mut out)?;
        Ok(out[0] != FMI2_FALSE)
    }

    pub fn set_real(&mut self, name: &str, value: f64) -> Result<(), RunnerError> {
        let vr = self.settable(name, &[VarKind::Real])?;
        self.log_start(vr, b'r', &value.to_bits().to_le_bytes());
        self.set_reals(&[vr], &[value])
    }

    /// Integer or Enumeration.
    pub fn set_integer(&mut self, name: &str, value: i32) -> Result<(), RunnerError> {
        let vr = self.settable(name, &[VarKind::Integer, VarKind::Enumeration])?;
        self.log_start(vr, b'i', &value.to_le_bytes());
        self.set_integers(&[vr], &[value])
    }

    pub fn set_boolean(&mut self, name: &str, value: bool) -> Result<(), RunnerError> {
        let vr = self.settable(name, &[VarKind::Boolean])?;
        self.log_start(vr, b'b', &[u8::from(value)]);
        self.set_booleans(&[vr], &[if value { FMI2_TRUE } else { FMI2_FALSE }])
    }

    /// Appends a set made before initialization to [`Unit::start_log`].
    fn log_start(&mut self, vr: ValueReference, kind: u8, value: &[u8]) {
        if self.state.get() == UnitState::Instantiated {
            self.start_log.extend_from_slice(&vr.to_le_bytes());
            self.start_log.push(kind);
            self.start_log
                .extend_from_slice(&(value.len() as u64).to_le_bytes());
            self.start_log.extend_from_slice(value);
        }
    }

    /// Every value set by name before initialization, in order (value reference, type tag,
    /// length, bytes of the value).
    pub(crate) fn start_log(&self) -> &[u8] {
        &self.start_log
    }

    /// What identifies the unit's FMU: its GUID and the path of its binary (in the extraction
    /// cache that path names the archive's content hash).
    pub(crate) fn identity(&self) -> (&str, &Path) {
        (&self.files.guid, &self.files.binary)
    }

    /// The unit's present state, serialized (`fmi2GetFMUstate`, `fmi2SerializeFMUstate`); the
    /// unit must be initialized (a warm start restores a post-initialization state).
    pub fn save_state(&self) -> Result<SavedState, RunnerError> {
        self.expect_state(UnitState::Initialized, "save its state")?;
        let bytes = self
            .fmu
            .serialize_state()
            .map_err(|failure| self.state_failure(failure))?;
        Ok(SavedState {
            bytes,
            time: self.time.get(),
        })
    }

    /// Restores a post-initialization state of another instance of the same FMU
    /// ([`Unit::save_state`]; `fmi2DeSerializeFMUstate`, `fmi2SetFMUstate`) into this one,
    /// which then is initialized, without the calls of initialization. The unit must be
    /// instantiated or in initialization mode.
    pub fn restore_state(&mut self, saved: &SavedState) -> Result<(), RunnerError> {
        match self.state.get() {
            UnitState::Instantiated | UnitState::InitializationMode => {}
            other => {
                return Err(
                    self.state_error(format!("cannot restore a state: the unit is {other:?}"))
                )
            }
        }
        self.fmu
            .restore_serialized_state(&saved.bytes)
            .map_err(|failure| self.state_failure(failure))?;
        self.time.set(saved.time);
        self.state.set(UnitState::Initialized);
        Ok(())
    }

    fn state_failure(&self, (call, status): fmi2::StateFailure) -> RunnerError {
        match status {
            Some(status) => self.failed(call, status),
            None => RunnerError::Unsupported {
                path: self.files.path.clone(),
                reason: format!(
                    "the binary does not export {call} and the other FMU-state functions"
                ),
            },
        }
    }

    pub fn set_string(&mut self, name: &str, value: &str) -> Result<(), RunnerError> {
        let vr = self.settable(name, &[VarKind::String])?;
        self.log_start(vr, b's', value.as_bytes());
        let text = CString::new(value).map_err(|_| RunnerError::InvalidValue {
            unit: self.name.clone(),
            name: name.to_owned(),
            value: value.escape_debug().to_string(),
            kind: VarKind::String,
        })?;
        let status = self.fmu.set_string(&[vr], &[text]);
        self.check("fmi2SetString", status)
    }

    /// Sets a variable from text, parsed as the variable's type: a number for Real,
    /// an integer for Integer and Enumeration, `true`/`false`/`1`/`0` for Boolean, the
    /// text itself for String.
    pub fn set_from_str(&mut self, name: &str, value: &str) -> Result<(), RunnerError> {
        let kind = self.variable(name)?.kind;
        let invalid = || RunnerError::InvalidValue {
            unit: self.name.clone(),
            name: name.to_owned(),
            value: value.to_owned(),
            kind,
        };
        let text = value.trim();
        match kind {
            VarKind::Real => {
                let v: f64 = text.parse().map_err(|_| invalid())?;
                self.set_real(name, v)
            }
            VarKind::Integer | VarKind::Enumeration => {
                let v: i32 = text.parse().map_err(|_| invalid())?;
                self.set_integer(name, v)
            }
            VarKind::Boolean => {
                let v = match text {
                    "true" | "1" => true,
                    "false" | "0" => false,
                    _ => return Err(invalid()),
                };
                self.set_boolean(name, v)
            }
            VarKind::String => self.set_string(name, value),
        }
    }

    #[inline(always)]
    pub(crate) fn get_reals(
        &self,
        vrs: &[ValueReference],
        out: &mut [f64],
    ) -> Result<(), RunnerError> {
        if vrs.is_empty() {
            return Ok(());
        }
        self.require_usable("get values")?;
        let status = self.fmu.get_real(vrs, out);
        self.check("fmi2GetReal", status)
    }

    pub(crate) fn get_integers(
        &self,
        vrs: &[ValueReference],
        out: &mut [i32],
    ) -> Result<(), RunnerError> {
        if vrs.is_empty() {
            return Ok(());
        }
        self.require_usable("get values")?;
        let status = self.fmu.get_integer(vrs, out);
        self.check("fmi2GetInteger", status)
    }

    pub(crate) fn get_booleans(
        &self,
        vrs: &[ValueReference],
        out: &mut [i32],
    ) -> Result<(), RunnerError> {
        if vrs.is_empty() {
            return Ok(());
        }
        self.require_usable("get values")?;
        let status = self.fmu.get_boolean(vrs, out);
        self.check("fmi2GetBoolean", status)
    }

    #[inline(always)]
    pub(crate) fn set_reals(
        &self,
        vrs: &[ValueReference],
        values: &[f64],
    ) -> Result<(), RunnerError> {
        if vrs.is_empty() {
            return Ok(());
        }
        let status = self.fmu.set_real(vrs, values);
        self.check("fmi2SetReal", status)
    }

    pub(crate) fn set_integers(
        &self,
        vrs: &[ValueReference],
        values: &[i32],
    ) -> Result<(), RunnerError> {
        if vrs.is_empty() {
            return Ok(());
        }
        let status = self.fmu.set_integer(vrs, values);
        self.check("fmi2SetInteger", status)
    }

    pub(crate) fn set_booleans(
        &self,
        vrs: &[ValueReference],
        values: &[i32],
    ) -> Result<(), RunnerError> {
        if vrs.is_empty() {
            return Ok(());
        }
        let status = self.fmu.set_boolean(vrs, values);
        self.check("fmi2SetBoolean", status)
    }

    fn expect_state(&self, wanted: UnitState, what: &str) -> Result<(), RunnerError> {
        if self.state.get() == wanted {
            Ok(())
        } else {
            Err(self.state_error(format!(
                "cannot {what}: the unit is {:?}, not {wanted:?}",
                self.state.get()
            )))
        }
    }

    /// `fmi2SetupExperiment` (no tolerance).
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), RunnerError> {
        self.expect_state(UnitState::Instantiated, "set up the experiment")?;
        self.time.set(Some(start));
        let status = self.fmu.setup_experiment(start, stop);
        self.check("fmi2SetupExperiment", status)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization(&mut self) -> Result<(), RunnerError> {
        self.expect_state(UnitState::Instantiated, "enter initialization mode")?;
        let status = self.fmu.enter_initialization_mode();
        self.check("fmi2EnterInitializationMode", status)?;
        self.state.set(UnitState::InitializationMode);
        Ok(())
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization(&mut self) -> Result<(), RunnerError> {
        self.expect_state(UnitState::InitializationMode, "exit initialization mode")?;
        let status = self.fmu.exit_initialization_mode();
        self.check("fmi2ExitInitializationMode", status)?;
        self.state.set(UnitState::Initialized);
        Ok(())
    }

    /// `fmi2SetupExperiment(start, stop)`, then enter and exit initialization mode.
    pub fn setup(&mut self, start: f64, stop: f64) -> Result<(), RunnerError> {
        self.setup_experiment(start, Some(stop))?;
        self.enter_initialization()?;
        self.exit_initialization()
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`. `fmi2Discard` is an
    /// error too: the runner does not retry with a shorter step.
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), RunnerError> {
        self.expect_state(UnitState::Initialized, "step")?;
        self.step(t, h)
    }

    #[inline]
    pub(crate) fn step(&self, t: f64, h: f64) -> Result<(), RunnerError> {
        self.time.set(Some(t));
        let status = self.fmu.do_step(t, h);
        self.check("fmi2DoStep", status)
    }

    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), RunnerError> {
        self.expect_state(UnitState::Initialized, "terminate")?;
        let status = self.fmu.terminate();
        self.check("fmi2Terminate", status)?;
        self.state.set(UnitState::Terminated);
        Ok(())
    }
}

fn drain_messages(logger: &UnitLogger) -> Vec<String> {
    let mut guard = logger.messages.lock().unwrap_or_else(|e| e.into_inner());
    let skip = guard.len().saturating_sub(MESSAGES_ATTACHED);
    guard.drain(..).skip(skip).map(|m| m.to_string()).collect()
}

impl fmt::Debug for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Unit")
            .field("name", &self.name)
            .field("path", &self.files.path)
            .field("model_name", &self.files.model_name)
            .field("state", &self.state.get())
            .field("variables", &self.files.variables.len())
            .finish()
    }
}

impl Drop for Unit {
    fn drop(&mut self) {
        match self.state.get() {
            UnitState::Fatal => {
                // Leak the instance, its callbacks and its binary: FMI 2.0 forbids even
                // fmi2FreeInstance after fmi2Fatal.
                // SAFETY: `fmu` is not used after this point.
                unsafe { ManuallyDrop::take(&mut self.fmu) }.leak();
                return;
            }
            UnitState::Initialized => {
                let _ = self.fmu.terminate();
            }
            _ => {}
        }
        // SAFETY: `fmu` is not used after this point; dropping it frees the instance, then
        // its callbacks, and unloads the binary.
        unsafe { ManuallyDrop::drop(&mut self.fmu) }
    }
}
