"""A small fmpy-based master for the tests: Gauss-Seidel with controller feed-through, the same
scheme as the project's Rust runner (plant outputs -> controller inputs -> controller outputs ->
plant inputs -> doStep both)."""
import shutil

import fmpy
from fmpy.fmi2 import FMU2Slave


class Unit:
    def __init__(self, path, name):
        self.md = fmpy.read_model_description(path)
        self.dir = fmpy.extract(path)
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.name = name
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.var = {v.name: v for v in self.md.modelVariables}
        self.fmu.instantiate()

    def names(self, causality):
        return [v.name for v in self.md.modelVariables if v.causality == causality]

    def set(self, name, value):
        v = self.var[name]
        if v.type == "Real":
            self.fmu.setReal([v.valueReference], [float(value)])
        elif v.type == "Integer":
            self.fmu.setInteger([v.valueReference], [int(value)])
        elif v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        else:
            self.fmu.setString([v.valueReference], [str(value)])

    def vrs(self, names):
        return [self.vr[n] for n in names]

    def get(self, names):
        return self.fmu.getReal(self.vrs(names))

    def real_outputs(self):
        return [v.name for v in self.md.modelVariables if v.causality == "output" and v.type in ("Real", "Float64")]

    def put(self, names, values):
        self.fmu.setReal([self.vr[n] for n in names], list(values))

    def initialize(self, start=0.0, **parameters):
        self.fmu.setupExperiment(startTime=start)
        for k, v in parameters.items():
            self.set(k, v)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def closed_loop(plant, controller, stop, step=0.02, start=0.0, record=None):
    """Couples by name and runs; returns a list of (t, plant outputs dict, controller outputs dict)."""
    p_out = [n for n in plant.names("output") if n in controller.names("input")]
    c_out = [n for n in controller.names("output") if n in plant.names("input")]
    c_diag = controller.real_outputs()
    rows = []
    n = int(round((stop - start) / step))
    for k in range(n + 1):
        t = start + k * step
        y = plant.get(p_out)
        controller.put(p_out, y)
        u = controller.get(c_out)
        plant.put(c_out, u)
        rows.append((t, dict(zip(p_out, y)), dict(zip(c_diag, controller.get(c_diag)))))
        if k == n:
            break
        plant.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
        controller.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    return rows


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


def system_loop(units, stop, step=0.02, start=0.0):
    """Gauss-Seidel over `units` in the given order (each unit's feed-through inputs come from
    units before it), wired by `connections`. Returns a list of (t, {unit name: {output: value}})."""
    wires = connections(units)
    order = {id(u): i for i, u in enumerate(units)}
    rows = []
    n = int(round((stop - start) / step))
    for k in range(n + 1):
        t = start + k * step
        values = {}
        for u in units:
            for src, out, dst, name in wires:
                if dst is u and order[id(src)] < order[id(u)]:
                    u.put([name], [values[src.name][out]])
            outs = u.real_outputs()
            values[u.name] = dict(zip(outs, u.get(outs)))
        for src, out, dst, name in wires:
            if order[id(src)] >= order[id(dst)]:
                dst.put([name], [values[src.name][out]])
        rows.append((t, values))
        if k == n:
            break
        for u in units:
            u.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=step)
    return rows
