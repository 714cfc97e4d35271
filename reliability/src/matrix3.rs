//! The FMI 3.0 state matrix of the packaged units (plant, controller, sensors): every `fmi3*` function that takes an instance,
//! called with a NULL handle, with a freed handle and, where the standard's Co-Simulation state
//! machine (FMI 3.0 section 4.2) forbids it, in each state a master can reach (Instantiated,
//! Initialization Mode, Step Mode, Terminated, Error).
//!
//! The functions are declared here from the standard's C header, independently of `fmi-glue`,
//! and resolved by name from the unit's library; a plausible call (valid buffers, a value
//! reference of the unit) is made for each. Between cells an FMI 3 closed loop of both units
//! ([`Healthy3`]) is stepped; at the end it must equal an undisturbed run bit for bit, so a
//! misused instance never disturbs another one of the same library.
//!
//! What the oracle forbids is only what the standard forbids unambiguously for a unit without
//! event mode, clocks or structural parameters: the life-cycle functions out of their state,
//! getters and derivatives before initialization, setters after termination or an error, and
//! the Model Exchange functions on a Co-Simulation instance (in every state). Cells it leaves
//! open are not called (marked `·` in the report).

use std::ffi::{c_char, c_int};
use std::ptr;

use crate::abi3::{self, Boolean, Handle, Instance, Unit, ERROR, OK};

/// States a Co-Simulation instance reaches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum St3 {
    /// After `fmi3InstantiateCoSimulation`.
    Instantiated,
    /// After `fmi3EnterInitializationMode`.
    InitializationMode,
    /// After `fmi3ExitInitializationMode`.
    StepMode,
    /// After `fmi3Terminate`.
    Terminated,
    /// After a call returned `fmi3Error`.
    Error,
}

impl St3 {
    /// All states, in life-cycle order.
    pub const ALL: [St3; 5] = [
        St3::Instantiated,
        St3::InitializationMode,
        St3::StepMode,
        St3::Terminated,
        St3::Error,
    ];

    /// The name the units use in messages.
    pub fn name(self) -> &'static str {
        match self {
            St3::Instantiated => "Instantiated",
            St3::InitializationMode => "InitializationMode",
            St3::StepMode => "StepMode",
            St3::Terminated => "Terminated",
            St3::Error => "Error",
        }
    }
}

/// What the standard says about a function in a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    /// Forbidden by the life cycle: Error and "Illegal call sequence".
    Forbidden,
    /// A Model Exchange function on a Co-Simulation instance: Error, in every state.
    ModelExchangeOnly,
    /// Allowed, or not unambiguous for this unit: not called.
    Open,
}

/// What kind of function it is, for the oracle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Kind {
    EnterInit,
    ExitInit,
    DoStep,
    Terminate,
    EnterStepMode,
    Getter,
    Setter,
    Derivative,
    ModelExchange,
    /// Allowed everywhere or depends on features the units lack (clocks, configuration).
    Other,
}

/// The standard's rule for a function of `kind` in `st` (FMI 3.0 section 4.2, without event
/// mode, clocks or structural parameters).
pub(crate) fn rule(kind: Kind, st: St3) -> Rule {
    use St3::*;
    let forbidden = match kind {
        Kind::EnterInit => st != Instantiated,
        Kind::ExitInit => st != InitializationMode,
        Kind::DoStep => st != StepMode,
        Kind::Terminate => st != StepMode,
        Kind::EnterStepMode => true, // only from Event Mode, which these units never enter
        Kind::Getter | Kind::Derivative => st == Instantiated,
        Kind::Setter => matches!(st, Terminated | Error),
        Kind::ModelExchange => return Rule::ModelExchangeOnly,
        Kind::Other => false,
    };
    if forbidden {
        Rule::Forbidden
    } else {
        Rule::Open
    }
}

/// A plausible call of one function on a handle.
pub(crate) type Call = fn(&Unit, Handle) -> c_int;

