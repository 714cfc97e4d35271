//! The study file: what is varied, how, and what is flown (see the crate docs for the format).
//!
//! [`Study::from_toml_str`] parses with unknown fields rejected, then [`Study::validate`] checks
//! every value and names the offending field (`perturbation.group[1].correlation: …`).

use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use control::{ErrorPattern, Law};
use model::vehicle::REMUS100_VALUES;
use model::PARAMETERS;
use serde::Deserialize;

/// The communication step of every run (s): the FMUs' default experiment step.
pub const STEP: f64 = 0.02;

/// A study file, as written (validated by [`Study::validate`]).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Study {
    /// Short name (used in titles).
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Number of sampled cases; each is flown by every controller, so the table has
    /// `cases × controllers.len()` runs.
    pub cases: usize,
    /// Master seed of the sample table.
    pub seed: u64,
    /// Mission length (s), a whole number of 0.02 s steps.
    pub duration: f64,
    /// Controllers to compare, by [`Law::short_name`] (`"AC"`, `"PID"`, …) or number.
    pub controllers: Vec<String>,
    /// Metrics are taken from this time on (s); default 50 (the acceleration ramp).
    #[serde(default = "default_metrics_from")]
    pub metrics_from: f64,
    /// A run whose 3D position error exceeds this after `metrics_from` has lost the path (m).
    #[serde(default = "default_lost_path")]
    pub lost_path: f64,
    #[serde(default)]
    pub perturbation: Option<Perturbation>,
    #[serde(default)]
    pub current: Option<CurrentSpec>,
    #[serde(default)]
    pub noise: Option<NoiseSpec>,
    /// Error of the controllers' own model (default: exact), the same for every run.
    #[serde(default)]
    pub controller_model: Option<ControllerModelSpec>,
    /// Structural plant changes (coefficient factors, actuator options), drawn per case.
    #[serde(default)]
    pub structure: Option<StructureSpec>,
    /// The mission every run flies (default `"paper"`, the paper's; `"mss_remus100"`: E6).
    #[serde(default)]
    pub scenario: ScenarioName,
}

/// `scenario = "…"`: the mission a study's runs fly, each a [`scenario::Scenario`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
pub enum ScenarioName {
    /// [`scenario::Scenario::paper`]: the paper's mission (the default trajectory from rest),
    /// in a constant current (`[current]`).
    #[default]
    #[serde(rename = "paper")]
    Paper,
    /// [`scenario::Scenario::mss_remus100`], E6: MSS's waypoints, start state and time-varying
    /// current. `[current]` then draws the profile's starting speed and direction: the current
    /// turns 10° further and grows by the profile's factor 1.3 as MSS's does
    /// ([`scenario::mss::current_profile_from`]); without `[current]` it is MSS's own.
    #[serde(rename = "mss_remus100")]
    MssRemus100,
}

impl ScenarioName {
    /// The name in study files and in `samples.csv`.
    pub fn as_str(self) -> &'static str {
        match self {
            ScenarioName::Paper => "paper",
            ScenarioName::MssRemus100 => "mss_remus100",
        }
    }

    pub fn parse(name: &str) -> Option<Self> {
        [ScenarioName::Paper, ScenarioName::MssRemus100]
            .into_iter()
            .find(|s| s.as_str() == name)
    }

    /// How much the current grows over the mission: its largest speed over its starting one.
    pub fn current_growth(self) -> f64 {
        match self {
            ScenarioName::Paper => 1.0,
            ScenarioName::MssRemus100 => scenario::mss::CURRENT_GROWTH,
        }
    }
}

/// `[structure]`: a plant the controller was not derived from, drawn once per case. Every range
/// is a number (fixed) or `[low, high]` (uniform); the draws come after the perturbation,
/// current and noise draws (so adding the section changes none of those), in this order: the
/// `factors` in name order, then `fin_time_constant`, `fin_rate_limit`,
/// `thruster_time_constant`, `propeller_kj`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StructureSpec {
    /// A coefficient or a set ([`SETS`]) → the factor range: every member is multiplied by the
    /// same factor (`control = [0.5, 1.5]`: one fin effectiveness for all four fin terms). A
    /// coefficient may not also be in `[perturbation]`.
    #[serde(default)]
    pub factors: std::collections::BTreeMap<String, Range>,
    /// Fin servo lag (s), see `model::actuators`.
    pub fin_time_constant: Option<Range>,
    /// Fin rate limit (rad/s; 0 none).
    pub fin_rate_limit: Option<Range>,
    /// Thruster lag (s).
    pub thruster_time_constant: Option<Range>,
    /// Slope of the propeller map's `K_T(J)` (dimensionless); used with `propeller_model` 1.
    pub propeller_kj: Option<Range>,
    /// The plant's `propeller_model` (0 none, 1 the map driven by the thrust command; default 0).
    #[serde(default)]
    pub propeller_model: i32,
    /// The controllers' `max_thrust` (N; default the controller's).
    pub max_thrust: Option<f64>,
}

