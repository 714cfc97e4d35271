//! The SSP 1.0 system files `auv_system.ssp` (plant and controller) and `auv_system_sensors.ssp`
//! (plant, sensor unit, controller): zips with `SystemStructure.ssd` (written with quick-xml) and
//! the FMUs under `resources/`.
//!
//! The systems are derived from the units' own FMI 2.0 `modelDescription.xml`s, not written by
//! hand: each input is fed by the output of its name in another component, an output
//! `measured_<name>` taking precedence ([`connections_by_name`]). For the plant and the
//! controller: 12 states one way, 3 commands the other, 15 in all; with the sensor unit the
//! plant's 12 states feed the sensors, whose 12 `measured_` outputs feed the controller (27). The
//! connectors of a component are its outputs and its *connected* inputs. Unconnected inputs (the
//! plant's ocean current) are left out on purpose: they keep their start values, and an SSP
//! master such as fmpy's `simulate_ssp` expects every declared input connector to be connected.
//! Connector types are given (`ssc:Real`, `ssc:Integer`, `ssc:Boolean`, `ssc:String`) without
//! units, so the SSD needs no unit definitions.
//!
//! Vendor annotations (SSP 1.0 allows them on the system and the default experiment), so that the
//! file loads unmodified in the masters that need one:
//! - `org.openmodelica` on the `ssd:System` (first annotation: OMSimulator reads only the first
//!   one), `oms:Annotations / oms:SimulationInformation / oms:FixedStepMaster`: OMSimulator's
//!   SSP 1.0 importer takes the system type from it and fails to add a system without one;
//! - `org.openmodelica` on the `ssd:DefaultExperiment` (`oms:SimulationInformation`): without an
//!   `ssc:Annotation` there, OMSimulator takes the file for its old draft format and warns
//!   "Wrong/deprecated content";
//! - `com.opensimulationplatform` on the default experiment (`osp:Algorithm /
//!   osp:FixedStepAlgorithm baseStepSize`): libcosim then steps at the units' 0.02 s without being
//!   told.
//!
//! Parameter sets: one `resources/<name>.ssv` per controller law (`law` is the set's only
//! parameter). The laws and their names are those of the controller's `law` range and
//! description in its model description (the control crate's catalogue), so a new law gets its
//! set with no edit here. Only the default law's set is bound to the controller, once: with several
//! bindings of one component the tools disagree on what applies (SSP 1.0: the later binding wins;
//! libcosim: the first; OMSimulator's command line: sorted by file name), with one they all apply
//! the same. The other sets are selected the way README's "Selecting a controller law" says for
//! each tool. E6 ships as two more unbound sets, `e6_mss_remus100_plant.ssv` and
//! `e6_mss_remus100_controller.ssv` ([`e6_set_name`]): the scenario crate's start values for
//! E6 with the plant reading its current from `current_schedule`, printed by its
//! `scenario-values` binary, so a master that drives no inputs flies E6 from the SSP alone.

use std::collections::BTreeSet;

use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;

use crate::fmu::zip_entries;

const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";

/// One variable of a component, as the SSD needs it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Port {
    /// Variable name.
    pub name: String,
    /// `input` or `output`.
    pub causality: String,
    /// `Real`, `Integer`, `Boolean` or `String` (FMI 2 element name).
    pub type_name: String,
}

/// A component of the system: its element name, the FMU inside the SSP and its ports.
#[derive(Clone, Debug)]
pub struct Component {
    /// Element name in the SSD (unique in the system).
    pub name: String,
    /// Path of the FMU inside the SSP archive, e.g. `resources/auv_plant.fmu`.
    pub source: String,
    /// The FMU's inputs and outputs.
    pub ports: Vec<Port>,
    /// The `.fmu` bytes.
    pub fmu: Vec<u8>,
}

/// A connection `(start element, start connector, end element, end connector)`.
pub type Connection = (String, String, String, String);

/// One ScalarVariable of an FMI 2.0 `modelDescription.xml`, the attributes the system files need.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Fmi2Variable {
    /// Variable name.
    pub name: String,
    /// `causality` (default `local`).
    pub causality: String,
    /// `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub type_name: String,
    /// The type element's `unit`, if any.
    pub unit: Option<String>,
    /// The type element's `min`, if any (as written).
    pub min: Option<String>,
    /// The type element's `max`, if any.
    pub max: Option<String>,
    /// The type element's `start`, if any.
    pub start: Option<String>,
    /// The variable's `description`, if any.
    pub description: Option<String>,
}

