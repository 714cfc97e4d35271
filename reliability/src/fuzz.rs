//! A seeded random-sequence fuzzer over the C ABI of both units (stable Rust, no nightly).
//!
//! Each sequence creates one to three instances (of either unit) and makes up to
//! [`MAX_OPS`] calls with random functions and arguments: values from a pool of interesting
//! numbers (0, ±0, subnormals, 1e300, ±inf, NaN, ±π/2, …) and random ones, value references from
//! the table or anywhere, step sizes from 1e-300 to 1e9 and wrong signs, times that do or do not
//! match, waypoint strings valid, mutated or garbage, FMU states saved, restored, freed, bogus,
//! serialized bytes mutated. An oracle tracks each instance's life-cycle state from the
//! statuses returned and checks after every call:
//!
//! 1. the status is one of `fmi2OK … fmi2Error` (never `fmi2Fatal`, i.e. no panic inside a
//!    unit, never `fmi2Pending` or an out-of-range value);
//! 2. a call the standard forbids in the tracked state returns `fmi2Error`;
//! 3. every `fmi2Error` logs a message (status Error) to that instance's logger;
//! 4. every `fmi2OK` `fmi2GetReal` gives finite values (no NaN can be set, so none may come
//!    out), in particular all outputs after every `fmi2OK` step;
//! 5. a freed handle, or a handle of the other unit, is rejected with `fmi2Error`, and no
//!    logger is called for it.
//!
//! A crash (signal, abort) or a hang cannot be caught in-process, so the runs are made in child
//! processes ([`spawn_child`]); the parent reports the seed and the last sequence started.

use std::ffi::c_int;
use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::abi::{self, kind, Handle, Instance, ERROR, FATAL, OK, WARNING};
use crate::misuse::{call_plausible, Func, St};

/// Most calls in one sequence.
pub const MAX_OPS: usize = 120;

/// Counts of one run.
#[derive(Clone, Debug, Default)]
pub struct Stats {
    /// FMI calls made.
    pub executions: u64,
    /// Sequences run.
    pub sequences: u64,
    /// Statuses returned, by value `fmi2OK..fmi2Pending`.
    pub statuses: [u64; 6],
    /// Invariant violations (empty when all is well).
    pub violations: Vec<String>,
}

impl Stats {
    /// Add another run's counts.
    pub fn merge(&mut self, o: &Stats) {
        self.executions += o.executions;
        self.sequences += o.sequences;
        for k in 0..6 {
            self.statuses[k] += o.statuses[k];
        }
        self.violations.extend(o.violations.iter().cloned());
    }

    /// One line for the parent to parse.
    pub fn result_line(&self) -> String {
        format!(
            "FUZZ-RESULT executions={} sequences={} ok={} warning={} discard={} error={} fatal={} pending={} violations={}",
            self.executions,
            self.sequences,
            self.statuses[0],
            self.statuses[1],
            self.statuses[2],
            self.statuses[3],
            self.statuses[4],
            self.statuses[5],
            self.violations.len()
        )
    }

    /// Parse the lines printed by a child (`FUZZ-RESULT` and `FUZZ-VIOLATION`).
    pub fn parse(text: &str) -> Option<Stats> {
        let line = text
            .lines()
            .find_map(|l| l.find("FUZZ-RESULT ").map(|k| &l[k..]))?;
        let mut s = Stats::default();
        for kv in line.split_whitespace().skip(1) {
            let (k, v) = kv.split_once('=')?;
            let v: u64 = v.parse().ok()?;
            match k {
                "executions" => s.executions = v,
                "sequences" => s.sequences = v,
                "ok" => s.statuses[0] = v,
                "warning" => s.statuses[1] = v,
                "discard" => s.statuses[2] = v,
                "error" => s.statuses[3] = v,
                "fatal" => s.statuses[4] = v,
                "pending" => s.statuses[5] = v,
                _ => {}
            }
        }
        s.violations = text
            .lines()
            .filter_map(|l| l.find("FUZZ-VIOLATION ").map(|k| l[k + 15..].to_string()))
            .collect();
        Some(s)
    }
}

