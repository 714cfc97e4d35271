//! Misuse of both units through the C ABI, as a careless or broken master would do it.
//!
//! Two parts:
//! - [`state_matrix`]: every FMI 2.0 function with an instance argument, called in every state
//!   in which the standard (FMI 2.0, section 4.2.4, the Co-Simulation state machine) does not
//!   allow it, on a fresh instance brought into that state, and on a NULL and a freed handle.
//! - [`cases`]: targeted cases — bad handles, bad `fmi2Instantiate` arguments, NULL and
//!   misaligned arrays, unknown value references, wrong types, outputs and fixed parameters set,
//!   bad step sizes and times, NaN/inf values, bad waypoint strings (empty, malformed, 5 MB),
//!   bad FMU states.
//!
//! Each case records the status expected by the standard, the status got and what was logged;
//! it passes when both statuses agree and a logged message contains the case's needle (for a
//! call without a valid instance, which has no logger, the case passes when nothing was logged
//! anywhere). Between cases a healthy closed loop ([`Healthy`]) is stepped; at the end it must
//! equal an undisturbed run exactly.

use std::ffi::{c_char, c_int, c_void};
use std::ptr;

use crate::abi::{self, kind, status_name, Handle, Instance, Log, Unit, VarType, ERROR, OK};

/// One misuse case and its outcome.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// `auv_plant` or `auv_controller`.
    pub unit: &'static str,
    /// What is wrong.
    pub case: String,
    /// The call made.
    pub call: String,
    /// Expected status (or `NULL` for `fmi2Instantiate`).
    pub expected: String,
    /// Status got.
    pub got: String,
    /// Text a logged message must contain (empty: nothing may be logged).
    pub needle: String,
    /// The matching logged message (or the first one), shortened.
    pub excerpt: String,
    /// Status and message as required.
    pub pass: bool,
}

/// Life-cycle states a master can bring an instance into.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum St {
    /// After `fmi2Instantiate`.
    Instantiated,
    /// After `fmi2EnterInitializationMode`.
    InitializationMode,
    /// After `fmi2ExitInitializationMode` / an OK `fmi2DoStep`.
    StepComplete,
    /// After `fmi2DoStep` returned `fmi2Discard`.
    StepFailed,
    /// After `fmi2Terminate`.
    Terminated,
    /// After a call returned `fmi2Error`.
    Error,
}

impl St {
    /// All states, in life-cycle order.
    pub const ALL: [St; 6] = [
        St::Instantiated,
        St::InitializationMode,
        St::StepComplete,
        St::StepFailed,
        St::Terminated,
        St::Error,
    ];

    /// The name the units use in messages.
    pub fn name(self) -> &'static str {
        match self {
            St::Instantiated => "Instantiated",
            St::InitializationMode => "InitializationMode",
            St::StepComplete => "StepComplete",
            St::StepFailed => "StepFailed",
            St::Terminated => "Terminated",
            St::Error => "Error",
        }
    }
}

/// A fresh instance of `u` in state `st` (its log cleared).
pub fn in_state(u: &Unit, st: St) -> Instance<'_> {
    let i = u.instantiate(&format!("{}-{}", u.id, st.name()));
    let ok = |s: c_int, what: &str| assert_eq!(s, OK, "{}: {what}: {:?}", u.id, i.messages());
    match st {
        St::Instantiated => {}
        St::InitializationMode => {
            ok(i.setup(0.0, None), "setup");
            ok(i.enter(), "enter");
        }
        St::StepComplete => ok(i.initialize(), "initialize"),
        St::Terminated => {
            ok(i.initialize(), "initialize");
            ok(i.terminate(), "terminate");
        }
        St::Error => {
            // An illegal call: fmi2DoStep before initialization.
            assert_eq!(i.do_step(0.0, 0.02), ERROR);
        }
        St::StepFailed => {
            if u.id == abi::PLANT {
                // Pitching up fast at 86 deg: the step reaches the pitch singularity.
                ok(
                    i.set_real(&[u.vr("theta0"), u.vr("q0"), u.vr("u0")], &[1.5, 3.0, 1.0]),
                    "theta0",
                );
                ok(i.initialize(), "initialize");
                let mut t = 0.0;
                let mut s = OK;
                for _ in 0..50 {
                    s = i.do_step(t, 0.02);
                    if s != OK {
                        break;
                    }
                    t += 0.02;
                }
                assert_eq!(s, abi::DISCARD, "plant: {:?}", i.messages());
            } else if u.id == abi::SENSORS {
                // REMUS-class rates: a 1e9 s step would pass 5e10 gyro samples.
                ok(i.set_integer(&[u.vr("preset")], &[2]), "preset");
                ok(i.initialize(), "initialize");
                assert_eq!(
                    i.do_step(0.0, 1e9),
                    abi::DISCARD,
                    "sensors: {:?}",
                    i.messages()
                );
            } else {
                // The measured pitch at the singularity: the controller cannot compute a command.
                ok(i.initialize(), "initialize");
                ok(
                    i.set_real(&[u.vr("theta")], &[std::f64::consts::FRAC_PI_2]),
                    "theta",
                );
                assert_eq!(
                    i.do_step(0.0, 0.02),
                    abi::DISCARD,
                    "controller: {:?}",
                    i.messages()
                );
            }
        }
    }
    i.log.clear();
    i
}

// ---------------------------------------------------------------------------------------------
// The healthy bystander
// ---------------------------------------------------------------------------------------------

/// A plant and a controller in closed loop (Gauss–Seidel, plant first), stepped between misuse
/// cases. Its plant states after every step are recorded.
pub struct Healthy {
    plant: Instance<'static>,
    controller: Instance<'static>,
    /// Time.
    pub t: f64,
    /// Plant states after each step.
    pub trace: Vec<Vec<f64>>,
}

/// The Error and Fatal messages in `logs`.
pub fn error_messages(logs: &[&Log]) -> Vec<String> {
    logs.iter()
        .flat_map(|l| l.records())
        .filter(|r| r.status >= ERROR)
        .map(|r| r.message)
        .collect()
}

/// Communication step of the bystander.
pub const H: f64 = 0.02;

impl Healthy {
    /// Instantiate and initialize both units.
    pub fn new(name: &str) -> Healthy {
        let (p, c) = (abi::plant(), abi::controller());
        let plant = p.instantiate(&format!("{name}-plant"));
        let controller = c.instantiate(&format!("{name}-controller"));
        assert_eq!(plant.initialize(), OK);
        assert_eq!(controller.initialize(), OK);
        Healthy {
            plant,
            controller,
            t: 0.0,
            trace: Vec::new(),
        }
    }

    /// One closed-loop step.
    pub fn step(&mut self) {
        let (p, c) = (abi::plant(), abi::controller());
        let (s, x) = self.plant.outputs();
        assert_eq!(s, OK);
        let inputs: Vec<u32> = (1..=12).collect();
        assert_eq!(self.controller.set_real(&inputs, &x), OK);
        let (s, u) =
            self.controller
                .get_real(&[c.vr("thrust"), c.vr("stern_plane"), c.vr("rudder")]);
        assert_eq!(s, OK);
        assert_eq!(
            self.plant
                .set_real(&[p.vr("thrust"), p.vr("stern_plane"), p.vr("rudder")], &u),
            OK
        );
        assert_eq!(
            self.plant.do_step(self.t, H),
            OK,
            "{:?}",
            self.plant.messages()
        );
        assert_eq!(
            self.controller.do_step(self.t, H),
            OK,
            "{:?}",
            self.controller.messages()
        );
        self.t += H;
        let (s, x) = self.plant.outputs();
        assert_eq!(s, OK);
        self.trace.push(x);
    }

    /// Error or fatal messages the bystander received (there must be none).
    pub fn errors(&self) -> Vec<String> {
        error_messages(&[&self.plant.log, &self.controller.log])
    }

    /// An undisturbed run of `n` steps.
    pub fn reference(n: usize) -> Vec<Vec<f64>> {
        let mut h = Healthy::new("reference");
        for _ in 0..n {
            h.step();
        }
        h.trace
    }
}

// ---------------------------------------------------------------------------------------------
// Recording
// ---------------------------------------------------------------------------------------------

/// `s` cut to `n` characters (an ellipsis marks the cut).
pub fn shorten(s: &str, n: usize) -> String {
    if s.chars().count() <= n {
        s.to_string()
    } else {
        let mut t: String = s.chars().take(n).collect();
        t.push('…');
        t
    }
}

/// Collects case results and steps the bystander after each.
pub struct Recorder {
    /// Results so far.
    pub results: Vec<CaseResult>,
    /// The bystander.
    pub healthy: Healthy,
}

impl Recorder {
    /// With a fresh bystander.
    pub fn new() -> Recorder {
        Recorder {
            results: Vec::new(),
            healthy: Healthy::new("bystander"),
        }
    }

    /// Record a status-returning call. `logs` are every log the call could have written to.
    #[allow(clippy::too_many_arguments)]
    pub fn status(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: c_int,
        got: c_int,
        logs: &[&Log],
        needle: &str,
    ) {
        self.push(
            u,
            case,
            call,
            status_name(expected),
            status_name(got),
            expected == got,
            logs,
            needle,
        );
    }

