//! The navigation sensors between the vehicle and the controller: what the controller measures
//! of the 12 states. One model, used by the pure-Rust mission loop (`control::mission::run`) and
//! by the `auv_sensors` co-simulation unit, so both draw the same numbers for the same seed.
//!
//! # Per channel (one channel per state, in [`crate::physics::STATE_NAMES`] order)
//!
//! At each *sample instant* of a channel, with `v` the true value the sensor sees then:
//!
//! `m = q((v + bias + b_k) + σ w_k)`, with `b_k = b_(k−1) + σ_b √Δt n_k` (a random walk, `Δt` the
//! time since the previous instant, `b_0 = 0`), `w_k`, `n_k` standard normal, and `q` rounding
//! to a multiple of `quantum` (none when it is 0). With probability `dropout` a sample is lost:
//! the output holds the last valid value and its `valid` flag is false (the first sample of a
//! run is never lost). A reading is output `latency` seconds after its instant (until then the
//! first reading is output, flagged invalid); between readings the output holds (zero-order
//! hold).
//!
//! Sample instants: `start + n / rate` for a channel with a `rate` (Hz): they do not depend on
//! the master's communication step, nor do the random numbers drawn for them. An instant that
//! falls inside a communication step samples the input held over that step; an instant at a
//! communication point (within [`SIMULTANEOUS`]) samples the input set at that point, so with
//! zero latency the output follows the input within the same point (direct feed-through).
//! `rate = 0` samples at every communication point.
//!
//! # Random numbers
//!
//! One generator ([`Gaussian`], seeded by `seed`) for all channels. Instants are taken in time
//! order (instants closer than [`SIMULTANEOUS`] in channel order), and each takes, in this
//! order: one normal `w_k` (always, also when `σ = 0`, so changing one channel's σ does not
//! change another's numbers), one normal `n_k` if `σ_b > 0`, one uniform for the dropout if
//! `dropout > 0`. So white noise alone at every communication point ([`SensorConfig::from_noise`],
//! experiment E4) draws 12 normals per point in channel order, the sequence the mission loop
//! has always used. A term whose parameter is 0 is not added at all, so with every parameter 0
//! the output is the input bit for bit.

use std::collections::VecDeque;

/// Number of channels: the 12 states.
pub const N_CHANNELS: usize = 12;

/// Two instants closer than this (s) are simultaneous; an instant this close to a communication
/// point is at that point.
pub const SIMULTANEOUS: f64 = 1e-9;

/// The longest latency a channel accepts (s): readings wait in a queue until they are due.
pub const MAX_LATENCY: f64 = 60.0;

/// The most [`Sensors::work`] one step may take (sample instants passed, or readings kept, on
/// one channel).
pub const MAX_WORK_PER_STEP: f64 = 1e6;

/// Gaussian sensor noise by state group (standard deviations), white, at every communication
/// point: experiment E4 and the studies' noise.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorNoise {
    /// Position (m).
    pub position: f64,
    /// Euler angles (rad).
    pub attitude: f64,
    /// Linear velocity (m/s).
    pub velocity: f64,
    /// Angular rate (rad/s).
    pub rate: f64,
    pub seed: u64,
}

/// The sensor noise of experiment E4.
pub const E4_NOISE: SensorNoise = SensorNoise {
    position: 0.1,
    attitude: 0.5 * std::f64::consts::PI / 180.0,
    velocity: 0.02,
    rate: 0.2 * std::f64::consts::PI / 180.0,
    seed: 42,
};

/// One channel's error model (units of its state: m, rad, m/s, rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Channel {
    /// σ of the white noise.
    pub white: f64,
    /// Constant bias.
    pub bias: f64,
    /// σ_b of the bias random walk, per √s.
    pub bias_walk: f64,
    /// Resolution: readings are rounded to a multiple of it (0: none).
    pub quantum: f64,
    /// Sample rate (Hz); 0: every communication point.
    pub rate: f64,
    /// Delay from a sample instant to its reading at the output (s).
    pub latency: f64,
    /// Probability that a sample is lost, in [0, 1).
    pub dropout: f64,
}

impl Channel {
    /// A perfect sensor.
    pub const IDEAL: Channel = Channel {
        white: 0.0,
        bias: 0.0,
        bias_walk: 0.0,
        quantum: 0.0,
        rate: 0.0,
        latency: 0.0,
        dropout: 0.0,
    };

