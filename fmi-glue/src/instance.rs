//! The instance behind an `fmi2Component` / `fmi3Instance`, the registry of live instances, and
//! the one dispatch routine every instance function of both FMI versions goes through.
//!
//! **Handles, not addresses.** The handle given to the master (and every saved FMU state) is an
//! opaque, never-reused number from a process-wide counter, looked up in a registry behind a
//! `Mutex`, with a lock-free table of the registered handles in front of it (`Slot`: a handle is
//! in it from registration until just before it leaves the registry). A NULL, foreign, stale
//! (freed), wrong-model or wrong-FMI-version handle is therefore rejected without ever being
//! dereferenced, even if the allocator has reused the freed memory. The instance itself still
//! carries a magic cookie, its handle and its type's key, checked after the lookup, as a guard
//! against memory corruption.
//!
//! **One instance type for both versions.** [`Instance`] is generic over the life-cycle state
//! type ([`Lifecycle`]: `fmi2::ModelState` or `fmi3::ModelState`); the registry key includes it,
//! so an FMI 2 handle passed to an `fmi3*` function of the same library is an unknown handle.

use std::any::{Any, TypeId};
use std::collections::BTreeMap;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{fence, AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use crate::logger::{Logger, Status};
use crate::model::{CoSimModel, DirectReal, Experiment, ModelError};
use crate::requests::RequestCache;
use crate::state_bytes::{StateReader, StateWriter};
use crate::variables::{state_derivatives, SetPhase, ValueReference, VarType, Variable};

const STATE_FORMAT_VERSION: u32 = 2;

/// First handle value and distance between handles (so that handles look like aligned pointers
/// to tools that print them, and small integers such as 1 are never valid).
const HANDLE_BASE: usize = 0x0f31_0000;
const HANDLE_STRIDE: usize = 0x10;
static NEXT_HANDLE: AtomicUsize = AtomicUsize::new(0);

/// Every FMU binary in a process has its own copy of this crate, so its own counter: the page
/// number of that counter, in the upper half of the handle, keeps one FMU's handles from being
/// valid handles of another FMU loaded beside it (a master that mixes up two units gets an
/// error, not the other unit's instance).
pub(crate) fn new_handle() -> usize {
    let library = (std::ptr::addr_of!(NEXT_HANDLE) as usize >> 12)
        .checked_shl(32)
        .unwrap_or(0);
    library.wrapping_add(HANDLE_BASE + NEXT_HANDLE.fetch_add(1, Ordering::Relaxed) * HANDLE_STRIDE)
}

/// Which interface an instance was created for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Interface {
    /// Model Exchange: the master integrates the continuous states.
    ModelExchange,
    /// Co-Simulation: the FMU integrates between communication points.
    CoSimulation,
}

impl Interface {
    /// Name used in messages.
    pub fn name(self) -> &'static str {
        match self {
            Interface::ModelExchange => "Model Exchange",
            Interface::CoSimulation => "Co-Simulation",
        }
    }
    fn code(self) -> u8 {
        match self {
            Interface::ModelExchange => 1,
            Interface::CoSimulation => 2,
        }
    }
    fn from_code(c: u8) -> Option<Interface> {
        match c {
            1 => Some(Interface::ModelExchange),
            2 => Some(Interface::CoSimulation),
            _ => None,
        }
    }
}

/// A life-cycle state enum of one FMI version.
pub(crate) trait Lifecycle: Copy + Eq + Send + std::fmt::Debug + 'static {
    /// Magic cookie of instances and serialized states of this version.
    const MAGIC: u64;
    /// After instantiation / reset.
    const INSTANTIATED: Self;
    /// After a call returned Error.
    const ERROR: Self;
    /// After a call returned Fatal.
    const FATAL: Self;
    /// After `EnterInitializationMode`.
    const INITIALIZATION_MODE: Self;
    /// Co-Simulation after initialization and after a complete step.
    const STEPPING: Self;
    /// Co-Simulation after a discarded step (FMI 2: StepFailed; FMI 3: still Step Mode).
    const AFTER_DISCARD: Self;
    /// Model Exchange Event Mode.
    const EVENT_MODE: Self;
    /// Model Exchange Continuous-Time Mode.
    const CONTINUOUS_TIME_MODE: Self;
    /// After `Terminate`.
    const TERMINATED: Self;
    /// Name used in messages.
    fn name(self) -> &'static str;
    /// Code used in serialized FMU states.
    fn code(self) -> u16;
    /// Inverse of [`Lifecycle::code`].
    fn from_code(code: u16) -> Option<Self>;
    /// Which variable-settability rules apply in this state (None: nothing can be set).
    fn set_phase(self) -> Option<SetPhase>;
    /// Every state, in the standard's order.
    fn all() -> &'static [Self];
    /// The version's name of a variable type in messages (`Real` in FMI 2, `Float64` in FMI 3).
    fn type_name(ty: crate::variables::VarType) -> &'static str;
}