    /// Record a call judged by a condition (e.g. `fmi2Instantiate` returning NULL).
    #[allow(clippy::too_many_arguments)]
    pub fn outcome(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: &str,
        got: &str,
        logs: &[&Log],
        needle: &str,
    ) {
        self.push(
            u,
            case,
            call,
            expected.into(),
            got.into(),
            expected == got,
            logs,
            needle,
        );
    }

    #[allow(clippy::too_many_arguments)]
    fn push(
        &mut self,
        u: &Unit,
        case: &str,
        call: &str,
        expected: String,
        got: String,
        status_ok: bool,
        logs: &[&Log],
        needle: &str,
    ) {
        // FMI 2's logger is variadic: the units pass every message as data behind "%s".
        for r in logs.iter().flat_map(|l| l.records()) {
            assert_eq!(r.format, "%s", "the message format must be \"%s\"");
        }
        self.results.push(judge(
            u.id, case, call, expected, got, status_ok, logs, needle,
        ));
        self.healthy.step();
    }
}

/// One case's verdict from what the call returned and logged: the status (or outcome) must be
/// the expected one and a message in `logs` must contain `needle` (with no needle, nothing of
/// status Warning or worse may have been logged). The logs are cleared for the next case.
#[allow(clippy::too_many_arguments)]
pub fn judge(
    unit: &'static str,
    case: &str,
    call: &str,
    expected: String,
    got: String,
    status_ok: bool,
    logs: &[&Log],
    needle: &str,
) -> CaseResult {
    let messages: Vec<String> = logs
        .iter()
        .flat_map(|l| l.records())
        .map(|r| r.message)
        .collect();
    let hit = if needle.is_empty() {
        None
    } else {
        messages.iter().find(|m| m.contains(needle))
    };
    // Without a needle, nothing of status Warning or worse may have been logged (events of
    // the instances' own initialization are fine).
    let message_ok = if needle.is_empty() {
        logs.iter()
            .flat_map(|l| l.records())
            .all(|r| r.status < abi::WARNING)
    } else {
        hit.is_some()
    };
    let excerpt = match (hit, messages.first()) {
        (Some(m), _) => shorten(m, 110),
        (None, Some(m)) => shorten(m, 110),
        (None, None) => "— (nothing logged)".into(),
    };
    for l in logs {
        l.clear();
    }
    CaseResult {
        unit,
        case: case.into(),
        call: call.into(),
        expected,
        got,
        needle: needle.into(),
        excerpt,
        pass: status_ok && message_ok,
    }
}

impl Default for Recorder {
    fn default() -> Self {
        Recorder::new()
    }
}

// ---------------------------------------------------------------------------------------------
// The state matrix
// ---------------------------------------------------------------------------------------------

/// Every FMI 2.0 function that takes an instance (`fmi2FreeInstance` is treated separately).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Func {
    SetDebugLogging,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Reset,
    GetReal,
    GetInteger,
    GetBoolean,
    GetString,
    SetReal,
    SetInteger,
    SetBoolean,
    SetString,
    GetFMUstate,
    SetFMUstate,
    FreeFMUstate,
    SerializedFMUstateSize,
    SerializeFMUstate,
    DeSerializeFMUstate,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
    GetRealStatus,
    GetIntegerStatus,
    GetBooleanStatus,
    GetStringStatus,
    EnterEventMode,
    NewDiscreteStates,
    EnterContinuousTimeMode,
    CompletedIntegratorStep,
    SetTime,
    SetContinuousStates,
    GetDerivatives,
    GetEventIndicators,
    GetContinuousStates,
    GetNominalsOfContinuousStates,
}

impl Func {
    /// All of them.
    pub const ALL: [Func; 40] = {
        use Func::*;
        [
            SetDebugLogging,
            SetupExperiment,
            EnterInitializationMode,
            ExitInitializationMode,
            Terminate,
            Reset,
            GetReal,
            GetInteger,
            GetBoolean,
            GetString,
            SetReal,
            SetInteger,
            SetBoolean,
            SetString,
            GetFMUstate,
            SetFMUstate,
            FreeFMUstate,
            SerializedFMUstateSize,
            SerializeFMUstate,
            DeSerializeFMUstate,
            GetDirectionalDerivative,
            SetRealInputDerivatives,
            GetRealOutputDerivatives,
            DoStep,
            CancelStep,
            GetStatus,
            GetRealStatus,
            GetIntegerStatus,
            GetBooleanStatus,
            GetStringStatus,
            EnterEventMode,
            NewDiscreteStates,
            EnterContinuousTimeMode,
            CompletedIntegratorStep,
            SetTime,
            SetContinuousStates,
            GetDerivatives,
            GetEventIndicators,
            GetContinuousStates,
            GetNominalsOfContinuousStates,
        ]
    };

    /// C name.
    pub fn name(self) -> String {
        format!("fmi2{self:?}")
    }

    /// A Model Exchange function (always `fmi2Error` on a Co-Simulation instance).
    pub fn is_model_exchange(self) -> bool {
        use Func::*;
        matches!(
            self,
            EnterEventMode
                | NewDiscreteStates
                | EnterContinuousTimeMode
                | CompletedIntegratorStep
                | SetTime
                | SetContinuousStates
                | GetDerivatives
                | GetEventIndicators
                | GetContinuousStates
                | GetNominalsOfContinuousStates
        )
    }

    /// Whether FMI 2.0 Co-Simulation allows the function in `st` (the standard's table of
    /// section 4.2.4, written down here independently of the units' own masks).
    pub fn allowed_in(self, st: St) -> bool {
        use Func::*;
        use St::*;
        if self.is_model_exchange() {
            return false;
        }
        match self {
            SetDebugLogging
            | Reset
            | GetFMUstate
            | SetFMUstate
            | FreeFMUstate
            | SerializedFMUstateSize
            | SerializeFMUstate
            | DeSerializeFMUstate => true,
            SetupExperiment | EnterInitializationMode => st == Instantiated,
            ExitInitializationMode => st == InitializationMode,
            Terminate => matches!(st, StepComplete | StepFailed),
            GetReal | GetInteger | GetBoolean | GetString | GetDirectionalDerivative => {
                st != Instantiated
            }
            SetReal | SetInteger | SetBoolean | SetString | SetRealInputDerivatives => {
                matches!(st, Instantiated | InitializationMode | StepComplete)
            }
            GetRealOutputDerivatives => {
                matches!(st, StepComplete | StepFailed | Terminated | Error)
            }
            DoStep => st == StepComplete,
            CancelStep => false, // only in StepInProgress, which synchronous steps never enter
            GetStatus | GetRealStatus | GetIntegerStatus | GetBooleanStatus | GetStringStatus => {
                matches!(st, StepComplete | StepFailed | Terminated)
            }
            _ => false,
        }
    }
}

