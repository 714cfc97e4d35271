"""The Dask engine: every row of the sample table is one task on a ``dask.distributed`` cluster.

How things reach the workers (nothing needs a shared filesystem):

- the FMUs: the client reads both ``.fmu`` files and scatters them to every worker
  (``client.scatter(..., broadcast=True)``); each task gets the scattered bytes as an argument
  and a worker process unzips each distinct FMU once (cached by its SHA-256);
- this package: :func:`upload_package` zips ``auv_study`` and ``client.upload_file``-s it, so
  the workers import the same code as the client;
- what the workers must have themselves: Python with the packages of
  ``tests/python/requirements.txt`` (fmpy, dask[distributed]) and the FMUs' platform (the
  binaries are ``linux64``).
"""

import os
import shutil
import sys
import tempfile
import time
import uuid
import zipfile

from .cosim import FmuSource, run_row


def _hms(s):
    if s != s or s == float("inf"):
        return "?"
    s = int(round(s))
    if s < 60:
        return f"{s}s"
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s // 3600}h{(s % 3600) // 60:02d}m{s % 60:02d}s"


class Progress:
    """A progress line on stderr (rewritten in place on a terminal, else every 10 s)."""

    def __init__(self, total, label="auv_study", quiet=False, every=10.0):
        self.total, self.label, self.quiet, self.every = total, label, quiet, every
        self.done = 0
        self.start = time.monotonic()
        self.last = 0.0
        self.tty = sys.stderr.isatty()

    def inc(self):
        self.done += 1
        if self.quiet:
            return
        now = time.monotonic()
        if self.tty or now - self.last >= self.every or self.done == self.total:
            self.last = now
            el = now - self.start
            rate = self.done / el if el > 0 else float("inf")
            eta = (self.total - self.done) / rate if rate > 0 else float("inf")
            line = (f"{self.label} {self.done}/{self.total} runs, {rate:.2f} runs/s, "
                    f"elapsed {_hms(el)}, ETA {_hms(eta)}")
            if self.tty:
                sys.stderr.write("\r" + line + ("\n" if self.done == self.total else ""))
            else:
                sys.stderr.write(line + "\n")
            sys.stderr.flush()


def load_fmus(fmu_dir):
    """The packaged plant, controller and sensor unit of ``fmu_dir`` (``target/fmu`` after
    ``cargo xtask fmu``)."""
    out = []
    for name in ("auv_plant.fmu", "auv_controller.fmu", "auv_sensors.fmu"):
        path = os.path.join(fmu_dir, name)
        if not os.path.isfile(path):
            raise FileNotFoundError(f"{path} is missing: run `cargo xtask fmu`")
        out.append(FmuSource.from_path(path))
    return out


def run_local(rows, plant, controller, progress=None, on_result=None, sensors=None):
    """Every row in this process, in order (no cluster: for tests and small checks).
    ``on_result(metrics)`` is called with each run as it finishes (e.g. the study's journal).
    ``sensors``: the sensor unit, needed by rows with sensor noise."""
    out = []
    for r in rows:
        m = run_row(r, plant, controller, sensors)
        if on_result:
            on_result(m)
        out.append(m)
        if progress:
            progress.inc()
    return out


def upload_package(client):
    """Zips this package and uploads it to every worker (``client.upload_file``)."""
    pkg = os.path.dirname(os.path.abspath(__file__))
    d = tempfile.mkdtemp(prefix="auv_study_upload_")
    path = os.path.join(d, "auv_study.zip")
    with zipfile.ZipFile(path, "w") as z:
        for name in sorted(os.listdir(pkg)):
            if name.endswith(".py"):
                z.write(os.path.join(pkg, name), f"auv_study/{name}")
    try:
        client.upload_file(path)
    finally:
        shutil.rmtree(d, ignore_errors=True)
    return path


def run_dask(client, rows, plant, controller, progress=None, upload=True, on_result=None,
             sensors=None):
    """Every row as one task on the cluster of ``client``; results in completion order.

    ``plant``/``controller``/``sensors`` are :class:`FmuSource` (``sensors``, the sensor unit, is
    needed by rows with sensor noise); they are scattered once to all workers.
    ``on_result(metrics)`` is called with each run as its result arrives.

    A worker that dies mid-study (killed, out of memory, its machine gone) loses only the runs
    it was flying: the scheduler sees it go and gives them to the other workers (a run is a pure
    function of its row, so the result is the same), and the FMUs are on every worker already
    (broadcast). Dask gives up on a run after ``distributed.scheduler.allowed-failures`` (3)
    workers died under it.
    """
    from distributed import as_completed

    if upload:
        upload_package(client)
    plant_f, controller_f, sensors_f = client.scatter([plant, controller, sensors], broadcast=True)
    token = uuid.uuid4().hex[:12]  # unique per submission: studies may share a scheduler
    futures = [
        client.submit(run_row, r, plant_f, controller_f, sensors_f,
                      key=f"auv-run-{r['run']}-{token}")
        for r in rows
    ]
    out = []
    for fut in as_completed(futures):
        m = fut.result()
        if on_result:
            on_result(m)
        out.append(m)
        fut.release()
        if progress:
            progress.inc()
    return out
