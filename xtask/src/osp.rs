//! The Open Simulation Platform's own system format, written beside the SSP: an
//! `OspSystemStructure.xml` (simulators, step size, connections) and, per unit, an
//! `<modelName>_OspModelDescription.xml` that groups its variables the way the OSP interface
//! specification (OSP-IS) types them, so the units drop into OSP tooling (libcosim, the OSP
//! validator, ospCaseBuilder).
//!
//! Both are derived from the units' FMI 2.0 model descriptions, never written by hand. What is
//! fixed here is only the meaning of the names the design fixes (DESIGN §6: the names other tools
//! bind to): which variables form the vehicle pose, its velocities, the actuator commands and so
//! on, and which OSP-IS group type each is. A group is written for a unit when the unit has all
//! of its variables, each with the unit of measure of the OSP-IS type (m, rad, m/s, rad/s, N) and
//! all with one causality; a unit with only part of a group, or with another unit of measure, is
//! an error, so the files cannot drift from the units.
//!
//! Connections are `VariableGroupConnection`s between the top-level groups that one unit has as
//! outputs and the other as inputs (pose, velocities and commands for the plant and the
//! controller: the same 15 connections as the SSP), an output group `measured_<g>` feeding an
//! input group `<g>` in place of `<g>` (the sensor unit: `OspSystemStructure_sensors.xml` wires
//! plant → sensors → controller, the same 27 connections as `auv_system_sensors.ssp`). libcosim resolves them through the model
//! descriptions, one level of nesting deep, and matches the variables by position, which the
//! shared group table keeps in step.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
use quick_xml::Writer;

use crate::ssp::{model_description_of, variables_from_fmi2_xml, Fmi2Variable};

const NS_OSP_MD: &str = "https://open-simulation-platform.com/OspModelDescription/1.0.1";
const NS_OSP_SS: &str = "http://opensimulationplatform.com/MSMI/OSPSystemStructure";

/// An OSP-IS variable-group type: its element name and the unit of measure its variables have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Kind {
    /// Element name in `OspModelDescription.xml`.
    pub element: &'static str,
    /// Unit of every variable of the group (the model description's `unit`).
    pub unit: &'static str,
}

pub const FORCE: Kind = Kind {
    element: "Force",
    unit: "N",
};
pub const LINEAR_VELOCITY: Kind = Kind {
    element: "LinearVelocity",
    unit: "m/s",
};
pub const ANGULAR_VELOCITY: Kind = Kind {
    element: "AngularVelocity",
    unit: "rad/s",
};
pub const LINEAR_DISPLACEMENT: Kind = Kind {
    element: "LinearDisplacement",
    unit: "m",
};
pub const ANGULAR_DISPLACEMENT: Kind = Kind {
    element: "AngularDisplacement",
    unit: "rad",
};

/// The order OSP-IS's schema gives the typed groups inside a `Generic` group (an `xs:sequence`).
const KIND_ORDER: [&str; 5] = [
    "Force",
    "LinearVelocity",
    "AngularVelocity",
    "LinearDisplacement",
    "AngularDisplacement",
];

/// A top-level `Generic` group of typed member groups.
#[derive(Clone, Copy, Debug)]
pub struct Group {
    /// Group name (what the connections refer to).
    pub name: &'static str,
    /// `(type, member group name, variables in order)`.
    pub members: &'static [(Kind, &'static str, &'static [&'static str])],
}

