//! The instance behind an `fmi2Component`, and the registry of live instances.
//!
//! **Handles, not addresses.** The `fmi2Component` (and every `fmi2FMUstate`) handed to the
//! master is an opaque, never-reused number from a process-wide counter, looked up in a registry
//! behind a `Mutex`. A NULL, foreign, stale (freed) or wrong-model handle is therefore rejected
//! without ever being dereferenced, even if the allocator has reused the freed memory. The
//! instance itself still carries a magic cookie, checked after the lookup, as a guard against
//! memory corruption.

use std::any::TypeId;
use std::collections::BTreeMap;
use std::ffi::CString;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Mutex, PoisonError};

use super::state::ModelState;
use crate::logger::Logger;
use crate::model::{CoSimModel, Experiment, ModelError};
use crate::state_bytes::{StateReader, StateWriter};
use crate::variables::{SetPhase, ValueReference, VarType, Variable};

pub(crate) const MAGIC: u64 = 0x464d_4932_474c_5545; // "FMI2GLUE"
const STATE_FORMAT_VERSION: u32 = 1;

/// First handle value and distance between handles (so that handles look like aligned pointers
/// to tools that print them, and small integers such as 1 are never valid).
const HANDLE_BASE: usize = 0x0f31_0000;
const HANDLE_STRIDE: usize = 0x10;
static NEXT_HANDLE: AtomicUsize = AtomicUsize::new(0);

/// Every FMU binary in a process has its own copy of this crate, so its own counter: the page
/// number of that counter, in the upper half of the handle, keeps one FMU's handles from being
/// valid handles of another FMU loaded beside it (a master that mixes up two units gets
/// `fmi2Error`, not the other unit's instance).
pub(crate) fn new_handle() -> usize {
    let library = (std::ptr::addr_of!(NEXT_HANDLE) as usize >> 12)
        .checked_shl(32)
        .unwrap_or(0);
    library.wrapping_add(HANDLE_BASE + NEXT_HANDLE.fetch_add(1, Ordering::Relaxed) * HANDLE_STRIDE)
}

struct Entry {
    address: usize,
    model: TypeId,
}

static REGISTRY: Mutex<BTreeMap<usize, Entry>> = Mutex::new(BTreeMap::new());

fn registry() -> std::sync::MutexGuard<'static, BTreeMap<usize, Entry>> {
    REGISTRY.lock().unwrap_or_else(PoisonError::into_inner)
}

/// What `fmi2GetFMUstate` copies and `fmi2SetFMUstate` restores.
#[derive(Clone)]
pub(crate) struct Core<M> {
    pub model: M,
    pub state: ModelState,
    pub time: f64,
    pub last_successful_time: f64,
    pub terminate_requested: bool,
    pub experiment: Experiment,
    pub first_step: Option<f64>,
}

