//! A small, sound FMI 2.0 Co-Simulation importer: the platform binary, its functions and one
//! instance whose callbacks live as long as the instance.
//!
//! # Why our own
//!
//! FMI 2.0 lets a unit keep the `fmi2CallbackFunctions *` that `fmi2Instantiate` receives
//! and call through it until `fmi2FreeInstance` (pythonfmu's C++ layer does, so do many
//! exporters). fmi-rs 0.3 passes the address of a struct on the stack of its instantiate
//! function: once that frame is gone, a unit that logs calls through whatever the stack then
//! holds (a segfault in release builds, silently working in debug builds). Here the
//! callback struct and the component environment it points to are heap allocations owned
//! by [`Instance`] and freed only after `fmi2FreeInstance` returns; so are the instance
//! name, GUID and resource URL handed to `fmi2Instantiate` (the standard only asks the unit
//! to copy them, but nothing is lost by keeping them). fmi-rs is still used for what it
//! does soundly: the model description and the archive.
//!
//! The logger is variadic; stable Rust cannot define a variadic function, so a 40-line C
//! function (`logger.c`) formats the message with `vsnprintf` and hands the text to
//! [`Environment::sink`].
//!
//! Every call here is a thin `unsafe` forward to the unit; the caller (`crate::unit`) keeps
//! the FMI state machine, value references and types.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;
use std::ptr;

/// `fmi2Status`, with the values outside the standard's enumeration kept as found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Status {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
    Pending,
    /// A value outside `fmi2OK..fmi2Pending`: treated as an error by the caller.
    Invalid(c_int),
}

impl Status {
    #[inline]
    fn from_c(value: c_int) -> Status {
        match value {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            other => Status::Invalid(other),
        }
    }

    /// The standard's name (`"fmi2Error"`), or `"invalid status N"`.
    pub(crate) fn name(self) -> String {
        match self {
            Status::Ok => "fmi2OK".into(),
            Status::Warning => "fmi2Warning".into(),
            Status::Discard => "fmi2Discard".into(),
            Status::Error => "fmi2Error".into(),
            Status::Fatal => "fmi2Fatal".into(),
            Status::Pending => "fmi2Pending".into(),
            Status::Invalid(v) => format!("invalid status {v}"),
        }
    }
}

/// Receives each message the unit logs: status, category, text (lossy UTF-8).
pub(crate) type LogHandler = Box<dyn Fn(Status, &str, &str) + Send + Sync>;

type Component = *mut c_void;
type Vr = u32;

/// `fmi2CallbackFunctions`. The logger is declared as a plain code pointer: it is the C
/// function `runner_fmi2_logger`, whose real type is variadic.
#[repr(C)]
struct Callbacks {
    logger: *const c_void,
    allocate_memory: Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>,
    free_memory: Option<unsafe extern "C" fn(*mut c_void)>,
    step_finished: *const c_void,
    component_environment: *mut c_void,
}

/// The component environment: what `runner_fmi2_logger` receives as its first argument.
/// Its first field must stay the sink (the C side reads only that).
#[repr(C)]
struct Environment {
    sink: unsafe extern "C" fn(*const Environment, c_int, *const c_char, *const c_char),
    handler: LogHandler,
}

extern "C" {
    /// `logger.c`; its real signature is `(void *, const char *, int, const char *, const
    /// char *, ...)`: only its address is taken here.
    fn runner_fmi2_logger();
}

/// Called from C for every message; never lets a panic unwind into the unit.
unsafe extern "C" fn sink(
    env: *const Environment,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::from("(null)")
        } else {
            // SAFETY: the unit passes NUL-terminated strings (category, the formatted text).
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    let _ = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: `env` is the `Box<Environment>` the instance owns; it outlives every call
        // the unit can make (it is freed after fmi2FreeInstance).
        if let Some(env) = unsafe { env.as_ref() } {
            (env.handler)(Status::from_c(status), &text(category), &text(message));
        }
    }));
}

