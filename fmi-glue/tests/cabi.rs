//! The real C boundary: load the `lag_fmu` example cdylib (built by `cargo test -p fmi-glue`,
//! which builds the examples first) with `dlopen`, resolve every FMI 2.0 symbol with `dlsym` and
//! drive a simulation through the function pointers, as a C master does.

mod common;

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::path::PathBuf;
use std::ptr;

use common::{callbacks, Log, ERROR, OK};
use fmi_glue::demo::{self, vr};
use fmi_glue::fmi2::types::*;
use fmi_glue::CoSimModel;

type Instantiate = unsafe extern "C" fn(
    fmi2String,
    c_int,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type OneArg = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Free = unsafe extern "C" fn(fmi2Component);
type Setup =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
type SetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status;
type GetReal = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status;
type GetString =
    unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut fmi2String) -> fmi2Status;
type DoStep = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
type GetState = unsafe extern "C" fn(fmi2Component, *mut fmi2FMUstate) -> fmi2Status;
type SetState = unsafe extern "C" fn(fmi2Component, fmi2FMUstate) -> fmi2Status;
type StateSize = unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut usize) -> fmi2Status;
type Serialize =
    unsafe extern "C" fn(fmi2Component, fmi2FMUstate, *mut fmi2Byte, usize) -> fmi2Status;
type Deserialize =
    unsafe extern "C" fn(fmi2Component, *const fmi2Byte, usize, *mut fmi2FMUstate) -> fmi2Status;
type GetDerivatives = unsafe extern "C" fn(fmi2Component, *mut f64, usize) -> fmi2Status;
type Version = unsafe extern "C" fn() -> *const c_char;

struct Lib(*mut c_void);

impl Lib {
    fn open() -> Lib {
        // tests run from target/<profile>/deps/; the example is in target/<profile>/examples/.
        let exe = std::env::current_exe().unwrap();
        let path: PathBuf = exe
            .parent()
            .and_then(|d| d.parent())
            .unwrap()
            .join("examples/liblag_fmu.so");
        assert!(
            path.exists(),
            "{} is missing: run `cargo test -p fmi-glue` (which builds the lag_fmu example) \
             rather than a single --test target",
            path.display()
        );
        let c = CString::new(path.to_str().unwrap()).unwrap();
        // SAFETY: `c` is a NUL-terminated path that outlives the call; dlopen has no other
        // precondition.
        let h = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        // SAFETY: dlopen just failed, so dlerror returns a NUL-terminated message (non-NULL), valid
        // until the next dl call on this thread.
        assert!(!h.is_null(), "dlopen failed: {}", unsafe {
            CStr::from_ptr(libc::dlerror()).to_string_lossy()
        });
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
        assert_eq!(std::mem::size_of::<T>(), std::mem::size_of::<*mut c_void>());
        // SAFETY: `p` is a non-NULL symbol of the same size as `T`, and the caller's contract makes
        // `T` its function pointer type.
        unsafe { std::mem::transmute_copy(&p) }
    }
}

#[test]
fn every_fmi2_function_is_exported_by_the_cdylib() {
    let lib = Lib::open();
    let missing: Vec<&str> = fmi_glue::fmi2::EXPORTED_FUNCTIONS
        .iter()
        .copied()
        .filter(|n| lib.raw(n).is_null())
        .collect();
    assert!(missing.is_empty(), "missing: {missing:?}");
    // SAFETY: fmi2GetVersion has the header's signature `Version` and returns a static
    // NUL-terminated string.
    unsafe {
        let v: Version = lib.sym("fmi2GetVersion");
        assert_eq!(CStr::from_ptr(v()).to_str().unwrap(), "2.0");
    }
}