/// The actuator knobs of `[structure]`, in draw order: (field name = the plant unit's
/// parameter, its range).
pub fn structure_actuator_ranges(s: &StructureSpec) -> [(&'static str, Option<Range>); 4] {
    [
        ("fin_time_constant", s.fin_time_constant),
        ("fin_rate_limit", s.fin_rate_limit),
        ("thruster_time_constant", s.thruster_time_constant),
        ("propeller_kj", s.propeller_kj),
    ]
}

/// `[controller_model]`: the relative error ε of the hydrodynamic coefficients of the
/// controllers' model (`control::perturbed_model`), and its pattern: `"uniform"` (all
/// `× (1 + ε)`) or a seed `n ≥ 1` (each `× (1 ± ε)`, signs from the seed).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerModelSpec {
    pub error: f64,
    #[serde(default)]
    pub pattern: PatternSpec,
}

/// `"uniform"` or a seed.
#[derive(Debug, Clone, PartialEq, Deserialize, Default)]
#[serde(untagged)]
pub enum PatternSpec {
    #[default]
    Uniform,
    Name(String),
    Seed(i64),
}

impl ControllerModelSpec {
    /// `(ε, its pattern)`, validated.
    pub fn resolve(&self) -> Result<(f64, ErrorPattern), StudyError> {
        let e = finite("controller_model.error", self.error)?;
        let pattern = match &self.pattern {
            PatternSpec::Uniform => 0,
            PatternSpec::Name(n) if n == "uniform" => 0,
            PatternSpec::Name(n) => {
                return Err(StudyError::new(
                    "controller_model.pattern",
                    format!("`{n}`: use \"uniform\" or a seed (an integer >= 1)"),
                ))
            }
            PatternSpec::Seed(n) if (1..=i64::from(i32::MAX)).contains(n) => *n as i32,
            PatternSpec::Seed(n) => {
                return Err(StudyError::new(
                    "controller_model.pattern",
                    format!("seed {n} must be in 1..={}", i32::MAX),
                ))
            }
        };
        let limit_ok = if pattern == 0 {
            e > -0.9 && e < 10.0
        } else {
            e.abs() < 0.9
        };
        if !limit_ok {
            return Err(StudyError::new(
                "controller_model.error",
                format!("{e}: uniform needs (-0.9, 10), mixed signs (-0.9, 0.9)"),
            ));
        }
        let pattern = ErrorPattern::from_integer(pattern)
            .ok_or_else(|| StudyError::new("controller_model.pattern", "not a pattern"))?;
        Ok((e, pattern))
    }
}

fn default_metrics_from() -> f64 {
    50.0
}

fn default_lost_path() -> f64 {
    10.0
}

/// How a relative error is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    /// Uniform in `[-relative, +relative]`.
    Uniform,
    /// Normal with standard deviation `relative`, redrawn beyond `truncate` σ.
    Normal,
}

impl fmt::Display for Distribution {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Distribution::Uniform => "uniform",
            Distribution::Normal => "normal",
        })
    }
}

/// Plant coefficient perturbations. The plant's value is `nominal × (1 + ε)`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Perturbation {
    /// Default distribution of every entry.
    #[serde(default = "default_distribution")]
    pub distribution: Distribution,
    /// Default relative size: the half-width (uniform) or σ (normal).
    pub relative: f64,
    /// Normal only: draws beyond `truncate` σ are redrawn (default 3).
    #[serde(default = "default_truncate")]
    pub truncate: f64,
    /// Coefficients perturbed independently of each other (names or sets, see [`SETS`]).
    #[serde(default)]
    pub independent: Vec<String>,
    /// Correlated groups.
    #[serde(default, rename = "group")]
    pub groups: Vec<Group>,
}

fn default_distribution() -> Distribution {
    Distribution::Uniform
}

fn default_truncate() -> f64 {
    3.0
}

