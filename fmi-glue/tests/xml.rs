//! modelDescription.xml and documentation: parse the writer's output back and check it against
//! the table and the FMI 2.0 rules.

mod common;

use std::collections::BTreeMap;

use common::*;
use fmi_glue::xml::{documentation_html, format_real, model_description_fmi2};
use fmi_glue::{Causality, CoSimModel, Initial, ModelInfo, VarKind, Variability, Variable};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;

type Attrs = BTreeMap<String, String>;

#[derive(Debug, Default)]
struct ScalarVariable {
    attrs: Attrs,
    type_name: String,
    type_attrs: Attrs,
}

#[derive(Debug, Default)]
struct Parsed {
    root: Attrs,
    cosim: Attrs,
    units: Vec<(String, Attrs)>,
    categories: Vec<String>,
    default_experiment: Attrs,
    vars: Vec<ScalarVariable>,
    outputs: Vec<Attrs>,
    initial_unknowns: Vec<Attrs>,
    derivatives: usize,
    elements: Vec<String>,
}

fn attrs(e: &BytesStart) -> Attrs {
    e.attributes()
        .map(|a| {
            let a = a.unwrap();
            (
                String::from_utf8(a.key.as_ref().to_vec()).unwrap(),
                a.unescape_value().unwrap().into_owned(),
            )
        })
        .collect()
}