/// What the design's variable names mean, in OSP-IS terms. Member names are unique across the
/// table (libcosim finds nested groups by name).
pub const GROUPS: &[Group] = &[
    Group {
        name: "vehicle_pose",
        members: &[
            (LINEAR_DISPLACEMENT, "position_ned", &["x", "y", "z"]),
            (
                ANGULAR_DISPLACEMENT,
                "euler_angles",
                &["phi", "theta", "psi"],
            ),
        ],
    },
    Group {
        name: "vehicle_velocity",
        members: &[
            (LINEAR_VELOCITY, "body_linear_velocity", &["u", "v", "w"]),
            (ANGULAR_VELOCITY, "body_angular_velocity", &["p", "q", "r"]),
        ],
    },
    // The sensor unit's outputs: the same structure as the two groups above, each variable
    // `measured_` + the state's name.
    Group {
        name: "measured_vehicle_pose",
        members: &[
            (
                LINEAR_DISPLACEMENT,
                "measured_position_ned",
                &["measured_x", "measured_y", "measured_z"],
            ),
            (
                ANGULAR_DISPLACEMENT,
                "measured_euler_angles",
                &["measured_phi", "measured_theta", "measured_psi"],
            ),
        ],
    },
    Group {
        name: "measured_vehicle_velocity",
        members: &[
            (
                LINEAR_VELOCITY,
                "measured_body_linear_velocity",
                &["measured_u", "measured_v", "measured_w"],
            ),
            (
                ANGULAR_VELOCITY,
                "measured_body_angular_velocity",
                &["measured_p", "measured_q", "measured_r"],
            ),
        ],
    },
    Group {
        name: "actuator_commands",
        members: &[
            (FORCE, "propeller_thrust", &["thrust"]),
            (
                ANGULAR_DISPLACEMENT,
                "fin_angles",
                &["stern_plane", "rudder"],
            ),
        ],
    },
    Group {
        name: "ocean_current",
        members: &[(
            LINEAR_VELOCITY,
            "current_velocity_ned",
            &["current_north", "current_east", "current_down"],
        )],
    },
    Group {
        name: "path_reference",
        members: &[
            (
                LINEAR_DISPLACEMENT,
                "reference_position_ned",
                &["x_ref", "y_ref", "z_ref"],
            ),
            (
                ANGULAR_DISPLACEMENT,
                "reference_attitude",
                &["theta_ref", "psi_ref"],
            ),
            (LINEAR_VELOCITY, "reference_speed", &["u_ref"]),
        ],
    },
    Group {
        name: "path_errors",
        members: &[(
            LINEAR_DISPLACEMENT,
            "path_tracking_error",
            &["along_track_error", "cross_track_error", "vertical_error"],
        )],
    },
];

/// The groups a unit has, with the causality of their variables (`input` or `output`).
fn groups_of(unit: &str, vars: &[Fmi2Variable]) -> Result<Vec<(Group, String)>, String> {
    let by_name: BTreeMap<&str, &Fmi2Variable> =
        vars.iter().map(|v| (v.name.as_str(), v)).collect();
    let mut out = Vec::new();
    for g in GROUPS {
        let names: Vec<&str> = g.members.iter().flat_map(|m| m.2.iter().copied()).collect();
        let present: Vec<&str> = names
            .iter()
            .copied()
            .filter(|n| by_name.contains_key(n))
            .collect();
        if present.is_empty() {
            continue;
        }
        if present.len() != names.len() {
            return Err(format!(
                "{unit}: has {present:?} of OSP group `{}` but not all of {names:?}",
                g.name
            ));
        }
        let mut causality: Option<&str> = None;
        for (kind, member, vs) in g.members {
            for n in *vs {
                let v = by_name[n];
                if v.type_name != "Real" || v.unit.as_deref() != Some(kind.unit) {
                    return Err(format!(
                        "{unit}: `{n}` in OSP group {}/{member} ({}) must be Real in {}, is {} in {:?}",
                        g.name, kind.element, kind.unit, v.type_name, v.unit
                    ));
                }
                if !matches!(v.causality.as_str(), "input" | "output") {
                    return Err(format!(
                        "{unit}: `{n}` in OSP group {} is {}, not an input or output",
                        g.name, v.causality
                    ));
                }
                match causality {
                    None => causality = Some(v.causality.as_str()),
                    Some(c) if c != v.causality => {
                        return Err(format!(
                            "{unit}: OSP group {} mixes inputs and outputs (`{n}`)",
                            g.name
                        ))
                    }
                    Some(_) => {}
                }
            }
        }
        out.push((*g, causality.unwrap_or("output").to_string()));
    }
    Ok(out)
}

