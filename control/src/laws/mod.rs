//! The control laws: one module each, registered by one line in [`control_laws!`].
//!
//! A law is a type implementing [`ControlLaw`]: it owns its state (filters, integrals,
//! estimates, its guidance), builds itself from the [`Setup`], computes the raw command from the
//! [`Measured`] motion and advances its states over a step. [`Controller`](crate::Controller)
//! holds one law (as [`LawState`]) and does only what is common to all: checking the
//! measurement, the actuator limits, the last applied command and the FMU-state framing.
//!
//! Shared pieces a law may use, none of which it must: [`tracking`] (the path reference and its
//! LOS guidance turned into actuated errors, laws 1–4), [`actuated`] (the selection `S`, the
//! desired body velocity, `B_a⁻¹ τ_a`).
//!
//! # Adding a law
//! Write its module here (`laws/<stem>.rs`) with a type implementing [`ControlLaw`], and add
//! one line to the [`control_laws!`] invocation below: number, short name, file stem,
//! description, `module::Type`. The macro declares the module and generates [`Law`], its
//! catalogue and every dispatch (exhaustive matches, no fallback arm). Parameters of its own go
//! in a field of [`ControllerParams`] (checked in [`ControlLaw::validate`]); FMU parameters and
//! outputs are rows in the controller unit's table.

use std::fmt;

use model::physics::{State, Vehicle};
use model::vehicle::VehicleParams;

use crate::adaptive::{Estimator, Hold};
use crate::trajectory::Trajectory;
use crate::{ControlError, ControllerParams, Diagnostics};

pub mod actuated;
pub mod tracking;

/// What a law is built from ([`ControlLaw::new`]).
#[derive(Debug, Clone, Copy)]
pub struct Setup<'a> {
    /// Validated parameters (the common ones; a law's own were checked by its `validate`).
    pub params: &'a ControllerParams,
    /// The nominal vehicle (before `model_error`).
    pub nominal: &'a Vehicle,
    /// The controller's own model (after `model_error`) and its parameters.
    pub model: &'a Vehicle,
    pub model_params: &'a VehicleParams,
    pub trajectory: &'a Trajectory,
}

impl Setup<'_> {
    /// The speed at which gains are linearised: the reference's cruise speed, at least the
    /// speed floor (m/s).
    pub fn design_speed(&self) -> f64 {
        self.trajectory
            .speed_profile()
            .cruise_speed()
            .max(self.params.speed_floor)
    }
}

/// The measured motion at an output, checked, with what every law needs from it.
#[derive(Debug, Clone, Copy)]
pub struct Measured<'a> {
    /// Time (s), finite.
    pub t: f64,
    /// The measured state `[η, ν]`.
    pub x: &'a State,
    pub eta: [f64; 6],
    pub nu: [f64; 6],
    /// Sines and cosines of the Euler angles ([`model::physics::euler_trig`]).
    pub trig: [f64; 6],
    /// `η' = J(η) ν`.
    pub eta_dot: [f64; 6],
    pub params: &'a ControllerParams,
    pub model: &'a Vehicle,
    pub trajectory: &'a Trajectory,
}

impl Measured<'_> {
    /// The surge speed at which `B_a` is evaluated: fins act as `u²`, so the measured surge
    /// floored at `speed_floor` (m/s).
    pub fn b_surge(&self) -> f64 {
        if self.nu[0] < self.params.speed_floor {
            self.params.speed_floor
        } else {
            self.nu[0]
        }
    }
}

/// A law's output before the actuator limits.
#[derive(Debug, Clone, Copy)]
pub struct LawOutput {
    /// `[thrust (N), stern plane (rad), rudder (rad)]`, unlimited.
    pub raw: [f64; 3],
    /// The diagnostics (`saturated` is filled in by the controller after the limits).
    pub diagnostics: Diagnostics,
}