/// Call `f` on handle `c` of unit `u` with plausible arguments (valid buffers and a value
/// reference of the right kind), as a master would.
pub fn call_plausible(u: &Unit, c: Handle, f: Func) -> c_int {
    let a = &u.api;
    let vr = u.outputs()[0];
    let input = u
        .vars
        .iter()
        .find(|v| v.causality == "input")
        .map_or(0, |v| v.vr);
    let mut real = [0.0f64; 4];
    let mut int = [0 as c_int; 4];
    let mut text: [*const c_char; 1] = [ptr::null()];
    let hello = c"0,0,5;100,0,5";
    let mut state: Handle = ptr::null_mut();
    let mut size = 0usize;
    let mut bytes = [0 as c_char; 8];
    let mut event = abi::EventInfo::default();
    let mut flags = [0 as c_int; 2];
    // SAFETY: every pointer passed points to a live buffer at least as long as the count passed.
    unsafe {
        use Func::*;
        match f {
            SetDebugLogging => (a.set_debug_logging)(c, 1, 0, ptr::null()),
            SetupExperiment => (a.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
            EnterInitializationMode => (a.enter_initialization_mode)(c),
            ExitInitializationMode => (a.exit_initialization_mode)(c),
            Terminate => (a.terminate)(c),
            Reset => (a.reset)(c),
            GetReal => (a.get_real)(c, &vr, 1, real.as_mut_ptr()),
            GetInteger => (a.get_integer)(c, &vr, 1, int.as_mut_ptr()),
            GetBoolean => (a.get_boolean)(c, &vr, 1, int.as_mut_ptr()),
            GetString => (a.get_string)(c, &vr, 1, text.as_mut_ptr()),
            SetReal => (a.set_real)(c, &input, 1, real.as_ptr()),
            SetInteger => (a.set_integer)(c, &input, 1, int.as_ptr()),
            SetBoolean => (a.set_boolean)(c, &input, 1, int.as_ptr()),
            SetString => {
                text[0] = hello.as_ptr();
                (a.set_string)(c, &input, 1, text.as_ptr())
            }
            GetFMUstate => {
                let s = (a.get_fmu_state)(c, &mut state);
                if !state.is_null() {
                    (a.free_fmu_state)(c, &mut state);
                }
                s
            }
            SetFMUstate => (a.set_fmu_state)(c, ptr::null_mut()),
            FreeFMUstate => (a.free_fmu_state)(c, &mut state),
            SerializedFMUstateSize => (a.serialized_fmu_state_size)(c, state, &mut size),
            SerializeFMUstate => (a.serialize_fmu_state)(c, state, bytes.as_mut_ptr(), bytes.len()),
            DeSerializeFMUstate => {
                (a.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut state)
            }
            GetDirectionalDerivative => (a.get_directional_derivative)(
                c,
                &vr,
                1,
                &input,
                1,
                real.as_ptr(),
                real.as_mut_ptr().add(1),
            ),
            SetRealInputDerivatives => {
                (a.set_real_input_derivatives)(c, &input, 1, int.as_ptr(), real.as_ptr())
            }
            GetRealOutputDerivatives => {
                int[0] = 1;
                (a.get_real_output_derivatives)(c, &vr, 1, int.as_ptr(), real.as_mut_ptr())
            }
            DoStep => (a.do_step)(c, 0.0, 0.02, 0),
            CancelStep => (a.cancel_step)(c),
            GetStatus => (a.get_status)(c, kind::DO_STEP_STATUS, int.as_mut_ptr()),
            GetRealStatus => (a.get_real_status)(c, kind::LAST_SUCCESSFUL_TIME, real.as_mut_ptr()),
            GetIntegerStatus => (a.get_integer_status)(c, kind::DO_STEP_STATUS, int.as_mut_ptr()),
            GetBooleanStatus => (a.get_boolean_status)(c, kind::TERMINATED, int.as_mut_ptr()),
            GetStringStatus => (a.get_string_status)(c, kind::PENDING_STATUS, text.as_mut_ptr()),
            EnterEventMode => (a.enter_event_mode)(c),
            NewDiscreteStates => (a.new_discrete_states)(c, &mut event),
            EnterContinuousTimeMode => (a.enter_continuous_time_mode)(c),
            CompletedIntegratorStep => {
                let (p0, p1) = flags.split_at_mut(1);
                (a.completed_integrator_step)(c, 1, p0.as_mut_ptr(), p1.as_mut_ptr())
            }
            SetTime => (a.set_time)(c, 0.0),
            SetContinuousStates => (a.set_continuous_states)(c, real.as_ptr(), 4),
            GetDerivatives => (a.get_derivatives)(c, real.as_mut_ptr(), 4),
            GetEventIndicators => (a.get_event_indicators)(c, real.as_mut_ptr(), 0),
            GetContinuousStates => (a.get_continuous_states)(c, real.as_mut_ptr(), 4),
            GetNominalsOfContinuousStates => {
                (a.get_nominals_of_continuous_states)(c, real.as_mut_ptr(), 4)
            }
        }
    }
}

/// One cell of the state matrix.
#[derive(Clone, Debug)]
pub struct Cell {
    /// The state (`None`: a NULL handle; the column "freed" is [`Cell::freed`]).
    pub state: Option<St>,
    /// A freed handle.
    pub freed: bool,
    /// Allowed by the standard (not asserted here).
    pub allowed: bool,
    /// Status got (for disallowed cells).
    pub got: c_int,
    /// Status and message as required.
    pub pass: bool,
    /// The message logged.
    pub message: String,
}

/// One row of the state matrix: a function of one unit.
#[derive(Clone, Debug)]
pub struct MatrixRow {
    /// Unit.
    pub unit: &'static str,
    /// Function.
    pub func: Func,
    /// Cells for [`St::ALL`], then the NULL handle, then the freed handle.
    pub cells: Vec<Cell>,
}

/// The state matrix of one unit; the bystander is stepped after every cell.
pub fn state_matrix(u: &Unit, healthy: &mut Healthy) -> Vec<MatrixRow> {
    let mut rows = Vec::new();
    for f in Func::ALL {
        let mut cells = Vec::new();
        for st in St::ALL {
            if f.allowed_in(st) {
                cells.push(Cell {
                    state: Some(st),
                    freed: false,
                    allowed: true,
                    got: OK,
                    pass: true,
                    message: String::new(),
                });
                continue;
            }
            let i = in_state(u, st);
            let got = call_plausible(u, i.c, f);
            let messages = i.messages();
            let needle = if f.is_model_exchange() && u.id == abi::PLANT {
                // The plant implements ME, but these instances were made for Co-Simulation.
                format!(
                    "{}: this is a Model Exchange function, but the instance was instantiated for Co-Simulation",
                    f.name()
                )
            } else if f.is_model_exchange() {
                format!("{}: Model Exchange is not supported", f.name())
            } else {
                format!(
                    "Illegal call sequence: {} is not allowed in state {}",
                    f.name(),
                    st.name()
                )
            };
            let hit = messages.iter().find(|m| m.contains(&needle));
            cells.push(Cell {
                state: Some(st),
                freed: false,
                allowed: false,
                got,
                pass: got == ERROR && hit.is_some(),
                message: hit.or(messages.first()).cloned().unwrap_or_default(),
            });
            drop(i);
            healthy.step();
        }
        // NULL and freed handles: fmi2Error, and no logger anywhere may be called.
        for freed in [false, true] {
            let (c, log_len) = if freed {
                let mut i = u.instantiate("to-be-freed");
                i.free();
                let c = i.c;
                let got = call_plausible(u, c, f);
                (got, i.log.len())
            } else {
                (call_plausible(u, ptr::null_mut(), f), 0)
            };
            cells.push(Cell {
                state: None,
                freed,
                allowed: false,
                got: c,
                pass: c == ERROR && log_len == 0 && healthy.errors().is_empty(),
                message: String::new(),
            });
            healthy.step();
        }
        rows.push(MatrixRow {
            unit: u.id,
            func: f,
            cells,
        });
    }
    rows
}

// ---------------------------------------------------------------------------------------------
// Targeted cases
// ---------------------------------------------------------------------------------------------

fn ptr_name(p: Handle) -> &'static str {
    if p.is_null() {
        "NULL"
    } else {
        "non-NULL"
    }
}

/// `fmi2Instantiate` with raw arguments and a recording logger; frees a non-NULL result.
#[allow(clippy::too_many_arguments)]
fn instantiate_raw(
    u: &Unit,
    log: &Log,
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    with_callbacks: bool,
    with_logger: bool,
) -> Handle {
    let cb = if with_logger {
        log.callbacks()
    } else {
        log.callbacks_without_logger()
    };
    let cbp: *const abi::Callbacks = if with_callbacks { cb } else { ptr::null() };
    // SAFETY: NULL or NUL-terminated strings, NULL or a callback struct inside `log`, which
    // the caller keeps until after the instance is freed.
    unsafe { (u.api.instantiate)(name, fmu_type, guid, ptr::null(), cbp, 0, 1) }
}

/// Waypoint strings that must be refused: (case, text, needle).
pub fn bad_waypoints() -> Vec<(&'static str, String, &'static str)> {
    let five_mb = "100,0,5;".repeat(5 * 1024 * 1024 / 8);
    let many = (0..10_001)
        .map(|k| format!("{},0,5", k * 10))
        .collect::<Vec<_>>()
        .join(";");
    vec![
        ("waypoints empty", String::new(), "`waypoints`"),
        ("waypoints blank", "   \n  ".into(), "`waypoints`"),
        ("waypoints one point", "0,0,5".into(), "`waypoints`"),
        (
            "waypoints two coordinates",
            "0,0;100,0".into(),
            "`waypoints`",
        ),
        ("waypoints not numbers", "a,b,c;d,e,f".into(), "`waypoints`"),
        (
            "waypoints NaN coordinate",
            "0,0,5;nan,0,5".into(),
            "`waypoints`",
        ),
        (
            "waypoints inf coordinate",
            "0,0,5;inf,0,5".into(),
            "`waypoints`",
        ),
        (
            "waypoints empty point",
            "0,0,5;;100,0,5".into(),
            "`waypoints`",
        ),
        (
            "waypoints repeated point",
            "0,0,5;0,0,5".into(),
            "`waypoints`",
        ),
        ("waypoints 10,001 points", many, "`waypoints`"),
        ("waypoints 5 MB", five_mb, "`waypoints`"),
    ]
}

/// All targeted cases for the three units.
pub fn cases(rec: &mut Recorder) {
    for u in abi::units() {
        handles(rec, u);
        instantiate_cases(rec, u);
        setup_and_step(rec, u);
        arrays_and_references(rec, u);
        values(rec, u);
        fmu_states(rec, u);
        status_and_logging(rec, u);
    }
    controller_strings(rec, abi::controller());
    // The sensor unit: the glue-level cases, then its own values.
    let u = abi::sensors();
    handles(rec, u);
    instantiate_cases(rec, u);
    setup_and_step(rec, u);
    arrays_and_references(rec, u);
    fmu_states(rec, u);
    status_and_logging(rec, u);
    sensor_values(rec, u);
}