/// Call the function `$name` of `$u` with the C signature `fn($t, …) -> fmi3Status`.
macro_rules! invoke {
    ($u:expr, $name:literal, fn($($t:ty),*), $($arg:expr),* $(,)?) => {{
        let p = $u.symbol($name);
        assert!(!p.is_null(), "{}: {} is not exported", $u.id, $name);
        // SAFETY: the symbol is the FMI 3.0 function of that name, whose C signature is the one
        // written here (from the standard's header); every pointer argument points to a live
        // buffer at least as long as the count passed beside it.
        unsafe {
            let f: unsafe extern "C" fn($($t),*) -> c_int = std::mem::transmute(p);
            f($($arg),*)
        }
    }};
}

/// A value reference of an output and of an input of `u`.
fn refs(u: &Unit) -> (u32, u32) {
    let output = u.outputs()[0];
    let input = u
        .vars
        .iter()
        .find(|v| v.causality == "input")
        .map_or(0, |v| v.vr);
    (output, input)
}

/// Getters and setters of one value type: (C name, kind, call).
macro_rules! typed {
    ($get:literal, $set:literal, $t:ty, $zero:expr) => {
        [
            (
                $get,
                Kind::Getter,
                (|u, c| {
                    let (vr, _) = refs(u);
                    let mut out: [$t; 1] = [$zero];
                    invoke!(
                        u,
                        $get,
                        fn(Handle, *const u32, usize, *mut $t, usize),
                        c,
                        &vr,
                        1,
                        out.as_mut_ptr(),
                        1
                    )
                }) as Call,
            ),
            (
                $set,
                Kind::Setter,
                (|u, c| {
                    let (_, vr) = refs(u);
                    let value: [$t; 1] = [$zero];
                    invoke!(
                        u,
                        $set,
                        fn(Handle, *const u32, usize, *const $t, usize),
                        c,
                        &vr,
                        1,
                        value.as_ptr(),
                        1
                    )
                }) as Call,
            ),
        ]
    };
}