/// Generates a version's life-cycle state type: the `ModelState` enum (one bit per state, in
/// the given order), `ALL_STATES`, `ModelState::name`, the `StateMask` set type and the
/// [`Lifecycle`] implementation (which state follows initialization, a discarded step, ...,
/// and which settability rules apply where).
macro_rules! life_cycle_states {
    (
        magic: $magic:expr,
        states: [$($(#[$doc:meta])* $state:ident = $bit:literal),* $(,)?],
        instantiated: $inst:ident,
        initialization_mode: $init:ident,
        stepping: $step:ident,
        after_discard: $discard:ident,
        event_mode: $event:ident,
        continuous_time_mode: $ct:ident,
        terminated: $term:ident,
        type_names: [$real:literal, $integer:literal, $boolean:literal, $string:literal] $(,)?
    ) => {
        /// Life-cycle state of an instance.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
        #[repr(u16)]
        pub enum ModelState {
            $($(#[$doc])* $state = 1 << $bit,)*
        }

        const ALL_STATES: [ModelState; [$(ModelState::$state),*].len()] = [$(ModelState::$state),*];

        impl ModelState {
            /// Name used in messages.
            pub fn name(self) -> &'static str {
                match self {
                    $(ModelState::$state => stringify!($state),)*
                }
            }
        }

        impl $crate::instance::Lifecycle for ModelState {
            const MAGIC: u64 = $magic;
            const INSTANTIATED: Self = ModelState::$inst;
            const ERROR: Self = ModelState::Error;
            const FATAL: Self = ModelState::Fatal;
            const INITIALIZATION_MODE: Self = ModelState::$init;
            const STEPPING: Self = ModelState::$step;
            const AFTER_DISCARD: Self = ModelState::$discard;
            const EVENT_MODE: Self = ModelState::$event;
            const CONTINUOUS_TIME_MODE: Self = ModelState::$ct;
            const TERMINATED: Self = ModelState::$term;
            fn name(self) -> &'static str {
                ModelState::name(self)
            }
            fn code(self) -> u16 {
                self as u16
            }
            fn from_code(code: u16) -> Option<ModelState> {
                ALL_STATES.into_iter().find(|s| *s as u16 == code)
            }
            fn all() -> &'static [Self] {
                &ALL_STATES
            }
            fn type_name(ty: $crate::variables::VarType) -> &'static str {
                use $crate::variables::VarType;
                match ty {
                    VarType::Real => $real,
                    VarType::Integer => $integer,
                    VarType::Boolean => $boolean,
                    VarType::String => $string,
                }
            }
            #[inline]
            fn set_phase(self) -> Option<$crate::variables::SetPhase> {
                use $crate::variables::SetPhase;
                match self {
                    ModelState::$inst => Some(SetPhase::Instantiated),
                    ModelState::$init => Some(SetPhase::Initialization),
                    ModelState::$step | ModelState::$event => Some(SetPhase::Stepping),
                    ModelState::$ct => Some(SetPhase::ContinuousTime),
                    _ => None,
                }
            }
        }

        /// A set of [`ModelState`]s.
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub struct StateMask(u16);

        impl StateMask {
            /// Whether `s` is in the set.
            #[inline]
            pub const fn contains(self, s: ModelState) -> bool {
                self.0 & (s as u16) != 0
            }
        }
    };
}

pub(crate) use life_cycle_states;

/// An instance function of one FMI version, as data.
pub(crate) trait ApiFunction: Copy {
    /// The version's life-cycle state.
    type State: Lifecycle;
    /// The C name.
    fn name(self) -> &'static str;
    /// Whether the function may be called in `state`.
    fn allowed_in(self, state: Self::State) -> bool;
    /// `Some(i)` if the function belongs to interface `i` only.
    fn interface_only(self) -> Option<Interface>;
}

struct Entry {
    address: usize,
    key: TypeId,
}

static REGISTRY: Mutex<BTreeMap<usize, Entry>> = Mutex::new(BTreeMap::new());

/// Slots of the table of registered handles (handles are `HANDLE_STRIDE` apart, so the
/// instances alive at one time, which have recent handles, land in different slots).
const TABLE_SLOTS: usize = 64;

/// One slot of [`TABLE`]: a registered handle and the address of its instance. Written only
/// under the registry lock (when an instance is registered or looked up in the registry, and
/// cleared before it leaves the registry), read without the lock as a sequence lock: `handle`
/// is 0 while the slot is rewritten, and a read counts only if it saw the same handle before and
/// after the address. So the hot path (every call of a master's step loop) takes no lock and no
/// thread-local access. A master that frees an instance on one thread while it calls it on
/// another breaks FMI's rule against concurrent calls on one instance; the registry lookup is no
/// safer against that (it drops the lock before the call too).
struct Slot {
    handle: AtomicUsize,
    address: AtomicUsize,
}

impl Slot {
    /// Points the slot at `handle`'s instance (under the registry lock).
    fn fill(&self, handle: usize, address: usize) {
        self.handle.store(0, Ordering::Relaxed);
        fence(Ordering::Release);
        self.address.store(address, Ordering::Relaxed);
        self.handle.store(handle, Ordering::Release);
    }

    /// Empties the slot if it holds `handle` (under the registry lock, before the instance
    /// leaves the registry).
    fn clear(&self, handle: usize) {
        if self.handle.load(Ordering::Relaxed) == handle {
            self.handle.store(0, Ordering::Release);
        }
    }

    /// The address the slot holds for `handle` (never 0, the empty slot's value), if it holds
    /// `handle` throughout the read.
    #[inline(always)]
    fn address_of(&self, handle: usize) -> Option<usize> {
        if handle == 0 || self.handle.load(Ordering::Acquire) != handle {
            return None;
        }
        let address = self.address.load(Ordering::Relaxed);
        fence(Ordering::Acquire);
        (self.handle.load(Ordering::Relaxed) == handle).then_some(address)
    }
}

/// The registered handles by slot (see [`Slot`]); a handle not found here is looked up in the
/// registry.
static TABLE: [Slot; TABLE_SLOTS] = [const {
    Slot {
        handle: AtomicUsize::new(0),
        address: AtomicUsize::new(0),
    }
}; TABLE_SLOTS];

#[inline(always)]
fn slot_of(handle: usize) -> &'static Slot {
    &TABLE[(handle / HANDLE_STRIDE) % TABLE_SLOTS]
}

