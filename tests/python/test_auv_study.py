"""The Dask engine (python/auv_study) against the Rust study engine: the same sample table
gives the same metrics (the fmpy loop and the Rust master drive the same FMU binaries), on a
LocalCluster; plus the formats."""
import csv
import math
import pathlib
import subprocess

import pytest

import auv_study
from auv_study.engine import load_fmus, run_dask, run_local
from auv_study.noise import Gaussian

STUDY = """
name = "pytest"
cases = 2
seed = 11
duration = 60.0
metrics_from = 20.0
controllers = ["AC", "PID", "extended"]

[perturbation]
relative = 0.3
independent = ["damping", "lift", "control"]

[[perturbation.group]]
name = "added_mass"
coefficients = ["added_mass"]
correlation = 0.8

[current]
speed = [0.0, 0.3]

[noise]
scales = [0.0, 1.0]
position = 0.1
attitude_deg = 0.5
velocity = 0.02
rate_deg = 0.2

# Structural knobs (a plant the controllers were not derived from): both engines fly them.
[structure]
factors = { buoyancy = [0.98, 1.0] }
fin_time_constant = [0.0, 0.3]
thruster_time_constant = [0.0, 0.3]
propeller_kj = [-0.1, 0.0]
propeller_model = 1
max_thrust = 20.0
"""

PYTHON_DIR = pathlib.Path(__file__).resolve().parents[2] / "python"
NUMERIC = [c for c in auv_study.METRIC_COLUMNS if c not in ("law", "engine", "failure_kind", "failure")]


def run_rust_study(tmp_path_factory, name, text, study_binary, plant_fmu):
    """Runs the study file `text` with the Rust study binary (FMU engine) in a fresh directory;
    returns (that directory, the directory of the packaged units)."""
    d = tmp_path_factory.mktemp(name)
    (d / "study.toml").write_text(text)
    fmu_dir = str(plant_fmu).rsplit("/", 1)[0]
    subprocess.run(
        [study_binary, "run", str(d / "study.toml"), "--out", str(d), "--fmu-dir", fmu_dir,
         "--no-plots", "--quiet"],
        check=True,
    )
    return d, fmu_dir


@pytest.fixture(scope="module")
def rust_study(tmp_path_factory, study_binary, plant_fmu):
    return run_rust_study(tmp_path_factory, "study", STUDY, study_binary, plant_fmu)


def _read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _assert_same(rust_rows, py_rows):
    assert len(rust_rows) == len(py_rows)
    for a, b in zip(rust_rows, sorted(py_rows, key=lambda r: int(r["run"]))):
        assert a["run"] == b["run"] and a["law"] == b["law"]
        assert a["failed"] == b["failed"], (a, b)
        for k in NUMERIC:
            x, y = float(a[k]), float(b[k])
            assert (math.isnan(x) and math.isnan(y)) or abs(x - y) <= 1e-9 * (1 + abs(x)), (k, a, b)


def test_table_has_noisy_and_clean_rows(rust_study):
    d, _ = rust_study
    rows = auv_study.read_samples(d / "samples.csv")
    assert len(rows) == 6
    assert {r["noise_scale"] for r in rows} == {0.0, 1.0}
    # the structural draws are columns of the table and values of the scenario
    for r in rows:
        assert 0.0 <= r["structure"]["fin_time_constant"] <= 0.3
        assert r["structure"]["propeller_model"] == 1.0
        plant = r["scenario"]["units"]["plant"]
        assert plant["fin_time_constant"] == r["structure"]["fin_time_constant"]
        assert plant["propeller_model"] == 1
        assert r["scenario"]["units"]["controller"]["max_thrust"] == 20.0
        assert "buoyancy" in r["plant"]
    # every row, noisy or not, was flown through the FMUs in Rust (noisy ones with the sensor unit)
    engines = {r["run"]: r["engine"] for r in _read(d / "metrics.csv")}
    assert set(engines.values()) == {"fmu"}


def test_local_cluster_gives_the_rust_metrics(rust_study, tmp_path):
    from distributed import Client, LocalCluster

    d, fmu_dir = rust_study
    rows = auv_study.read_samples(d / "samples.csv")
    plant, controller, sensors = load_fmus(fmu_dir)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        results = run_dask(client, rows, plant, controller, sensors=sensors)
    out = tmp_path / "metrics.csv"
    auv_study.write_metrics(out, results)
    py = _read(out)
    assert list(py[0].keys()) == auv_study.METRIC_COLUMNS
    assert {r["engine"] for r in py} == {"fmpy"}
    _assert_same(_read(d / "metrics.csv"), py)


def test_cli_in_process_writes_the_same_columns(rust_study, tmp_path):
    import sys

    d, fmu_dir = rust_study
    out = tmp_path / "m.csv"
    subprocess.run(
        [sys.executable, "-m", "auv_study", "run", "--samples", str(d / "samples.csv"),
         "--fmu-dir", fmu_dir, "--in-process", "--limit", "3", "--out", str(out), "--quiet"],
        check=True, cwd=str(d),
        env={"PYTHONPATH": str(PYTHON_DIR), "PATH": "/usr/bin:/bin"},
    )
    with open(d / "metrics.csv") as f:
        rust_header = f.readline().strip().split(",")
    py = _read(out)
    assert rust_header == list(py[0].keys())
    _assert_same(_read(d / "metrics.csv")[:3], py)


def test_gaussian_is_deterministic_and_standard():
    a, b = Gaussian(42), Gaussian(42)
    xs = [a.sample() for _ in range(20000)]
    assert xs == [b.sample() for _ in range(20000)]
    mean = sum(xs) / len(xs)
    var = sum((x - mean) ** 2 for x in xs) / len(xs)
    assert abs(mean) < 0.03 and abs(var - 1) < 0.05


