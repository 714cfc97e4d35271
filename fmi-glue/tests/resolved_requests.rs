//! The Real getter and setter of a model that keeps its values in banks
//! (`CoSimModel::direct_real`), where the glue copies them and remembers repeated requests,
//! against the same model without banks, where every value goes through `get_real` /
//! `set_real`: for every sequence of calls both give the same statuses, values (bit for bit)
//! and messages. The sequences repeat requests (so the remembered path runs) and change what
//! a remembered request depends on: the set phase, the banks' contents and emptiness, a
//! non-finite value, the references, their order and number.

mod common;

use std::ffi::CString;

use common::{callbacks, Log};
use fmi_glue::fmi2::api;
use fmi_glue::fmi2::types::*;
use fmi_glue::{CoSimModel, DirectReal, Logger, ModelError, ModelInfo, StepOutcome, Variable};

const INPUTS: usize = 4;
/// `u0 … u3` (inputs), `p` (a fixed parameter: settable until initialization mode ends),
/// `y0 … y3` (outputs `2 u + p + steps`, computed once initialization mode has ended; until
/// then their bank is empty and they read 0), `s` (an output kept by the model only: the sum
/// of the inputs).
const VARIABLES: &[Variable] = &[
    Variable::real_input("u0", 1, 0.0),
    Variable::real_input("u1", 2, 0.0),
    Variable::real_input("u2", 3, 0.0),
    Variable::real_input("u3", 4, 0.0),
    Variable::real_parameter("p", 5, 1.0),
    Variable::real_output("y0", 10, 0.0).depends_on(&[1]),
    Variable::real_output("y1", 11, 0.0).depends_on(&[2]),
    Variable::real_output("y2", 12, 0.0).depends_on(&[3]),
    Variable::real_output("y3", 13, 0.0).depends_on(&[4]),
    Variable::real_output("s", 14, 0.0).depends_on(&[1, 2, 3, 4]),
];

/// The model; `DIRECT` says whether it declares its banks to the glue.
#[derive(Clone, Debug)]
struct Banked<const DIRECT: bool> {
    /// `u0 … u3`, `p`.
    settable: [f64; INPUTS + 1],
    outputs: Option<[f64; INPUTS]>,
    initialized: bool,
    steps: f64,
}

impl<const DIRECT: bool> CoSimModel for Banked<DIRECT> {
    const INFO: ModelInfo = ModelInfo::new("banked", "values in banks", "1");
    const VARIABLES: &'static [Variable] = VARIABLES;

    fn new() -> Self {
        Banked {
            settable: [0.0, 0.0, 0.0, 0.0, 1.0],
            outputs: None,
            initialized: false,
            steps: 0.0,
        }
    }

    fn get_real(&self, vr: u32) -> Result<f64, String> {
        let i = vr as usize;
        match vr {
            1..=5 => Ok(self.settable[i - 1]),
            10..=13 => Ok(self.outputs.map_or(0.0, |o| o[i - 10])),
            14 => Ok(self.settable[..INPUTS].iter().sum()),
            _ => Err(fmi_glue::no_such_variable(vr)),
        }
    }

    fn set_real(&mut self, vr: u32, v: f64) -> Result<(), String> {
        if !v.is_finite() {
            return Err(format!("{v} is not a finite value"));
        }
        match vr {
            1..=5 => self.settable[vr as usize - 1] = v,
            _ => return Err(fmi_glue::no_such_variable(vr)),
        }
        self.outputs = None;
        Ok(())
    }

    fn direct_real(position: usize) -> Option<DirectReal> {
        match position {
            _ if !DIRECT => None,
            0..=4 => DirectReal::at(DirectReal::SETTABLE, position),
            5..=8 => DirectReal::at(DirectReal::COMPUTED, position - 5),
            _ => None,
        }
    }

    fn real_banks(&self) -> [&[f64]; 2] {
        [
            &self.settable,
            self.outputs.as_ref().map_or(&[], |o| &o[..]),
        ]
    }

    fn settable_bank(&mut self) -> &mut [f64] {
        &mut self.settable
    }

    fn settable_bank_written(&mut self) {
        self.outputs = None;
    }

    fn exit_initialization(&mut self, _: &Logger) -> Result<(), ModelError> {
        self.initialized = true;
        Ok(())
    }

    fn calculate_values(&mut self, _: &Logger) -> Result<(), ModelError> {
        if self.initialized {
            let [u0, u1, u2, u3, p] = self.settable;
            let y = |u: f64| 2.0 * u + p + self.steps;
            self.outputs = Some([y(u0), y(u1), y(u2), y(u3)]);
        }
        Ok(())
    }

