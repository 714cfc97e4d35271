//! Many-run studies of the AUV controllers: a study file says what varies, a deterministic
//! sample table says exactly which runs are flown, an engine flies them (locally on all cores
//! with rayon through the packaged FMUs, or on a Dask cluster with the `auv_study` Python
//! package), and a report gives per-controller distributions, a comparison table and plots.
//!
//! ```sh
//! cargo xtask study studies/robustness.toml                         # all cores, FMUs, progress bar
//! cargo xtask study studies/robustness.toml --scheduler tcp://host:8786   # the same runs on Dask
//! ```
//!
//! # Pipeline
//! 1. [`spec::Study`] parses and validates the TOML file (errors name the field).
//! 2. [`sample::generate`] draws the table (`samples.csv`: one row per run, everything a run
//!    needs: law, perturbed plant coefficients, current, noise σ and seed, initial state).
//! 3. [`engine::run_all`] flies the rows on a rayon pool ([`engine::run_fmu`]: the two FMUs in
//!    the `runner` master; [`engine::run_rust`]: the pure-Rust loop) and [`metrics`] reduces
//!    each run to one row of `metrics.csv`. The Dask engine reads `samples.csv` and writes the
//!    same `metrics.csv` columns.
//! 4. [`summary`] and [`plots`] write `summary.md`, `summary.csv`, `histograms.png` and
//!    `worst_cases.png` (the worst runs are flown again, locally, to get their trajectories).
//!
//! # The study file
//!
//! ```toml
//! name = "robustness"            # required
//! description = "…"              # optional, copied into the summary
//! cases = 1000                   # sampled cases; each is flown by EVERY controller (paired
//!                                # comparison), so the study has cases × controllers runs
//! seed = 20261213                # master seed of the sample table
//! duration = 400.0               # mission length (s), a whole number of 0.02 s steps
//! controllers = ["AC", "PID", "extended"]
//! metrics_from = 50.0            # optional (default 50 s: after the acceleration ramp)
//! lost_path = 10.0               # optional (default 10 m): 3D error above it = lost the path
//! scenario = "paper"             # optional: the mission, "paper" (default) or "mss_remus100"
//!
//! [perturbation]                 # optional: the PLANT's coefficients; controllers stay nominal
//! distribution = "uniform"       # "uniform": ε in [−relative, relative]; "normal": σ = relative
//! relative = 0.2                 # plant value = nominal × (1 + ε)
//! truncate = 3.0                 # normal only: redraw beyond ±truncate σ (default 3)
//! independent = ["damping", "lift", "Y_vdot"]   # coefficient names or sets, one draw each
//!
//! [[perturbation.group]]         # correlated coefficients (any number of groups)
//! name = "fins"
//! coefficients = ["control"]
//! correlation = 0.9              # of the underlying normals, in [0, 1]; 1 = one common error
//! relative = 0.3                 # optional: overrides the section's relative / distribution
//! distribution = "normal"
//!
//! [current]                      # optional: a constant current per case (with mss_remus100:
//! speed = [0.0, 0.3]             #   the start of its time-varying one, see below)
//! toward_deg = [0.0, 360.0]      # direction the water flows TOWARD, clockwise from north
//!
//! [noise]                        # optional: sensor noise on the state the controller sees
//! scales = [0.0, 1.0]            # each case draws one multiplier (equally likely); 0 = none
//! position = 0.1                 # σ at scale 1: m
//! attitude_deg = 0.5             # deg
//! velocity = 0.02                # m/s
//! rate_deg = 0.2                 # deg/s
//!
//! [controller_model]             # optional: the controllers' own model is wrong (default exact)
//! error = 0.2                    # ε of its hydrodynamic coefficients (added mass, drag, lift, fins)
//! pattern = "uniform"            # all × (1 + ε); or a seed n ≥ 1: each × (1 ± ε), signs from n
//!
//! [structure]                    # optional: a plant the controllers were not derived from
//! factors = { control = [0.5, 1.5], X_uu = [1.0, 3.0] }   # one factor per case for each name/set
//! fin_time_constant = [0.0, 0.3] # s, fin servo lag (model::actuators); a number = fixed
//! fin_rate_limit = 0.0           # rad/s, 0 = none
//! thruster_time_constant = [0.0, 0.3]  # s
//! propeller_kj = [-0.1, 0.0]     # the propeller map's K_T slope (with propeller_model = 1)
//! propeller_model = 1            # 0 none, 1 the map driven by the thrust command
//! max_thrust = 30.0              # N, the controllers' thrust limit
//! ```
//!
//! `[structure]` draws (uniform) come after every other draw of a case, so adding the section
//! changes nothing else; its values are the `structure.*` columns of `samples.csv` (the factors'
//! members are `plant.<name>` columns) and reach the units through `scenario::Scenario`.
//!
//! Coefficient names are the plant FMU's parameter names (`docs/VARIABLES.md`, the same as
//! `model::PARAMETERS`); the sets ([`spec::SETS`]) are `added_mass`, `damping`, `lift`,
//! `control` (fin lift) and `hydrodynamic` (all four). A coefficient may appear in one place
//! only. `Y_rdot`/`N_vdot` and `Z_qdot`/`M_wdot` are one quantity each (the added-mass matrix is
//! symmetric; the plant rejects them unequal), so perturbing one perturbs its partner by the
//! same factor. Uniform errors must stay below 100 % (`relative < 1`) and normal ones below
//! 100 % at the truncation (`relative × truncate < 1`), so no coefficient changes sign; every
//! sampled plant is validated (positive-definite mass matrix) before anything runs.
//!
//! How the values are drawn and why the table is reproducible: see [`sample`].
//!
//! # The mission
//! `scenario` picks what every run flies ([`spec::ScenarioName`]): `"paper"` (the default) is
//! the paper's mission from rest in a constant current; `"mss_remus100"` is E6,
//! [`scenario::Scenario::mss_remus100`]: MSS's seven waypoints (the controller unit's
//! `waypoints`), its start state and its time-varying current, which both engines (and the Dask
//! engine) drive into the plant's current inputs at every communication point. There `[current]`
//! draws the current's START (speed, direction): it turns 10° further after 500 s and grows by
//! 1.3 after 800 s as MSS's does, with MSS's 0.1 m/s vertical current
//! ([`scenario::mss::current_profile_from`]); without `[current]` it is MSS's own (0.5 m/s
//! towards 150°). `duration` is the study's (E6 is 1400 s). Such a study takes no `[noise]` (the
//! noisy rows' true-state metrics are to the paper's path), and `samples.csv` gets a last
//! column `scenario`.
//!
//! # Sensor noise
//! With `--engine fmu` a row with noise (scale > 0) is flown plant → sensors → controller, the
//! sensor unit `auv_sensors` configured with the row's σ and seed (white noise at every
//! communication point, [`model::sensors::SensorConfig::from_noise`]): the same readings as the
//! pure-Rust loop, so both engines give the same metrics bit for bit. The Dask engine puts the
//! same sensor unit between the fmpy units.
//!
//! # Outputs (in `--out DIR`, default `results/study/<name>`)
//! `study.toml` (a copy), `samples.csv`, `metrics.csv`, `summary.md`, `summary.csv`,
//! `histograms.png`, `worst_cases.png`.

pub mod engine;
pub mod memory;
pub mod metrics;
pub mod plots;
pub mod python;
pub mod report;
pub mod sample;
pub mod spec;
pub mod summary;

pub use engine::{run_all, run_one, EngineKind, Fmus, Outcome, Progress};
pub use metrics::{MetricsRow, RunMetrics};
pub use sample::{generate, Run, SampleTable};
pub use spec::{Plan, Study, StudyError};
