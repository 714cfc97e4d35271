//! A minimal FMI 2.0 master written against the C ABI only: the `.fmu` archive is unpacked, its
//! shared library loaded with `dlopen`, every `fmi2*` symbol resolved with `dlsym`, the
//! instantiation token and the variables read from `modelDescription.xml`.
//!
//! The types are declared here from the standard's headers, independently of `fmi-glue`: in
//! particular statuses are read as plain `c_int`, so a status outside `fmi2OK..fmi2Pending` is a
//! finding and not undefined behaviour.
//!
//! **The logger.** `fmi2CallbackLogger` is variadic; stable Rust cannot define a variadic
//! function. The logger here is an ordinary `extern "C"` function with the fixed signature
//! `(env, instanceName, status, category, format, arg1)`, stored in the callback struct as a plain
//! code pointer. The units call it as `logger(env, name, status, category, "%s", text)`; on
//! x86_64 System V (and AArch64 Linux) a variadic call with these argument types passes them in
//! the same registers as the fixed call, so the sixth argument is the message. The format is
//! recorded too and the argument is only read when the format is exactly `"%s"`.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::io::Read;
use std::path::{Path, PathBuf};
use std::ptr;
use std::sync::{Mutex, OnceLock};

/// `fmi2Component`, `fmi2FMUstate`.
pub type Handle = *mut c_void;

/// `fmi2OK`.
pub const OK: c_int = 0;
/// `fmi2Warning`.
pub const WARNING: c_int = 1;
/// `fmi2Discard`.
pub const DISCARD: c_int = 2;
/// `fmi2Error`.
pub const ERROR: c_int = 3;
/// `fmi2Fatal`.
pub const FATAL: c_int = 4;
/// `fmi2Pending`.
pub const PENDING: c_int = 5;

/// `fmi2ModelExchange`.
pub const MODEL_EXCHANGE: c_int = 0;
/// `fmi2CoSimulation`.
pub const CO_SIMULATION: c_int = 1;

/// `fmi2StatusKind` values.
pub mod kind {
    use std::ffi::c_int;
    /// `fmi2DoStepStatus`.
    pub const DO_STEP_STATUS: c_int = 0;
    /// `fmi2PendingStatus`.
    pub const PENDING_STATUS: c_int = 1;
    /// `fmi2LastSuccessfulTime`.
    pub const LAST_SUCCESSFUL_TIME: c_int = 2;
    /// `fmi2Terminated`.
    pub const TERMINATED: c_int = 3;
}

/// The name of a status value (`"fmi2Error"`), or `"invalid status N"`.
pub fn status_name(s: c_int) -> String {
    match s {
        OK => "fmi2OK".into(),
        WARNING => "fmi2Warning".into(),
        DISCARD => "fmi2Discard".into(),
        ERROR => "fmi2Error".into(),
        FATAL => "fmi2Fatal".into(),
        PENDING => "fmi2Pending".into(),
        other => format!("invalid status {other}"),
    }
}

/// `fmi2CallbackFunctions`, with the logger as a code pointer (see the module docs).
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Callbacks {
    /// `fmi2CallbackLogger` (NULL allowed).
    pub logger: *const c_void,
    /// `allocateMemory`.
    pub allocate_memory: *const c_void,
    /// `freeMemory`.
    pub free_memory: *const c_void,
    /// `stepFinished`.
    pub step_finished: *const c_void,
    /// `componentEnvironment`.
    pub environment: *mut c_void,
}

/// `fmi2EventInfo`.
#[repr(C)]
#[derive(Clone, Copy, Default)]
pub struct EventInfo {
    /// Fields of the standard's struct, in order.
    pub flags: [c_int; 5],
    /// `nextEventTime`.
    pub next_event_time: f64,
}

type C = Handle;
type Vr = u32;
type Str = *const c_char;

