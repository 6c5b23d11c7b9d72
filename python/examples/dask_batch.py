"""A batch of splines split into shards of whole splines, evaluated on a Dask cluster.

Each shard is the command's NPY input (``shard_K.npy`` with ``shard_K.offsets.npy``); each
task is one ``hermite`` call on one shard, writing the command's NPY output beside it
(``shard_K.out.npy``, ``shard_K.out.offsets.npy``). A ``dask.bag`` over the shard names
spreads the calls over the workers.

    python examples/dask_batch.py --splines 100000 --shards 8 DIR          # a local cluster
    python examples/dask_batch.py --scheduler tcp://scheduler:8786 DIR     # a real one

On a real cluster DIR must be a folder every worker sees (a shared file system), and every
worker needs ``pip install ./python`` (hermite) installed.
"""

import argparse
from pathlib import Path

import numpy as np


def write_shards(folder, splines, shards, points_per_spline=16, dim=2, seed=0):
    """Writes a random batch of natural splines as ``shards`` NPY inputs; returns their
    paths, in order."""
    rng = np.random.default_rng(seed)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, count in enumerate(np.array_split(np.arange(splines), shards)):
        points = rng.uniform(-1, 1, (len(count) * points_per_spline, dim))
        offsets = np.arange(len(count), dtype=np.uint64) * points_per_spline
        path = folder / f"shard_{k}.npy"
        np.save(path, points)
        np.save(folder / f"shard_{k}.offsets.npy", offsets)
        paths.append(str(path))
    return paths


def evaluate_shard(path, samples=32, backend="auto"):
    """One hermite call: reads shard ``path`` (and its offsets), samples every spline
    ``samples`` times a segment, writes ``.out.npy`` and ``.out.offsets.npy`` beside it and
    returns the output's path."""
    import hermite

    path = Path(path)
    points = np.load(path)
    offsets = np.load(path.with_name(path.stem + ".offsets.npy"))
    result = hermite.Curves(points, offsets).sample(samples, backend=backend)
    out = path.with_name(path.stem + ".out.npy")
    np.save(out, result.points)
    np.save(path.with_name(path.stem + ".out.offsets.npy"), result.offsets)
    return str(out)


def evaluate(client, paths, samples=32, backend="auto"):
    """Evaluates every shard on ``client``'s cluster, one task a shard; returns the output
    paths in the shards' order."""
    import dask.bag as db

    bag = db.from_sequence(paths, npartitions=len(paths))
    return bag.map(evaluate_shard, samples=samples, backend=backend).compute(scheduler=client.get)


def gather(outputs):
    """The shards' outputs joined into one batch: points, and offsets into them."""
    points, offsets, base = [], [], 0
    for out in outputs:
        out = Path(out)
        p = np.load(out)
        offsets.append(np.load(out.with_name(out.stem + ".offsets.npy")) + np.uint64(base))
        points.append(p)
        base += len(p)
    return np.concatenate(points), np.concatenate(offsets)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="where the shards and their outputs go")
    parser.add_argument("--splines", type=int, default=100_000)
    parser.add_argument("--shards", type=int, default=8)
    parser.add_argument("--samples", type=int, default=32)
    parser.add_argument("--scheduler", help="a scheduler's address, e.g. tcp://scheduler:8786 "
                        "(default: a local cluster of 2 workers)")
    args = parser.parse_args()
    from distributed import Client, LocalCluster

    if args.scheduler:
        client = Client(args.scheduler)
    else:
        client = Client(LocalCluster(n_workers=2, threads_per_worker=1))
    with client:
        paths = write_shards(args.folder, args.splines, args.shards)
        outputs = evaluate(client, paths, args.samples)
        points, offsets = gather(outputs)
        print(f"{len(offsets)} splines, {len(points)} samples in {len(outputs)} shards "
              f"under {args.folder}")


if __name__ == "__main__":
    main()
