"""FMI 3.0 units, Model Exchange of the plant (FMI 2 and 3), directional/adjoint derivatives,
FMU-state serialisation in both versions and the SSP system, all through fmpy (a real
third-party master that loads the packaged binaries with ctypes)."""
import ctypes
import math
import shutil

import fmpy
import numpy as np
import pytest
from fmpy.fmi2 import FMU2Model
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

from auv_study._generated import COMMANDS, STATES
from auv_study.cosim import Unit, closed_loop

# A short open-loop manoeuvre from cruise that stays bounded: the depth and lateral planes are
# open-loop unstable, so 20 s of small constant fins only.
MANOEUVRE = {"u0": 1.5, "z0": 10.0, "thrust": 3.86, "stern_plane": 0.01, "rudder": 0.01}


def test_every_variant_validates(plant_fmu, plant_fmi3_fmu, controller_fmu, controller_fmi3_fmu):
    for path in (plant_fmu, plant_fmi3_fmu, controller_fmu, controller_fmi3_fmu):
        assert validate_fmu(path) == [], path
    md2, md3 = fmpy.read_model_description(plant_fmu), fmpy.read_model_description(plant_fmi3_fmu)
    assert md2.fmiVersion == "2.0" and md3.fmiVersion == "3.0"
    for md in (md2, md3):
        assert md.modelExchange is not None and md.coSimulation is not None
        assert md.numberOfContinuousStates == 12 and md.numberOfEventIndicators == 0
        assert [d.variable.derivative.name for d in md.derivatives] == STATES
    assert md2.modelExchange.providesDirectionalDerivative
    # (fmpy 0.3.32 reads FMI 3's providesDirectionalDerivatives under the FMI 2 name, so it
    # reports False; the XML itself is checked here.)
    import zipfile
    xml3 = zipfile.ZipFile(plant_fmi3_fmu).read("modelDescription.xml").decode()
    assert 'providesDirectionalDerivatives="true"' in xml3
    assert 'providesAdjointDerivatives="true"' in xml3
    ctrl3 = fmpy.read_model_description(controller_fmi3_fmu)
    assert ctrl3.modelExchange is None and ctrl3.coSimulation.modelIdentifier == "auv_controller"
    assert [v.name for v in md3.modelVariables if v.causality == "independent"] == ["time"]
    # Same table, same token, both versions.
    assert md2.guid == md3.guid


def _run(path, fmi_type, **kw):
    return fmpy.simulate_fmu(path, fmi_type=fmi_type, stop_time=20.0, output_interval=0.1,
                             start_values=MANOEUVRE, **kw)


def _max_dev(a, b):
    return max(float(np.max(np.abs(a[n] - b[n]))) for n in STATES)


def test_model_exchange_with_cvode_matches_the_rk4_co_simulation(plant_fmu, plant_fmi3_fmu):
    # The CS unit integrates with fixed-step RK4 (internal step 0.02 s); CVODE runs at rtol
    # 1e-12, so the deviation is RK4's global error: below 1e-5 (m, rad, m/s, rad/s) over the
    # 20 s manoeuvre, and shrinking ~16x per halving of the RK4 step (fourth order).
    cs = _run(plant_fmu, "CoSimulation")
    cs_fine = fmpy.simulate_fmu(plant_fmu, stop_time=20.0, output_interval=0.1,
                                start_values=dict(MANOEUVRE, step=0.01))
    for path in (plant_fmu, plant_fmi3_fmu):
        me = _run(path, "ModelExchange", relative_tolerance=1e-12)
        assert len(me) == len(cs)
        dev, dev_fine = _max_dev(me, cs), _max_dev(me, cs_fine)
        worst = max(STATES, key=lambda n: np.max(np.abs(me[n] - cs[n])))
        print(f"{path}: ME (CVODE) vs CS (RK4 h=0.02) max deviation over 20 s: {dev:.3e} "
              f"(in {worst}); RK4 h=0.01: {dev_fine:.3e}")
        assert dev < 1e-5, dev
        assert dev_fine < dev / 8
        # The manoeuvre does something and stays bounded.
        assert 0.05 < abs(cs["psi"][-1]) < 3.0 and abs(cs["z"][-1] - 10.0) < 10.0
    # FMI 3 CS = FMI 2 CS, bit for bit (same binary, same code path).
    assert _max_dev(_run(plant_fmi3_fmu, "CoSimulation"), cs) == 0.0