/// Every FMI 3.0 function with an instance argument except `fmi3FreeInstance`.
#[rustfmt::skip]
pub(crate) fn functions() -> Vec<(&'static str, Kind, Call)> {
    type B = Boolean;
    let mut f: Vec<(&'static str, Kind, Call)> = vec![
        ("fmi3SetDebugLogging", Kind::Other, |u, c| invoke!(u, "fmi3SetDebugLogging", fn(Handle, B, usize, *const *const c_char), c, 1, 0, ptr::null())),
        ("fmi3EnterInitializationMode", Kind::EnterInit, |u, c| invoke!(u, "fmi3EnterInitializationMode", fn(Handle, B, f64, f64, B, f64), c, 0, 0.0, 0.0, 0, 0.0)),
        ("fmi3ExitInitializationMode", Kind::ExitInit, |u, c| invoke!(u, "fmi3ExitInitializationMode", fn(Handle), c)),
        ("fmi3EnterEventMode", Kind::Other, |u, c| invoke!(u, "fmi3EnterEventMode", fn(Handle), c)),
        ("fmi3Terminate", Kind::Terminate, |u, c| invoke!(u, "fmi3Terminate", fn(Handle), c)),
        ("fmi3Reset", Kind::Other, |u, c| invoke!(u, "fmi3Reset", fn(Handle), c)),
        ("fmi3GetNumberOfVariableDependencies", Kind::Other, |u, c| {
            let (vr, _) = refs(u);
            let mut n = 0usize;
            invoke!(u, "fmi3GetNumberOfVariableDependencies", fn(Handle, u32, *mut usize), c, vr, &mut n)
        }),
        ("fmi3GetVariableDependencies", Kind::Other, |u, c| {
            let (vr, _) = refs(u);
            let (mut a, mut b, mut d, mut k) = ([0usize; 1], [0u32; 1], [0usize; 1], [0 as c_int; 1]);
            invoke!(u, "fmi3GetVariableDependencies", fn(Handle, u32, *mut usize, *mut u32, *mut usize, *mut c_int, usize), c, vr, a.as_mut_ptr(), b.as_mut_ptr(), d.as_mut_ptr(), k.as_mut_ptr(), 0)
        }),
        ("fmi3GetFMUState", Kind::Other, |u, c| {
            let mut state: Handle = ptr::null_mut();
            let s = invoke!(u, "fmi3GetFMUState", fn(Handle, *mut Handle), c, &mut state);
            if !state.is_null() {
                invoke!(u, "fmi3FreeFMUState", fn(Handle, *mut Handle), c, &mut state);
            }
            s
        }),
        ("fmi3SetFMUState", Kind::Other, |u, c| invoke!(u, "fmi3SetFMUState", fn(Handle, Handle), c, ptr::null_mut())),
        ("fmi3FreeFMUState", Kind::Other, |u, c| {
            let mut state: Handle = ptr::null_mut();
            invoke!(u, "fmi3FreeFMUState", fn(Handle, *mut Handle), c, &mut state)
        }),
        ("fmi3SerializedFMUStateSize", Kind::Other, |u, c| {
            let mut size = 0usize;
            invoke!(u, "fmi3SerializedFMUStateSize", fn(Handle, Handle, *mut usize), c, ptr::null_mut(), &mut size)
        }),
        ("fmi3SerializeFMUState", Kind::Other, |u, c| {
            let mut bytes = [0u8; 8];
            invoke!(u, "fmi3SerializeFMUState", fn(Handle, Handle, *mut u8, usize), c, ptr::null_mut(), bytes.as_mut_ptr(), bytes.len())
        }),
        ("fmi3DeserializeFMUState", Kind::Other, |u, c| {
            let bytes = [0u8; 8];
            let mut state: Handle = ptr::null_mut();
            invoke!(u, "fmi3DeserializeFMUState", fn(Handle, *const u8, usize, *mut Handle), c, bytes.as_ptr(), bytes.len(), &mut state)
        }),
        ("fmi3GetDirectionalDerivative", Kind::Derivative, |u, c| {
            let (output, input) = refs(u);
            let (seed, mut out) = ([1.0f64], [0.0f64]);
            invoke!(u, "fmi3GetDirectionalDerivative", fn(Handle, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize), c, &output, 1, &input, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1)
        }),
        ("fmi3GetAdjointDerivative", Kind::Derivative, |u, c| {
            let (output, input) = refs(u);
            let (seed, mut out) = ([1.0f64], [0.0f64]);
            invoke!(u, "fmi3GetAdjointDerivative", fn(Handle, *const u32, usize, *const u32, usize, *const f64, usize, *mut f64, usize), c, &output, 1, &input, 1, seed.as_ptr(), 1, out.as_mut_ptr(), 1)
        }),
        ("fmi3EnterConfigurationMode", Kind::Other, |u, c| invoke!(u, "fmi3EnterConfigurationMode", fn(Handle), c)),
        ("fmi3ExitConfigurationMode", Kind::Other, |u, c| invoke!(u, "fmi3ExitConfigurationMode", fn(Handle), c)),
        ("fmi3EvaluateDiscreteStates", Kind::Other, |u, c| invoke!(u, "fmi3EvaluateDiscreteStates", fn(Handle), c)),
        ("fmi3UpdateDiscreteStates", Kind::Other, |u, c| {
            let mut b = [0 as B; 5];
            let mut next = 0.0f64;
            let [b0, b1, b2, b3, b4] = &mut b;
            invoke!(u, "fmi3UpdateDiscreteStates", fn(Handle, *mut B, *mut B, *mut B, *mut B, *mut B, *mut f64), c, b0, b1, b2, b3, b4, &mut next)
        }),
        ("fmi3EnterContinuousTimeMode", Kind::ModelExchange, |u, c| invoke!(u, "fmi3EnterContinuousTimeMode", fn(Handle), c)),
        ("fmi3CompletedIntegratorStep", Kind::ModelExchange, |u, c| {
            let (mut event, mut stop) = (0 as B, 0 as B);
            invoke!(u, "fmi3CompletedIntegratorStep", fn(Handle, B, *mut B, *mut B), c, 1, &mut event, &mut stop)
        }),
        ("fmi3SetTime", Kind::ModelExchange, |u, c| invoke!(u, "fmi3SetTime", fn(Handle, f64), c, 0.0)),
        ("fmi3SetContinuousStates", Kind::ModelExchange, |u, c| {
            let x = [0.0f64; 12];
            invoke!(u, "fmi3SetContinuousStates", fn(Handle, *const f64, usize), c, x.as_ptr(), x.len())
        }),
        ("fmi3GetContinuousStateDerivatives", Kind::ModelExchange, |u, c| {
            let mut x = [0.0f64; 12];
            invoke!(u, "fmi3GetContinuousStateDerivatives", fn(Handle, *mut f64, usize), c, x.as_mut_ptr(), x.len())
        }),
        ("fmi3GetEventIndicators", Kind::ModelExchange, |u, c| {
            let mut x = [0.0f64; 1];
            invoke!(u, "fmi3GetEventIndicators", fn(Handle, *mut f64, usize), c, x.as_mut_ptr(), 0)
        }),
        ("fmi3GetContinuousStates", Kind::ModelExchange, |u, c| {
            let mut x = [0.0f64; 12];
            invoke!(u, "fmi3GetContinuousStates", fn(Handle, *mut f64, usize), c, x.as_mut_ptr(), x.len())
        }),
        ("fmi3GetNominalsOfContinuousStates", Kind::ModelExchange, |u, c| {
            let mut x = [0.0f64; 12];
            invoke!(u, "fmi3GetNominalsOfContinuousStates", fn(Handle, *mut f64, usize), c, x.as_mut_ptr(), x.len())
        }),
        ("fmi3GetNumberOfEventIndicators", Kind::Other, |u, c| {
            let mut n = 0usize;
            invoke!(u, "fmi3GetNumberOfEventIndicators", fn(Handle, *mut usize), c, &mut n)
        }),
        ("fmi3GetNumberOfContinuousStates", Kind::Other, |u, c| {
            let mut n = 0usize;
            invoke!(u, "fmi3GetNumberOfContinuousStates", fn(Handle, *mut usize), c, &mut n)
        }),
        ("fmi3EnterStepMode", Kind::EnterStepMode, |u, c| invoke!(u, "fmi3EnterStepMode", fn(Handle), c)),
        ("fmi3GetOutputDerivatives", Kind::Other, |u, c| {
            let (vr, _) = refs(u);
            let (order, mut out) = ([1i32], [0.0f64]);
            invoke!(u, "fmi3GetOutputDerivatives", fn(Handle, *const u32, usize, *const i32, *mut f64, usize), c, &vr, 1, order.as_ptr(), out.as_mut_ptr(), 1)
        }),
        ("fmi3DoStep", Kind::DoStep, |u, c| {
            let (mut event, mut stop, mut early, mut last) = (0 as B, 0 as B, 0 as B, 0.0f64);
            invoke!(u, "fmi3DoStep", fn(Handle, f64, f64, B, *mut B, *mut B, *mut B, *mut f64), c, 0.0, 0.02, 0, &mut event, &mut stop, &mut early, &mut last)
        }),
        ("fmi3ActivateModelPartition", Kind::Other, |u, c| invoke!(u, "fmi3ActivateModelPartition", fn(Handle, u32, f64), c, 0, 0.0)),
    ];
    f.extend(typed!("fmi3GetFloat32", "fmi3SetFloat32", f32, 0.0));
    f.extend(typed!("fmi3GetFloat64", "fmi3SetFloat64", f64, 0.0));
    f.extend(typed!("fmi3GetInt8", "fmi3SetInt8", i8, 0));
    f.extend(typed!("fmi3GetUInt8", "fmi3SetUInt8", u8, 0));
    f.extend(typed!("fmi3GetInt16", "fmi3SetInt16", i16, 0));
    f.extend(typed!("fmi3GetUInt16", "fmi3SetUInt16", u16, 0));
    f.extend(typed!("fmi3GetInt32", "fmi3SetInt32", i32, 0));
    f.extend(typed!("fmi3GetUInt32", "fmi3SetUInt32", u32, 0));
    f.extend(typed!("fmi3GetInt64", "fmi3SetInt64", i64, 0));
    f.extend(typed!("fmi3GetUInt64", "fmi3SetUInt64", u64, 0));
    f.extend(typed!("fmi3GetBoolean", "fmi3SetBoolean", B, 0));
    f.extend(typed!("fmi3GetString", "fmi3SetString", *const c_char, c"0,0,5;100,0,5".as_ptr()));
    f.extend([
        ("fmi3GetBinary", Kind::Getter, (|u, c| {
            let (vr, _) = refs(u);
            let (mut sizes, mut values) = ([0usize; 1], [ptr::null::<u8>(); 1]);
            invoke!(u, "fmi3GetBinary", fn(Handle, *const u32, usize, *mut usize, *mut *const u8, usize), c, &vr, 1, sizes.as_mut_ptr(), values.as_mut_ptr(), 1)
        }) as Call),
        ("fmi3SetBinary", Kind::Setter, (|u, c| {
            let (_, vr) = refs(u);
            let byte = [0u8; 1];
            let (sizes, values) = ([1usize], [byte.as_ptr()]);
            invoke!(u, "fmi3SetBinary", fn(Handle, *const u32, usize, *const usize, *const *const u8, usize), c, &vr, 1, sizes.as_ptr(), values.as_ptr(), 1)
        }) as Call),
    ]);
    // Clocks: the units have none, so every call is refused whatever the state.
    f.extend([
        ("fmi3GetClock", Kind::Other, (|u, c| {
            let (vr, _) = refs(u);
            let mut out = [0 as B; 1];
            invoke!(u, "fmi3GetClock", fn(Handle, *const u32, usize, *mut B), c, &vr, 1, out.as_mut_ptr())
        }) as Call),
        ("fmi3SetClock", Kind::Other, |u, c| {
            let (_, vr) = refs(u);
            let v = [0 as B; 1];
            invoke!(u, "fmi3SetClock", fn(Handle, *const u32, usize, *const B), c, &vr, 1, v.as_ptr())
        }),
        ("fmi3GetIntervalDecimal", Kind::Other, |u, c| {
            let (vr, _) = refs(u);
            let (mut v, mut q) = ([0.0f64; 1], [0 as c_int; 1]);
            invoke!(u, "fmi3GetIntervalDecimal", fn(Handle, *const u32, usize, *mut f64, *mut c_int), c, &vr, 1, v.as_mut_ptr(), q.as_mut_ptr())
        }),
        ("fmi3GetIntervalFraction", Kind::Other, |u, c| {
            let (vr, _) = refs(u);
            let (mut n, mut d, mut q) = ([0u64; 1], [0u64; 1], [0 as c_int; 1]);
            invoke!(u, "fmi3GetIntervalFraction", fn(Handle, *const u32, usize, *mut u64, *mut u64, *mut c_int), c, &vr, 1, n.as_mut_ptr(), d.as_mut_ptr(), q.as_mut_ptr())
        }),
        ("fmi3GetShiftDecimal", Kind::Other, |u, c| {
            let (vr, _) = refs(u);
            let mut v = [0.0f64; 1];
            invoke!(u, "fmi3GetShiftDecimal", fn(Handle, *const u32, usize, *mut f64), c, &vr, 1, v.as_mut_ptr())
        }),
        ("fmi3GetShiftFraction", Kind::Other, |u, c| {
            let (vr, _) = refs(u);
            let (mut n, mut d) = ([0u64; 1], [0u64; 1]);
            invoke!(u, "fmi3GetShiftFraction", fn(Handle, *const u32, usize, *mut u64, *mut u64), c, &vr, 1, n.as_mut_ptr(), d.as_mut_ptr())
        }),
        ("fmi3SetIntervalDecimal", Kind::Other, |u, c| {
            let (_, vr) = refs(u);
            let v = [1.0f64; 1];
            invoke!(u, "fmi3SetIntervalDecimal", fn(Handle, *const u32, usize, *const f64), c, &vr, 1, v.as_ptr())
        }),
        ("fmi3SetIntervalFraction", Kind::Other, |u, c| {
            let (_, vr) = refs(u);
            let (n, d) = ([1u64; 1], [1u64; 1]);
            invoke!(u, "fmi3SetIntervalFraction", fn(Handle, *const u32, usize, *const u64, *const u64), c, &vr, 1, n.as_ptr(), d.as_ptr())
        }),
        ("fmi3SetShiftDecimal", Kind::Other, |u, c| {
            let (_, vr) = refs(u);
            let v = [0.0f64; 1];
            invoke!(u, "fmi3SetShiftDecimal", fn(Handle, *const u32, usize, *const f64), c, &vr, 1, v.as_ptr())
        }),
        ("fmi3SetShiftFraction", Kind::Other, |u, c| {
            let (_, vr) = refs(u);
            let (n, d) = ([0u64; 1], [1u64; 1]);
            invoke!(u, "fmi3SetShiftFraction", fn(Handle, *const u32, usize, *const u64, *const u64), c, &vr, 1, n.as_ptr(), d.as_ptr())
        }),
    ]);
    f
}