fn start(name: &str, attrs: &[(&str, &str)]) -> BytesStart<'static> {
    let mut e = BytesStart::new(name.to_string());
    for a in attrs {
        e.push_attribute(*a);
    }
    e
}

fn finish(w: Writer<Vec<u8>>) -> String {
    let mut text = String::from_utf8_lossy(&w.into_inner()).into_owned();
    text.push('\n');
    text
}

/// `<modelName>_OspModelDescription.xml` for a unit with these groups (no namespace prefix:
/// libcosim finds the elements by their plain tag names).
pub fn model_description(groups: &[(Group, String)]) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let mut ev = |e: Event<'_>| {
        let _ = w.write_event(e);
    };
    ev(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    ev(Event::Start(start(
        "OspModelDescription",
        &[("xmlns", NS_OSP_MD), ("version", "1.0")],
    )));
    ev(Event::Start(start("VariableGroups", &[])));
    for (g, _) in groups {
        ev(Event::Start(start("Generic", &[("name", g.name)])));
        let mut members: Vec<_> = g.members.to_vec();
        members.sort_by_key(|m| KIND_ORDER.iter().position(|k| *k == m.0.element));
        for (kind, member, vars) in members {
            ev(Event::Start(start(kind.element, &[("name", member)])));
            for v in vars {
                ev(Event::Empty(start(
                    "Variable",
                    &[("ref", v), ("unit", kind.unit)],
                )));
            }
            ev(Event::End(BytesEnd::new(kind.element)));
        }
        ev(Event::End(BytesEnd::new("Generic")));
    }
    ev(Event::End(BytesEnd::new("VariableGroups")));
    ev(Event::End(BytesEnd::new("OspModelDescription")));
    finish(w)
}

/// A unit in the OSP system: instance name, FMU file (relative to the structure file), step.
#[derive(Clone, Debug)]
pub struct Simulator {
    /// Instance name.
    pub name: String,
    /// FMU path relative to `OspSystemStructure.xml`.
    pub source: String,
    /// Its groups (from [`groups_of`]).
    pub groups: Vec<(Group, String)>,
}

/// `(output simulator, output group, input simulator, input group)`: each input group `g` of a
/// simulator is fed by the first other simulator with an output group `measured_g`, else by the
/// first with an output group `g` (the project's wiring rule, as for the SSP). Listed by source
/// simulator and group order.
pub fn group_connections(
    simulators: &[Simulator],
) -> Vec<(String, &'static str, String, &'static str)> {
    let mut feeds = Vec::new();
    for b in simulators {
        for (g, _) in b.groups.iter().filter(|(_, c)| c == "input") {
            let measured = format!("measured_{}", g.name);
            let source = [measured.as_str(), g.name].into_iter().find_map(|wanted| {
                simulators
                    .iter()
                    .filter(|a| a.name != b.name)
                    .find_map(|a| {
                        a.groups
                            .iter()
                            .find(|(h, c)| h.name == wanted && c == "output")
                            .map(|(h, _)| (a, h.name))
                    })
            });
            if let Some((a, from)) = source {
                feeds.push((a.name.clone(), from, b.name.clone(), g.name));
            }
        }
    }
    let mut out = Vec::new();
    for a in simulators {
        for (g, _) in &a.groups {
            out.extend(
                feeds
                    .iter()
                    .filter(|f| f.0 == a.name && f.1 == g.name)
                    .cloned(),
            );
        }
    }
    out
}