/// The first fields of every [`Instance`], whatever its model (`#[repr(C)]` on both): what a
/// lookup through [`TABLE`] checks before it takes the address as an `Instance<M, S>`.
#[repr(C)]
struct Header {
    magic: u64,
    handle: usize,
    /// `TypeId` of the `Instance<M, S>` (as the registry's key).
    key: TypeId,
}

fn registry() -> std::sync::MutexGuard<'static, BTreeMap<usize, Entry>> {
    REGISTRY.lock().unwrap_or_else(PoisonError::into_inner)
}

/// Frees the model types' value-reference indexes (instances keep their own copies), and the
/// registry's map when no instance is left (an emptied map keeps its root node): the unload
/// hook's part of the glue (`crate::unload`). A host's instances that were never freed stay
/// registered.
pub(crate) fn release_registry() {
    let indexes = std::mem::take(&mut *INDEXES.lock().unwrap_or_else(PoisonError::into_inner));
    drop(indexes);
    let mut reg = registry();
    if reg.is_empty() {
        let emptied = std::mem::take(&mut *reg);
        drop(reg);
        drop(emptied);
    }
}

/// What `GetFMUstate` copies and `SetFMUstate` restores.
#[derive(Clone)]
pub(crate) struct Core<M, S> {
    pub model: M,
    pub state: S,
    pub interface: Interface,
    pub time: f64,
    pub last_successful_time: f64,
    pub terminate_requested: bool,
    pub experiment: Experiment,
    pub first_step: Option<f64>,
}

impl<M: CoSimModel, S: Lifecycle> Core<M, S> {
    pub fn fresh(model: M, interface: Interface) -> Core<M, S> {
        Core {
            model,
            state: S::INSTANTIATED,
            interface,
            time: 0.0,
            last_successful_time: 0.0,
            terminate_requested: false,
            experiment: Experiment {
                start_time: 0.0,
                stop_time: None,
                tolerance: None,
            },
            first_step: None,
        }
    }

