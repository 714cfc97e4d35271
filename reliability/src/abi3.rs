//! The FMI 3.0 side of the C-ABI master: the `<id>-fmi3.fmu` archive is unpacked, its shared
//! library loaded with `dlopen`, the `fmi3*` symbols resolved with `dlsym`, the instantiation
//! token and the variables read from its `modelDescription.xml`.
//!
//! As in [`crate::abi`], the types are declared here from the standard's headers, independently
//! of `fmi-glue`, and statuses are plain `c_int`. FMI 3's `fmi3LogMessageCallback` is not
//! variadic, so the logger is an ordinary `extern "C"` function.

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::ptr;
use std::sync::OnceLock;

use crate::abi::{
    fmu_dir, open_library, read_entry, Log, Record, VarType, CONTROLLER, PLANT, SENSORS,
};

/// `fmi3Instance`, `fmi3FMUState`.
pub type Handle = *mut c_void;

/// `fmi3OK`.
pub const OK: c_int = 0;
/// `fmi3Error`.
pub const ERROR: c_int = 3;

type I = Handle;
type Vr = u32;
type Str = *const c_char;
/// `fmi3Boolean` (C `bool`).
pub type Boolean = u8;

/// `fmi3LogMessageCallback`.
pub type LogMessage = unsafe extern "C" fn(*mut c_void, c_int, Str, Str);

/// The FMI 3.0 functions the harness calls, resolved from the library.
#[allow(missing_docs)]
pub struct Api {
    pub instantiate_model_exchange:
        unsafe extern "C" fn(Str, Str, Str, Boolean, Boolean, *mut c_void, LogMessage) -> I,
    pub instantiate_co_simulation: unsafe extern "C" fn(
        Str,
        Str,
        Str,
        Boolean,
        Boolean,
        Boolean,
        Boolean,
        *const Vr,
        usize,
        *mut c_void,
        LogMessage,
        *const c_void,
    ) -> I,
    pub free_instance: unsafe extern "C" fn(I),
    pub enter_initialization_mode:
        unsafe extern "C" fn(I, Boolean, f64, f64, Boolean, f64) -> c_int,
    pub exit_initialization_mode: unsafe extern "C" fn(I) -> c_int,
    pub enter_event_mode: unsafe extern "C" fn(I) -> c_int,
    pub terminate: unsafe extern "C" fn(I) -> c_int,
    pub reset: unsafe extern "C" fn(I) -> c_int,
    pub get_float64: unsafe extern "C" fn(I, *const Vr, usize, *mut f64, usize) -> c_int,
    pub get_int32: unsafe extern "C" fn(I, *const Vr, usize, *mut i32, usize) -> c_int,
    pub get_boolean: unsafe extern "C" fn(I, *const Vr, usize, *mut Boolean, usize) -> c_int,
    pub get_string: unsafe extern "C" fn(I, *const Vr, usize, *mut Str, usize) -> c_int,
    pub set_float64: unsafe extern "C" fn(I, *const Vr, usize, *const f64, usize) -> c_int,
    pub set_int32: unsafe extern "C" fn(I, *const Vr, usize, *const i32, usize) -> c_int,
    pub set_string: unsafe extern "C" fn(I, *const Vr, usize, *const Str, usize) -> c_int,
    pub do_step: unsafe extern "C" fn(
        I,
        f64,
        f64,
        Boolean,
        *mut Boolean,
        *mut Boolean,
        *mut Boolean,
        *mut f64,
    ) -> c_int,
    pub update_discrete_states: unsafe extern "C" fn(
        I,
        *mut Boolean,
        *mut Boolean,
        *mut Boolean,
        *mut Boolean,
        *mut Boolean,
        *mut f64,
    ) -> c_int,
    pub enter_continuous_time_mode: unsafe extern "C" fn(I) -> c_int,
    pub set_debug_logging: unsafe extern "C" fn(I, Boolean, usize, *const Str) -> c_int,
    pub set_boolean: unsafe extern "C" fn(I, *const Vr, usize, *const Boolean, usize) -> c_int,
    pub get_fmu_state: unsafe extern "C" fn(I, *mut Handle) -> c_int,
    pub set_fmu_state: unsafe extern "C" fn(I, Handle) -> c_int,
    pub free_fmu_state: unsafe extern "C" fn(I, *mut Handle) -> c_int,
    pub serialized_fmu_state_size: unsafe extern "C" fn(I, Handle, *mut usize) -> c_int,
    pub serialize_fmu_state: unsafe extern "C" fn(I, Handle, *mut u8, usize) -> c_int,
    pub deserialize_fmu_state: unsafe extern "C" fn(I, *const u8, usize, *mut Handle) -> c_int,
}

