"""One run: the packaged FMUs co-simulated with fmpy, with the scheme of the Rust master
(``runner/src/lib.rs``: :class:`Coupled`, which the Python tests fly too) and the metrics of
``study/src/metrics.rs``.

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


GAUSS_SEIDEL = "gauss-seidel"
JACOBI = "jacobi"


class Unit:
    """One FMI 2 co-simulation instance called ``name`` of the FMU ``src`` (an
    :class:`FmuSource` or the path of an ``.fmu``), unzipped once per process. The loop calls
    fmpy's ctypes functions directly (its wrappers convert lists at every call)."""

    def __init__(self, src, name):
        if not isinstance(src, FmuSource):
            src = FmuSource.from_path(src)
        self.name = name
        self.dir, self.md = _unzipped(src)
        self.var = {v.name: v for v in self.md.modelVariables}
        self.vr = {n: v.valueReference for n, v in self.var.items()}
        self.fmu = self._instantiate()

    def _instantiate(self):
        fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        fmu.instantiate(loggingOn=False)
        fn = getattr(fmu, "_functions", {})
        self._get = fn.get("fmi2GetReal")
        self._set = fn.get("fmi2SetReal")
        self._step = fn.get("fmi2DoStep")
        self.c = fmu.component
        return fmu

    def names(self, causality):
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def real_outputs(self):
        return [v.name for v in self.md.modelVariables
                if v.causality == "output" and v.type in ("Real", "Float64")]

    def vrs(self, names):
        return (ctypes.c_uint * len(names))(*[self.vr[n] for n in names])

    def start(self, name):
        return float(self.var[name].start)

    def set(self, name, value):
        v = self.var.get(name)
        if v is None:
            raise ValueError(f"{self.name}: the unit has no variable `{name}`")
        if v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        elif v.type == "String":
            self.fmu.setString([v.valueReference], [str(value)])
        else:
            self.fmu.setReal([v.valueReference], [float(value)])

    def get(self, names):
        buf = (ctypes.c_double * len(names))()
        self.get_into(self.vrs(names), buf)
        return list(buf)

    def put(self, names, values):
        self.set_from(self.vrs(names), (ctypes.c_double * len(names))(*values))

    def get_into(self, vrs, buf, n=None):
        n = len(vrs) if n is None else n
        if self._get is None:
            buf[:n] = self.fmu.getReal(list(vrs)[:n])
            return
        status = self._get(self.c, vrs, n, buf)
        if status > 1:
            raise RuntimeError(f"{self.name}: fmi2GetReal returned status {status}")

    def set_from(self, vrs, buf, n=None):
        n = len(vrs) if n is None else n
        if self._set is None:
            self.fmu.setReal(list(vrs)[:n], list(buf)[:n])
            return
        status = self._set(self.c, vrs, n, buf)
        if status > 1:
            raise RuntimeError(f"{self.name}: fmi2SetReal returned status {status}")

    def do_step(self, t, h):
        if self._step is None:
            self.fmu.doStep(t, h)
            return
        status = self._step(self.c, t, h, 1)
        if status > 1:
            raise RuntimeError(f"{self.name}: fmi2DoStep(t = {t:.2f} s) returned status {status}")

    def enter_initialization(self, start=0.0, stop=None):
        self.fmu.setupExperiment(startTime=start, stopTime=stop)
        self.fmu.enterInitializationMode()

    def exit_initialization(self):
        self.fmu.exitInitializationMode()

    def initialize(self, start=0.0, stop=None, **parameters):
        """Initialization without an exchange: the parameters set, then in and out of
        initialization mode (a :class:`Coupled` system's ``initialize`` exchanges inside)."""
        self.fmu.setupExperiment(startTime=start, stopTime=stop)
        for name, value in parameters.items():
            self.set(name, value)
        self.fmu.enterInitializationMode()
        self.exit_initialization()

    def close(self, terminate=True):
        try:
            if terminate:
                self.fmu.terminate()
        finally:
            self.fmu.freeInstance()


def connections(units):
    """The wiring rule of the project's masters for any number of units: each input `n` is fed
    by the first other unit with an output `measured_n`, else by the first with an output `n`.
    Returns [(source unit, output name, destination unit, input name)]."""
    out = []
    for dst in units:
        for name in dst.names("input"):
            for wanted in ("measured_" + name, name):
                src = next((u for u in units if u is not dst and wanted in u.names("output")), None)
                if src is not None:
                    out.append((src, wanted, dst, name))
                    break
    return out


