//! What law 4 learns: its estimates over a mission from a wrong model, against the truth, and
//! on E5's excitation mission its coefficient and input-gain estimates against the plant's.

use std::path::{Path, PathBuf};

use control::mission::MissionConfig;
use control::{Controller, ControllerParams, ErrorPattern, Law};
use model::actuators::PropellerModel;
use model::physics::{ADAPTIVE_COEFFICIENTS, N_ADAPTIVE};
use model::{Vehicle, VehicleParams};
use plotters::prelude::*;
use scenario::Scenario;

use crate::plots::{init_fonts, FONT};

/// One law-4 mission's estimates, sampled every second.
#[derive(Debug, Clone)]
pub struct EstimateTrace {
    pub title: String,
    pub times: Vec<f64>,
    pub estimates: Vec<[f64; N_ADAPTIVE]>,
    pub prior: [f64; N_ADAPTIVE],
    pub truth: [f64; N_ADAPTIVE],
    /// The input gains `κ̂` (thrust, stern plane, rudder) at the same times, and what they
    /// should converge to (`None`: not plotted).
    pub gains: Vec<[f64; 3]>,
    pub gain_truth: Option<[f64; 3]>,
}

/// The input gains' names, in `κ` order.
pub const INPUT_GAINS: [&str; 3] = ["thrust gain", "stern-plane gain", "rudder gain"];

impl EstimateTrace {
    /// `|θ̂/θ − 1|` at the start and at the end, per coefficient.
    pub fn relative_errors(&self) -> Vec<(&'static str, f64, f64)> {
        let last = self.estimates.last().unwrap_or(&self.prior);
        (0..N_ADAPTIVE)
            .map(|i| {
                (
                    ADAPTIVE_COEFFICIENTS[i],
                    (self.prior[i] / self.truth[i] - 1.0).abs(),
                    (last[i] / self.truth[i] - 1.0).abs(),
                )
            })
            .collect()
    }
}

/// Flies the default mission (pure Rust, no current or noise) with law 4 from a model with
/// `model_error` spread by `pattern`, recording the estimates every second.
pub fn trace(
    title: &str,
    model_error: f64,
    pattern: ErrorPattern,
    duration: f64,
) -> Result<EstimateTrace, String> {
    let traj = crate::trajectory();
    let config = MissionConfig::for_trajectory(&traj);
    let params = ControllerParams {
        law: Law::Adaptive,
        model_error,
        model_error_pattern: pattern,
        ..Default::default()
    };
    let truth = VehicleParams::remus100();
    let mut c = Controller::new(params, &truth, traj).map_err(|e| e.to_string())?;
    let plant = Vehicle::remus100();
    let every = (1.0 / config.step).round() as usize;
    let n = (duration / config.step).round() as usize;
    let mut x = config.initial_state;
    let mut out = EstimateTrace {
        title: title.to_string(),
        times: Vec::new(),
        estimates: Vec::new(),
        prior: c.estimator().prior,
        truth: control::adaptive::coefficients(&truth),
        gains: Vec::new(),
        gain_truth: None,
    };
    for k in 0..=n {
        let t = k as f64 * config.step;
        if k % every == 0 {
            out.times.push(t);
            out.estimates.push(*c.estimates());
            out.gains.push(c.hold().map_or([1.0; 3], |h| h.gains.gain));
        }
        if k == n {
            break;
        }
        let (command, _) = c.output(t, &x).map_err(|e| format!("t = {t:.2} s: {e}"))?;
        x = plant
            .integrate(
                &x,
                &command.as_array(),
                &config.current,
                config.step,
                config.plant_step,
            )
            .map_err(|e| format!("t = {t:.2} s: {e}"))?;
        c.advance(config.step).map_err(|e| e.to_string())?;
    }
    Ok(out)
}