/// Every FMI 2.0 function, resolved from the library.
#[allow(missing_docs)]
pub struct Api {
    pub get_types_platform: unsafe extern "C" fn() -> Str,
    pub get_version: unsafe extern "C" fn() -> Str,
    pub set_debug_logging: unsafe extern "C" fn(C, c_int, usize, *const Str) -> c_int,
    pub instantiate:
        unsafe extern "C" fn(Str, c_int, Str, Str, *const Callbacks, c_int, c_int) -> C,
    pub free_instance: unsafe extern "C" fn(C),
    pub setup_experiment: unsafe extern "C" fn(C, c_int, f64, f64, c_int, f64) -> c_int,
    pub enter_initialization_mode: unsafe extern "C" fn(C) -> c_int,
    pub exit_initialization_mode: unsafe extern "C" fn(C) -> c_int,
    pub terminate: unsafe extern "C" fn(C) -> c_int,
    pub reset: unsafe extern "C" fn(C) -> c_int,
    pub get_real: unsafe extern "C" fn(C, *const Vr, usize, *mut f64) -> c_int,
    pub get_integer: unsafe extern "C" fn(C, *const Vr, usize, *mut c_int) -> c_int,
    pub get_boolean: unsafe extern "C" fn(C, *const Vr, usize, *mut c_int) -> c_int,
    pub get_string: unsafe extern "C" fn(C, *const Vr, usize, *mut Str) -> c_int,
    pub set_real: unsafe extern "C" fn(C, *const Vr, usize, *const f64) -> c_int,
    pub set_integer: unsafe extern "C" fn(C, *const Vr, usize, *const c_int) -> c_int,
    pub set_boolean: unsafe extern "C" fn(C, *const Vr, usize, *const c_int) -> c_int,
    pub set_string: unsafe extern "C" fn(C, *const Vr, usize, *const Str) -> c_int,
    pub get_fmu_state: unsafe extern "C" fn(C, *mut Handle) -> c_int,
    pub set_fmu_state: unsafe extern "C" fn(C, Handle) -> c_int,
    pub free_fmu_state: unsafe extern "C" fn(C, *mut Handle) -> c_int,
    pub serialized_fmu_state_size: unsafe extern "C" fn(C, Handle, *mut usize) -> c_int,
    pub serialize_fmu_state: unsafe extern "C" fn(C, Handle, *mut c_char, usize) -> c_int,
    pub deserialize_fmu_state: unsafe extern "C" fn(C, *const c_char, usize, *mut Handle) -> c_int,
    pub get_directional_derivative:
        unsafe extern "C" fn(C, *const Vr, usize, *const Vr, usize, *const f64, *mut f64) -> c_int,
    pub set_real_input_derivatives:
        unsafe extern "C" fn(C, *const Vr, usize, *const c_int, *const f64) -> c_int,
    pub get_real_output_derivatives:
        unsafe extern "C" fn(C, *const Vr, usize, *const c_int, *mut f64) -> c_int,
    pub do_step: unsafe extern "C" fn(C, f64, f64, c_int) -> c_int,
    pub cancel_step: unsafe extern "C" fn(C) -> c_int,
    pub get_status: unsafe extern "C" fn(C, c_int, *mut c_int) -> c_int,
    pub get_real_status: unsafe extern "C" fn(C, c_int, *mut f64) -> c_int,
    pub get_integer_status: unsafe extern "C" fn(C, c_int, *mut c_int) -> c_int,
    pub get_boolean_status: unsafe extern "C" fn(C, c_int, *mut c_int) -> c_int,
    pub get_string_status: unsafe extern "C" fn(C, c_int, *mut Str) -> c_int,
    pub enter_event_mode: unsafe extern "C" fn(C) -> c_int,
    pub new_discrete_states: unsafe extern "C" fn(C, *mut EventInfo) -> c_int,
    pub enter_continuous_time_mode: unsafe extern "C" fn(C) -> c_int,
    pub completed_integrator_step: unsafe extern "C" fn(C, c_int, *mut c_int, *mut c_int) -> c_int,
    pub set_time: unsafe extern "C" fn(C, f64) -> c_int,
    pub set_continuous_states: unsafe extern "C" fn(C, *const f64, usize) -> c_int,
    pub get_derivatives: unsafe extern "C" fn(C, *mut f64, usize) -> c_int,
    pub get_event_indicators: unsafe extern "C" fn(C, *mut f64, usize) -> c_int,
    pub get_continuous_states: unsafe extern "C" fn(C, *mut f64, usize) -> c_int,
    pub get_nominals_of_continuous_states: unsafe extern "C" fn(C, *mut f64, usize) -> c_int,
}

/// Type of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum VarType {
    /// `<Real>`.
    Real,
    /// `<Integer>`.
    Integer,
    /// `<Boolean>`.
    Boolean,
    /// `<String>`.
    String,
}

/// A `ScalarVariable` of the model description.
#[derive(Clone, Debug)]
pub struct Var {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub vr: u32,
    /// Type element.
    pub ty: VarType,
    /// `causality` (`local` when absent).
    pub causality: String,
    /// `variability` (`continuous` when absent).
    pub variability: String,
    /// The type element's `max`, when declared.
    pub max: Option<String>,
}