class Unit3(Unit):
    """auv_study's cosim.Unit for an FMI 3 Co-Simulation FMU (through fmpy's FMU3Slave)."""

    def _instantiate(self):
        fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=self.dir,
                        modelIdentifier=self.md.coSimulation.modelIdentifier,
                        instanceName=self.name)
        fmu.instantiate()
        return fmu

    def set(self, name, value):
        v = self.var[name]
        {"Float64": lambda: self.fmu.setFloat64([v.valueReference], [float(value)]),
         "Int32": lambda: self.fmu.setInt32([v.valueReference], [int(value)]),
         "Boolean": lambda: self.fmu.setBoolean([v.valueReference], [bool(value)]),
         "String": lambda: self.fmu.setString([v.valueReference], [str(value)])}[v.type]()

    def get_into(self, vrs, buf, n=None):
        n = len(vrs) if n is None else n
        buf[:n] = self.fmu.getFloat64(list(vrs)[:n])

    def set_from(self, vrs, buf, n=None):
        n = len(vrs) if n is None else n
        self.fmu.setFloat64(list(vrs)[:n], list(buf)[:n])

    def do_step(self, t, h):
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)

    def initialize(self, start=0.0, stop=None, **parameters):
        for k, v in parameters.items():
            self.set(k, v)
        self.fmu.enterInitializationMode(startTime=start)
        self.fmu.exitInitializationMode()


def test_fmi2_and_fmi3_closed_loops_agree(plant_fmu, controller_fmu, plant_fmi3_fmu, controller_fmi3_fmu):
    p2, c2 = Unit(plant_fmu, "p2"), Unit(controller_fmu, "c2")
    p3, c3 = Unit3(plant_fmi3_fmu, "p3"), Unit3(controller_fmi3_fmu, "c3")
    for p, c in ((p2, c2), (p3, c3)):
        p.initialize()
        c.initialize(law=3)
    rows2 = closed_loop(p2, c2, stop=60.0)
    rows3 = closed_loop(p3, c3, stop=60.0)
    dev = max(abs(a[1][n] - b[1][n]) for a, b in zip(rows2, rows3) for n in STATES)
    dev_c = max(abs(a[2][n] - b[2][n]) for a, b in zip(rows2, rows3) for n in a[2])
    print(f"FMI 2 vs FMI 3 closed loop, 60 s: max plant deviation {dev:.3e}, controller {dev_c:.3e}")
    assert dev <= 1e-9 and dev_c <= 1e-9
    # Time is served as the implicit independent variable in FMI 3.
    assert p3.fmu.getFloat64([p3.vr["time"]])[0] == pytest.approx(60.0)
    for u in (p2, c2, p3, c3):
        u.close()


def test_fmi3_state_serialisation_round_trips(plant_fmi3_fmu, controller_fmi3_fmu):
    p, c = Unit3(plant_fmi3_fmu, "p"), Unit3(controller_fmi3_fmu, "c")
    p.initialize()
    c.initialize()
    closed_loop(p, c, stop=20.0)
    sp, sc = p.fmu.getFMUState(), c.fmu.getFMUState()
    blob = p.fmu.serializeFMUState(sp)
    first = closed_loop(p, c, start=20.0, stop=30.0)
    restored = p.fmu.deserializeFMUState(blob)
    p.fmu.setFMUState(restored)
    c.fmu.setFMUState(sc)
    second = closed_loop(p, c, start=20.0, stop=30.0)
    assert first == second
    for s in (sp, restored):
        p.fmu.freeFMUState(s)
    c.fmu.freeFMUState(sc)
    p.close()
    c.close()


