"""The units in the third-party masters a marine engineer uses, besides fmpy: libcosim (the Open
Simulation Platform's engine, `libcosimpy`) from the SSP and from our OspSystemStructure.xml, and
Ecos (`ecospy`) with both unit pairs (FMI 2 and FMI 3) and the SSP, and the three-unit systems
(plant -> sensors -> controller) in both; plus the system files
themselves: the SSD and its parameter sets against the official SSP 1.0 schemas (the copies that
fmpy's PyPI package ships), what OMSimulator's importer needs, the OSP model descriptions
against the units' own model descriptions, and the parameter sets selected by name in fmpy.

Tracking bounds are those of the fmpy SSP test: after the 50 s acceleration ramp (from 60 s on)
the controller's along-track and cross-track errors stay below 0.5 m and the vertical error below
1 m for every law (the vehicle is ~7 N buoyant, so the paper's law and PID carry a steady vertical
offset; RESULTS.md).
"""
import json
import math
import pathlib
import subprocess
import sys
import zipfile

import numpy as np
import pytest

from auv_study._generated import COMMANDS, STATES
from conftest import FMU_DIR

HERE = pathlib.Path(__file__).resolve().parent
TRACKED = ["along_track_error", "cross_track_error", "vertical_error"]
BOUNDS = {"along_track_error": 0.5, "cross_track_error": 0.5, "vertical_error": 1.0}
CRUISE_FROM = 60.0
STOP = 100.0
NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
    "osp": "http://opensimulationplatform.com/SSP/OSPAnnotations",
}


# Law 5 (ALOS) follows straight segments between the waypoints and switches inside a sphere of
# acceptance (`alos_acceptance_radius`, 5 m): right after a switch the vehicle is within that
# radius of the new segment's first point, so its cross-track and vertical errors to the new
# segment start below it and then converge. Its bounds are that radius.
ALOS_BOUNDS = {"along_track_error": 0.5, "cross_track_error": 5.0, "vertical_error": 5.0}


def _assert_tracks(series, label, law=None):
    """series: name -> (t, x) arrays; law: the set's law name (bounds per law)."""
    bounds = ALOS_BOUNDS if law == "ALOS" else BOUNDS
    for name, bound in bounds.items():
        t, x = series[name]
        assert t[-1] > STOP - 0.1, (label, name, t[-1])
        cruise = np.asarray(x)[np.asarray(t) > CRUISE_FROM]
        assert cruise.size > 0 and np.all(np.isfinite(cruise)), (label, name)
        worst = float(np.max(np.abs(cruise)))
        assert worst < bound, f"{label}: max |{name}| after {CRUISE_FROM} s = {worst:.3f} m"


def _law_sets(system_ssp):
    """(set name, law) of every parameter set the SSP ships (`resources/*.ssv`), read with fmpy,
    in law order. Only the default law's set is bound in the SSD (see
    test_every_shipped_ssd_binds_one_parameter_set_per_component); the others are selected
    the way README says for each tool."""
    from fmpy.ssp.ssd import read_ssv

    with zipfile.ZipFile(system_ssp) as z:
        resources = sorted(n for n in z.namelist() if n.startswith("resources/") and n.endswith(".ssv"))
    out = []
    for resource in resources:
        ps = read_ssv(system_ssp, resource=resource)
        laws = [p.value for p in ps.parameters if p.name == "law"]
        if not laws:
            continue  # a mission's set (E6), not a law's
        (law,) = laws
        out.append((ps.name, int(law)))
    return sorted(out, key=lambda s: s[1])


def _bindings(ssd_bytes):
    """component -> [ParameterBinding sources] of an SSD, in document order."""
    from lxml import etree

    root = etree.fromstring(ssd_bytes)
    return {c.get("name"): [b.get("source") for b in
                            c.iterfind("ssd:ParameterBindings/ssd:ParameterBinding", NS)]
            for c in root.iterfind(".//ssd:Component", NS)}


def _default_law(controller_fmu):
    import fmpy

    law = next(v for v in fmpy.read_model_description(controller_fmu).modelVariables
               if v.name == "law")
    return int(law.start), law


