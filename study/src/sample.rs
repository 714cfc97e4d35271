//! The sample table: every run of a study, drawn deterministically from the master seed, and
//! its CSV form (`samples.csv`), which every engine reads.
//!
//! # Determinism
//! Case `c` draws from its own ChaCha8 stream (`seed_from_u64(seed)`, stream `c`), so a case's
//! values depend only on the seed, the case number and the study's perturbation/current/noise
//! settings, not on how many cases there are: a 10,000-case study starts with the cases of the
//! 1,000-case one. Within a case the draws come in a fixed order: each perturbation entry (in
//! file order: the independent coefficients, then the groups), the current (speed, direction),
//! the noise (scale, seed).
//!
//! # Drawing a relative error
//! Each entry (an independent coefficient, or a group of `n` members with correlation `ρ`)
//! draws standard normals `z₀` (common) and `zᵢ` (own) and forms `yᵢ = √ρ z₀ + √(1−ρ) zᵢ`, so
//! `corr(yᵢ, yⱼ) = ρ`. Normal: `ε = relative · yᵢ`, the whole entry redrawn while any `|yᵢ|`
//! exceeds `truncate`. Uniform: `ε = relative · (2Φ(yᵢ) − 1)`, a Gaussian copula (exactly
//! uniform in `[−relative, relative]`; `ρ` is the correlation of the underlying normals, the
//! rank correlation is `(6/π) asin(ρ/2)`). The plant coefficient is `nominal · (1 + ε)`.

use std::path::Path;

use control::mission::{default_trajectory, MissionConfig, SensorNoise};
use control::{ErrorPattern, Law};
use model::physics::STATE_NAMES;
use model::sensors::SensorConfig;
use model::{VehicleParams, N_PARAMETERS, PARAMETERS};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use scenario::Scenario;

use crate::spec::{
    parse_law, structure_actuator_ranges, Distribution, Plan, ScenarioName, StudyError, STEP,
};
use model::actuators::{ActuatorParams, PropellerModel};

/// One run: a case flown by one controller. Everything an engine needs is here.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// Row number, `case × controllers + controller index`.
    pub run: usize,
    pub case: usize,
    pub law: Law,
    /// Mission length (s).
    pub duration: f64,
    /// Communication step (s).
    pub step: f64,
    pub metrics_from: f64,
    /// Lost-path threshold on the 3D error (m).
    pub lost_path: f64,
    /// Current NED (m/s).
    pub current: [f64; 3],
    pub current_speed: f64,
    pub current_toward_deg: f64,
    /// The noise multiplier drawn (0 = none) and the σ it gives (attitude in rad, rate in
    /// rad/s), with the noise seed.
    pub noise_scale: f64,
    pub noise: SensorNoise,
    /// Start state: at the first waypoint, drifting with the current.
    pub initial_state: [f64; 12],
    /// Perturbed plant coefficients: (index into [`PARAMETERS`], plant value).
    pub plant: Vec<(usize, f64)>,
    /// Error ε of the controller's own model and its pattern (the CSV's integer: 0 uniform,
    /// n ≥ 1 mixed signs of seed n).
    pub model_error: f64,
    pub model_error_pattern: ErrorPattern,
    /// The plant's actuator options (`[structure]`; default: none).
    pub actuators: ActuatorParams,
    /// The controller's thrust limit (N).
    pub max_thrust: f64,
    /// The mission flown (the study's `scenario`). With `mss_remus100` the current is a profile
    /// starting at `current` (`current_speed` towards `current_toward_deg`).
    pub scenario_name: ScenarioName,
}

impl Run {
    /// The sensor noise to inject, if any.
    pub fn sensor_noise(&self) -> Option<SensorNoise> {
        (self.noise_scale > 0.0).then_some(self.noise)
    }

    /// The plant's full parameter set (validated).
    pub fn plant_params(&self) -> Result<VehicleParams, String> {
        self.scenario()
            .plant_params()
            .map_err(|e| format!("run {}: {e}", self.run))
    }

