"""Studies that survive their cluster and their own interruption.

- A real Dask cluster started from its command line (`dask scheduler`, two `dask worker`
  processes, all on 127.0.0.1): the study's sample table runs through `python -m auv_study run
  --scheduler ADDR` (what `cargo xtask study --scheduler ADDR` runs after `study sample`), one
  worker is SIGKILLed while the study is in flight, and every run still comes back with the
  metrics of the local (Rust, rayon) engine.
- `--resume`: a local study (`study run`) and a Dask study (the client) SIGKILLed mid-study are
  continued from their journal (`metrics.partial.csv`) and end with the metrics file an
  uninterrupted study writes, byte for byte.

The study has no sensor noise, so every row is flown through the packaged FMUs by both engines.
"""
import json
import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

PYTHON_DIR = pathlib.Path(__file__).resolve().parents[2] / "python"
STUDY = """
name = "resilience"
cases = 6
seed = 5
duration = 40.0
metrics_from = 20.0
controllers = ["AC", "PID", "extended"]

[perturbation]
relative = 0.2
independent = ["damping", "lift"]

[current]
speed = [0.0, 0.2]
"""
RUNS = 18


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(PYTHON_DIR)
    return env


def _lines(path):
    try:
        with open(path) as f:
            return f.read().count("\n")
    except FileNotFoundError:
        return 0


def _wait_for_rows(path, n, proc, timeout=240):
    """Waits until the journal at `path` holds `n` finished runs (header excluded)."""
    t0 = time.monotonic()
    while _lines(path) - 1 < n:
        assert proc.poll() is None, f"finished before {n} runs were journaled"
        assert time.monotonic() - t0 < timeout, f"no {n} runs in {path} after {timeout} s"
        time.sleep(0.05)


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory, study_binary, plant_fmu):
    """The sample table and the local engine's metrics (an uninterrupted `study run`)."""
    d = tmp_path_factory.mktemp("resilience")
    (d / "study.toml").write_text(STUDY)
    fmu_dir = str(pathlib.Path(plant_fmu).parent)
    ref = d / "local"
    subprocess.run([study_binary, "run", str(d / "study.toml"), "--out", str(ref),
                    "--fmu-dir", fmu_dir, "--no-plots", "--quiet"], check=True)
    assert not (ref / "metrics.partial.csv").exists()
    return d, fmu_dir, ref


def _metrics(path):
    import csv

    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _same_metrics(reference, got):
    """Every run of the reference present once, with the same metrics. The Rust master and the
    fmpy loop drive the same FMU binaries, so they agree to rounding (1e-9), as the Dask engine's
    own test asserts."""
    import math

    a, b = _metrics(reference), _metrics(got)
    assert [r["run"] for r in b] == [str(i) for i in range(RUNS)]
    assert len(a) == len(b) == RUNS
    skip = {"engine", "law", "failure_kind", "failure"}
    for x, y in zip(a, b):
        assert (x["law"], x["failed"], x["failure_kind"]) == (y["law"], y["failed"], y["failure_kind"])
        for k in x:
            if k in skip:
                continue
            u, v = float(x[k]), float(y[k])
            assert (math.isnan(u) and math.isnan(v)) or abs(u - v) <= 1e-9 * (1 + abs(u)), (k, x, y)