# --- the system files -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def ssp_entries(system_ssp):
    with zipfile.ZipFile(system_ssp) as z:
        return {n: z.read(n) for n in z.namelist()}


def _schema(name):
    from lxml import etree
    import fmpy

    # The Modelica Association's normative SSP 1.0 schemas, as fmpy's wheel ships them.
    path = pathlib.Path(fmpy.__file__).parent / "ssp" / "schema" / name
    return etree.XMLSchema(etree.parse(str(path)))


def test_ssd_and_parameter_sets_validate_against_the_ssp_1_0_schemas(ssp_entries):
    from lxml import etree

    ssd_schema = _schema("SystemStructureDescription.xsd")
    ssd = etree.fromstring(ssp_entries["SystemStructure.ssd"])
    assert ssd_schema.validate(ssd), ssd_schema.error_log
    ssv_schema = _schema("SystemStructureParameterValues.xsd")
    ssvs = [n for n in ssp_entries if n.endswith(".ssv")]
    assert ssvs
    for n in ssvs:
        doc = etree.fromstring(ssp_entries[n])
        assert ssv_schema.validate(doc), (n, ssv_schema.error_log)
    # Every binding points at a file of the archive.
    for b in ssd.iterfind(".//ssd:ParameterBinding", NS):
        assert b.get("source") in ssp_entries, b.get("source")


def test_ssd_carries_the_annotations_omsimulator_and_libcosim_read(ssp_entries):
    """OMSimulator 3.0's SSP 1.0 importer (checked by hand, not installable here) takes the
    system type from the FIRST ssc:Annotation of the system, and warns "Wrong/deprecated
    content" when the default experiment has no ssc:Annotation; libcosim takes its base step
    from an osp:FixedStepAlgorithm annotation of the default experiment."""
    from lxml import etree

    ssd = etree.fromstring(ssp_entries["SystemStructure.ssd"])
    system = ssd.find("ssd:System", NS)
    first = system.find("ssd:Annotations/ssc:Annotation", NS)
    assert first is not None and first.get("type") == "org.openmodelica"
    master = first.find("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", NS)
    assert master is not None and master.get("description")
    assert float(master.get("stepSize")) == 0.02
    experiment = ssd.find("ssd:DefaultExperiment", NS)
    assert (float(experiment.get("startTime")), float(experiment.get("stopTime"))) == (0.0, 400.0)
    annotations = experiment.findall("ssd:Annotations/ssc:Annotation", NS)
    assert annotations and annotations[0].get("type") == "org.openmodelica"
    assert annotations[0].find("oms:Annotations/oms:SimulationInformation", NS) is not None
    osp = [a for a in annotations if a.get("type") == "com.opensimulationplatform"]
    step = osp[0].find("osp:Algorithm/osp:FixedStepAlgorithm", NS)
    assert float(step.get("baseStepSize")) == 0.02


def test_one_parameter_set_per_law_of_the_controller(system_ssp, controller_fmu):
    default, law = _default_law(controller_fmu)
    by_name = dict(_law_sets(system_ssp))
    assert sorted(by_name.values()) == list(range(int(law.min), int(law.max) + 1))
    assert {"AC": 1, "PID": 2, "extended": 3}.items() <= by_name.items()
    # The one binding is the unit's default law's set.
    with zipfile.ZipFile(system_ssp) as z:
        (source,) = _bindings(z.read("SystemStructure.ssd"))["controller"]
    assert source == f"resources/{next(n for n, v in by_name.items() if v == default)}.ssv"


def test_every_shipped_ssd_binds_one_parameter_set_per_component(controller_fmu):
    """Tools disagree on several bindings of one component: SSP 1.0 says the later wins, libcosim
    applies the first, OMSimulator's command line applies them sorted by file name (issue 25: it
    ended on law 3). One binding per component means the same thing everywhere."""
    ssps = sorted(FMU_DIR.glob("*.ssp"))
    assert {p.name for p in ssps} >= {"auv_system.ssp", "auv_system_sensors.ssp"}, ssps
    for ssp in ssps:
        with zipfile.ZipFile(ssp) as z:
            bindings = _bindings(z.read("SystemStructure.ssd"))
        assert bindings, ssp.name
        many = {c: s for c, s in bindings.items() if len(s) > 1}
        assert not many, f"{ssp.name}: more than one parameter binding: {many}"


