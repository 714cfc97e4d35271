//! Law 5: the field's reference REMUS 100 autopilot (ALOS guidance, integral sliding-mode
//! heading, PID pitch; [`crate::alos`] has the equations and the published gains) flown as a
//! catalogue law.
//!
//! Its guidance is its own: the straight lines between the controller's waypoints (the
//! trajectory's), with waypoint switching on the sphere of acceptance, not the shared path
//! reference of laws 1–4 (so it ignores the trajectory's speed profile and holds
//! [`AlosParams::cruise_speed`]). Its raw command goes through the controller's actuator limits
//! like every law's; [`AlosParams`]' own limits (`max_fin`, `max_fin_rate`, `max_thrust`) apply
//! only to [`AlosState`] flown on its own. It uses no vehicle model.

use super::{ControlLaw, LawOutput, Measured, Setup};
use crate::alos::{AlosError, AlosParams, AlosState};
use crate::trajectory::PathErrors;
use crate::trajectory::wrap_to_pi;
use crate::{Command, ControlError, ControllerParams, Diagnostics};

/// What law 5 reports beside its command (the controller unit's ALOS outputs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WaypointGuidance {
    /// Crab-angle estimates β̂_c (horizontal) and α̂_c (vertical) (rad).
    pub crab_horizontal: f64,
    pub crab_vertical: f64,
    /// Index (0-based) of the waypoint the active segment starts at.
    pub active_waypoint: usize,
}

/// Law 5's state: the autopilot and the parameters it was built with.
#[derive(Debug, Clone)]
pub struct Alos {
    autopilot: AlosState,
    params: AlosParams,
}

fn control_error(e: AlosError) -> ControlError {
    match e {
        AlosError::BadParameter {
            name,
            value,
            requirement,
        } => ControlError::BadParameter {
            name,
            value,
            requirement,
        },
        AlosError::Physics(p) => ControlError::Physics(p),
        // The trajectory's waypoints are validated; what is left is a segment shorter than
        // the acceptance radius (`new`) or a bad restored state (`check_state`).
        AlosError::Waypoints(_) | AlosError::State(_) => ControlError::BadParameter {
            name: "alos_acceptance_radius",
            value: f64::NAN,
            requirement: "must be below the length of every segment of the waypoints",
        },
    }
}

impl Alos {
    /// The autopilot (its segment, estimates, observers).
    pub fn autopilot(&self) -> &AlosState {
        &self.autopilot
    }
}

impl ControlLaw for Alos {
    const MODEL_BASED: bool = false;
    const SEGMENT_GUIDANCE: bool = true;

    fn validate(params: &ControllerParams) -> Result<(), ControlError> {
        params.alos.validate().map_err(control_error)
    }

    fn new(setup: &Setup<'_>) -> Result<Self, ControlError> {
        let params = setup.params.alos;
        let points = setup.trajectory.waypoints().points();
        let autopilot = AlosState::new(points, &params).map_err(|e| match e {
            AlosError::Waypoints(_) => ControlError::BadParameter {
                name: "alos_acceptance_radius",
                value: params.acceptance_radius,
                requirement: "must be below the length of every segment of the waypoints",
            },
            e => control_error(e),
        })?;
        Ok(Self { autopilot, params })
    }

    fn output(&mut self, m: &Measured<'_>) -> Result<LawOutput, ControlError> {
        let (raw, d) = self
            .autopilot
            .raw_output(m.t, m.x, &self.params)
            .map_err(control_error)?;
        // The nearest point of the active segment's line is the reference position.
        let tangent = d.segment.tangent();
        let position_ref = std::array::from_fn(|i| d.segment.origin[i] + d.along_track * tangent[i]);
        Ok(LawOutput {
            raw,
            diagnostics: Diagnostics {
                position_ref,
                theta_ref: d.theta_ref,
                psi_ref: d.psi_ref,
                u_ref: d.u_ref,
                // Along-track is zero against the nearest point (no reference runs ahead).
                errors: PathErrors {
                    along_track: 0.0,
                    cross_track: d.cross_track,
                    vertical: d.vertical,
                },
                pitch_error: d.theta_ref - m.eta[4],
                yaw_error: wrap_to_pi(d.psi_ref - m.eta[5]),
                saturated: [false; 3],
                gamma: [0.0; 3],
                waypoint_guidance: None, // the controller fills it in
            },
        })
    }

    fn applied(&mut self, command: [f64; 3], saturated: [bool; 3]) {
        let [thrust, stern_plane, rudder] = command;
        self.autopilot.applied(
            Command {
                thrust,
                stern_plane,
                rudder,
            },
            saturated,
        );
    }

    fn advance(&mut self, h: f64, _saturated: [bool; 3]) -> Result<(), ControlError> {
        // The saturation was told through `applied`.
        self.autopilot
            .advance(h, &self.params)
            .map_err(control_error)
    }

    fn waypoint_guidance(&self) -> Option<WaypointGuidance> {
        let (crab_horizontal, crab_vertical) = self.autopilot.crab_estimates();
        Some(WaypointGuidance {
            crab_horizontal,
            crab_vertical,
            active_waypoint: self.autopilot.active_waypoint(),
        })
    }

    fn reset(&mut self) {
        self.autopilot.reset();
    }

    fn state_len(&self) -> usize {
        AlosState::DYNAMIC_STATE_LEN
    }

    fn save_state(&self, out: &mut Vec<f64>) {
        out.extend_from_slice(&self.autopilot.dynamic_state());
    }

    fn check_state(&self, s: &[f64]) -> Result<(), String> {
        self.autopilot
            .clone()
            .set_dynamic_state(s, &self.params)
            .map_err(|e| e.to_string())
    }

    fn restore_state(&mut self, s: &[f64]) {
        // `check_state` accepted `s`: this cannot fail.
        if let Err(e) = self.autopilot.set_dynamic_state(s, &self.params) {
            debug_assert!(false, "restore after check_state: {e}");
        }
    }
}
