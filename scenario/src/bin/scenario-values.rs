//! `scenario-values`: the values a master sets on the units to fly E6 (MSS's REMUS 100 mission)
//! from parameter values alone, its current read by the plant from its `current_schedule`
//! ([`CurrentRoute::Scheduled`]), for the packager's E6 parameter sets. One line per value,
//! tab-separated: `unit  kind  name  value` (kind `Real`, `Integer` or `String`; Reals in
//! shortest round-trip form). The controller's `law` is left out: the law sets choose it.

use clap::Parser;
use scenario::{CurrentRoute, Role, Scenario, Value};

/// Prints E6's start values for a master without a driver (the SSP's E6 parameter sets).
#[derive(Parser)]
#[command(name = "scenario-values", version)]
struct Cli {}

fn main() {
    let Cli {} = cmdline::parse();
    for v in Scenario::mss_remus100().start_values_for(CurrentRoute::Scheduled) {
        if v.unit == Role::Controller && v.name == "law" {
            continue;
        }
        let (kind, value) = match v.value {
            Value::Real(x) => ("Real", format!("{x:?}")),
            Value::Integer(i) => ("Integer", i.to_string()),
            Value::String(s) => ("String", s),
        };
        println!("{}\t{kind}\t{}\t{value}", v.unit.instance_name(), v.name);
    }
}