/// One loaded unit.
pub struct Unit {
    /// `modelIdentifier` (`auv_plant`, `auv_controller`, `auv_sensors`).
    pub id: &'static str,
    /// The instantiation token from `modelDescription.xml`.
    pub guid: CString,
    /// The model description's variables.
    pub vars: Vec<Var>,
    /// The resolved functions.
    pub api: Api,
    /// Where the library was unpacked to.
    pub library: PathBuf,
}

// SAFETY: `Unit` holds plain function pointers and owned data; the library stays loaded for the
// life of the process (never dlclose'd).
unsafe impl Sync for Unit {}
// SAFETY: as above.
unsafe impl Send for Unit {}

/// The plant's `modelIdentifier`.
pub const PLANT: &str = "auv_plant";
/// The controller's `modelIdentifier`.
pub const CONTROLLER: &str = "auv_controller";
/// The sensor unit's `modelIdentifier`.
pub const SENSORS: &str = "auv_sensors";

/// The directory holding the packaged units: `RELIABILITY_FMU_DIR`, else
/// `$CARGO_TARGET_DIR/fmu` or `<workspace>/target/fmu`.
pub fn fmu_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("RELIABILITY_FMU_DIR") {
        return PathBuf::from(d);
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.parent().map(|p| p.join("target")).unwrap_or_default());
    target.join("fmu")
}

static PLANT_UNIT: OnceLock<Unit> = OnceLock::new();
static CONTROLLER_UNIT: OnceLock<Unit> = OnceLock::new();
static SENSORS_UNIT: OnceLock<Unit> = OnceLock::new();

/// The plant, loaded once per process (panics with a hint if `cargo xtask fmu` was not run).
pub fn plant() -> &'static Unit {
    PLANT_UNIT.get_or_init(|| Unit::load(PLANT).unwrap_or_else(|e| panic!("{e}")))
}

/// The controller, loaded once per process.
pub fn controller() -> &'static Unit {
    CONTROLLER_UNIT.get_or_init(|| Unit::load(CONTROLLER).unwrap_or_else(|e| panic!("{e}")))
}

/// Both units.
pub fn units() -> [&'static Unit; 2] {
    [plant(), controller()]
}

/// The sensor unit, loaded once per process.
pub fn sensors() -> &'static Unit {
    SENSORS_UNIT.get_or_init(|| Unit::load(SENSORS).unwrap_or_else(|e| panic!("{e}")))
}

/// Every unit: [`units`] and the sensor unit.
pub fn all_units() -> [&'static Unit; 3] {
    [plant(), controller(), sensors()]
}

/// The environment variable naming a directory of entries unpacked once
/// (`<dir>/<archive file name>/<entry>`, written by [`Unpacked::units`]): a process that has it
/// reads a unit's model description and loads its library from there instead of inflating the
/// archive. The fuzzer's parent sets it for its children, which otherwise each inflated the
/// three archives again (about a fifth of a 300-sequence child's instructions).
pub const UNPACKED_DIR_ENV: &str = "RELIABILITY_UNPACKED_DIR";

/// Where [`UNPACKED_DIR_ENV`] holds `entry` of `archive`, if it is set and the file is there.
fn unpacked(archive: &Path, entry: &str) -> Option<PathBuf> {
    let dir = std::env::var_os(UNPACKED_DIR_ENV)?;
    let path = PathBuf::from(dir).join(archive.file_name()?).join(entry);
    path.is_file().then_some(path)
}

/// The units' model descriptions and libraries unpacked once into a temporary directory, for
/// child processes to read through [`UNPACKED_DIR_ENV`]; removed again on drop.
pub struct Unpacked {
    dir: PathBuf,
}

impl Unpacked {
    /// The three units' entries (FMI 3 archives if `fmi3`) unpacked from [`fmu_dir`].
    pub fn units(fmi3: bool) -> Result<Unpacked, String> {
        let unpacked = Unpacked {
            dir: std::env::temp_dir().join(format!("reliability-unpacked-{}", std::process::id())),
        };
        for id in [PLANT, CONTROLLER, SENSORS] {
            let (archive, library) = if fmi3 {
                (
                    format!("{id}-fmi3.fmu"),
                    format!("binaries/x86_64-linux/{id}.so"),
                )
            } else {
                (format!("{id}.fmu"), format!("binaries/linux64/{id}.so"))
            };
            let archive = fmu_dir().join(archive);
            for entry in ["modelDescription.xml", library.as_str()] {
                let bytes = read_entry(&archive, entry)?;
                let to = unpacked
                    .dir
                    .join(archive.file_name().ok_or("archive without a name")?)
                    .join(entry);
                if let Some(parent) = to.parent() {
                    std::fs::create_dir_all(parent).map_err(|e| e.to_string())?;
                }
                std::fs::write(&to, bytes).map_err(|e| format!("{}: {e}", to.display()))?;
            }
        }
        Ok(unpacked)
    }