/// The oracle's idea of an instance's state.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Track {
    Live(St),
    Fatal,
    Freed,
    /// Restored from a mutated serialized state: the life-cycle state is not known.
    Unknown,
}

struct Saved {
    handle: Handle,
    track: Track,
    time: f64,
}

struct Slot<'u> {
    inst: Instance<'u>,
    track: Track,
    time: f64,
    saved: Vec<Saved>,
    bytes: Option<(Vec<u8>, Track, f64)>,
}

/// Interesting real values.
pub(crate) const REALS: [f64; 24] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.02,
    1.5,
    5.0,
    10.0,
    -50.0,
    0.4,
    1e-300,
    5e-324,
    1e6,
    -1e6,
    1e150,
    1e300,
    f64::MAX,
    f64::MIN,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    std::f64::consts::FRAC_PI_2,
    -std::f64::consts::FRAC_PI_2,
    1.4,
];

pub(crate) const STEPS: [f64; 14] = [
    0.02,
    0.02,
    0.02,
    0.02,
    0.01,
    0.1,
    1.0,
    1e-9,
    1e-300,
    0.0,
    -0.02,
    f64::NAN,
    f64::INFINITY,
    1e9,
];

/// What the fuzzers of both FMI versions share: the seeded random stream with its pools of
/// values, the counts, and where in the run a violation was found (for the report).
pub(crate) struct Draws<'a> {
    pub(crate) rng: ChaCha8Rng,
    pub(crate) stats: &'a mut Stats,
    /// `""` or `"fmi3 "`, in front of each violation.
    pub(crate) tag: &'static str,
    pub(crate) seed: u64,
    pub(crate) seq: u64,
    pub(crate) op: usize,
}

/// Append `x` as `f64`'s `Display` writes it (the shortest digits that read back as `x`, in
/// positional notation), for the fuzzer's waypoint strings: ryu finds the same shortest digits
/// several times faster than the formatting machinery and writes them the same way for
/// magnitudes in 1e-5..1e16 but for a trailing `.0` on integers. The two may pick different
/// digits only when `x` lies exactly halfway between two shortest candidates (ryu rounds the
/// tie to even), which needs `x`'s exact decimal expansion to end one digit after them, at 18
/// significant digits or fewer; `x = m 2^-k` with `m` odd has `m 5^k`, at least `0.69 k`
/// digits, so with `k ≥ 27` binary digits after the point no tie exists. Anything else (fewer
/// binary fractional digits: integers, halves, …; zero, subnormals, non-finite values, an
/// exponent) goes through `Display` itself.
pub fn push_display(out: &mut String, x: f64, digits: &mut ryu::Buffer) {
    let bits = x.to_bits();
    let biased = ((bits >> 52) & 0x7ff) as i32;
    let mantissa = (bits & ((1 << 52) - 1)) | (1 << 52);
    // x = mantissa 2^(biased - 1075) for a normal x: the binary digits after the point.
    let fraction_bits = 1075 - biased - mantissa.trailing_zeros() as i32;
    if biased != 0 && biased != 0x7ff && fraction_bits >= 27 {
        let text = digits.format_finite(x);
        if !text.contains('e') {
            out.push_str(text);
            return;
        }
    }
    use std::fmt::Write as _;
    let _ = write!(out, "{x}");
}

