//! The FMI 2.0 Co-Simulation states a master can bring an instance into, and a fresh instance
//! in each of them.

use std::ffi::c_int;

use crate::abi::{self, Instance, Unit, ERROR, OK};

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
