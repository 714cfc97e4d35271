//! The `scenario-values` binary: `--help` prints the usage and writes nothing, an unknown flag
//! is a usage error (exit 2), and what it prints is E6's start values for a master without a
//! driver, the controller's law left to the law sets.

use std::path::Path;
use std::process::Command;

use scenario::{CurrentRoute, Scenario, Value};

const VALUES: &str = env!("CARGO_BIN_EXE_scenario-values");

#[test]
fn help_writes_nothing_and_a_bad_flag_exits_2() {
    let project = Path::new(env!("CARGO_MANIFEST_DIR")).parent().unwrap();
    cmdline::testing::assert_help_has_no_side_effects(VALUES, &["--help"], project);
    cmdline::testing::assert_usage_error(VALUES, &["--law"], "--law");
}

#[test]
fn it_prints_e6_with_the_scheduled_current_and_no_law() {
    let out = Command::new(VALUES).output().unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<Vec<&str>> = text.lines().map(|l| l.split('\t').collect()).collect();
    let expected: Vec<_> = Scenario::mss_remus100()
        .start_values_for(CurrentRoute::Scheduled)
        .into_iter()
        .filter(|v| v.name != "law")
        .collect();
    assert_eq!(lines.len(), expected.len());
    for (line, v) in lines.iter().zip(&expected) {
        assert_eq!(line.len(), 4, "{line:?}");
        assert_eq!(
            (line[0], line[2]),
            (v.unit.instance_name(), v.name.as_str())
        );
        match &v.value {
            Value::Real(x) => {
                assert_eq!(line[1], "Real");
                assert_eq!(line[3].parse::<f64>().unwrap().to_bits(), x.to_bits());
            }
            Value::Integer(i) => {
                assert_eq!((line[1], line[3]), ("Integer", i.to_string().as_str()))
            }
            Value::String(s) => assert_eq!((line[1], line[3]), ("String", s.as_str())),
        }
    }
    assert!(lines.iter().any(|l| l[2] == "current_schedule"));
}