    fn do_step(&mut self, _: f64, _: f64, _: &Logger) -> Result<StepOutcome, ModelError> {
        self.steps += 1.0;
        self.outputs = None;
        Ok(StepOutcome::Complete)
    }
}

/// One call of a test sequence.
#[derive(Clone, Debug)]
enum Call {
    Get(Vec<u32>),
    Set(Vec<u32>, Vec<f64>),
    /// Setup and enter initialization mode.
    Enter,
    /// Exit initialization mode.
    Exit,
    Step,
    Reset,
}

/// What a call gave: its status, the values read (as bits) and the messages it logged.
type Outcome = (i32, Vec<u64>, Vec<String>);

/// Runs `calls` on a new instance of `M` and returns each call's outcome.
fn run<M: CoSimModel>(calls: &[Call]) -> Vec<Outcome> {
    let log = Box::<Log>::default();
    let cb = callbacks(&log);
    let name = CString::new("unit").unwrap();
    let token = CString::new(M::INSTANTIATION_TOKEN.as_str()).unwrap();
    // SAFETY: valid strings and callbacks that outlive the instance.
    let c = unsafe {
        api::instantiate::<M>(
            name.as_ptr(),
            fmi2CoSimulation,
            token.as_ptr(),
            std::ptr::null(),
            &cb,
            fmi2False,
            fmi2True,
        )
    };
    assert!(!c.is_null());
    let mut t = 0.0;
    let mut outcomes = Vec::new();
    for call in calls {
        let seen = log.records.lock().unwrap().len();
        let mut values = Vec::new();
        // SAFETY: arrays of the lengths passed, a live instance.
        let status = unsafe {
            match call {
                Call::Get(vrs) => {
                    values = vec![f64::NAN; vrs.len()];
                    api::get_real::<M>(c, vrs.as_ptr(), vrs.len(), values.as_mut_ptr())
                }
                Call::Set(vrs, x) => api::set_real::<M>(c, vrs.as_ptr(), vrs.len(), x.as_ptr()),
                Call::Enter => {
                    let s = api::setup_experiment::<M>(c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
                    assert_eq!(s, fmi2Status::OK);
                    api::enter_initialization_mode::<M>(c)
                }
                Call::Exit => api::exit_initialization_mode::<M>(c),
                Call::Step => {
                    t += 0.5;
                    api::do_step::<M>(c, t - 0.5, 0.5, fmi2True)
                }
                Call::Reset => {
                    t = 0.0;
                    api::reset::<M>(c)
                }
            }
        };
        let messages = log.records.lock().unwrap()[seen..]
            .iter()
            .map(|r| r.message.clone())
            .collect();
        outcomes.push((
            status as i32,
            values.iter().map(|x| x.to_bits()).collect(),
            messages,
        ));
    }
    // SAFETY: a live instance, freed once.
    unsafe { api::free_instance::<M>(c) };
    outcomes
}

/// Runs `calls` with and without banks; both must give the same outcomes. Returns them.
fn same_with_and_without_banks(calls: &[Call]) -> Vec<Outcome> {
    let banked = run::<Banked<true>>(calls);
    let plain = run::<Banked<false>>(calls);
    for (k, (b, p)) in banked.iter().zip(&plain).enumerate() {
        assert_eq!(
            b, p,
            "call {k} ({:?}): with banks {b:?}, without {p:?}",
            calls[k]
        );
    }
    banked
}

fn get(vrs: &[u32]) -> Call {
    Call::Get(vrs.to_vec())
}

fn set(vrs: &[u32], x: &[f64]) -> Call {
    Call::Set(vrs.to_vec(), x.to_vec())
}

/// `calls`, each twice in a row (the second is the remembered request).
fn twice(calls: &[Call]) -> Vec<Call> {
    calls.iter().flat_map(|c| [c.clone(), c.clone()]).collect()
}

const OUTPUTS: [u32; 4] = [10, 11, 12, 13];
const ALL_SETTABLE: [u32; 5] = [1, 2, 3, 4, 5];

#[test]
fn repeated_requests_read_and_set_what_the_model_holds() {
    let mut calls = twice(&[set(&ALL_SETTABLE, &[0.5, -1.0, 2.0, 3.5, 0.25])]);
    calls.push(Call::Enter);
    // Not computed in initialization mode: the outputs' bank is empty.
    calls.extend(twice(&[
        get(&OUTPUTS),
        set(&ALL_SETTABLE, &[1.5, -2.0, 2.5, 4.5, 0.75]),
        get(&OUTPUTS),
        get(&ALL_SETTABLE),
    ]));
    calls.push(Call::Exit);
    for k in 0..3 {
        let x = f64::from(k);
        calls.extend(twice(&[
            get(&OUTPUTS),
            get(&[12, 10]),
            // A value the model keeps itself after two from banks.
            get(&[12, 10, 14]),
            get(&[13, 11, 1, 5]),
            // Element 0 of one bank, then elements 1 and 2 of the other.
            get(&[1, 11, 12]),
            set(&[1, 2, 3, 4], &[x, -x, 1.5 * x, 7.0]),
            get(&OUTPUTS),
            set(&[4, 3], &[x + 0.5, -2.0]),
            set(&[2, 2], &[x, 9.0]),
            get(&[10, 10, 11]),
            get(&[11, 12, 13]),
            get(&[10, 11, 12]),
        ]));
        calls.push(Call::Step);
    }
    // Back before initialization: the outputs' bank is empty again, the inputs settable.
    calls.push(Call::Reset);
    calls.extend(twice(&[set(&ALL_SETTABLE, &[1.0, 2.0, 3.0, 4.0, 5.0])]));
    calls.push(Call::Enter);
    // The last two requests of the loop are the remembered ones.
    calls.extend(twice(&[
        get(&[10, 11, 12]),
        get(&[11, 12, 13]),
        get(&OUTPUTS),
        get(&ALL_SETTABLE),
    ]));
    let outcomes = same_with_and_without_banks(&calls);
    assert!(
        outcomes.iter().all(|(status, ..)| *status == 0),
        "{outcomes:?}"
    );
    // The outputs after the last step were read (and moved with the inputs and steps).
    let reads: Vec<&Vec<u64>> = outcomes
        .iter()
        .zip(&calls)
        .filter(|(_, c)| matches!(c, Call::Get(v) if v[..] == OUTPUTS))
        .map(|(o, _)| &o.1)
        .collect();
    assert!(reads.windows(2).any(|w| w[0] != w[1]));
}

#[test]
fn a_remembered_set_in_another_phase_is_checked_again() {
    // `p` may be set until initialization mode ends; after it, the same request fails at `p`.
    let mut calls = twice(&[set(&[1, 5], &[0.5, 2.0])]);
    calls.push(Call::Enter);
    calls.extend(twice(&[set(&[1, 5], &[0.5, 2.0])]));
    calls.push(Call::Exit);
    calls.push(set(&[1, 5], &[0.5, 2.0]));
    let outcomes = same_with_and_without_banks(&calls);
    let last = outcomes.last().unwrap();
    assert_eq!(last.0, fmi2Status::Error as i32);
    assert!(
        last.2.iter().any(|m| m.contains("value reference 5")),
        "{last:?}"
    );
}

#[test]
fn a_remembered_set_with_a_value_that_is_not_finite_reports_it() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut calls = vec![Call::Enter, Call::Exit];
        calls.extend(twice(&[set(&[1, 2, 3, 4], &[1.0, 2.0, 3.0, 4.0])]));
        calls.push(set(&[1, 2, 3, 4], &[5.0, 6.0, bad, 8.0]));
        calls.push(get(&[1, 2, 3, 4]));
        let outcomes = same_with_and_without_banks(&calls);
        let failed = &outcomes[outcomes.len() - 2];
        assert_eq!(failed.0, fmi2Status::Error as i32);
        assert!(
            failed.2.iter().any(|m| m.contains("value reference 3")),
            "{failed:?}"
        );
    }
}

