"""The sensor unit auv_sensors in fmpy: it validates (FMI 2 and 3), and a master loop of three
units (plant -> sensors -> controller, wired by name with the measured_ rule) flies the mission;
ideal sensors change nothing, E4's noise is model::sensors' Gaussian sequence, FMU state
restores the random state."""
import math

import fmpy
from fmpy.validation import validate_fmu

from auv_study._generated import STATES
from auv_study.noise import Gaussian
from auv_study.cosim import Unit, connections, system_loop

E4 = {"position": 0.1, "attitude": math.radians(0.5), "velocity": 0.02, "rate": math.radians(0.2)}


def sigma(i):
    return [E4["position"], E4["attitude"], E4["velocity"], E4["rate"]][i // 3]


def three(plant_fmu, sensors_fmu, controller_fmu, law=3, **sensor_parameters):
    p, s, c = Unit(plant_fmu, "plant"), Unit(sensors_fmu, "sensors"), Unit(controller_fmu, "controller")
    p.initialize()
    s.initialize(**sensor_parameters)
    c.initialize(law=law)
    return p, s, c


def test_sensor_unit_validates_and_follows_the_naming_scheme(sensors_fmu, sensors_fmi3_fmu):
    for path in (sensors_fmu, sensors_fmi3_fmu):
        assert fmpy.read_model_description(path).coSimulation.modelIdentifier == "auv_sensors"
    assert validate_fmu(sensors_fmu) == []
    md = fmpy.read_model_description(sensors_fmu)
    by = lambda c: [v.name for v in md.modelVariables if v.causality == c]
    assert by("input") == STATES
    assert by("output") == ["measured_" + n for n in STATES] + ["valid_" + n for n in STATES]
    # Every measured output depends on its own input only (direct feed-through, declared).
    deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
    assert all(deps["measured_" + n] == [n] for n in STATES)
    assert all(deps["valid_" + n] == [] for n in STATES)


def test_three_units_wire_by_name(plant_fmu, sensors_fmu, controller_fmu):
    p, s, c = three(plant_fmu, sensors_fmu, controller_fmu)
    wires = {(a.name, o, b.name, i) for a, o, b, i in connections([p, s, c])}
    for n in STATES:
        assert ("plant", n, "sensors", n) in wires
        assert ("sensors", "measured_" + n, "controller", n) in wires
        assert ("plant", n, "controller", n) not in wires
    # Without the sensor unit the plant feeds the controller directly.
    assert ("plant", "x", "controller", "x") in {(a.name, o, b.name, i) for a, o, b, i in connections([p, c])}
    for u in (p, s, c):
        u.close()


def test_ideal_sensors_change_nothing_bit_for_bit(plant_fmu, sensors_fmu, controller_fmu):
    p, s, c = three(plant_fmu, sensors_fmu, controller_fmu)
    with_sensors = system_loop([p, s, c], stop=40.0)
    p2, c2 = Unit(plant_fmu, "plant"), Unit(controller_fmu, "controller")
    p2.initialize()
    c2.initialize(law=3)
    without = system_loop([p2, c2], stop=40.0)
    assert len(with_sensors) == len(without)
    for (t, a), (_, b) in zip(with_sensors, without):
        assert a["plant"] == b["plant"], t
        assert a["controller"] == b["controller"], t
    for u in (p, s, c, p2, c2):
        u.close()


def test_e4_preset_draws_the_mission_loops_gaussian_sequence(plant_fmu, sensors_fmu, controller_fmu):
    p, s, c = three(plant_fmu, sensors_fmu, controller_fmu, preset=1, seed=42)
    rows = system_loop([p, s, c], stop=20.0)
    g = Gaussian(42)
    for t, values in rows:
        for i, n in enumerate(STATES):
            assert values["sensors"]["measured_" + n] == values["plant"][n] + sigma(i) * g.sample(), (t, n)
    # The noise reached the controller (its commands differ from the noise-free loop's), and the
    # vehicle stays within a metre of the noise-free flight.
    p2, c2 = Unit(plant_fmu, "plant"), Unit(controller_fmu, "controller")
    p2.initialize()
    c2.initialize(law=3)
    clean = system_loop([p2, c2], stop=20.0)
    assert rows[-1][1]["controller"]["stern_plane"] != clean[-1][1]["controller"]["stern_plane"]
    for n in ("x", "y", "z"):
        assert abs(rows[-1][1]["plant"][n] - clean[-1][1]["plant"][n]) < 1.0, n
    for u in (p, s, c, p2, c2):
        u.close()


def test_fmu_state_restores_the_random_state(plant_fmu, sensors_fmu, controller_fmu):
    p, s, c = three(plant_fmu, sensors_fmu, controller_fmu, preset=2, seed=7)
    system_loop([p, s, c], stop=10.0)
    states = [u.fmu.getFMUstate() for u in (p, s, c)]
    blob = s.fmu.serializeFMUstate(states[1])
    first = system_loop([p, s, c], start=10.0, stop=20.0)
    for u, st in zip((p, s, c), states):
        u.fmu.setFMUstate(st)
    second = system_loop([p, s, c], start=10.0, stop=20.0)
    assert first == second
    restored = s.fmu.deSerializeFMUstate(blob)
    for u, st in zip((p, s, c), states):
        u.fmu.setFMUstate(st)
    s.fmu.setFMUstate(restored)
    assert system_loop([p, s, c], start=10.0, stop=20.0) == first
    # The readings are noisy and held between samples (the REMUS preset samples x at 1 Hz).
    xs = [v["sensors"]["measured_x"] for _, v in first]
    assert xs[0] == xs[1] and len(set(xs)) > 5
    s.fmu.freeFMUstate(restored)
    for u, st in zip((p, s, c), states):
        u.fmu.freeFMUstate(st)
    for u in (p, s, c):
        u.close()


def test_a_third_party_filter_takes_the_sensor_units_place(plant_fmu, third_party_filter_fmu,
                                                           controller_fmu):
    p = Unit(plant_fmu, "plant")
    f = Unit(third_party_filter_fmu, "filter")
    c = Unit(controller_fmu, "controller")
    p.initialize()
    f.initialize()
    c.initialize(law=3)
    wires = {(a.name, o, b.name, i) for a, o, b, i in connections([p, f, c])}
    assert all(("filter", "measured_" + n, "controller", n) in wires for n in STATES)
    rows = system_loop([p, f, c], stop=200.0)
    # The controller flies on the filter's estimate (its inputs hold the last one), not on the
    # plant's state.
    last = rows[-1][1]
    assert c.get(STATES) == [last["filter"]["measured_" + n] for n in STATES]
    assert c.get(["x"])[0] != last["plant"]["x"]
    cruise = [v["controller"] for t, v in rows if t >= 80.0]
    assert max(abs(r["cross_track_error"]) for r in cruise) < 2.0
    assert max(abs(r["vertical_error"]) for r in cruise) < 2.0
    # The estimate lags the truth (a low-pass filter): not the plant's state.
    assert any(v["filter"]["measured_x"] != v["plant"]["x"] for _, v in rows[10:])
    for u in (p, f, c):
        u.close()