impl<M: CoSimModel> Core<M> {
    pub fn fresh(model: M) -> Core<M> {
        Core {
            model,
            state: ModelState::Instantiated,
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

    /// Glue header + the model's own bytes.
    pub fn serialize(&self) -> Result<Vec<u8>, String> {
        let model = self.model.serialize_state()?;
        let mut w = StateWriter::new();
        w.u64(MAGIC)
            .u32(STATE_FORMAT_VERSION)
            .str(M::INSTANTIATION_TOKEN.as_str())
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

    pub fn deserialize(bytes: &[u8]) -> Result<Core<M>, String> {
        let mut r = StateReader::new(bytes);
        if r.u64()? != MAGIC {
            return Err("not a serialized FMU state of this FMU (bad magic)".into());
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
        let code = r.u16()?;
        let state = ModelState::from_code(code)
            .filter(|s| *s != ModelState::Fatal)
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
        let model = M::deserialize_state(r.bytes()?)?;
        r.finish()?;
        Ok(Core {
            model,
            state,
            time,
            last_successful_time,
            terminate_requested,
            experiment,
            first_step,
        })
    }
}

pub(crate) struct Instance<M: CoSimModel> {
    magic: u64,
    pub handle: usize,
    pub logger: Logger,
    pub core: Core<M>,
    /// Something changed since the last `calculate_values`.
    pub dirty: bool,
    /// Value reference → index in `M::VARIABLES`.
    index: BTreeMap<ValueReference, usize>,
    /// Strings returned by the last `fmi2GetString` (valid until the next one).
    pub strings: Vec<CString>,
    /// Saved FMU states by handle.
    pub fmu_states: BTreeMap<usize, Core<M>>,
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

impl<M: CoSimModel> Instance<M> {
    pub fn new(logger: Logger, model: M) -> Instance<M> {
        let index = M::VARIABLES
            .iter()
            .enumerate()
            .map(|(i, v)| (v.value_reference, i))
            .collect();
        Instance {
            magic: MAGIC,
            handle: 0,
            logger,
            core: Core::fresh(model),
            dirty: true,
            index,
            strings: Vec::new(),
            fmu_states: BTreeMap::new(),
        }
    }

    /// Move into the registry; returns the handle.
    pub fn register(mut self: Box<Self>) -> usize {
        let handle = new_handle();
        self.handle = handle;
        let address = Box::into_raw(self) as usize;
        registry().insert(
            handle,
            Entry {
                address,
                model: TypeId::of::<M>(),
            },
        );
        handle
    }

    /// The live instance of model `M` behind `handle`, if any.
    ///
    /// # Safety
    /// The caller must not hold another reference to the same instance (FMI forbids concurrent
    /// calls on one instance).
    pub unsafe fn lookup<'a>(handle: usize) -> Option<&'a mut Instance<M>> {
        let address = {
            let reg = registry();
            let e = reg.get(&handle)?;
            if e.model != TypeId::of::<M>() {
                return None;
            }
            e.address
        };
        // SAFETY: addresses in the registry come from Box::into_raw of an Instance<M> (type
        // checked above) and are removed before the box is freed.
        let inst = unsafe { &mut *(address as *mut Instance<M>) };
        (inst.magic == MAGIC && inst.handle == handle).then_some(inst)
    }

    /// Take the instance out of the registry (for `fmi2FreeInstance`).
    pub fn unregister(handle: usize) -> Option<Box<Instance<M>>> {
        let mut reg = registry();
        let e = reg.get(&handle)?;
        if e.model != TypeId::of::<M>() {
            return None;
        }
        let address = e.address;
        reg.remove(&handle);
        drop(reg);
        // SAFETY: as in `lookup`; the entry is gone, so no other call can reach the box.
        let mut inst = unsafe { Box::from_raw(address as *mut Instance<M>) };
        inst.magic = 0;
        Some(inst)
    }

    /// Number of live instances of `M` in this process.
    pub fn live_count() -> usize {
        registry()
            .values()
            .filter(|e| e.model == TypeId::of::<M>())
            .count()
    }

    /// The table entry for `vr`, checked to be of type `ty`.
    pub fn variable(&self, vr: ValueReference, ty: VarType) -> Result<&'static Variable, String> {
        let vars: &'static [Variable] = M::VARIABLES;
        let v = self
            .index
            .get(&vr)
            .and_then(|&i| vars.get(i))
            .ok_or_else(|| format!("unknown value reference {vr}"))?;
        if v.var_type() != ty {
            return Err(format!(
                "value reference {vr} is the {} variable \"{}\", not a {} variable",
                v.var_type().as_str(),
                v.name,
                ty.as_str()
            ));
        }
        Ok(v)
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
        match self.core.state {
            ModelState::Instantiated => Ok(SetPhase::Instantiated),
            ModelState::InitializationMode => Ok(SetPhase::Initialization),
            ModelState::StepComplete => Ok(SetPhase::Stepping),
            s => Err(format!("variables cannot be set in state {}", s.name())),
        }
    }
}
