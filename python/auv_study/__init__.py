"""Many-run AUV studies on a Dask cluster.

The Rust ``study`` crate draws a study's sample table (``samples.csv``: one row per run, with
everything the run needs); this package flies those rows through the packaged FMUs with
fmpy (plant -> controller, with the sensor unit between them for rows with sensor noise) -- on a Dask cluster (``dask.distributed``) or in-process -- and writes ``metrics.csv``
with the same columns and the same definitions as the Rust engine (``study/src/metrics.rs``).

    python -m auv_study run --samples DIR/samples.csv --fmu-dir target/fmu \\
        --scheduler tcp://host:8786 --out DIR/metrics.csv

API: :func:`read_samples`, :func:`run_row`, :func:`run_dask`, :func:`write_metrics`.
"""

from .table import read_samples, write_metrics, METRIC_COLUMNS
from .cosim import FmuSource, run_row
from .engine import run_dask, run_local

__all__ = [
    "read_samples",
    "write_metrics",
    "METRIC_COLUMNS",
    "FmuSource",
    "run_row",
    "run_dask",
    "run_local",
]