/// Flies `scenario` (law 4, pure Rust: [`Scenario::run_rust_observed`], the mission the
/// results table reports when flown in Rust) and records what the controller reports every
/// second: its coefficient estimates and input gains, against the plant's coefficients and the
/// input gains that make the controller's model the plant ([`input_gain_truth`]).
pub fn trace_scenario(title: &str, scenario: &Scenario) -> Result<EstimateTrace, String> {
    if scenario.law != Law::Adaptive {
        return Err(format!("{title}: the estimates are law 4's"));
    }
    let plant = scenario.plant_params()?;
    let model = control::perturbed_model(
        &VehicleParams::remus100(),
        scenario.model_error,
        scenario.model_error_pattern,
    )
    .map_err(|e| e.to_string())?;
    let every = (1.0 / scenario.step).round().max(1.0) as usize;
    let mut out = EstimateTrace {
        title: title.to_string(),
        times: Vec::new(),
        estimates: Vec::new(),
        prior: control::adaptive::coefficients(&model),
        truth: control::adaptive::coefficients(&plant),
        gains: Vec::new(),
        gain_truth: None,
    };
    let mut k = 0usize;
    let mut thrust_ratio = (0.0, 0usize);
    let log = scenario.run_rust_observed(&mut |sample, c| {
        if k.is_multiple_of(every) {
            out.times.push(sample.time);
            out.estimates.push(*c.estimates());
            out.gains.push(c.hold().map_or([1.0; 3], |h| h.gains.gain));
        }
        k += 1;
        if sample.time >= crate::METRICS_FROM {
            if let Some(r) = thrust_map_ratio(scenario, sample) {
                thrust_ratio = (thrust_ratio.0 + r, thrust_ratio.1 + 1);
            }
        }
    })?;
    if let Some(f) = log.failure {
        return Err(format!("{title}: {f}"));
    }
    let [_, stern, rudder] = input_gain_truth(&plant, &model);
    let thrust = if thrust_ratio.1 > 0 {
        thrust_ratio.0 / thrust_ratio.1 as f64
    } else {
        1.0
    };
    out.gain_truth = Some([thrust, stern, rudder]);
    Ok(out)
}

/// The input gains that turn the controller's fin authority into the plant's: the pitch
/// row's `M_uuds` and the yaw row's `N_uudr` ratios (the rows the stern plane and rudder
/// mostly act in), and 1 for thrust (see [`trace_scenario`] for a propeller map).
pub fn input_gain_truth(plant: &VehicleParams, model: &VehicleParams) -> [f64; 3] {
    let ratio = |name: &str| {
        let i = model::vehicle::parameter_index(name).expect("fin lift is a parameter");
        plant.to_array()[i] / model.to_array()[i]
    };
    [1.0, ratio("M_uuds"), ratio("N_uudr")]
}

/// With a propeller map, the thrust the plant delivers over the thrust commanded, at the
/// sample's surge speed and with the shaft at the commanded speed (quasi-static: the map's
/// thrust gain then is this ratio; `None` without a map or for a command below 1 N).
fn thrust_map_ratio(scenario: &Scenario, sample: &control::mission::Sample) -> Option<f64> {
    let a = &scenario.actuators;
    let command = sample.command.as_array()[0];
    if a.propeller_model != PropellerModel::ThrustCommand || command < 1.0 {
        return None;
    }
    let d = a.propeller_diameter;
    let n = (command / (a.water_density * d * d * d * d * a.propeller_kt0)).sqrt();
    // No current in the cases this is used for: the surge over the ground is the advance speed.
    Some(a.propeller_thrust(n, sample.state[model::physics::index::U]) / command)
}