    /// White noise of σ only.
    pub const fn white(sigma: f64) -> Channel {
        Channel {
            white: sigma,
            ..Channel::IDEAL
        }
    }

    /// The parameters as named in the unit (`<state>_<field>`), in this order.
    pub const FIELDS: [&'static str; 7] = [
        "white",
        "bias",
        "bias_walk",
        "quantum",
        "rate",
        "latency",
        "dropout",
    ];

    /// The fields in [`Channel::FIELDS`] order.
    pub const fn to_array(&self) -> [f64; 7] {
        [
            self.white,
            self.bias,
            self.bias_walk,
            self.quantum,
            self.rate,
            self.latency,
            self.dropout,
        ]
    }

    /// From the fields in [`Channel::FIELDS`] order.
    pub const fn from_array(a: [f64; 7]) -> Channel {
        Channel {
            white: a[0],
            bias: a[1],
            bias_walk: a[2],
            quantum: a[3],
            rate: a[4],
            latency: a[5],
            dropout: a[6],
        }
    }

    /// Whether the values are usable (`name` for the message).
    pub fn validate(&self, name: &str) -> Result<(), String> {
        let nonneg = [
            ("white", self.white),
            ("bias_walk", self.bias_walk),
            ("quantum", self.quantum),
            ("rate", self.rate),
            ("latency", self.latency),
        ];
        for (field, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                return Err(format!("`{name}_{field}` must be finite and >= 0, got {v}"));
            }
        }
        if !self.bias.is_finite() {
            return Err(format!("`{name}_bias` must be finite, got {}", self.bias));
        }
        if !(0.0..1.0).contains(&self.dropout) {
            return Err(format!(
                "`{name}_dropout` must be in [0, 1), got {}",
                self.dropout
            ));
        }
        if self.latency > MAX_LATENCY {
            return Err(format!(
                "`{name}_latency` must be at most {MAX_LATENCY} s, got {}",
                self.latency
            ));
        }
        Ok(())
    }
}

/// The error models of all 12 channels and the seed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorConfig {
    pub channels: [Channel; N_CHANNELS],
    pub seed: u64,
}

/// The named presets (the unit's `preset` parameter numbers them in this order, from 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preset {
    /// Experiment E4: white noise at every communication point ([`E4_NOISE`]).
    E4,
    /// Representative REMUS 100-class navigation sensors (see [`SensorConfig::remus100`]).
    Remus100,
}

impl Preset {
    pub const ALL: [Preset; 2] = [Preset::E4, Preset::Remus100];

    /// The unit's `preset` number (0 is "the per-channel parameters").
    pub const fn number(self) -> i32 {
        match self {
            Preset::E4 => 1,
            Preset::Remus100 => 2,
        }
    }

    pub fn from_number(n: i32) -> Option<Preset> {
        Preset::ALL.into_iter().find(|p| p.number() == n)
    }

    /// The preset's channels with `seed`.
    pub fn config(self, seed: u64) -> SensorConfig {
        match self {
            Preset::E4 => SensorConfig::from_noise(SensorNoise { seed, ..E4_NOISE }),
            Preset::Remus100 => SensorConfig::remus100(seed),
        }
    }
}

impl SensorConfig {
    /// Perfect sensors: the output is the input, bit for bit.
    pub const IDEAL: SensorConfig = SensorConfig {
        channels: [Channel::IDEAL; N_CHANNELS],
        seed: 0,
    };

    /// White noise by state group at every communication point (E4, the studies).
    pub const fn from_noise(n: SensorNoise) -> SensorConfig {
        let mut channels = [Channel::IDEAL; N_CHANNELS];
        let mut i = 0;
        while i < N_CHANNELS {
            channels[i] = Channel::white(match i {
                0..=2 => n.position,
                3..=5 => n.attitude,
                6..=8 => n.velocity,
                _ => n.rate,
            });
            i += 1;
        }
        SensorConfig {
            channels,
            seed: n.seed,
        }
    }