/// The sensor unit's own value checks: outputs are not settable, inputs and parameters are
/// checked (named in the message), a step past too many sample instants is discarded.
fn sensor_values(rec: &mut Recorder, u: &Unit) {
    let i = in_state(u, St::Instantiated);
    let s = i.set_real(&[u.vr("measured_x")], &[1.0]);
    rec.status(
        u,
        "set an output (measured_x)",
        "fmi2SetReal(c, [measured_x], [1.0])",
        ERROR,
        s,
        &[&i.log],
        "variable \"measured_x\" (causality output",
    );
    for (case, name, value, needle) in [
        ("NaN input", "z", f64::NAN, "must be finite"),
        ("dropout probability 1.5", "u_dropout", 1.5, "`u_dropout`"),
        (
            "negative white-noise sigma",
            "psi_white",
            -0.1,
            "`psi_white`",
        ),
        ("latency of an hour", "x_latency", 3600.0, "`x_latency`"),
    ] {
        let i = in_state(u, St::Instantiated);
        let s = i.set_real(&[u.vr(name)], &[value]);
        rec.status(
            u,
            case,
            &format!("fmi2SetReal(c, [{name}], [{value}])"),
            ERROR,
            s,
            &[&i.log],
            needle,
        );
    }
    let i = in_state(u, St::Instantiated);
    let s = i.set_integer(&[u.vr("preset")], &[7]);
    rec.status(
        u,
        "unknown preset 7",
        "fmi2SetInteger(c, [preset], [7])",
        ERROR,
        s,
        &[&i.log],
        "`preset`",
    );
    let i = in_state(u, St::Instantiated);
    assert_eq!(i.set_integer(&[u.vr("preset")], &[2]), OK);
    assert_eq!(i.initialize(), OK);
    let s = i.do_step(0.0, 1e9);
    rec.status(
        u,
        "step past 5e10 sample instants (REMUS preset, 1e9 s)",
        "fmi2DoStep(c, 0, 1e9, F)",
        abi::DISCARD,
        s,
        &[&i.log],
        "sample instants",
    );
}

fn handles(rec: &mut Recorder, u: &Unit) {
    // Every unit's logs that a stray call could reach: the bystander's are checked separately.
    let live = u.instantiate("live");
    assert_eq!(live.initialize(), OK);
    let other = if u.id == abi::PLANT {
        abi::controller()
    } else {
        abi::plant()
    };
    let foreign = other.instantiate("foreign");
    assert_eq!(foreign.initialize(), OK);
    live.log.clear();
    foreign.log.clear();
    let mut stack_value = 0u64;
    let dangling: [(&str, Handle); 5] = [
        ("NULL handle", ptr::null_mut()),
        ("handle 0x1", 1 as Handle),
        ("handle 0xdeadbeef", 0xdead_beef_usize as Handle),
        (
            "pointer to a stack variable",
            (&mut stack_value as *mut u64).cast::<c_void>(),
        ),
        ("all-ones handle", usize::MAX as Handle),
    ];
    for (what, c) in dangling {
        let f = u.fake(c);
        rec.status(
            u,
            &format!("{what} to fmi2DoStep"),
            "fmi2DoStep(c, 0, 0.02, false)",
            ERROR,
            f.do_step(0.0, 0.02),
            &[&live.log, &foreign.log, &f.log],
            "",
        );
        rec.status(
            u,
            &format!("{what} to fmi2GetReal"),
            "fmi2GetReal(c, [output], 1, v)",
            ERROR,
            f.outputs().0,
            &[&live.log, &foreign.log],
            "",
        );
        f.free_raw();
        rec.outcome(
            u,
            &format!("{what} to fmi2FreeInstance"),
            "fmi2FreeInstance(c)",
            "no effect",
            if live.outputs().0 == OK && foreign.outputs().0 == OK {
                "no effect"
            } else {
                "other instances broken"
            },
            &[&live.log, &foreign.log],
            "",
        );
    }
    // A handle of the other unit (a master that mixed up its units).
    let mixed = u.fake(foreign.c);
    rec.status(
        u,
        &format!("handle of a live {} instance", other.id),
        "fmi2DoStep(c_other, 0, 0.02, false)",
        ERROR,
        mixed.do_step(0.0, 0.02),
        &[&live.log, &foreign.log],
        "",
    );
    rec.status(
        u,
        &format!("handle of a live {} instance", other.id),
        "fmi2Terminate(c_other)",
        ERROR,
        mixed.terminate(),
        &[&live.log, &foreign.log],
        "",
    );
    mixed.free_raw();
    rec.outcome(
        u,
        &format!("handle of a live {} instance", other.id),
        "fmi2FreeInstance(c_other)",
        "other unit's instance intact",
        if foreign.outputs().0 == OK && foreign.do_step(0.0, 0.02) == OK {
            "other unit's instance intact"
        } else {
            "other unit's instance broken"
        },
        &[&live.log, &foreign.log],
        "",
    );
    // After free, and a double free.
    let mut gone = u.instantiate("gone");
    assert_eq!(gone.initialize(), OK);
    gone.log.clear();
    gone.free();
    rec.status(
        u,
        "freed handle",
        "fmi2DoStep(freed, 0, 0.02, false)",
        ERROR,
        gone.do_step(0.0, 0.02),
        &[&gone.log, &live.log],
        "",
    );
    rec.status(
        u,
        "freed handle",
        "fmi2GetReal(freed, ...)",
        ERROR,
        gone.outputs().0,
        &[&gone.log, &live.log],
        "",
    );
    gone.free();
    rec.outcome(
        u,
        "double free",
        "fmi2FreeInstance(freed)",
        "no effect",
        if live.do_step(0.0, 0.02) == OK {
            "no effect"
        } else {
            "live instance broken"
        },
        &[&gone.log, &live.log],
        "",
    );
    // A handle freed while a newer instance lives: handles are never reused.
    let mut first = u.instantiate("first");
    first.free();
    let second = u.instantiate("second");
    rec.status(
        u,
        "freed handle, newer instance alive",
        "fmi2EnterInitializationMode(freed)",
        ERROR,
        first.enter(),
        &[&first.log, &second.log],
        "",
    );
}

fn instantiate_cases(rec: &mut Recorder, u: &Unit) {
    let log = Log::new();
    let name = c"misuse";
    let guid = u.guid.as_ptr();
    let logs: Vec<Box<Log>> = (0..8).map(|_| Log::new()).collect();
    let cases: [(&str, &str, Handle, &str); 8] = [
        (
            "wrong fmuGUID",
            "fmi2Instantiate(name, CS, \"{wrong}\", ...)",
            instantiate_raw(
                u,
                &logs[0],
                name.as_ptr(),
                abi::CO_SIMULATION,
                c"{wrong}".as_ptr(),
                true,
                true,
            ),
            "does not match this binary's instantiation token",
        ),
        (
            "NULL fmuGUID",
            "fmi2Instantiate(name, CS, NULL, ...)",
            instantiate_raw(
                u,
                &logs[1],
                name.as_ptr(),
                abi::CO_SIMULATION,
                ptr::null(),
                true,
                true,
            ),
            "fmuGUID is NULL",
        ),
        (
            "NULL instance name",
            "fmi2Instantiate(NULL, CS, guid, ...)",
            instantiate_raw(
                u,
                &logs[2],
                ptr::null(),
                abi::CO_SIMULATION,
                guid,
                true,
                true,
            ),
            "missing instance name",
        ),
        (
            "empty instance name",
            "fmi2Instantiate(\"\", CS, guid, ...)",
            instantiate_raw(
                u,
                &logs[3],
                c"".as_ptr(),
                abi::CO_SIMULATION,
                guid,
                true,
                true,
            ),
            "missing instance name",
        ),
        (
            "non-UTF-8 instance name",
            "fmi2Instantiate(\"\\xff\\xfe\", CS, guid, ...)",
            instantiate_raw(
                u,
                &logs[4],
                c"\xff\xfe".as_ptr(),
                abi::CO_SIMULATION,
                guid,
                true,
                true,
            ),
            "not valid UTF-8",
        ),
        (
            "Model Exchange requested",
            "fmi2Instantiate(name, fmi2ModelExchange, guid, ...)",
            instantiate_raw(
                u,
                &logs[5],
                name.as_ptr(),
                abi::MODEL_EXCHANGE,
                guid,
                true,
                true,
            ),
            "implements Co-Simulation only",
        ),
        (
            "fmuType out of range",
            "fmi2Instantiate(name, 7, guid, ...)",
            instantiate_raw(u, &logs[6], name.as_ptr(), 7, guid, true, true),
            "invalid fmuType 7",
        ),
        (
            "NULL callback functions",
            "fmi2Instantiate(name, CS, guid, res, NULL, ...)",
            instantiate_raw(
                u,
                &logs[7],
                name.as_ptr(),
                abi::CO_SIMULATION,
                guid,
                false,
                true,
            ),
            "",
        ),
    ];
    for (k, (case, call, c, needle)) in cases.into_iter().enumerate() {
        if !c.is_null() {
            // SAFETY: a live handle of this unit.
            unsafe { (u.api.free_instance)(c) };
        }
        if case == "Model Exchange requested" && u.id == abi::PLANT {
            // The plant implements Model Exchange too: the request must succeed.
            rec.outcome(
                u,
                "Model Exchange requested (supported)",
                call,
                "non-NULL",
                ptr_name(c),
                &[&logs[k]],
                "",
            );
            continue;
        }
        rec.outcome(u, case, call, "NULL", ptr_name(c), &[&logs[k]], needle);
    }
    // A NULL logger is allowed: the instance works and logs nothing.
    let c = instantiate_raw(
        u,
        &log,
        name.as_ptr(),
        abi::CO_SIMULATION,
        guid,
        true,
        false,
    );
    let works = !c.is_null() && {
        let i = u.fake(c);
        let ok =
            i.initialize() == OK && i.do_step(0.0, 0.02) == OK && i.do_step(1.0, 0.02) == ERROR;
        i.free_raw();
        ok
    };
    rec.outcome(
        u,
        "NULL logger (allowed), then an error",
        "fmi2Instantiate(..., {logger = NULL}, ...); fmi2DoStep(c, 1.0, ...)",
        "works, silent",
        if works { "works, silent" } else { "failed" },
        &[&log],
        "",
    );
    // printf directives in the instance name are passed back verbatim.
    let c = instantiate_raw(
        u,
        &log,
        c"%s%n%s%n".as_ptr(),
        abi::CO_SIMULATION,
        guid,
        true,
        true,
    );
    let i = u.fake(c);
    let s = i.do_step(0.0, 0.02);
    let verbatim = log
        .records()
        .last()
        .is_some_and(|r| r.instance == "%s%n%s%n");
    i.free_raw();
    rec.outcome(
        u,
        "printf directives in the instance name",
        "fmi2Instantiate(\"%s%n%s%n\", ...); fmi2DoStep before init",
        "fmi2Error, name verbatim",
        if s == ERROR && verbatim {
            "fmi2Error, name verbatim"
        } else {
            "wrong"
        },
        &[&log],
        "fmi2DoStep is not allowed in state Instantiated",
    );
    // A 1 MB instance name is accepted and passed back to the logger.
    let long = std::ffi::CString::new("n".repeat(1 << 20)).unwrap_or_default();
    let c = instantiate_raw(u, &log, long.as_ptr(), abi::CO_SIMULATION, guid, true, true);
    let i = u.fake(c);
    let s = i.do_step(0.0, 0.02);
    let name_ok = log
        .records()
        .last()
        .is_some_and(|r| r.instance.len() == 1 << 20);
    i.free_raw();
    rec.outcome(
        u,
        "1 MB instance name, then an illegal call",
        "fmi2Instantiate(\"nnn…\", ...); fmi2DoStep before init",
        "fmi2Error, name passed back",
        if s == ERROR && name_ok {
            "fmi2Error, name passed back"
        } else {
            "wrong"
        },
        &[&log],
        "fmi2DoStep is not allowed in state Instantiated",
    );
}

