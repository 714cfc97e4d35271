//! The SSP 1.0 system file `auv_system.ssp`: a zip with `SystemStructure.ssd` (written with
//! quick-xml) and the FMUs under `resources/`.
//!
//! The system is derived from the units' own FMI 2.0 `modelDescription.xml`s, not written by
//! hand: every output of one component whose name is an input of another becomes a connection
//! (for the plant and the controller: 12 states one way, 3 commands the other, 15 in all). The
//! connectors of a component are its outputs and its *connected* inputs. Unconnected inputs (the
//! plant's ocean current) are left out on purpose: they keep their start values, and an SSP
//! master such as fmpy's `simulate_ssp` expects every declared input connector to be connected.
//! Connector types are given (`ssc:Real`, `ssc:Integer`, `ssc:Boolean`, `ssc:String`) without
//! units, so the SSD needs no unit definitions.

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

/// Inputs and outputs of an FMI 2.0 `modelDescription.xml` (ScalarVariables in file order).
pub fn ports_from_fmi2_xml(xml: &str) -> Result<Vec<Port>, String> {
    let mut r = quick_xml::Reader::from_str(xml);
    let mut ports = Vec::new();
    let mut current: Option<(String, String)> = None;
    loop {
        match r
            .read_event()
            .map_err(|e| format!("modelDescription.xml: {e}"))?
        {
            Event::Start(e) | Event::Empty(e) => {
                let tag = e.name().as_ref().to_vec();
                if tag == b"ScalarVariable" {
                    let mut name = String::new();
                    let mut causality = "local".to_string();
                    for a in e.attributes() {
                        let a = a.map_err(|e| format!("modelDescription.xml: {e}"))?;
                        let v = a
                            .unescape_value()
                            .map_err(|e| format!("modelDescription.xml: {e}"))?
                            .into_owned();
                        match a.key.as_ref() {
                            b"name" => name = v,
                            b"causality" => causality = v,
                            _ => {}
                        }
                    }
                    current = Some((name, causality));
                } else if let Some((name, causality)) = current.take() {
                    let type_name = String::from_utf8_lossy(&tag).into_owned();
                    if matches!(causality.as_str(), "input" | "output") {
                        ports.push(Port {
                            name,
                            causality,
                            type_name,
                        });
                    }
                }
            }
            Event::Eof => return Ok(ports),
            _ => {}
        }
    }
}

/// Every output of one component that has the name of an input of another, in component and
/// port order. An input fed by two outputs is an error.
pub fn connections_by_name(components: &[Component]) -> Result<Vec<Connection>, String> {
    let mut out = Vec::new();
    let mut fed = BTreeSet::new();
    for a in components {
        for p in a.ports.iter().filter(|p| p.causality == "output") {
            for b in components.iter().filter(|b| b.name != a.name) {
                if let Some(q) = b
                    .ports
                    .iter()
                    .find(|q| q.causality == "input" && q.name == p.name)
                {
                    if q.type_name != p.type_name {
                        return Err(format!(
                            "{}.{} ({}) cannot feed {}.{} ({})",
                            a.name, p.name, p.type_name, b.name, q.name, q.type_name
                        ));
                    }
                    if !fed.insert((b.name.clone(), q.name.clone())) {
                        return Err(format!("{}.{} is fed twice", b.name, q.name));
                    }
                    out.push((
                        a.name.clone(),
                        p.name.clone(),
                        b.name.clone(),
                        q.name.clone(),
                    ));
                }
            }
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

/// `SystemStructure.ssd` for the components and connections, with a default experiment.
pub fn system_structure(
    system: &str,
    description: &str,
    components: &[Component],
    connections: &[Connection],
    start_time: f64,
    stop_time: f64,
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
    ev(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    ev(Event::Start(start(
        "ssd:SystemStructureDescription",
        &[
            ("xmlns:ssc", NS_SSC),
            ("xmlns:ssd", NS_SSD),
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
    ev(Event::End(BytesEnd::new("ssd:System")));
    let (t0, t1) = (format!("{start_time:?}"), format!("{stop_time:?}"));
    ev(Event::Empty(start(
        "ssd:DefaultExperiment",
        &[("startTime", t0.as_str()), ("stopTime", t1.as_str())],
    )));
    ev(Event::End(BytesEnd::new("ssd:SystemStructureDescription")));
    let mut text = String::from_utf8_lossy(&w.into_inner()).into_owned();
    text.push('\n');
    text
}

/// The `.ssp` bytes: `SystemStructure.ssd` first, then each component's FMU at its source path.
pub fn ssp_archive(ssd: &str, components: &[Component]) -> Result<Vec<u8>, String> {
    let mut entries = vec![("SystemStructure.ssd".to_string(), ssd.as_bytes().to_vec())];
    for c in components {
        entries.push((c.source.clone(), c.fmu.clone()));
    }
    zip_entries(&entries)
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
        let ssd = system_structure("s", "test", &comps, &cons, 0.0, 400.0);
        assert!(
            ssd.contains(r#"<ssd:Connector name="d" kind="output">"#),
            "{ssd}"
        );
        assert!(
            !ssd.contains(r#"name="w""#),
            "unconnected input left out: {ssd}"
        );
        assert!(ssd.contains(r#"<ssd:DefaultExperiment startTime="0.0" stopTime="400.0"/>"#));
    }
}
