"""Every master flies the same missions: the 400 s paper mission with plant and controller (law 1,
the paper's AC law, and law 4, the adaptive law) and the three-unit sensor system (plant ->
sensors -> controller, law 1), at a fixed communication step of 0.02 s, in

- our runner (the `cosim` binary), Gauss-Seidel and Jacobi (`--coupling`);
- fmpy, mastered by hand (`auv_study.cosim.Coupled`) in either scheme, and its own `simulate_ssp`;
- libcosim (`libcosimpy`, from the shipped SSPs; in a child process, since it aborts its host
  on a unit error);
- Ecos (`ecospy`, the same units and connections).

For each master: the largest |dx|, |dy|, |dz| of the plant's position (m) over every
communication point against our runner in the scheme the master uses; and what the schemes
themselves change. `test_master_agreement.py` asserts on these; this script prints the README's
table from a fresh run:

    python tests/python/masters_agreement.py            # print the table
    python tests/python/masters_agreement.py --readme   # and replace it in README.md
    python tests/python/masters_agreement.py --compare oms.csv --case 1   # another tool's run

(with the FMUs of `cargo xtask fmu` in target/fmu and the venv of `cargo xtask test`).
"""
import argparse
import csv
import ctypes
import json
import os
import pathlib
import re
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))  # auv_study, when run as a script

from auv_study._generated import COMMANDS, STATES  # noqa: E402
from auv_study.cosim import GAUSS_SEIDEL, JACOBI, Coupled, Unit  # noqa: E402

FMU_DIR = ROOT / "target" / "fmu"
STOP = 400.0
STEP = 0.02
STEPS = int(round(STOP / STEP))
POSITION = ["x", "y", "z"]
# The missions: name -> (units in the runner's execution order, controller law, SSP).
CASES = {
    "plant + controller, law 1 (AC)": (("plant", "controller"), 1, "auv_system.ssp"),
    "plant + controller, law 4 (adaptive)": (("plant", "controller"), 4, "auv_system.ssp"),
    "plant + sensors + controller, law 1": (("plant", "sensors", "controller"), 1,
                                            "auv_system_sensors.ssp"),
}
# Same scheme, same units, same arithmetic: what two masters may differ by (m). The only
# legitimate difference is in the last bits of the communication times a master passes
# (libcosim counts nanoseconds, Ecos adds the step up).
SAME_SCHEME_TOLERANCE = 1e-9
README_BEGIN = "<!-- masters-agreement:begin -->"
README_END = "<!-- masters-agreement:end -->"


def fmu(unit):
    return str(FMU_DIR / f"auv_{unit}.fmu")


# --- our runner -------------------------------------------------------------------------------


def cosim_binary():
    """target/debug/cosim, built if needed."""
    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run([cargo, "build", "-q", "-p", "runner", "--bin", "cosim"], cwd=ROOT, check=True)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return str(target / "debug" / "cosim")


def run_runner(binary, units, law, coupling):
    """Our runner: returns {name: array over the STEPS + 1 communication points}."""
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / "run.csv"
        args = [binary, *(f"{u}={fmu(u)}" for u in units), "--stop", str(STOP), "--step",
                str(STEP), "--set", f"controller.law={law}", "--coupling", coupling,
                "--record", ",".join(f"plant.{n}" for n in POSITION), "--out", str(out)]
        subprocess.run(args, check=True, capture_output=True, text=True)
        with open(out, newline="") as f:
            rows = list(csv.DictReader(f))
    series = {"time": np.array([float(r["time"]) for r in rows])}
    for n in POSITION:
        series[n] = np.array([float(r[f"plant.{n}"]) for r in rows])
    return series


# --- fmpy, by hand ----------------------------------------------------------------------------


def _unit(name):
    """The packaged unit `auv_<name>` in fmpy (`auv_study.cosim.Unit`)."""
    return Unit(fmu(name), name)