fn setup_and_step(rec: &mut Recorder, u: &Unit) {
    type Setup = (c_int, f64, f64, c_int, f64);
    let bad_setups: [(&str, &str, Setup, &str); 5] = [
        (
            "start time NaN",
            "fmi2SetupExperiment(c, F, 0, NaN, F, 0)",
            (0, 0.0, f64::NAN, 0, 0.0),
            "startTime NaN is not finite",
        ),
        (
            "start time inf",
            "fmi2SetupExperiment(c, F, 0, inf, F, 0)",
            (0, 0.0, f64::INFINITY, 0, 0.0),
            "startTime inf is not finite",
        ),
        (
            "stop time before start",
            "fmi2SetupExperiment(c, F, 0, 10, T, 5)",
            (0, 0.0, 10.0, 1, 5.0),
            "before startTime 10",
        ),
        (
            "stop time NaN",
            "fmi2SetupExperiment(c, F, 0, 0, T, NaN)",
            (0, 0.0, 0.0, 1, f64::NAN),
            "stopTime NaN is not finite",
        ),
        (
            "negative tolerance",
            "fmi2SetupExperiment(c, T, -1e-6, 0, F, 0)",
            (1, -1e-6, 0.0, 0, 0.0),
            "tolerance -0.000001 must be finite and > 0",
        ),
    ];
    for (case, call, (td, tol, start, sd, stop), needle) in bad_setups {
        let i = in_state(u, St::Instantiated);
        // SAFETY: scalar arguments only.
        let s = unsafe { (u.api.setup_experiment)(i.c, td, tol, start, sd, stop) };
        rec.status(u, case, call, ERROR, s, &[&i.log], needle);
    }
    let bad_steps: [(&str, &str, f64, f64, &str); 8] = [
        (
            "zero step size",
            "fmi2DoStep(c, 0, 0, F)",
            0.0,
            0.0,
            "communicationStepSize 0 must be finite and > 0",
        ),
        (
            "negative step size",
            "fmi2DoStep(c, 0, -0.02, F)",
            0.0,
            -0.02,
            "communicationStepSize -0.02 must be finite and > 0",
        ),
        (
            "NaN step size",
            "fmi2DoStep(c, 0, NaN, F)",
            0.0,
            f64::NAN,
            "communicationStepSize NaN must be finite and > 0",
        ),
        (
            "infinite step size",
            "fmi2DoStep(c, 0, inf, F)",
            0.0,
            f64::INFINITY,
            "communicationStepSize inf must be finite and > 0",
        ),
        (
            "NaN communication point",
            "fmi2DoStep(c, NaN, 0.02, F)",
            f64::NAN,
            0.02,
            "currentCommunicationPoint NaN is not finite",
        ),
        (
            "time going backwards",
            "fmi2DoStep(c, 0.02, ...); fmi2DoStep(c, 0.0, 0.02, F)",
            -1.0,
            0.02,
            "currentCommunicationPoint 0 does not match the FMU's time 0.02",
        ),
        (
            "time skipping ahead",
            "fmi2DoStep(c, 5.0, 0.02, F) at t = 0",
            5.0,
            0.02,
            "currentCommunicationPoint 5 does not match the FMU's time 0",
        ),
        (
            "step past the stop time",
            "setup(stop 1); fmi2DoStep(c, 0, 2, F)",
            -2.0,
            2.0,
            "passes the stop time 1",
        ),
    ];
    for (case, call, t, h, needle) in bad_steps {
        let i = u.instantiate(case);
        let stop = (t == -2.0).then_some(1.0);
        assert_eq!(i.setup(0.0, stop).max(i.enter()).max(i.exit()), OK);
        let s = if t == -1.0 {
            assert_eq!(i.do_step(0.0, 0.02), OK);
            i.log.clear();
            i.do_step(0.0, h)
        } else if t == -2.0 {
            i.log.clear();
            i.do_step(0.0, h)
        } else {
            i.log.clear();
            i.do_step(t, h)
        };
        rec.status(u, case, call, ERROR, s, &[&i.log], needle);
    }
    // A huge communication step: refused by the plant (it would take 5e10 RK4 steps), taken by
    // the controller (its internal states have closed-form updates).
    let i = in_state(u, St::StepComplete);
    let s = i.do_step(0.0, 1e9);
    if u.id == abi::PLANT {
        rec.status(
            u,
            "huge step size (1e9 s)",
            "fmi2DoStep(c, 0, 1e9, F)",
            abi::DISCARD,
            s,
            &[&i.log],
            "more than the 1e6 one fmi2DoStep may take",
        );
    } else {
        let (so, out) = i.outputs();
        let finite = so == OK && out.iter().all(|x| x.is_finite());
        rec.outcome(
            u,
            "huge step size (1e9 s)",
            "fmi2DoStep(c, 0, 1e9, F); fmi2GetReal(outputs)",
            "fmi2OK, finite outputs",
            &if s == OK && finite {
                "fmi2OK, finite outputs".to_string()
            } else {
                format!("{}, finite: {finite}", status_name(s))
            },
            &[&i.log],
            "",
        );
    }
    // doStep in initialization mode and after terminate (also in the state matrix).
    let i = in_state(u, St::InitializationMode);
    rec.status(
        u,
        "doStep during initialization",
        "fmi2DoStep(c, 0, 0.02, F) in InitializationMode",
        ERROR,
        i.do_step(0.0, 0.02),
        &[&i.log],
        "fmi2DoStep is not allowed in state InitializationMode",
    );
    let i = in_state(u, St::Terminated);
    rec.status(
        u,
        "doStep after terminate",
        "fmi2DoStep(c, t, 0.02, F) in Terminated",
        ERROR,
        i.do_step(0.0, 0.02),
        &[&i.log],
        "fmi2DoStep is not allowed in state Terminated",
    );
    let i = in_state(u, St::Instantiated);
    rec.status(
        u,
        "exit initialization without enter",
        "fmi2ExitInitializationMode(c) in Instantiated",
        ERROR,
        i.exit(),
        &[&i.log],
        "fmi2ExitInitializationMode is not allowed in state Instantiated",
    );
    // Reset out of the Error state gives a working instance again.
    let i = in_state(u, St::Error);
    let s = i.reset();
    let again = i.initialize() == OK && i.do_step(0.0, 0.02) == OK;
    rec.outcome(
        u,
        "reset after an error",
        "fmi2Reset(c) in Error; initialize; fmi2DoStep",
        "fmi2OK, works again",
        if s == OK && again {
            "fmi2OK, works again"
        } else {
            "not recovered"
        },
        &[&i.log],
        "",
    );
}