class Coupled:
    """Units wired output -> input and stepped together at fixed communication points: the
    scheme of the Rust master (``runner/src/lib.rs``).

    ``wires`` (default :func:`connections`) are ``(source, output, destination, input)``;
    ``reads`` (``{unit: [output names]}``) are outputs read besides the wired ones. An exchange
    in Gauss-Seidel (``coupling``): for each unit in the given order, its inputs from earlier
    units are set, then its outputs read; the inputs from later units are set after every
    output is read. In Jacobi every output is read before any input is set.
    """

    def __init__(self, units, wires=None, coupling=GAUSS_SEIDEL, reads=None):
        if coupling not in (GAUSS_SEIDEL, JACOBI):
            raise ValueError(f"unknown coupling {coupling!r}")
        self.units = list(units)
        self.coupling = coupling
        self.wires = connections(self.units) if wires is None else list(wires)
        reads = reads or {}
        self.read_names = {}
        for u in self.units:
            names = []
            for n in [o for s, o, _, _ in self.wires if s is u] + list(reads.get(u, [])):
                if n not in names:
                    names.append(n)
            self.read_names[u] = names
        self._read_vrs = {u: u.vrs(n) for u, n in self.read_names.items()}
        self._buffers = {u: (ctypes.c_double * len(n))() for u, n in self.read_names.items()}
        rank = {u: i for i, u in enumerate(self.units)}
        groups = {}
        for src, out, dst, name in self.wires:
            idx, names = groups.setdefault((src, dst), ([], []))
            idx.append(self.read_names[src].index(out))
            names.append(name)
        forward = {u: [] for u in self.units}
        backward = []
        for (src, dst), (idx, names) in groups.items():
            n = len(idx)
            # The source's buffer itself when the wired outputs are its first reads in order.
            gather = None if idx == list(range(n)) else idx
            buf = self._buffers[src] if gather is None else (ctypes.c_double * n)()
            op = (dst.set_from, dst.vrs(names), buf, n, gather, self._buffers[src])
            if coupling == GAUSS_SEIDEL and rank[src] < rank[dst]:
                forward[dst].append(op)
            else:
                backward.append(op)
        # An exchange as one flat list of calls `f(vrs, buf, n)`, after `buf` is gathered.
        self._plan = []
        for u in self.units:
            self._plan += forward[u]
            if self.read_names[u]:
                b = self._buffers[u]
                self._plan.append((u.get_into, self._read_vrs[u], b, len(b), None, None))
        self._plan += backward

    def exchange(self):
        """One exchange of every wire."""
        for f, vrs, buf, n, gather, src in self._plan:
            if gather is not None:
                buf[:] = [src[i] for i in gather]
            f(vrs, buf, n)

    def buffer(self, unit):
        """What ``unit``'s reads gave at the last exchange (ctypes, in ``read_names`` order)."""
        return self._buffers[unit]

    def values(self, unit):
        """``{output: value}`` of ``unit``'s reads at the last exchange."""
        return dict(zip(self.read_names[unit], self._buffers[unit]))

    def initialize(self, start=0.0, stop=None, passes=None, drive=None):
        """Every unit into initialization mode, ``passes`` exchanges (default: one in
        Gauss-Seidel, as many as units in Jacobi; ``drive(0, start)`` before each), out again.
        Start values are set before (``Unit.set``)."""
        for u in self.units:
            u.enter_initialization(start, stop)
        if passes is None:
            passes = 1 if self.coupling == GAUSS_SEIDEL else len(self.units)
        for _ in range(passes):
            if drive is not None:
                drive(0, start)
            self.exchange()
        for u in self.units:
            u.exit_initialization()

    def run(self, stop, step, start=0.0, drive=None, record=None, exchange_first=True):
        """The points ``t_k = start + k step`` up to ``t_N = stop``: at each, ``drive(k, t)``
        (inputs a master sets itself), an exchange, ``record(k, t)`` (its results that are
        not None are returned in a list), then every unit steps (not after the last point, so
        the units are left at ``stop``). ``exchange_first=False``: no exchange at ``start``
        (the inputs stay as they are)."""
        rows = []
        n = int(round((stop - start) / step))
        for k in range(n + 1):
            t = stop if k == n else start + k * step
            if drive is not None:
                drive(k, t)
            if exchange_first or k > 0:
                self.exchange()
            if record is not None:
                row = record(k, t)
                if row is not None:
                    rows.append(row)
            if k == n:
                break
            for u in self.units:
                u.do_step(t, step)
        return rows