    /// In place, what [`Core::fresh`] makes of this core's model and interface (for `Reset`:
    /// no copy of the model, which a unit may keep large tables in).
    pub fn refresh(&mut self) {
        let Core {
            model: _,
            state,
            interface: _,
            time,
            last_successful_time,
            terminate_requested,
            experiment,
            first_step,
        } = self;
        *state = S::INSTANTIATED;
        *time = 0.0;
        *last_successful_time = 0.0;
        *terminate_requested = false;
        *experiment = Experiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
        };
        *first_step = None;
    }

    /// Glue header + the model's own bytes.
    pub fn serialize(&self) -> Result<Vec<u8>, String> {
        let model = self.model.serialize_state()?;
        let mut w = StateWriter::new();
        w.u64(S::MAGIC)
            .u32(STATE_FORMAT_VERSION)
            .str(M::INSTANTIATION_TOKEN.as_str())
            .u8(self.interface.code())
            .u16(self.state.code())
            .f64(self.time)
            .f64(self.last_successful_time)
            .bool(self.terminate_requested)
            .f64(self.experiment.start_time)
            .opt_f64(self.experiment.stop_time)
            .opt_f64(self.experiment.tolerance)
            .opt_f64(self.first_step)
            .bytes(&model);
        Ok(w.finish())
    }

    /// Inverse of [`Core::serialize`]; `interface` is the instance's own (a state saved by a
    /// Model Exchange instance cannot be restored into a Co-Simulation one).
    pub fn deserialize(bytes: &[u8], interface: Interface) -> Result<Core<M, S>, String> {
        let mut r = StateReader::new(bytes);
        if r.u64()? != S::MAGIC {
            return Err(
                "not a serialized FMU state of this FMU and FMI version (bad magic)".into(),
            );
        }
        let version = r.u32()?;
        if version != STATE_FORMAT_VERSION {
            return Err(format!("unsupported serialized state format {version}"));
        }
        let token = r.string()?;
        if token != M::INSTANTIATION_TOKEN.as_str() {
            return Err(format!(
                "serialized state belongs to {token}, this FMU is {}",
                M::INSTANTIATION_TOKEN
            ));
        }
        let saved_interface =
            Interface::from_code(r.u8()?).ok_or("serialized state: bad interface code")?;
        if saved_interface != interface {
            return Err(format!(
                "serialized state was saved by a {} instance, this instance is {}",
                saved_interface.name(),
                interface.name()
            ));
        }
        let code = r.u16()?;
        let state = S::from_code(code)
            .filter(|s| *s != S::FATAL)
            .ok_or_else(|| format!("serialized state: bad life-cycle state {code}"))?;
        let time = r.f64()?;
        let last_successful_time = r.f64()?;
        let terminate_requested = r.bool()?;
        let experiment = Experiment {
            start_time: r.f64()?,
            stop_time: r.opt_f64()?,
            tolerance: r.opt_f64()?,
        };
        let first_step = r.opt_f64()?;
        // Only a state this FMU wrote passes the checks above, but the bytes come through the
        // host: a time that is not a number would make every later time check pass or fail
        // for the wrong reason.
        let times = [
            ("time", Some(time)),
            ("last successful time", Some(last_successful_time)),
            ("start time", Some(experiment.start_time)),
            ("stop time", experiment.stop_time),
            ("tolerance", experiment.tolerance),
            ("first step", first_step),
        ];
        if let Some((name, v)) = times
            .into_iter()
            .find_map(|(name, v)| v.filter(|v| !v.is_finite()).map(|v| (name, v)))
        {
            return Err(format!("serialized state: {name} {v} is not finite"));
        }
        let model = M::deserialize_state(r.bytes()?)?;
        r.finish()?;
        Ok(Core {
            model,
            state,
            interface,
            time,
            last_successful_time,
            terminate_requested,
            experiment,
            first_step,
        })
    }
}

#[repr(C)]
pub(crate) struct Instance<M: CoSimModel, S: Lifecycle> {
    /// First, at the same place in every instance (see [`Header`]).
    header: Header,
    pub logger: Logger,
    pub core: Core<M, S>,
    /// Something changed since the last `calculate_values`.
    pub dirty: bool,
    /// Value reference → index in `M::VARIABLES` (see [`VrIndex`]).
    pub(crate) index: VrIndex,
    /// The last Real gets and sets copied wholly through the model's banks, for the next
    /// identical request (see [`crate::requests`]).
    pub(crate) resolved_gets: RequestCache,
    pub(crate) resolved_sets: RequestCache,
    /// Number of continuous states (Model Exchange).
    pub n_states: usize,
    /// Value reference of the implicit independent variable `time` (FMI 3 XMLs of tables that
    /// declare none), read as the instance's time.
    pub implicit_time: Option<ValueReference>,
    /// Strings returned by the last string getter (valid until the next one).
    pub strings: Vec<CString>,
    /// Saved FMU states by handle.
    pub fmu_states: BTreeMap<usize, Core<M, S>>,
}