    /// The directory, the value of [`UNPACKED_DIR_ENV`] for the children.
    pub fn dir(&self) -> &Path {
        &self.dir
    }
}

impl Drop for Unpacked {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

/// Unpack the shared library `entry` of `archive` to a temporary file, `dlopen` it (never
/// closed) and remove the file again; `tag` names the temporary directory. Returns the handle
/// and where the file was. With [`UNPACKED_DIR_ENV`] holding the entry, that file is loaded in
/// place (and kept).
pub(crate) fn open_library(
    archive: &Path,
    entry: &str,
    id: &str,
    tag: &str,
) -> Result<(*mut c_void, PathBuf), String> {
    if let Some(library) = unpacked(archive, entry) {
        let lib = dlopen(&library)?;
        return Ok((lib, library));
    }
    let so = read_entry(archive, entry)?;
    let dir = std::env::temp_dir().join(format!("{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let library = dir.join(format!("{id}.so"));
    std::fs::write(&library, so).map_err(|e| e.to_string())?;
    let lib = dlopen(&library)?;
    // The mapping stays; the file is not needed any more.
    let _ = std::fs::remove_file(&library);
    let _ = std::fs::remove_dir(&dir);
    Ok((lib, library))
}

/// `dlopen` the file `library` (`RTLD_NOW | RTLD_LOCAL`, never closed).
fn dlopen(library: &Path) -> Result<*mut c_void, String> {
    let path =
        CString::new(library.to_str().ok_or("non-UTF-8 temp path")?).map_err(|e| e.to_string())?;
    // SAFETY: loading a shared library runs its initialisers; these are our own units.
    let lib = unsafe { libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
    if lib.is_null() {
        // SAFETY: dlerror returns a NUL-terminated string after a failed dlopen.
        let why = unsafe { CStr::from_ptr(libc::dlerror()) };
        return Err(format!(
            "dlopen {}: {}",
            library.display(),
            why.to_string_lossy()
        ));
    }
    Ok(lib)
}

/// The bytes of `name` in `archive` (from [`UNPACKED_DIR_ENV`] when it holds them).
pub(crate) fn read_entry(archive: &Path, name: &str) -> Result<Vec<u8>, String> {
    if let Some(path) = unpacked(archive, name) {
        return std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()));
    }
    let file = std::fs::File::open(archive).map_err(|e| {
        format!(
            "{}: {e} (run `cargo xtask fmu` first to build the units)",
            archive.display()
        )
    })?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", archive.display()))?;
    let mut entry = zip
        .by_name(name)
        .map_err(|e| format!("{}: {name}: {e}", archive.display()))?;
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).map_err(|e| e.to_string())?;
    Ok(bytes)
}

/// `guid` and the variables of a model description.
pub fn parse_model_description(xml: &str) -> Result<(String, Vec<Var>), String> {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(xml);
    let mut guid = None;
    let mut vars = Vec::new();
    let mut current: Option<Var> = None;
    loop {
        match r.read_event().map_err(|e| e.to_string())? {
            Event::Start(e) | Event::Empty(e) => {
                let tag = e.name().as_ref().to_vec();
                let mut attrs = Vec::new();
                for a in e.attributes() {
                    let a = a.map_err(|e| e.to_string())?;
                    let v = a.unescape_value().map_err(|e| e.to_string())?;
                    attrs.push((a.key.as_ref().to_vec(), v.into_owned()));
                }
                let get = |k: &[u8]| attrs.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
                match tag.as_slice() {
                    b"fmiModelDescription" => guid = get(b"guid"),
                    b"ScalarVariable" => {
                        current = Some(Var {
                            name: get(b"name").ok_or("ScalarVariable without name")?,
                            vr: get(b"valueReference")
                                .ok_or("ScalarVariable without valueReference")?
                                .parse()
                                .map_err(|e| format!("valueReference: {e}"))?,
                            ty: VarType::Real,
                            causality: get(b"causality").unwrap_or_else(|| "local".into()),
                            variability: get(b"variability").unwrap_or_else(|| "continuous".into()),
                            max: None,
                        })
                    }
                    t @ (b"Real" | b"Integer" | b"Boolean" | b"String") => {
                        if let Some(mut v) = current.take() {
                            v.ty = match t {
                                b"Real" => VarType::Real,
                                b"Integer" => VarType::Integer,
                                b"Boolean" => VarType::Boolean,
                                _ => VarType::String,
                            };
                            v.max = get(b"max");
                            vars.push(v);
                        }
                    }
                    _ => {}
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Ok((guid.ok_or("no guid")?, vars))
}

impl Unit {
    /// Unpack `<fmu_dir>/<id>.fmu`, load its `binaries/linux64/<id>.so` and resolve the API.
    pub fn load(id: &'static str) -> Result<Unit, String> {
        let archive = fmu_dir().join(format!("{id}.fmu"));
        let xml = read_entry(&archive, "modelDescription.xml")?;
        let xml = String::from_utf8(xml).map_err(|e| e.to_string())?;
        let (guid, vars) = parse_model_description(&xml)?;
        let (lib, library) = open_library(
            &archive,
            &format!("binaries/linux64/{id}.so"),
            id,
            "reliability",
        )?;
        // SAFETY: the symbols are FMI 2.0 functions with exactly the declared signatures.
        let api = unsafe { resolve(lib)? };
        Ok(Unit {
            id,
            guid: CString::new(guid).map_err(|e| e.to_string())?,
            vars,
            api,
            library,
        })
    }

    /// The variable called `name`.
    pub fn var(&self, name: &str) -> &Var {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.id))
    }

    /// Value reference of `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// Value references of the outputs, in table order.
    pub fn outputs(&self) -> Vec<u32> {
        self.vars
            .iter()
            .filter(|v| v.causality == "output" && v.ty == VarType::Real)
            .map(|v| v.vr)
            .collect()
    }

    /// Value references of every Real variable.
    pub fn reals(&self) -> Vec<u32> {
        self.vars
            .iter()
            .filter(|v| v.ty == VarType::Real)
            .map(|v| v.vr)
            .collect()
    }

    /// A value reference not in the table.
    pub fn unknown_vr(&self) -> u32 {
        (0..u32::MAX)
            .rev()
            .find(|r| self.vars.iter().all(|v| v.vr != *r))
            .unwrap_or(0)
    }

    /// Instantiate with the right token and a recording logger (`loggingOn` as given).
    pub fn try_instantiate(&self, name: &str, logging_on: bool) -> Option<Instance<'_>> {
        let log = Log::new();
        let n = CString::new(name).ok()?;
        // SAFETY: valid NUL-terminated strings and a callback struct that lives as long as the
        // instance (it is inside the instance's boxed log).
        let c = unsafe {
            (self.api.instantiate)(
                n.as_ptr(),
                CO_SIMULATION,
                self.guid.as_ptr(),
                ptr::null(),
                log.callbacks(),
                0,
                c_int::from(logging_on),
            )
        };
        (!c.is_null()).then(|| Instance {
            unit: self,
            c,
            log,
            freed: false,
        })
    }

    /// Instantiate (logging on) or panic with what was logged.
    pub fn instantiate(&self, name: &str) -> Instance<'_> {
        match self.try_instantiate(name, true) {
            Some(i) => i,
            None => panic!("{}: fmi2Instantiate returned NULL", self.id),
        }
    }

    /// An [`Instance`] wrapper around an arbitrary handle (a dangling, NULL or foreign pointer),
    /// with a fresh log; it is never freed on drop.
    pub fn fake(&self, c: Handle) -> Instance<'_> {
        Instance {
            unit: self,
            c,
            log: Log::new(),
            freed: true,
        }
    }
}