/// The C names of every function the matrix calls (the harness's FMI 3 view of the ABI).
pub fn function_names() -> Vec<&'static str> {
    functions().into_iter().map(|(n, _, _)| n).collect()
}

/// A fresh Co-Simulation instance of `u` in state `st` (its log cleared).
pub fn in_state(u: &Unit, st: St3) -> Instance<'_> {
    let i = u.instantiate(&format!("{}-fmi3-{}", u.id, st.name()), false);
    let ok = |s: c_int, what: &str| assert_eq!(s, OK, "{}: {what}: {:?}", u.id, i.messages());
    match st {
        St3::Instantiated => {}
        St3::InitializationMode => ok(i.enter(), "enter"),
        St3::StepMode => ok(i.initialize(), "initialize"),
        St3::Terminated => {
            ok(i.initialize(), "initialize");
            ok(i.terminate(), "terminate");
        }
        // An illegal call: fmi3DoStep before initialization.
        St3::Error => assert_eq!(i.do_step(0.0, 0.02).0, ERROR),
    }
    i.log.clear();
    i
}

/// A plant and a controller through FMI 3 in closed loop (Gauss–Seidel, plant first).
pub struct Healthy3 {
    plant: Instance<'static>,
    controller: Instance<'static>,
    t: f64,
    /// Plant outputs after each step.
    pub trace: Vec<Vec<f64>>,
}

