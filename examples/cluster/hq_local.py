#!/usr/bin/env python3
"""An amsim sweep on HyperQueue through its Python API (`pip install hyperqueue`), on a local
cluster: the `hyperqueue` package does not ship the `hq` binary, but it embeds the server and
worker, which `LocalCluster` starts in this process. The job is M shard tasks, each
`amsim sweep --shard auto/M` (HyperQueue sets HQ_TASK_ID = 0..M-1), and the merge as a task that
depends on all of them. On a real HyperQueue deployment use hq_submit.sh (docs/sweeps.md).

    python examples/cluster/hq_local.py --amsim target/release/amsim --shards 8 \
        --work /tmp/hq-sweep -- --trials 800 --seed 1

Arguments after `--`: those of `amsim sweep` except --shard, --out and --threads. Writes
WORK/shards/K and the merged sweep into WORK/merged; exits non-zero if a task failed.
"""

import argparse
import os
import sys
from pathlib import Path

from hyperqueue import Job, LocalCluster
from hyperqueue.cluster import WorkerConfig


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--amsim", required=True, help="the amsim binary")
    p.add_argument("--shards", type=int, default=64, help="shard tasks M (default 64)")
    p.add_argument("--work", required=True, help="directory for the server, shards, merge")
    p.add_argument("--cores", type=int, default=os.cpu_count(), help="cores of the worker")
    p.add_argument("sweep_args", nargs="*", help="arguments of amsim sweep (after --)")
    a = p.parse_args()
    amsim = str(Path(a.amsim).resolve())
    work = Path(a.work).resolve()
    shards = work / "shards"
    logs = work / "logs"
    for d in (shards, logs):
        d.mkdir(parents=True, exist_ok=True)
    with LocalCluster(server_dir=str(work / "hq-server")) as cluster:
        cluster.start_worker(WorkerConfig(cores=a.cores))
        client = cluster.client()
        job = Job(default_workdir=str(work))
        tasks = []
        for k in range(a.shards):
            # The task's HQ_TASK_ID is k (tasks are numbered in creation order).
            cmd = (
                'exec "$0" sweep --shard "auto/$1" --threads 1 --out "$2/$HQ_TASK_ID" "${@:3}"'
            )
            tasks.append(
                job.program(
                    ["bash", "-c", cmd, amsim, str(a.shards), str(shards), *a.sweep_args],
                    stdout=str(logs / f"shard-{k}.out"),
                    stderr=str(logs / f"shard-{k}.err"),
                )
            )
        dirs = [str(shards / str(k)) for k in range(a.shards)]
        job.program(
            [amsim, "sweep", "merge", *dirs, "--out", str(work / "merged")],
            deps=tasks,
            stdout=str(logs / "merge.out"),
            stderr=str(logs / "merge.err"),
        )
        submitted = client.submit(job)
        ok = client.wait_for_jobs([submitted], raise_on_error=False)
    sys.stdout.write((logs / "merge.out").read_text() if ok else "")
    if not ok:
        for f in sorted(logs.glob("*.err")):
            sys.stderr.write(f"{f.name}: {f.read_text()}")
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