impl Draws<'_> {
    pub(crate) fn real(&mut self) -> f64 {
        match self.rng.gen_range(0..4) {
            0 | 1 => REALS[self.rng.gen_range(0..REALS.len())],
            2 => self.rng.gen_range(-100.0..100.0),
            _ => {
                let e: f64 = self.rng.gen_range(-12.0..12.0);
                let sign = if self.rng.gen_bool(0.5) { 1.0 } else { -1.0 };
                sign * 10f64.powf(e)
            }
        }
    }

    pub(crate) fn int(&mut self) -> c_int {
        match self.rng.gen_range(0..3) {
            0 => self.rng.gen_range(1..=3),
            1 => [0, 4, -1, c_int::MAX, c_int::MIN][self.rng.gen_range(0..5)],
            _ => self.rng.gen(),
        }
    }

    /// A value reference: mostly one of the unit's `n` (`table(k)`), else anything.
    pub(crate) fn vr(&mut self, n: usize, table: impl Fn(usize) -> u32) -> u32 {
        if self.rng.gen_bool(0.9) {
            table(self.rng.gen_range(0..n))
        } else if self.rng.gen_bool(0.5) {
            self.rng.gen_range(0..300)
        } else {
            self.rng.gen()
        }
    }

    pub(crate) fn waypoints(&mut self) -> String {
        let n = self.rng.gen_range(0..20);
        let mut digits = ryu::Buffer::new();
        let mut pts: Vec<String> = (0..n)
            .map(|k| {
                // `"{x},{y},{z}"`, the draws in that order.
                let mut p = String::with_capacity(64);
                push_display(
                    &mut p,
                    k as f64 * self.rng.gen_range(1.0..80.0),
                    &mut digits,
                );
                p.push(',');
                push_display(&mut p, self.rng.gen_range(-50.0..50.0), &mut digits);
                p.push(',');
                push_display(&mut p, self.rng.gen_range(0.0..30.0), &mut digits);
                p
            })
            .collect();
        let mut s = pts.join(";");
        match self.rng.gen_range(0..6) {
            0 => {
                // Mutate a few bytes into other printable characters.
                let mut b = s.into_bytes();
                for _ in 0..self.rng.gen_range(1..4) {
                    if !b.is_empty() {
                        let k = self.rng.gen_range(0..b.len());
                        b[k] = b",;.-e#\n 0x9"[self.rng.gen_range(0..11)];
                    }
                }
                s = String::from_utf8_lossy(&b).into_owned();
            }
            1 => {
                s = (0..self.rng.gen_range(0..200))
                    .map(|_| self.rng.gen_range(1u8..128) as char)
                    .collect();
            }
            2 => {
                pts.push("nan,inf,-inf".into());
                s = pts.join(";");
            }
            _ => {}
        }
        s
    }

    /// Half the time, overwrite a few bytes of a serialized FMU state (and sometimes cut it
    /// short); whether it did.
    pub(crate) fn maybe_mutate(&mut self, b: &mut Vec<u8>) -> bool {
        let mutated = self.rng.gen_bool(0.5) && !b.is_empty();
        if mutated {
            for _ in 0..self.rng.gen_range(1..4) {
                let k = self.rng.gen_range(0..b.len());
                b[k] = self.rng.gen();
            }
            if self.rng.gen_bool(0.3) {
                b.truncate(self.rng.gen_range(0..b.len()));
            }
        }
        mutated
    }

    pub(crate) fn check(&mut self, what: &str, ok: bool, detail: impl FnOnce() -> String) {
        if !ok {
            let text = format!(
                "{}seed={} seq={} op={}: {what}: {}",
                self.tag,
                self.seed,
                self.seq,
                self.op,
                detail()
            );
            self.stats.violations.push(text);
        }
    }

    pub(crate) fn count(&mut self, s: c_int) {
        self.stats.executions += 1;
        if (0..6).contains(&s) {
            self.stats.statuses[s as usize] += 1;
        }
    }
}

struct Fuzzer<'a> {
    d: Draws<'a>,
}