/// A failed call: the status it returns and the message logged.
pub(crate) enum Fail {
    Error(String),
    Fatal(String),
}

impl From<String> for Fail {
    fn from(s: String) -> Fail {
        Fail::Error(s)
    }
}

impl From<&str> for Fail {
    fn from(s: &str) -> Fail {
        Fail::Error(s.to_string())
    }
}

impl From<ModelError> for Fail {
    fn from(e: ModelError) -> Fail {
        match e {
            ModelError::Error(m) => Fail::Error(m),
            ModelError::Fatal(m) => Fail::Fatal(m),
        }
    }
}

pub(crate) type Res = Result<Status, Fail>;

/// Text of a panic payload.
pub(crate) fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(non-string panic payload)".to_string()
    }
}

/// What the getters and setters check about one value reference, looked up once: its table
/// position, and in one byte its type and the set phases in which it may be set, so that a
/// request's check is a load, an `and` and a compare per value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct VrEntry {
    /// Position in `M::VARIABLES` (`u32::MAX`: no variable).
    index: u32,
    /// [`VrEntry::type_bit`] of the type, and the [`SetPhase::bit`]s (shifted by
    /// [`VrEntry::PHASE_SHIFT`]) of the phases in which [`Variable::can_be_set_in`] holds;
    /// 0 for no variable, so that nothing fits it.
    fits: u8,
    /// The model's [`DirectReal`] bank of a Real variable kept as a plain value
    /// ([`VrEntry::NO_BANK`]: none), and its element there.
    bank: u8,
    bank_index: u16,
}

impl VrEntry {
    const NONE: VrEntry = VrEntry {
        index: u32::MAX,
        fits: 0,
        bank: Self::NO_BANK,
        bank_index: 0,
    };
    const NO_BANK: u8 = u8::MAX;
    /// The phase bits sit above the four type bits.
    const PHASE_SHIFT: u32 = 4;

    const fn type_bit(ty: VarType) -> u8 {
        1 << ty as u8
    }

    /// The bits a value reference must have to be read (`phase` None) or set in `phase` as
    /// a `ty`.
    #[inline]
    fn need(ty: VarType, phase: Option<SetPhase>) -> u8 {
        Self::type_bit(ty) | phase.map_or(0, |p| p.bit() << Self::PHASE_SHIFT)
    }

    fn of(index: usize, v: &Variable, direct: Option<DirectReal>) -> VrEntry {
        let direct = direct.filter(|d| {
            v.var_type() == VarType::Real
                && matches!(d.bank, DirectReal::SETTABLE | DirectReal::COMPUTED)
        });
        VrEntry {
            bank: direct.map_or(Self::NO_BANK, |d| d.bank),
            bank_index: direct.map_or(0, |d| d.index),
            index: index as u32,
            fits: SetPhase::ALL
                .iter()
                .filter(|p| v.can_be_set_in(**p))
                .fold(Self::type_bit(v.var_type()), |bits, p| {
                    bits | p.bit() << Self::PHASE_SHIFT
                }),
        }
    }
}

/// Value reference → [`VrEntry`]. Tables with small value references (all of ours) use a
/// dense array: every get/set looks up each of its value references, so this is on the
/// master's per-step path; sparse tables (an empty array) fall back to a map.
#[derive(Debug, Clone)]
pub(crate) struct VrIndex {
    dense: Box<[VrEntry]>,
    sparse: Option<BTreeMap<ValueReference, VrEntry>>,
}

/// The value-reference index of each model type built so far, copied for every new instance
/// (it is the same for all instances of a type: built from `M::VARIABLES` and
/// `M::direct_real`). Emptied by the unload hook ([`release_registry`]).
static INDEXES: Mutex<Vec<(TypeId, VrIndex)>> = Mutex::new(Vec::new());

impl VrIndex {
    const DENSE_LIMIT: ValueReference = 1 << 16;

    /// [`VrIndex::new`] of model `M`, built once per type and process and copied after.
    fn of_model<M: CoSimModel>() -> Self {
        let key = TypeId::of::<M>();
        let mut built = INDEXES.lock().unwrap_or_else(PoisonError::into_inner);
        if let Some((_, index)) = built.iter().find(|(k, _)| *k == key) {
            return index.clone();
        }
        let index = VrIndex::new(M::VARIABLES, M::direct_real);
        built.push((key, index.clone()));
        index
    }