fn arrays_and_references(rec: &mut Recorder, u: &Unit) {
    // Any unit: its first Real output and first Real input stand for every variable (the
    // checks are the glue's, the same code for every unit).
    let (input, input_vr) = u
        .vars
        .iter()
        .find(|v| v.causality == "input" && v.ty == VarType::Real)
        .map(|v| (v.name.clone(), v.vr))
        .expect("a Real input");
    let i = in_state(u, St::StepComplete);
    let vr = u.outputs()[0];
    let mut v = [0.0f64; 2];
    let a = &u.api;
    // SAFETY (this block): every non-NULL pointer points to a live buffer of the length passed,
    // or deliberately misaligned within one.
    unsafe {
        rec.status(
            u,
            "NULL value-reference array",
            "fmi2GetReal(c, NULL, 1, v)",
            ERROR,
            (a.get_real)(i.c, ptr::null(), 1, v.as_mut_ptr()),
            &[&i.log],
            "argument vr[] is NULL (n = 1)",
        );
        let i = in_state(u, St::StepComplete);
        rec.status(
            u,
            "NULL value array",
            "fmi2GetReal(c, vr, 1, NULL)",
            ERROR,
            (a.get_real)(i.c, &vr, 1, ptr::null_mut()),
            &[&i.log],
            "argument value[] is NULL (n = 1)",
        );
        let i = in_state(u, St::StepComplete);
        rec.status(
            u,
            "NULL value array to fmi2SetReal",
            "fmi2SetReal(c, vr, 1, NULL)",
            ERROR,
            (a.set_real)(i.c, &vr, 1, ptr::null()),
            &[&i.log],
            "argument value[] is NULL (n = 1)",
        );
    }
    let i = in_state(u, St::StepComplete);
    // SAFETY: as above.
    unsafe {
        rec.status(
            u,
            "nvr = 0 with NULL arrays (allowed)",
            "fmi2GetReal(c, NULL, 0, NULL)",
            OK,
            (a.get_real)(i.c, ptr::null(), 0, ptr::null_mut()),
            &[&i.log],
            "",
        );
        let buf = [0u32; 4];
        let odd = (buf.as_ptr() as *const u8).add(1).cast::<u32>();
        rec.status(
            u,
            "misaligned value-reference array",
            "fmi2GetReal(c, vr+1 byte, 1, v)",
            ERROR,
            (a.get_real)(i.c, odd, 1, v.as_mut_ptr()),
            &[&i.log],
            "argument vr[] is misaligned",
        );
    }
    let i = in_state(u, St::StepComplete);
    // SAFETY: as above; the length check rejects before any element is read.
    unsafe {
        rec.status(
            u,
            "nvr = SIZE_MAX",
            "fmi2GetReal(c, vr, SIZE_MAX, v)",
            ERROR,
            (a.get_real)(i.c, &vr, usize::MAX, v.as_mut_ptr()),
            &[&i.log],
            "is too large",
        );
    }
    let unknown = u.unknown_vr();
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_real(&[unknown]);
    rec.status(
        u,
        "unknown value reference",
        &format!("fmi2GetReal(c, [{unknown}], 1, v)"),
        ERROR,
        s,
        &[&i.log],
        &format!("unknown value reference {unknown}"),
    );
    let i = in_state(u, St::StepComplete);
    let s = i.set_real(&[input_vr.min(vr) + 10_000], &[0.0]);
    rec.status(
        u,
        "unknown value reference to fmi2SetReal",
        "fmi2SetReal(c, [vr + 10000], 1, v)",
        ERROR,
        s,
        &[&i.log],
        "unknown value reference",
    );
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_real(&[vr, unknown]);
    rec.status(
        u,
        "unknown value reference after a valid one",
        &format!("fmi2GetReal(c, [{vr}, {unknown}], 2, v)"),
        ERROR,
        s,
        &[&i.log],
        "unknown value reference",
    );
    // Wrong variable types.
    let x = u
        .vars
        .iter()
        .find(|v| v.causality == "output")
        .map(|v| v.name.clone())
        .unwrap_or_default();
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_integer(&[vr]);
    rec.status(
        u,
        "Real variable read as Integer",
        &format!("fmi2GetInteger(c, [{vr}], ...)"),
        ERROR,
        s,
        &[&i.log],
        &format!("is the Real variable \"{x}\", not of type Integer"),
    );
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_boolean(&[vr]);
    rec.status(
        u,
        "Real variable read as Boolean",
        &format!("fmi2GetBoolean(c, [{vr}], ...)"),
        ERROR,
        s,
        &[&i.log],
        "not of type Boolean",
    );
    let i = in_state(u, St::StepComplete);
    let (s, _) = i.get_string(&[vr]);
    rec.status(
        u,
        "Real variable read as String",
        &format!("fmi2GetString(c, [{vr}], ...)"),
        ERROR,
        s,
        &[&i.log],
        "not of type String",
    );
    let i = in_state(u, St::Instantiated);
    let s = i.set_integer(&[input_vr], &[1]);
    rec.status(
        u,
        "Real input set as Integer",
        &format!("fmi2SetInteger(c, [{input}], [1])"),
        ERROR,
        s,
        &[&i.log],
        "not of type Integer",
    );
    let i = in_state(u, St::Instantiated);
    let s = i.set_boolean(&[input_vr], &[1]);
    rec.status(
        u,
        "Real input set as Boolean",
        &format!("fmi2SetBoolean(c, [{input}], [true])"),
        ERROR,
        s,
        &[&i.log],
        "not of type Boolean",
    );
}

