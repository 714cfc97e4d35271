//! The call-sequence fuzzer of [`crate::fuzz`] through the FMI 3.0 ABI of both units.
//!
//! Each sequence creates one to three Co-Simulation instances (of either unit) and makes up to
//! [`crate::fuzz::MAX_OPS`] calls: guided ones that a sensible master makes (so sequences get
//! deep into stepping) and random ones with values from the same pool of interesting numbers,
//! step sizes, times, waypoint strings, FMU states saved, restored, freed, bogus or mutated
//! when serialized, every `fmi3*` function with plausible arguments, foreign and bogus handles,
//! double frees. The oracle tracks each instance's state from the statuses and checks:
//!
//! 1. the status is one of `fmi3OK … fmi3Error` (never `fmi3Fatal`: no panic inside a unit);
//! 2. a call the Co-Simulation state machine forbids in the tracked state returns `fmi3Error`
//!    (the same rules as [`crate::matrix3`]);
//! 3. every `fmi3Error` logs a message (status Error) to that instance's logger;
//! 4. every `fmi3OK` `fmi3GetFloat64` gives finite values, in particular all outputs after
//!    every `fmi3OK` step;
//! 5. a freed handle, or a handle of the other unit, is rejected with `fmi3Error`, and no
//!    logger is called for it.

use std::ffi::c_int;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::abi::status_name;
use crate::abi3::{self, Handle, Instance, ERROR, OK};
use crate::fuzz::{Draws, Stats, MAX_OPS, STEPS};
use crate::matrix3::{functions, rule, Call, Kind, Rule, St3};

/// `fmi3Fatal`.
const FATAL: c_int = 4;

/// The oracle's idea of an instance's state.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Track {
    Live(St3),
    Fatal,
    Freed,
    /// Restored from a mutated serialized state: the state is not known.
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

struct Fuzzer<'a> {
    d: Draws<'a>,
    table: Vec<(&'static str, Kind, Call)>,
}

