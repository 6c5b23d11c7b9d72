"""examples/dask_batch.py on a two-worker LocalCluster gives what one in-process call gives."""

import sys
from pathlib import Path

import numpy as np

import hermite

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))

import dask_batch  # noqa: E402


def test_dask_shards_equal_one_call(tmp_path):
    from distributed import Client, LocalCluster

    paths = dask_batch.write_shards(tmp_path, splines=2_000, shards=5, seed=3)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster, Client(cluster) as client:
        outputs = dask_batch.evaluate(client, paths, samples=8, backend="cpu")
        workers = {info["id"] for info in client.scheduler_info()["workers"].values()}
    assert len(workers) == 2
    assert [Path(o).name for o in outputs] == [f"shard_{k}.out.npy" for k in range(5)]
    points, offsets = dask_batch.gather(outputs)
    whole = np.concatenate([np.load(p) for p in paths])
    counts = [len(np.load(p)) // 16 for p in paths]
    starts = np.arange(sum(counts), dtype=np.uint64) * 16
    one = hermite.Curves(whole, starts).sample(8, backend="cpu")
    np.testing.assert_array_equal(points, one.points)
    np.testing.assert_array_equal(offsets, one.offsets)