/// Every ScalarVariable of an FMI 2.0 `modelDescription.xml`, in file order.
pub fn variables_from_fmi2_xml(xml: &str) -> Result<Vec<Fmi2Variable>, String> {
    let bad = |e: &dyn std::fmt::Display| format!("modelDescription.xml: {e}");
    let mut r = quick_xml::Reader::from_str(xml);
    let mut vars = Vec::new();
    let mut current: Option<Fmi2Variable> = None;
    loop {
        match r.read_event().map_err(|e| bad(&e))? {
            Event::Start(e) | Event::Empty(e) => {
                let tag = e.name().as_ref().to_vec();
                let mut attrs = Vec::new();
                for a in e.attributes() {
                    let a = a.map_err(|e| bad(&e))?;
                    let v = a.unescape_value().map_err(|e| bad(&e))?.into_owned();
                    attrs.push((a.key.as_ref().to_vec(), v));
                }
                let get = |k: &[u8]| attrs.iter().find(|a| a.0 == k).map(|a| a.1.clone());
                if tag == b"ScalarVariable" {
                    current = Some(Fmi2Variable {
                        name: get(b"name").unwrap_or_default(),
                        causality: get(b"causality").unwrap_or_else(|| "local".into()),
                        description: get(b"description"),
                        ..Fmi2Variable::default()
                    });
                } else if let Some(mut v) = current.take() {
                    v.type_name = String::from_utf8_lossy(&tag).into_owned();
                    v.unit = get(b"unit");
                    v.min = get(b"min");
                    v.max = get(b"max");
                    v.start = get(b"start");
                    vars.push(v);
                }
            }
            Event::Eof => return Ok(vars),
            _ => {}
        }
    }
}

/// Inputs and outputs of an FMI 2.0 `modelDescription.xml` (ScalarVariables in file order).
fn ports_from_fmi2_xml(xml: &str) -> Result<Vec<Port>, String> {
    Ok(variables_from_fmi2_xml(xml)?
        .into_iter()
        .filter(|v| matches!(v.causality.as_str(), "input" | "output"))
        .map(|v| Port {
            name: v.name,
            causality: v.causality,
            type_name: v.type_name,
        })
        .collect())
}

/// The prefix of a measured signal: an input `n` is fed by an output `measured_n` when one
/// exists (the sensor unit between plant and controller), else by an output `n`.
pub const MEASURED_PREFIX: &str = "measured_";

