"""Scale-out from Python: a batch split into N shards that run in parallel, then merged into
exactly the files an unsharded `psc batch` writes (the Slurm array of the README, without
Slurm).

    python python/examples/sharded_batch.py [PROBLEM.json | FOLDER ...] --out DIR [--shards N]

psc releases the GIL while it computes, so a ThreadPoolExecutor runs the shards in parallel;
on many machines, submit the same `psc.batch(paths, shard_dir, shard=(k, n))` calls to a
ProcessPoolExecutor, dask.distributed or any job queue, gather the shard folders, and merge.
"""

import argparse
import pathlib
import tempfile
from concurrent.futures import ThreadPoolExecutor

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def sharded_batch(paths, out, shards, workers=None, threads_per_shard=1):
    """Runs shards 1..`shards` of the batch over `paths` in parallel (each in its own folder
    under a temporary directory), then `psc.merge`s them into `out`; returns the merge
    summary."""
    with tempfile.TemporaryDirectory(prefix="psc-shards-") as work:
        dirs = [pathlib.Path(work) / f"shard-{k}" for k in range(1, shards + 1)]
        with ThreadPoolExecutor(max_workers=workers or shards) as pool:
            jobs = [
                pool.submit(psc.batch, paths, d, shard=(k, shards), threads=threads_per_shard)
                for k, d in enumerate(dirs, start=1)
            ]
            for job in jobs:
                job.result()  # re-raises a shard's error here
        return psc.merge(dirs, out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("paths", nargs="*", default=[ROOT / "problems"])
    ap.add_argument("--out", required=True, help="the merged output folder")
    ap.add_argument("--shards", type=int, default=4)
    args = ap.parse_args()
    summary = sharded_batch(args.paths, args.out, args.shards)
    print(f"{summary['ok']} of {summary['total']} problems merged from {args.shards} shards into {args.out}")


if __name__ == "__main__":
    main()
