//! FMI 3.0 through the real C boundary: `dlopen` the `lag_fmu` example cdylib (which exports
//! both FMI 2 and FMI 3), resolve every `fmi3*` symbol and drive a Co-Simulation run through the
//! function pointers with a non-variadic `fmi3LogMessageCallback`.

use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;
use std::ptr;
use std::sync::Mutex;

use fmi_glue::demo::{self, vr};
use fmi_glue::fmi3::types::*;
use fmi_glue::CoSimModel;

struct Lib(*mut c_void);

impl Lib {
    fn open() -> Lib {
        let exe = std::env::current_exe().unwrap();
        let path: PathBuf = exe
            .parent()
            .and_then(|d| d.parent())
            .unwrap()
            .join("examples/liblag_fmu.so");
        assert!(
            path.exists(),
            "{} missing: run `cargo test -p fmi-glue`",
            path.display()
        );
        let c = CString::new(path.to_str().unwrap()).unwrap();
        // SAFETY: `c` is a NUL-terminated path that outlives the call; dlopen has no other
        // precondition.
        let h = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        assert!(!h.is_null());
        Lib(h)
    }
    fn raw(&self, name: &str) -> *mut c_void {
        let c = CString::new(name).unwrap();
        // SAFETY: `self.0` is a handle dlopen returned (the library stays loaded while `self`
        // lives) and `c` a NUL-terminated name.
        unsafe { libc::dlsym(self.0, c.as_ptr()) }
    }
    /// # Safety
    /// `T` must be the function pointer type of the symbol.
    unsafe fn sym<T: Copy>(&self, name: &str) -> T {
        let p = self.raw(name);
        assert!(!p.is_null(), "{name} not exported");
        // SAFETY: `p` is a non-NULL symbol, and the caller's contract makes `T` its function
        // pointer type.
        unsafe { std::mem::transmute_copy(&p) }
    }
}

static LOG: Mutex<Vec<(i32, String, String)>> = Mutex::new(Vec::new());

unsafe extern "C" fn log_message(
    _env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the glue's logger passes NUL-terminated category and message strings, valid during
    // the callback.
    let cat = unsafe { CStr::from_ptr(category) }
        .to_string_lossy()
        .into_owned();
    // SAFETY: as for `category`: a NUL-terminated string valid during the callback.
    let msg = unsafe { CStr::from_ptr(message) }
        .to_string_lossy()
        .into_owned();
    LOG.lock().unwrap().push((status as i32, cat, msg));
}

fn logged(needle: &str) -> bool {
    LOG.lock().unwrap().iter().any(|r| r.2.contains(needle))
}

type InstCs = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    fmi3Boolean,
    *const u32,
    usize,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3IntermediateUpdateCallback,
) -> fmi3Instance;
type InstMe = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
) -> fmi3Instance;
type One = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
type Init =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, f64, f64, fmi3Boolean, f64) -> fmi3Status;
type GetF = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut f64, usize) -> fmi3Status;
type SetF = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *const f64, usize) -> fmi3Status;
type GetI = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut i32, usize) -> fmi3Status;
type GetS =
    unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut fmi3String, usize) -> fmi3Status;
type GetU8 = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut u8, usize) -> fmi3Status;
type Step = unsafe extern "C" fn(
    fmi3Instance,
    f64,
    f64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut f64,
) -> fmi3Status;
type GetState = unsafe extern "C" fn(fmi3Instance, *mut fmi3FMUState) -> fmi3Status;
type SetState = unsafe extern "C" fn(fmi3Instance, fmi3FMUState) -> fmi3Status;
type Size = unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut usize) -> fmi3Status;
type Ser = unsafe extern "C" fn(fmi3Instance, fmi3FMUState, *mut u8, usize) -> fmi3Status;
type De = unsafe extern "C" fn(fmi3Instance, *const u8, usize, *mut fmi3FMUState) -> fmi3Status;
type Dd = unsafe extern "C" fn(
    fmi3Instance,
    *const u32,
    usize,
    *const u32,
    usize,
    *const f64,
    usize,
    *mut f64,
    usize,
) -> fmi3Status;

const OK: fmi3Status = fmi3Status::OK;
const ERROR: fmi3Status = fmi3Status::Error;