impl Fuzzer<'_> {
    /// The invariants common to every call on `slot` that returned `s`.
    fn after(&mut self, slot: &mut Slot<'_>, f: Func, s: c_int, logged_before: usize) {
        self.d.count(s);
        let name = f.name();
        self.d
            .check("status in range", (OK..=ERROR).contains(&s), || {
                format!("{name} returned {}", abi::status_name(s))
            });
        let new: Vec<abi::Record> = slot.inst.log.records_since(logged_before);
        match slot.track {
            Track::Freed => {
                self.d.check("freed handle rejected", s == ERROR, || {
                    format!("{name} gave {s}")
                });
                self.d
                    .check("no log for a freed handle", new.is_empty(), || {
                        format!("{name} logged {:?}", new[0].message)
                    });
                return;
            }
            Track::Fatal => {
                self.d.check(
                    "calls after fmi2Fatal rejected",
                    s == ERROR || s == FATAL,
                    || format!("{name} gave {s}"),
                );
            }
            Track::Live(st) if !f.allowed_in(st) => {
                self.d.check("illegal call rejected", s == ERROR, || {
                    format!("{name} in {} gave {}", st.name(), abi::status_name(s))
                });
            }
            _ => {}
        }
        if s >= ERROR {
            self.d.check(
                "an error logs its reason",
                new.iter()
                    .any(|r| r.status >= ERROR && !r.message.is_empty()),
                || format!("{name} returned {} without a message", abi::status_name(s)),
            );
            slot.track = if s == FATAL {
                Track::Fatal
            } else {
                Track::Live(St::Error)
            };
        }
        if s == FATAL {
            slot.track = Track::Fatal;
        }
    }

    /// A call a sensible master would make next (moderate values, matching times), so that
    /// sequences get deep into stepping; `None` when there is no such call.
    fn guided(&mut self, slot: &mut Slot<'_>) -> Option<(Func, c_int)> {
        let u = slot.inst.unit;
        let plant = u.id == abi::PLANT;
        let Track::Live(st) = slot.track else {
            return matches!(slot.track, Track::Unknown).then(|| (Func::Reset, slot.inst.reset()));
        };
        Some(match st {
            St::Instantiated => match self.d.rng.gen_range(0..4) {
                0 if plant => {
                    let names = ["theta0", "q0", "u0", "z0", "phi0", "r0"];
                    let n = names[self.d.rng.gen_range(0..names.len())];
                    let v = if n == "theta0" && self.d.rng.gen_bool(0.3) {
                        std::f64::consts::FRAC_PI_2 - 10f64.powf(self.d.rng.gen_range(-6.0..0.0))
                    } else {
                        self.d.rng.gen_range(-3.0..3.0)
                    };
                    (Func::SetReal, slot.inst.set_real(&[u.vr(n)], &[v]))
                }
                0 if u.id == abi::SENSORS => {
                    // A preset (its rates make steps sample many instants), or one channel
                    // parameter, in or out of its range.
                    if self.d.rng.gen_bool(0.5) {
                        let v = self.d.rng.gen_range(0..=3);
                        (
                            Func::SetInteger,
                            slot.inst.set_integer(&[u.vr("preset")], &[v]),
                        )
                    } else {
                        let params: Vec<u32> = u
                            .vars
                            .iter()
                            .filter(|v| v.causality == "parameter" && v.name.contains('_'))
                            .map(|v| v.vr)
                            .collect();
                        let vr = params[self.d.rng.gen_range(0..params.len())];
                        let v = self.d.rng.gen_range(-0.5..2.0)
                            * 10f64.powf(self.d.rng.gen_range(-3.0..3.0));
                        (Func::SetReal, slot.inst.set_real(&[vr], &[v]))
                    }
                }
                0 => {
                    let text = self.d.waypoints();
                    (
                        Func::SetString,
                        slot.inst.set_string(&[u.vr("waypoints")], &[text.as_str()]),
                    )
                }
                1 if u.id == abi::CONTROLLER => {
                    let v = self.d.rng.gen_range(1..=3);
                    (
                        Func::SetInteger,
                        slot.inst.set_integer(&[u.vr("law")], &[v]),
                    )
                }
                _ => {
                    let s = slot.inst.setup(0.0, None);
                    if s < ERROR {
                        slot.time = 0.0;
                    }
                    (Func::SetupExperiment, s)
                }
            },
            St::InitializationMode => (Func::ExitInitializationMode, slot.inst.exit()),
            St::StepComplete => match self.d.rng.gen_range(0..3) {
                0 => {
                    let inputs: Vec<u32> = u
                        .vars
                        .iter()
                        .filter(|v| v.causality == "input")
                        .map(|v| v.vr)
                        .collect();
                    let vr = inputs[self.d.rng.gen_range(0..inputs.len())];
                    let v = self.d.rng.gen_range(-60.0..60.0)
                        * 10f64.powf(self.d.rng.gen_range(-3.0..0.0));
                    (Func::SetReal, slot.inst.set_real(&[vr], &[v]))
                }
                _ => {
                    let h = [0.02, 0.02, 0.1, 0.5, 5.0][self.d.rng.gen_range(0..5)];
                    let t = slot.time;
                    let s = slot.inst.do_step(t, h);
                    if s == OK {
                        slot.time = t + h;
                    }
                    (Func::DoStep, s)
                }
            },
            St::StepFailed | St::Terminated | St::Error => {
                if self.d.rng.gen_bool(0.5) {
                    (Func::Reset, slot.inst.reset())
                } else {
                    return None;
                }
            }
        })
    }

    fn op(&mut self, slots: &mut [Slot<'_>], foreign: (&str, Handle)) {
        let k = self.d.rng.gen_range(0..slots.len());
        let slot = &mut slots[k];
        let u = slot.inst.unit;
        let before = slot.inst.log.len();
        if self.d.rng.gen_bool(0.7) {
            if let Some((f, s)) = self.guided(slot) {
                let prior = slot.track;
                self.after(slot, f, s, before);
                self.transition(slot, prior, f, s, false);
                if f == Func::DoStep && s == OK {
                    let (so, v) = slot.inst.outputs();
                    self.d.count(so);
                    self.d.check(
                        "finite outputs after an OK step",
                        so != OK || v.iter().all(|x| x.is_finite()),
                        || format!("{}: {v:?}", u.id),
                    );
                    if so >= ERROR {
                        slot.track = Track::Live(St::Error);
                    }
                }
                self.d.op += 1;
                return;
            }
        }
        let choice = self.d.rng.gen_range(0..100);
        let mut went_error = false;
        let (f, s) = match choice {
            0..=3 => {
                let start = if self.d.rng.gen_bool(0.8) {
                    0.0
                } else {
                    self.d.real()
                };
                let stop = self.d.rng.gen_bool(0.5).then(|| self.d.real().abs());
                let s = slot.inst.setup(start, stop);
                if s < ERROR {
                    slot.time = start;
                }
                (Func::SetupExperiment, s)
            }
            4..=7 => (Func::EnterInitializationMode, slot.inst.enter()),
            8..=11 => (Func::ExitInitializationMode, slot.inst.exit()),
            12..=14 => (Func::Terminate, slot.inst.terminate()),
            15..=16 => (Func::Reset, slot.inst.reset()),
            17..=28 => {
                let n = self.d.rng.gen_range(1..4);
                let vrs: Vec<u32> = (0..n)
                    .map(|_| self.d.vr(u.vars.len(), |k| u.vars[k].vr))
                    .collect();
                let vals: Vec<f64> = (0..n).map(|_| self.d.real()).collect();
                (Func::SetReal, slot.inst.set_real(&vrs, &vals))
            }
            29..=36 => {
                let vrs: Vec<u32> = if self.d.rng.gen_bool(0.5) {
                    u.outputs()
                } else {
                    (0..self.d.rng.gen_range(1..4))
                        .map(|_| self.d.vr(u.vars.len(), |k| u.vars[k].vr))
                        .collect()
                };
                let (s, v) = slot.inst.get_real(&vrs);
                self.d.check(
                    "finite values after an OK fmi2GetReal",
                    s != OK || v.iter().all(|x| x.is_finite()),
                    || format!("{}: {vrs:?} = {v:?}", u.id),
                );
                (Func::GetReal, s)
            }
            37..=40 => {
                let (vr, v) = (self.d.vr(u.vars.len(), |k| u.vars[k].vr), self.d.int());
                (Func::SetInteger, slot.inst.set_integer(&[vr], &[v]))
            }
            41..=42 => {
                let vr = self.d.vr(u.vars.len(), |k| u.vars[k].vr);
                (Func::GetInteger, slot.inst.get_integer(&[vr]).0)
            }
            43..=46 => {
                let vr = if u.id == abi::CONTROLLER && self.d.rng.gen_bool(0.8) {
                    u.vr("waypoints")
                } else {
                    self.d.vr(u.vars.len(), |k| u.vars[k].vr)
                };
                let text = self.d.waypoints();
                (
                    Func::SetString,
                    slot.inst.set_string(&[vr], &[text.as_str()]),
                )
            }
            47 => {
                let vr = self.d.vr(u.vars.len(), |k| u.vars[k].vr);
                (Func::GetString, slot.inst.get_string(&[vr]).0)
            }
            48 => {
                let vr = self.d.vr(u.vars.len(), |k| u.vars[k].vr);
                let v = self.d.int();
                (Func::SetBoolean, slot.inst.set_boolean(&[vr], &[v]))
            }
            49..=68 => {
                let h = STEPS[self.d.rng.gen_range(0..STEPS.len())];
                let t = match self.d.rng.gen_range(0..10) {
                    0 => self.d.real(),
                    1 => slot.time - 0.02,
                    _ => slot.time,
                };
                let s = slot.inst.do_step(t, h);
                if s == OK && matches!(slot.track, Track::Live(St::StepComplete)) {
                    slot.time = t + h;
                }
                if s == OK {
                    let before_get = slot.inst.log.len();
                    let (so, v) = slot.inst.outputs();
                    self.d.count(so);
                    self.d.check(
                        "finite outputs after an OK step",
                        so != OK || v.iter().all(|x| x.is_finite()),
                        || format!("{}: t = {t}, h = {h}: {v:?}", u.id),
                    );
                    if so >= ERROR {
                        // The controller cannot compute its command from the inputs it holds:
                        // an error (logged) that moves it to the Error state.
                        let logged = slot.inst.log.records_since(before_get);
                        self.d.check(
                            "an error logs its reason",
                            logged.iter().any(|r| r.status >= ERROR),
                            || "fmi2GetReal after a step".into(),
                        );
                        went_error = true;
                    }
                }
                (Func::DoStep, s)
            }
            69..=72 => {
                let (s, st) = slot.inst.get_fmu_state();
                if s == OK {
                    slot.saved.push(Saved {
                        handle: st,
                        track: slot.track,
                        time: slot.time,
                    });
                }
                (Func::GetFMUstate, s)
            }
            73..=76 => {
                let pick = if slot.saved.is_empty() || self.d.rng.gen_bool(0.2) {
                    None
                } else {
                    Some(self.d.rng.gen_range(0..slot.saved.len()))
                };
                let h = pick.map_or(self.d.rng.gen::<usize>() as Handle, |i| {
                    slot.saved[i].handle
                });
                let s = slot.inst.set_fmu_state(h);
                if s == OK {
                    if let Some(i) = pick {
                        slot.track = slot.saved[i].track;
                        slot.time = slot.saved[i].time;
                    }
                }
                (Func::SetFMUstate, s)
            }
            77..=78 => {
                if slot.saved.is_empty() {
                    let mut h: Handle = std::ptr::null_mut();
                    (Func::FreeFMUstate, slot.inst.free_fmu_state(&mut h))
                } else {
                    let i = self.d.rng.gen_range(0..slot.saved.len());
                    let mut h = slot.saved[i].handle;
                    let s = slot.inst.free_fmu_state(&mut h);
                    if s == OK {
                        slot.saved.remove(i);
                    }
                    (Func::FreeFMUstate, s)
                }
            }
            79..=81 => {
                // Serialize a saved state, or deserialize (possibly mutated) bytes.
                if let (Some((bytes, track, time)), true) =
                    (slot.bytes.clone(), self.d.rng.gen_bool(0.6))
                {
                    let mut b = bytes;
                    let mutated = self.d.maybe_mutate(&mut b);
                    let (s, st) = slot.inst.deserialize(&b);
                    if s == OK {
                        let track = if mutated { Track::Unknown } else { track };
                        slot.saved.push(Saved {
                            handle: st,
                            track,
                            time,
                        });
                    }
                    (Func::DeSerializeFMUstate, s)
                } else if let Some(sv) = slot.saved.last() {
                    let (h, track, time) = (sv.handle, sv.track, sv.time);
                    let (s, b) = slot.inst.serialize(h);
                    if s == OK {
                        slot.bytes = Some((b, track, time));
                    }
                    (Func::SerializeFMUstate, s)
                } else {
                    (
                        Func::SerializedFMUstateSize,
                        slot.inst.serialize(std::ptr::null_mut()).0,
                    )
                }
            }
            82..=83 => {
                let kinds = [
                    kind::DO_STEP_STATUS,
                    kind::PENDING_STATUS,
                    kind::LAST_SUCCESSFUL_TIME,
                    kind::TERMINATED,
                    7,
                    -1,
                ];
                let k = kinds[self.d.rng.gen_range(0..kinds.len())];
                if self.d.rng.gen_bool(0.5) {
                    let (s, v) = slot.inst.real_status(k);
                    if s == OK {
                        self.d
                            .check("finite last successful time", v.is_finite(), || {
                                format!("{v}")
                            });
                    }
                    (Func::GetRealStatus, s)
                } else {
                    (Func::GetBooleanStatus, slot.inst.boolean_status(k).0)
                }
            }
            84..=90 => {
                // Any function with plausible arguments (including Model Exchange ones).
                let f = Func::ALL[self.d.rng.gen_range(0..Func::ALL.len())];
                let s = call_plausible(u, slot.inst.c, f);
                match (f, s, slot.track) {
                    (Func::SetupExperiment, OK | WARNING, _) => slot.time = 0.0,
                    (Func::DoStep, OK, Track::Live(St::StepComplete)) => slot.time = 0.02,
                    _ => {}
                }
                (f, s)
            }
            91..=93 => {
                // A handle of the other unit, or a bogus one: rejected, and nobody logs.
                let (fu, fc) = foreign;
                let h = if self.d.rng.gen_bool(0.5) && fu != u.id {
                    fc
                } else {
                    (self.d.rng.gen::<usize>() & !0xf) as Handle
                };
                let f = Func::ALL[self.d.rng.gen_range(0..Func::ALL.len())];
                let s = call_plausible(u, h, f);
                self.d.count(s);
                self.d
                    .check("foreign or bogus handle rejected", s == ERROR, || {
                        format!("{} {} gave {s}", u.id, f.name())
                    });
                self.d.check(
                    "no log for a foreign handle",
                    slot.inst.log.len() == before,
                    || "a live instance logged".into(),
                );
                self.d.op += 1;
                return;
            }
            94..=95 => {
                let names = ["logAll", "logEvents", "logStatusError", "bogus"];
                let n = names[self.d.rng.gen_range(0..names.len())];
                let c = std::ffi::CString::new(n).unwrap_or_default();
                let p = [c.as_ptr()];
                // SAFETY: one valid string.
                let s = unsafe {
                    (u.api.set_debug_logging)(
                        slot.inst.c,
                        c_int::from(self.d.rng.gen_bool(0.5)),
                        1,
                        p.as_ptr(),
                    )
                };
                (Func::SetDebugLogging, s)
            }
            _ => {
                if !matches!(slot.track, Track::Freed) {
                    slot.inst.free();
                    slot.track = Track::Freed;
                    self.d.count(OK);
                } else {
                    // Double free: nothing happens.
                    slot.inst.free_raw();
                    self.d.count(OK);
                }
                self.d.op += 1;
                return;
            }
        };
        let prior = slot.track;
        self.after(slot, f, s, before);
        self.transition(slot, prior, f, s, went_error);
        self.d.op += 1;
    }

    /// The life-cycle transition of a successful call.
    fn transition(
        &mut self,
        slot: &mut Slot<'_>,
        prior: Track,
        f: Func,
        s: c_int,
        went_error: bool,
    ) {
        if went_error {
            slot.track = Track::Live(St::Error);
        }
        if s < ERROR && prior != Track::Freed {
            let st = match (f, s) {
                (Func::EnterInitializationMode, _) => Some(St::InitializationMode),
                (Func::ExitInitializationMode, _) => Some(St::StepComplete),
                (Func::Terminate, _) => Some(St::Terminated),
                (Func::Reset, _) => {
                    slot.time = 0.0;
                    Some(St::Instantiated)
                }
                (Func::DoStep, abi::DISCARD) => Some(St::StepFailed),
                _ => None,
            };
            if let (Some(st), Track::Live(_) | Track::Unknown) = (st, slot.track) {
                if !went_error {
                    slot.track = Track::Live(st);
                }
            }
        }
    }
}