def _model_exchange(path, version):
    md = fmpy.read_model_description(path)
    d = fmpy.extract(path)
    cls = FMU2Model if version == 2 else FMU3Model
    fmu = cls(guid=md.guid, unzipDirectory=d, modelIdentifier=md.modelExchange.modelIdentifier,
              instanceName=f"me{version}")
    fmu.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    if version == 2:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.newDiscreteStates()
        get_real, set_real, der = fmu.getReal, fmu.setReal, fmu.getDerivatives
    else:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        fmu.updateDiscreteStates()
        get_real, set_real, der = fmu.getFloat64, fmu.setFloat64, fmu.getContinuousStateDerivatives
    fmu.enterContinuousTimeMode()

    def set_states(x):
        fmu.setContinuousStates((ctypes.c_double * 12)(*x), 12)

    def derivatives():
        dx = (ctypes.c_double * 12)()
        der(dx, 12)
        return np.array(dx[:])

    return fmu, d, vr, set_states, derivatives, set_real


POINT = [3.0, -2.0, 12.0, 0.1, -0.15, 0.7, 1.4, 0.12, -0.08, 0.05, -0.04, 0.09]
CMD = [4.2, 0.05, -0.07]


@pytest.mark.parametrize("version", [2, 3])
def test_directional_derivatives_match_central_differences(plant_fmu, plant_fmi3_fmu, version):
    fmu, d, vr, set_states, derivatives, set_real = _model_exchange(
        plant_fmu if version == 2 else plant_fmi3_fmu, version)
    ders = [vr[f"der({n})"] for n in STATES]
    knowns = [vr[n] for n in STATES] + [vr[n] for n in COMMANDS]
    set_real([vr[n] for n in COMMANDS], CMD)
    set_states(POINT)
    J = np.zeros((12, 15))
    for j in range(15):
        seed = [0.0] * 15
        seed[j] = 1.0
        col = (fmu.getDirectionalDerivative(ders, knowns, seed) if version == 2
               else fmu.getDirectionalDerivative(ders, knowns, seed))
        J[:, j] = col
    # Central differences through the same ABI (setContinuousStates / set inputs / derivatives).
    fd = np.zeros((12, 15))
    for j in range(15):
        h = 1e-6 * max(1.0, abs((POINT + CMD)[j]))
        vals = []
        for sgn in (1, -1):
            x, u = list(POINT), list(CMD)
            if j < 12:
                x[j] += sgn * h
            else:
                u[j - 12] += sgn * h
            set_real([vr[n] for n in COMMANDS], u)
            set_states(x)
            vals.append(derivatives())
        fd[:, j] = (vals[0] - vals[1]) / (2 * h)
    err = np.max(np.abs(J - fd) / np.maximum(1.0, np.abs(fd)))
    print(f"FMI {version}: max |J - FD| / max(1, |FD|) = {err:.3e}")
    assert err < 1e-6, err
    # Outputs are the states: identity with respect to the states, zero wrt the inputs.
    set_real([vr[n] for n in COMMANDS], CMD)
    set_states(POINT)
    seed = [0.0] * 15
    seed[4] = 2.0
    seed[13] = 5.0
    assert fmu.getDirectionalDerivative([vr[n] for n in STATES], knowns, seed) == [
        2.0 if i == 4 else 0.0 for i in range(12)]
    if version == 3:
        w = np.linspace(-1.0, 1.0, 12)
        adj = fmu.getAdjointDerivative(ders, knowns, list(w), nSensitivity=15)
        assert np.max(np.abs(np.array(adj) - J.T @ w)) < 1e-12
    # The current is not a supported known: an error status, not a number.
    with pytest.raises(Exception):
        fmu.getDirectionalDerivative(ders, [vr["current_north"]], [1.0])
    fmu.freeInstance()
    shutil.rmtree(d, ignore_errors=True)


@pytest.mark.parametrize("version", [2, 3])
def test_pitch_singularity_is_an_error_status_not_nan(plant_fmu, plant_fmi3_fmu, version):
    fmu, d, vr, set_states, derivatives, _ = _model_exchange(
        plant_fmu if version == 2 else plant_fmi3_fmu, version)
    x = list(POINT)
    x[4] = math.pi / 2
    set_states(x)
    with pytest.raises(Exception) as e:
        derivatives()
    assert "rror" in str(e.value)
    fmu.freeInstance()
    shutil.rmtree(d, ignore_errors=True)