    /// What the run flies, as every engine takes it (the Rust loop, the FMUs in the runner,
    /// and — through `scenarios.jsonl` — the Python engine).
    pub fn scenario(&self) -> Scenario {
        let base = match self.scenario_name {
            ScenarioName::Paper => Scenario::paper(),
            ScenarioName::MssRemus100 => Scenario {
                current_profile: Some(scenario::mss::current_profile_from(
                    self.current_speed,
                    self.current_toward_deg,
                )),
                ..Scenario::mss_remus100()
            },
        };
        Scenario {
            duration: self.duration,
            step: self.step,
            initial_state: self.initial_state,
            current: self.current,
            plant: self
                .plant
                .iter()
                .map(|&(i, v)| (PARAMETERS[i].name, v))
                .collect(),
            law: self.law,
            model_error: self.model_error,
            model_error_pattern: self.model_error_pattern,
            sensors: self.sensor_noise().map(SensorConfig::from_noise),
            actuators: self.actuators,
            max_thrust: self.max_thrust,
            // The plant unit's default internal RK4 step, the scenario's mission and current
            // profile.
            ..base
        }
    }
}

/// Every run of a study.
#[derive(Debug, Clone, PartialEq)]
pub struct SampleTable {
    /// Names of the perturbed coefficients, in column order (the `[structure]` factors'
    /// members after the perturbed ones).
    pub coefficients: Vec<&'static str>,
    /// Whether the study has a `[structure]` section: then the [`STRUCTURE_COLUMNS`] follow the
    /// coefficients.
    pub structure: bool,
    /// Whether the study names a `scenario` other than the paper's: then the last column is
    /// [`SCENARIO_COLUMN`].
    pub scenario_column: bool,
    pub runs: Vec<Run>,
}

/// The `[structure]` columns of `samples.csv` after the `plant.<name>` ones: the plant unit's
/// actuator options and the controllers' `max_thrust`.
pub const STRUCTURE_COLUMNS: [&str; 6] = [
    "structure.fin_time_constant",
    "structure.fin_rate_limit",
    "structure.thruster_time_constant",
    "structure.propeller_kj",
    "structure.propeller_model",
    "structure.max_thrust",
];

impl Run {
    /// The values of [`STRUCTURE_COLUMNS`].
    fn structure_values(&self) -> [f64; 6] {
        let a = &self.actuators;
        [
            a.fin_time_constant,
            a.fin_rate_limit,
            a.thruster_time_constant,
            a.propeller_kj,
            f64::from(a.propeller_model.to_integer()),
            self.max_thrust,
        ]
    }
}

/// The last column of `samples.csv` when the study flies another mission than the paper's: the
/// scenario's name (`mss_remus100`).
pub const SCENARIO_COLUMN: &str = "scenario";

/// Box–Muller on the case stream (1 − U keeps the logarithm finite).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.gen::<f64>();
    let u2: f64 = rng.gen::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn phi(y: f64) -> f64 {
    0.5 * libm::erfc(-y / std::f64::consts::SQRT_2)
}

/// The relative errors of one entry's members.
fn draw_entry(rng: &mut ChaCha8Rng, e: &crate::spec::Entry, truncate: f64) -> Vec<f64> {
    let (a, b) = (e.correlation.sqrt(), (1.0 - e.correlation).sqrt());
    loop {
        let z0 = normal(rng);
        let y: Vec<f64> = (0..e.members).map(|_| a * z0 + b * normal(rng)).collect();
        match e.distribution {
            Distribution::Normal => {
                if y.iter().all(|v| v.abs() <= truncate) {
                    return y.iter().map(|v| e.relative * v).collect();
                }
            }
            Distribution::Uniform => {
                return y
                    .iter()
                    .map(|&v| e.relative * (2.0 * phi(v) - 1.0))
                    .collect();
            }
        }
    }
}

/// Draws the sample table of a plan (all cases).
pub fn generate(plan: &Plan) -> Result<SampleTable, StudyError> {
    generate_cases(plan, plan.study.cases)
}