/// Run `sequences` sequences from `seed` in this process.
pub fn run(seed: u64, sequences: u64, progress: bool) -> Stats {
    let mut stats = Stats::default();
    let units = abi::all_units();
    for seq in 0..sequences {
        if progress {
            eprintln!("FUZZ-SEQ seed={seed} seq={seq}");
        }
        let mut f = Fuzzer {
            d: Draws {
                rng: ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ seq),
                stats: &mut stats,
                tag: "",
                seed,
                seq,
                op: 0,
            },
        };
        let n_inst = f.d.rng.gen_range(1..=3);
        let mut slots: Vec<Slot<'_>> = (0..n_inst)
            .map(|k| {
                let u = units[f.d.rng.gen_range(0..units.len())];
                let inst = u.instantiate(&format!("fuzz{seq}-{k}"));
                Slot {
                    inst,
                    track: Track::Live(St::Instantiated),
                    time: 0.0,
                    saved: Vec::new(),
                    bytes: None,
                }
            })
            .collect();
        f.d.stats.executions += n_inst as u64;
        // A live instance of the other unit than slot 0, for foreign-handle calls.
        let other = if slots[0].inst.unit.id == abi::PLANT {
            units[1]
        } else {
            units[0]
        };
        let foreign = other.instantiate("foreign");
        let ops = f.d.rng.gen_range(1..=MAX_OPS);
        for _ in 0..ops {
            f.op(&mut slots, (other.id, foreign.c));
        }
        // The foreign instance must be untouched: it is still Instantiated and logged nothing.
        let foreign_ok = foreign.log.is_empty() && foreign.setup(0.0, None) == OK;
        f.d.check("other unit's instance untouched", foreign_ok, || {
            format!("{:?}", foreign.messages())
        });
        stats.sequences += 1;
    }
    stats
}