/// The oracle's kind of the function called by name.
fn kind_of(table: &[(&'static str, Kind, Call)], name: &str) -> Kind {
    table
        .iter()
        .find(|(n, _, _)| *n == name)
        .map_or(Kind::Other, |(_, k, _)| *k)
}

impl Fuzzer<'_> {
    /// The invariants common to every call of `name` on `slot` that returned `s`, and the
    /// life-cycle transition.
    fn after(&mut self, slot: &mut Slot<'_>, name: &str, s: c_int, logged_before: usize) {
        self.d.count(s);
        self.d
            .check("status in range", (OK..=ERROR).contains(&s), || {
                format!("{name} returned {}", status_name(s))
            });
        let new: Vec<crate::abi::Record> = slot.inst.log.records_since(logged_before);
        let prior = slot.track;
        match prior {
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
            Track::Fatal => self
                .d
                .check("calls after fmi3Fatal rejected", s >= ERROR, || {
                    format!("{name} gave {s}")
                }),
            Track::Live(st) if rule(kind_of(&self.table, name), st) != Rule::Open => {
                self.d.check("illegal call rejected", s == ERROR, || {
                    format!("{name} in {} gave {}", st.name(), status_name(s))
                });
            }
            _ => {}
        }
        if s >= ERROR {
            self.d.check(
                "an error logs its reason",
                new.iter()
                    .any(|r| r.status >= ERROR && !r.message.is_empty()),
                || format!("{name} returned {} without a message", status_name(s)),
            );
            slot.track = if s == FATAL {
                Track::Fatal
            } else {
                Track::Live(St3::Error)
            };
            return;
        }
        let next = match name {
            "fmi3EnterInitializationMode" => Some(St3::InitializationMode),
            "fmi3ExitInitializationMode" => Some(St3::StepMode),
            "fmi3Terminate" => Some(St3::Terminated),
            "fmi3Reset" => {
                slot.time = 0.0;
                Some(St3::Instantiated)
            }
            _ => None,
        };
        if let (Some(st), Track::Live(_) | Track::Unknown) = (next, prior) {
            slot.track = Track::Live(st);
        }
    }

    /// Read every output after an OK step: finite, or an error with a reason.
    fn outputs_after_step(&mut self, slot: &mut Slot<'_>, detail: &str) {
        let before = slot.inst.log.len();
        let (so, v) = slot.inst.outputs();
        self.d.count(so);
        self.d.check(
            "finite outputs after an OK step",
            so != OK || v.iter().all(|x| x.is_finite()),
            || format!("{}: {detail}: {v:?}", slot.inst.unit.id),
        );
        if so >= ERROR {
            let logged = slot.inst.log.records_since(before);
            self.d.check(
                "an error logs its reason",
                logged.iter().any(|r| r.status >= ERROR),
                || "fmi3GetFloat64 after a step".into(),
            );
            slot.track = Track::Live(St3::Error);
        }
    }

    /// A call a sensible master would make next; `None` when there is none.
    fn guided(&mut self, slot: &mut Slot<'_>) -> Option<(&'static str, c_int)> {
        let u = slot.inst.unit;
        let plant = u.id == abi3::plant().id;
        let Track::Live(st) = slot.track else {
            return matches!(slot.track, Track::Unknown).then(|| ("fmi3Reset", slot.inst.reset()));
        };
        Some(match st {
            St3::Instantiated => match self.d.rng.gen_range(0..4) {
                0 if plant => {
                    let names = ["theta0", "q0", "u0", "z0", "phi0", "r0"];
                    let n = names[self.d.rng.gen_range(0..names.len())];
                    let v = if n == "theta0" && self.d.rng.gen_bool(0.3) {
                        std::f64::consts::FRAC_PI_2 - 10f64.powf(self.d.rng.gen_range(-6.0..0.0))
                    } else {
                        self.d.rng.gen_range(-3.0..3.0)
                    };
                    ("fmi3SetFloat64", slot.inst.set_float64(&[u.vr(n)], &[v]))
                }
                0 if u.id == abi3::sensors().id => {
                    // A preset, or one channel parameter in or out of its range.
                    if self.d.rng.gen_bool(0.5) {
                        let v = self.d.rng.gen_range(0..=3);
                        ("fmi3SetInt32", slot.inst.set_int32(&[u.vr("preset")], &[v]))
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
                        ("fmi3SetFloat64", slot.inst.set_float64(&[vr], &[v]))
                    }
                }
                0 => {
                    let text = self.d.waypoints();
                    (
                        "fmi3SetString",
                        slot.inst.set_string(&[u.vr("waypoints")], &[text.as_str()]),
                    )
                }
                1 if u.id == abi3::controller().id => {
                    // Valid laws and a few beyond the declared range.
                    let v = self.d.rng.gen_range(0..=6);
                    ("fmi3SetInt32", slot.inst.set_int32(&[u.vr("law")], &[v]))
                }
                _ => {
                    slot.time = 0.0;
                    ("fmi3EnterInitializationMode", slot.inst.enter())
                }
            },
            St3::InitializationMode => ("fmi3ExitInitializationMode", slot.inst.exit()),
            St3::StepMode => match self.d.rng.gen_range(0..3) {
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
                    ("fmi3SetFloat64", slot.inst.set_float64(&[vr], &[v]))
                }
                _ => {
                    let h = [0.02, 0.02, 0.1, 0.5, 5.0][self.d.rng.gen_range(0..5)];
                    let t = slot.time;
                    let (s, last) = slot.inst.do_step(t, h);
                    if s == OK {
                        slot.time = t + h;
                    } else if s < ERROR && last.is_finite() {
                        slot.time = last;
                    }
                    ("fmi3DoStep", s)
                }
            },
            St3::Terminated | St3::Error => {
                if self.d.rng.gen_bool(0.5) {
                    ("fmi3Reset", slot.inst.reset())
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
            if let Some((name, s)) = self.guided(slot) {
                self.after(slot, name, s, before);
                if name == "fmi3DoStep" && s == OK {
                    self.outputs_after_step(slot, "guided step");
                }
                self.d.op += 1;
                return;
            }
        }
        let (name, s): (&'static str, c_int) = match self.d.rng.gen_range(0..100) {
            0..=7 => {
                let tol = self.d.rng.gen_bool(0.3).then(|| self.d.real());
                let start = if self.d.rng.gen_bool(0.8) {
                    0.0
                } else {
                    self.d.real()
                };
                let stop = self.d.rng.gen_bool(0.5).then(|| self.d.real().abs());
                let s = slot.inst.enter_with(tol, start, stop);
                if s < ERROR {
                    slot.time = start;
                }
                ("fmi3EnterInitializationMode", s)
            }
            8..=11 => ("fmi3ExitInitializationMode", slot.inst.exit()),
            12..=14 => ("fmi3Terminate", slot.inst.terminate()),
            15..=16 => ("fmi3Reset", slot.inst.reset()),
            17..=28 => {
                let n = self.d.rng.gen_range(1..4);
                let vrs: Vec<u32> = (0..n)
                    .map(|_| self.d.vr(u.vars.len(), |k| u.vars[k].vr))
                    .collect();
                let vals: Vec<f64> = (0..n).map(|_| self.d.real()).collect();
                ("fmi3SetFloat64", slot.inst.set_float64(&vrs, &vals))
            }
            29..=36 => {
                let vrs: Vec<u32> = if self.d.rng.gen_bool(0.5) {
                    u.outputs()
                } else {
                    (0..self.d.rng.gen_range(1..4))
                        .map(|_| self.d.vr(u.vars.len(), |k| u.vars[k].vr))
                        .collect()
                };
                let (s, v) = slot.inst.get_float64(&vrs);
                self.d.check(
                    "finite values after an OK fmi3GetFloat64",
                    s != OK || v.iter().all(|x| x.is_finite()),
                    || format!("{}: {vrs:?} = {v:?}", u.id),
                );
                ("fmi3GetFloat64", s)
            }
            37..=40 => {
                let vr = self.d.vr(u.vars.len(), |k| u.vars[k].vr);
                let v = [0, 1, 2, 3, 4, 5, -1, i32::MAX, i32::MIN][self.d.rng.gen_range(0..9)];
                ("fmi3SetInt32", slot.inst.set_int32(&[vr], &[v]))
            }
            41..=42 => {
                let vr = self.d.vr(u.vars.len(), |k| u.vars[k].vr);
                ("fmi3GetInt32", slot.inst.get_int32(&[vr]).0)
            }
            43..=46 => {
                let vr = if u.id == abi3::controller().id && self.d.rng.gen_bool(0.8) {
                    u.vr("waypoints")
                } else {
                    self.d.vr(u.vars.len(), |k| u.vars[k].vr)
                };
                let text = self.d.waypoints();
                (
                    "fmi3SetString",
                    slot.inst.set_string(&[vr], &[text.as_str()]),
                )
            }
            47 => {
                let vr = self.d.vr(u.vars.len(), |k| u.vars[k].vr);
                ("fmi3GetString", slot.inst.get_string(&[vr]).0)
            }
            48 => {
                let vr = self.d.vr(u.vars.len(), |k| u.vars[k].vr);
                let v = [0u8, 1, 2, 255][self.d.rng.gen_range(0..4)];
                ("fmi3SetBoolean", slot.inst.set_boolean(&[vr], &[v]))
            }
            49..=66 => {
                let h = STEPS[self.d.rng.gen_range(0..STEPS.len())];
                let t = match self.d.rng.gen_range(0..10) {
                    0 => self.d.real(),
                    1 => slot.time - 0.02,
                    _ => slot.time,
                };
                let (s, last) = slot.inst.do_step(t, h);
                let stepping = matches!(slot.track, Track::Live(St3::StepMode));
                if s == OK && stepping {
                    slot.time = t + h;
                } else if s < ERROR && stepping && last.is_finite() {
                    slot.time = last;
                }
                let prior = slot.track;
                self.after(slot, "fmi3DoStep", s, before);
                if s == OK && prior == Track::Live(St3::StepMode) {
                    self.outputs_after_step(slot, &format!("t = {t}, h = {h}"));
                }
                self.d.op += 1;
                return;
            }
            67..=70 => {
                let (s, st) = slot.inst.get_fmu_state();
                if s == OK {
                    slot.saved.push(Saved {
                        handle: st,
                        track: slot.track,
                        time: slot.time,
                    });
                }
                ("fmi3GetFMUState", s)
            }
            71..=74 => {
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
                        let prior = slot.track;
                        self.after(slot, "fmi3SetFMUState", s, before);
                        if prior != Track::Freed {
                            slot.track = slot.saved[i].track;
                            slot.time = slot.saved[i].time;
                        }
                        self.d.op += 1;
                        return;
                    }
                }
                ("fmi3SetFMUState", s)
            }
            75..=76 => {
                if slot.saved.is_empty() {
                    let mut h: Handle = std::ptr::null_mut();
                    ("fmi3FreeFMUState", slot.inst.free_fmu_state(&mut h))
                } else {
                    let i = self.d.rng.gen_range(0..slot.saved.len());
                    let mut h = slot.saved[i].handle;
                    let s = slot.inst.free_fmu_state(&mut h);
                    if s == OK {
                        slot.saved.remove(i);
                    }
                    ("fmi3FreeFMUState", s)
                }
            }
            77..=80 => {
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
                    ("fmi3DeserializeFMUState", s)
                } else if let Some(sv) = slot.saved.last() {
                    let (h, track, time) = (sv.handle, sv.track, sv.time);
                    let (s, b) = slot.inst.serialize(h);
                    if s == OK {
                        slot.bytes = Some((b, track, time));
                    }
                    ("fmi3SerializeFMUState", s)
                } else {
                    (
                        "fmi3SerializedFMUStateSize",
                        slot.inst.serialize(std::ptr::null_mut()).0,
                    )
                }
            }
            81..=89 => {
                // Any function with plausible arguments (Model Exchange and clock ones too).
                let (name, _, call) = self.table[self.d.rng.gen_range(0..self.table.len())];
                let s = call(u, slot.inst.c);
                match (name, s, slot.track) {
                    ("fmi3EnterInitializationMode", OK | 1, _) => slot.time = 0.0,
                    ("fmi3DoStep", OK, Track::Live(St3::StepMode)) => slot.time = 0.02,
                    _ => {}
                }
                (name, s)
            }
            90..=93 => {
                // A handle of the other unit, or a bogus one: rejected, and nobody logs.
                let (fu, fc) = foreign;
                let h = if self.d.rng.gen_bool(0.5) && fu != u.id {
                    fc
                } else {
                    (self.d.rng.gen::<usize>() & !0xf) as Handle
                };
                let (name, _, call) = self.table[self.d.rng.gen_range(0..self.table.len())];
                let s = call(u, h);
                self.d.count(s);
                self.d
                    .check("foreign or bogus handle rejected", s == ERROR, || {
                        format!("{} {name} gave {s}", u.id)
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
                let on = self.d.rng.gen_bool(0.5);
                ("fmi3SetDebugLogging", slot.inst.set_debug_logging(on, n))
            }
            _ => {
                if !matches!(slot.track, Track::Freed) {
                    slot.inst.free();
                    slot.track = Track::Freed;
                }
                // A second free of a freed handle is a call with an unknown handle: nothing
                // happens (checked by the calls that follow on this slot).
                self.d.count(OK);
                self.d.op += 1;
                return;
            }
        };
        self.after(slot, name, s, before);
        self.d.op += 1;
    }
}

/// Run `sequences` FMI 3 sequences from `seed` in this process.
pub fn run(seed: u64, sequences: u64, progress: bool) -> Stats {
    let mut stats = Stats::default();
    let [plant, controller] = abi3::units();
    let units = [plant, controller, abi3::sensors()];
    for seq in 0..sequences {
        if progress {
            eprintln!("FUZZ-SEQ fmi3 seed={seed} seq={seq}");
        }
        let mut f = Fuzzer {
            d: Draws {
                rng: ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x2545_f491_4f6c_dd1d) ^ seq),
                stats: &mut stats,
                tag: "fmi3 ",
                seed,
                seq,
                op: 0,
            },
            table: functions(),
        };
        let n_inst = f.d.rng.gen_range(1..=3);
        let mut slots: Vec<Slot<'_>> = (0..n_inst)
            .map(|k| {
                let u = units[f.d.rng.gen_range(0..units.len())];
                Slot {
                    inst: u.instantiate(&format!("fuzz3-{seq}-{k}"), false),
                    track: Track::Live(St3::Instantiated),
                    time: 0.0,
                    saved: Vec::new(),
                    bytes: None,
                }
            })
            .collect();
        f.d.stats.executions += n_inst as u64;
        let other = if slots[0].inst.unit.id == plant.id {
            controller
        } else {
            plant
        };
        let foreign = other.instantiate("foreign3", false);
        let ops = f.d.rng.gen_range(1..=MAX_OPS);
        for _ in 0..ops {
            f.op(&mut slots, (other.id, foreign.c));
        }
        // The foreign instance must be untouched: still Instantiated, nothing logged.
        let foreign_ok = foreign.log.is_empty() && foreign.enter() == OK;
        f.d.check("other unit's instance untouched", foreign_ok, || {
            format!("{:?}", foreign.messages())
        });
        stats.sequences += 1;
    }
    stats
}
