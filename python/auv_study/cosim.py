"""One run: the packaged FMUs co-simulated with fmpy, with the scheme of the Rust master
(``runner/src/lib.rs``; ``tests/python/cosim.py`` is the same loop for the tests) and the
metrics of ``study/src/metrics.rs``.

Scheme, at every communication point ``t_k = k h`` (and ``t_N = duration``): read the plant's
outputs -> (noisy rows: set the sensor unit's inputs, read its ``measured_`` outputs) -> set the
controller's inputs -> read the controller's outputs -> record -> set the plant's inputs ->
``doStep`` plant, (sensors,) controller. Initialization is
``setupExperiment(0, duration)``, ``enterInitializationMode``, one exchange, ``exit...``, as
the Rust master does.
"""

import atexit
import bisect
import ctypes
import hashlib
import io
import math
import os
import re
import shutil
import tempfile
import zipfile

import fmpy
from fmpy.fmi2 import FMU2Slave

from ._generated import COMMANDS, STATES
ERRORS = ["along_track_error", "cross_track_error", "vertical_error"]


class CurrentProfile:
    """A scenario's ``current_profile`` (``[[t, north, east, down], ...]``, times increasing):
    ``control::mission::CurrentProfile::at`` operation for operation, so the current is the Rust
    engines' to the bit."""

    def __init__(self, table):
        if not table:
            raise ValueError("a current profile needs at least one point")
        self.times = [float(p[0]) for p in table]
        self.values = [[float(v) for v in p[1:4]] for p in table]
        if any(b <= a for a, b in zip(self.times, self.times[1:])):
            raise ValueError("current profile times must increase")

    def at(self, t):
        # The first point after t (every point before it is at or before t).
        i = bisect.bisect_right(self.times, t)
        if i == 0:
            return list(self.values[0])
        if i == len(self.times):
            return list(self.values[-1])
        t0, t1 = self.times[i - 1], self.times[i]
        c0, c1 = self.values[i - 1], self.values[i]
        s = (t - t0) / (t1 - t0)
        return [c0[k] + s * (c1[k] - c0[k]) for k in range(3)]


class FmuSource:
    """An FMU as bytes (so it can travel to Dask workers with the task data), with its hash.

    Workers unzip each distinct FMU once per process (see :func:`_unzipped`)."""

    def __init__(self, data, name):
        self.data = bytes(data)
        self.name = name
        self.sha256 = hashlib.sha256(self.data).hexdigest()

    @classmethod
    def from_path(cls, path):
        with open(path, "rb") as f:
            return cls(f.read(), os.path.basename(path))

    def __repr__(self):
        return f"FmuSource({self.name}, {len(self.data)} bytes, sha256 {self.sha256[:12]})"


_UNZIPPED = {}


@atexit.register
def _remove_unzipped():
    for d, _ in _UNZIPPED.values():
        shutil.rmtree(d, ignore_errors=True)


def _unzipped(src):
    """The directory this process unzipped ``src`` into, and its model description."""
    hit = _UNZIPPED.get(src.sha256)
    if hit is None:
        d = tempfile.mkdtemp(prefix=f"auv_study_{src.sha256[:12]}_")
        with zipfile.ZipFile(io.BytesIO(src.data)) as z:
            z.extractall(d)
        hit = (d, fmpy.read_model_description(d))
        _UNZIPPED[src.sha256] = hit
    return hit


def laws_of(model_description):
    """The controller's laws, ``{short name: number}``, read from the ``law`` parameter's
    description (``"control law: 1 = AC: ... 2 = PID: ..."``, written from ``control::Law``),
    so the FMU is the only list of laws."""
    law = next((v for v in model_description.modelVariables if v.name == "law"), None)
    if law is None or not law.description:
        raise ValueError("the controller FMU has no described `law` parameter")
    found = re.findall(r"(?:^|[\s:.])(\d+) = ([A-Za-z0-9_+-]+):", law.description)
    if not found:
        raise ValueError(f"cannot read the laws from {law.description!r}")
    return {name: int(number) for number, name in found}


def law_number(model_description, name):
    """The number of the law called ``name`` (case-insensitive short name, or the number)."""
    laws = laws_of(model_description)
    for short, number in laws.items():
        if short.lower() == str(name).strip().lower() or str(number) == str(name).strip():
            return number
    raise ValueError(f"unknown law {name!r}: the controller has {sorted(laws)}")


