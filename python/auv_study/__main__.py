"""``python -m auv_study run --samples DIR/samples.csv ...``: fly a sample table on Dask.

    # a running cluster (start one with `dask scheduler` and `dask worker tcp://host:8786`)
    python -m auv_study run --samples DIR/samples.csv --scheduler tcp://host:8786
    # a LocalCluster on this machine (one single-threaded worker process per core)
    python -m auv_study run --samples DIR/samples.csv --local-workers 2
    # no Dask at all: in this process
    python -m auv_study run --samples DIR/samples.csv --in-process
    # continue a study that was interrupted (killed client, lost cluster): fly only the runs
    # that DIR/metrics.partial.csv does not have yet
    python -m auv_study run --samples DIR/samples.csv --scheduler tcp://host:8786 --resume

The table comes from the Rust side (`cargo run --release -p study -- sample STUDY.toml --out
DIR`, or `cargo xtask study STUDY.toml --scheduler ADDR`, which does all three steps: sample,
this, report). Writes DIR/metrics.csv (the Rust engine's columns) unless --out says otherwise;
while it runs, every finished run is appended to metrics.partial.csv beside it (the journal
that --resume continues from), removed when the study is complete.
"""

import argparse
import os
import sys
import time

from .engine import Progress, load_fmus, run_dask, run_local
from .table import Journal, read_journal, read_samples, write_metrics


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m auv_study", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run", help="fly every row of a samples.csv and write metrics.csv")
    r.add_argument("--samples", required=True, help="samples.csv written by the study crate")
    r.add_argument("--fmu-dir", default="target/fmu", help="where the two .fmu files are")
    r.add_argument("--out", help="metrics CSV (default: metrics.csv beside the samples)")
    where = r.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running scheduler, e.g. tcp://host:8786")
    where.add_argument("--local-workers", type=int,
                       help="start a LocalCluster with this many worker processes (default: cores)")
    where.add_argument("--in-process", action="store_true", help="no Dask: run here, in order")
    r.add_argument("--limit", type=int, help="only the first N rows (a quick check)")
    r.add_argument("--quiet", action="store_true")
    r.add_argument("--resume", action="store_true",
                   help="keep the runs metrics.partial.csv already has, fly the others")
    a = ap.parse_args(argv)

    rows = read_samples(a.samples)
    if a.limit:
        rows = rows[: a.limit]
    out = a.out or os.path.join(os.path.dirname(os.path.abspath(a.samples)), "metrics.csv")
    journal_path = os.path.join(os.path.dirname(os.path.abspath(out)), "metrics.partial.csv")
    done = {}
    if a.resume and os.path.exists(journal_path):
        laws = {r["run"]: r["law"] for r in rows}
        for r in read_journal(journal_path):
            if laws.get(r["run"]) != r["law"]:
                raise SystemExit(f"--resume: run {r['run']} of {journal_path} is not in this table")
            done[r["run"]] = r
    journal = Journal(journal_path, [done[k] for k in sorted(done)])
    todo = [r for r in rows if r["run"] not in done]
    if a.resume and not a.quiet:
        print(f"auv_study: resuming: {len(done)} of {len(rows)} runs already in {journal_path}, "
              f"{len(todo)} to fly", file=sys.stderr)
    plant, controller, sensors = load_fmus(a.fmu_dir)
    progress = Progress(len(todo), quiet=a.quiet)
    t0 = time.monotonic()
    if a.in_process:
        results = run_local(todo, plant, controller, progress, on_result=journal.append,
                            sensors=sensors)
        where_ = "in-process"
    else:
        from distributed import Client, LocalCluster

        cluster = None
        if a.scheduler:
            client = Client(a.scheduler)
            where_ = f"scheduler {a.scheduler}"
        else:
            n = a.local_workers or os.cpu_count() or 1
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
            client = Client(cluster)
            where_ = f"LocalCluster of {n} workers"
        try:
            nworkers = len(client.scheduler_info().get("workers", {}))
            if not a.quiet:
                print(f"auv_study: {len(todo)} runs on {where_} ({nworkers} workers)",
                      file=sys.stderr)
            results = run_dask(client, todo, plant, controller, progress,
                               on_result=journal.append, sensors=sensors)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    wall = time.monotonic() - t0
    journal.close()
    write_metrics(out, list(done.values()) + results)
    os.remove(journal_path)
    if not a.quiet:
        sim = sum(r["duration"] for r in todo)
        print(f"auv_study: {len(todo)} runs in {wall:.1f} s ({len(todo) / wall:.2f} runs/s, "
              f"{sim / wall:.0f} simulated s per s) on {where_}; wrote {out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