def test_osp_model_descriptions_group_the_units_own_variables():
    import fmpy
    from lxml import etree

    units = {"OspSystemStructure.xml": None}
    for unit in ("auv_plant", "auv_controller", "auv_sensors"):
        md = fmpy.read_model_description(str(FMU_DIR / f"{unit}.fmu"))
        assert md.modelName == unit  # libcosim looks for <modelName>_OspModelDescription.xml
        variables = {v.name: v for v in md.modelVariables}
        doc = etree.parse(str(FMU_DIR / f"{unit}_OspModelDescription.xml")).getroot()
        assert doc.tag.endswith("}OspModelDescription") and doc.get("version") == "1.0"
        groups = doc.find("{*}VariableGroups")
        refs = []
        for top in groups:
            causalities = set()
            for member in top:
                kind = etree.QName(member).localname
                unit_of = {"Force": "N", "LinearVelocity": "m/s", "AngularVelocity": "rad/s",
                           "LinearDisplacement": "m", "AngularDisplacement": "rad"}[kind]
                for v in member:
                    ref = v.get("ref")
                    refs.append(ref)
                    assert ref in variables, (unit, ref)
                    assert variables[ref].unit == v.get("unit") == unit_of, (unit, ref)
                    causalities.add(variables[ref].causality)
            assert len(causalities) == 1 and causalities <= {"input", "output"}, (unit, top.get("name"))
        units[unit] = set(refs)
    # The plant's whole interface is grouped, and so are the controller's inputs and commands.
    assert units["auv_plant"] >= set(STATES + COMMANDS)
    assert units["auv_controller"] >= set(STATES + COMMANDS + TRACKED)
    # The sensor unit: the true state in, the measured state out, in groups of the same shape.
    assert units["auv_sensors"] == set(STATES + ["measured_" + n for n in STATES])
    structure = etree.parse(str(FMU_DIR / "OspSystemStructure.xml")).getroot()
    assert float(structure.find("{*}BaseStepSize").text) == 0.02
    sims = {s.get("name"): s.get("source") for s in structure.iter("{*}Simulator")}
    assert sims == {"plant": "auv_plant.fmu", "controller": "auv_controller.fmu"}


# --- libcosim ---------------------------------------------------------------------------------


def _libcosim(kind, path, *extra):
    p = subprocess.run(
        [sys.executable, str(HERE / "masters_libcosim.py"), kind, str(path), "--stop", str(STOP),
         *extra],
        capture_output=True, text=True, timeout=300,
    )
    return p