class _Unit:
    def __init__(self, src, name):
        self.dir, self.md = _unzipped(src)
        self.var = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(loggingOn=False)
        # fmpy's ctypes functions, called directly in the loop (its wrappers convert lists).
        fn = getattr(self.fmu, "_functions", {})
        self._get = fn.get("fmi2GetReal")
        self._set = fn.get("fmi2SetReal")
        self._step = fn.get("fmi2DoStep")
        self.c = self.fmu.component

    def vrs(self, names):
        return (ctypes.c_uint * len(names))(*[self.var[n].valueReference for n in names])

    def start(self, name):
        return float(self.var[name].start)

    def set(self, name, value):
        v = self.var.get(name)
        if v is None:
            raise ValueError(f"{self.fmu.instanceName}: the unit has no variable `{name}`")
        if v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "String":
            self.fmu.setString([v.valueReference], [str(value)])
        else:
            self.fmu.setReal([v.valueReference], [float(value)])

    def get_into(self, vrs, buf):
        if self._get is None:
            buf[:] = self.fmu.getReal(list(vrs))
            return
        status = self._get(self.c, vrs, len(vrs), buf)
        if status > 1:
            raise RuntimeError(f"{self.fmu.instanceName}: fmi2GetReal returned status {status}")

    def set_from(self, vrs, buf, n=None):
        n = len(vrs) if n is None else n
        if self._set is None:
            self.fmu.setReal(list(vrs)[:n], list(buf)[:n])
            return
        status = self._set(self.c, vrs, n, buf)
        if status > 1:
            raise RuntimeError(f"{self.fmu.instanceName}: fmi2SetReal returned status {status}")

    def do_step(self, t, h):
        if self._step is None:
            self.fmu.doStep(t, h)
            return
        status = self._step(self.c, t, h, 1)
        if status > 1:
            raise RuntimeError(
                f"{self.fmu.instanceName}: fmi2DoStep(t = {t:.2f} s) returned status {status}"
            )

    def close(self, terminate):
        try:
            if terminate:
                self.fmu.terminate()
        finally:
            self.fmu.freeInstance()


class Accumulator:
    """``study/src/metrics.rs`` ``Accumulator``, line for line (same sums in the same order)."""

    def __init__(self, metrics_from, max_fin):
        self.frm = metrics_from
        self.lim = max_fin - 1e-12
        self.n = 0
        self.last_time = math.nan
        self.sq = [0.0, 0.0, 0.0, 0.0]
        self.mx = [0.0, 0.0, 0.0, 0.0]
        self.vsum = 0.0
        self.sat = 0

    def push(self, t, along, cross, vertical, stern, rudder):
        self.last_time = t
        if t < self.frm:
            return
        e3 = math.sqrt(along * along + cross * cross + vertical * vertical)
        sq, mx = self.sq, self.mx
        for i, v in enumerate((along, cross, vertical, e3)):
            sq[i] += v * v
            a = abs(v)
            if a > mx[i]:
                mx[i] = a
        self.vsum += vertical
        if abs(stern) >= self.lim or abs(rudder) >= self.lim:
            self.sat += 1
        self.n += 1

    def finish(self, error, lost_path):
        n = self.n
        rms = (lambda i: math.sqrt(self.sq[i] / n)) if n else (lambda i: math.nan)
        mx = (lambda i: self.mx[i]) if n else (lambda i: math.nan)
        m = {
            "samples": n,
            "end_time": self.last_time,
            "along_rms": rms(0),
            "along_max": mx(0),
            "cross_rms": rms(1),
            "cross_max": mx(1),
            "vertical_rms": rms(2),
            "vertical_max": mx(2),
            "vertical_mean": self.vsum / n if n else math.nan,
            "rms_3d": rms(3),
            "max_3d": mx(3),
            "fin_saturation": self.sat / n if n else math.nan,
            "failed": False,
            "failure_kind": "",
            "failure": "",
        }
        if error is not None:
            m.update(failed=True, failure_kind="error", failure=error)
        elif not (math.isfinite(m["rms_3d"]) and math.isfinite(m["max_3d"])):
            m.update(failed=True, failure_kind="non_finite",
                     failure="no finite error samples after metrics_from")
        elif m["max_3d"] > lost_path:
            m.update(failed=True, failure_kind="lost_path",
                     failure=f"3D error reached {m['max_3d']:.3f} m > {lost_path:g} m")
        return m