    /// Representative REMUS 100-class navigation (values in the unit's documentation, with
    /// where they come from): a navigation solution for `x y` (dead reckoning, drifting), a
    /// pressure depth sensor for `z`, a compass and tilt sensor for `phi theta psi`, a
    /// bottom-tracking DVL for `u v w` (with dropouts: lost bottom lock), rate gyros for `p q r`.
    pub const fn remus100(seed: u64) -> SensorConfig {
        const DEG: f64 = std::f64::consts::PI / 180.0;
        let position = Channel {
            white: 0.5,
            bias_walk: 0.05,
            quantum: 0.01,
            rate: 1.0,
            latency: 0.1,
            ..Channel::IDEAL
        };
        let depth = Channel {
            white: 0.05,
            bias: 0.05,
            quantum: 0.01,
            rate: 10.0,
            ..Channel::IDEAL
        };
        let tilt = Channel {
            white: 0.2 * DEG,
            quantum: 0.1 * DEG,
            rate: 10.0,
            latency: 0.05,
            ..Channel::IDEAL
        };
        let heading = Channel {
            white: 1.0 * DEG,
            quantum: 0.1 * DEG,
            ..tilt
        };
        let dvl = Channel {
            white: 0.003,
            bias: 0.002,
            quantum: 0.001,
            rate: 5.0,
            latency: 0.1,
            dropout: 0.02,
            ..Channel::IDEAL
        };
        let gyro = Channel {
            white: 0.05 * DEG,
            bias_walk: 0.005 * DEG,
            rate: 50.0,
            ..Channel::IDEAL
        };
        SensorConfig {
            channels: [
                position, position, depth, tilt, tilt, heading, dvl, dvl, dvl, gyro, gyro, gyro,
            ],
            seed,
        }
    }

    /// The per-channel values under their parameter names `<state>_<field>` (the sensor unit's
    /// names, [`Channel::FIELDS`]), channel by channel.
    pub fn named_values(&self) -> Vec<(String, f64)> {
        let mut out = Vec::with_capacity(N_CHANNELS * Channel::FIELDS.len());
        for (c, state) in self.channels.iter().zip(crate::physics::STATE_NAMES) {
            for (field, v) in Channel::FIELDS.iter().zip(c.to_array()) {
                out.push((format!("{state}_{field}"), v));
            }
        }
        out
    }

    /// The seed as the sensor unit's two Integer parameters (`seed`, `seed_high`): the low and
    /// the high 32 bits, each as a two's-complement `i32`.
    pub const fn seed_halves(&self) -> (i32, i32) {
        (self.seed as u32 as i32, (self.seed >> 32) as u32 as i32)
    }

    /// The seed from the two halves of [`SensorConfig::seed_halves`].
    pub const fn seed_of(low: i32, high: i32) -> u64 {
        ((high as u32 as u64) << 32) | low as u32 as u64
    }

    /// Every channel usable.
    pub fn validate(&self) -> Result<(), String> {
        for (c, name) in self.channels.iter().zip(crate::physics::STATE_NAMES) {
            c.validate(name)?;
        }
        Ok(())
    }
}

/// Small deterministic Gaussian generator (xorshift64* + Box–Muller): no extra dependency, and
/// identical in every engine given the seed (`python/auv_study/noise.py` is a port).
#[derive(Debug, Clone, PartialEq)]
pub struct Gaussian {
    state: u64,
    spare: Option<f64>,
}

impl Gaussian {
    pub fn new(seed: u64) -> Self {
        Self {
            state: seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1,
            spare: None,
        }
    }

    /// A uniform sample in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        // xorshift64*
        let mut x = self.state;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.state = x;
        let bits = x.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11;
        (bits as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A standard normal sample.
    pub fn sample(&mut self) -> f64 {
        if let Some(s) = self.spare.take() {
            return s;
        }
        let (u1, u2) = (self.uniform(), self.uniform());
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
        self.spare = Some(r * s);
        r * c
    }
}

/// The random part of one sample instant, drawn when the instant is reached; its reading is
/// made when the input of that instant is known.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Draw {
    time: f64,
    walk: f64,
    white: f64,
    dropped: bool,
}

/// One reading at the output side.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Reading {
    time: f64,
    value: f64,
    valid: bool,
}

#[derive(Debug, Clone, PartialEq, Default)]
struct ChannelState {
    /// Index of the next sample instant (channels with a rate).
    next: u64,
    last_instant: Option<f64>,
    walk: f64,
    /// An instant at the current time, waiting for its input.
    pending: Option<Draw>,
    /// Readings made, oldest first: the newest one that is due, and those not yet due.
    readings: VecDeque<Reading>,
    /// The last valid reading (held through dropouts).
    last_valid: Option<f64>,
}