/// Draws the first `cases` cases of a plan.
pub fn generate_cases(plan: &Plan, cases: usize) -> Result<SampleTable, StudyError> {
    let s = &plan.study;
    let traj = default_trajectory();
    let base = MissionConfig::for_trajectory(&traj);
    let mut runs = Vec::with_capacity(cases * plan.laws.len());
    for case in 0..cases {
        let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
        rng.set_stream(case as u64);
        let draws: Vec<Vec<f64>> = plan
            .entries
            .iter()
            .map(|e| draw_entry(&mut rng, e, plan.truncate))
            .collect();
        let mut plant: Vec<(usize, f64)> = plan
            .coefficients
            .iter()
            .map(|c| (c.index, c.nominal * (1.0 + draws[c.entry][c.member])))
            .collect();
        let (mut speed, mut toward) = match s.scenario {
            ScenarioName::Paper => (0.0, 0.0),
            ScenarioName::MssRemus100 => (
                scenario::mss::CURRENT_SPEED.0,
                scenario::mss::CURRENT_DIRECTION_DEG.0,
            ),
        };
        if let Some(c) = &s.current {
            let (a, b) = c.speed.bounds();
            speed = a + (b - a) * rng.gen::<f64>();
            let (a, b) = c.toward_deg.bounds();
            toward = a + (b - a) * rng.gen::<f64>();
        }
        let current = match s.scenario {
            ScenarioName::Paper => {
                let th = toward.to_radians();
                [speed * th.cos(), speed * th.sin(), 0.0]
            }
            ScenarioName::MssRemus100 => scenario::mss::current_profile_from(speed, toward).at(0.0),
        };
        let (mut scale, mut noise) = (
            0.0,
            SensorNoise {
                position: 0.0,
                attitude: 0.0,
                velocity: 0.0,
                rate: 0.0,
                seed: 0,
            },
        );
        if let Some(n) = &s.noise {
            let k = ((rng.gen::<f64>() * n.scales.len() as f64) as usize).min(n.scales.len() - 1);
            scale = n.scales[k];
            noise = SensorNoise {
                position: scale * n.position,
                attitude: scale * n.attitude_deg.to_radians(),
                velocity: scale * n.velocity,
                rate: scale * n.rate_deg.to_radians(),
                seed: rng.next_u64(),
            };
        }
        let mut actuators = ActuatorParams::default();
        let mut max_thrust = Scenario::paper().max_thrust;
        if let Some(st) = &s.structure {
            let mut uniform = |(a, b): (f64, f64)| a + (b - a) * rng.gen::<f64>();
            for f in &plan.factors {
                let k = uniform(f.range);
                plant.extend(f.members.iter().map(|&(i, nominal)| (i, k * nominal)));
            }
            let mut drawn = [0.0; 4];
            for (v, (_, range)) in drawn.iter_mut().zip(structure_actuator_ranges(st)) {
                *v = range.map_or(f64::NAN, |r| uniform(r.bounds()));
            }
            let keep = |v: f64, default: f64| if v.is_nan() { default } else { v };
            actuators.fin_time_constant = keep(drawn[0], actuators.fin_time_constant);
            actuators.fin_rate_limit = keep(drawn[1], actuators.fin_rate_limit);
            actuators.thruster_time_constant = keep(drawn[2], actuators.thruster_time_constant);
            actuators.propeller_kj = keep(drawn[3], actuators.propeller_kj);
            actuators.propeller_model =
                PropellerModel::from_integer(st.propeller_model).unwrap_or_default();
            max_thrust = st.max_thrust.unwrap_or(max_thrust);
        }
        let initial_state = match s.scenario {
            ScenarioName::Paper => base.with_current(current).initial_state,
            ScenarioName::MssRemus100 => scenario::mss::initial_state(),
        };
        let (model_error, model_error_pattern) = match &s.controller_model {
            Some(c) => c.resolve()?,
            None => (0.0, ErrorPattern::Uniform),
        };
        for (li, &law) in plan.laws.iter().enumerate() {
            let run = Run {
                run: case * plan.laws.len() + li,
                case,
                law,
                duration: s.duration,
                step: STEP,
                metrics_from: s.metrics_from,
                lost_path: s.lost_path,
                current,
                current_speed: speed,
                current_toward_deg: toward,
                noise_scale: scale,
                noise,
                initial_state,
                plant: plant.clone(),
                model_error,
                model_error_pattern,
                actuators,
                max_thrust,
                scenario_name: s.scenario,
            };
            if li == 0 {
                run.plant_params().map_err(|e| {
                    StudyError::new(
                        "perturbation",
                        format!(
                            "case {case} draws an invalid plant ({e}); use smaller errors or a \
                             tighter truncate"
                        ),
                    )
                })?;
            }
            runs.push(run);
        }
    }
    Ok(SampleTable {
        coefficients: plan
            .coefficients
            .iter()
            .map(|c| c.name)
            .chain(
                plan.factors
                    .iter()
                    .flat_map(|f| f.members.iter().map(|&(i, _)| PARAMETERS[i].name)),
            )
            .collect(),
        structure: s.structure.is_some(),
        scenario_column: s.scenario != ScenarioName::Paper,
        runs,
    })
}

/// The scenarios of a sample table, beside its `samples.csv` ([`SampleTable::scenarios_jsonl`]).
pub const SCENARIOS_FILE: &str = "scenarios.jsonl";