def run_row(row, plant, controller, sensors=None):
    """Flies one ``samples.csv`` row; returns the ``metrics.csv`` row as a dict.

    ``plant``, ``controller`` and ``sensors`` are :class:`FmuSource` objects. What each unit is
    set to is the row's scenario (``row["scenario"]["units"]``, from ``scenarios.jsonl``: the
    Rust ``scenario::Scenario::start_values``), applied by name; a scenario with a ``sensors``
    unit puts ``auv_sensors`` between plant and controller; such runs' metrics are of the TRUE
    position (as in the Rust engine), read from a second controller instance that is fed the
    true state and only reports its path errors. A scenario with a ``current_profile`` (a
    time-varying current) has it driven into the plant's current inputs at every communication
    point (and once in initialization), held over the step, as the Rust master drives them.
    """
    scenario = row["scenario"]
    duration, h = scenario["duration"], scenario["step"]
    start = scenario["units"]
    noisy = "sensors" in start
    units = []
    error = None
    acc = None
    try:
        p = _Unit(plant, "plant")
        units.append(p)
        c = _Unit(controller, "controller")
        units.append(c)
        twin = s = None
        if noisy:
            if sensors is None:
                raise ValueError("a row with sensor noise needs the sensor unit (auv_sensors.fmu)")
            s = _Unit(sensors, "sensors")
            units.insert(1, s)
            twin = _Unit(controller, "true_errors")
            units.append(twin)
            for name, v in start["sensors"].items():
                s.set(name, v)
        for name, v in start["plant"].items():
            p.set(name, v)
        for u in [c] + ([twin] if twin else []):
            for name, v in start["controller"].items():
                u.set(name, v)
            # The table's law name and the scenario's number agree by the unit's own list.
            if law_number(u.md, row["law"]) != start["controller"].get("law"):
                raise ValueError(f"law {row['law']!r} is not the scenario's law number")
        acc = Accumulator(row["metrics_from"], c.start("max_fin"))
        profile = scenario.get("current_profile")
        profile = CurrentProfile(profile) if profile is not None else None
        # The plant inputs the table drives, named by the scenario.
        p_current = p.vrs(scenario["current_inputs"]) if profile is not None else None
        current = (ctypes.c_double * 3)()

        def drive(t):
            if profile is not None:
                current[:] = profile.at(t)
                p.set_from(p_current, current)

        p_out = p.vrs(STATES)
        c_in = c.vrs(STATES)
        c_out = c.vrs(COMMANDS + ERRORS)
        p_in = p.vrs(COMMANDS)
        y = (ctypes.c_double * 12)()
        meas = (ctypes.c_double * 12)()
        u = (ctypes.c_double * 6)()
        if twin:
            t_in = twin.vrs(STATES)
            t_out = twin.vrs(ERRORS)
            e_true = (ctypes.c_double * 3)()
            s_in = s.vrs(STATES)
            s_out = s.vrs(["measured_" + n for n in STATES])

        for unit in units:
            unit.fmu.setupExperiment(startTime=0.0, stopTime=duration)
            unit.fmu.enterInitializationMode()
        # One exchange in initialization mode, as the Rust master does (the controller reads 0
        # until initialised, so this only matters for FMUs that compute outputs earlier).
        drive(0.0)
        p.get_into(p_out, y)
        if s is None:
            c.set_from(c_in, y)
        else:
            s.set_from(s_in, y)
            s.get_into(s_out, meas)
            c.set_from(c_in, meas)
        if twin:
            twin.set_from(t_in, y)
        c.get_into(c_out, u)
        p.set_from(p_in, u, 3)
        for unit in units:
            unit.fmu.exitInitializationMode()

        n = int(round(duration / h))
        for k in range(n + 1):
            t = duration if k == n else 0.0 + k * h
            drive(t)
            p.get_into(p_out, y)
            if s is None:
                c.set_from(c_in, y)
            else:
                s.set_from(s_in, y)
                s.get_into(s_out, meas)
                c.set_from(c_in, meas)
                twin.set_from(t_in, y)
            c.get_into(c_out, u)
            if twin is None:
                acc.push(t, u[3], u[4], u[5], u[1], u[2])
            else:
                twin.get_into(t_out, e_true)
                acc.push(t, e_true[0], e_true[1], e_true[2], u[1], u[2])
            if k == n:
                break
            p.set_from(p_in, u, 3)
            for unit in units:
                unit.do_step(t, h)
    except Exception as e:  # the run failed; its metrics cover the points recorded so far
        error = f"{type(e).__name__}: {e}"
    finally:
        for unit in units:
            try:
                unit.close(terminate=error is None)
            except Exception:
                pass
    if acc is None:
        acc = Accumulator(row["metrics_from"], 0.0)
    m = acc.finish(error, row["lost_path"])
    m.update(run=row["run"], case=row["case"], law=row["law"], engine="fmpy")
    return m