def run_fmpy_by_hand(names, law, coupling, zero_start=False):
    """The units over fmpy's FMU2Slave in the given order, mastered by `auv_study`'s loop
    (`cosim.Coupled`: Gauss-Seidel sets each unit's inputs from earlier units before its
    outputs are read, the rest after every output is read; Jacobi reads every output before it
    sets any input, and at initialization makes as many passes as units). `zero_start`: fmpy's
    `simulate_ssp` start (no exchange at initialization, every input 0 for the first step), for
    the record only."""
    units = [_unit(n) for n in names]
    try:
        by_name = {u.name: u for u in units}
        by_name["controller"].set("law", law)
        system = Coupled(units, coupling=coupling)
        system.initialize(0.0, STOP, passes=0 if zero_start else None)
        if zero_start:
            for _, _, dst, name in system.wires:
                dst.put([name], [0.0])
        plant = by_name["plant"]
        position_vrs = plant.vrs(POSITION)
        position = (ctypes.c_double * len(POSITION))()

        def record(k, t):
            plant.get_into(position_vrs, position)
            return [t, *position]

        rows = np.array(system.run(STOP, STEP, record=record, exchange_first=not zero_start))
        return {"time": rows[:, 0], **{n: rows[:, 1 + i] for i, n in enumerate(POSITION)}}
    finally:
        for u in units:
            u.close()


def run_fmpy_simulate_ssp(ssp, law):
    """fmpy's own SSP master. Its row at `time` holds the outputs after the step from `time`
    (fmpy 0.3.32 `fmpy.ssp.simulation`), so the rows are put at `time + step`, after the start
    point, which `simulate_ssp` does not record (taken from the by-hand run of its scheme)."""
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import Parameter, ParameterSet

    law_set = ParameterSet(name="law", parameters=[
        Parameter(name="controller.law", type="Integer", value=str(law))])
    r = simulate_ssp(str(FMU_DIR / ssp), stop_time=STOP, step_size=STEP, parameter_set=law_set)
    n = min(len(r), STEPS)
    series = {"time": np.arange(1, n + 1) * STEP}
    for name in POSITION:
        series[name] = np.asarray(r[f"plant.{name}"][:n], dtype=float)
    return series


# --- libcosim, in a child process -------------------------------------------------------------


def _libcosim_child(ssp, law):
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    ex = CosimExecution.from_ssp_file(str(FMU_DIR / ssp), step_size=int(round(STEP * 1e9)))
    index = {s.name.decode(): s.index for s in ex.slave_infos()}
    refs = {name: {v.name.decode(): v.reference for v in ex.slave_variables(i)}
            for name, i in index.items()}
    ex.integer_initial_value(index["controller"], refs["controller"]["law"], law)
    series = CosimObserver.create_time_series(buffer_size=STEPS + 10)
    ex.add_observer(series)
    for n in POSITION:
        series.start_time_series(index["plant"], refs["plant"][n], CosimVariableType.REAL)
    ok = ex.simulate_until(int(round(STOP * 1e9)))
    # libcosimpy 0.0.6's time series hands out the sample of a step from the next step on
    # (checked: after `simulate_until(0.1 s)` the last sample is that of 0.08 s): one more
    # step, and the samples are cut at STOP.
    ok = ok and ex.step(1)
    out = {"ok": bool(ok)}
    for n in POSITION:
        t, _, x = series.time_series_real_samples(index["plant"], refs["plant"][n], from_step=0,
                                                  sample_count=STEPS + 5)
        keep = [i for i, ti in enumerate(t) if ti <= int(round(STOP * 1e9))]
        out["time"] = [t[i] * 1e-9 for i in keep]
        out[n] = [x[i] for i in keep]
    print(json.dumps(out))