/// The connections by name: each input `n` of each component is fed by the first other
/// component with an output `measured_n`, or failing that by the first with an output `n` (the
/// project's wiring rule, as the Rust master's `connect_system`). Listed by source component and
/// port order; an input nothing feeds is left unconnected. A type mismatch is an error.
pub fn connections_by_name(components: &[Component]) -> Result<Vec<Connection>, String> {
    let mut feeds = Vec::new();
    for b in components {
        for q in b.ports.iter().filter(|q| q.causality == "input") {
            let measured = format!("{MEASURED_PREFIX}{}", q.name);
            let source = [measured.as_str(), q.name.as_str()]
                .into_iter()
                .find_map(|wanted| {
                    components
                        .iter()
                        .filter(|a| a.name != b.name)
                        .find_map(|a| {
                            a.ports
                                .iter()
                                .find(|p| p.causality == "output" && p.name == wanted)
                                .map(|p| (a, p))
                        })
                });
            if let Some((a, p)) = source {
                if q.type_name != p.type_name {
                    return Err(format!(
                        "{}.{} ({}) cannot feed {}.{} ({})",
                        a.name, p.name, p.type_name, b.name, q.name, q.type_name
                    ));
                }
                feeds.push((
                    a.name.clone(),
                    p.name.clone(),
                    b.name.clone(),
                    q.name.clone(),
                ));
            }
        }
    }
    let mut out = Vec::new();
    for a in components {
        for p in a.ports.iter().filter(|p| p.causality == "output") {
            out.extend(
                feeds
                    .iter()
                    .filter(|f| f.0 == a.name && f.1 == p.name)
                    .cloned(),
            );
        }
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

const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
/// OMSimulator's annotation schema (the URI it writes for the `oms` prefix).
const NS_OMS: &str =
    "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd";
/// libcosim's SSP annotations.
const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

/// Experiment and parameter sets of the system.
#[derive(Clone, Debug)]
pub struct SystemOptions {
    /// Default experiment start (s).
    pub start_time: f64,
    /// Default experiment stop (s).
    pub stop_time: f64,
    /// The fixed communication step the units are made for (s), given to the masters that take
    /// it from a vendor annotation (OMSimulator, libcosim).
    pub step_size: f64,
    /// `(component, [ssv source paths in the archive, in binding order])`.
    pub parameter_bindings: Vec<(String, Vec<String>)>,
}

fn real(x: f64) -> String {
    format!("{x:?}")
}

/// `SystemStructure.ssd` for the components and connections, with a default experiment, the
/// vendor annotations (module docs) and the parameter bindings.
pub fn system_structure(
    system: &str,
    description: &str,
    components: &[Component],
    connections: &[Connection],
    options: &SystemOptions,
) -> String {
    let connected: BTreeSet<(&str, &str)> = connections
        .iter()
        .map(|c| (c.2.as_str(), c.3.as_str()))
        .collect();
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    // Writing into a Vec<u8> cannot fail.
    let mut ev = |e: Event<'_>| {
        let _ = w.write_event(e);
    };
    let step = real(options.step_size);
    ev(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    ev(Event::Start(start(
        "ssd:SystemStructureDescription",
        &[
            ("xmlns:ssc", NS_SSC),
            ("xmlns:ssd", NS_SSD),
            ("xmlns:ssv", NS_SSV),
            ("xmlns:oms", NS_OMS),
            ("xmlns:osp", NS_OSP),
            ("version", "1.0"),
            ("name", system),
            ("generationTool", "cargo xtask fmu"),
        ],
    )));
    ev(Event::Start(start(
        "ssd:System",
        &[("name", system), ("description", description)],
    )));
    ev(Event::Start(start("ssd:Elements", &[])));
    for c in components {
        ev(Event::Start(start(
            "ssd:Component",
            &[
                ("name", c.name.as_str()),
                ("type", "application/x-fmu-sharedlibrary"),
                ("source", c.source.as_str()),
            ],
        )));
        ev(Event::Start(start("ssd:Connectors", &[])));
        for p in &c.ports {
            let keep =
                p.causality == "output" || connected.contains(&(c.name.as_str(), p.name.as_str()));
            if !keep {
                continue;
            }
            ev(Event::Start(start(
                "ssd:Connector",
                &[("name", p.name.as_str()), ("kind", p.causality.as_str())],
            )));
            ev(Event::Empty(start(&format!("ssc:{}", p.type_name), &[])));
            ev(Event::End(BytesEnd::new("ssd:Connector")));
        }
        ev(Event::End(BytesEnd::new("ssd:Connectors")));
        if let Some((_, sources)) = options
            .parameter_bindings
            .iter()
            .find(|(name, s)| *name == c.name && !s.is_empty())
        {
            ev(Event::Start(start("ssd:ParameterBindings", &[])));
            for source in sources {
                ev(Event::Empty(start(
                    "ssd:ParameterBinding",
                    &[
                        ("type", "application/x-ssp-parameter-set"),
                        ("source", source.as_str()),
                    ],
                )));
            }
            ev(Event::End(BytesEnd::new("ssd:ParameterBindings")));
        }
        ev(Event::End(BytesEnd::new("ssd:Component")));
    }
    ev(Event::End(BytesEnd::new("ssd:Elements")));
    ev(Event::Start(start("ssd:Connections", &[])));
    for (a, p, b, q) in connections {
        ev(Event::Empty(start(
            "ssd:Connection",
            &[
                ("startElement", a.as_str()),
                ("startConnector", p.as_str()),
                ("endElement", b.as_str()),
                ("endConnector", q.as_str()),
            ],
        )));
    }
    ev(Event::End(BytesEnd::new("ssd:Connections")));
    // OMSimulator: the system type (a fixed-step master for co-simulation units).
    ev(Event::Start(start("ssd:Annotations", &[])));
    ev(Event::Start(start(
        "ssc:Annotation",
        &[("type", "org.openmodelica")],
    )));
    ev(Event::Start(start("oms:Annotations", &[])));
    ev(Event::Start(start("oms:SimulationInformation", &[])));
    ev(Event::Empty(start(
        "oms:FixedStepMaster",
        &[
            ("description", "oms-ma"),
            ("stepSize", step.as_str()),
            ("relativeTolerance", "0.0001"),
        ],
    )));
    ev(Event::End(BytesEnd::new("oms:SimulationInformation")));
    ev(Event::End(BytesEnd::new("oms:Annotations")));
    ev(Event::End(BytesEnd::new("ssc:Annotation")));
    ev(Event::End(BytesEnd::new("ssd:Annotations")));
    ev(Event::End(BytesEnd::new("ssd:System")));
    let (t0, t1) = (real(options.start_time), real(options.stop_time));
    ev(Event::Start(start(
        "ssd:DefaultExperiment",
        &[("startTime", t0.as_str()), ("stopTime", t1.as_str())],
    )));
    ev(Event::Start(start("ssd:Annotations", &[])));
    ev(Event::Start(start(
        "ssc:Annotation",
        &[("type", "org.openmodelica")],
    )));
    ev(Event::Start(start("oms:Annotations", &[])));
    let result_file = format!("{system}_res.mat");
    ev(Event::Empty(start(
        "oms:SimulationInformation",
        &[
            ("resultFile", result_file.as_str()),
            ("loggingInterval", "0.0"),
            ("bufferSize", "10"),
        ],
    )));
    ev(Event::End(BytesEnd::new("oms:Annotations")));
    ev(Event::End(BytesEnd::new("ssc:Annotation")));
    ev(Event::Start(start(
        "ssc:Annotation",
        &[("type", "com.opensimulationplatform")],
    )));
    ev(Event::Start(start("osp:Algorithm", &[])));
    ev(Event::Empty(start(
        "osp:FixedStepAlgorithm",
        &[("baseStepSize", step.as_str())],
    )));
    ev(Event::End(BytesEnd::new("osp:Algorithm")));
    ev(Event::End(BytesEnd::new("ssc:Annotation")));
    ev(Event::End(BytesEnd::new("ssd:Annotations")));
    ev(Event::End(BytesEnd::new("ssd:DefaultExperiment")));
    ev(Event::End(BytesEnd::new("ssd:SystemStructureDescription")));
    let mut text = String::from_utf8_lossy(&w.into_inner()).into_owned();
    text.push('\n');
    text
}

/// A parameter value of an `.ssv` file.
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterValue {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer`.
    Integer(i64),
    /// `ssv:String`.
    String(String),
}

/// An SSP 1.0 parameter-value file (`ssv:ParameterSet`) with the given name and parameters
/// (names relative to the component it is bound to).
fn parameter_set_ssv(name: &str, parameters: &[(String, ParameterValue)]) -> String {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    let mut ev = |e: Event<'_>| {
        let _ = w.write_event(e);
    };
    ev(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    ev(Event::Start(start(
        "ssv:ParameterSet",
        &[
            ("xmlns:ssc", NS_SSC),
            ("xmlns:ssv", NS_SSV),
            ("version", "1.0"),
            ("name", name),
        ],
    )));
    ev(Event::Start(start("ssv:Parameters", &[])));
    for (p, value) in parameters {
        ev(Event::Start(start(
            "ssv:Parameter",
            &[("name", p.as_str())],
        )));
        let (tag, text) = match value {
            ParameterValue::Real(x) => ("ssv:Real", real(*x)),
            ParameterValue::Integer(n) => ("ssv:Integer", n.to_string()),
            ParameterValue::String(text) => ("ssv:String", text.clone()),
        };
        ev(Event::Empty(start(tag, &[("value", text.as_str())])));
        ev(Event::End(BytesEnd::new("ssv:Parameter")));
    }
    ev(Event::End(BytesEnd::new("ssv:Parameters")));
    ev(Event::End(BytesEnd::new("ssv:ParameterSet")));
    let mut text = String::from_utf8_lossy(&w.into_inner()).into_owned();
    text.push('\n');
    text
}

/// The controller's laws `(number, short name)` as its `law` description lists them
/// (`"control law: 1 = AC: … 2 = PID: …"`, written from `control::Law::CATALOGUE`; the same rule
/// as the Python engine's `laws_of`): a number, ` = `, a name of letters, digits, `_`, `+` or
/// `-`, and `:`, at the start or after a space, `:` or `.`. The set names are these names.
fn laws_in_catalogue(description: &str) -> Vec<(i64, String)> {
    let b = description.as_bytes();
    let mut found = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let starts = i == 0 || matches!(b[i - 1], b' ' | b'\t' | b'\n' | b':' | b'.');
        if starts && b[i].is_ascii_digit() {
            let digits_end = i + b[i..].iter().take_while(|c| c.is_ascii_digit()).count();
            let rest = &description[digits_end..];
            if let Some(after) = rest.strip_prefix(" = ") {
                let name_len = after
                    .bytes()
                    .take_while(|c| c.is_ascii_alphanumeric() || matches!(c, b'_' | b'+' | b'-'))
                    .count();
                if name_len > 0 && after[name_len..].starts_with(':') {
                    if let Ok(n) = description[i..digits_end].parse() {
                        found.push((n, after[..name_len].to_string()));
                    }
                    i = digits_end + 3 + name_len + 1;
                    continue;
                }
            }
            i = digits_end;
            continue;
        }
        i += 1;
    }
    found
}

/// `(set name, law)` for every value of the controller's `law` range (its `min`..`max` in the
/// model description), named as its description's catalogue names them, and the default law
/// (its `start`).
fn law_parameter_sets(controller: &[Fmi2Variable]) -> Result<(Vec<(String, i64)>, i64), String> {
    let law = controller
        .iter()
        .find(|v| v.name == "law" && v.type_name == "Integer")
        .ok_or("controller: no Integer variable `law`")?;
    let num = |what: &str, s: &Option<String>| -> Result<i64, String> {
        s.as_deref()
            .ok_or_else(|| format!("controller: `law` has no {what}"))?
            .parse()
            .map_err(|e| format!("controller: `law` {what}: {e}"))
    };
    let (min, max, default) = (
        num("min", &law.min)?,
        num("max", &law.max)?,
        num("start", &law.start)?,
    );
    let catalogue = laws_in_catalogue(law.description.as_deref().unwrap_or_default());
    let mut sets = Vec::new();
    for n in min..=max {
        let name = catalogue
            .iter()
            .find(|(k, _)| *k == n)
            .ok_or_else(|| format!("controller law {n} is not named in the `law` description"))?
            .1
            .clone();
        sets.push((name, n));
    }
    if !(min..=max).contains(&default) {
        return Err(format!(
            "controller: default law {default} outside {min}..={max}"
        ));
    }
    Ok((sets, default))
}

/// The `.ssp` bytes: `SystemStructure.ssd` first, then each component's FMU at its source path,
/// then the other resources (`(path, bytes)`, e.g. parameter sets).
fn ssp_archive(
    ssd: &str,
    components: &[Component],
    resources: &[(String, Vec<u8>)],
) -> Result<Vec<u8>, String> {
    let mut entries = vec![("SystemStructure.ssd".to_string(), ssd.as_bytes().to_vec())];
    for c in components {
        entries.push((c.source.clone(), c.fmu.clone()));
    }
    entries.extend(resources.iter().cloned());
    zip_entries(&entries)
}

/// Reads `modelDescription.xml` out of an `.fmu`'s bytes.
pub fn model_description_of(fmu: &[u8]) -> Result<String, String> {
    use std::io::Read;
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(fmu)).map_err(|e| e.to_string())?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml")
        .map_err(|e| e.to_string())?
        .read_to_string(&mut xml)
        .map_err(|e| e.to_string())?;
    Ok(xml)
}

/// A system file to write: (file stem, description, components as (name, modelIdentifier)).
pub type System = (
    &'static str,
    &'static str,
    &'static [(&'static str, &'static str)],
);

/// The two-unit system (plant and controller) and the three-unit one with the sensor unit between
/// them.
pub const SYSTEMS: [System; 2] = [
    (
        "auv_system",
        "REMUS 100 plant and path-following controller, coupled by name",
        &[("plant", "auv_plant"), ("controller", "auv_controller")],
    ),
    (
        "auv_system_sensors",
        "REMUS 100 plant, navigation sensors and path-following controller: plant -> sensors -> controller by name (measured_ outputs feed the controller)",
        &[
            ("plant", "auv_plant"),
            ("sensors", "auv_sensors"),
            ("controller", "auv_controller"),
        ],
    ),
];

/// One value of a mission's parameter sets: (component, parameter, value).
pub type MissionValue = (String, String, ParameterValue);

/// The name of E6's parameter set for `component` (`resources/<name>.ssv`).
pub fn e6_set_name(component: &str) -> String {
    format!("e6_mss_remus100_{component}")
}

/// Reads the `scenario-values` binary's output (`unit  kind  name  value` per line, tab
/// separated) into [`MissionValue`]s.
pub fn parse_mission_values(text: &str) -> Result<Vec<MissionValue>, String> {
    text.lines()
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let fields: Vec<&str> = line.splitn(4, '\t').collect();
            let [unit, kind, name, value] = fields[..] else {
                return Err(format!("not `unit kind name value`: {line}"));
            };
            let value = match kind {
                "Real" => ParameterValue::Real(value.parse().map_err(|e| format!("{line}: {e}"))?),
                "Integer" => {
                    ParameterValue::Integer(value.parse().map_err(|e| format!("{line}: {e}"))?)
                }
                "String" => ParameterValue::String(value.to_string()),
                other => return Err(format!("{line}: unknown kind `{other}`")),
            };
            Ok((unit.to_string(), name.to_string(), value))
        })
        .collect()
}

/// Writes every system of [`SYSTEMS`] (`out/auv_system.ssp`, `out/auv_system_sensors.ssp`)
/// from the FMI 2 archives in `out`, each with E6's parameter sets from `e6` (one per component
/// it names, unbound). Returns the paths.
pub fn write_systems(
    out: &std::path::Path,
    e6: &[MissionValue],
) -> Result<Vec<std::path::PathBuf>, String> {
    SYSTEMS
        .iter()
        .map(|(stem, description, members)| write_system(out, stem, description, members, e6))
        .collect()
}

/// Writes `out/<stem>.ssp` from the FMI 2 archives `out/<id>.fmu` of `members` (components
/// named as given), with a parameter set per controller law on the component `controller` and
/// E6's sets ([`e6_set_name`]: `e6`'s values of each member, named relative to it; a value
/// for a component that is not a member is an error only if no member has values). Returns the
/// path.
pub fn write_system(
    out: &std::path::Path,
    stem: &str,
    description: &str,
    members: &[(&str, &str)],
    e6: &[MissionValue],
) -> Result<std::path::PathBuf, String> {
    let mut components = Vec::new();
    let mut controller_vars = Vec::new();
    for &(name, id) in members {
        let path = out.join(format!("{id}.fmu"));
        let fmu = std::fs::read(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let xml = model_description_of(&fmu).map_err(|e| format!("{}: {e}", path.display()))?;
        if name == "controller" {
            controller_vars = variables_from_fmi2_xml(&xml)?;
        }
        components.push(Component {
            name: name.to_string(),
            source: format!("resources/{id}.fmu"),
            ports: ports_from_fmi2_xml(&xml)?,
            fmu,
        });
    }
    let connections = connections_by_name(&components)?;
    let (sets, default) = law_parameter_sets(&controller_vars)?;
    let mut resources = Vec::new();
    let source_of = |name: &str| format!("resources/{name}.ssv");
    for (name, law) in &sets {
        let ssv = parameter_set_ssv(name, &[("law".to_string(), ParameterValue::Integer(*law))]);
        resources.push((source_of(name), ssv.into_bytes()));
    }
    // E6's sets, unbound like the law sets: a master applies them with a law's set.
    let mut e6_sets = Vec::new();
    for &(component, _) in members {
        let values: Vec<(String, ParameterValue)> = e6
            .iter()
            .filter(|(c, _, _)| c == component)
            .map(|(_, n, v)| (n.clone(), v.clone()))
            .collect();
        if values.is_empty() {
            continue;
        }
        let name = e6_set_name(component);
        resources.push((
            source_of(&name),
            parameter_set_ssv(&name, &values).into_bytes(),
        ));
        e6_sets.push(name);
    }
    if e6_sets.is_empty() && !e6.is_empty() {
        return Err(format!("{stem}: E6's values name none of its components"));
    }
    // Only the default law's set is bound: tools disagree on which of several bindings wins
    // (module docs); the others ship in resources/ and are selected per tool (README).
    let default_set = sets
        .iter()
        .find(|(_, law)| *law == default)
        .map(|(name, _)| source_of(name))
        .ok_or_else(|| format!("controller: no parameter set for the default law {default}"))?;
    let sources = vec![default_set];
    let options = SystemOptions {
        start_time: 0.0,
        stop_time: 400.0,
        step_size: 0.02,
        parameter_bindings: vec![("controller".to_string(), sources)],
    };
    let ssd = system_structure(stem, description, &components, &connections, &options);
    let bytes = ssp_archive(&ssd, &components, &resources)?;
    let path = crate::fmu::write_atomically(&out.join(format!("{stem}.ssp")), &bytes)?;
    println!(
        "wrote {} ({} components, {} connections, parameter sets {})",
        path.display(),
        components.len(),
        connections.len(),
        sets.iter()
            .map(|s| s.0.as_str())
            .chain(e6_sets.iter().map(String::as_str))
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn port(name: &str, causality: &str) -> Port {
        Port {
            name: name.into(),
            causality: causality.into(),
            type_name: "Real".into(),
        }
    }

    #[test]
    fn ports_are_read_and_connected_by_name() {
        let xml = r#"<fmiModelDescription><ModelVariables>
            <ScalarVariable name="u" valueReference="1" causality="input"><Real start="0"/></ScalarVariable>
            <ScalarVariable name="k" valueReference="2" causality="parameter"><Real start="1"/></ScalarVariable>
            <ScalarVariable name="y" valueReference="3" causality="output"><Real/></ScalarVariable>
            <ScalarVariable name="n" valueReference="4" causality="output"><Integer/></ScalarVariable>
        </ModelVariables></fmiModelDescription>"#;
        let ports = ports_from_fmi2_xml(xml).unwrap();
        assert_eq!(ports.len(), 3);
        assert_eq!(ports[2].type_name, "Integer");
        let a = Component {
            name: "a".into(),
            source: "resources/a.fmu".into(),
            ports: vec![port("y", "output"), port("u", "input"), port("w", "input")],
            fmu: vec![],
        };
        let b = Component {
            name: "b".into(),
            source: "resources/b.fmu".into(),
            ports: vec![port("y", "input"), port("u", "output"), port("d", "output")],
            fmu: vec![],
        };
        let comps = [a, b];
        let cons = connections_by_name(&comps).unwrap();
        assert_eq!(
            cons,
            vec![
                ("a".into(), "y".into(), "b".into(), "y".into()),
                ("b".into(), "u".into(), "a".into(), "u".into()),
            ]
        );
        let options = SystemOptions {
            start_time: 0.0,
            stop_time: 400.0,
            step_size: 0.02,
            parameter_bindings: vec![("b".into(), vec!["resources/k.ssv".into()])],
        };
        let ssd = system_structure("s", "test", &comps, &cons, &options);
        assert!(
            ssd.contains(r#"<ssd:Connector name="d" kind="output">"#),
            "{ssd}"
        );
        assert!(
            !ssd.contains(r#"name="w""#),
            "unconnected input left out: {ssd}"
        );
        assert!(ssd.contains(r#"<ssd:DefaultExperiment startTime="0.0" stopTime="400.0">"#));
        assert!(ssd.contains(r#"<oms:FixedStepMaster description="oms-ma" stepSize="0.02""#));
        assert!(ssd.contains(r#"<osp:FixedStepAlgorithm baseStepSize="0.02"/>"#));
        let b = ssd.find(r#"<ssd:Component name="b""#).unwrap();
        let binding = ssd.find(r#"source="resources/k.ssv""#).unwrap();
        assert!(binding > b, "the binding is on component b: {ssd}");
    }
}

#[cfg(test)]
mod measured_tests {
    use super::*;

    fn component(name: &str, ports: &[(&str, &str)]) -> Component {
        Component {
            name: name.into(),
            source: format!("resources/{name}.fmu"),
            ports: ports
                .iter()
                .map(|(n, c)| Port {
                    name: (*n).into(),
                    causality: (*c).into(),
                    type_name: "Real".into(),
                })
                .collect(),
            fmu: vec![],
        }
    }

    #[test]
    fn a_measured_output_feeds_the_input_of_its_name_in_place_of_the_original() {
        let plant = component("plant", &[("x", "output"), ("u", "input")]);
        let sensors = component("sensors", &[("x", "input"), ("measured_x", "output")]);
        let controller = component("controller", &[("x", "input"), ("u", "output")]);
        let c = |a: &str, b: &str, d: &str, e: &str| -> Connection {
            (a.into(), b.into(), d.into(), e.into())
        };
        let three = [plant.clone(), sensors, controller.clone()];
        assert_eq!(
            connections_by_name(&three).unwrap(),
            [
                c("plant", "x", "sensors", "x"),
                c("sensors", "measured_x", "controller", "x"),
                c("controller", "u", "plant", "u"),
            ]
        );
        assert_eq!(
            connections_by_name(&[plant, controller]).unwrap(),
            [
                c("plant", "x", "controller", "x"),
                c("controller", "u", "plant", "u"),
            ]
        );
    }
}

#[cfg(test)]
mod parameter_set_tests {
    use super::*;

    /// A `law` variable whose description names laws 1 to 4 as the controller's catalogue
    /// does.
    fn law(min: &str, max: &str, start: &str) -> Vec<Fmi2Variable> {
        vec![Fmi2Variable {
            name: "law".into(),
            causality: "parameter".into(),
            type_name: "Integer".into(),
            min: Some(min.into()),
            max: Some(max.into()),
            start: Some(start.into()),
            description: Some(
                "control law: 1 = AC: the paper's law. 2 = PID: a baseline with 3 = poles. \
                 3 = extended: law 1 with integral action. 4 = adaptive: Slotine-Li."
                    .into(),
            ),
            ..Fmi2Variable::default()
        }]
    }

    #[test]
    fn the_catalogue_names_the_laws() {
        let text = law("1", "4", "1")[0].description.clone().unwrap();
        assert_eq!(
            laws_in_catalogue(&text),
            [
                (1, "AC".to_string()),
                (2, "PID".to_string()),
                (3, "extended".to_string()),
                (4, "adaptive".to_string())
            ]
        );
        assert!(laws_in_catalogue("no laws here: 1 =").is_empty());
    }

    #[test]
    fn one_set_per_law_of_the_declared_range() {
        let (sets, default) = law_parameter_sets(&law("1", "3", "1")).unwrap();
        let names: Vec<&str> = sets.iter().map(|s| s.0.as_str()).collect();
        assert_eq!(names, ["AC", "PID", "extended"]);
        assert_eq!(default, 1);
        let (sets, _) = law_parameter_sets(&law("1", "4", "2")).unwrap();
        assert_eq!(sets.last().unwrap(), &("adaptive".to_string(), 4));
        assert!(
            law_parameter_sets(&law("1", "5", "1")).is_err(),
            "law 5 is not in the description"
        );
        assert!(law_parameter_sets(&law("1", "3", "7")).is_err());
        assert!(law_parameter_sets(&[]).is_err());
    }

    #[test]
    fn ssv_names_the_set_and_types_the_values() {
        let ssv = parameter_set_ssv(
            "PID",
            &[
                ("law".into(), ParameterValue::Integer(2)),
                ("k".into(), ParameterValue::Real(0.5)),
            ],
        );
        assert!(ssv.contains(r#"<ssv:ParameterSet xmlns:ssc="#), "{ssv}");
        assert!(ssv.contains(r#"name="PID">"#), "{ssv}");
        assert!(ssv.contains(r#"<ssv:Parameter name="law">"#), "{ssv}");
        assert!(ssv.contains(r#"<ssv:Integer value="2"/>"#), "{ssv}");
        assert!(ssv.contains(r#"<ssv:Real value="0.5"/>"#), "{ssv}");
    }

    #[test]
    fn variables_carry_units_and_ranges() {
        let xml = r#"<fmiModelDescription><ModelVariables>
            <ScalarVariable name="x" valueReference="1" causality="output"><Real unit="m"/></ScalarVariable>
            <ScalarVariable name="law" valueReference="2" causality="parameter"><Integer min="1" max="3" start="1"/></ScalarVariable>
            <ScalarVariable name="t" valueReference="3"><Real/></ScalarVariable>
        </ModelVariables></fmiModelDescription>"#;
        let v = variables_from_fmi2_xml(xml).unwrap();
        assert_eq!(v.len(), 3);
        assert_eq!(v[0].unit.as_deref(), Some("m"));
        assert_eq!(
            (v[1].min.as_deref(), v[1].max.as_deref()),
            (Some("1"), Some("3"))
        );
        assert_eq!(v[2].causality, "local");
    }
}