/// The fixed columns of `samples.csv`, before `x0…r0` and the `plant.<name>` columns.
pub const FIXED_COLUMNS: [&str; 20] = [
    "run",
    "case",
    "law",
    "duration",
    "step",
    "metrics_from",
    "lost_path",
    "current_north",
    "current_east",
    "current_down",
    "current_speed",
    "current_toward_deg",
    "noise_scale",
    "noise_position",
    "noise_attitude",
    "noise_velocity",
    "noise_rate",
    "noise_seed",
    "model_error",
    "model_error_pattern",
];

impl SampleTable {
    /// The CSV header.
    pub fn header(&self) -> Vec<String> {
        FIXED_COLUMNS
            .iter()
            .map(|s| s.to_string())
            .chain(STATE_NAMES.iter().map(|n| format!("{n}0")))
            .chain(self.coefficients.iter().map(|n| format!("plant.{n}")))
            .chain(
                STRUCTURE_COLUMNS
                    .iter()
                    .filter(|_| self.structure)
                    .map(|c| c.to_string()),
            )
            .chain(
                std::iter::once(SCENARIO_COLUMN)
                    .filter(|_| self.scenario_column)
                    .map(str::to_owned),
            )
            .collect()
    }

    /// `samples.csv`: one row per run. Numbers are written in Rust's shortest round-trip form,
    /// so reading them back (in any language) gives the same `f64`.
    pub fn to_csv(&self) -> String {
        let mut out = crate::metrics::csv_record(self.header());
        for r in &self.runs {
            let n = &r.noise;
            let mut fields = vec![
                r.run.to_string(),
                r.case.to_string(),
                r.law.short_name().to_owned(),
                r.duration.to_string(),
                r.step.to_string(),
                r.metrics_from.to_string(),
                r.lost_path.to_string(),
                r.current[0].to_string(),
                r.current[1].to_string(),
                r.current[2].to_string(),
                r.current_speed.to_string(),
                r.current_toward_deg.to_string(),
                r.noise_scale.to_string(),
                n.position.to_string(),
                n.attitude.to_string(),
                n.velocity.to_string(),
                n.rate.to_string(),
                n.seed.to_string(),
                r.model_error.to_string(),
                r.model_error_pattern.to_integer().to_string(),
            ];
            fields.extend(r.initial_state.iter().map(f64::to_string));
            fields.extend(r.plant.iter().map(|(_, v)| v.to_string()));
            if self.structure {
                fields.extend(r.structure_values().iter().map(f64::to_string));
            }
            if self.scenario_column {
                fields.push(r.scenario_name.as_str().to_owned());
            }
            out.push_str(&crate::metrics::csv_record(fields));
        }
        out
    }

    pub fn write(&self, path: &Path) -> Result<(), String> {
        std::fs::write(path, self.to_csv()).map_err(|e| format!("write {}: {e}", path.display()))
    }

    /// [`SCENARIOS_FILE`]: one JSON object per line and run, `{"run": n, "duration", "step",
    /// "units": {unit: {variable: value}}}` ([`scenario::Scenario::to_json`]): what the Python
    /// engine sets on the units, so that it needs no mapping of its own from the table's columns
    /// to the units' variables.
    pub fn scenarios_jsonl(&self) -> String {
        let mut out = String::new();
        for r in &self.runs {
            let mut v = r.scenario().to_json();
            v["run"] = serde_json::Value::from(r.run);
            out.push_str(&v.to_string());
            out.push('\n');
        }
        out
    }