#[test]
fn a_remembered_get_with_other_references_fails_at_the_first_bad_one() {
    for bad in [
        vec![10, 11, 99],
        vec![10, 11, 12, 13, 99],
        vec![99, 10],
        vec![10, 0],
    ] {
        let mut calls = vec![Call::Enter, Call::Exit];
        calls.extend(twice(&[get(&OUTPUTS), get(&[10, 11])]));
        calls.push(Call::Get(bad));
        let outcomes = same_with_and_without_banks(&calls);
        let failed = outcomes.last().unwrap();
        assert_eq!(failed.0, fmi2Status::Error as i32);
        assert!(
            failed
                .2
                .iter()
                .any(|m| m.contains("unknown value reference")),
            "{failed:?}"
        );
    }
}

#[test]
fn a_remembered_set_with_other_references_fails_at_the_first_bad_one() {
    for bad in [vec![1, 2, 10], vec![1, 2, 3, 4, 14], vec![10, 1]] {
        let mut calls = vec![Call::Enter, Call::Exit];
        calls.extend(twice(&[set(&[1, 2, 3, 4], &[1.0, 2.0, 3.0, 4.0])]));
        let values = vec![1.5; bad.len()];
        calls.push(Call::Set(bad, values));
        let outcomes = same_with_and_without_banks(&calls);
        let failed = outcomes.last().unwrap();
        assert_eq!(failed.0, fmi2Status::Error as i32);
    }
}
