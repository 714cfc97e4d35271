"""``samples.csv`` in, ``metrics.csv`` out: the formats of the Rust study crate."""

import csv
import json
import math
import os

from ._generated import (
    FIXED_COLUMNS,
    METRIC_COLUMNS,
    SCENARIO_COLUMN,
    SCENARIOS_FILE,
    STATES,
    STRUCTURE_COLUMNS,
)

INTS = {"run", "case", "noise_seed", "model_error_pattern"}


def read_scenarios(path):
    """``scenarios.jsonl`` (written beside ``samples.csv`` by the study crate, one JSON object
    per run from ``scenario::Scenario::to_json``) as ``{run: scenario}``."""
    out = {}
    with open(path) as f:
        for line, text in enumerate(f, start=1):
            if not text.strip():
                continue
            try:
                s = json.loads(text)
            except json.JSONDecodeError as e:
                raise ValueError(f"{path} line {line}: {e}") from None
            for key in ("run", "duration", "step", "units"):
                if key not in s:
                    raise ValueError(f"{path} line {line}: no `{key}`")
            if "plant" not in s["units"] or "controller" not in s["units"]:
                raise ValueError(f"{path} line {line}: a scenario needs a plant and a controller")
            out[int(s["run"])] = s
    return out


def read_samples(path):
    """Rows of ``samples.csv`` as dicts: numbers parsed (floats round-trip exactly), the
    perturbed plant coefficients under ``row["plant"]`` (name -> value), the initial state under
    ``row["x0"]`` (12 values), and the run's scenario (``scenarios.jsonl`` beside the table:
    what each unit is set to) under ``row["scenario"]``."""
    scen_path = os.path.join(os.path.dirname(os.path.abspath(path)), SCENARIOS_FILE)
    rows = []
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        if header[: len(FIXED_COLUMNS)] != FIXED_COLUMNS:
            raise ValueError(f"{path}: not a samples table (header must start with {FIXED_COLUMNS})")
        fixed, states = len(FIXED_COLUMNS), len(FIXED_COLUMNS) + len(STATES)
        x0 = [f"{s}0" for s in STATES]
        if header[fixed:states] != x0:
            raise ValueError(f"{path}: columns x0..r0 missing after the fixed columns")
        named = header[-1] == SCENARIO_COLUMN
        end = len(header) - int(named)
        # present when the study has [structure]
        structure = [c for c in header[states:end] if c.startswith("structure.")]
        if structure and header[end - len(STRUCTURE_COLUMNS) : end] != STRUCTURE_COLUMNS:
            raise ValueError(f"{path}: the structure columns must be {STRUCTURE_COLUMNS}, last")
        plant = header[states : end - len(structure)]
        for name in plant:
            if not name.startswith("plant."):
                raise ValueError(f"{path}: column `{name}` is not plant.<coefficient>")
        if not os.path.isfile(scen_path):
            raise ValueError(f"{scen_path} is missing: the study crate writes it beside {path}")
        scenarios = read_scenarios(scen_path)
        for line, fields in enumerate(reader, start=2):
            if not fields:
                continue
            if len(fields) != len(header):
                raise ValueError(f"{path} line {line}: {len(fields)} fields, header has {len(header)}")
            row = {}
            for k, v in zip(FIXED_COLUMNS, fields):
                row[k] = v if k == "law" else (int(v) if k in INTS else float(v))
            row["x0"] = [float(v) for v in fields[fixed:states]]
            row["plant"] = {n[len("plant."):]: float(v) for n, v in zip(plant, fields[states:])}
            # The structural knobs (plant actuator options, the controllers' max_thrust); the
            # units get them from the scenario, like every other value.
            row["structure"] = {
                n[len("structure."):]: float(v)
                for n, v in zip(structure, fields[end - len(structure) : end])
            }
            # The mission's name (the units get the mission itself from the scenario).
            row["scenario_name"] = fields[-1] if named else "paper"
            sc = scenarios.get(row["run"])
            if sc is None:
                raise ValueError(f"{scen_path}: no scenario for run {row['run']}")
            if sc["duration"] != row["duration"] or sc["step"] != row["step"]:
                raise ValueError(f"{scen_path}: run {row['run']} does not match {path}")
            row["scenario"] = sc
            rows.append(row)
    return rows


def _num(v):
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    if math.isnan(v):
        return "NaN"
    if math.isinf(v):
        return "inf" if v > 0 else "-inf"
    return repr(float(v))


def _row_values(r):
    out = []
    for k in METRIC_COLUMNS:
        v = r[k]
        if k == "failure":
            v = v.replace("\n", " ").replace("\r", " ")
        out.append(v if isinstance(v, str) else _num(v))
    return out


class Journal:
    """``metrics.partial.csv``: the metrics header, then one row per finished run in completion
    order, each flushed to the file as it arrives, so a study killed at any moment keeps every
    finished run (``--resume`` continues from it)."""

    def __init__(self, path, rows=()):
        import os

        tmp = str(path) + ".tmp"
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(METRIC_COLUMNS)
            for r in rows:
                w.writerow(_row_values(r))
        os.replace(tmp, path)
        self._f = open(path, "a", newline="")
        self._w = csv.writer(self._f, lineterminator="\n")

    def append(self, r):
        import os

        self._w.writerow(_row_values(r))
        self._f.flush()
        os.fsync(self._f.fileno())

    def close(self):
        self._f.close()


def read_journal(path):
    """The complete rows of a journal or metrics file, as dicts of the CSV text (written back
    verbatim by :func:`write_metrics`), with ``run`` as an int; a last line without its newline
    (a run being written when the study was killed) is left out."""
    with open(path, newline="") as f:
        text = f.read()
    text = text[: text.rfind("\n") + 1]
    lines = text.splitlines()
    if not lines:
        return []
    reader = csv.reader(lines)
    header = next(reader)
    if header != METRIC_COLUMNS:
        raise ValueError(f"{path}: not a metrics file (header {header})")
    rows = []
    for fields in reader:
        if len(fields) != len(header):
            raise ValueError(f"{path}: a row with {len(fields)} fields")
        r = dict(zip(header, fields))
        r["run"] = int(r["run"])
        rows.append(r)
    return rows


def write_metrics(path, results):
    """Writes ``metrics.csv`` (rows sorted by run id) from :func:`auv_study.run_row` results."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(METRIC_COLUMNS)
        for r in sorted(results, key=lambda r: r["run"]):
            w.writerow(_row_values(r))