/// The FMI 2.0 functions the runner calls, resolved once.
#[derive(Clone, Copy)]
struct Api {
    instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks,
        c_int,
        c_int,
    ) -> Component,
    free_instance: unsafe extern "C" fn(Component),
    setup_experiment: unsafe extern "C" fn(Component, c_int, f64, f64, c_int, f64) -> c_int,
    enter_initialization_mode: unsafe extern "C" fn(Component) -> c_int,
    exit_initialization_mode: unsafe extern "C" fn(Component) -> c_int,
    terminate: unsafe extern "C" fn(Component) -> c_int,
    get_real: unsafe extern "C" fn(Component, *const Vr, usize, *mut f64) -> c_int,
    get_integer: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> c_int,
    get_boolean: unsafe extern "C" fn(Component, *const Vr, usize, *mut c_int) -> c_int,
    set_real: unsafe extern "C" fn(Component, *const Vr, usize, *const f64) -> c_int,
    set_integer: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> c_int,
    set_boolean: unsafe extern "C" fn(Component, *const Vr, usize, *const c_int) -> c_int,
    set_string: unsafe extern "C" fn(Component, *const Vr, usize, *const *const c_char) -> c_int,
    do_step: unsafe extern "C" fn(Component, f64, f64, c_int) -> c_int,
}

type FmuState = *mut c_void;

/// The FMU-state functions (`canGetAndSetFMUstate`, `canSerializeFMUstate`), resolved when the
/// binary exports all six.
#[derive(Clone, Copy)]
struct StateApi {
    get: unsafe extern "C" fn(Component, *mut FmuState) -> c_int,
    set: unsafe extern "C" fn(Component, FmuState) -> c_int,
    free: unsafe extern "C" fn(Component, *mut FmuState) -> c_int,
    size: unsafe extern "C" fn(Component, FmuState, *mut usize) -> c_int,
    serialize: unsafe extern "C" fn(Component, FmuState, *mut u8, usize) -> c_int,
    deserialize: unsafe extern "C" fn(Component, *const u8, usize, *mut FmuState) -> c_int,
}

impl StateApi {
    fn resolve(library: &libloading::Library) -> Option<StateApi> {
        Some(StateApi {
            get: symbol(library, "fmi2GetFMUstate").ok()?,
            set: symbol(library, "fmi2SetFMUstate").ok()?,
            free: symbol(library, "fmi2FreeFMUstate").ok()?,
            size: symbol(library, "fmi2SerializedFMUstateSize").ok()?,
            serialize: symbol(library, "fmi2SerializeFMUstate").ok()?,
            deserialize: symbol(library, "fmi2DeSerializeFMUstate").ok()?,
        })
    }
}

/// A failed FMU-state call: which function, and its status (`None`: the binary lacks them).
pub(crate) type StateFailure = (&'static str, Option<Status>);

/// Why a unit could not be brought up.
#[derive(Debug)]
pub(crate) enum InstantiateError {
    /// dlopen failed or a required function is missing.
    Load(String),
    /// `fmi2Instantiate` returned NULL (the reason is in what the unit logged).
    Null,
}

fn symbol<T: Copy>(library: &libloading::Library, name: &str) -> Result<T, InstantiateError> {
    // SAFETY: `T` is the function-pointer type the FMI 2.0 header declares for `name`.
    unsafe { library.get::<T>(name.as_bytes()) }
        .map(|s| *s)
        .map_err(|e| InstantiateError::Load(format!("missing FMI function {name}: {e}")))
}

/// The arguments of `fmi2Instantiate` (Co-Simulation).
pub(crate) struct InstantiateArgs<'a> {
    pub binary: &'a Path,
    pub instance_name: &'a str,
    pub guid: &'a str,
    /// `fmuResourceLocation` (a `file:` URL), if the FMU has a `resources` folder.
    pub resource_url: Option<String>,
    pub logging_on: bool,
    pub log: LogHandler,
}