fn values(rec: &mut Recorder, u: &Unit) {
    let plant = u.id == abi::PLANT;
    let (input, output, param) = if plant {
        ("thrust", "x", "mass")
    } else {
        ("x", "thrust", "k_p_along")
    };
    for st in [St::Instantiated, St::StepComplete] {
        let i = in_state(u, st);
        let s = i.set_real(&[u.vr(output)], &[1.0]);
        let when = if st == St::Instantiated {
            "before initialization"
        } else {
            "after initialization"
        };
        rec.status(u, &format!("set output `{output}` {when}"), &format!("fmi2SetReal(c, [{output}], [1])"), ERROR, s, &[&i.log], &format!("variable \"{output}\" (causality output, variability continuous, initial calculated) cannot be set {when}"));
    }
    let i = in_state(u, St::StepComplete);
    let s = i.set_real(&[u.vr(param)], &[1.0]);
    rec.status(u, &format!("set fixed parameter `{param}` after initialization"), &format!("fmi2SetReal(c, [{param}], [1])"), ERROR, s, &[&i.log], &format!("variable \"{param}\" (causality parameter, variability fixed, initial exact) cannot be set after initialization"));
    if plant {
        let i = in_state(u, St::StepComplete);
        let s = i.set_real(&[u.vr("theta0")], &[0.1]);
        rec.status(
            u,
            "set initial state `theta0` after initialization",
            "fmi2SetReal(c, [theta0], [0.1])",
            ERROR,
            s,
            &[&i.log],
            "cannot be set after initialization",
        );
    } else {
        let i = in_state(u, St::StepComplete);
        let s = i.set_integer(&[u.vr("law")], &[2]);
        rec.status(u, "set fixed parameter `law` after initialization", "fmi2SetInteger(c, [law], [2])", ERROR, s, &[&i.log], "variable \"law\" (causality parameter, variability fixed, initial exact) cannot be set after initialization");
        let i = in_state(u, St::StepComplete);
        let s = i.set_string(&[u.vr("waypoints")], &["0,0,5;100,0,5"]);
        rec.status(u, "set fixed parameter `waypoints` after initialization", "fmi2SetString(c, [waypoints], [\"0,0,5;100,0,5\"])", ERROR, s, &[&i.log], "variable \"waypoints\" (causality parameter, variability fixed, initial exact) cannot be set after initialization");
    }
    // Non-finite values.
    for (what, v) in [
        ("NaN", f64::NAN),
        ("+inf", f64::INFINITY),
        ("-inf", f64::NEG_INFINITY),
    ] {
        let i = in_state(u, St::StepComplete);
        let s = i.set_real(&[u.vr(input)], &[v]);
        let needle = if plant {
            "input `thrust` must be finite".to_string()
        } else {
            format!("value must be finite, got {v}")
        };
        rec.status(
            u,
            &format!("{what} input `{input}`"),
            &format!("fmi2SetReal(c, [{input}], [{what}])"),
            ERROR,
            s,
            &[&i.log],
            &needle,
        );
        let i = in_state(u, St::Instantiated);
        let s = i.set_real(&[u.vr(param)], &[v]);
        rec.status(
            u,
            &format!("{what} parameter `{param}`"),
            &format!("fmi2SetReal(c, [{param}], [{what}])"),
            ERROR,
            s,
            &[&i.log],
            "must be finite",
        );
    }
    // A NaN after valid values in the same call: an error, and the instance is in Error.
    let i = in_state(u, St::StepComplete);
    let s = i.set_real(&[u.vr(input), u.vr(input)], &[1.0, f64::NAN]);
    rec.status(
        u,
        "NaN after a valid value in one call",
        &format!("fmi2SetReal(c, [{input}, {input}], [1, NaN])"),
        ERROR,
        s,
        &[&i.log],
        "must be finite",
    );
    if plant {
        for (what, v, needle) in [
            ("zero", 0.0, "`step` must be at least 0.000001 s, got 0"),
            (
                "negative",
                -0.02,
                "`step` must be at least 0.000001 s, got -0.02",
            ),
            (
                "below its min (1e-300)",
                1e-300,
                "`step` must be at least 0.000001 s, got 0.000",
            ),
        ] {
            let i = in_state(u, St::Instantiated);
            let s = i.set_real(&[u.vr("step")], &[v]);
            rec.status(
                u,
                &format!("internal `step` {what}"),
                &format!("fmi2SetReal(c, [step], [{v:e}])"),
                ERROR,
                s,
                &[&i.log],
                needle,
            );
        }
        let i = in_state(u, St::Instantiated);
        assert_eq!(i.set_real(&[u.vr("mass")], &[-30.0]), OK);
        assert_eq!(i.setup(0.0, None).max(i.enter()), OK);
        rec.status(
            u,
            "negative mass (caught at initialization)",
            "fmi2SetReal(mass, -30); fmi2ExitInitializationMode",
            ERROR,
            i.exit(),
            &[&i.log],
            "mass",
        );
        let i = in_state(u, St::Instantiated);
        // 1.5707 rad (89.9945 deg), as a master would type it: not the exact constant.
        #[allow(clippy::approx_constant)]
        let theta0 = 1.5707;
        assert_eq!(i.set_real(&[u.vr("theta0")], &[theta0]), OK);
        assert_eq!(i.setup(0.0, None).max(i.enter()), OK);
        rec.status(
            u,
            "initial pitch theta0 = 1.5707 (89.99 deg)",
            "fmi2SetReal(theta0, 1.5707); fmi2ExitInitializationMode",
            ERROR,
            i.exit(),
            &[&i.log],
            "singularity of the Euler-angle kinematics",
        );
    } else {
        // 1..=N are the laws (N from the `law` range the unit declares); these are outside.
        for v in [0, law_max(u) + 1, -1, c_int::MAX] {
            let i = in_state(u, St::Instantiated);
            let s = i.set_integer(&[u.vr("law")], &[v]);
            rec.status(
                u,
                &format!("`law` = {v}"),
                &format!("fmi2SetInteger(c, [law], [{v}])"),
                ERROR,
                s,
                &[&i.log],
                "`law` must be one of",
            );
        }
        let i = in_state(u, St::Instantiated);
        assert_eq!(i.set_real(&[u.vr("cruise_speed")], &[-1.0]), OK);
        assert_eq!(i.setup(0.0, None).max(i.enter()), OK);
        rec.status(
            u,
            "negative cruise speed (caught at initialization)",
            "fmi2SetReal(cruise_speed, -1); fmi2ExitInitializationMode",
            ERROR,
            i.exit(),
            &[&i.log],
            "fmi2ExitInitializationMode: ",
        );
        let i = in_state(u, St::StepComplete);
        assert_eq!(
            i.set_real(&[u.vr("theta")], &[std::f64::consts::FRAC_PI_2]),
            OK
        );
        let (s, _) = i.outputs();
        rec.status(
            u,
            "measured pitch at 90 deg, outputs read",
            "fmi2SetReal(theta, pi/2); fmi2GetReal(outputs)",
            ERROR,
            s,
            &[&i.log],
            "singularity",
        );
    }
}

fn controller_strings(rec: &mut Recorder, u: &Unit) {
    for (case, text, needle) in bad_waypoints() {
        let i = in_state(u, St::Instantiated);
        let s = i.set_string(&[u.vr("waypoints")], &[text.as_str()]);
        let call = format!(
            "fmi2SetString(c, [waypoints], [\"{}\"]) ({} bytes)",
            shorten(&text.replace('\n', "\\n"), 24),
            text.len()
        );
        rec.status(u, case, &call, ERROR, s, &[&i.log], needle);
    }
    let i = in_state(u, St::Instantiated);
    let s = i.set_string_bytes(u.vr("waypoints"), b"0,0,5;\xff\xfe,0,5");
    rec.status(
        u,
        "waypoints not UTF-8",
        "fmi2SetString(c, [waypoints], [\"0,0,5;\\xff\\xfe,0,5\"])",
        ERROR,
        s,
        &[&i.log],
        "argument value[] is not valid UTF-8",
    );
    let i = in_state(u, St::Instantiated);
    let p: *const c_char = ptr::null();
    let vr = u.vr("waypoints");
    // SAFETY: one vr, one (NULL) string pointer.
    let s = unsafe { (u.api.set_string)(i.c, &vr, 1, &p) };
    rec.status(
        u,
        "NULL string",
        "fmi2SetString(c, [waypoints], [NULL])",
        ERROR,
        s,
        &[&i.log],
        "value[0] is NULL",
    );
    // A refused string leaves the previous value in place.
    let i = in_state(u, St::Instantiated);
    let (_, before) = i.get_string(&[vr]);
    let _ = i.reset();
    let s = i.set_string(&[vr], &["0,0,5;broken"]);
    let _ = i.reset();
    let (s2, after) = i.get_string(&[vr]);
    let _ = s2;
    rec.outcome(
        u,
        "refused string keeps the old value",
        "fmi2SetString(bad) → Error; fmi2Reset; fmi2GetString",
        "unchanged",
        if s == ERROR && before == after {
            "unchanged"
        } else {
            "changed"
        },
        &[&i.log],
        "`waypoints`",
    );
    // printf directives in a refused string are passed as data (the log format is "%s").
    let i = in_state(u, St::Instantiated);
    let s = i.set_string(&[vr], &["%s%n%s%n;%x,%p,%n"]);
    rec.status(
        u,
        "printf directives in a waypoint string",
        "fmi2SetString(c, [waypoints], [\"%s%n%s%n;%x,%p,%n\"])",
        ERROR,
        s,
        &[&i.log],
        "%",
    );
    // A long valid string (9,000 waypoints, ~150 kB) is accepted and the mission initialises.
    let long = (0..9_000)
        .map(|k| format!("{},{},5", k * 20, if k % 2 == 0 { 0 } else { 20 }))
        .collect::<Vec<_>>()
        .join(";");
    let i = in_state(u, St::Instantiated);
    let s = i.set_string(&[vr], &[long.as_str()]).max(i.initialize());
    let stepped = i.do_step(0.0, 0.02);
    rec.outcome(
        u,
        "9,000 valid waypoints (150 kB)",
        "fmi2SetString(c, [waypoints], [...]); initialize; fmi2DoStep",
        "fmi2OK",
        &status_name(s.max(stepped)),
        &[&i.log],
        "",
    );
}

