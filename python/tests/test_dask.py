"""The Python route of README.md#sharding-across-machines: the shards of one map computed by
``dask.distributed`` workers (a LocalCluster of two in-process workers, so nothing listens on
the network) through the ``drmap`` module's ``Arm.map(shard=(K, N))``, then merged two ways —
concatenated in shard order, and by the binary's ``drmap merge`` from part folders written out
of the module's arrays and ``meta`` (what map.json holds) — and compared, bit for bit, with one
run of the same map by the module and by ``drmap map``."""

import json

import numpy as np
import pytest

drmap = pytest.importorskip("drmap")  # built and installed by .ci/run (pip install ./python)
from distributed import Client, LocalCluster  # noqa: E402  (installed beside it by .ci/run)

# The paper's slice at a grid that does not divide evenly into the shards.
JOB = dict(
    axes={"q2": (1, 179, 97), "q4": (1, 179, 83)},
    set={"q1": "-q2/2", "q3": "-(q2+q4)/2"},
    index=["drmm", "rmm"],
    backend="cpu",
)
SHARDS = 7


def shard_on_a_worker(k, count, precision):
    """What a worker runs: its own Arm (module objects stay on the worker), shard k of count."""
    import drmap as module

    maps = module.Arm.preset("paper").map(**JOB, precision=precision, shard=(k, count),
                                          progress=False)
    return k, {name: np.array(maps[name]) for name in maps.keys()}, maps.meta


@pytest.fixture(scope="module")
def client():
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                           dashboard_address=None)
    with Client(cluster) as c:
        yield c
    cluster.close()


def run_shards(client, precision):
    futures = client.map(shard_on_a_worker, range(1, SHARDS + 1), count=SHARDS,
                         precision=precision, pure=False)
    results = sorted(client.gather(futures), key=lambda r: r[0])
    assert [r[0] for r in results] == list(range(1, SHARDS + 1))
    return results


def bits(a):
    """An array's bytes with its dtype and shape: equal exactly when bit for bit (NaNs too)."""
    return a.dtype.str, a.shape, np.ascontiguousarray(a).tobytes()


@pytest.mark.parametrize("precision", ["f32", "f64"])
def test_dask_shards_concatenated_equal_one_run(client, precision):
    results = run_shards(client, precision)
    whole = drmap.Arm.preset("paper").map(**JOB, precision=precision, progress=False)
    cells = int(np.prod(whole.shape))
    # the shards are contiguous runs of the flat grid, in order, covering it once
    start = 0
    for k, arrays, meta in results:
        shard = meta["shard"]
        assert (shard["index"], shard["count"], shard["start"]) == (k, SHARDS, start)
        assert all(a.shape == (shard["len"],) for a in arrays.values())
        start += shard["len"]
    assert start == cells
    assert len(whole.keys()) >= 2
    for name in whole.keys():
        merged = np.concatenate([arrays[name] for _, arrays, _ in results]).reshape(whole.shape)
        assert bits(merged) == bits(np.asarray(whole[name])), name


def test_dask_shards_merged_by_the_binary_equal_drmap_map(client, cli, tmp_path):
    results = run_shards(client, "f32")
    parts = []
    for k, arrays, meta in results:
        part = tmp_path / "parts" / str(k)
        part.mkdir(parents=True)
        for name, values in arrays.items():
            np.save(part / f"{name}.npy", values)
        (part / "map.json").write_text(json.dumps(meta))
        parts.append(part)
    cli("merge", "--out", tmp_path / "merged", *parts, "-q")
    flags = []
    for q, (a, b, n) in JOB["axes"].items():
        flags += ["--axis", f"{q}={a}:{b}:{n}"]
    for q, e in JOB["set"].items():
        flags += ["--set", f"{q}={e}"]
    cli("map", "--preset", "paper", *flags, "--index", ",".join(JOB["index"]),
        "--backend", JOB["backend"], "--precision", "f32", "--out", tmp_path / "one", "-q")
    one = sorted(p.name for p in (tmp_path / "one").glob("*.npy"))
    assert one == sorted(p.name for p in (tmp_path / "merged").glob("*.npy")) and one
    for name in one:
        assert (tmp_path / "merged" / name).read_bytes() == (tmp_path / "one" / name).read_bytes(), name
    merged_meta = json.loads((tmp_path / "merged" / "map.json").read_text())
    one_meta = json.loads((tmp_path / "one" / "map.json").read_text())
    for m in (merged_meta, one_meta):
        m.pop("timings")
    assert merged_meta == one_meta