def test_bad_samples_file_is_rejected(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("run,case,law\n0,0,AC\n")
    with pytest.raises(ValueError, match="not a samples table"):
        auv_study.read_samples(p)


def test_failed_run_is_reported_not_raised(rust_study):
    d, fmu_dir = rust_study
    row = auv_study.read_samples(d / "samples.csv")[0]
    # the plant is what the scenario sets on the unit
    units = dict(row["scenario"]["units"], plant=dict(row["scenario"]["units"]["plant"], X_uu=float("nan")))
    row = dict(row, scenario=dict(row["scenario"], units=units))
    plant, controller, _ = load_fmus(fmu_dir)
    m = run_local([row], plant, controller)[0]
    assert m["failed"] and m["failure_kind"] == "error" and m["failure"]


# E6 in a study (`scenario = "mss_remus100"`): MSS's waypoints and its time-varying current, whose
# start each case draws; 530 s takes the runs through the current's turn at 500 s.
MSS_STUDY = """
name = "pytest-mss"
cases = 1
seed = 5
duration = 530.0
metrics_from = 490.0
lost_path = 50.0
controllers = ["ALOS", "extended"]
scenario = "mss_remus100"

[current]
speed = [0.3, 0.7]
toward_deg = [120.0, 180.0]
"""


@pytest.fixture(scope="module")
def rust_mss_study(tmp_path_factory, study_binary, plant_fmu):
    return run_rust_study(tmp_path_factory, "study_mss", MSS_STUDY, study_binary, plant_fmu)


def test_the_python_engine_flies_the_time_varying_current_of_e6(rust_mss_study, tmp_path):
    d, fmu_dir = rust_mss_study
    rows = auv_study.read_samples(d / "samples.csv")
    assert [r["law"] for r in rows] == ["ALOS", "extended"]
    assert {r["scenario_name"] for r in rows} == {"mss_remus100"}
    for r in rows:
        table = r["scenario"]["current_profile"]
        profile = auv_study.cosim.CurrentProfile(table)
        # The drawn start is where the table starts; the current then turns and grows.
        assert profile.at(0.0) == [r["current_north"], r["current_east"], r["current_down"]]
        assert profile.at(530.0) != profile.at(0.0)
        assert r["scenario"]["units"]["controller"]["waypoints"]
    plant, controller, _ = load_fmus(fmu_dir)
    py = run_local(rows, plant, controller)
    assert not any(m["failed"] for m in py), py
    rust = _read(d / "metrics.csv")
    assert {r["engine"] for r in rust} == {"fmu"}
    out = tmp_path / "metrics.csv"
    auv_study.write_metrics(out, py)
    _assert_same(rust, _read(out))
    # Flown in the start current held constant, the same rows give other numbers: the table
    # is what the plant saw.
    held = [dict(r, scenario={k: v for k, v in r["scenario"].items() if k != "current_profile"})
            for r in rows]
    constant = run_local(held, plant, controller)
    assert all(a["cross_rms"] != b["cross_rms"] for a, b in zip(py, constant))


# Law 4 on a thrust-limited vehicle under sensor noise: thrust saturates and its speed governor
# holds the law's reference clock back, so the true errors depend on how they are measured.
GOVERNED_STUDY = """
name = "pytest-governed"
cases = 2
seed = 3
duration = 120.0
metrics_from = 20.0
controllers = ["adaptive"]

[noise]
scales = [1.0]
position = 0.1
attitude_deg = 0.5
velocity = 0.02
rate_deg = 0.2

[structure]
max_thrust = MAX_THRUST
"""
GOVERNED_MAX_THRUST = 5.0


@pytest.fixture(scope="module")
def rust_governed_study(tmp_path_factory, study_binary, plant_fmu):
    text = GOVERNED_STUDY.replace("MAX_THRUST", repr(GOVERNED_MAX_THRUST))
    return run_rust_study(tmp_path_factory, "study_governed", text, study_binary, plant_fmu)


def test_the_python_engine_measures_true_errors_by_the_rust_rule(rust_governed_study, tmp_path):
    """The Python engine's true errors (its meter instance, set to the scenario's
    `true_error_meter`) are `scenario::TrueErrors`' while law 4's governor engages: the
    metrics are the Rust FMU engine's to 1e-9. A meter that is a plain second controller (its
    governor follows its own saturation) measures other errors here, so the case tests it."""
    d, fmu_dir = rust_governed_study
    rows = auv_study.read_samples(d / "samples.csv")
    assert rows and all(r["law"] == "adaptive" and r["noise_scale"] == 1.0 for r in rows)
    assert all(r["scenario"]["units"]["controller"]["max_thrust"] == GOVERNED_MAX_THRUST
               for r in rows)
    plant, controller, sensors = load_fmus(fmu_dir)
    py = run_local(rows, plant, controller, sensors=sensors)
    assert not any(m["failed"] for m in py), py
    out = tmp_path / "metrics.csv"
    auv_study.write_metrics(out, py)
    rust = _read(d / "metrics.csv")
    assert {r["engine"] for r in rust} == {"fmu"}
    _assert_same(rust, _read(out))
    twin = [dict(r, scenario=dict(r["scenario"], true_error_meter={})) for r in rows]
    plain = run_local(twin, plant, controller, sensors=sensors)
    assert any(abs(a["along_rms"] - b["along_rms"]) > 1e-6 for a, b in zip(py, plain)), \
        "the governor never engaged: the case does not tell the rules apart"