impl Healthy3 {
    /// Instantiate and initialize both units.
    pub fn new(name: &str) -> Healthy3 {
        let plant = abi3::plant().instantiate(&format!("{name}-plant"), false);
        let controller = abi3::controller().instantiate(&format!("{name}-controller"), false);
        assert_eq!(plant.initialize(), OK, "{:?}", plant.messages());
        assert_eq!(controller.initialize(), OK, "{:?}", controller.messages());
        Healthy3 {
            plant,
            controller,
            t: 0.0,
            trace: Vec::new(),
        }
    }

    /// One closed-loop step, connecting by name.
    pub fn step(&mut self) {
        let (p, c) = (abi3::plant(), abi3::controller());
        let names: Vec<&str> = p
            .vars
            .iter()
            .filter(|v| v.causality == "output")
            .map(|v| v.name.as_str())
            .collect();
        let (s, x) = self.plant.outputs();
        assert_eq!(s, OK);
        let inputs: Vec<u32> = names.iter().map(|n| c.vr(n)).collect();
        assert_eq!(self.controller.set_float64(&inputs, &x), OK);
        let commands = ["thrust", "stern_plane", "rudder"];
        let from: Vec<u32> = commands.iter().map(|n| c.vr(n)).collect();
        let (s, u) = self.controller.get_float64(&from);
        assert_eq!(s, OK);
        let to: Vec<u32> = commands.iter().map(|n| p.vr(n)).collect();
        assert_eq!(self.plant.set_float64(&to, &u), OK);
        assert_eq!(self.plant.do_step(self.t, H).0, OK);
        assert_eq!(self.controller.do_step(self.t, H).0, OK);
        self.t += H;
        let (s, x) = self.plant.outputs();
        assert_eq!(s, OK);
        self.trace.push(x);
    }