/// What a child process did.
#[derive(Debug)]
pub struct ChildOutcome {
    /// Exit code (`None`: killed by a signal, or by us after the timeout).
    pub code: Option<i32>,
    /// The signal that ended it, if any.
    pub signal: Option<i32>,
    /// Killed after the timeout.
    pub timed_out: bool,
    /// Its standard output.
    pub stdout: String,
    /// Its standard error.
    pub stderr: String,
}

impl ChildOutcome {
    /// The last `FUZZ-SEQ` line (where a crash or hang happened).
    pub fn last_sequence(&self) -> Option<&str> {
        self.stderr
            .lines()
            .rev()
            .find(|l| l.starts_with("FUZZ-SEQ "))
            .map(|l| l.trim_start_matches("FUZZ-SEQ "))
    }
}

/// Run `cmd` with a timeout, capturing its output (drained on threads, so a chatty child
/// never blocks).
pub fn spawn_child(mut cmd: Command, timeout: Duration) -> std::io::Result<ChildOutcome> {
    use std::os::unix::process::ExitStatusExt;
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn()?;
    let mut out = child.stdout.take();
    let mut err = child.stderr.take();
    let t_out = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(o) = out.as_mut() {
            let _ = o.read_to_string(&mut s);
        }
        s
    });
    let t_err = std::thread::spawn(move || {
        let mut s = String::new();
        if let Some(e) = err.as_mut() {
            let _ = e.read_to_string(&mut s);
        }
        s
    });
    let start = Instant::now();
    let mut timed_out = false;
    let status = loop {
        if let Some(s) = child.try_wait()? {
            break s;
        }
        if start.elapsed() > timeout {
            timed_out = true;
            let _ = child.kill();
            break child.wait()?;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    Ok(ChildOutcome {
        code: status.code(),
        signal: status.signal(),
        timed_out,
        stdout: t_out.join().unwrap_or_default(),
        stderr: t_err.join().unwrap_or_default(),
    })
}