/// What the sensors output at the current time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    pub value: [f64; N_CHANNELS],
    /// False while a channel holds through a dropout, or before its first reading is due.
    pub valid: [bool; N_CHANNELS],
}

/// The sensors of one run: [`SensorConfig`] plus the random and time state.
#[derive(Debug, Clone, PartialEq)]
pub struct Sensors {
    config: SensorConfig,
    rng: Gaussian,
    start: f64,
    time: f64,
    channels: [ChannelState; N_CHANNELS],
}

impl Sensors {
    /// The sensors at `start`, where every channel has its first sample instant.
    pub fn new(config: SensorConfig, start: f64) -> Result<Sensors, String> {
        config.validate()?;
        if !start.is_finite() {
            return Err(format!("start time must be finite, got {start}"));
        }
        let mut s = Sensors {
            config,
            rng: Gaussian::new(config.seed),
            start,
            time: start,
            channels: Default::default(),
        };
        for i in 0..N_CHANNELS {
            let d = s.draw(i, start);
            s.channels[i].pending = Some(d);
            s.channels[i].next = 1;
        }
        Ok(s)
    }

    pub fn config(&self) -> &SensorConfig {
        &self.config
    }

    /// The current time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Instant `n` of channel `i` (a channel with a rate).
    fn instant(&self, i: usize, n: u64) -> f64 {
        self.start + n as f64 / self.config.channels[i].rate
    }

    /// The random numbers of channel `i`'s instant at `t` (see the module docs for the order).
    fn draw(&mut self, i: usize, t: f64) -> Draw {
        let c = self.config.channels[i];
        let w = self.rng.sample();
        let st = &mut self.channels[i];
        if c.bias_walk > 0.0 {
            let n = self.rng.sample();
            if let Some(prev) = st.last_instant {
                st.walk += c.bias_walk * (t - prev).max(0.0).sqrt() * n;
            }
        }
        let lost = c.dropout > 0.0 && self.rng.uniform() < c.dropout;
        let dropped = lost && st.last_instant.is_some();
        st.last_instant = Some(t);
        Draw {
            time: t,
            walk: st.walk,
            white: c.white * w,
            dropped,
        }
    }

    /// The reading of `d` for true value `v` (terms that are 0 are not added).
    fn read(&self, i: usize, d: &Draw, v: f64) -> Reading {
        let c = &self.config.channels[i];
        if d.dropped {
            let held = self.channels[i].last_valid.unwrap_or(v);
            return Reading {
                time: d.time,
                value: held,
                valid: false,
            };
        }
        let mut m = v;
        if c.bias != 0.0 {
            m += c.bias;
        }
        if d.walk != 0.0 {
            m += d.walk;
        }
        if c.white != 0.0 {
            m += d.white;
        }
        if c.quantum > 0.0 {
            m = (m / c.quantum).round() * c.quantum;
        }
        Reading {
            time: d.time,
            value: m,
            valid: true,
        }
    }

    /// The output at the current time, `input` being the true values at this time.
    pub fn output(&self, input: &[f64; N_CHANNELS]) -> Measurement {
        let mut out = Measurement {
            value: [0.0; N_CHANNELS],
            valid: [false; N_CHANNELS],
        };
        for i in 0..N_CHANNELS {
            let st = &self.channels[i];
            let due = self.time - self.config.channels[i].latency + SIMULTANEOUS;
            let pending = st.pending.map(|d| self.read(i, &d, input[i]));
            let reading = match pending {
                Some(r) if r.time <= due => r,
                _ => match st.readings.iter().rev().find(|r| r.time <= due) {
                    Some(r) => *r,
                    None => {
                        // Nothing is due yet: the first reading, flagged invalid.
                        let first = st.readings.front().copied().or(pending);
                        Reading {
                            valid: false,
                            ..first.expect("every channel has a reading or a pending instant")
                        }
                    }
                },
            };
            out.value[i] = reading.value;
            out.valid[i] = reading.valid;
        }
        out
    }

    fn commit(&mut self, i: usize, d: Draw, v: f64) {
        let r = self.read(i, &d, v);
        let st = &mut self.channels[i];
        if r.valid {
            st.last_valid = Some(r.value);
        }
        st.readings.push_back(r);
    }