/// Coefficients whose relative errors are correlated.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    pub name: String,
    /// Names or sets, see [`SETS`].
    pub coefficients: Vec<String>,
    /// Correlation of the underlying standard normals, in `[0, 1]` (1: one common error).
    pub correlation: f64,
    pub distribution: Option<Distribution>,
    pub relative: Option<f64>,
}

/// A value range: a number (fixed) or `[low, high]` (uniform).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(untagged)]
pub enum Range {
    Fixed(f64),
    Uniform([f64; 2]),
}

impl Range {
    pub fn bounds(&self) -> (f64, f64) {
        match *self {
            Range::Fixed(v) => (v, v),
            Range::Uniform([a, b]) => (a, b),
        }
    }
}

/// A constant ocean current per case.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentSpec {
    /// Speed (m/s).
    pub speed: Range,
    /// Direction the water flows toward, clockwise from north (deg). Default `[0, 360]`.
    #[serde(default = "default_direction")]
    pub toward_deg: Range,
}

fn default_direction() -> Range {
    Range::Uniform([0.0, 360.0])
}

/// Sensor noise on the state the controller sees (every engine: the FMU engines put the sensor
/// unit between plant and controller).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Each case draws one of these multipliers of the σ below (equally likely); 0 = no noise.
    pub scales: Vec<f64>,
    /// σ at scale 1: position (m).
    pub position: f64,
    /// σ at scale 1: Euler angles (deg).
    pub attitude_deg: f64,
    /// σ at scale 1: linear velocity (m/s).
    pub velocity: f64,
    /// σ at scale 1: angular rate (deg/s).
    pub rate_deg: f64,
}

/// Named coefficient sets usable in `independent` and `coefficients` (the vehicle's own
/// groups, [`model::vehicle::COEFFICIENT_SETS`]).
pub const SETS: &[(&str, &[&str])] = model::vehicle::COEFFICIENT_SETS;

/// Coefficients that are one physical quantity (the added-mass matrix is symmetric): perturbing
/// one perturbs the other by the same factor.
pub const TIED: &[(&str, &str)] = model::vehicle::TIED_COEFFICIENTS;

/// A bad study file. The message names the field.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyError {
    /// Dotted path of the field (`perturbation.group[0].correlation`), or `file`.
    pub field: String,
    pub message: String,
}

impl StudyError {
    pub fn new(field: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            message: message.into(),
        }
    }
}

impl fmt::Display for StudyError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

impl std::error::Error for StudyError {}

/// A perturbed coefficient after expansion: which draw it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficient {
    /// Index into [`PARAMETERS`].
    pub index: usize,
    pub name: &'static str,
    pub nominal: f64,
    /// Index of the entry (independent coefficient or group) whose draw it uses.
    pub entry: usize,
    /// Position of its draw among the entry's members (a tied partner shares it).
    pub member: usize,
}

/// One source of randomness: an independent coefficient (one member) or a group.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// `independent` or the group's name.
    pub name: String,
    pub distribution: Distribution,
    pub relative: f64,
    pub correlation: f64,
    /// Number of own draws (members).
    pub members: usize,
}

/// The validated, expanded form of a [`Study`]: what the sampler needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    pub study: Study,
    pub laws: Vec<Law>,
    pub truncate: f64,
    pub entries: Vec<Entry>,
    /// Perturbed coefficients in [`PARAMETERS`] order (tied partners included).
    pub coefficients: Vec<Coefficient>,
    /// `[structure]` factors, in name order: (the name, its members as (index into
    /// [`PARAMETERS`], nominal value), the factor range).
    pub factors: Vec<Factor>,
}

/// One `[structure]` factor: every member times the same drawn factor.
#[derive(Debug, Clone, PartialEq)]
pub struct Factor {
    pub name: String,
    pub members: Vec<(usize, f64)>,
    pub range: (f64, f64),
}

fn check_range(field: &str, r: Range, low_limit: f64) -> Result<(f64, f64), StudyError> {
    let (a, b) = r.bounds();
    if finite(field, a)? > finite(field, b)? || a < low_limit {
        return Err(StudyError::new(
            field,
            format!("needs low <= high and low >= {low_limit}, got [{a}, {b}]"),
        ));
    }
    Ok((a, b))
}