/// One instantiated unit. Dropping it calls `fmi2FreeInstance`, then frees the callbacks,
/// then unloads the binary; [`Instance::leak`] keeps all of it alive for ever (after
/// `fmi2Fatal`, when FMI 2.0 allows no further call).
pub(crate) struct Instance {
    api: Api,
    state_api: Option<StateApi>,
    component: Component,
    // Everything the unit may still point to; freed only after fmi2FreeInstance (see Drop).
    _callbacks: Box<Callbacks>,
    _environment: Box<Environment>,
    _strings: [Option<CString>; 3],
    // Last: the code of the callbacks' users is unloaded after everything else.
    _library: libloading::Library,
}

fn c_string(what: &str, s: &str) -> Result<CString, InstantiateError> {
    CString::new(s).map_err(|_| InstantiateError::Load(format!("the {what} contains a NUL byte")))
}

impl Instance {
    /// Loads the binary, resolves the functions and calls `fmi2Instantiate`.
    pub(crate) fn instantiate(args: InstantiateArgs<'_>) -> Result<Instance, InstantiateError> {
        // SAFETY: loading a shared library runs its initialisers; that is what loading an
        // FMU means, as in every FMI master.
        let library = unsafe { libloading::Library::new(args.binary) }.map_err(|e| {
            InstantiateError::Load(format!("cannot load {}: {e}", args.binary.display()))
        })?;
        let api = Api {
            instantiate: symbol(&library, "fmi2Instantiate")?,
            free_instance: symbol(&library, "fmi2FreeInstance")?,
            setup_experiment: symbol(&library, "fmi2SetupExperiment")?,
            enter_initialization_mode: symbol(&library, "fmi2EnterInitializationMode")?,
            exit_initialization_mode: symbol(&library, "fmi2ExitInitializationMode")?,
            terminate: symbol(&library, "fmi2Terminate")?,
            get_real: symbol(&library, "fmi2GetReal")?,
            get_integer: symbol(&library, "fmi2GetInteger")?,
            get_boolean: symbol(&library, "fmi2GetBoolean")?,
            set_real: symbol(&library, "fmi2SetReal")?,
            set_integer: symbol(&library, "fmi2SetInteger")?,
            set_boolean: symbol(&library, "fmi2SetBoolean")?,
            set_string: symbol(&library, "fmi2SetString")?,
            do_step: symbol(&library, "fmi2DoStep")?,
        };
        let name = c_string("instance name", args.instance_name)?;
        let guid = c_string("GUID", args.guid)?;
        let url = args
            .resource_url
            .as_deref()
            .map(|u| c_string("resource URL", u))
            .transpose()?;
        let mut environment = Box::new(Environment {
            sink,
            handler: args.log,
        });
        let logger = runner_fmi2_logger as unsafe extern "C" fn();
        let callbacks = Box::new(Callbacks {
            logger: logger as *const c_void,
            allocate_memory: Some(libc::calloc),
            free_memory: Some(libc::free),
            step_finished: ptr::null(),
            component_environment: (&mut *environment as *mut Environment).cast(),
        });
        let url_ptr = url.as_ref().map_or(ptr::null(), |u| u.as_ptr());
        // SAFETY: valid NUL-terminated strings and a callback struct, all owned by the
        // instance built below, so they outlive every use the unit can make of them.
        let component = unsafe {
            (api.instantiate)(
                name.as_ptr(),
                1, // fmi2CoSimulation
                guid.as_ptr(),
                url_ptr,
                &*callbacks,
                0,
                c_int::from(args.logging_on),
            )
        };
        if component.is_null() {
            return Err(InstantiateError::Null);
        }
        Ok(Instance {
            api,
            state_api: StateApi::resolve(&library),
            component,
            _callbacks: callbacks,
            _environment: environment,
            _strings: [Some(name), Some(guid), url],
            _library: library,
        })
    }