    /// The work a step of `h` seconds takes, as the larger of: the sample instants it passes on
    /// one channel, and the readings one channel must keep waiting for their latency. A caller
    /// refuses steps above a bound (the unit: [`MAX_WORK_PER_STEP`]) instead of looping or
    /// allocating without end.
    pub fn work(&self, h: f64) -> f64 {
        self.config
            .channels
            .iter()
            .map(|c| {
                let instants = h * c.rate;
                let per_second = if c.rate > 0.0 { c.rate } else { 1.0 / h };
                instants.max(c.latency * per_second)
            })
            .fold(0.0, f64::max)
    }

    /// Advances from `t` (the current time) by `h`, the true values `input` held over the step.
    pub fn step(&mut self, t: f64, h: f64, input: &[f64; N_CHANNELS]) -> Result<(), String> {
        if !(h.is_finite() && h > 0.0 && t.is_finite()) {
            return Err(format!("step from {t} by {h} s: need a finite t and h > 0"));
        }
        let end = t + h;
        for i in 0..N_CHANNELS {
            if let Some(d) = self.channels[i].pending.take() {
                self.commit(i, d, input[i]);
            }
        }
        // Instants inside the step, in time order (simultaneous ones in channel order).
        loop {
            let mut first: Option<(usize, f64)> = None;
            for i in 0..N_CHANNELS {
                if self.config.channels[i].rate > 0.0 {
                    let ti = self.instant(i, self.channels[i].next);
                    if ti < end - SIMULTANEOUS && first.is_none_or(|(_, tf)| ti < tf - SIMULTANEOUS)
                    {
                        first = Some((i, ti));
                    }
                }
            }
            let Some((i, ti)) = first else { break };
            let d = self.draw(i, ti);
            self.commit(i, d, input[i]);
            self.channels[i].next += 1;
        }
        // Instants at the new communication point wait for its input.
        for i in 0..N_CHANNELS {
            let rate = self.config.channels[i].rate;
            let ti = if rate > 0.0 {
                let ti = self.instant(i, self.channels[i].next);
                if ti > end + SIMULTANEOUS {
                    continue;
                }
                self.channels[i].next += 1;
                ti
            } else {
                end
            };
            let d = self.draw(i, ti);
            self.channels[i].pending = Some(d);
        }
        self.time = end;
        for i in 0..N_CHANNELS {
            let due = end - self.config.channels[i].latency + SIMULTANEOUS;
            let q = &mut self.channels[i].readings;
            while q.len() >= 2 && q[1].time <= due {
                q.pop_front();
            }
        }
        Ok(())
    }

    /// The random and time state as words (FMU state serialisation); the configuration is not
    /// included (the unit keeps it in its parameters).
    pub fn to_words(&self) -> Vec<u64> {
        let opt = |w: &mut Vec<u64>, v: Option<f64>| {
            w.push(v.is_some() as u64);
            w.push(v.unwrap_or(0.0).to_bits());
        };
        let mut w = vec![self.rng.state];
        opt(&mut w, self.rng.spare);
        w.push(self.start.to_bits());
        w.push(self.time.to_bits());
        for st in &self.channels {
            w.push(st.next);
            opt(&mut w, st.last_instant);
            w.push(st.walk.to_bits());
            w.push(st.pending.is_some() as u64);
            let d = st.pending.unwrap_or(Draw {
                time: 0.0,
                walk: 0.0,
                white: 0.0,
                dropped: false,
            });
            w.extend([
                d.time.to_bits(),
                d.walk.to_bits(),
                d.white.to_bits(),
                d.dropped as u64,
            ]);
            opt(&mut w, st.last_valid);
            w.push(st.readings.len() as u64);
            for r in &st.readings {
                w.extend([r.time.to_bits(), r.value.to_bits(), r.valid as u64]);
            }
        }
        w
    }