    /// Error or fatal messages the bystander received (there must be none).
    pub fn errors(&self) -> Vec<String> {
        crate::misuse::error_messages(&[&self.plant.log, &self.controller.log])
    }

    /// Whether an undisturbed run of as many steps gives the same trace, bit for bit.
    pub fn undisturbed(&self) -> bool {
        let mut reference = Healthy3::new("reference3");
        for _ in 0..self.trace.len() {
            reference.step();
        }
        reference.trace == self.trace
    }
}

/// Communication step of the bystander (s).
const H: f64 = 0.02;

/// One cell of the FMI 3 matrix.
#[derive(Clone, Debug)]
pub struct Cell3 {
    /// The state (`None`: the NULL or freed handle column).
    pub state: Option<St3>,
    /// A freed handle.
    pub freed: bool,
    /// The standard's rule (NULL and freed handles are always refused).
    pub rule: Rule,
    /// Status got (for cells that were called).
    pub got: c_int,
    /// Status and message as required.
    pub pass: bool,
    /// The message logged.
    pub message: String,
}

impl Cell3 {
    /// Whether the cell was called.
    pub fn tested(&self) -> bool {
        self.state.is_none() || self.rule != Rule::Open
    }
}

/// One row: a function of one unit.
#[derive(Clone, Debug)]
pub struct Row3 {
    /// Unit.
    pub unit: &'static str,
    /// C name.
    pub func: &'static str,
    /// Cells for [`St3::ALL`], then the NULL handle, then the freed handle.
    pub cells: Vec<Cell3>,
}