/// # Safety
/// `lib` is a handle from `dlopen` of an FMI 2.0 binary.
unsafe fn resolve(lib: *mut c_void) -> Result<Api, String> {
    macro_rules! sym {
        ($name:literal) => {{
            // SAFETY: `lib` is a live `dlopen` handle (the caller's contract) and the name a
            // NUL-terminated literal.
            let p = unsafe { libc::dlsym(lib, concat!($name, "\0").as_ptr().cast()) };
            if p.is_null() {
                return Err(format!("symbol {} is not exported", $name));
            }
            // SAFETY: the symbol is the FMI function of that name (the caller's contract).
            unsafe { std::mem::transmute_copy(&p) }
        }};
    }
    Ok(Api {
        get_types_platform: sym!("fmi2GetTypesPlatform"),
        get_version: sym!("fmi2GetVersion"),
        set_debug_logging: sym!("fmi2SetDebugLogging"),
        instantiate: sym!("fmi2Instantiate"),
        free_instance: sym!("fmi2FreeInstance"),
        setup_experiment: sym!("fmi2SetupExperiment"),
        enter_initialization_mode: sym!("fmi2EnterInitializationMode"),
        exit_initialization_mode: sym!("fmi2ExitInitializationMode"),
        terminate: sym!("fmi2Terminate"),
        reset: sym!("fmi2Reset"),
        get_real: sym!("fmi2GetReal"),
        get_integer: sym!("fmi2GetInteger"),
        get_boolean: sym!("fmi2GetBoolean"),
        get_string: sym!("fmi2GetString"),
        set_real: sym!("fmi2SetReal"),
        set_integer: sym!("fmi2SetInteger"),
        set_boolean: sym!("fmi2SetBoolean"),
        set_string: sym!("fmi2SetString"),
        get_fmu_state: sym!("fmi2GetFMUstate"),
        set_fmu_state: sym!("fmi2SetFMUstate"),
        free_fmu_state: sym!("fmi2FreeFMUstate"),
        serialized_fmu_state_size: sym!("fmi2SerializedFMUstateSize"),
        serialize_fmu_state: sym!("fmi2SerializeFMUstate"),
        deserialize_fmu_state: sym!("fmi2DeSerializeFMUstate"),
        get_directional_derivative: sym!("fmi2GetDirectionalDerivative"),
        set_real_input_derivatives: sym!("fmi2SetRealInputDerivatives"),
        get_real_output_derivatives: sym!("fmi2GetRealOutputDerivatives"),
        do_step: sym!("fmi2DoStep"),
        cancel_step: sym!("fmi2CancelStep"),
        get_status: sym!("fmi2GetStatus"),
        get_real_status: sym!("fmi2GetRealStatus"),
        get_integer_status: sym!("fmi2GetIntegerStatus"),
        get_boolean_status: sym!("fmi2GetBooleanStatus"),
        get_string_status: sym!("fmi2GetStringStatus"),
        enter_event_mode: sym!("fmi2EnterEventMode"),
        new_discrete_states: sym!("fmi2NewDiscreteStates"),
        enter_continuous_time_mode: sym!("fmi2EnterContinuousTimeMode"),
        completed_integrator_step: sym!("fmi2CompletedIntegratorStep"),
        set_time: sym!("fmi2SetTime"),
        set_continuous_states: sym!("fmi2SetContinuousStates"),
        get_derivatives: sym!("fmi2GetDerivatives"),
        get_event_indicators: sym!("fmi2GetEventIndicators"),
        get_continuous_states: sym!("fmi2GetContinuousStates"),
        get_nominals_of_continuous_states: sym!("fmi2GetNominalsOfContinuousStates"),
    })
}