fn expand_structure(
    st: &StructureSpec,
    perturbed: &[Coefficient],
) -> Result<Vec<Factor>, StudyError> {
    let mut factors = Vec::new();
    let mut seen: Vec<usize> = Vec::new();
    for (name, range) in &st.factors {
        let field = format!("structure.factors.{name}");
        let range = check_range(&field, *range, f64::MIN_POSITIVE)?;
        let mut members = Vec::new();
        for member in expand(&field, std::slice::from_ref(name))? {
            let mut names = vec![member];
            if let Some(&(_, partner)) = TIED.iter().find(|(a, _)| *a == member) {
                names.push(partner);
            }
            for n in names {
                let i = model::vehicle::parameter_index(n)
                    .ok_or_else(|| StudyError::new(&field, format!("no coefficient `{n}`")))?;
                if perturbed.iter().any(|c| c.index == i) || seen.contains(&i) {
                    return Err(StudyError::new(
                        &field,
                        format!("`{n}` is changed twice (in [perturbation] or another factor)"),
                    ));
                }
                seen.push(i);
                members.push((i, REMUS100_VALUES[i]));
            }
        }
        factors.push(Factor {
            name: name.clone(),
            members,
            range,
        });
    }
    for (name, range) in structure_actuator_ranges(st) {
        if let Some(r) = range {
            let low = if name == "propeller_kj" {
                f64::MIN
            } else {
                0.0
            };
            check_range(&format!("structure.{name}"), r, low)?;
        }
    }
    if model::actuators::PropellerModel::from_integer(st.propeller_model)
        .is_none_or(|m| m == model::actuators::PropellerModel::ShaftSpeedCommand)
    {
        return Err(StudyError::new(
            "structure.propeller_model",
            format!(
                "{}: 0 (no map) or 1 (the map driven by the thrust command)",
                st.propeller_model
            ),
        ));
    }
    if let Some(t) = st.max_thrust {
        if finite("structure.max_thrust", t)? <= 0.0 {
            return Err(StudyError::new("structure.max_thrust", "must be positive"));
        }
    }
    Ok(factors)
}

fn finite(field: &str, v: f64) -> Result<f64, StudyError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(StudyError::new(field, format!("must be finite, got {v}")))
    }
}

/// Parses a controller name ([`Law::parse`]: short name or file stem, case-insensitive, or the
/// law number).
pub fn parse_law(name: &str) -> Option<Law> {
    Law::parse(name)
}

fn expand(field: &str, names: &[String]) -> Result<Vec<&'static str>, StudyError> {
    let mut out = Vec::new();
    for (i, n) in names.iter().enumerate() {
        if let Some((_, set)) = SETS.iter().find(|(s, _)| *s == n.as_str()) {
            out.extend_from_slice(set);
        } else if let Some(p) = PARAMETERS.iter().find(|p| p.name == n.as_str()) {
            out.push(p.name);
        } else {
            let sets: Vec<&str> = SETS.iter().map(|s| s.0).collect();
            return Err(StudyError::new(
                format!("{field}[{i}]"),
                format!(
                    "`{n}` is neither a plant coefficient (see docs/VARIABLES.md, e.g. `X_uu`) \
                     nor a set ({})",
                    sets.join(", ")
                ),
            ));
        }
    }
    Ok(out)
}

impl Study {
    /// Parses a study file (unknown fields are errors) and validates it.
    pub fn from_toml_str(text: &str) -> Result<Plan, StudyError> {
        let study: Study = toml::from_str(text).map_err(|e| {
            // toml's message names the key and the line; keep it whole.
            StudyError::new("file", e.to_string().trim_end().to_owned())
        })?;
        study.validate()
    }