#[test]
fn simulate_through_dlsym() {
    let lib = Lib::open();
    let log = Box::<Log>::default();
    let cb = callbacks(&log);
    // SAFETY: each symbol is cast to the FMI 2.0 header's signature of its name; every pointer
    // passed is a live local, literal or CString, and `cb` (on `log`) outlives the instances.
    unsafe {
        let instantiate: Instantiate = lib.sym("fmi2Instantiate");
        let setup: Setup = lib.sym("fmi2SetupExperiment");
        let enter: OneArg = lib.sym("fmi2EnterInitializationMode");
        let exit: OneArg = lib.sym("fmi2ExitInitializationMode");
        let terminate: OneArg = lib.sym("fmi2Terminate");
        let free: Free = lib.sym("fmi2FreeInstance");
        let set_real: SetReal = lib.sym("fmi2SetReal");
        let get_real: GetReal = lib.sym("fmi2GetReal");
        let get_string: GetString = lib.sym("fmi2GetString");
        let do_step: DoStep = lib.sym("fmi2DoStep");
        let get_state: GetState = lib.sym("fmi2GetFMUstate");
        let set_state: SetState = lib.sym("fmi2SetFMUstate");
        let size: StateSize = lib.sym("fmi2SerializedFMUstateSize");
        let serialize: Serialize = lib.sym("fmi2SerializeFMUstate");
        let deserialize: Deserialize = lib.sym("fmi2DeSerializeFMUstate");
        let get_derivatives: GetDerivatives = lib.sym("fmi2GetDerivatives");

        // A wrong token is refused, with the reason sent through the variadic logger.
        let wrong = c"{not-the-token}";
        let c = instantiate(
            c"cabi".as_ptr(),
            fmi2CoSimulation,
            wrong.as_ptr(),
            ptr::null(),
            &cb,
            fmi2False,
            fmi2False,
        );
        assert!(c.is_null());
        {
            let recs = log.records.lock().unwrap();
            let r = recs.last().expect("a log record");
            assert_eq!(r.instance, "cabi");
            assert_eq!(r.category, "logStatusError");
            assert_eq!(r.format, "%s");
            assert!(r.message.contains("does not match"), "{}", r.message);
        }

        let token = CString::new(demo::Lag::INSTANTIATION_TOKEN.as_str()).unwrap();
        let c = instantiate(
            c"cabi".as_ptr(),
            fmi2CoSimulation,
            token.as_ptr(),
            ptr::null(),
            &cb,
            fmi2False,
            fmi2True,
        );
        assert!(!c.is_null());
        assert_eq!(set_real(c, [vr::TAU].as_ptr(), 1, [0.2].as_ptr()), OK);
        assert_eq!(setup(c, fmi2False, 0.0, 0.0, fmi2True, 1.0), OK);
        assert_eq!(enter(c), OK);
        assert_eq!(exit(c), OK);
        assert!(log
            .records
            .lock()
            .unwrap()
            .iter()
            .any(|r| r.message == "initialization at t = 0"));

        let mut st: fmi2FMUstate = ptr::null_mut();
        assert_eq!(get_state(c, &mut st), OK);
        let h = 0.01;
        for n in 0..100 {
            assert_eq!(do_step(c, n as f64 * h, h, fmi2False), OK);
        }
        let mut x = [0.0];
        assert_eq!(get_real(c, [vr::X].as_ptr(), 1, x.as_mut_ptr()), OK);
        let exact = 1.0 - (-1.0f64 / 0.2).exp(); // u = 1, x0 = 0, t = 1
        assert!((x[0] - exact).abs() < 1e-12, "{} vs {exact}", x[0]);
        // Past the stop time.
        assert_eq!(do_step(c, 1.0, h, fmi2False), ERROR);

        // Restore the saved state from its serialized bytes.
        let mut n = 0;
        assert_eq!(size(c, st, &mut n), OK);
        let mut bytes = vec![0 as fmi2Byte; n];
        assert_eq!(serialize(c, st, bytes.as_mut_ptr(), n), OK);
        let mut st2: fmi2FMUstate = ptr::null_mut();
        assert_eq!(deserialize(c, bytes.as_ptr(), n, &mut st2), OK);
        assert_eq!(set_state(c, st2), OK);
        assert_eq!(get_real(c, [vr::X].as_ptr(), 1, x.as_mut_ptr()), OK);
        assert_eq!(x[0], 0.0);
        let mut s: fmi2String = ptr::null();
        assert_eq!(get_string(c, [vr::LABEL].as_ptr(), 1, &mut s), OK);
        assert_eq!(CStr::from_ptr(s).to_str().unwrap(), "demo");
        assert_eq!(do_step(c, 0.0, h, fmi2False), OK);

        // Model Exchange: an error with a message, arguments untouched.
        let mut d = [7.0; 2];
        assert_eq!(get_derivatives(c, d.as_mut_ptr(), 2), ERROR);
        assert_eq!(d, [7.0; 2]);
        assert!(log
            .records
            .lock()
            .unwrap()
            .iter()
            .any(|r| r.message.contains("Model Exchange is not supported")));
        assert_eq!(terminate(c), ERROR, "instance is in the Error state now");
        free(c);
        // Freed (and NULL) handles are rejected by the library's own registry.
        assert_eq!(terminate(c), ERROR);
        assert_eq!(enter(ptr::null_mut()), ERROR);
        free(ptr::null_mut());
    }
}