/// One control law: its state and how it computes and advances.
///
/// Used as a sampled controller: [`ControlLaw::output`] at `t_k` (no state moves; calling it
/// again recomputes), then [`ControlLaw::advance`] by the step with the inputs of that output
/// held.
pub trait ControlLaw: Sized + Clone + fmt::Debug {
    /// Whether the command goes through the controller's vehicle model (so `model_error`
    /// changes it).
    const MODEL_BASED: bool;

    /// Whether the law follows the straight lines between the waypoints with its own switching
    /// (no timed reference): then its errors are to the active segment, and the true errors of
    /// a run replay that switching on the true positions (`scenario::TrueErrors`).
    const SEGMENT_GUIDANCE: bool = false;

    /// Checks this law's own parameters. Called for every registered law whichever flies (a
    /// master sets them all, and a bad value is an error where it is set).
    fn validate(params: &ControllerParams) -> Result<(), ControlError> {
        let _ = params;
        Ok(())
    }

    /// The law at its initial state.
    fn new(setup: &Setup<'_>) -> Result<Self, ControlError>;

    /// The raw command for the measured motion (keeps what [`ControlLaw::advance`] needs).
    fn output(&mut self, m: &Measured<'_>) -> Result<LawOutput, ControlError>;

    /// Told the command the controller applied for the last output (after the actuator
    /// limits) and which actuators it had at a range limit; before [`ControlLaw::advance`].
    fn applied(&mut self, command: [f64; 3], saturated: [bool; 3]) {
        let _ = (command, saturated);
    }

    /// Advances the states by `h` (s, positive and finite) with the last output's inputs
    /// held; `saturated` says which actuators that output had at a range limit.
    fn advance(&mut self, h: f64, saturated: [bool; 3]) -> Result<(), ControlError>;

    /// A warning for the unit's log, taken once (the law raises each at most once).
    fn take_warning(&mut self) -> Option<&'static str> {
        None
    }

    /// The smallest eigenvalue of the law's excitation (Gram) matrix, if it has one.
    fn gram_smallest_eigenvalue(&self) -> Option<f64> {
        None
    }

    /// Back to the initial state.
    fn reset(&mut self);

    /// Length of the law's part of [`Controller::dynamic_state`](crate::Controller::dynamic_state).
    fn state_len(&self) -> usize;

    /// Appends the law's dynamic state (everything that evolves in time) to `out`.
    fn save_state(&self, out: &mut Vec<f64>);

    /// Checks a state to restore beyond length and finiteness (which the controller checks):
    /// an error says why the law refuses it, before anything moves.
    fn check_state(&self, s: &[f64]) -> Result<(), String> {
        let _ = s;
        Ok(())
    }

    /// Restores [`ControlLaw::save_state`] (`s` has [`ControlLaw::state_len`] finite numbers
    /// that [`ControlLaw::check_state`] accepted).
    fn restore_state(&mut self, s: &[f64]);

    /// The crab-angle estimates and the active waypoint of a law with its own waypoint
    /// guidance (law 5).
    fn waypoint_guidance(&self) -> Option<alos::WaypointGuidance> {
        None
    }

    /// The law's estimator of the hydrodynamic coefficients, if it has one.
    fn estimator(&self) -> Option<&Estimator> {
        None
    }

    /// The law's input gains, composite adaptation, current estimate and speed governor, if it
    /// has them (law 4).
    fn hold(&self) -> Option<&Hold> {
        None
    }
}

/// Declares the control laws once: each law's number, short name, file stem, description and
/// its module and type. It declares the modules and generates [`Law`] (the enum, the list of
/// all laws, the accessors, the catalogue) and [`LawState`] with its dispatch (exhaustive
/// matches). Everything else (the FMU's range check and XML description, the SSP parameter
/// sets, experiments, plots, study files, the Python engine through the XML) reads
/// [`Law::ALL`] and these accessors, so a new law is its module plus one line here.
macro_rules! control_laws {
    ($( $(#[$doc:meta])* $variant:ident = $number:literal, $name:literal, $stem:literal,
        $description:literal => $module:ident :: $law:ident; )*) => {
        $( pub mod $module; )*

        /// Which control law (see the modules; the FMU's `law` integer is [`Law::number`]).
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        pub enum Law {
            $( $(#[$doc])* $variant = $number, )*
        }

        impl Law {
            /// Every law, in number order (also the order of tables and plots).
            pub const ALL: &'static [Law] = &[$(Law::$variant),*];

            /// The text of the FMU's `law` description: `"<n> = <name>: <description>."` for
            /// every law, in order. Masters read the numbers and names from it (no second list).
            pub const CATALOGUE: &'static str = concat!(
                "control law:",
                $( " ", stringify!($number), " = ", $name, ": ", $description, "." ),*
            );

            /// The FMU's `law` integer.
            pub const fn number(self) -> i32 {
                self as i32
            }

            /// Short name, as in tables, plots and study files (`AC`, `PID`, …).
            pub const fn short_name(self) -> &'static str {
                match self { $( Law::$variant => $name, )* }
            }

            /// Lower-case stem for file names (`ac.csv`, …).
            pub const fn file_stem(self) -> &'static str {
                match self { $( Law::$variant => $stem, )* }
            }

            /// One-line description.
            pub const fn description(self) -> &'static str {
                match self { $( Law::$variant => $description, )* }
            }

            /// Whether the law computes its command through the controller's vehicle model
            /// ([`ControlLaw::MODEL_BASED`]).
            pub const fn is_model_based(self) -> bool {
                match self { $( Law::$variant => <$module::$law as ControlLaw>::MODEL_BASED, )* }
            }

            /// Whether the law follows the waypoints' segments with its own switching
            /// ([`ControlLaw::SEGMENT_GUIDANCE`]).
            pub const fn has_segment_guidance(self) -> bool {
                match self {
                    $( Law::$variant => <$module::$law as ControlLaw>::SEGMENT_GUIDANCE, )*
                }
            }
        }

        /// The state of the law a controller flies: one variant per law, holding its type.
        // A controller holds exactly one, built once and never moved on the step path: boxing
        // the large variant (law 4's regressor) would only add an indirection per call.
        #[allow(clippy::large_enum_variant)]
        #[derive(Debug, Clone)]
        pub enum LawState {
            $( $(#[$doc])* $variant($module::$law), )*
        }

        impl LawState {
            /// Checks every law's own parameters ([`ControlLaw::validate`]), in number order.
            pub fn validate_all(params: &ControllerParams) -> Result<(), ControlError> {
                $( <$module::$law as ControlLaw>::validate(params)?; )*
                Ok(())
            }

            /// The initial state of `law`.
            pub fn new(law: Law, setup: &Setup<'_>) -> Result<Self, ControlError> {
                Ok(match law {
                    $( Law::$variant => LawState::$variant(ControlLaw::new(setup)?), )*
                })
            }

            /// Which law this is.
            pub fn law(&self) -> Law {
                match self { $( LawState::$variant(_) => Law::$variant, )* }
            }

            /// [`ControlLaw::output`].
            #[inline]
            pub fn output(&mut self, m: &Measured<'_>) -> Result<LawOutput, ControlError> {
                match self { $( LawState::$variant(l) => l.output(m), )* }
            }

            /// [`ControlLaw::applied`].
            #[inline]
            pub fn applied(&mut self, command: [f64; 3], saturated: [bool; 3]) {
                match self { $( LawState::$variant(l) => l.applied(command, saturated), )* }
            }

            /// [`ControlLaw::advance`].
            #[inline]
            pub fn advance(&mut self, h: f64, saturated: [bool; 3]) -> Result<(), ControlError> {
                match self { $( LawState::$variant(l) => l.advance(h, saturated), )* }
            }

            /// [`ControlLaw::take_warning`].
            pub fn take_warning(&mut self) -> Option<&'static str> {
                match self { $( LawState::$variant(l) => l.take_warning(), )* }
            }

            /// [`ControlLaw::gram_smallest_eigenvalue`].
            pub fn gram_smallest_eigenvalue(&self) -> Option<f64> {
                match self { $( LawState::$variant(l) => l.gram_smallest_eigenvalue(), )* }
            }

            /// [`ControlLaw::reset`].
            pub fn reset(&mut self) {
                match self { $( LawState::$variant(l) => l.reset(), )* }
            }

            /// [`ControlLaw::state_len`].
            pub fn state_len(&self) -> usize {
                match self { $( LawState::$variant(l) => l.state_len(), )* }
            }

            /// [`ControlLaw::save_state`].
            pub fn save_state(&self, out: &mut Vec<f64>) {
                match self { $( LawState::$variant(l) => l.save_state(out), )* }
            }

            /// [`ControlLaw::check_state`].
            pub fn check_state(&self, s: &[f64]) -> Result<(), String> {
                match self { $( LawState::$variant(l) => l.check_state(s), )* }
            }

            /// [`ControlLaw::waypoint_guidance`].
            pub fn waypoint_guidance(&self) -> Option<alos::WaypointGuidance> {
                match self { $( LawState::$variant(l) => l.waypoint_guidance(), )* }
            }

            /// [`ControlLaw::restore_state`].
            pub fn restore_state(&mut self, s: &[f64]) {
                match self { $( LawState::$variant(l) => l.restore_state(s), )* }
            }

            /// [`ControlLaw::estimator`].
            pub fn estimator(&self) -> Option<&Estimator> {
                match self { $( LawState::$variant(l) => l.estimator(), )* }
            }

            /// [`ControlLaw::hold`].
            pub fn hold(&self) -> Option<&Hold> {
                match self { $( LawState::$variant(l) => l.hold(), )* }
            }
        }
    };
}

// The registration: one line per law (doc comment, then number, short name, file stem,
// description, module::type).
control_laws! {
    /// The paper's dynamic state feedback ("AC").
    DynamicStateFeedback = 1, "AC", "ac", "the paper's dynamic state feedback" => ac::DynamicStateFeedback;
    /// PID baseline.
    Pid = 2, "PID", "pid", "PID baseline with the AC law's closed-loop poles" => pid::Pid;
    /// Law 1 with integral action and integral LOS.
    Extended = 3, "extended", "extended", "AC law with integral action and integral LOS" => extended::Extended;
    /// Adaptive passivity-based law estimating the hydrodynamic coefficients online.
    Adaptive = 4, "adaptive", "adaptive", "adaptive passivity-based law (Slotine-Li) estimating the hydrodynamic coefficients online" => adaptive::Adaptive;
    /// The field's reference REMUS 100 autopilot: ALOS guidance, sliding-mode heading, PID pitch.
    Alos = 5, "ALOS", "alos", "MSS's REMUS 100 autopilot (adaptive LOS on the waypoints, integral sliding-mode heading, PID pitch)" => alos::Alos;
}

impl Law {
    /// The smallest and largest law number (the FMU's `law` range).
    pub const NUMBER_RANGE: (i32, i32) = {
        let mut lo = i32::MAX;
        let mut hi = i32::MIN;
        let mut i = 0;
        while i < Law::ALL.len() {
            let n = Law::ALL[i].number();
            if n < lo {
                lo = n;
            }
            if n > hi {
                hi = n;
            }
            i += 1;
        }
        (lo, hi)
    };

    /// From the FMU's `law` integer.
    pub fn from_number(n: i32) -> Option<Law> {
        Law::ALL.iter().copied().find(|l| l.number() == n)
    }

    /// From a name as written in a study file or on a command line: the short name or the file
    /// stem (case-insensitive) or the number.
    pub fn parse(name: &str) -> Option<Law> {
        let name = name.trim();
        Law::ALL.iter().copied().find(|l| {
            l.short_name().eq_ignore_ascii_case(name)
                || l.file_stem().eq_ignore_ascii_case(name)
                || name.parse::<i32>().ok() == Some(l.number())
        })
    }

    /// `"AC", "PID", …` for messages.
    pub fn names_for_messages() -> String {
        Law::ALL
            .iter()
            .map(|l| format!("\"{}\"", l.short_name()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl fmt::Display for Law {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.short_name())
    }
}