    pub fn from_toml_file(path: &Path) -> Result<Plan, StudyError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| StudyError::new("file", format!("cannot read {}: {e}", path.display())))?;
        Study::from_toml_str(&text).map_err(|mut e| {
            e.message = format!("{} (in {})", e.message, path.display());
            e
        })
    }

    /// Checks every field and expands sets, ties and groups.
    pub fn validate(self) -> Result<Plan, StudyError> {
        if self.name.trim().is_empty() {
            return Err(StudyError::new("name", "must not be empty"));
        }
        if self.cases == 0 {
            return Err(StudyError::new("cases", "must be at least 1"));
        }
        if self.cases > 10_000_000 {
            return Err(StudyError::new("cases", "more than 10 million cases"));
        }
        let d = finite("duration", self.duration)?;
        let steps = (d / STEP).round();
        if d <= 0.0 || (steps * STEP - d).abs() > 1e-9 {
            return Err(StudyError::new(
                "duration",
                format!("must be a positive whole number of {STEP} s steps, got {d}"),
            ));
        }
        let mf = finite("metrics_from", self.metrics_from)?;
        if !(0.0..d).contains(&mf) {
            return Err(StudyError::new(
                "metrics_from",
                format!("must be in [0, duration = {d}), got {mf}"),
            ));
        }
        if finite("lost_path", self.lost_path)? <= 0.0 {
            return Err(StudyError::new("lost_path", "must be positive"));
        }
        if self.controllers.is_empty() {
            return Err(StudyError::new(
                "controllers",
                format!("name at least one of {}", Law::names_for_messages()),
            ));
        }
        let mut laws = Vec::new();
        for (i, c) in self.controllers.iter().enumerate() {
            let law = parse_law(c).ok_or_else(|| {
                StudyError::new(
                    format!("controllers[{i}]"),
                    format!(
                        "unknown controller `{c}`: use one of {}",
                        Law::names_for_messages()
                    ),
                )
            })?;
            if laws.contains(&law) {
                return Err(StudyError::new(
                    format!("controllers[{i}]"),
                    format!("`{c}` is listed twice"),
                ));
            }
            laws.push(law);
        }
        if let Some(c) = &self.current {
            let (a, b) = c.speed.bounds();
            if finite("current.speed", a)? < 0.0 || finite("current.speed", b)? < a {
                return Err(StudyError::new(
                    "current.speed",
                    format!("must be >= 0 and [low, high] with low <= high, got [{a}, {b}]"),
                ));
            }
            let growth = self.scenario.current_growth();
            if b * growth > 2.0 {
                return Err(StudyError::new(
                    "current.speed",
                    format!(
                        "{b} m/s{} is beyond the vehicle's top speed (~2.3 m/s); the limit is 2",
                        if growth > 1.0 {
                            format!(
                                ", growing to {} m/s in `{}`,",
                                b * growth,
                                self.scenario.as_str()
                            )
                        } else {
                            String::new()
                        }
                    ),
                ));
            }
            let (a, b) = c.toward_deg.bounds();
            if finite("current.toward_deg", a)? > finite("current.toward_deg", b)? {
                return Err(StudyError::new(
                    "current.toward_deg",
                    format!("[low, high] needs low <= high, got [{a}, {b}]"),
                ));
            }
        }
        if let Some(n) = &self.noise {
            if n.scales.is_empty() {
                return Err(StudyError::new(
                    "noise.scales",
                    "list at least one scale (0 = no noise)",
                ));
            }
            for (i, s) in n.scales.iter().enumerate() {
                let f = format!("noise.scales[{i}]");
                if finite(&f, *s)? < 0.0 {
                    return Err(StudyError::new(f, format!("must be >= 0, got {s}")));
                }
            }
            for (f, v) in [
                ("noise.position", n.position),
                ("noise.attitude_deg", n.attitude_deg),
                ("noise.velocity", n.velocity),
                ("noise.rate_deg", n.rate_deg),
            ] {
                if finite(f, v)? < 0.0 {
                    return Err(StudyError::new(f, format!("must be >= 0, got {v}")));
                }
            }
        }
        if self.scenario != ScenarioName::Paper && self.noise.is_some() {
            // The noisy rows' metrics are of the true state, to the paper's path.
            return Err(StudyError::new(
                "noise",
                format!(
                    "sensor noise is flown with scenario = \"paper\" only, not `{}`",
                    self.scenario.as_str()
                ),
            ));
        }
        if let Some(c) = &self.controller_model {
            c.resolve()?;
        }
        let (entries, coefficients, truncate) = match &self.perturbation {
            None => (Vec::new(), Vec::new(), default_truncate()),
            Some(p) => expand_perturbation(p)?,
        };
        let factors = match &self.structure {
            None => Vec::new(),
            Some(st) => expand_structure(st, &coefficients)?,
        };
        Ok(Plan {
            study: self,
            laws,
            truncate,
            entries,
            coefficients,
            factors,
        })
    }
}

fn check_relative(
    field: &str,
    distribution: Distribution,
    relative: f64,
    truncate: f64,
) -> Result<(), StudyError> {
    let r = finite(field, relative)?;
    if r < 0.0 {
        return Err(StudyError::new(field, format!("must be >= 0, got {r}")));
    }
    let worst = match distribution {
        Distribution::Uniform => r,
        Distribution::Normal => r * truncate,
    };
    if worst >= 1.0 {
        return Err(StudyError::new(
            field,
            format!(
                "{distribution} errors of {r} reach {:.0} %, which flips signs (coefficients would \
                 change character); keep it below 1{}",
                worst * 100.0,
                if distribution == Distribution::Normal {
                    " / truncate"
                } else {
                    ""
                }
            ),
        ));
    }
    Ok(())
}