/// What the figure draws: per coefficient and then per input gain (when its truth is known),
/// the name and `(time, estimate / truth)`.
pub fn normalised(tr: &EstimateTrace) -> Vec<(&'static str, Vec<(f64, f64)>)> {
    let mut series: Vec<(&'static str, Vec<(f64, f64)>)> = (0..N_ADAPTIVE)
        .map(|i| {
            (
                ADAPTIVE_COEFFICIENTS[i],
                tr.times
                    .iter()
                    .zip(&tr.estimates)
                    .map(|(t, e)| (*t, e[i] / tr.truth[i]))
                    .collect(),
            )
        })
        .collect();
    if let Some(truth) = tr.gain_truth {
        for (c, name) in INPUT_GAINS.iter().enumerate() {
            series.push((
                name,
                tr.times
                    .iter()
                    .zip(&tr.gains)
                    .map(|(t, g)| (*t, g[c] / truth[c]))
                    .collect(),
            ));
        }
    }
    series
}

/// Colour of a coefficient by its group (added mass, drag, lift).
fn group_color(name: &str) -> RGBColor {
    if model::vehicle::ADDED_MASS_COEFFICIENTS.contains(&name) {
        RGBColor(0, 114, 178)
    } else if model::vehicle::DAMPING_COEFFICIENTS.contains(&name) {
        RGBColor(213, 94, 0)
    } else {
        RGBColor(0, 158, 115)
    }
}

/// Estimate / truth over time, one panel per trace, one line per coefficient (the ones that
/// moved most are labelled); written to `path`.
pub fn plot(path: &Path, traces: &[EstimateTrace]) -> Result<PathBuf, String> {
    init_fonts()?;
    let draw = || -> Result<(), Box<dyn std::error::Error>> {
        let root = BitMapBackend::new(path, (1400, 520 * traces.len() as u32)).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((traces.len(), 1));
        for (panel, tr) in panels.iter().zip(traces) {
            let end = tr.times.last().copied().unwrap_or(1.0);
            let mut chart = ChartBuilder::on(panel)
                .caption(
                    format!(
                        "{}: estimate / truth (added mass blue, drag vermillion, lift green{})",
                        tr.title,
                        if tr.gain_truth.is_some() {
                            "; gains black, grey, pink"
                        } else {
                            ""
                        }
                    ),
                    (FONT, 24),
                )
                .margin(16)
                .margin_right(150)
                .x_label_area_size(46)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..end, 0.0..2.6)?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc("estimate / true value")
                .label_style((FONT, 16))
                .axis_desc_style((FONT, 18))
                .light_line_style(BLACK.mix(0.05))
                .draw()?;
            chart.draw_series(LineSeries::new(
                [(0.0, 1.0), (end, 1.0)],
                BLACK.stroke_width(2),
            ))?;
            let series = normalised(tr);
            let mut moved: Vec<(usize, f64)> = (0..N_ADAPTIVE)
                .map(|i| {
                    let last = tr.estimates.last().map_or(tr.prior[i], |e| e[i]);
                    (i, ((last - tr.prior[i]) / tr.truth[i]).abs())
                })
                .collect();
            moved.sort_by(|a, b| b.1.total_cmp(&a.1));
            // The coefficients, the six that moved most labelled, then the input gains (black,
            // all labelled).
            let order = moved
                .iter()
                .enumerate()
                .map(|(rank, &(i, _))| (i, rank < 6))
                .chain((N_ADAPTIVE..series.len()).map(|i| (i, true)));
            for (i, labelled) in order {
                let (name, values) = &series[i];
                let gain = i >= N_ADAPTIVE;
                let color = if gain {
                    [BLACK, RGBColor(120, 120, 120), RGBColor(204, 121, 167)][i - N_ADAPTIVE]
                } else {
                    group_color(name)
                };
                let pts: Vec<(f64, f64)> = values
                    .iter()
                    .map(|&(t, v)| (t, v.clamp(0.0, 2.6)))
                    .collect();
                let last = *pts.last().unwrap_or(&(0.0, 1.0));
                chart.draw_series(LineSeries::new(
                    pts,
                    color
                        .mix(if labelled { 1.0 } else { 0.45 })
                        .stroke_width(if gain {
                            4
                        } else if labelled {
                            3
                        } else {
                            1
                        }),
                ))?;
                if labelled {
                    chart.draw_series(std::iter::once(Text::new(
                        name.to_string(),
                        (last.0 + end * 0.005, last.1),
                        (FONT, 15).into_font().color(&color),
                    )))?;
                }
            }
        }
        root.present()?;
        Ok(())
    };
    draw().map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(path.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The figure's data is what the controller reported: at a time of the trace, the
    /// estimates and input gains of a controller flown independently over the same scenario up
    /// to that time, and what it draws is each over its truth.
    #[test]
    fn the_excitation_figure_draws_what_the_controller_reported() {
        let experiment = crate::scenarios(12.0)
            .into_iter()
            .find(|s| s.name == "e5_excitation_combined")
            .expect("the case exists");
        let scenario = experiment.case(Law::Adaptive).scenario;
        let tr = trace_scenario("test", &scenario).unwrap();
        assert_eq!(tr.times.len(), 13);
        let k = 10;
        assert_eq!(tr.times[k], 10.0);
        // The same mission flown to 10 s by hand (the scenario's plant, actuators and
        // controller), its controller read at the end.
        let mut short = scenario.clone();
        short.duration = tr.times[k];
        let mut c = Controller::new(
            short.controller_params(),
            &VehicleParams::remus100(),
            short.trajectory().unwrap(),
        )
        .unwrap();
        let log = control::mission::run_with_actuators(
            &Vehicle::new(short.plant_params().unwrap()).unwrap(),
            &model::actuators::Actuators::new(short.actuators).unwrap(),
            &mut c,
            &short.mission_config(),
            None,
            &short.current_over_time(),
        );
        assert!(log.failure.is_none());
        assert_eq!(tr.estimates[k], *c.estimates());
        let gains = c.hold().expect("law 4").gains.gain;
        assert_eq!(tr.gains[k], gains);
        // Law 4 has learnt something by then (so the comparison is not of two priors).
        assert_ne!(tr.estimates[k], tr.prior);
        assert_ne!(gains, [1.0; 3]);
        // The plant's fins are half as effective as the controller's model.
        let truth = tr.gain_truth.expect("E5 traces have gain truths");
        assert_eq!((truth[1], truth[2]), (0.5, 0.5));
        let series = normalised(&tr);
        assert_eq!(series.len(), N_ADAPTIVE + 3);
        for (i, (name, values)) in series.iter().enumerate() {
            let expected = if i < N_ADAPTIVE {
                assert_eq!(*name, ADAPTIVE_COEFFICIENTS[i]);
                tr.estimates[k][i] / tr.truth[i]
            } else {
                gains[i - N_ADAPTIVE] / truth[i - N_ADAPTIVE]
            };
            assert_eq!(values[k], (10.0, expected), "{name}");
        }
    }
}