@pytest.fixture
def cluster(tmp_path):
    """`dask scheduler` and two single-threaded `dask worker` processes (no nanny, so SIGKILL
    ends the worker for good), listening on 127.0.0.1 only."""
    dask = str(pathlib.Path(sys.executable).parent / "dask")
    sched_file = tmp_path / "scheduler.json"
    procs = []
    log = open(tmp_path / "cluster.log", "w")
    try:
        procs.append(subprocess.Popen(
            [dask, "scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file)],
            stdout=log, stderr=subprocess.STDOUT, env=_env()))
        t0 = time.monotonic()
        while not sched_file.exists() or not sched_file.read_text().strip():
            assert time.monotonic() - t0 < 60, "the scheduler did not start"
            time.sleep(0.1)
        address = json.loads(sched_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:"), address
        workers = []
        for i in range(2):
            workers.append(subprocess.Popen(
                [dask, "worker", address, "--name", f"w{i}", "--nthreads", "1", "--no-nanny",
                 "--host", "127.0.0.1", "--no-dashboard"],
                stdout=log, stderr=subprocess.STDOUT, env=_env()))
        procs.extend(workers)
        from distributed import Client

        with Client(address, timeout=60) as c:
            c.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        # All at once: a worker may take its time closing gracefully, the test is done with it.
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait(timeout=10)
        log.close()


def _auv_study(samples, fmu_dir, address, *extra):
    return subprocess.Popen(
        [sys.executable, "-m", "auv_study", "run", "--samples", str(samples), "--fmu-dir",
         fmu_dir, "--scheduler", address, "--quiet", *extra],
        env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _sample(study_binary, d, out):
    subprocess.run([study_binary, "sample", str(d / "study.toml"), "--out", str(out), "--quiet"],
                   check=True)
    return out / "samples.csv"


def test_a_study_survives_a_worker_killed_mid_study(cluster, study_dir, study_binary, tmp_path):
    address, workers = cluster
    d, fmu_dir, ref = study_dir
    samples = _sample(study_binary, d, tmp_path / "dask")
    journal = samples.parent / "metrics.partial.csv"
    client = _auv_study(samples, fmu_dir, address)
    _wait_for_rows(journal, 3, client)
    workers[0].send_signal(signal.SIGKILL)
    assert workers[0].wait(timeout=30) == -signal.SIGKILL
    done_at_kill = _lines(journal) - 1
    out, err = client.communicate(timeout=600)
    assert client.returncode == 0, err
    assert done_at_kill < RUNS, "the worker died after the study, not during it"
    from distributed import Client

    with Client(address, timeout=30) as c:
        assert len(c.scheduler_info()["workers"]) == 1  # the study finished on the survivor
    _same_metrics(ref / "metrics.csv", samples.parent / "metrics.csv")
    assert not journal.exists()


def test_an_interrupted_dask_study_resumes(cluster, study_dir, study_binary, tmp_path):
    address, _ = cluster
    d, fmu_dir, ref = study_dir
    whole = _sample(study_binary, d, tmp_path / "whole")
    p = _auv_study(whole, fmu_dir, address)
    assert p.wait(timeout=600) == 0, p.stderr.read()
    samples = _sample(study_binary, d, tmp_path / "cut")
    journal = samples.parent / "metrics.partial.csv"
    client = _auv_study(samples, fmu_dir, address)
    _wait_for_rows(journal, 4, client)
    client.send_signal(signal.SIGKILL)
    client.wait(timeout=30)
    kept = _lines(journal) - 1
    assert 4 <= kept < RUNS and not (samples.parent / "metrics.csv").exists()
    # A resumed study flies only the rest.
    resumed = _auv_study(samples, fmu_dir, address, "--resume")
    out, err = resumed.communicate(timeout=600)
    assert resumed.returncode == 0, err
    assert (samples.parent / "metrics.csv").read_bytes() == (whole.parent / "metrics.csv").read_bytes()
    _same_metrics(ref / "metrics.csv", samples.parent / "metrics.csv")
    assert not journal.exists()


def test_an_interrupted_local_study_resumes(study_dir, study_binary, tmp_path):
    d, fmu_dir, ref = study_dir
    out = tmp_path / "local"
    journal = out / "metrics.partial.csv"
    cmd = [study_binary, "run", str(d / "study.toml"), "--out", str(out), "--fmu-dir", fmu_dir,
           "--no-plots", "--quiet", "--threads", "1"]
    p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
    _wait_for_rows(journal, 4, p)
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=30)
    kept = _lines(journal) - 1
    assert 4 <= kept < RUNS and not (out / "metrics.csv").exists()
    r = subprocess.run(cmd + ["--resume"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert (out / "metrics.csv").read_bytes() == (ref / "metrics.csv").read_bytes()
    assert not journal.exists()
    # A resume against a different table is refused, not mixed in.
    other = tmp_path / "other.toml"
    other.write_text(STUDY.replace("seed = 5", "seed = 6"))
    (out / "metrics.partial.csv").write_text(journal_text := (ref / "metrics.csv").read_text())
    assert journal_text
    r = subprocess.run([study_binary, "run", str(other), "--out", str(out), "--fmu-dir", fmu_dir,
                        "--no-plots", "--quiet", "--resume"], capture_output=True, text=True)
    assert r.returncode != 0 and "--resume" in r.stderr, r.stderr
