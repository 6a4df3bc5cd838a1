"""EM over shards: the same model as one process from the same start, and
on a local Ray cluster through actors."""

import numpy as np
import pytest

import riepbd

CHUNK = 256  # riepbd's EM chunk (stats::CHUNK_ROWS)


def data(n=4 * CHUNK, seed=0):
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 1, n)
    theta = 2.0 * t + 0.05 * rng.normal(size=n)
    q = np.stack([np.cos(theta / 2), 0 * t, 0 * t, np.sin(theta / 2)], axis=1)
    return np.column_stack([t, np.sin(3 * t) + 0.05 * rng.normal(size=n), q])


def test_shards_of_whole_chunks_give_the_single_process_model_bit_for_bit():
    x = data()
    spec = "R1*R1*Quat"
    start = riepbd.GMM(spec, 4, init="kbins").fit(x[::7])
    one = riepbd.GMM(spec, 4, max_iter=30).fit_shards([riepbd.EmShard(spec, x)], init=start)
    four = riepbd.GMM(spec, 4, max_iter=30).fit_shards(
        [riepbd.EmShard(spec, x[i : i + CHUNK]) for i in range(0, len(x), CHUNK)], init=start
    )
    np.testing.assert_array_equal(four.means_, one.means_)
    np.testing.assert_array_equal(four.covariances_, one.covariances_)
    np.testing.assert_array_equal(four.weights_, one.weights_)
    assert four.n_iter_ == one.n_iter_ and four.lower_bound_ == one.lower_bound_
    # Other shard sizes add the sums in another order: equal to round-off.
    three = riepbd.GMM(spec, 4, max_iter=30).fit_shards(
        [riepbd.EmShard(spec, part) for part in np.array_split(x, 3)], init=start
    )
    np.testing.assert_allclose(three.means_, one.means_, atol=1e-12)
    # The result is a model like any other.
    assert abs(four.score(x) - one.score(x)) == 0.0


def test_bad_shards_are_refused():
    x = data(300)
    with pytest.raises(riepbd.ManifoldError):
        riepbd.EmShard("R1*R1*Quat", x * 2.0)
    shard = riepbd.EmShard("R1*R1*Quat", x)
    with pytest.raises(riepbd.ShapeError, match="before"):
        shard.residual_pass("{}", x[:1], [0])
    start = riepbd.GMM("R1*R1*Quat", 2, init="kbins").fit(x)
    with pytest.raises(riepbd.ShapeError):
        riepbd.GMM("R3", 2).fit_shards([riepbd.EmShard("R3", np.ones((10, 3)))], init=start)
    # A failing remote map raises its own error.
    def broken(method, *args):
        raise RuntimeError("the cluster is gone")

    with pytest.raises(RuntimeError, match="cluster"):
        riepbd.GMM("R1*R1*Quat", 2).fit_shards(map=broken, rows=300, init=start)


def test_shards_on_ray_actors():
    ray = pytest.importorskip("ray")
    import sys, os

    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "examples", "python"))
    import ray_em

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        x = data()
        spec = "R1*R1*Quat"
        start = riepbd.GMM(spec, 4, init="kbins").fit(x[::7])
        parts = [x[i : i + CHUNK] for i in range(0, len(x), CHUNK)]
        remote = ray_em.fit_on_ray(spec, parts, start, max_iter=30)
        local = riepbd.GMM(spec, 4, max_iter=30).fit_shards([riepbd.EmShard(spec, p) for p in parts], init=start)
        np.testing.assert_array_equal(remote.means_, local.means_)
        results = ray_em_sweep(ray)
        assert results["best"]["n_components"] in (2, 3, 4)
    finally:
        ray.shutdown()


def ray_em_sweep(ray):
    import ray_sweep

    return ray_sweep.sweep(components=(2, 3, 4), regs=(1e-6, 1e-4), folds=3, seed=0)