#[test]
fn every_fmi3_function_is_exported() {
    let lib = Lib::open();
    assert_eq!(fmi_glue::fmi3::EXPORTED_FUNCTIONS.len(), 75);
    let missing: Vec<&str> = fmi_glue::fmi3::EXPORTED_FUNCTIONS
        .iter()
        .copied()
        .filter(|n| lib.raw(n).is_null())
        .collect();
    assert!(missing.is_empty(), "missing: {missing:?}");
    // The FMI 2 set is there too (one cdylib, both versions).
    assert!(!lib.raw("fmi2DoStep").is_null());
    // SAFETY: fmi3GetVersion has this signature in the FMI 3.0 header and returns a static
    // NUL-terminated string.
    unsafe {
        let v: unsafe extern "C" fn() -> *const c_char = lib.sym("fmi3GetVersion");
        assert_eq!(CStr::from_ptr(v()).to_str().unwrap(), "3.0");
    }
}

#[test]
fn co_simulation_through_dlsym() {
    let lib = Lib::open();
    let token = CString::new(demo::Lag::INSTANTIATION_TOKEN.as_str()).unwrap();
    // SAFETY: each symbol is cast to the FMI 3.0 header's signature of its name; every pointer
    // passed is a live local, literal or CString during the calls.
    unsafe {
        let inst: InstCs = lib.sym("fmi3InstantiateCoSimulation");
        let inst_me: InstMe = lib.sym("fmi3InstantiateModelExchange");
        let init: Init = lib.sym("fmi3EnterInitializationMode");
        let exit: One = lib.sym("fmi3ExitInitializationMode");
        let terminate: One = lib.sym("fmi3Terminate");
        let reset: One = lib.sym("fmi3Reset");
        let free: unsafe extern "C" fn(fmi3Instance) = lib.sym("fmi3FreeInstance");
        let get_f: GetF = lib.sym("fmi3GetFloat64");
        let set_f: SetF = lib.sym("fmi3SetFloat64");
        let get_i: GetI = lib.sym("fmi3GetInt32");
        let get_s: GetS = lib.sym("fmi3GetString");
        let get_u8: GetU8 = lib.sym("fmi3GetUInt8");
        let step: Step = lib.sym("fmi3DoStep");
        let get_state: GetState = lib.sym("fmi3GetFMUState");
        let set_state: SetState = lib.sym("fmi3SetFMUState");
        let size: Size = lib.sym("fmi3SerializedFMUStateSize");
        let ser: Ser = lib.sym("fmi3SerializeFMUState");
        let de: De = lib.sym("fmi3DeserializeFMUState");
        let dd: Dd = lib.sym("fmi3GetDirectionalDerivative");
        let adj: Dd = lib.sym("fmi3GetAdjointDerivative");
        let enter_config: One = lib.sym("fmi3EnterConfigurationMode");
        let derivs: unsafe extern "C" fn(fmi3Instance, *mut f64, usize) -> fmi3Status =
            lib.sym("fmi3GetContinuousStateDerivatives");
        let fmi2_terminate: unsafe extern "C" fn(*mut c_void) -> i32 = lib.sym("fmi2Terminate");

        let cs = |name: &CStr, tok: &CStr, event_mode: u8| {
            inst(
                name.as_ptr(),
                tok.as_ptr(),
                ptr::null(),
                0,
                1,
                event_mode,
                0,
                ptr::null(),
                0,
                ptr::null_mut(),
                Some(log_message),
                None,
            )
        };
        // Refusals, each with its reason logged.
        assert!(cs(c"bad", c"{nope}", 0).is_null());
        assert!(logged("does not match this binary's token"));
        assert!(cs(c"ev", token.as_c_str(), 1).is_null());
        assert!(logged("hasEventMode"));
        let me = inst_me(
            c"me".as_ptr(),
            token.as_ptr(),
            ptr::null(),
            0,
            0,
            ptr::null_mut(),
            Some(log_message),
        );
        assert!(me.is_null());
        assert!(logged("Model Exchange is not supported"));

        let c = cs(c"lag3", token.as_c_str(), 0);
        assert!(!c.is_null());
        // Not an FMI 2 instance: the FMI 2 function does not know the handle.
        assert_eq!(fmi2_terminate(c), 3);
        let (mut ev, mut term, mut early, mut last) = (7u8, 7u8, 7u8, -1.0);
        assert_eq!(
            step(c, 0.0, 0.1, 0, &mut ev, &mut term, &mut early, &mut last),
            ERROR
        );
        assert!(logged(
            "Illegal call sequence: fmi3DoStep is not allowed in state Instantiated"
        ));
        assert_eq!(reset(c), OK);
        assert_eq!(set_f(c, [vr::TAU].as_ptr(), 1, [0.2].as_ptr(), 1), OK);
        assert_eq!(init(c, 0, 0.0, 0.0, 1, 1.0), OK);
        assert_eq!(exit(c), OK);
        let mut st: fmi3FMUState = ptr::null_mut();
        assert_eq!(get_state(c, &mut st), OK);
        let h = 0.01;
        for n in 0..100 {
            assert_eq!(
                step(
                    c,
                    n as f64 * h,
                    h,
                    0,
                    &mut ev,
                    &mut term,
                    &mut early,
                    &mut last
                ),
                OK
            );
            assert_eq!((ev, term, early), (0, 0, 0));
            assert!((last - (n + 1) as f64 * h).abs() < 1e-12);
        }
        let mut x = [0.0; 2];
        // The implicit independent variable `time` (vr 0 is unused by the demo table).
        assert_eq!(get_f(c, [vr::X, 0].as_ptr(), 2, x.as_mut_ptr(), 2), OK);
        let exact = 1.0 - (-1.0f64 / 0.2).exp();
        assert!((x[0] - exact).abs() < 1e-12, "{} vs {exact}", x[0]);
        assert!((x[1] - 1.0).abs() < 1e-12);
        let mut n = [0i32];
        assert_eq!(get_i(c, [vr::STEPS].as_ptr(), 1, n.as_mut_ptr(), 1), OK);
        assert_eq!(n[0], 100);
        // No UInt8 variables: no references is fine, a reference names the real type.
        let mut b = [0u8];
        assert_eq!(get_u8(c, ptr::null(), 0, b.as_mut_ptr(), 0), OK);
        // Directional and adjoint derivative of y = k u (demo model).
        let mut s = [0.0];
        assert_eq!(
            dd(
                c,
                [vr::Y].as_ptr(),
                1,
                [vr::U].as_ptr(),
                1,
                [1.0].as_ptr(),
                1,
                s.as_mut_ptr(),
                1
            ),
            OK
        );
        assert_eq!(s[0], 2.0);
        assert_eq!(
            adj(
                c,
                [vr::Y].as_ptr(),
                1,
                [vr::U].as_ptr(),
                1,
                [3.0].as_ptr(),
                1,
                s.as_mut_ptr(),
                1
            ),
            OK
        );
        assert_eq!(s[0], 6.0);

        // Serialise the state saved at t = 0 and restore it from the bytes.
        let mut len = 0;
        assert_eq!(size(c, st, &mut len), OK);
        let mut bytes = vec![0u8; len];
        assert_eq!(ser(c, st, bytes.as_mut_ptr(), len), OK);
        let mut st2: fmi3FMUState = ptr::null_mut();
        assert_eq!(de(c, bytes.as_ptr(), len, &mut st2), OK);
        assert_eq!(set_state(c, st2), OK);
        assert_eq!(get_f(c, [vr::X, 0].as_ptr(), 2, x.as_mut_ptr(), 2), OK);
        assert_eq!(x, [0.0, 0.0]);
        let mut label: fmi3String = ptr::null();
        assert_eq!(get_s(c, [vr::LABEL].as_ptr(), 1, &mut label, 1), OK);
        assert_eq!(CStr::from_ptr(label).to_str().unwrap(), "demo");
        // nValues must match (no arrays).
        assert_eq!(get_f(c, [vr::X].as_ptr(), 1, x.as_mut_ptr(), 2), ERROR);
        assert!(logged("nValues = 2"));
        assert_eq!(set_state(c, st2), OK);
        assert_eq!(get_u8(c, [vr::X].as_ptr(), 1, b.as_mut_ptr(), 1), ERROR);
        assert!(logged(
            "is the Float64 variable \"x\"; this FMU has no UInt8 variables"
        ));
        // Unsupported features: error with a message.
        assert_eq!(set_state(c, st2), OK);
        assert_eq!(enter_config(c), ERROR);
        assert!(logged("no structural parameters"));
        assert_eq!(set_state(c, st2), OK);
        let mut d = [9.0];
        assert_eq!(derivs(c, d.as_mut_ptr(), 1), ERROR);
        assert_eq!(d, [9.0]);
        assert_eq!(set_state(c, st2), OK);
        assert_eq!(terminate(c), OK);
        free(c);
        assert_eq!(terminate(c), ERROR, "freed handle");
        free(ptr::null_mut());
        // Errors are logged with status fmi3Error and the status category.
        assert!(LOG
            .lock()
            .unwrap()
            .iter()
            .any(|r| r.0 == 3 && r.1 == "logStatusError"));
    }
}