/// A variable of the FMI 3 model description.
#[derive(Clone, Debug)]
pub struct Var {
    /// `name`.
    pub name: String,
    /// `valueReference`.
    pub vr: u32,
    /// Type element (`Float64` is [`VarType::Real`], `Int32` is [`VarType::Integer`]).
    pub ty: VarType,
    /// `causality` (`local` when absent).
    pub causality: String,
}

/// One loaded FMI 3 unit.
pub struct Unit {
    /// `modelIdentifier`.
    pub id: &'static str,
    /// `instantiationToken`.
    pub token: CString,
    /// Whether the XML declares `<ModelExchange>`.
    pub model_exchange: bool,
    /// The variables.
    pub vars: Vec<Var>,
    /// The resolved functions.
    pub api: Api,
    /// The C names of the functions in [`Api`] (the harness's view of the ABI).
    pub resolved: Vec<&'static str>,
    /// The `dlopen` handle (never closed).
    library: usize,
}

// SAFETY: plain function pointers and owned data; the library is never dlclose'd.
unsafe impl Sync for Unit {}
// SAFETY: as above.
unsafe impl Send for Unit {}

/// Token, `<ModelExchange>` present, and the variables of an FMI 3 model description.
pub fn parse_model_description(xml: &str) -> Result<(String, bool, Vec<Var>), String> {
    use quick_xml::events::Event;
    let mut r = quick_xml::Reader::from_str(xml);
    let (mut token, mut me, mut in_vars) = (None, false, false);
    let mut vars = Vec::new();
    loop {
        match r.read_event().map_err(|e| e.to_string())? {
            Event::End(e) if e.name().as_ref() == b"ModelVariables" => in_vars = false,
            Event::Start(e) | Event::Empty(e) => {
                let mut attrs = Vec::new();
                for a in e.attributes() {
                    let a = a.map_err(|e| e.to_string())?;
                    let v = a.unescape_value().map_err(|e| e.to_string())?;
                    attrs.push((a.key.as_ref().to_vec(), v.into_owned()));
                }
                let get = |k: &[u8]| attrs.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
                let ty = match e.name().as_ref() {
                    b"fmiModelDescription" => {
                        token = get(b"instantiationToken");
                        continue;
                    }
                    b"ModelExchange" => {
                        me = true;
                        continue;
                    }
                    b"ModelVariables" => {
                        in_vars = true;
                        continue;
                    }
                    b"Float64" => VarType::Real,
                    b"Int32" => VarType::Integer,
                    b"Boolean" => VarType::Boolean,
                    b"String" => VarType::String,
                    _ => continue,
                };
                if in_vars {
                    vars.push(Var {
                        name: get(b"name").ok_or("variable without name")?,
                        vr: get(b"valueReference")
                            .ok_or("variable without valueReference")?
                            .parse()
                            .map_err(|e| format!("valueReference: {e}"))?,
                        ty,
                        causality: get(b"causality").unwrap_or_else(|| "local".into()),
                    });
                }
            }
            Event::Eof => break,
            _ => {}
        }
    }
    Ok((token.ok_or("no instantiationToken")?, me, vars))
}

static PLANT_UNIT: OnceLock<Unit> = OnceLock::new();
static CONTROLLER_UNIT: OnceLock<Unit> = OnceLock::new();
static SENSORS_UNIT: OnceLock<Unit> = OnceLock::new();