    /// Reads a `samples.csv` written by [`SampleTable::to_csv`].
    pub fn from_csv(text: &str) -> Result<Self, String> {
        let records = crate::metrics::csv_records(text)?;
        let mut lines = records.iter();
        let header: Vec<&str> = lines
            .next()
            .ok_or("empty samples file")?
            .iter()
            .map(String::as_str)
            .collect();
        let n_fixed = FIXED_COLUMNS.len();
        if header.len() < n_fixed + 12 || header[..n_fixed] != FIXED_COLUMNS {
            return Err(format!(
                "not a samples table: the header must start with {}",
                FIXED_COLUMNS.join(",")
            ));
        }
        let mut coefficients = Vec::new();
        let mut indices = Vec::new();
        let scenario_column = header.last() == Some(&SCENARIO_COLUMN);
        let n_columns = header.len() - usize::from(scenario_column);
        let structure = header[..n_columns].ends_with(&STRUCTURE_COLUMNS);
        if header.len() < n_fixed + 12 + usize::from(scenario_column) {
            return Err(format!(
                "not a samples table: the columns x0…r0 must follow {}",
                FIXED_COLUMNS.join(",")
            ));
        }
        let n_plant = n_columns
            - n_fixed
            - 12
            - if structure {
                STRUCTURE_COLUMNS.len()
            } else {
                0
            };
        for h in &header[n_fixed + 12..n_fixed + 12 + n_plant] {
            let name = h
                .strip_prefix("plant.")
                .ok_or_else(|| format!("column `{h}` is not `plant.<coefficient>`"))?;
            let i = PARAMETERS
                .iter()
                .position(|p| p.name == name)
                .ok_or_else(|| format!("column `{h}`: no plant coefficient `{name}`"))?;
            coefficients.push(PARAMETERS[i].name);
            indices.push(i);
        }
        let mut runs = Vec::new();
        for (ln, record) in lines.enumerate() {
            if record.iter().all(|field| field.trim().is_empty()) {
                continue;
            }
            let f: Vec<&str> = record.iter().map(String::as_str).collect();
            let at = |k: usize| format!("samples line {}: column `{}`", ln + 2, header[k]);
            if f.len() != header.len() {
                return Err(format!(
                    "samples line {}: {} fields, the header has {}",
                    ln + 2,
                    f.len(),
                    header.len()
                ));
            }
            let num = |k: usize| -> Result<f64, String> {
                f[k].parse::<f64>().map_err(|e| format!("{}: {e}", at(k)))
            };
            let int = |k: usize| -> Result<u64, String> {
                f[k].parse::<u64>().map_err(|e| format!("{}: {e}", at(k)))
            };
            let law = parse_law(f[2]).ok_or_else(|| format!("{}: unknown law", at(2)))?;
            let initial_state: [f64; 12] = {
                let mut s = [0.0; 12];
                for (i, v) in s.iter_mut().enumerate() {
                    *v = num(n_fixed + i)?;
                }
                s
            };
            let plant = indices
                .iter()
                .enumerate()
                .map(|(j, &i)| Ok((i, num(n_fixed + 12 + j)?)))
                .collect::<Result<Vec<_>, String>>()?;
            let (mut actuators, mut max_thrust) =
                (ActuatorParams::default(), Scenario::paper().max_thrust);
            if structure {
                let k = n_fixed + 12 + n_plant;
                actuators.fin_time_constant = num(k)?;
                actuators.fin_rate_limit = num(k + 1)?;
                actuators.thruster_time_constant = num(k + 2)?;
                actuators.propeller_kj = num(k + 3)?;
                actuators.propeller_model = f[k + 4]
                    .parse::<i32>()
                    .ok()
                    .and_then(PropellerModel::from_integer)
                    .ok_or_else(|| format!("{}: not a propeller model (0, 1, 2)", at(k + 4)))?;
                max_thrust = num(k + 5)?;
            }
            let scenario_name = if scenario_column {
                let k = header.len() - 1;
                ScenarioName::parse(f[k]).ok_or_else(|| {
                    format!(
                        "{}: `{}` is not a scenario (paper, mss_remus100)",
                        at(k),
                        f[k]
                    )
                })?
            } else {
                ScenarioName::Paper
            };
            runs.push(Run {
                run: int(0)? as usize,
                case: int(1)? as usize,
                law,
                duration: num(3)?,
                step: num(4)?,
                metrics_from: num(5)?,
                lost_path: num(6)?,
                current: [num(7)?, num(8)?, num(9)?],
                current_speed: num(10)?,
                current_toward_deg: num(11)?,
                noise_scale: num(12)?,
                noise: SensorNoise {
                    position: num(13)?,
                    attitude: num(14)?,
                    velocity: num(15)?,
                    rate: num(16)?,
                    seed: int(17)?,
                },
                initial_state,
                plant,
                model_error: num(18)?,
                model_error_pattern: f[19]
                    .parse::<i32>()
                    .ok()
                    .and_then(ErrorPattern::from_integer)
                    .ok_or_else(|| {
                        format!(
                            "{}: `{}` is not a pattern (0 uniform, n >= 1 mixed seed)",
                            at(19),
                            f[19]
                        )
                    })?,
                actuators,
                max_thrust,
                scenario_name,
            });
        }
        Ok(Self {
            coefficients,
            structure,
            scenario_column,
            runs,
        })
    }

    pub fn read(path: &Path) -> Result<Self, String> {
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("read {}: {e}", path.display()))?;
        Self::from_csv(&text).map_err(|e| format!("{}: {e}", path.display()))
    }
}

const _: () = assert!(N_PARAMETERS == PARAMETERS.len());