    /// `fmi2GetFMUstate`, `fmi2SerializedFMUstateSize`, `fmi2SerializeFMUstate`, then
    /// `fmi2FreeFMUstate`: the instance's present state as bytes.
    pub(crate) fn serialize_state(&self) -> Result<Vec<u8>, StateFailure> {
        let api = self.state_api.ok_or(("fmi2GetFMUstate", None))?;
        let ok = |call, status: c_int| match Status::from_c(status) {
            Status::Ok | Status::Warning => Ok(()),
            other => Err((call, Some(other))),
        };
        let mut state: FmuState = ptr::null_mut();
        // SAFETY: a live component of this library; `state` is a valid out pointer.
        ok("fmi2GetFMUstate", unsafe {
            (api.get)(self.component, &mut state)
        })?;
        let mut size = 0usize;
        // SAFETY: `state` was just made by this component; `size` is a valid out pointer.
        let result = ok("fmi2SerializedFMUstateSize", unsafe {
            (api.size)(self.component, state, &mut size)
        })
        .and_then(|()| {
            let mut bytes = vec![0u8; size];
            // SAFETY: `bytes` holds the `size` bytes the unit asked for.
            ok("fmi2SerializeFMUstate", unsafe {
                (api.serialize)(self.component, state, bytes.as_mut_ptr(), size)
            })
            .map(|()| bytes)
        });
        // SAFETY: frees the state made above, once.
        let freed = ok("fmi2FreeFMUstate", unsafe {
            (api.free)(self.component, &mut state)
        });
        let bytes = result?;
        freed.map(|()| bytes)
    }

    /// `fmi2DeSerializeFMUstate`, `fmi2SetFMUstate`, then `fmi2FreeFMUstate`: the instance
    /// becomes what it was when `bytes` were serialized (its life-cycle state included).
    pub(crate) fn restore_serialized_state(&self, bytes: &[u8]) -> Result<(), StateFailure> {
        let api = self.state_api.ok_or(("fmi2DeSerializeFMUstate", None))?;
        let ok = |call, status: c_int| match Status::from_c(status) {
            Status::Ok | Status::Warning => Ok(()),
            other => Err((call, Some(other))),
        };
        let mut state: FmuState = ptr::null_mut();
        // SAFETY: `bytes` is readable for its length; `state` is a valid out pointer.
        ok("fmi2DeSerializeFMUstate", unsafe {
            (api.deserialize)(self.component, bytes.as_ptr(), bytes.len(), &mut state)
        })?;
        // SAFETY: a state of this component, set then freed once.
        let set = ok("fmi2SetFMUstate", unsafe {
            (api.set)(self.component, state)
        });
        // SAFETY: as above.
        let freed = ok("fmi2FreeFMUstate", unsafe {
            (api.free)(self.component, &mut state)
        });
        set.and(freed)
    }

    /// Never frees the instance, its callbacks or its binary (after `fmi2Fatal`).
    pub(crate) fn leak(self) {
        std::mem::forget(self);
    }