/// The FMI 3 plant, loaded once per process.
pub fn plant() -> &'static Unit {
    PLANT_UNIT.get_or_init(|| Unit::load(PLANT).unwrap_or_else(|e| panic!("{e}")))
}

/// The FMI 3 controller, loaded once per process.
pub fn controller() -> &'static Unit {
    CONTROLLER_UNIT.get_or_init(|| Unit::load(CONTROLLER).unwrap_or_else(|e| panic!("{e}")))
}

/// Both FMI 3 units.
pub fn units() -> [&'static Unit; 2] {
    [plant(), controller()]
}

/// The FMI 3 sensor unit, loaded once per process.
pub fn sensors() -> &'static Unit {
    SENSORS_UNIT.get_or_init(|| Unit::load(SENSORS).unwrap_or_else(|e| panic!("{e}")))
}

/// Every FMI 3 unit: [`units`] and the sensor unit.
pub fn all_units() -> [&'static Unit; 3] {
    [plant(), controller(), sensors()]
}

impl Unit {
    /// Unpack `<fmu_dir>/<id>-fmi3.fmu`, load `binaries/x86_64-linux/<id>.so`, resolve the API.
    pub fn load(id: &'static str) -> Result<Unit, String> {
        let archive = fmu_dir().join(format!("{id}-fmi3.fmu"));
        let xml = read_entry(&archive, "modelDescription.xml")?;
        let xml = String::from_utf8(xml).map_err(|e| e.to_string())?;
        let (token, model_exchange, vars) = parse_model_description(&xml)?;
        let (lib, _) = open_library(
            &archive,
            &format!("binaries/x86_64-linux/{id}.so"),
            id,
            "reliability3",
        )?;
        let mut resolved = Vec::new();
        // SAFETY: the symbols are FMI 3.0 functions with exactly the declared signatures.
        let api = unsafe { resolve(lib, &mut resolved)? };
        Ok(Unit {
            id,
            token: CString::new(token).map_err(|e| e.to_string())?,
            model_exchange,
            vars,
            api,
            resolved,
            library: lib as usize,
        })
    }

    /// Value reference of `name`.
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// Value references of the Real (Float64) outputs, in table order.
    pub fn outputs(&self) -> Vec<u32> {
        self.vars
            .iter()
            .filter(|v| v.causality == "output" && v.ty == VarType::Real)
            .map(|v| v.vr)
            .collect()
    }

    /// The address of an exported symbol (NULL when it is not exported).
    pub fn symbol(&self, name: &str) -> *mut c_void {
        let Ok(c) = CString::new(name) else {
            return ptr::null_mut();
        };
        // SAFETY: the handle is a live dlopen handle; dlsym only looks the name up.
        unsafe { libc::dlsym(self.library as *mut c_void, c.as_ptr()) }
    }

    /// Whether the library exports a symbol of that name.
    pub fn exports(&self, name: &str) -> bool {
        !self.symbol(name).is_null()
    }

    /// The variable called `name`.
    pub fn var(&self, name: &str) -> &Var {
        self.vars
            .iter()
            .find(|v| v.name == name)
            .unwrap_or_else(|| panic!("{}: no variable {name}", self.id))
    }

    /// A Co-Simulation instance (logging on, no event mode, no early return) or a Model
    /// Exchange one.
    pub fn instantiate(&self, name: &str, model_exchange: bool) -> Instance<'_> {
        let log = Log::new();
        let n = CString::new(name).unwrap_or_default();
        let env = &*log as *const Log as *mut c_void;
        // SAFETY: valid strings, a logger that records into `log`, which outlives the instance.
        let c = unsafe {
            if model_exchange {
                (self.api.instantiate_model_exchange)(
                    n.as_ptr(),
                    self.token.as_ptr(),
                    ptr::null(),
                    0,
                    1,
                    env,
                    record,
                )
            } else {
                (self.api.instantiate_co_simulation)(
                    n.as_ptr(),
                    self.token.as_ptr(),
                    ptr::null(),
                    0,
                    1,
                    0,
                    0,
                    ptr::null(),
                    0,
                    env,
                    record,
                    ptr::null(),
                )
            }
        };
        assert!(!c.is_null(), "{}: fmi3Instantiate* returned NULL", self.id);
        Instance {
            unit: self,
            c,
            log,
            last_successful_time: std::cell::Cell::new(f64::NAN),
            freed: false,
        }
    }
}