/// The matrix of both units and whether the bystander was undisturbed.
pub struct Matrix3 {
    /// Rows: plant, controller, sensors.
    pub rows: Vec<Row3>,
    /// Bystander steps.
    pub bystander_steps: usize,
    /// The bystander equals an undisturbed run bit for bit.
    pub bystander_equal: bool,
    /// Error messages the bystander got (must be none).
    pub bystander_errors: Vec<String>,
}

/// Run the FMI 3 state matrix on both packaged units.
pub fn run() -> Matrix3 {
    let mut healthy = Healthy3::new("bystander3");
    let mut rows = Vec::new();
    let [plant, controller] = abi3::units();
    for u in [plant, controller, abi3::sensors()] {
        for (name, kind, call) in functions() {
            let mut cells = Vec::new();
            for st in St3::ALL {
                let rule = rule(kind, st);
                if rule == Rule::Open {
                    cells.push(Cell3 {
                        state: Some(st),
                        freed: false,
                        rule,
                        got: OK,
                        pass: true,
                        message: String::new(),
                    });
                    continue;
                }
                let i = in_state(u, st);
                let got = call(u, i.c);
                let needle = match rule {
                    Rule::ModelExchangeOnly if u.model_exchange => format!(
                        "{name}: this is a Model Exchange function, but the instance was instantiated for Co-Simulation"
                    ),
                    Rule::ModelExchangeOnly => format!("{name}: Model Exchange is not supported"),
                    _ => format!(
                        "Illegal call sequence: {name} is not allowed in state {}",
                        st.name()
                    ),
                };
                let messages = i.messages();
                let hit = messages.iter().find(|m| m.contains(&needle));
                cells.push(Cell3 {
                    state: Some(st),
                    freed: false,
                    rule,
                    got,
                    pass: got == ERROR && hit.is_some(),
                    message: hit.or(messages.first()).cloned().unwrap_or_default(),
                });
                drop(i);
                healthy.step();
            }
            // NULL and freed handles: Error, and no logger anywhere may be called.
            for freed in [false, true] {
                let (got, logged) = if freed {
                    let mut i = u.instantiate("to-be-freed-3", false);
                    i.free();
                    let got = call(u, i.c);
                    (got, i.log.len())
                } else {
                    (call(u, ptr::null_mut()), 0)
                };
                cells.push(Cell3 {
                    state: None,
                    freed,
                    rule: Rule::Forbidden,
                    got,
                    pass: got == ERROR && logged == 0 && healthy.errors().is_empty(),
                    message: String::new(),
                });
                healthy.step();
            }
            rows.push(Row3 {
                unit: u.id,
                func: name,
                cells,
            });
        }
    }
    Matrix3 {
        bystander_equal: healthy.undisturbed(),
        bystander_errors: healthy.errors(),
        bystander_steps: healthy.trace.len(),
        rows,
    }
}
