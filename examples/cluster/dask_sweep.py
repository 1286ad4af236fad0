"""A phrod sweep mapped over a Dask cluster through the Python API.

Every point is evaluated by ``phrod.sweep_point`` on a worker; the records come back as plain
dicts and are joined into the same ``results.csv`` that ``phrod sweep`` writes (byte for
byte), so that the two can be compared or mixed. A LocalCluster stands in for a real one: give
``--scheduler tcp://host:8786`` to use a running cluster (dask-jobqueue, dask-gateway, ...).

    .venv/bin/python examples/cluster/dask_sweep.py examples/sweep/length_f1.toml --out out/dask
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import phrod
from dask.distributed import Client, LocalCluster


def run(spec: str, out: pathlib.Path, workers: int = 2, scheduler: str | None = None) -> str:
    """Evaluate every point of ``spec`` on the cluster; write ``out/results.csv`` and
    ``out/records.jsonl``; return the CSV text."""
    sweep = phrod.Sweep(spec)
    start = time.perf_counter()
    if scheduler:
        client = Client(scheduler)
        cluster = None
    else:
        cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True)
        client = Client(cluster)
    try:
        n = len(sweep)
        futures = client.map(phrod.sweep_point, [spec] * n, range(n), pure=False)
        records = client.gather(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    out.mkdir(parents=True, exist_ok=True)
    text = sweep.results_csv(records)
    (out / "results.csv").write_text(text)
    with open(out / "records.jsonl", "w") as f:
        for r in records:
            f.write(json.dumps(r) + "\n")
    wall = time.perf_counter() - start
    counts = {s: sum(r["status"] == s for r in records) for s in ("ok", "failed", "invalid")}
    print(f"{sweep.name}: {n} points on Dask in {wall:.1f} s {counts}; {out / 'results.csv'}")
    return text


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("spec", help="the sweep file")
    p.add_argument("--out", default="out/dask", help="output folder")
    p.add_argument("--workers", type=int, default=2, help="LocalCluster workers")
    p.add_argument("--scheduler", help="address of a running Dask scheduler")
    a = p.parse_args()
    run(a.spec, pathlib.Path(a.out), a.workers, a.scheduler)


if __name__ == "__main__":
    main()