type Expanded = (Vec<Entry>, Vec<Coefficient>, f64);

fn expand_perturbation(p: &Perturbation) -> Result<Expanded, StudyError> {
    let truncate = finite("perturbation.truncate", p.truncate)?;
    if !(0.5..=10.0).contains(&truncate) {
        return Err(StudyError::new(
            "perturbation.truncate",
            format!("must be in [0.5, 10] (σ), got {truncate}"),
        ));
    }
    check_relative(
        "perturbation.relative",
        p.distribution,
        p.relative,
        truncate,
    )?;
    let mut entries = Vec::new();
    // name → (entry, member, where it was listed)
    let mut assigned: HashMap<&'static str, (usize, usize, String)> = HashMap::new();
    let mut assign = |name: &'static str,
                      entry: usize,
                      member: usize,
                      field: &str|
     -> Result<bool, StudyError> {
        // Returns whether the name took a new member slot.
        let partner = TIED
            .iter()
            .find_map(|&(a, b)| (a == name).then_some(b).or((b == name).then_some(a)));
        for n in std::iter::once(name).chain(partner) {
            if let Some((e, _, at)) = assigned.get(n) {
                if *e == entry || at == field {
                    // Listed twice in one place (or via its partner): one draw, fine.
                    return Ok(false);
                }
                return Err(StudyError::new(
                    field,
                    format!(
                        "`{name}` is already perturbed by {at}{}; a coefficient may be in one \
                         place only",
                        if n != name {
                            format!(
                                " (as its tied partner `{n}`: the added-mass matrix is symmetric)"
                            )
                        } else {
                            String::new()
                        }
                    ),
                ));
            }
        }
        for n in std::iter::once(name).chain(partner) {
            assigned.insert(n, (entry, member, field.to_owned()));
        }
        Ok(true)
    };
    // Independent coefficients: one entry each.
    for name in expand("perturbation.independent", &p.independent)? {
        let e = entries.len();
        if assign(name, e, 0, "perturbation.independent")? {
            entries.push(Entry {
                name: "independent".into(),
                distribution: p.distribution,
                relative: p.relative,
                correlation: 0.0,
                members: 1,
            });
        }
    }
    for (gi, g) in p.groups.iter().enumerate() {
        let f = |k: &str| format!("perturbation.group[{gi}].{k}");
        if g.name.trim().is_empty() {
            return Err(StudyError::new(f("name"), "must not be empty"));
        }
        let c = finite(&f("correlation"), g.correlation)?;
        if !(0.0..=1.0).contains(&c) {
            return Err(StudyError::new(
                f("correlation"),
                format!("must be in [0, 1], got {c}"),
            ));
        }
        let distribution = g.distribution.unwrap_or(p.distribution);
        let relative = g.relative.unwrap_or(p.relative);
        check_relative(&f("relative"), distribution, relative, truncate)?;
        let names = expand(&f("coefficients"), &g.coefficients)?;
        if names.is_empty() {
            return Err(StudyError::new(f("coefficients"), "must list coefficients"));
        }
        let e = entries.len();
        let mut members = 0;
        for name in names {
            if assign(
                name,
                e,
                members,
                &format!("perturbation.group[{gi}] (`{}`)", g.name),
            )? {
                members += 1;
            }
        }
        entries.push(Entry {
            name: g.name.clone(),
            distribution,
            relative,
            correlation: c,
            members,
        });
    }
    let mut coefficients = Vec::new();
    for (index, info) in PARAMETERS.iter().enumerate() {
        if let Some((entry, member, at)) = assigned.get(info.name) {
            let nominal = REMUS100_VALUES[index];
            if nominal == 0.0 {
                return Err(StudyError::new(
                    at.clone(),
                    format!(
                        "`{}` is 0 in the nominal vehicle: a relative error leaves it 0",
                        info.name
                    ),
                ));
            }
            coefficients.push(Coefficient {
                index,
                name: info.name,
                nominal,
                entry: *entry,
                member: *member,
            });
        }
    }
    Ok((entries, coefficients, truncate))
}