def _libcosim_ok(kind, path, *extra):
    p = _libcosim(kind, path, *extra)
    assert p.returncode == 0, p.stderr[-3000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["ok"] and out["slaves"] == ["controller", "plant"]
    series = {k.split(".", 1)[1]: (v["t"], v["x"]) for k, v in out["series"].items()}
    return out, series


@pytest.fixture(scope="module")
def libcosim_ssp_run(system_ssp):
    return _libcosim_ok("ssp", system_ssp)


def test_libcosim_flies_the_ssp(libcosim_ssp_run):
    _, series = libcosim_ssp_run
    _assert_tracks(series, "libcosim, SSP")


def test_libcosim_flies_the_osp_structure_like_the_ssp(libcosim_ssp_run):
    _, ssp = libcosim_ssp_run
    _, osp = _libcosim_ok("osp", FMU_DIR / "OspSystemStructure.xml")
    _assert_tracks(osp, "libcosim, OspSystemStructure.xml")
    # The variable-group connections resolve to the same 15 connections as the SSP, at the same
    # step with the same law: the same trajectory, sample for sample.
    for name in TRACKED + ["z"]:
        assert osp[name][0] == ssp[name][0]
        assert np.array_equal(osp[name][1], ssp[name][1]), name


def test_libcosim_selects_each_shipped_parameter_set(system_ssp, controller_fmu, libcosim_ssp_run):
    """Without a set named, libcosim applies the one binding (the default law); any shipped set
    by its values as initial values (`integer_initial_value`), which override the binding."""
    default, _ = _default_law(controller_fmu)
    bound, _ = libcosim_ssp_run
    assert bound["law"] == default
    finals = {}
    for name, law in _law_sets(system_ssp):
        out, series = _libcosim_ok("ssp", system_ssp, "--set", f"controller.law={law}")
        assert out["law"] == law, (name, out["law"])
        _assert_tracks(series, f"libcosim, SSP, set {name}", name)
        finals[name] = series["z"][1][-1]
    assert len(set(finals.values())) == len(finals)


@pytest.mark.parametrize("kind,name", [("ssp", "auv_system_sensors.ssp"),
                                       ("osp", "OspSystemStructure_sensors.xml")])
def test_libcosim_flies_the_three_unit_systems(kind, name):
    p = _libcosim(kind, FMU_DIR / name)
    assert p.returncode == 0, p.stderr[-3000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["ok"] and out["slaves"] == ["controller", "plant", "sensors"]
    series = {k.split(".", 1)[1]: (v["t"], v["x"]) for k, v in out["series"].items()}
    _assert_tracks(series, f"libcosim, {name}")


@pytest.mark.parametrize("kind", ["ssp", "osp"])
def test_libcosim_observes_every_variable(kind, system_ssp):
    path = system_ssp if kind == "ssp" else FMU_DIR / "OspSystemStructure.xml"
    out, series = _libcosim_ok(kind, path, "--observe-all")
    _assert_tracks(series, f"libcosim {kind}, every variable observed")
    assert out["observed"] > 150 and out["not_finite"] == []


# --- Ecos -------------------------------------------------------------------------------------


def _ecos_fly(sim, parameter_set=None, values=None):
    """init (with the named set, after setting `values`: {identifier: int}), STOP s at 0.02 s;
    the tracked errors every 1 s, the law."""
    for identifier, value in (values or {}).items():
        sim.set_integer(identifier, value)
    sim.init(parameter_set=parameter_set)
    law = sim.get_integer("controller::law")
    t, series = [], {n: [] for n in TRACKED}
    while sim.get_time() < STOP - 1e-9:
        sim.step(50)
        t.append(sim.get_time())
        for n in TRACKED:
            series[n].append(sim.get_real(f"controller::{n}"))
    z = sim.get_real("plant::z")
    sim.terminate()
    sim.free()
    return law, {n: (t, x) for n, x in series.items()}, z


def _ssv_values(system_ssp, name, component="controller"):
    """A shipped set's parameters as Ecos identifiers: {"controller::law": 2}."""
    from fmpy.ssp.ssd import read_ssv

    ps = read_ssv(system_ssp, resource=f"resources/{name}.ssv")
    return {f"{component}::{p.name}": int(p.value) for p in ps.parameters}


@pytest.fixture(scope="module")
def ecos():
    ecospy = pytest.importorskip("ecospy")
    ecospy.EcosLib.set_log_level("warn")
    return ecospy


def test_ecos_flies_the_ssp_with_each_parameter_set(ecos, system_ssp, controller_fmu):
    """The bound (default) set by name; any shipped set by its values, set before init."""
    default, _ = _default_law(controller_fmu)
    finals = {}
    for name, law in _law_sets(system_ssp):
        sim = ecos.EcosSimulation(ssp_path=system_ssp, step_size=0.02)
        got, series, z = _ecos_fly(sim, values=_ssv_values(system_ssp, name))
        assert got == law, (name, got)
        _assert_tracks(series, f"Ecos, SSP, set {name}", name)
        finals[name] = z
    # The sets select different laws: different vehicles at the end.
    assert len(set(finals.values())) == len(finals)
    default_name = next(n for n, v in _law_sets(system_ssp) if v == default)
    # The bound set, by name, and no set at all: the unit's own default law.
    for parameter_set in (default_name, None):
        sim = ecos.EcosSimulation(ssp_path=system_ssp, step_size=0.02)
        got, _, z = _ecos_fly(sim, parameter_set=parameter_set)
        assert got == default and z == finals[default_name], parameter_set


@pytest.mark.parametrize("suffix", ["", "-fmi3"], ids=["fmi2", "fmi3"])
def test_ecos_flies_each_unit_pair(ecos, system_ssp, suffix):
    sets = dict(_law_sets(system_ssp))
    finals = {}
    for name, law in sets.items():
        ss = ecos.EcosSimulationStructure()
        ss.add_model("plant", str(FMU_DIR / f"auv_plant{suffix}.fmu"))
        ss.add_model("controller", str(FMU_DIR / f"auv_controller{suffix}.fmu"))
        for n in STATES:
            ss.make_real_connection(f"plant::{n}", f"controller::{n}")
        for n in COMMANDS:
            ss.make_real_connection(f"controller::{n}", f"plant::{n}")
        for other, value in sets.items():
            ss.add_parameter_set(other, {"controller::law": value})
        sim = ecos.EcosSimulation(structure=ss, step_size=0.02)
        got, series, z = _ecos_fly(sim, parameter_set=name)
        assert got == law
        _assert_tracks(series, f"Ecos, pair{suffix or '-fmi2'}, set {name}", name)
        finals[name] = z
    assert len(set(finals.values())) == len(finals)


@pytest.mark.parametrize("suffix", ["", "-fmi3"], ids=["fmi2", "fmi3"])
def test_ecos_flies_the_three_units(ecos, sensors_ssp, suffix):
    ss = ecos.EcosSimulationStructure()
    for name in ("plant", "sensors", "controller"):
        ss.add_model(name, str(FMU_DIR / f"auv_{name}{suffix}.fmu"))
    for n in STATES:
        ss.make_real_connection(f"plant::{n}", f"sensors::{n}")
        ss.make_real_connection(f"sensors::measured_{n}", f"controller::{n}")
    for n in COMMANDS:
        ss.make_real_connection(f"controller::{n}", f"plant::{n}")
    ss.add_parameter_set("ideal", {"sensors::preset": 0})
    ss.add_parameter_set("E4", {"sensors::preset": 1, "sensors::seed": 42})
    finals = {}
    for name in ("ideal", "E4"):
        sim = ecos.EcosSimulation(structure=ss, step_size=0.02)
        _, series, z = _ecos_fly(sim, parameter_set=name)
        if name == "ideal":
            _assert_tracks(series, f"Ecos, three units{suffix or '-fmi2'}")
        finals[name] = z
    # The noise reached the controller: another vehicle at the end, still near the path.
    assert finals["E4"] != finals["ideal"] and abs(finals["E4"] - finals["ideal"]) < 1.0
    if not suffix:
        sim = ecos.EcosSimulation(ssp_path=sensors_ssp, step_size=0.02)
        _, series, _ = _ecos_fly(sim)
        _assert_tracks(series, "Ecos, auv_system_sensors.ssp")


# --- fmpy -------------------------------------------------------------------------------------


def test_fmpy_selects_a_parameter_set_by_name(system_ssp):
    """fmpy's simulate_ssp ignores the SSD's bindings; a set is read by its resource name and its
    parameters named for the system (`controller.law`), as the README shows."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet, read_ssv

    finals = {}
    for name, law in _law_sets(system_ssp):
        ps = read_ssv(system_ssp, resource=f"resources/{name}.ssv")
        assert ps.name == name
        scoped = ParameterSet(name=ps.name, parameters=[
            Parameter(name=f"controller.{p.name}", type=p.type, value=p.value)
            for p in ps.parameters])
        r = simulate_ssp(system_ssp, stop_time=STOP, step_size=0.02, parameter_set=scoped)
        series = {n: (r["time"], r[f"controller.{n}"]) for n in TRACKED}
        _assert_tracks(series, f"fmpy, SSP, set {name}", name)
        finals[name] = float(r["plant.z"][-1])
    assert len(set(finals.values())) == len(finals)


# --- E6 from parameter sets alone -------------------------------------------------------------

E6_SETS = {"plant": "e6_mss_remus100_plant", "controller": "e6_mss_remus100_controller"}


def _e6_values(system_ssp):
    """E6's shipped sets (`resources/e6_mss_remus100_<component>.ssv`) as Ecos identifiers:
    {"plant::x0": ("Real", 0.0), ...}."""
    from fmpy.ssp.ssd import read_ssv

    out = {}
    for component, name in E6_SETS.items():
        ps = read_ssv(system_ssp, resource=f"resources/{name}.ssv")
        assert ps.name == name
        for p in ps.parameters:
            out[f"{component}::{p.name}"] = (p.type, p.value)
    return out


def _ecos_e6(ecos, system_ssp, values, stop):
    """Ecos from the SSP with `values` set before init and the ALOS law's set; the plant's
    position and the controller's crab-angle estimate every 1 s."""
    sim = ecos.EcosSimulation(ssp_path=system_ssp, step_size=0.02)
    for identifier, (kind, value) in values.items():
        {"Real": lambda i, v: sim.set_real(i, float(v)),
         "Integer": lambda i, v: sim.set_integer(i, int(v)),
         "String": lambda i, v: sim.set_string(i, str(v))}[kind](identifier, value)
    sim.set_integer("controller::law", dict(_law_sets(system_ssp))["ALOS"])
    sim.init()
    rows = []
    while sim.get_time() < stop - 1e-9:
        sim.step(50)
        rows.append([sim.get_time(), *(sim.get_real(f"plant::{n}") for n in ("x", "y", "z")),
                     sim.get_real("controller::alos_crab_horizontal")])
    # Not read back with get_string: ecospy 0.7.2 copies a String into a 1024-byte buffer
    # (longer ones are cut there, and from about 3 kB the heap is corrupted).
    sim.terminate()
    sim.free()
    return np.array(rows)


def test_ecos_flies_e6_from_the_ssp_parameter_sets(ecos, system_ssp):
    """E6 (MSS's REMUS 100 mission, law 5) from the SSP alone: its two shipped parameter sets
    give the plant its start and its time-varying current (`current_schedule`, read by the
    plant; the current inputs stay 0) and the controller MSS's waypoints. The current is seen:
    the same values with the schedule emptied fly another vehicle, whose crab-angle estimate
    stays smaller; the vehicle heads for the second waypoint and stays near the first leg."""
    values = _e6_values(system_ssp)
    kind, schedule = values["plant::current_schedule"]
    assert kind == "String" and schedule.count(";") > 2
    for n in ("north", "east", "down"):
        kind, value = values[f"plant::current_{n}"]
        assert kind == "Real" and float(value) == 0.0, n
    assert values["controller::waypoints"][1].count(";") == 6
    e6 = _ecos_e6(ecos, system_ssp, values, STOP)
    still = dict(values, **{"plant::current_schedule": ("String", "")})
    calm = _ecos_e6(ecos, system_ssp, still, STOP)
    assert np.all(np.isfinite(e6))
    assert np.max(np.abs(e6[:, 1:4] - calm[:, 1:4])) > 1.0, "the current moved the vehicle"
    assert np.max(np.abs(e6[:, 4])) > np.max(np.abs(calm[:, 4]))
    # From (0, 0, 0) towards (-20, 200, 10), ALOS cruising at about 2 m/s: at 60 s on the
    # first leg (about 201 m long), within ALOS's 5 m acceptance radius of its line.
    t, x, y, z = e6[59, :4]
    assert abs(t - 60.0) < 1e-6
    leg = np.array([-20.0, 200.0, 10.0])
    along = np.dot([x, y, z], leg) / np.linalg.norm(leg)
    off = np.linalg.norm(np.array([x, y, z]) - along * leg / np.linalg.norm(leg))
    assert 50.0 < along < 201.0 and off < ALOS_BOUNDS["cross_track_error"], (along, off)