def closed_loop(plant, controller, stop, step=0.02, start=0.0):
    """Plant and controller, already initialized, wired by name and flown from ``start`` to
    ``stop`` in Gauss-Seidel (plant first); returns ``[(t, {plant's wired outputs},
    {controller's Real outputs})]``, one per point."""
    system = Coupled([plant, controller], reads={controller: controller.real_outputs()})
    return system.run(stop, step, start=start, record=lambda k, t: (
        t, system.values(plant), system.values(controller)))


def system_loop(units, stop, step=0.02, start=0.0):
    """``units``, already initialized, wired by :func:`connections` and flown in Gauss-Seidel
    in the given order; returns ``[(t, {unit name: {Real output: value}})]``."""
    system = Coupled(units, reads={u: u.real_outputs() for u in units})
    return system.run(stop, step, start=start, record=lambda k, t: (
        t, {u.name: system.values(u) for u in units}))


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
    position (as in the Rust engines: ``scenario::TrueErrors``, the one true-error rule), read
    from a second controller instance, the meter, that is fed the true state and only reports
    its errors: it is set to the scenario's controller values and then to
    ``row["scenario"]["true_error_meter"]``, the values under which a controller's errors are
    the rule's (written by the Rust side from the rule, ``TrueErrors::METER_VALUES``). A
    scenario with a ``current_profile`` (a time-varying current) has it driven into the plant's
    current inputs at every communication point (and once in initialization), held over the
    step, as the Rust master drives them.
    """
    scenario = row["scenario"]
    duration, h = scenario["duration"], scenario["step"]
    start = scenario["units"]
    noisy = "sensors" in start
    units = []
    error = None
    acc = None
    try:
        p = Unit(plant, "plant")
        units.append(p)
        c = Unit(controller, "controller")
        units.append(c)
        meter = s = None
        if noisy:
            if sensors is None:
                raise ValueError("a row with sensor noise needs the sensor unit (auv_sensors.fmu)")
            if "true_error_meter" not in scenario:
                raise ValueError("a row with sensor noise needs the scenario's true_error_meter "
                                 "(a samples table of an older study: draw it again)")
            s = Unit(sensors, "sensors")
            units.insert(1, s)
            meter = Unit(controller, "true_errors")
            units.append(meter)
            for name, v in start["sensors"].items():
                s.set(name, v)
        for name, v in start["plant"].items():
            p.set(name, v)
        for u in [c] + ([meter] if meter else []):
            for name, v in start["controller"].items():
                u.set(name, v)
            # The table's law name and the scenario's number agree by the unit's own list.
            if law_number(u.md, row["law"]) != start["controller"].get("law"):
                raise ValueError(f"law {row['law']!r} is not the scenario's law number")
        if meter:
            for name, v in scenario["true_error_meter"].items():
                meter.set(name, v)
        acc = Accumulator(row["metrics_from"], c.start("max_fin"))
        profile = scenario.get("current_profile")
        profile = CurrentProfile(profile) if profile is not None else None
        # The plant inputs the table drives, named by the scenario.
        p_current = p.vrs(scenario["current_inputs"]) if profile is not None else None
        current = (ctypes.c_double * 3)()

        def drive(k, t):
            current[:] = profile.at(t)
            p.set_from(p_current, current)

        # The wires of the Rust master: plant -> (sensors ->) controller -> plant; the meter
        # reads the plant's state.
        source = p if s is None else s
        prefix = "" if s is None else "measured_"
        wires = [(source, prefix + n, c, n) for n in STATES]
        wires += [(c, n, p, n) for n in COMMANDS]
        if s is not None:
            wires += [(p, n, s, n) for n in STATES] + [(p, n, meter, n) for n in STATES]
        system = Coupled(units, wires, reads={c: ERRORS, meter: ERRORS} if meter else {c: ERRORS})
        out = system.buffer(c)
        i_err = [system.read_names[c].index(n) for n in ERRORS]
        i_fin = [system.read_names[c].index(n) for n in ("stern_plane", "rudder")]
        errors = system.buffer(meter) if meter else out
        j_err = [system.read_names[meter].index(n) for n in ERRORS] if meter else i_err

        def record(k, t):
            acc.push(t, errors[j_err[0]], errors[j_err[1]], errors[j_err[2]], out[i_fin[0]],
                     out[i_fin[1]])

        # One exchange in initialization mode, as the Rust master does (the controller reads 0
        # until initialised, so this only matters for FMUs that compute outputs earlier).
        drive = drive if profile is not None else None
        system.initialize(0.0, duration, drive=drive)
        system.run(duration, h, drive=drive, record=record)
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