    fn new(vars: &[Variable], direct: impl Fn(usize) -> Option<DirectReal>) -> Self {
        let max = vars.iter().map(|v| v.value_reference).max().unwrap_or(0);
        if max < Self::DENSE_LIMIT {
            let mut dense = vec![VrEntry::NONE; max as usize + 1];
            for (i, v) in vars.iter().enumerate() {
                dense[v.value_reference as usize] = VrEntry::of(i, v, direct(i));
            }
            VrIndex {
                dense: dense.into_boxed_slice(),
                sparse: None,
            }
        } else {
            VrIndex {
                dense: Box::new([]),
                sparse: Some(
                    vars.iter()
                        .enumerate()
                        .map(|(i, v)| (v.value_reference, VrEntry::of(i, v, direct(i))))
                        .collect(),
                ),
            }
        }
    }

    #[inline]
    fn entry(&self, vr: ValueReference) -> Option<VrEntry> {
        match self.dense.get(vr as usize) {
            Some(e) => Some(*e),
            None => self.sparse.as_ref()?.get(&vr).copied(),
        }
    }

    /// The [`DirectReal`] place `(bank, element)` of `vr` if it fits `need` (see
    /// [`VrIndex::fitting`]); a variable not kept as a plain value has the bank
    /// `VrEntry::NO_BANK`, which is no bank (the callers' bank lookup fails on it).
    #[inline(always)]
    pub(crate) fn direct(&self, vr: ValueReference, need: u8) -> Option<(usize, usize)> {
        let e = self.entry(vr)?;
        (e.fits & need == need).then_some((e.bank as usize, e.bank_index as usize))
    }

    /// The [`VrIndex::direct`] places of `vrs`, in order (the ones that have one), for a
    /// request to remember.
    pub(crate) fn places<'a>(
        &'a self,
        vrs: &'a [ValueReference],
        need: u8,
    ) -> impl Iterator<Item = (usize, usize)> + 'a {
        vrs.iter().filter_map(move |&vr| self.direct(vr, need))
    }

    fn get(&self, vr: ValueReference) -> Option<usize> {
        self.entry(vr)
            .filter(|e| e.index != u32::MAX)
            .map(|e| e.index as usize)
    }

    /// The table position of `vr` if it is a variable that can be read as a `ty` (`phase`
    /// None) or set as one in `phase`, from [`VrEntry::need`]: no message is built, so the
    /// check of a value that passes costs a load and two compares.
    #[inline]
    pub(crate) fn fitting(&self, vr: ValueReference, need: u8) -> Option<usize> {
        let e = self.entry(vr)?;
        (e.fits & need == need).then_some(e.index as usize)
    }
}

impl<M: CoSimModel, S: Lifecycle> Instance<M, S> {
    pub fn new(
        logger: Logger,
        model: M,
        interface: Interface,
        implicit_time: Option<ValueReference>,
    ) -> Instance<M, S> {
        let index = VrIndex::of_model::<M>();
        Instance {
            header: Header {
                magic: S::MAGIC,
                handle: 0,
                key: Self::key(),
            },
            logger,
            core: Core::fresh(model, interface),
            dirty: true,
            index,
            resolved_gets: RequestCache::default(),
            resolved_sets: RequestCache::default(),
            n_states: state_derivatives(M::VARIABLES).len(),
            implicit_time,
            strings: Vec::new(),
            fmu_states: BTreeMap::new(),
        }
    }

    fn key() -> TypeId {
        TypeId::of::<Instance<M, S>>()
    }

    /// Move into the registry; returns the handle.
    pub fn register(mut self: Box<Self>) -> usize {
        let handle = new_handle();
        self.header.handle = handle;
        let address = Box::into_raw(self) as usize;
        let mut reg = registry();
        reg.insert(
            handle,
            Entry {
                address,
                key: Self::key(),
            },
        );
        slot_of(handle).fill(handle, address);
        handle
    }

    /// The live instance of model `M` (and this FMI version) behind `handle`, if any.
    ///
    /// # Safety
    /// The caller must not hold another reference to the same instance (FMI forbids concurrent
    /// calls on one instance).
    #[inline(always)]
    pub unsafe fn lookup<'a>(handle: usize) -> Option<&'a mut Instance<M, S>> {
        let key = Self::key();
        let slot = slot_of(handle);
        let address = match slot.address_of(handle) {
            Some(address) => address,
            None => {
                let reg = registry();
                let e = reg.get(&handle)?;
                if e.key != key {
                    return None;
                }
                slot.fill(handle, e.address);
                e.address
            }
        };
        // SAFETY: addresses in the table and the registry come from Box::into_raw of an
        // `Instance` of some model and version, which is `#[repr(C)]` with its `Header` first, and
        // leave both before the box is freed; the header is not written while registered.
        let header = unsafe { &*(address as *const Header) };
        if header.key != key || header.magic != S::MAGIC || header.handle != handle {
            return None;
        }
        // SAFETY: the header says it is an `Instance<M, S>` (type checked by its key).
        Some(unsafe { &mut *(address as *mut Instance<M, S>) })
    }

