//! Cost of the plant through the real C ABI: `dlopen` the built `libfmu_plant.so`, `dlsym` the
//! functions, and time FMI 2.0 and FMI 3.0 Co-Simulation steps and Model Exchange derivative
//! evaluations (plus the bare `Vehicle::rhs` for reference).
//!
//! ```text
//! cargo run --release -p fmu-plant --example abi_timing [-- path/to/libfmu_plant.so]
//! ```
//!
//! Every number is the median of 7 runs of N calls, in ns per call; the step is h = 0.02 s (one
//! RK4 step inside the FMU). A step "cycle" is what a master does per communication point:
//! set 3 inputs, doStep, get 12 outputs.
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_void, CStr, CString};
use std::hint::black_box;
use std::ptr;
use std::time::Instant;

use fmi_glue::fmi2::types::*;
use fmi_glue::fmi3::types::*;
use fmi_glue::CoSimModel;
use fmu_plant::Plant;

struct Lib(*mut c_void);

impl Lib {
    fn open(path: &str) -> Lib {
        let c = CString::new(path).unwrap();
        // SAFETY: `c` is a NUL-terminated path that outlives the call; dlopen has no other
        // precondition.
        let h = unsafe { libc::dlopen(c.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL) };
        // SAFETY: dlopen just failed, so dlerror returns a non-NULL NUL-terminated message, valid
        // until the next dl call on this thread.
        assert!(!h.is_null(), "dlopen {path}: {}", unsafe {
            CStr::from_ptr(libc::dlerror()).to_string_lossy()
        });
        Lib(h)
    }
    /// # Safety
    /// `T` must be the function pointer type of the symbol.
    unsafe fn sym<T: Copy>(&self, name: &str) -> T {
        let c = CString::new(name).unwrap();
        // SAFETY: `self.0` is a live dlopen handle (the library is never closed) and `c` a
        // NUL-terminated name.
        let p = unsafe { libc::dlsym(self.0, c.as_ptr()) };
        assert!(!p.is_null(), "{name} not exported");
        // SAFETY: `p` is a non-NULL symbol, and the caller's contract makes `T` its function
        // pointer type.
        unsafe { std::mem::transmute_copy(&p) }
    }
}

fn median_ns(n: u32, mut f: impl FnMut()) -> f64 {
    let mut runs: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..n {
                f();
            }
            t.elapsed().as_nanos() as f64 / n as f64
        })
        .collect();
    runs.sort_by(f64::total_cmp);
    runs[3]
}