    /// The inverse of [`Sensors::to_words`] for `config`.
    pub fn from_words(config: SensorConfig, words: &[u64]) -> Result<Sensors, String> {
        config.validate()?;
        let mut it = words.iter().copied();
        let mut next = || it.next().ok_or("sensor state: too short".to_string());
        let f = |b: u64| -> Result<f64, String> {
            let v = f64::from_bits(b);
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("sensor state: non-finite value {v}"))
            }
        };
        let flag = |b: u64| -> Result<bool, String> {
            match b {
                0 => Ok(false),
                1 => Ok(true),
                _ => Err(format!("sensor state: bad flag {b}")),
            }
        };
        let state = next()?;
        let has_spare = flag(next()?)?;
        let spare = f(next()?)?;
        let rng = Gaussian {
            state,
            spare: has_spare.then_some(spare),
        };
        let start = f(next()?)?;
        let time = f(next()?)?;
        let mut channels: [ChannelState; N_CHANNELS] = Default::default();
        for st in &mut channels {
            st.next = next()?;
            let has = flag(next()?)?;
            let v = f(next()?)?;
            st.last_instant = has.then_some(v);
            st.walk = f(next()?)?;
            let has = flag(next()?)?;
            let d = Draw {
                time: f(next()?)?,
                walk: f(next()?)?,
                white: f(next()?)?,
                dropped: flag(next()?)?,
            };
            st.pending = has.then_some(d);
            let has = flag(next()?)?;
            let v = f(next()?)?;
            st.last_valid = has.then_some(v);
            let n = next()?;
            // Bounded by what a run can hold: MAX_LATENCY at any step is not more than this.
            if n > words.len() as u64 {
                return Err("sensor state: reading count beyond its length".into());
            }
            for _ in 0..n {
                st.readings.push_back(Reading {
                    time: f(next()?)?,
                    value: f(next()?)?,
                    valid: flag(next()?)?,
                });
            }
            if st.pending.is_none() && st.readings.is_empty() {
                return Err("sensor state: a channel without readings".into());
            }
        }
        if it.next().is_some() {
            return Err("sensor state: trailing words".into());
        }
        Ok(Sensors {
            config,
            rng,
            start,
            time,
            channels,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input(t: f64) -> [f64; N_CHANNELS] {
        std::array::from_fn(|i| (t * (i + 1) as f64).sin() + i as f64)
    }

    /// The true values, piecewise constant over 0.3 s (so steps of 0.02 and 0.3 s see the same).
    fn held(t: f64) -> [f64; N_CHANNELS] {
        input((t / 0.3 + 1e-6).floor() * 0.3)
    }

    fn run(config: SensorConfig, h: f64, stop: f64) -> Vec<(f64, Measurement)> {
        let mut s = Sensors::new(config, 0.0).unwrap();
        let n = (stop / h).round() as usize;
        let mut out = Vec::new();
        for k in 0..=n {
            let t = k as f64 * h;
            let x = held(t);
            out.push((t, s.output(&x)));
            if k < n {
                s.step(t, h, &x).unwrap();
            }
        }
        out
    }

    #[test]
    fn ideal_sensors_output_the_input_bit_for_bit() {
        let mut s = Sensors::new(SensorConfig::IDEAL, 0.0).unwrap();
        for k in 0..100 {
            let t = k as f64 * 0.02;
            let mut x = input(t);
            x[3] = -0.0;
            let m = s.output(&x);
            for i in 0..N_CHANNELS {
                assert_eq!(m.value[i].to_bits(), x[i].to_bits());
                assert!(m.valid[i]);
            }
            s.step(t, 0.02, &x).unwrap();
        }
    }

    #[test]
    fn white_noise_at_every_point_is_the_old_mission_sequence() {
        let noise = E4_NOISE;
        let mut s = Sensors::new(SensorConfig::from_noise(noise), 0.0).unwrap();
        let mut g = Gaussian::new(noise.seed);
        for k in 0..50 {
            let t = k as f64 * 0.02;
            let x = input(t);
            let m = s.output(&x);
            for i in 0..N_CHANNELS {
                let sigma = match i {
                    0..=2 => noise.position,
                    3..=5 => noise.attitude,
                    6..=8 => noise.velocity,
                    _ => noise.rate,
                };
                assert_eq!(m.value[i], x[i] + sigma * g.sample());
            }
            s.step(t, 0.02, &x).unwrap();
        }
    }

    #[test]
    fn with_sample_rates_the_output_does_not_depend_on_the_master_step() {
        let mut c = SensorConfig::remus100(7);
        // Instants every 0.1 s (0.2 s on x): steps of 0.02 s land on each, steps of 0.3 s pass
        // two inside each step.
        for ch in &mut c.channels {
            ch.rate = 10.0;
        }
        c.channels[0].rate = 5.0;
        let a = run(c, 0.02, 30.0);
        let b = run(c, 0.3, 30.0);
        let mut compared = 0;
        for (t, m) in &b {
            let (_, ma) = a.iter().find(|(ta, _)| (ta - t).abs() < 1e-9).unwrap();
            assert_eq!(ma, m, "t = {t}");
            compared += 1;
        }
        assert_eq!(compared, 101);
        // Zero-order hold: between instants the output does not change.
        assert_eq!(a[1].1.value[0], a[0].1.value[0]);
    }

    #[test]
    fn same_seed_same_numbers_other_seed_other_numbers() {
        let c = SensorConfig::remus100(3);
        assert_eq!(run(c, 0.02, 5.0), run(c, 0.02, 5.0));
        let d = SensorConfig::remus100(4);
        assert_ne!(run(c, 0.02, 5.0), run(d, 0.02, 5.0));
    }

    #[test]
    fn each_channel_term_does_what_it_says() {
        let one = |ch: Channel| {
            let mut c = SensorConfig::IDEAL;
            c.channels[2] = ch;
            c.seed = 11;
            run(c, 0.02, 10.0)
        };
        let truth = |t: f64| held(t)[2];
        // Constant bias.
        for (t, m) in one(Channel {
            bias: 0.5,
            ..Channel::IDEAL
        }) {
            assert_eq!(m.value[2], truth(t) + 0.5);
        }
        // Quantisation.
        for (_, m) in one(Channel {
            quantum: 0.25,
            ..Channel::IDEAL
        }) {
            let k = m.value[2] / 0.25;
            assert_eq!(k, k.round());
        }
        // Latency: the value of 0.3 s earlier (flagged invalid before the first one is due).
        let delayed = one(Channel {
            latency: 0.3,
            ..Channel::IDEAL
        });
        for (t, m) in &delayed {
            if *t < 0.3 - 1e-9 {
                assert!(!m.valid[2]);
                assert_eq!(m.value[2], truth(0.0));
            } else {
                assert!(m.valid[2]);
                assert_eq!(m.value[2], truth(t - 0.3));
            }
        }
        // Dropouts: some samples lost, the value held, the flag false.
        let lost = one(Channel {
            white: 0.1,
            dropout: 0.3,
            ..Channel::IDEAL
        });
        let invalid = lost.iter().filter(|(_, m)| !m.valid[2]).count();
        assert!(invalid > 50 && invalid < 250, "{invalid} of {}", lost.len());
        for w in lost.windows(2) {
            if !w[1].1.valid[2] {
                assert_eq!(w[1].1.value[2], w[0].1.value[2]);
            }
        }
        // Random walk: its spread grows like √t.
        let walk = |seed| {
            let mut c = SensorConfig::IDEAL;
            c.channels[2] = Channel {
                bias_walk: 0.1,
                rate: 10.0,
                ..Channel::IDEAL
            };
            c.seed = seed;
            let r = run(c, 0.1, 100.0);
            let (t, m) = r.last().unwrap();
            m.value[2] - truth(*t)
        };
        let var: f64 = (0..200).map(|s| walk(s).powi(2)).sum::<f64>() / 200.0;
        // σ_b² t = 1; a 200-sample variance estimate is within ±30 % of it by far.
        assert!((var - 1.0).abs() < 0.3, "{var}");
    }

    #[test]
    fn state_words_round_trip_and_continue_identically() {
        let c = SensorConfig::remus100(9);
        let mut a = Sensors::new(c, 0.0).unwrap();
        for k in 0..37 {
            a.step(k as f64 * 0.02, 0.02, &input(k as f64 * 0.02))
                .unwrap();
        }
        let mut b = Sensors::from_words(c, &a.to_words()).unwrap();
        assert_eq!(a, b);
        for k in 37..200 {
            let t = k as f64 * 0.02;
            assert_eq!(a.output(&input(t)), b.output(&input(t)));
            a.step(t, 0.02, &input(t)).unwrap();
            b.step(t, 0.02, &input(t)).unwrap();
        }
        let w = a.to_words();
        assert!(Sensors::from_words(c, &w[..w.len() - 1]).is_err());
    }

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        let mut c = SensorConfig::IDEAL;
        c.channels[6].dropout = 1.0;
        assert!(c.validate().unwrap_err().contains("u_dropout"));
        c.channels[6].dropout = 0.0;
        c.channels[0].white = f64::NAN;
        assert!(c.validate().unwrap_err().contains("x_white"));
    }
}