    /// Take the instance out of the registry (for `FreeInstance`).
    pub fn unregister(handle: usize) -> Option<Box<Instance<M, S>>> {
        let mut reg = registry();
        let e = reg.get(&handle)?;
        if e.key != Self::key() {
            return None;
        }
        let address = e.address;
        slot_of(handle).clear(handle);
        reg.remove(&handle);
        drop(reg);
        // SAFETY: as in `lookup`; the entry is gone from the registry and the table, so no
        // other call can reach the box.
        let mut inst = unsafe { Box::from_raw(address as *mut Instance<M, S>) };
        inst.header.magic = 0;
        Some(inst)
    }

    /// Number of live instances of `M` (this FMI version) in this process.
    pub fn live_count() -> usize {
        registry().values().filter(|e| e.key == Self::key()).count()
    }

    /// See [`VrIndex::fitting`].
    #[inline]
    pub fn fitting(&self, vr: ValueReference, need: u8) -> Option<usize> {
        self.index.fitting(vr, need)
    }

    /// What [`Instance::fitting`] needs of a value reference read as a `ty` (`phase` None) or
    /// set as one in `phase`.
    #[inline]
    pub fn need(ty: VarType, phase: Option<SetPhase>) -> u8 {
        VrEntry::need(ty, phase)
    }

    /// The table entry for `vr`, checked to be of type `ty`.
    pub fn variable(&self, vr: ValueReference, ty: VarType) -> Result<&'static Variable, String> {
        self.variable_at(vr, ty).map(|(_, v)| v)
    }

    /// The table position and entry of `vr`, checked to be of type `ty`.
    pub fn variable_at(
        &self,
        vr: ValueReference,
        ty: VarType,
    ) -> Result<(usize, &'static Variable), String> {
        let vars: &'static [Variable] = M::VARIABLES;
        let (at, v) = self
            .index
            .get(vr)
            .and_then(|i| Some((i, vars.get(i)?)))
            .ok_or_else(|| {
                if Some(vr) == self.implicit_time {
                    format!("value reference {vr} is the independent variable time (Float64)")
                } else {
                    format!("unknown value reference {vr}")
                }
            })?;
        if v.var_type() != ty {
            return Err(format!(
                "value reference {vr} is the {} variable \"{}\", not of type {}",
                S::type_name(v.var_type()),
                v.name,
                S::type_name(ty)
            ));
        }
        Ok((at, v))
    }

    /// The message of a value that cannot be read: the variable, the state and the model's reason.
    pub fn read_error(&self, vr: ValueReference, v: &Variable, why: &str) -> String {
        format!(
            "value reference {vr} (\"{}\") cannot be read in state {}: {why}",
            v.name,
            self.core.state.name()
        )
    }

    /// The variables a getter was asked for, for the message of a refused call: the first
    /// few names (the pointer is only read if it passes the same checks as in the body).
    ///
    /// # Safety
    /// As [`crate::core::in_slice`].
    pub unsafe fn describe_vrs(&self, vrs: *const ValueReference, n: usize) -> Option<String> {
        // SAFETY: `vrs` holds `n` value references (the getter's contract); `in_slice` refuses
        // NULL or misaligned arrays.
        let vrs = unsafe { crate::core::in_slice(vrs, n, "vr[]") }.ok()?;
        const SHOWN: usize = 3;
        let names: Vec<String> = vrs
            .iter()
            .take(SHOWN)
            .map(
                |&r| match self.index.get(r).and_then(|i| M::VARIABLES.get(i)) {
                    Some(v) => format!("value reference {r} \"{}\"", v.name),
                    None => format!("value reference {r}"),
                },
            )
            .collect();
        let more = vrs.len().saturating_sub(SHOWN);
        (!names.is_empty()).then(|| {
            let mut s = names.join(", ");
            if more > 0 {
                s.push_str(&format!(" and {more} more"));
            }
            s
        })
    }

    /// Call `calculate_values` if something changed.
    pub fn refresh(&mut self) -> Result<(), Fail> {
        if self.dirty {
            self.core.model.calculate_values(&self.logger)?;
            self.dirty = false;
        }
        Ok(())
    }

    /// Which settability rules apply now.
    pub fn set_phase(&self) -> Result<SetPhase, String> {
        self.core.state.set_phase().ok_or_else(|| {
            format!(
                "variables cannot be set in state {}",
                self.core.state.name()
            )
        })
    }

    /// Check a Model Exchange array length.
    pub fn check_n_states(&self, n: usize, what: &str) -> Result<(), String> {
        if n == self.n_states {
            Ok(())
        } else {
            Err(format!(
                "{what} = {n}, but the FMU has {} continuous states",
                self.n_states
            ))
        }
    }
}

