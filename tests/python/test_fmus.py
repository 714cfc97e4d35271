"""The packaged FMUs in fmpy, a real third-party master: validation, the plant alone at trim,
the closed loop coupled by hand, FMU state, and swaps with third-party units."""
import math

import fmpy
from fmpy.validation import validate_fmu
import pytest

from auv_study._generated import COMMANDS, STATES
from auv_study.cosim import Unit, closed_loop

TRIM_SPEED = math.sqrt(3.86 / 1.62)
WEIGHT = 30.479103 * 9.81


def test_both_units_validate(plant_fmu, controller_fmu):
    for path in (plant_fmu, controller_fmu):
        problems = validate_fmu(path)
        assert problems == [], f"{path}: {problems}"


def test_units_have_the_bound_names(plant_fmu, controller_fmu):
    plant = fmpy.read_model_description(plant_fmu)
    ctrl = fmpy.read_model_description(controller_fmu)
    by = lambda md, c: [v.name for v in md.modelVariables if v.causality == c]
    assert by(plant, "output") == STATES
    assert by(plant, "input")[:3] == COMMANDS
    # propeller_speed: the shaft-speed command of propeller_model 2 (unconnected otherwise)
    assert set(by(plant, "input")) == set(
        COMMANDS + ["current_north", "current_east", "current_down", "propeller_speed"]
    )
    assert by(ctrl, "input") == STATES
    assert by(ctrl, "output")[:3] == COMMANDS
    assert plant.coSimulation.modelIdentifier == "auv_plant"
    assert ctrl.coSimulation.modelIdentifier == "auv_controller"


def _trim_run(thrust):
    return fmpy.simulate_fmu(
        PLANT_FMU_HOLDER[0],
        stop_time=100.0,
        output_interval=1.0,
        start_values={"buoyancy": WEIGHT, "K_prop": 0.0, "u0": TRIM_SPEED, "z0": 10.0, "thrust": thrust},
    )[-1]


PLANT_FMU_HOLDER = [None]


def test_plant_alone_stays_at_trim_for_100_s(plant_fmu):
    # Cruise trim (W = B, no propeller torque) is an exact equilibrium of the model but not an
    # attractor: the depth plane is open-loop unstable (eigenvalue ~0.44/s, docs/OPEN-LOOP.md).
    # With the thrust that balances the drag to the last bit (3.86 N minus one ulp), nothing
    # moves at all; with 3.86 N the one-ulp surge imbalance couples into pitch and grows by
    # e^(0.44 t) until it is visible: both are checked.
    PLANT_FMU_HOLDER[0] = plant_fmu
    exact_thrust = -((-1.62 * abs(TRIM_SPEED)) * TRIM_SPEED)
    last = _trim_run(exact_thrust)
    assert abs(last["u"] - TRIM_SPEED) < 1e-9
    assert abs(last["z"] - 10.0) < 1e-9
    assert abs(last["x"] - 100.0 * TRIM_SPEED) < 1e-6
    for name in ["theta", "phi", "psi", "v", "w", "p", "q", "r", "y"]:
        assert abs(last[name]) < 1e-9, (name, last[name])
    perturbed = _trim_run(3.86)
    assert abs(perturbed["theta"]) > 1e-3, "an unstable trim must amplify a one-ulp perturbation"


def test_closed_loop_by_hand_tracks_the_path(plant_fmu, controller_fmu):
    plant, ctrl = Unit(plant_fmu, "plant"), Unit(controller_fmu, "controller")
    plant.initialize()
    ctrl.initialize()
    rows = closed_loop(plant, ctrl, stop=150.0)
    cruise = [c for t, _, c in rows if t >= 60.0]
    assert max(abs(c["cross_track_error"]) for c in cruise) < 0.5
    assert max(abs(c["vertical_error"]) for c in cruise) < 1.0
    assert max(abs(c["along_track_error"]) for c in cruise) < 0.5
    plant.close()
    ctrl.close()


def test_fmu_state_restore_continues_bit_identically(plant_fmu, controller_fmu):
    plant, ctrl = Unit(plant_fmu, "plant"), Unit(controller_fmu, "controller")
    plant.initialize()
    ctrl.initialize(law=3)
    closed_loop(plant, ctrl, stop=30.0)
    # Note: closed_loop leaves both units at t = 30 without stepping past it.
    sp, sc = plant.fmu.getFMUstate(), ctrl.fmu.getFMUstate()
    blob = plant.fmu.serializeFMUstate(sp)
    first = closed_loop(plant, ctrl, start=30.0, stop=40.0)
    plant.fmu.setFMUstate(sp)
    ctrl.fmu.setFMUstate(sc)
    second = closed_loop(plant, ctrl, start=30.0, stop=40.0)
    assert first == second
    restored = plant.fmu.deSerializeFMUstate(blob)
    plant.fmu.setFMUstate(restored)
    ctrl.fmu.setFMUstate(sc)
    third = closed_loop(plant, ctrl, start=30.0, stop=40.0)
    assert first == third
    for s in (restored, sp):
        plant.fmu.freeFMUstate(s)
    ctrl.fmu.freeFMUstate(sc)


def test_third_party_controller_flies_our_plant(plant_fmu, third_party_controller_fmu):
    plant, ctrl = Unit(plant_fmu, "plant"), Unit(third_party_controller_fmu, "pid")
    plant.initialize(z0=10.0)
    ctrl.initialize()
    rows = closed_loop(plant, ctrl, stop=200.0)
    t, y, _ = rows[-1]
    assert abs(y["z"] - 10.0) < 1.0, y
    assert abs(math.atan2(math.sin(y["psi"] - 0.5), math.cos(y["psi"] - 0.5))) < math.radians(5), y
    assert abs(y["u"] - 1.5) < 0.1, y


def test_our_controller_flies_a_third_party_plant(controller_fmu, third_party_plant_fmu):
    plant, ctrl = Unit(third_party_plant_fmu, "simple_plant"), Unit(controller_fmu, "controller")
    plant.initialize()
    ctrl.initialize()
    rows = closed_loop(plant, ctrl, stop=200.0)
    cruise = [c for t, _, c in rows if t >= 80.0]
    assert max(abs(c["cross_track_error"]) for c in cruise) < 2.0
    assert max(abs(c["vertical_error"]) for c in cruise) < 2.0