fn fmu_states(rec: &mut Recorder, u: &Unit) {
    let a = &u.api;
    let i = in_state(u, St::StepComplete);
    // SAFETY: NULL out pointer on purpose.
    let s = unsafe { (a.get_fmu_state)(i.c, ptr::null_mut()) };
    rec.status(
        u,
        "NULL FMU-state pointer",
        "fmi2GetFMUstate(c, NULL)",
        ERROR,
        s,
        &[&i.log],
        "argument FMUstate is NULL",
    );
    let i = in_state(u, St::StepComplete);
    let s = i.set_fmu_state(0xdead_beef_usize as Handle);
    rec.status(
        u,
        "dangling FMU state",
        "fmi2SetFMUstate(c, 0xdeadbeef)",
        ERROR,
        s,
        &[&i.log],
        "FMUstate is not an FMU state of this instance",
    );
    // A state of another instance.
    let other = in_state(u, St::StepComplete);
    let (_, st) = other.get_fmu_state();
    let i = in_state(u, St::StepComplete);
    let s = i.set_fmu_state(st);
    rec.status(
        u,
        "FMU state of another instance",
        "fmi2SetFMUstate(c, state_of_other)",
        ERROR,
        s,
        &[&i.log],
        "not an FMU state of this instance",
    );
    // Freed state: the master's copy of the handle is stale.
    let i = in_state(u, St::StepComplete);
    let (_, st) = i.get_fmu_state();
    let mut copy = st;
    let mut st2 = st;
    assert_eq!(i.free_fmu_state(&mut st2), OK);
    assert!(st2.is_null(), "fmi2FreeFMUstate sets *state to NULL");
    let s = i.free_fmu_state(&mut copy);
    rec.status(
        u,
        "FMU state freed twice (stale copy)",
        "fmi2FreeFMUstate(c, &s); fmi2FreeFMUstate(c, &stale)",
        ERROR,
        s,
        &[&i.log],
        "*FMUstate is not an FMU state of this instance",
    );
    let s = i.set_fmu_state(copy);
    rec.status(
        u,
        "freed FMU state",
        "fmi2FreeFMUstate(&s); fmi2SetFMUstate(c, s)",
        ERROR,
        s,
        &[&i.log],
        "not an FMU state of this instance",
    );
    // Restoring a saved state twice gives the same step result (exact).
    let i = in_state(u, St::StepComplete);
    let (_, st) = i.get_fmu_state();
    let _ = i.set_real(
        &[u.vars
            .iter()
            .find(|v| v.causality == "input")
            .map_or(0, |v| v.vr)],
        &[1.0],
    );
    let run = |i: &Instance<'_>| {
        assert_eq!(i.set_fmu_state(st), OK);
        let mut t = 0.0;
        for _ in 0..10 {
            assert_eq!(i.do_step(t, 0.02), OK);
            t += 0.02;
        }
        i.outputs().1
    };
    let (r1, r2) = (run(&i), run(&i));
    rec.outcome(
        u,
        "state restored twice (control)",
        "fmi2SetFMUstate; 10 steps; again",
        "identical",
        if r1 == r2 { "identical" } else { "different" },
        &[&i.log],
        "",
    );
    // Both units serialize their FMU state (canSerializeFMUstate="true").
    {
        let i = in_state(u, St::StepComplete);
        let (_, st) = i.get_fmu_state();
        let (s, bytes) = i.serialize(st);
        assert_eq!(s, OK);
        let (s, _) = i.deserialize(&[0u8; 16]);
        rec.status(
            u,
            "garbage serialized state",
            "fmi2DeSerializeFMUstate(c, zeros, 16, &s)",
            ERROR,
            s,
            &[&i.log],
            "bad magic",
        );
        let i = in_state(u, St::StepComplete);
        let (s, _) = i.deserialize(&bytes[..bytes.len() / 2]);
        rec.status(
            u,
            "truncated serialized state",
            "fmi2DeSerializeFMUstate(c, half, n/2, &s)",
            ERROR,
            s,
            &[&i.log],
            "fmi2DeSerializeFMUstate: ",
        );
        if u.id == abi::PLANT {
            let i = in_state(u, St::StepComplete);
            // Overwrite the last state value (r) with NaN.
            let mut bad = bytes.clone();
            let n = bad.len();
            bad[n - 9..n - 1].copy_from_slice(&f64::NAN.to_le_bytes());
            let (s, _) = i.deserialize(&bad);
            rec.status(
                u,
                "serialized state with a NaN",
                "fmi2DeSerializeFMUstate(c, bytes with NaN, ...)",
                ERROR,
                s,
                &[&i.log],
                "is not finite",
            );
        }
        let i = in_state(u, St::StepComplete);
        let (_, st) = i.get_fmu_state();
        let mut size = 0usize;
        let mut small = [0 as c_char; 4];
        // SAFETY: `small` has 4 bytes and 4 is passed.
        let s = unsafe {
            (a.serialized_fmu_state_size)(i.c, st, &mut size);
            (a.serialize_fmu_state)(i.c, st, small.as_mut_ptr(), small.len())
        };
        rec.status(
            u,
            "serialization buffer too small",
            "fmi2SerializeFMUstate(c, s, buf, 4)",
            ERROR,
            s,
            &[&i.log],
            "is smaller than the serialized state",
        );
    }
    let i = in_state(u, St::StepComplete);
    let vr = u.outputs()[0];
    let mut d = [0.0f64; 1];
    // SAFETY: one-element arrays.
    let s =
        unsafe { (a.get_directional_derivative)(i.c, &vr, 1, &vr, 1, d.as_ptr(), d.as_mut_ptr()) };
    if u.id == abi::PLANT {
        // The plant provides directional derivatives (outputs = states w.r.t. states).
        rec.status(
            u,
            "directional derivative provided",
            "fmi2GetDirectionalDerivative(c, ...)",
            OK,
            s,
            &[&i.log],
            "",
        );
    } else {
        rec.status(
            u,
            "directional derivative not provided",
            "fmi2GetDirectionalDerivative(c, ...)",
            ERROR,
            s,
            &[&i.log],
            "providesDirectionalDerivative=\"false\"",
        );
    }
    let i = in_state(u, St::StepComplete);
    let order = [1 as c_int];
    // SAFETY: one-element arrays.
    let s = unsafe { (a.set_real_input_derivatives)(i.c, &vr, 1, order.as_ptr(), d.as_ptr()) };
    rec.status(
        u,
        "input derivatives not supported",
        "fmi2SetRealInputDerivatives(c, ...)",
        ERROR,
        s,
        &[&i.log],
        "canInterpolateInputs=\"false\"",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: one-element arrays.
    let s = unsafe { (a.get_real_output_derivatives)(i.c, &vr, 1, order.as_ptr(), d.as_mut_ptr()) };
    rec.status(
        u,
        "output derivatives not supported",
        "fmi2GetRealOutputDerivatives(c, ...)",
        ERROR,
        s,
        &[&i.log],
        "maxOutputDerivativeOrder=\"0\"",
    );
}

fn status_and_logging(rec: &mut Recorder, u: &Unit) {
    let a = &u.api;
    let i = in_state(u, St::StepComplete);
    let mut v = 0 as c_int;
    // SAFETY: valid out pointer.
    let s = unsafe { (a.get_status)(i.c, 99, &mut v) };
    rec.status(
        u,
        "invalid status kind",
        "fmi2GetStatus(c, 99, &v)",
        ERROR,
        s,
        &[&i.log],
        "invalid fmi2StatusKind 99",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: valid out pointer.
    let s = unsafe { (a.get_status)(i.c, kind::DO_STEP_STATUS, &mut v) };
    rec.status(
        u,
        "status not available (no async steps)",
        "fmi2GetStatus(c, fmi2DoStepStatus, &v)",
        abi::DISCARD,
        s,
        &[&i.log],
        "is not available",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: NULL out pointer on purpose.
    let s = unsafe { (a.get_real_status)(i.c, kind::LAST_SUCCESSFUL_TIME, ptr::null_mut()) };
    rec.status(
        u,
        "NULL status value pointer",
        "fmi2GetRealStatus(c, fmi2LastSuccessfulTime, NULL)",
        ERROR,
        s,
        &[&i.log],
        "argument value is NULL",
    );
    let i = in_state(u, St::StepComplete);
    let names = [c"logBogus".as_ptr()];
    // SAFETY: one valid string.
    let s = unsafe { (a.set_debug_logging)(i.c, 1, 1, names.as_ptr()) };
    rec.status(
        u,
        "unknown log category",
        "fmi2SetDebugLogging(c, T, 1, [\"logBogus\"])",
        abi::WARNING,
        s,
        &[&i.log],
        "unknown log categories [\"logBogus\"] ignored",
    );
    let i = in_state(u, St::StepComplete);
    // SAFETY: NULL array with n = 2 on purpose.
    let s = unsafe { (a.set_debug_logging)(i.c, 1, 2, ptr::null()) };
    rec.status(
        u,
        "NULL category array",
        "fmi2SetDebugLogging(c, T, 2, NULL)",
        ERROR,
        s,
        &[&i.log],
        "argument categories[] is NULL (n = 2)",
    );
    let i = in_state(u, St::StepComplete);
    let names = [ptr::null::<c_char>()];
    // SAFETY: one NULL string on purpose.
    let s = unsafe { (a.set_debug_logging)(i.c, 1, 1, names.as_ptr()) };
    rec.status(
        u,
        "NULL category name",
        "fmi2SetDebugLogging(c, T, 1, [NULL])",
        ERROR,
        s,
        &[&i.log],
        "categories[0] is NULL",
    );
}

impl Instance<'_> {
    /// `fmi2FreeInstance` on a wrapped foreign handle (no bookkeeping).
    pub fn free_raw(&self) {
        // SAFETY: the unit accepts any handle value.
        unsafe { (self.unit.api.free_instance)(self.c) }
    }
}

/// Everything of the misuse suite.
pub struct Report {
    /// Targeted cases.
    pub cases: Vec<CaseResult>,
    /// The state matrices of both units.
    pub matrix: Vec<MatrixRow>,
    /// Steps the bystander took.
    pub bystander_steps: usize,
    /// The bystander's trajectory equals an undisturbed run, bit for bit.
    pub bystander_equal: bool,
    /// Error messages the bystander received (must be none).
    pub bystander_errors: Vec<String>,
}

/// Run the whole misuse suite.
pub fn run() -> Report {
    let mut rec = Recorder::new();
    cases(&mut rec);
    let mut matrix = Vec::new();
    for u in abi::all_units() {
        matrix.extend(state_matrix(u, &mut rec.healthy));
    }
    let n = rec.healthy.trace.len();
    let reference = Healthy::reference(n);
    Report {
        bystander_equal: reference == rec.healthy.trace,
        bystander_errors: rec.healthy.errors(),
        bystander_steps: n,
        cases: rec.results,
        matrix,
    }
}

/// The highest law number the unit declares (`max` of its `law` variable).
fn law_max(u: &Unit) -> c_int {
    u.var("law")
        .max
        .as_deref()
        .and_then(|m| m.parse().ok())
        .expect("the controller declares the range of `law`")
}