/// `OspSystemStructure.xml`: the simulators at `step` (s) with the fixed-step algorithm, the
/// group connections.
pub fn system_structure(simulators: &[Simulator], step: f64) -> String {
    let step = format!("{step:?}");
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let mut ev = |e: Event<'_>| {
        let _ = w.write_event(e);
    };
    ev(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    ev(Event::Start(start(
        "OspSystemStructure",
        &[("xmlns", NS_OSP_SS), ("version", "0.1")],
    )));
    // libcosim 0.11 refuses a structure without an explicit algorithm.
    for (tag, text) in [
        ("StartTime", "0.0"),
        ("BaseStepSize", step.as_str()),
        ("Algorithm", "fixedStep"),
    ] {
        ev(Event::Start(start(tag, &[])));
        ev(Event::Text(BytesText::new(text)));
        ev(Event::End(BytesEnd::new(tag)));
    }
    ev(Event::Start(start("Simulators", &[])));
    for s in simulators {
        ev(Event::Empty(start(
            "Simulator",
            &[
                ("name", s.name.as_str()),
                ("source", s.source.as_str()),
                ("stepSize", step.as_str()),
            ],
        )));
    }
    ev(Event::End(BytesEnd::new("Simulators")));
    ev(Event::Start(start("Connections", &[])));
    for (a, ga, b, gb) in group_connections(simulators) {
        ev(Event::Start(start("VariableGroupConnection", &[])));
        for (sim, g) in [(&a, ga), (&b, gb)] {
            ev(Event::Empty(start(
                "VariableGroup",
                &[("simulator", sim.as_str()), ("name", g)],
            )));
        }
        ev(Event::End(BytesEnd::new("VariableGroupConnection")));
    }
    ev(Event::End(BytesEnd::new("Connections")));
    ev(Event::End(BytesEnd::new("OspSystemStructure")));
    finish(w)
}

/// The OSP systems: (structure file, simulators as (instance name, modelIdentifier)). The
/// three-unit one puts the sensor unit between plant and controller.
pub const SYSTEMS: [(&str, &[(&str, &str)]); 2] = [
    (
        "OspSystemStructure.xml",
        &[("plant", "auv_plant"), ("controller", "auv_controller")],
    ),
    (
        "OspSystemStructure_sensors.xml",
        &[
            ("plant", "auv_plant"),
            ("sensors", "auv_sensors"),
            ("controller", "auv_controller"),
        ],
    ),
];

/// Writes, for every system of [`SYSTEMS`], `out/<structure file>`, and for every unit
/// `out/<modelName>_OspModelDescription.xml`, from the FMI 2 archives `out/<id>.fmu`. Returns
/// the paths.
pub fn write_system(out: &Path) -> Result<Vec<PathBuf>, String> {
    let mut paths = Vec::new();
    let mut written = std::collections::BTreeSet::new();
    for (file, members) in SYSTEMS {
        let mut simulators = Vec::new();
        for &(name, id) in members {
            let path = out.join(format!("{id}.fmu"));
            let fmu = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
            let xml = model_description_of(&fmu).map_err(|e| format!("{}: {e}", path.display()))?;
            let model_name = model_name_of(&xml)?;
            let groups = groups_of(id, &variables_from_fmi2_xml(&xml)?)?;
            // libcosim looks for `<modelName>_OspModelDescription.xml` beside the FMU.
            if written.insert(id) {
                let md = out.join(format!("{model_name}_OspModelDescription.xml"));
                paths.push(crate::fmu::write_atomically(
                    &md,
                    model_description(&groups).as_bytes(),
                )?);
            }
            simulators.push(Simulator {
                name: name.into(),
                source: format!("{id}.fmu"),
                groups,
            });
        }
        let structure = system_structure(&simulators, 0.02);
        paths.push(crate::fmu::write_atomically(
            &out.join(file),
            structure.as_bytes(),
        )?);
        println!(
            "wrote {} ({} group connections) and the units' OspModelDescription.xml",
            out.join(file).display(),
            group_connections(&simulators).len()
        );
    }
    Ok(paths)
}