def test_fmi2_model_exchange_state_round_trip(plant_fmu):
    fmu, d, vr, set_states, derivatives, set_real = _model_exchange(plant_fmu, 2)
    set_states(POINT)
    s = fmu.getFMUstate()
    blob = fmu.serializeFMUstate(s)
    before = derivatives()
    set_states([0.0] * 12)
    restored = fmu.deSerializeFMUstate(blob)
    fmu.setFMUstate(restored)
    x = (ctypes.c_double * 12)()
    fmu.getContinuousStates(x, 12)
    assert list(x) == POINT
    assert np.array_equal(derivatives(), before)
    fmu.freeInstance()
    shutil.rmtree(d, ignore_errors=True)


def test_simulate_ssp_runs_the_coupled_system(system_ssp):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(system_ssp)  # validates against the SSP 1.0 schema
    assert [e.name for e in ssd.system.elements] == ["plant", "controller"]
    assert len(ssd.system.connections) == 15
    # fmpy's SSP master ignores the SSD's DefaultExperiment (0-400 s): pass it explicitly.
    r = simulate_ssp(system_ssp, stop_time=400.0, step_size=0.02)
    assert r["time"][-1] > 399.9
    cruise = r["time"] > 60.0
    assert np.max(np.abs(r["controller.cross_track_error"][cruise])) < 0.5
    assert np.max(np.abs(r["controller.vertical_error"][cruise])) < 1.0
    assert np.max(np.abs(r["controller.along_track_error"][cruise])) < 0.5
    assert np.all(np.isfinite(r["plant.z"]))


def test_simulate_ssp_runs_the_three_unit_system(sensors_ssp):
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(sensors_ssp)  # validates against the SSP 1.0 schema
    assert [e.name for e in ssd.system.elements] == ["plant", "sensors", "controller"]
    ends = {(c.startElement, c.startConnector, c.endElement, c.endConnector)
            for c in ssd.system.connections}
    assert len(ends) == 27
    assert ("plant", "x", "sensors", "x") in ends
    assert ("sensors", "measured_x", "controller", "x") in ends
    assert not any(a == "plant" and b == "controller" for a, _, b, _ in ends)
    r = simulate_ssp(sensors_ssp, stop_time=200.0, step_size=0.02)
    assert r["time"][-1] > 199.9
    cruise = r["time"] > 60.0
    assert np.max(np.abs(r["controller.cross_track_error"][cruise])) < 0.5
    assert np.max(np.abs(r["controller.vertical_error"][cruise])) < 1.0
    # Ideal sensors (the unit's defaults): the controller reads the plant's state, one exchange
    # later in fmpy's SSP master (it steps every unit before it exchanges).
    assert np.array_equal(r["sensors.measured_z"][1:], r["plant.z"][:-1]) or \
        np.array_equal(r["sensors.measured_z"], r["plant.z"])


@pytest.mark.parametrize("version", [2, 3])
def test_model_exchange_refuses_actuator_options(plant_fmu, plant_fmi3_fmu, version):
    """Model Exchange has the vehicle's 12 states only: a fin lag is refused at
    ExitInitializationMode with an error status (the defaults are accepted, as every other test
    here shows)."""
    path = plant_fmu if version == 2 else plant_fmi3_fmu
    md = fmpy.read_model_description(path)
    d = fmpy.extract(path)
    cls = FMU2Model if version == 2 else FMU3Model
    fmu = cls(guid=md.guid, unzipDirectory=d, modelIdentifier=md.modelExchange.modelIdentifier,
              instanceName=f"me_lag{version}")
    fmu.instantiate()
    vr = {v.name: v.valueReference for v in md.modelVariables}
    if version == 2:
        fmu.setReal([vr["fin_time_constant"]], [0.1])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    else:
        fmu.setFloat64([vr["fin_time_constant"]], [0.1])
        fmu.enterInitializationMode(startTime=0.0)
    with pytest.raises(Exception) as e:
        fmu.exitInitializationMode()
    assert "rror" in str(e.value)
    fmu.freeInstance()
    shutil.rmtree(d, ignore_errors=True)