/// The single entry point for instance functions of both versions:
/// 1. resolve the handle in the registry (`None` for NULL, unknown, freed, wrong-model or
///    wrong-version handles: the caller returns Error without logging, there is no logger),
/// 2. reject functions of an interface the model or the instance does not have,
/// 3. check the life-cycle mask ("Illegal call sequence: X is not allowed in state Y"),
/// 4. run the body inside `catch_unwind` (a panic is logged and becomes Fatal),
/// 5. merge the body's status with warnings the model logged (worst wins), and move the
///    instance to the Error state on Error and to Fatal on Fatal.
///
/// # Safety
/// `handle` may be anything; it is only dereferenced if it is a live handle of `Instance<M, S>`.
pub(crate) unsafe fn dispatch<M: CoSimModel, F: ApiFunction>(
    handle: usize,
    f: F,
    subject: impl FnOnce(&Instance<M, F::State>) -> Option<String>,
    body: impl FnOnce(&mut Instance<M, F::State>) -> Res,
) -> Option<Status> {
    // SAFETY: FMI forbids concurrent calls on one instance, so no other reference exists.
    let inst = unsafe { Instance::<M, F::State>::lookup(handle) }?;
    inst.logger.take_worst();
    let mismatch = match f.interface_only() {
        Some(Interface::ModelExchange) if !M::INFO.model_exchange => Some(format!(
            "{}: Model Exchange is not supported, this FMU implements Co-Simulation only",
            f.name()
        )),
        Some(i) if i != inst.core.interface => Some(format!(
            "{}: this is a {} function, but the instance was instantiated for {}",
            f.name(),
            i.name(),
            inst.core.interface.name()
        )),
        _ => None,
    };
    let status = if let Some(m) = mismatch {
        inst.logger.status(Status::Error, m);
        Status::Error
    } else if !f.allowed_in(inst.core.state) {
        let allowed: Vec<&str> = <F::State as Lifecycle>::all()
            .iter()
            .filter(|s| f.allowed_in(**s))
            .map(|s| s.name())
            .collect();
        let subject = subject(inst).map(|s| format!(" ({s})")).unwrap_or_default();
        inst.logger.status(
            Status::Error,
            format_args!(
                "Illegal call sequence: {} is not allowed in state {}{subject}; the standard allows it in {}",
                f.name(),
                inst.core.state.name(),
                allowed.join(", ")
            ),
        );
        Status::Error
    } else {
        match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
            Ok(Ok(s)) => s,
            Ok(Err(Fail::Error(m))) => {
                inst.logger
                    .status(Status::Error, format_args!("{}: {m}", f.name()));
                Status::Error
            }
            Ok(Err(Fail::Fatal(m))) => {
                inst.logger
                    .status(Status::Fatal, format_args!("{}: {m}", f.name()));
                Status::Fatal
            }
            Err(payload) => {
                inst.logger.status(
                    Status::Fatal,
                    format_args!("{}: panic: {}", f.name(), panic_text(&*payload)),
                );
                Status::Fatal
            }
        }
    };
    let status = status.worst(inst.logger.take_worst());
    // One compare on the common path; the state change of a failed call is out of line.
    if status >= Status::Error {
        enter_failed_state(&mut inst.core.state, status);
    }
    Some(status)
}

/// The state after a call that returned Error (Error state, unless already Fatal) or Fatal.
#[cold]
#[inline(never)]
fn enter_failed_state<S: Lifecycle>(state: &mut S, status: Status) {
    let fatal = S::FATAL;
    match status {
        Status::Fatal => *state = fatal,
        Status::Error if *state != fatal => *state = S::ERROR,
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::Lag;

    #[test]
    fn an_instance_gets_the_index_its_model_builds() {
        let built = format!("{:?}", VrIndex::new(Lag::VARIABLES, Lag::direct_real));
        for round in 0..2 {
            // The first copy after a release builds the index again.
            assert_eq!(
                format!("{:?}", VrIndex::of_model::<Lag>()),
                built,
                "{round}"
            );
            assert_eq!(
                format!("{:?}", VrIndex::of_model::<Lag>()),
                built,
                "{round}"
            );
            release_registry();
        }
    }
}