type I2 = unsafe extern "C" fn(
    fmi2String,
    i32,
    fmi2String,
    fmi2String,
    *const fmi2CallbackFunctions,
    fmi2Boolean,
    fmi2Boolean,
) -> fmi2Component;
type One2 = unsafe extern "C" fn(fmi2Component) -> fmi2Status;
type Setup2 =
    unsafe extern "C" fn(fmi2Component, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> fmi2Status;
type Real2 = unsafe extern "C" fn(fmi2Component, *const u32, usize, *mut f64) -> fmi2Status;
type SetReal2 = unsafe extern "C" fn(fmi2Component, *const u32, usize, *const f64) -> fmi2Status;
type Step2 = unsafe extern "C" fn(fmi2Component, f64, f64, fmi2Boolean) -> fmi2Status;
type Arr2 = unsafe extern "C" fn(fmi2Component, *mut f64, usize) -> fmi2Status;
type CArr2 = unsafe extern "C" fn(fmi2Component, *const f64, usize) -> fmi2Status;
type Dd2 = unsafe extern "C" fn(
    fmi2Component,
    *const u32,
    usize,
    *const u32,
    usize,
    *const f64,
    *mut f64,
) -> fmi2Status;

type I3Cs = unsafe extern "C" fn(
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
type I3Me = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    fmi3Boolean,
    fmi3Boolean,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
) -> fmi3Instance;
type One3 = unsafe extern "C" fn(fmi3Instance) -> fmi3Status;
type Init3 =
    unsafe extern "C" fn(fmi3Instance, fmi3Boolean, f64, f64, fmi3Boolean, f64) -> fmi3Status;
type Get3 = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *mut f64, usize) -> fmi3Status;
type Set3 = unsafe extern "C" fn(fmi3Instance, *const u32, usize, *const f64, usize) -> fmi3Status;
type Step3 = unsafe extern "C" fn(
    fmi3Instance,
    f64,
    f64,
    fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut fmi3Boolean,
    *mut f64,
) -> fmi3Status;
type Arr3 = unsafe extern "C" fn(fmi3Instance, *mut f64, usize) -> fmi3Status;
type CArr3 = unsafe extern "C" fn(fmi3Instance, *const f64, usize) -> fmi3Status;
type Dd3 = unsafe extern "C" fn(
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

const INPUTS: [u32; 3] = [1, 2, 3];
const OUTPUTS: [u32; 12] = [11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22];
const DERS: [u32; 12] = [61, 62, 63, 64, 65, 66, 67, 68, 69, 70, 71, 72];
const KNOWNS: [u32; 15] = [11, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21, 22, 1, 2, 3];
const X: [f64; 12] = [
    3.0, -2.0, 12.0, 0.1, -0.15, 0.7, 1.4, 0.12, -0.08, 0.05, -0.04, 0.09,
];
const U: [f64; 3] = [3.86, 0.01, 0.01];
const OK2: fmi2Status = fmi2Status::OK;
const OK3: fmi3Status = fmi3Status::OK;

/// Nanoseconds per FMI call of the plant's shared library, through dlopen as a C master calls it.
#[derive(clap::Parser)]
struct Args {
    /// The plant's shared library (default: target/release/libfmu_plant.so)
    library: Option<String>,
}

fn main() {
    let default = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../target/release/libfmu_plant.so"
    );
    let args: Args = cmdline::parse();
    let path = args.library.unwrap_or_else(|| default.to_string());
    let lib = Lib::open(&path);
    let token = CString::new(Plant::INSTANTIATION_TOKEN.as_str()).unwrap();
    let name = c"bench".as_ptr() as *const c_char;
    let steps = 200_000;
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: ptr::null_mut(),
    };
    println!("library: {path}");
    println!("ns per call (median of 7 runs)");
    // SAFETY: each symbol is cast to the header's signature of its name; the instances get live
    // names, the token and `cb` (plain data the glue copies), and every array passed is a live
    // local, literal or constant of the length passed.
    unsafe {
        // --- FMI 2.0 Co-Simulation --------------------------------------------------------
        let inst2: I2 = lib.sym("fmi2Instantiate");
        let setup: Setup2 = lib.sym("fmi2SetupExperiment");
        let enter: One2 = lib.sym("fmi2EnterInitializationMode");
        let exit: One2 = lib.sym("fmi2ExitInitializationMode");
        let free2: unsafe extern "C" fn(fmi2Component) = lib.sym("fmi2FreeInstance");
        let get2: Real2 = lib.sym("fmi2GetReal");
        let set2: SetReal2 = lib.sym("fmi2SetReal");
        let step2: Step2 = lib.sym("fmi2DoStep");
        let c = inst2(
            name,
            fmi2CoSimulation,
            token.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        // Start at cruise (u0 = 1.5 m/s) so the step runs on a moving vehicle.
        assert_eq!(set2(c, [37].as_ptr(), 1, [1.5].as_ptr()), OK2);
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), OK2);
        assert_eq!(enter(c), OK2);
        assert_eq!(exit(c), OK2);
        let mut t = 0.0;
        let mut y = [0.0; 12];
        let fmi2_step = median_ns(steps, || {
            assert_eq!(step2(c, t, 0.02, 1), OK2);
            t += 0.02;
        });
        let fmi2_cycle = median_ns(steps, || {
            set2(c, INPUTS.as_ptr(), 3, U.as_ptr());
            assert_eq!(step2(c, t, 0.02, 1), OK2);
            get2(c, OUTPUTS.as_ptr(), 12, y.as_mut_ptr());
            t += 0.02;
        });
        black_box(y);
        free2(c);

        // --- FMI 3.0 Co-Simulation --------------------------------------------------------
        let inst3: I3Cs = lib.sym("fmi3InstantiateCoSimulation");
        let init3: Init3 = lib.sym("fmi3EnterInitializationMode");
        let exit3: One3 = lib.sym("fmi3ExitInitializationMode");
        let free3: unsafe extern "C" fn(fmi3Instance) = lib.sym("fmi3FreeInstance");
        let get3: Get3 = lib.sym("fmi3GetFloat64");
        let set3: Set3 = lib.sym("fmi3SetFloat64");
        let step3: Step3 = lib.sym("fmi3DoStep");
        let c = inst3(
            name,
            token.as_ptr(),
            ptr::null(),
            0,
            0,
            0,
            0,
            ptr::null(),
            0,
            ptr::null_mut(),
            None,
            None,
        );
        assert!(!c.is_null());
        assert_eq!(set3(c, [37].as_ptr(), 1, [1.5].as_ptr(), 1), OK3);
        assert_eq!(init3(c, 0, 0.0, 0.0, 0, 0.0), OK3);
        assert_eq!(exit3(c), OK3);
        let mut t = 0.0;
        let (mut ev, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
        let fmi3_step = median_ns(steps, || {
            assert_eq!(
                step3(c, t, 0.02, 1, &mut ev, &mut term, &mut early, &mut last),
                OK3
            );
            t += 0.02;
        });
        let fmi3_cycle = median_ns(steps, || {
            set3(c, INPUTS.as_ptr(), 3, U.as_ptr(), 3);
            assert_eq!(
                step3(c, t, 0.02, 1, &mut ev, &mut term, &mut early, &mut last),
                OK3
            );
            get3(c, OUTPUTS.as_ptr(), 12, y.as_mut_ptr(), 12);
            t += 0.02;
        });
        black_box(y);
        free3(c);

        // --- Model Exchange: derivative evaluations ---------------------------------------
        let c = inst2(
            name,
            fmi2ModelExchange,
            token.as_ptr(),
            ptr::null(),
            &cb,
            0,
            0,
        );
        assert!(!c.is_null());
        assert_eq!(setup(c, 0, 0.0, 0.0, 0, 0.0), OK2);
        assert_eq!(enter(c), OK2);
        assert_eq!(exit(c), OK2);
        let ect: One2 = lib.sym("fmi2EnterContinuousTimeMode");
        let setx2: CArr2 = lib.sym("fmi2SetContinuousStates");
        let der2: Arr2 = lib.sym("fmi2GetDerivatives");
        let dd2: Dd2 = lib.sym("fmi2GetDirectionalDerivative");
        assert_eq!(ect(c), OK2);
        assert_eq!(set2(c, INPUTS.as_ptr(), 3, U.as_ptr()), OK2);
        let mut dx = [0.0; 12];
        let mut x = X;
        let n = 1_000_000;
        let me2 = median_ns(n, || {
            x[0] += 1e-9;
            setx2(c, x.as_ptr(), 12);
            assert_eq!(der2(c, dx.as_mut_ptr(), 12), OK2);
        });
        black_box(dx);
        let seed = [1.0; 15];
        let dd2_ns = median_ns(n / 10, || {
            x[0] += 1e-9;
            setx2(c, x.as_ptr(), 12);
            assert_eq!(
                dd2(
                    c,
                    DERS.as_ptr(),
                    12,
                    KNOWNS.as_ptr(),
                    15,
                    seed.as_ptr(),
                    dx.as_mut_ptr()
                ),
                OK2
            );
        });
        free2(c);

        let inst3me: I3Me = lib.sym("fmi3InstantiateModelExchange");
        let c = inst3me(
            name,
            token.as_ptr(),
            ptr::null(),
            0,
            0,
            ptr::null_mut(),
            None,
        );
        assert!(!c.is_null());
        assert_eq!(init3(c, 0, 0.0, 0.0, 0, 0.0), OK3);
        assert_eq!(exit3(c), OK3);
        let ect3: One3 = lib.sym("fmi3EnterContinuousTimeMode");
        let setx3: CArr3 = lib.sym("fmi3SetContinuousStates");
        let der3: Arr3 = lib.sym("fmi3GetContinuousStateDerivatives");
        let dd3: Dd3 = lib.sym("fmi3GetDirectionalDerivative");
        let ad3: Dd3 = lib.sym("fmi3GetAdjointDerivative");
        assert_eq!(ect3(c), OK3);
        assert_eq!(set3(c, INPUTS.as_ptr(), 3, U.as_ptr(), 3), OK3);
        let me3 = median_ns(n, || {
            x[0] += 1e-9;
            setx3(c, x.as_ptr(), 12);
            assert_eq!(der3(c, dx.as_mut_ptr(), 12), OK3);
        });
        let dd3_ns = median_ns(n / 10, || {
            x[0] += 1e-9;
            setx3(c, x.as_ptr(), 12);
            let r = dd3(
                c,
                DERS.as_ptr(),
                12,
                KNOWNS.as_ptr(),
                15,
                seed.as_ptr(),
                15,
                dx.as_mut_ptr(),
                12,
            );
            assert_eq!(r, OK3);
        });
        let mut sens = [0.0; 15];
        let ad3_ns = median_ns(n / 10, || {
            x[0] += 1e-9;
            setx3(c, x.as_ptr(), 12);
            let r = ad3(
                c,
                DERS.as_ptr(),
                12,
                KNOWNS.as_ptr(),
                15,
                seed.as_ptr(),
                12,
                sens.as_mut_ptr(),
                15,
            );
            assert_eq!(r, OK3);
        });
        black_box((dx, sens));
        free3(c);

        let vehicle = model::Vehicle::remus100();
        let bare = median_ns(n, || {
            x[0] += 1e-9;
            black_box(vehicle.rhs(black_box(&x), &U, &[0.0; 3]).unwrap());
        });
        let bare_lin = median_ns(n / 10, || {
            x[0] += 1e-9;
            black_box(vehicle.linearize(black_box(&x), &U, &[0.0; 3]).unwrap());
        });

        println!("Co-Simulation, one doStep (h = 0.02 s, 1 RK4 step):");
        println!("  FMI 2.0 fmi2DoStep                          {fmi2_step:8.1}");
        println!("  FMI 3.0 fmi3DoStep                          {fmi3_step:8.1}");
        println!("Co-Simulation cycle (set 3 inputs, doStep, get 12 outputs):");
        println!("  FMI 2.0                                     {fmi2_cycle:8.1}");
        println!("  FMI 3.0                                     {fmi3_cycle:8.1}");
        println!("Model Exchange, setContinuousStates + derivatives:");
        println!("  FMI 2.0 fmi2GetDerivatives                  {me2:8.1}");
        println!("  FMI 3.0 fmi3GetContinuousStateDerivatives   {me3:8.1}");
        println!("  bare Vehicle::rhs (no ABI)                  {bare:8.1}");
        println!(
            "Directional derivatives (12 der x 15 knowns, one seed), incl. setContinuousStates:"
        );
        println!("  FMI 2.0 fmi2GetDirectionalDerivative        {dd2_ns:8.1}");
        println!("  FMI 3.0 fmi3GetDirectionalDerivative        {dd3_ns:8.1}");
        println!("  FMI 3.0 fmi3GetAdjointDerivative            {ad3_ns:8.1}");
        println!("  bare Vehicle::linearize (no ABI)            {bare_lin:8.1}");
    }
}