    /// `fmi2SetupExperiment` without a tolerance.
    pub(crate) fn setup_experiment(&self, start: f64, stop: Option<f64>) -> Status {
        // SAFETY: a live component of this library.
        Status::from_c(unsafe {
            (self.api.setup_experiment)(
                self.component,
                0,
                0.0,
                start,
                c_int::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        })
    }

    pub(crate) fn enter_initialization_mode(&self) -> Status {
        // SAFETY: a live component of this library.
        Status::from_c(unsafe { (self.api.enter_initialization_mode)(self.component) })
    }

    pub(crate) fn exit_initialization_mode(&self) -> Status {
        // SAFETY: a live component of this library.
        Status::from_c(unsafe { (self.api.exit_initialization_mode)(self.component) })
    }

    pub(crate) fn terminate(&self) -> Status {
        // SAFETY: a live component of this library.
        Status::from_c(unsafe { (self.api.terminate)(self.component) })
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = true)`.
    #[inline]
    pub(crate) fn do_step(&self, t: f64, h: f64) -> Status {
        // SAFETY: a live component of this library.
        Status::from_c(unsafe { (self.api.do_step)(self.component, t, h, 1) })
    }

    #[inline(always)]
    pub(crate) fn get_real(&self, vrs: &[Vr], out: &mut [f64]) -> Status {
        assert_eq!(vrs.len(), out.len(), "one value per value reference");
        // SAFETY: both arrays hold `vrs.len()` elements.
        Status::from_c(unsafe {
            (self.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }

    pub(crate) fn get_integer(&self, vrs: &[Vr], out: &mut [c_int]) -> Status {
        assert_eq!(vrs.len(), out.len(), "one value per value reference");
        // SAFETY: both arrays hold `vrs.len()` elements.
        Status::from_c(unsafe {
            (self.api.get_integer)(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }

    pub(crate) fn get_boolean(&self, vrs: &[Vr], out: &mut [c_int]) -> Status {
        assert_eq!(vrs.len(), out.len(), "one value per value reference");
        // SAFETY: both arrays hold `vrs.len()` elements.
        Status::from_c(unsafe {
            (self.api.get_boolean)(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        })
    }

    #[inline(always)]
    pub(crate) fn set_real(&self, vrs: &[Vr], values: &[f64]) -> Status {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: both arrays hold `vrs.len()` elements.
        Status::from_c(unsafe {
            (self.api.set_real)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    pub(crate) fn set_integer(&self, vrs: &[Vr], values: &[c_int]) -> Status {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: both arrays hold `vrs.len()` elements.
        Status::from_c(unsafe {
            (self.api.set_integer)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    pub(crate) fn set_boolean(&self, vrs: &[Vr], values: &[c_int]) -> Status {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        // SAFETY: both arrays hold `vrs.len()` elements.
        Status::from_c(unsafe {
            (self.api.set_boolean)(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr())
        })
    }

    /// `fmi2SetString`; the strings live for the call (the unit copies them).
    pub(crate) fn set_string(&self, vrs: &[Vr], values: &[CString]) -> Status {
        assert_eq!(vrs.len(), values.len(), "one value per value reference");
        let pointers: Vec<*const c_char> = values.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: both arrays hold `vrs.len()` elements; the strings outlive the call.
        Status::from_c(unsafe {
            (self.api.set_string)(self.component, vrs.as_ptr(), vrs.len(), pointers.as_ptr())
        })
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: a live component, freed once; the callbacks and strings are dropped after
        // this returns (fields drop after `drop`), the library last.
        unsafe { (self.api.free_instance)(self.component) }
    }
}

/// `file:` URL of a directory, with a trailing slash, percent-encoding every byte outside
/// RFC 3986's unreserved set and `/` (what FMI 2.0's `fmuResourceLocation` expects).
pub(crate) fn directory_url(dir: &Path) -> Option<String> {
    use std::os::unix::ffi::OsStrExt as _;
    let dir = dir.canonicalize().ok()?;
    let mut url = String::from("file://");
    for &b in dir.as_os_str().as_bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            url.push(char::from(b));
        } else {
            url.push_str(&format!("%{b:02X}"));
        }
    }
    if !url.ends_with('/') {
        url.push('/');
    }
    Some(url)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directory_urls_are_percent_encoded_with_a_trailing_slash() {
        let dir = tempfile::Builder::new().prefix("a b%c").tempdir().unwrap();
        let url = directory_url(dir.path()).unwrap();
        assert!(url.starts_with("file:///"), "{url}");
        assert!(url.ends_with('/'), "{url}");
        assert!(url.contains("a%20b%25c"), "{url}");
        assert!(!url.contains(' '), "{url}");
    }

    #[test]
    fn statuses_outside_the_enumeration_are_kept() {
        assert_eq!(Status::from_c(3), Status::Error);
        assert_eq!(Status::from_c(17).name(), "invalid status 17");
        assert_eq!(Status::from_c(4).name(), "fmi2Fatal");
    }
}