def run_libcosim(ssp, law):
    p = subprocess.run([sys.executable, __file__, "--libcosim-child", ssp, str(law)],
                       capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        raise RuntimeError(f"libcosim on {ssp} failed:\n{p.stderr[-3000:]}")
    out = json.loads(p.stdout.strip().splitlines()[-1])
    if not out["ok"]:
        raise RuntimeError(f"libcosim on {ssp}: simulate_until returned false")
    return {k: np.asarray(out[k], dtype=float) for k in ["time", *POSITION]}


# --- Ecos -------------------------------------------------------------------------------------


def run_ecos(names, law):
    import ecospy

    ecospy.EcosLib.set_log_level("warn")
    ss = ecospy.EcosSimulationStructure()
    for name in names:
        ss.add_model(name, fmu(name))
    source = "sensors::measured_" if "sensors" in names else "plant::"
    for n in STATES:
        if "sensors" in names:
            ss.make_real_connection(f"plant::{n}", f"sensors::{n}")
        ss.make_real_connection(f"{source}{n}", f"controller::{n}")
    for n in COMMANDS:
        ss.make_real_connection(f"controller::{n}", f"plant::{n}")
    ss.add_parameter_set("law", {"controller::law": law})
    sim = ecospy.EcosSimulation(structure=ss, step_size=STEP)
    sim.init(parameter_set="law")
    rows = [[sim.get_time(), *(sim.get_real(f"plant::{n}") for n in POSITION)]]
    for _ in range(STEPS):
        sim.step(1)
        rows.append([sim.get_time(), *(sim.get_real(f"plant::{n}") for n in POSITION)])
    sim.terminate()
    sim.free()
    rows = np.array(rows)
    return {"time": rows[:, 0], **{n: rows[:, 1 + i] for i, n in enumerate(POSITION)}}


# --- comparison -------------------------------------------------------------------------------


def largest_differences(run, reference):
    """max |d| per position coordinate over the communication points both have (matched by
    step number); the points must cover the whole mission."""
    k_run = np.rint(np.asarray(run["time"]) / STEP).astype(int)
    k_ref = np.rint(np.asarray(reference["time"]) / STEP).astype(int)
    common, i_run, i_ref = np.intersect1d(k_run, k_ref, return_indices=True)
    if len(common) < STEPS or common[-1] != STEPS:
        raise AssertionError(f"the run covers {len(common)} of {STEPS + 1} points")
    return {n: float(np.max(np.abs(np.asarray(run[n])[i_run] - np.asarray(reference[n])[i_ref])))
            for n in POSITION}


RUNNER = "our runner (`cosim`)"
RUNNER_JACOBI = "our runner (`cosim --coupling jacobi`)"
FMPY_SSP = "fmpy 0.3.32 `simulate_ssp`"
BY_HAND = "that scheme by hand in fmpy"
# Each master, its coupling scheme (README says where each was read) and what it is held
# against: our runner in the same scheme.
MASTERS = {
    "fmpy 0.3.32, mastered by hand": ("Gauss–Seidel", RUNNER),
    "fmpy 0.3.32, mastered by hand, Jacobi": ("Jacobi", RUNNER_JACOBI),
    "libcosim 0.11.2 (libcosimpy 0.0.6), the SSP": ("Jacobi", RUNNER_JACOBI),
    "Ecos 0.7.2 (ecospy)": ("Jacobi", RUNNER_JACOBI),
    FMPY_SSP: ("Jacobi from all-zero inputs", BY_HAND),
}
# What the schemes themselves change: (run, held against).
SCHEME_EFFECTS = [(RUNNER_JACOBI, RUNNER), (FMPY_SSP, RUNNER_JACOBI)]
NOT_MEASURED = {
    "OMSimulator 3.0": ("Gauss–Seidel", RUNNER,
                        "not measured on this commit (recipe: docs/OMSIMULATOR.md)"),
}


def measure(binary):
    """Every master on every case: a list of dicts (run, reference, case, same_scheme, the
    largest differences per coordinate)."""
    results = []
    for case, (units, law, ssp) in CASES.items():
        flown = {
            RUNNER: run_runner(binary, units, law, GAUSS_SEIDEL),
            RUNNER_JACOBI: run_runner(binary, units, law, JACOBI),
            "fmpy 0.3.32, mastered by hand": run_fmpy_by_hand(units, law, GAUSS_SEIDEL),
            "fmpy 0.3.32, mastered by hand, Jacobi": run_fmpy_by_hand(units, law, JACOBI),
            FMPY_SSP: run_fmpy_simulate_ssp(ssp, law),
            BY_HAND: run_fmpy_by_hand(units, law, JACOBI, zero_start=True),
            "libcosim 0.11.2 (libcosimpy 0.0.6), the SSP": run_libcosim(ssp, law),
            "Ecos 0.7.2 (ecospy)": run_ecos(units, law),
        }
        pairs = [(m, ref, True) for m, (_, ref) in MASTERS.items()]
        pairs += [(m, ref, False) for m, ref in SCHEME_EFFECTS]
        for master, reference, same_scheme in pairs:
            results.append({"master": master, "reference": reference, "case": case,
                            "same_scheme": same_scheme,
                            "diff": largest_differences(flown[master], flown[reference])})
    return results


def _num(x):
    return "0" if x == 0 else f"{x:.1e}"


def table(results):
    cases = list(CASES)
    head = "| master | coupling | held against | " + " | ".join(cases) + " |"
    lines = [head, "|---" * (3 + len(cases)) + "|"]
    cell = {(r["master"], r["reference"], r["case"]): r["diff"] for r in results}

    def row(master, scheme, reference):
        cells = [", ".join(_num(cell[master, reference, c][n]) for n in POSITION) for c in cases]
        lines.append(f"| {master} | {scheme} | {reference} | " + " | ".join(cells) + " |")

    for master, (scheme, reference) in MASTERS.items():
        row(master, scheme, reference)
    for master, (scheme, reference, why) in NOT_MEASURED.items():
        lines.append(f"| {master} | {scheme} | {reference} | " + " | ".join([why] * len(cases))
                     + " |")
    lines.append("| *what the scheme changes:* | | | " + " | ".join([""] * len(cases)) + " |")
    for master, reference in SCHEME_EFFECTS:
        row(master, "", reference)
    return "\n".join(lines)


def write_readme(text):
    readme = ROOT / "README.md"
    body = readme.read_text()
    pattern = re.compile(re.escape(README_BEGIN) + ".*?" + re.escape(README_END), re.S)
    if not pattern.search(body):
        raise SystemExit(f"README.md has no {README_BEGIN} ... {README_END} block")
    readme.write_text(pattern.sub(lambda _: f"{README_BEGIN}\n{text}\n{README_END}", body))


def read_external(path):
    """A master's result file (CSV with a `time` column and columns ending in `plant.x`,
    `plant.y`, `plant.z`, as OMSimulator writes them); of rows with the same time (a tool that
    writes a point before and after its inputs are passed on) the last one counts."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0])
    time_column = next(c for c in header if c.strip().lower() == "time")
    columns = {}
    for n in POSITION:
        found = [c for c in header if c.strip().endswith(f"plant.{n}")]
        if len(found) != 1:
            raise SystemExit(f"{path}: want one column ending in plant.{n}, found {found}")
        columns[n] = found[0]
    last = {}
    for r in rows:
        last[round(float(r[time_column]) / STEP)] = [float(r[columns[n]]) for n in POSITION]
    steps = sorted(last)
    series = {"time": np.array(steps) * STEP}
    for i, n in enumerate(POSITION):
        series[n] = np.array([last[k][i] for k in steps])
    return series


def compare_external(binary, path, case):
    units, law, _ = CASES[case]
    run = read_external(path)
    lines = [f"{path} against our runner, {case}:"]
    for coupling in (GAUSS_SEIDEL, JACOBI):
        d = largest_differences(run, run_runner(binary, units, law, coupling))
        lines.append(f"  {coupling:<13} max |dx|, |dy|, |dz| = "
                     + ", ".join(_num(d[n]) for n in POSITION) + " m")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--readme", action="store_true", help="replace the table in README.md")
    ap.add_argument("--compare", metavar="CSV", help="compare another master's result file "
                    "(e.g. OMSimulator's, docs/OMSIMULATOR.md) with our runner instead")
    ap.add_argument("--case", type=int, choices=range(1, len(CASES) + 1), default=1,
                    help="with --compare: the mission, " + "; ".join(
                        f"{i} = {c}" for i, c in enumerate(CASES, 1)))
    ap.add_argument("--libcosim-child", nargs=2, metavar=("SSP", "LAW"), help=argparse.SUPPRESS)
    a = ap.parse_args(argv)
    if a.libcosim_child:
        _libcosim_child(a.libcosim_child[0], int(a.libcosim_child[1]))
        return 0
    if a.compare:
        print(compare_external(cosim_binary(), a.compare, list(CASES)[a.case - 1]))
        return 0
    text = table(measure(cosim_binary()))
    print(text)
    if a.readme:
        write_readme(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