/// The harness's logger callback: records into the [`Log`] passed as the instance environment.
pub fn record_logger() -> LogMessage {
    record
}

unsafe extern "C" fn record(env: *mut c_void, status: c_int, category: Str, message: Str) {
    if env.is_null() {
        return;
    }
    let text = |p: Str| {
        if p.is_null() {
            "<NULL>".to_string()
        } else {
            // SAFETY: the units pass NUL-terminated strings.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    // SAFETY: env is the address of a boxed Log that outlives the instance.
    let log = unsafe { &*(env as *const Log) };
    let message = text(message);
    log.push(Record {
        instance: String::new(),
        status,
        category: text(category),
        format: message.clone(),
        message,
    });
}

/// # Safety
/// `lib` is a handle from `dlopen` of an FMI 3.0 binary.
unsafe fn resolve(lib: *mut c_void, resolved: &mut Vec<&'static str>) -> Result<Api, String> {
    macro_rules! sym {
        ($name:literal) => {{
            resolved.push($name);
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
        instantiate_model_exchange: sym!("fmi3InstantiateModelExchange"),
        instantiate_co_simulation: sym!("fmi3InstantiateCoSimulation"),
        free_instance: sym!("fmi3FreeInstance"),
        enter_initialization_mode: sym!("fmi3EnterInitializationMode"),
        exit_initialization_mode: sym!("fmi3ExitInitializationMode"),
        enter_event_mode: sym!("fmi3EnterEventMode"),
        terminate: sym!("fmi3Terminate"),
        reset: sym!("fmi3Reset"),
        get_float64: sym!("fmi3GetFloat64"),
        get_int32: sym!("fmi3GetInt32"),
        get_boolean: sym!("fmi3GetBoolean"),
        get_string: sym!("fmi3GetString"),
        set_float64: sym!("fmi3SetFloat64"),
        set_int32: sym!("fmi3SetInt32"),
        set_string: sym!("fmi3SetString"),
        do_step: sym!("fmi3DoStep"),
        update_discrete_states: sym!("fmi3UpdateDiscreteStates"),
        enter_continuous_time_mode: sym!("fmi3EnterContinuousTimeMode"),
        set_debug_logging: sym!("fmi3SetDebugLogging"),
        set_boolean: sym!("fmi3SetBoolean"),
        get_fmu_state: sym!("fmi3GetFMUState"),
        set_fmu_state: sym!("fmi3SetFMUState"),
        free_fmu_state: sym!("fmi3FreeFMUState"),
        serialized_fmu_state_size: sym!("fmi3SerializedFMUStateSize"),
        serialize_fmu_state: sym!("fmi3SerializeFMUState"),
        deserialize_fmu_state: sym!("fmi3DeserializeFMUState"),
    })
}

/// An FMI 3 instance and its log; freed on drop.
pub struct Instance<'u> {
    /// The unit.
    pub unit: &'u Unit,
    /// The `fmi3Instance`.
    pub c: Handle,
    /// Its log.
    pub log: Box<Log>,
    /// `lastSuccessfulTime` of the last `fmi3DoStep` that was not an Error.
    pub last_successful_time: std::cell::Cell<f64>,
    /// Whether [`Instance::free`] was called (the handle is dangling, the log stays).
    pub freed: bool,
}

impl Instance<'_> {
    fn api(&self) -> &Api {
        &self.unit.api
    }

    /// Messages logged so far.
    pub fn messages(&self) -> Vec<String> {
        self.log.records().into_iter().map(|r| r.message).collect()
    }

    /// `fmi3EnterInitializationMode(no tolerance, start 0, no stop)`.
    pub fn enter(&self) -> c_int {
        // SAFETY: scalar arguments; the unit checks the handle.
        unsafe { (self.api().enter_initialization_mode)(self.c, 0, 0.0, 0.0, 0, 0.0) }
    }

    /// `fmi3ExitInitializationMode`.
    pub fn exit(&self) -> c_int {
        // SAFETY: as `enter`.
        unsafe { (self.api().exit_initialization_mode)(self.c) }
    }

    /// `fmi3EnterEventMode`.
    pub fn enter_event_mode(&self) -> c_int {
        // SAFETY: as `enter`.
        unsafe { (self.api().enter_event_mode)(self.c) }
    }

    /// `fmi3EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&self) -> c_int {
        // SAFETY: as `enter`.
        unsafe { (self.api().enter_continuous_time_mode)(self.c) }
    }

    /// `fmi3UpdateDiscreteStates` (the flags are discarded).
    pub fn update_discrete_states(&self) -> c_int {
        let mut flags = [0 as Boolean; 5];
        let mut next = 0.0;
        let [a, b, c, d, e] = &mut flags;
        // SAFETY: valid out pointers.
        unsafe { (self.api().update_discrete_states)(self.c, a, b, c, d, e, &mut next) }
    }

    /// `fmi3FreeInstance`; the log stays readable (a unit that logged through a freed handle
    /// would show up in it).
    pub fn free(&mut self) {
        // SAFETY: the handle came from this unit's instantiate and is freed once.
        unsafe { (self.api().free_instance)(self.c) };
        self.freed = true;
    }

    /// `fmi3EnterInitializationMode` with every argument given.
    pub fn enter_with(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> c_int {
        let (td, tol) = tolerance.map_or((0, 0.0), |t| (1, t));
        let (sd, stop) = stop.map_or((0, 0.0), |t| (1, t));
        // SAFETY: scalar arguments; the unit checks the handle.
        unsafe { (self.api().enter_initialization_mode)(self.c, td, tol, start, sd, stop) }
    }

    /// `fmi3SetDebugLogging` with one category.
    pub fn set_debug_logging(&self, on: bool, category: &str) -> c_int {
        let c = CString::new(category).unwrap_or_default();
        let p = [c.as_ptr()];
        // SAFETY: one valid string.
        unsafe { (self.api().set_debug_logging)(self.c, Boolean::from(on), 1, p.as_ptr()) }
    }

    /// `fmi3SetBoolean`.
    pub fn set_boolean(&self, vrs: &[u32], values: &[Boolean]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays have `vrs.len()` elements.
        unsafe {
            (self.api().set_boolean)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), vrs.len())
        }
    }

    /// `fmi3GetFMUState` into a new state.
    pub fn get_fmu_state(&self) -> (c_int, Handle) {
        let mut st: Handle = ptr::null_mut();
        // SAFETY: a valid out pointer.
        let s = unsafe { (self.api().get_fmu_state)(self.c, &mut st) };
        (s, st)
    }

    /// `fmi3SetFMUState`.
    pub fn set_fmu_state(&self, st: Handle) -> c_int {
        // SAFETY: the unit checks the state handle.
        unsafe { (self.api().set_fmu_state)(self.c, st) }
    }

    /// `fmi3FreeFMUState`.
    pub fn free_fmu_state(&self, st: &mut Handle) -> c_int {
        // SAFETY: a valid in/out pointer.
        unsafe { (self.api().free_fmu_state)(self.c, st) }
    }

    /// `fmi3SerializedFMUStateSize` + `fmi3SerializeFMUState`.
    pub fn serialize(&self, st: Handle) -> (c_int, Vec<u8>) {
        let mut n = 0usize;
        // SAFETY: a valid out pointer.
        let s = unsafe { (self.api().serialized_fmu_state_size)(self.c, st, &mut n) };
        if s != OK {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; n];
        // SAFETY: the buffer has `n` bytes.
        let s = unsafe { (self.api().serialize_fmu_state)(self.c, st, buf.as_mut_ptr(), n) };
        (s, buf)
    }

    /// `fmi3DeserializeFMUState` into a new state.
    pub fn deserialize(&self, bytes: &[u8]) -> (c_int, Handle) {
        let mut st: Handle = ptr::null_mut();
        // SAFETY: the buffer has `bytes.len()` bytes; a valid out pointer.
        let s = unsafe {
            (self.api().deserialize_fmu_state)(self.c, bytes.as_ptr(), bytes.len(), &mut st)
        };
        (s, st)
    }

    /// `fmi3Terminate`.
    pub fn terminate(&self) -> c_int {
        // SAFETY: as `enter`.
        unsafe { (self.api().terminate)(self.c) }
    }

    /// `fmi3Reset`.
    pub fn reset(&self) -> c_int {
        // SAFETY: as `enter`.
        unsafe { (self.api().reset)(self.c) }
    }

    /// `fmi3DoStep(t, h)`; the status and `lastSuccessfulTime`.
    pub fn do_step(&self, t: f64, h: f64) -> (c_int, f64) {
        let (mut event, mut terminate, mut early, mut last) = (0, 0, 0, f64::NAN);
        // SAFETY: valid out pointers.
        let s = unsafe {
            (self.api().do_step)(
                self.c,
                t,
                h,
                0,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s < ERROR {
            self.last_successful_time.set(last);
        }
        (s, last)
    }

    /// Enter (start 0, no stop) and exit initialization; the worst status.
    pub fn initialize(&self) -> c_int {
        self.enter().max(self.exit())
    }

    /// All outputs (status, values).
    pub fn outputs(&self) -> (c_int, Vec<f64>) {
        self.get_float64(&self.unit.outputs())
    }

    /// `fmi3SetFloat64`.
    pub fn set_float64(&self, vrs: &[u32], values: &[f64]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays have `vrs.len()` elements.
        unsafe {
            (self.api().set_float64)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), vrs.len())
        }
    }

    /// `fmi3SetInt32`.
    pub fn set_int32(&self, vrs: &[u32], values: &[i32]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: both arrays have `vrs.len()` elements.
        unsafe {
            (self.api().set_int32)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), vrs.len())
        }
    }

    /// `fmi3SetString` (each text must not contain NUL).
    pub fn set_string(&self, vrs: &[u32], values: &[&str]) -> c_int {
        assert_eq!(vrs.len(), values.len());
        let owned: Vec<CString> = values
            .iter()
            .map(|s| CString::new(*s).unwrap_or_default())
            .collect();
        let ptrs: Vec<Str> = owned.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: both arrays have `vrs.len()` elements; the strings outlive the call.
        unsafe {
            (self.api().set_string)(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr(), vrs.len())
        }
    }

    /// `fmi3GetFloat64`; NaN where nothing was written.
    pub fn get_float64(&self, vrs: &[u32]) -> (c_int, Vec<f64>) {
        let mut out = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s = unsafe {
            (self.api().get_float64)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), vrs.len())
        };
        (s, out)
    }

    /// `fmi3GetInt32`.
    pub fn get_int32(&self, vrs: &[u32]) -> (c_int, Vec<i32>) {
        let mut out = vec![i32::MIN; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s = unsafe {
            (self.api().get_int32)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), vrs.len())
        };
        (s, out)
    }

    /// `fmi3GetBoolean`.
    pub fn get_boolean(&self, vrs: &[u32]) -> (c_int, Vec<Boolean>) {
        let mut out = vec![u8::MAX; vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s = unsafe {
            (self.api().get_boolean)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), vrs.len())
        };
        (s, out)
    }

    /// `fmi3GetString`, copied out.
    pub fn get_string(&self, vrs: &[u32]) -> (c_int, Vec<String>) {
        let mut out: Vec<Str> = vec![ptr::null(); vrs.len()];
        // SAFETY: both arrays have `vrs.len()` elements.
        let s = unsafe {
            (self.api().get_string)(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), vrs.len())
        };
        let copy = |p: Str| {
            if p.is_null() {
                "<NULL>".to_string()
            } else {
                // SAFETY: the unit returns NUL-terminated strings valid until the next call.
                unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
            }
        };
        (s, out.into_iter().map(copy).collect())
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        if !self.freed {
            self.free();
        }
    }
}