fn parse(xml: &str) -> Parsed {
    let mut r = Reader::from_str(xml);
    let mut p = Parsed::default();
    let mut stack: Vec<String> = Vec::new();
    loop {
        let ev = r.read_event().unwrap();
        let (e, is_start) = match &ev {
            Event::Start(e) => (e.clone(), true),
            Event::Empty(e) => (e.clone(), false),
            Event::End(_) => {
                stack.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let name = String::from_utf8(e.name().as_ref().to_vec()).unwrap();
        let parent = stack.last().cloned().unwrap_or_default();
        let a = attrs(&e);
        if parent == "fmiModelDescription" {
            p.elements.push(name.clone());
        }
        match name.as_str() {
            "fmiModelDescription" => p.root = a,
            "CoSimulation" => p.cosim = a,
            "Unit" => p.units.push((a["name"].clone(), Attrs::new())),
            "BaseUnit" => p.units.last_mut().unwrap().1 = a,
            "Category" => p.categories.push(a["name"].clone()),
            "DefaultExperiment" => p.default_experiment = a,
            "ScalarVariable" => p.vars.push(ScalarVariable {
                attrs: a,
                ..Default::default()
            }),
            "Real" | "Integer" | "Boolean" | "String" if parent == "ScalarVariable" => {
                let v = p.vars.last_mut().unwrap();
                v.type_name = name.clone();
                v.type_attrs = a;
            }
            "Unknown" => match parent.as_str() {
                "Outputs" => p.outputs.push(a),
                "InitialUnknowns" => p.initial_unknowns.push(a),
                "Derivatives" => p.derivatives += 1,
                other => panic!("Unknown under {other}"),
            },
            _ => {}
        }
        if is_start {
            stack.push(name);
        }
    }
    assert!(stack.is_empty(), "unbalanced: {stack:?}");
    p
}

fn xml() -> String {
    model_description_fmi2(&Lag::INFO, Lag::VARIABLES).unwrap()
}

/// 1-based index of a value reference in the table.
fn index(vr: u32) -> usize {
    VARIABLES
        .iter()
        .position(|v| v.value_reference == vr)
        .unwrap()
        + 1
}

fn deps(list: &[u32]) -> String {
    let mut idx: Vec<usize> = list.iter().map(|&v| index(v)).collect();
    idx.sort();
    idx.iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

#[test]
fn header_and_capabilities() {
    let p = parse(&xml());
    assert_eq!(p.root["fmiVersion"], "2.0");
    assert_eq!(p.root["modelName"], "lag");
    assert_eq!(p.root["guid"], Lag::INSTANTIATION_TOKEN.as_str());
    assert_eq!(p.root["variableNamingConvention"], "flat");
    assert_eq!(p.root["numberOfEventIndicators"], "0");
    assert_eq!(p.root["version"], "1.0");
    assert!(!p.root.contains_key("generationDateAndTime"));
    assert_eq!(p.cosim["modelIdentifier"], "lag");
    for flag in [
        "canHandleVariableCommunicationStepSize",
        "canGetAndSetFMUstate",
        "canSerializeFMUstate",
        "providesDirectionalDerivative",
        "canNotUseMemoryManagementFunctions",
    ] {
        assert_eq!(p.cosim[flag], "true", "{flag}");
    }
    assert_eq!(p.cosim["canBeInstantiatedOnlyOncePerProcess"], "false");
    assert_eq!(p.default_experiment["startTime"], "0.0");
    assert_eq!(p.default_experiment["stopTime"], "10.0");
    assert_eq!(p.default_experiment["stepSize"], "0.01");
    for c in [
        "logEvents",
        "logStatusWarning",
        "logStatusDiscard",
        "logStatusError",
        "logStatusFatal",
        "logAll",
    ] {
        assert!(p.categories.iter().any(|x| x == c), "{c}");
    }
    // Element order of the FMI 2.0 schema.
    assert_eq!(
        p.elements,
        [
            "CoSimulation",
            "UnitDefinitions",
            "LogCategories",
            "DefaultExperiment",
            "ModelVariables",
            "ModelStructure"
        ]
    );
}

#[test]
fn model_variables_match_the_table() {
    let p = parse(&xml());
    assert_eq!(p.vars.len(), VARIABLES.len());
    for (sv, v) in p.vars.iter().zip(VARIABLES) {
        assert_eq!(sv.attrs["name"], v.name);
        assert_eq!(sv.attrs["valueReference"], v.value_reference.to_string());
        assert_eq!(sv.attrs["causality"], v.causality.as_str());
        assert_eq!(sv.attrs["variability"], v.variability.as_str());
        assert_eq!(sv.type_name, v.var_type().as_str());
        // FMI 2.0: start iff input/parameter or initial exact/approx; never for calculated.
        let must_have_start = matches!(v.causality, Causality::Input | Causality::Parameter)
            || matches!(
                v.effective_initial(),
                Some(Initial::Exact | Initial::Approx)
            );
        assert_eq!(
            sv.type_attrs.contains_key("start"),
            must_have_start,
            "{}",
            v.name
        );
        if v.causality == Causality::Independent {
            assert!(!sv.type_attrs.contains_key("start"));
            assert!(!sv.attrs.contains_key("initial"));
        }
        if let VarKind::Real { start, unit, .. } = v.kind {
            if must_have_start {
                assert_eq!(sv.type_attrs["start"].parse::<f64>().unwrap(), start);
            }
            assert_eq!(sv.type_attrs.get("unit").map(String::as_str), unit);
        }
    }
    let label = &p.vars[index(vr::LABEL) - 1];
    assert_eq!(
        label.type_attrs["start"], LABEL_START,
        "escaping round-trips"
    );
    let mode = &p.vars[index(vr::MODE) - 1];
    assert_eq!(
        (
            mode.type_attrs["min"].as_str(),
            mode.type_attrs["max"].as_str()
        ),
        ("1", "4")
    );
    let enabled = &p.vars[index(vr::ENABLED) - 1];
    assert_eq!(enabled.type_attrs["start"], "true");
    assert_eq!(p.vars[index(vr::TAU) - 1].type_attrs["min"], "1e-9");
}

#[test]
fn model_structure_indices_point_to_the_right_variables() {
    let p = parse(&xml());
    // Outputs: every output, in index order, each pointing at an output.
    let expected: Vec<usize> = VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    let got: Vec<usize> = p
        .outputs
        .iter()
        .map(|a| a["index"].parse().unwrap())
        .collect();
    assert_eq!(got, expected);
    for i in &got {
        assert_eq!(p.vars[i - 1].attrs["causality"], "output");
    }
    let dep_of = |list: &[Attrs], vr: u32| {
        list.iter()
            .find(|a| a["index"] == index(vr).to_string())
            .unwrap()
            .get("dependencies")
            .cloned()
    };
    assert_eq!(dep_of(&p.outputs, vr::X), Some(String::new()));
    assert_eq!(dep_of(&p.outputs, vr::STEPS), Some(String::new()));
    assert_eq!(dep_of(&p.outputs, vr::Y), Some(deps(&[vr::U])));
    // Every dependency of an output is an input.
    for a in &p.outputs {
        for d in a["dependencies"].split_whitespace() {
            let d: usize = d.parse().unwrap();
            assert_eq!(p.vars[d - 1].attrs["causality"], "input");
        }
    }

    // InitialUnknowns: outputs with initial approx/calculated and calculated parameters.
    let expected: Vec<usize> = VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| {
            (v.causality == Causality::Output
                && matches!(
                    v.effective_initial(),
                    Some(Initial::Calculated | Initial::Approx)
                ))
                || v.causality == Causality::CalculatedParameter
        })
        .map(|(i, _)| i + 1)
        .collect();
    let got: Vec<usize> = p
        .initial_unknowns
        .iter()
        .map(|a| a["index"].parse().unwrap())
        .collect();
    assert_eq!(got, expected);
    assert!(got.windows(2).all(|w| w[0] < w[1]), "index order");
    assert!(got.contains(&index(vr::RATE)));
    assert_eq!(dep_of(&p.initial_unknowns, vr::X), Some(deps(&[vr::X0])));
    assert_eq!(
        dep_of(&p.initial_unknowns, vr::RATE),
        Some(deps(&[vr::TAU]))
    );
    assert_eq!(
        dep_of(&p.initial_unknowns, vr::Y),
        None,
        "None = depends on all knowns"
    );
    assert_eq!(p.derivatives, 0);
}

#[test]
fn only_used_units_are_declared() {
    let p = parse(&xml());
    let names: Vec<&str> = p.units.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(names, ["s", "1/s"]);
    assert_eq!(p.units[0].1["s"], "1");
    assert_eq!(p.units[1].1["s"], "-1");
    assert_eq!(p.units[0].1.len(), 1, "zero exponents are omitted");
}

#[test]
fn output_is_deterministic_and_tracks_the_table() {
    assert_eq!(xml(), xml());
    // The guid in the XML is the compile-time token of the binary.
    let text = xml();
    assert!(text.contains(Lag::INSTANTIATION_TOKEN.as_str()));
    // A changed table gives a different guid.
    let mut vars = VARIABLES.to_vec();
    vars[1] = Variable::real_input("u", vr::U, 1.0);
    let other = model_description_fmi2(&Lag::INFO, &vars).unwrap();
    assert_ne!(parse(&other).root["guid"], parse(&text).root["guid"]);
}

#[test]
fn structured_naming_when_names_have_dots() {
    const V: &[Variable] = &[
        Variable::real_input("body.u", 0, 0.0),
        Variable::real_output("body.x", 1, 0.0).depends_on(&[]),
    ];
    let x = model_description_fmi2(&ModelInfo::new("m", "", "1"), V).unwrap();
    assert_eq!(parse(&x).root["variableNamingConvention"], "structured");
}

#[test]
fn invalid_tables_are_rejected_with_reasons() {
    let info = ModelInfo::new("m", "", "1");
    let real = |start| VarKind::Real {
        start,
        unit: None,
        min: None,
        max: None,
        nominal: None,
    };
    let cases: Vec<(Vec<Variable>, &str)> = vec![
        (
            vec![Variable::real_input("u", 0, 0.0).initial(Initial::Exact)],
            "initial=\"exact\" is not allowed",
        ),
        (
            vec![
                Variable::real_input("u", 0, 0.0),
                Variable::real_input("v", 0, 0.0),
            ],
            "value reference 0 of \"v\" is used twice",
        ),
        (
            vec![
                Variable::real_input("u", 0, 0.0),
                Variable::real_input("u", 1, 0.0),
            ],
            "name \"u\" is used twice",
        ),
        (
            vec![
                Variable::real_output("a", 0, 0.0),
                Variable::real_output("b", 1, 0.0).depends_on(&[0]),
            ],
            "is not an input",
        ),
        (
            vec![Variable::real_output("b", 1, 0.0).depends_on(&[7])],
            "dependency 7 is not in the table",
        ),
        (
            vec![Variable::new(
                "p",
                0,
                Causality::Parameter,
                Variability::Continuous,
                real(0.0),
            )],
            "not allowed by FMI 2.0",
        ),
        (
            vec![Variable::new(
                "i",
                0,
                Causality::Input,
                Variability::Continuous,
                VarKind::Integer {
                    start: 0,
                    min: None,
                    max: None,
                },
            )],
            "only Real variables can be continuous",
        ),
        (
            vec![Variable::real_input("u", 0, 0.0).unit("furlong")],
            "unit \"furlong\"",
        ),
        (
            vec![Variable::real_parameter("p", 0, 5.0).min(0.0).max(1.0)],
            "outside [min, max]",
        ),
        (
            vec![Variable::real_parameter("p", 0, f64::NAN)],
            "not finite",
        ),
        (
            vec![Variable::real_input("u", 0, 0.0).depends_on(&[])],
            "only meaningful for outputs",
        ),
        // A state derivative may depend on inputs and continuous states, not on parameters.
        (
            vec![
                Variable::real_output("x", 0, 0.0),
                Variable::real_parameter("k", 1, 1.0),
                Variable::real_state_derivative("der(x)", 2, 0).depends_on(&[0, 1]),
            ],
            "\"k\" is neither an input nor a continuous state",
        ),
    ];
    // ... and a derivative on its state and an input is a valid table.
    let ok = [
        Variable::real_input("u", 3, 0.0),
        Variable::real_output("x", 0, 0.0).depends_on(&[]),
        Variable::real_state_derivative("der(x)", 2, 0).depends_on(&[0, 3]),
    ];
    assert_eq!(fmi_glue::variables::validate_variables(&ok), Ok(()));
    for (vars, needle) in cases {
        let e = model_description_fmi2(&info, &vars).unwrap_err();
        assert!(
            e.iter().any(|m| m.contains(needle)),
            "{needle:?} not in {e:?}"
        );
    }
    let bad_id = ModelInfo::new("1abc", "", "1");
    let e = model_description_fmi2(&bad_id, &[Variable::real_input("u", 0, 0.0)]).unwrap_err();
    assert!(e[0].contains("not a valid C identifier"));
}

#[test]
fn reals_are_written_so_that_they_parse_back() {
    for x in [
        0.0,
        0.02,
        1e-7,
        1.0 / 3.0,
        400.0,
        -2.5e300,
        f64::MIN_POSITIVE,
    ] {
        assert_eq!(format_real(x).parse::<f64>().unwrap(), x);
    }
    assert_eq!(format_real(f64::INFINITY), "INF");
    assert_eq!(format_real(f64::NEG_INFINITY), "-INF");
    assert_eq!(format_real(f64::NAN), "NaN");
}

#[test]
fn documentation_page_lists_every_variable() {
    let html = documentation_html(&Lag::INFO, Lag::VARIABLES);
    assert!(html.starts_with("<!DOCTYPE html>"));
    for v in VARIABLES {
        assert!(
            html.contains(&format!("<code>{}</code>", v.name)),
            "{}",
            v.name
        );
    }
    assert!(
        html.contains("lag &lt;&amp;&gt; &quot;one&quot; 100%"),
        "escaped"
    );
    assert!(!html.contains("<&>"));
    assert!(html.contains(Lag::INSTANTIATION_TOKEN.as_str()));
}
