"""E6 (MSS's REMUS 100 mission in its time-varying current) with law 5 (ALOS) through the
packaged units in fmpy, mastered by hand: auv_plant.fmu + auv_controller.fmu, Gauss-Seidel
(plant, then controller) at 0.02 s, every start value the scenario sets, and the current driven
into the plant's `current_*` inputs at every communication point. Our Rust master flies the same
(the `e6_log` example writes its numbers exactly); the same scheme on the same units gives the
same states, commands and law-5 outputs to 1e-9. The crab-angle estimates stay inside their
projection bound and the active waypoint only moves on.
"""
import csv
import os
import subprocess

import numpy as np
import pytest

import masters_agreement as ma
from auv_study.cosim import Coupled

DURATION = 100.0
STEP = 0.02
LAW = 5
TOLERANCE = 1e-9
CURRENT = ["current_north", "current_east", "current_down"]
OUTPUTS = ["thrust", "stern_plane", "rudder", "alos_crab_horizontal", "alos_crab_vertical",
           "alos_active_waypoint"]


@pytest.fixture(scope="module")
def runner_run(tmp_path_factory, plant_fmu, controller_fmu):
    """Our Rust master's E6 run: (start values, column names, rows)."""
    out = tmp_path_factory.mktemp("e6")
    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run([cargo, "run", "-q", "-p", "experiments", "--example", "e6_log", "--",
                    str(out), str(DURATION), str(LAW)], cwd=ma.ROOT, check=True)
    with open(out / "start_values.csv", newline="") as f:
        starts = list(csv.DictReader(f))
    with open(out / "log.csv") as f:
        header = f.readline().strip().split(",")
        rows = np.array([[float(v) for v in line.split(",")] for line in f])
    return starts, header, rows


def fly_fmpy(starts, currents):
    """The mission in fmpy, in `auv_study`'s loop (`cosim.Coupled`, Gauss-Seidel): one row per
    communication point, the plant's state then the controller's OUTPUTS; `currents[k]` is
    driven into the plant at point k."""
    plant, controller = units = [ma._unit("plant"), ma._unit("controller")]
    by_name = {u.name: u for u in units}
    try:
        for s in starts:
            value = s["value"]
            by_name[s["unit"]].set(s["name"], {"real": float, "integer": int}.get(s["kind"], str)(value))
        system = Coupled(units, reads={plant: ma.STATES, controller: OUTPUTS})
        assert not any(dst is plant and name in CURRENT for _, _, dst, name in system.wires)

        def drive(k, t):
            plant.put(CURRENT, currents[k])

        def record(k, t):
            return [t, *(system.values(plant)[n] for n in ma.STATES),
                    *(system.values(controller)[n] for n in OUTPUTS)]

        system.initialize(0.0, DURATION, drive=drive)
        rows = system.run(DURATION, STEP, drive=drive, record=record)
        # The projection's bound M + eps, from the controller's model description.
        bound = sum(float(controller.var[n].start)
                    for n in ("alos_crab_bound", "alos_projection_margin"))
        return np.array(rows), bound
    finally:
        for u in units:
            u.close()


def test_e6_in_fmpy_is_our_runner_to_1e_9(runner_run):
    starts, header, rust = runner_run
    assert ("controller", "law", str(LAW)) in {(s["unit"], s["name"], s["value"]) for s in starts}
    assert any(s["name"] == "waypoints" for s in starts), "E6 sets its waypoints"
    currents = rust[:, 1:4]
    # The current changes over the mission only after 500 s; it is the profile's start here,
    # and it is not zero (the plant is driven, not left at its default).
    assert np.all(np.abs(currents[:, 0]) > 0.1)
    py, bound = fly_fmpy(starts, currents)
    expected = np.column_stack([rust[:, 0], rust[:, 4:]])
    assert header[4:] == [f"plant.{n}" for n in ma.STATES] + [f"controller.{n}" for n in OUTPUTS]
    assert py.shape == expected.shape
    assert np.array_equal(py[:, 0], expected[:, 0])
    diff = np.max(np.abs(py - expected), axis=0)
    names = ["time", *ma.STATES, *OUTPUTS]
    worst = {n: d for n, d in zip(names, diff) if d > TOLERANCE}
    assert not worst, worst
    # Law 5's outputs: estimates inside M + eps, the waypoint index never goes back.
    crab = py[:, 1 + len(ma.STATES) + 3:1 + len(ma.STATES) + 5]
    assert np.all(np.abs(crab) <= bound)
    assert np.any(crab != 0.0), "the estimates moved in the current"
    active = py[:, -1]
    assert np.all(np.diff(active) >= 0)