// ---------------------------------------------------------------------------------------------
// Logger
// ---------------------------------------------------------------------------------------------

/// One call of the logger.
#[derive(Clone, Debug)]
pub struct Record {
    /// `instanceName`.
    pub instance: String,
    /// `status` as passed.
    pub status: c_int,
    /// `category`.
    pub category: String,
    /// `message` (the format).
    pub format: String,
    /// The one `%s` argument (or the format itself if it is not `"%s"`).
    pub message: String,
}

/// What an instance logged, in order, and the callback structs that record into it.
///
/// The callback structs live inside the (boxed) log, and a log lives as long as its instance:
/// FMI 2.0 lets a unit keep the `fmi2CallbackFunctions *` it was instantiated with until
/// `fmi2FreeInstance`, so the struct must not be a temporary of the instantiating frame.
pub struct Log {
    records: Mutex<Vec<Record>>,
    callbacks: Callbacks,
    callbacks_without_logger: Callbacks,
}

fn lossy(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the units pass NUL-terminated strings.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn record(
    env: *mut c_void,
    instance: *const c_char,
    status: c_int,
    category: *const c_char,
    format: *const c_char,
    arg: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: env is the address of a boxed Log that outlives the instance (see Instance).
    let log = unsafe { &*(env as *const Log) };
    let format = lossy(format);
    let message = if format == "%s" {
        lossy(arg)
    } else {
        format.clone()
    };
    let rec = Record {
        instance: lossy(instance),
        status,
        category: lossy(category),
        format,
        message,
    };
    if let Ok(mut v) = log.records.lock() {
        v.push(rec);
    }
}

type FixedLogger = unsafe extern "C" fn(
    *mut c_void,
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const c_char,
);

impl Log {
    /// A boxed log (its address is the logger's environment, so it must not move).
    pub fn new() -> Box<Log> {
        let none = Callbacks {
            logger: ptr::null(),
            allocate_memory: ptr::null(),
            free_memory: ptr::null(),
            step_finished: ptr::null(),
            environment: ptr::null_mut(),
        };
        let mut log = Box::new(Log {
            records: Mutex::new(Vec::new()),
            callbacks: none,
            callbacks_without_logger: none,
        });
        let environment = (&*log as *const Log).cast_mut().cast::<c_void>();
        let f: FixedLogger = record;
        log.callbacks = Callbacks {
            logger: f as *const c_void,
            environment,
            ..none
        };
        log.callbacks_without_logger = Callbacks {
            environment,
            ..none
        };
        log
    }

    /// Callback functions that record into this log; valid as long as the log.
    pub fn callbacks(&self) -> &Callbacks {
        &self.callbacks
    }

    /// The same with a NULL logger (a misuse case).
    pub fn callbacks_without_logger(&self) -> &Callbacks {
        &self.callbacks_without_logger
    }

    /// Everything logged so far.
    pub fn records(&self) -> Vec<Record> {
        self.records.lock().map(|v| v.clone()).unwrap_or_default()
    }

    /// What was logged after the first `n` records (the fuzzers' per-call check: a copy of
    /// the new records only, where `records()` would copy the instance's whole log).
    pub fn records_since(&self, n: usize) -> Vec<Record> {
        self.records
            .lock()
            .map(|v| v.get(n..).map_or_else(Vec::new, <[Record]>::to_vec))
            .unwrap_or_default()
    }

    /// Record one message (the FMI 3 logger).
    pub(crate) fn push(&self, rec: Record) {
        if let Ok(mut v) = self.records.lock() {
            v.push(rec);
        }
    }

    /// Forget what was logged.
    pub fn clear(&self) {
        if let Ok(mut v) = self.records.lock() {
            v.clear();
        }
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.records.lock().map(|v| v.len()).unwrap_or(0)
    }

    /// Whether nothing was logged.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

// ---------------------------------------------------------------------------------------------
// Instance
// ---------------------------------------------------------------------------------------------

/// An instance and its log; freed on drop (unless already freed or a [`Unit::fake`]).
pub struct Instance<'u> {
    /// The unit.
    pub unit: &'u Unit,
    /// The `fmi2Component`.
    pub c: Handle,
    /// Its log (boxed: its address is the logger environment).
    pub log: Box<Log>,
    /// Already freed (or not ours): not freed on drop.
    pub freed: bool,
}

fn cstrings(values: &[&str]) -> Vec<CString> {
    values
        .iter()
        .map(|s| CString::new(*s).unwrap_or_default())
        .collect()
}

impl Instance<'_> {
    /// The API of the unit.
    pub fn api(&self) -> &Api {
        &self.unit.api
    }

    /// Messages logged so far.
    pub fn messages(&self) -> Vec<String> {
        self.log.records().into_iter().map(|r| r.message).collect()
    }

    /// `fmi2SetupExperiment(no tolerance, start, stop?)`.
    pub fn setup(&self, start: f64, stop: Option<f64>) -> c_int {
        // SAFETY: scalar arguments only; the handle may be anything (the unit checks it).
        unsafe {
            (self.api().setup_experiment)(
                self.c,
                0,
                0.0,
                start,
                c_int::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter(&self) -> c_int {
        // SAFETY: as `setup`.
        unsafe { (self.api().enter_initialization_mode)(self.c) }
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit(&self) -> c_int {
        // SAFETY: as `setup`.
        unsafe { (self.api().exit_initialization_mode)(self.c) }
    }

    /// Setup (start 0, no stop), enter and exit initialization; the worst status.
    pub fn initialize(&self) -> c_int {
        self.setup(0.0, None).max(self.enter()).max(self.exit())
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> c_int {
        // SAFETY: as `setup`.
        unsafe { (self.api().terminate)(self.c) }
    }

    /// `fmi2Reset`.
    pub fn reset(&self) -> c_int {
        // SAFETY: as `setup`.
        unsafe { (self.api().reset)(self.c) }
    }

    /// `fmi2FreeInstance` (the log is kept, so a late log call would still be recorded).
    pub fn free(&mut self) {
        // SAFETY: as `setup`.
        unsafe { (self.api().free_instance)(self.c) };
        self.freed = true;
    }

    /// `fmi2DoStep(t, h, noSetFMUStatePriorToCurrentPoint = false)`.
    pub fn do_step(&self, t: f64, h: f64) -> c_int {
        // SAFETY: as `setup`.
        unsafe { (self.api().do_step)(self.c, t, h, 0) }
    }

    /// `fmi2SetReal`.
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays have `vrs.len()` elements.
        unsafe { (self.api().set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2GetReal`; values are NaN where nothing was written.
    pub fn get_real(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s = unsafe { (self.api().get_real)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&self, vrs: &[u32], values: &[c_int]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays have `vrs.len()` elements.
        unsafe { (self.api().set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[u32]) -> (c_int, Vec<c_int>) {
        let mut out = vec![c_int::MIN; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s =
            unsafe { (self.api().get_integer)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&self, vrs: &[u32], values: &[c_int]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays have `vrs.len()` elements.
        unsafe { (self.api().set_boolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    /// `fmi2GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32]) -> (c_int, Vec<c_int>) {
        let mut out = vec![-1; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s =
            unsafe { (self.api().get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out)
    }

    /// `fmi2SetString` (each text must not contain NUL).
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        let owned = cstrings(values);
        let ptrs: Vec<Str> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: both arrays have `vrs.len()` elements; the strings outlive the call.
        unsafe { (self.api().set_string)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) }
    }

    /// `fmi2SetString` with raw bytes (NUL appended; for invalid UTF-8).
    pub fn set_string_bytes(&self, vr: u32, bytes: &[u8]) -> c_int {
        let mut b = bytes.to_vec();
        b.push(0);
        let p = b.as_ptr() as Str;
        // SAFETY: one vr, one NUL-terminated string that outlives the call.
        unsafe { (self.api().set_string)(self.c, &vr, 1, &p) }
    }

    /// `fmi2GetString`, copied out.
    pub fn get_string(&self, vrs: &[u32]) -> (c_int, Vec<String>) {
        let mut out: Vec<Str> = vec![ptr::null(); vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s =
            unsafe { (self.api().get_string)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        (s, out.into_iter().map(lossy).collect())
    }

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_fmu_state(&self) -> (c_int, Handle) {
        let mut st: Handle = ptr::null_mut();
        // SAFETY: `st` is a valid out pointer.
        let s = unsafe { (self.api().get_fmu_state)(self.c, &mut st) };
        (s, st)
    }

    /// `fmi2SetFMUstate`.
    pub fn set_fmu_state(&self, st: Handle) -> c_int {
        // SAFETY: the state is only a key for the unit.
        unsafe { (self.api().set_fmu_state)(self.c, st) }
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_fmu_state(&self, st: &mut Handle) -> c_int {
        // SAFETY: `st` is a valid in/out pointer.
        unsafe { (self.api().free_fmu_state)(self.c, st) }
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize(&self, st: Handle) -> (c_int, Vec<u8>) {
        let mut n = 0usize;
        // SAFETY: `n` is a valid out pointer.
        let s = unsafe { (self.api().serialized_fmu_state_size)(self.c, st, &mut n) };
        if s != OK {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; n];
        // SAFETY: the buffer has `n` bytes.
        let s = unsafe { (self.api().serialize_fmu_state)(self.c, st, buf.as_mut_ptr().cast(), n) };
        (s, buf)
    }

    /// `fmi2DeSerializeFMUstate` into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (c_int, Handle) {
        let mut st: Handle = ptr::null_mut();
        // SAFETY: `bytes` has `bytes.len()` readable bytes; `st` is a valid out pointer.
        let s = unsafe {
            (self.api().deserialize_fmu_state)(self.c, bytes.as_ptr().cast(), bytes.len(), &mut st)
        };
        (s, st)
    }

    /// `fmi2GetRealStatus`.
    pub fn real_status(&self, k: c_int) -> (c_int, f64) {
        let mut v = f64::NAN;
        // SAFETY: valid out pointer.
        let s = unsafe { (self.api().get_real_status)(self.c, k, &mut v) };
        (s, v)
    }

    /// `fmi2GetBooleanStatus`.
    pub fn boolean_status(&self, k: c_int) -> (c_int, c_int) {
        let mut v = -1;
        // SAFETY: valid out pointer.
        let s = unsafe { (self.api().get_boolean_status)(self.c, k, &mut v) };
        (s, v)
    }

    /// All outputs (status, values).
    pub fn outputs(&self) -> (c_int, Vec<f64>) {
        self.get_real(&self.unit.outputs())
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        if !self.freed {
            self.free();
        }
    }
}

impl Instance<'_> {
    /// `fmi2FreeInstance` on a wrapped foreign handle (no bookkeeping).
    pub fn free_raw(&self) {
        // SAFETY: the unit accepts any handle value.
        unsafe { (self.unit.api.free_instance)(self.c) }
    }
}