fn model_name_of(xml: &str) -> Result<String, String> {
    let mut r = quick_xml::Reader::from_str(xml);
    loop {
        match r.read_event().map_err(|e| e.to_string())? {
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"fmiModelDescription" => {
                for a in e.attributes().flatten() {
                    if a.key.as_ref() == b"modelName" {
                        return Ok(a.unescape_value().map_err(|e| e.to_string())?.into_owned());
                    }
                }
                return Err("modelDescription.xml: no modelName".into());
            }
            Event::Eof => return Err("modelDescription.xml: no fmiModelDescription".into()),
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(name: &str, causality: &str, unit: &str) -> Fmi2Variable {
        Fmi2Variable {
            name: name.into(),
            causality: causality.into(),
            type_name: "Real".into(),
            unit: Some(unit.into()),
            ..Fmi2Variable::default()
        }
    }

    fn pose(causality: &str) -> Vec<Fmi2Variable> {
        let mut v: Vec<_> = ["x", "y", "z"]
            .iter()
            .map(|n| var(n, causality, "m"))
            .collect();
        v.extend(
            ["phi", "theta", "psi"]
                .iter()
                .map(|n| var(n, causality, "rad")),
        );
        v
    }

    #[test]
    fn groups_need_every_variable_with_its_unit_and_one_causality() {
        let g = groups_of("u", &pose("output")).unwrap();
        assert_eq!(g.len(), 1);
        assert_eq!((g[0].0.name, g[0].1.as_str()), ("vehicle_pose", "output"));
        let mut partial = pose("output");
        partial.pop();
        assert!(groups_of("u", &partial).unwrap_err().contains("not all"));
        let mut wrong_unit = pose("output");
        wrong_unit[0].unit = Some("ft".into());
        assert!(groups_of("u", &wrong_unit)
            .unwrap_err()
            .contains("must be Real in m"));
        let mut mixed = pose("output");
        mixed[1].causality = "input".into();
        assert!(groups_of("u", &mixed).unwrap_err().contains("mixes"));
        assert!(groups_of("u", &[var("unrelated", "output", "m")])
            .unwrap()
            .is_empty());
    }

    #[test]
    fn outputs_connect_to_the_same_group_as_inputs() {
        let a = Simulator {
            name: "a".into(),
            source: "a.fmu".into(),
            groups: groups_of("a", &pose("output")).unwrap(),
        };
        let b = Simulator {
            name: "b".into(),
            source: "b.fmu".into(),
            groups: groups_of("b", &pose("input")).unwrap(),
        };
        let c = group_connections(&[a.clone(), b.clone()]);
        assert_eq!(
            c,
            vec![("a".into(), "vehicle_pose", "b".into(), "vehicle_pose")]
        );
        // A sensor simulator between them: pose in, measured pose out, which feeds b.
        let mut sensed = pose("input");
        sensed.extend(pose("output").into_iter().map(|mut v| {
            v.name = format!("measured_{}", v.name);
            v
        }));
        let s = Simulator {
            name: "s".into(),
            source: "s.fmu".into(),
            groups: groups_of("s", &sensed).unwrap(),
        };
        assert_eq!(
            group_connections(&[a.clone(), s, b.clone()]),
            vec![
                ("a".into(), "vehicle_pose", "s".into(), "vehicle_pose"),
                (
                    "s".into(),
                    "measured_vehicle_pose",
                    "b".into(),
                    "vehicle_pose"
                ),
            ]
        );
        let s = system_structure(&[a.clone(), b], 0.02);
        assert!(s.contains("<BaseStepSize>0.02</BaseStepSize>"), "{s}");
        assert!(
            s.contains(r#"<Simulator name="a" source="a.fmu" stepSize="0.02"/>"#),
            "{s}"
        );
        assert!(
            s.contains(r#"<VariableGroup simulator="b" name="vehicle_pose"/>"#),
            "{s}"
        );
        let md = model_description(&a.groups);
        // Typed groups in the schema's order, each variable with its unit.
        let lin = md
            .find("<LinearDisplacement name=\"position_ned\">")
            .unwrap();
        let ang = md
            .find("<AngularDisplacement name=\"euler_angles\">")
            .unwrap();
        assert!(lin < ang, "{md}");
        assert!(md.contains(r#"<Variable ref="theta" unit="rad"/>"#), "{md}");
    }

    #[test]
    fn member_names_are_unique() {
        let mut names: Vec<&str> = GROUPS
            .iter()
            .flat_map(|g| std::iter::once(g.name).chain(g.members.iter().map(|m| m.1)))
            .collect();
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n);
    }
}
