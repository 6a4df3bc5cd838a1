"""GMM and GMR from Python: closed forms, scikit-learn and gmr on Euclidean
data, model files, pickling, errors, the released interpreter, memory."""

import os
import pickle
import resource
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import riepbd


def mixture(rng, n, k=4, d=3, spread=6.0):
    centres = rng.normal(scale=spread, size=(k, d))
    labels = rng.integers(k, size=n)
    a = rng.normal(size=(k, d, d)) * 0.6
    x = centres[labels] + np.einsum("nij,nj->ni", a[labels], rng.normal(size=(n, d)))
    return x


def test_one_component_is_the_sample_mean_and_covariance():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(500, 3)) @ np.array([[1.0, 0.3, 0.0], [0.0, 2.0, 0.5], [0.0, 0.0, 0.7]])
    g = riepbd.GMM("R3", 1, reg=0.0, tol=1e-12).fit(x)
    np.testing.assert_allclose(g.weights_, [1.0])
    np.testing.assert_allclose(g.means_[0], x.mean(axis=0), atol=1e-12)
    np.testing.assert_allclose(g.covariances_[0], np.cov(x.T, bias=True), atol=1e-12)
    # ln N(x | mean, cov) by hand.
    c = g.covariances_[0]
    r = x - g.means_[0]
    ll = -0.5 * (np.einsum("ni,ij,nj->n", r, np.linalg.inv(c), r) + np.log(np.linalg.det(2 * np.pi * c)))
    np.testing.assert_allclose(g.score_samples(x), ll, atol=1e-10)
    assert g.score(x) == pytest.approx(ll.mean(), abs=1e-10)
    k = 3 + 6
    assert g.bic(x) == pytest.approx(-2 * ll.sum() + k * np.log(500), rel=1e-12)
    assert g.aic(x) == pytest.approx(-2 * ll.sum() + 2 * k, rel=1e-12)


def test_held_out_likelihood_matches_scikit_learn():
    sklearn = pytest.importorskip("sklearn.mixture")
    rng = np.random.default_rng(3)
    train, test = mixture(rng, 4000), None
    test = mixture(np.random.default_rng(3), 8000)[4000:]
    ours = riepbd.GMM("R3", 4, n_init=3, tol=1e-6, random_state=0).fit(train)
    theirs = sklearn.GaussianMixture(4, n_init=3, tol=1e-6, reg_covar=1e-6, random_state=0).fit(train)
    assert abs(ours.score(test) - theirs.score(test)) < 0.01
    assert ours.converged_ and ours.n_iter_ > 0
    # The same parameters give the same densities to 1e-10.
    same = sklearn.GaussianMixture(4, covariance_type="full")
    same.weights_, same.means_, same.covariances_ = ours.weights_, ours.means_, ours.covariances_
    same.precisions_cholesky_ = np.linalg.cholesky(np.linalg.inv(ours.covariances_))
    np.testing.assert_allclose(ours.score_samples(test), same.score_samples(test), rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours.predict_proba(test), same.predict_proba(test), atol=1e-10)
    assert (ours.predict(test) == same.predict(test)).all()


def test_gmr_equals_the_gmr_package_with_the_same_parameters():
    gmr = pytest.importorskip("gmr")
    rng = np.random.default_rng(4)
    t = rng.uniform(0, 1, size=2000)
    x = np.stack([t, np.sin(6 * t) + 0.05 * rng.normal(size=t.size), np.cos(4 * t) + 0.05 * rng.normal(size=t.size)], axis=1)
    g = riepbd.GMM("R1*R2", 6, random_state=1).fit(x)
    reference = gmr.GMM(6, priors=g.weights_, means=g.means_, covariances=g.covariances_)
    queries = np.linspace(0, 1, 37)[:, None]
    means, covs = riepbd.GMR(g, inputs=[0]).predict(queries)
    np.testing.assert_allclose(means, reference.predict([0], queries), rtol=0, atol=1e-10)
    for q, mean, cov in zip(queries, means, covs):
        cond = reference.condition([0], q)
        w, m, c = riepbd.GMR(g, [0]).predict_mixture(q)
        keep = cond.priors > 1e-15
        np.testing.assert_allclose(w, cond.priors[keep] / cond.priors[keep].sum(), atol=1e-10)
        np.testing.assert_allclose(m, cond.means[keep], atol=1e-10)
        np.testing.assert_allclose(c, cond.covariances[keep], atol=1e-10)
        # Moment matching of the conditional mixture.
        mu = cond.priors @ cond.means
        second = np.einsum("k,kij->ij", cond.priors, cond.covariances + np.einsum("ki,kj->kij", cond.means, cond.means))
        np.testing.assert_allclose(cov, second - np.outer(mu, mu), atol=1e-10)
    only = riepbd.GMR(g, [0]).predict(queries, return_cov=False)
    np.testing.assert_array_equal(only, means)


def test_quaternion_gmr_interpolates_orientations_on_the_sphere():
    # Time and an orientation turning at a constant rate about z: GMR at a
    # time returns the unit quaternion of that rotation (the geodesic), with
    # small error, where averaging quaternions as vectors would not keep
    # them unit.
    rng = np.random.default_rng(5)
    t = np.linspace(0, 1, 400)
    theta = 2.0 * t + 0.01 * rng.normal(size=t.size)
    q = np.stack([np.cos(theta / 2), 0 * t, 0 * t, np.sin(theta / 2)], axis=1)
    g = riepbd.GMM(riepbd.Euclidean(1) * riepbd.Quaternion(), 5, init="kbins").fit(np.column_stack([t, q]))
    queries = np.array([[0.25], [0.5], [0.75]])
    means, covs = riepbd.GMR(g, [0]).predict(queries)
    want = np.stack([np.cos(queries[:, 0]), 0 * queries[:, 0], 0 * queries[:, 0], np.sin(queries[:, 0])], axis=1)
    np.testing.assert_allclose(np.linalg.norm(means, axis=1), 1.0, atol=1e-12)
    assert riepbd.Quaternion().dist(means, want).max() < 0.01
    assert covs.shape == (3, 3, 3)


def test_demonstrations_and_times_drive_kbins():
    rng = np.random.default_rng(6)
    demos = [np.column_stack([np.linspace(0, 1, 50), np.linspace(0, 1, 50) ** 2 + 0.01 * rng.normal(size=50)]) for _ in range(3)]
    by_list = riepbd.GMM("R1*R1", 3, init="kbins").fit(demos)
    stacked = np.concatenate(demos)
    labels = np.repeat(["a", "b", "c"], 50)
    by_labels = riepbd.GMM("R1*R1", 3, init="kbins").fit(stacked, demos=labels)
    np.testing.assert_allclose(by_list.means_, by_labels.means_, atol=1e-12)
    # Interleaved labels are grouped in order of first appearance.
    shuffled = riepbd.GMM("R1*R1", 3, init="kbins").fit(stacked[::-1], demos=labels[::-1])
    assert shuffled.converged_


def test_model_files_and_pickles_round_trip(tmp_path):
    rng = np.random.default_rng(7)
    x = mixture(rng, 600, k=3, d=2)
    g = riepbd.GMM("R1*R1", 3, random_state=3).fit(x)
    path = tmp_path / "model.json"
    g.save(path)
    text = path.read_text()
    assert '"format_version": 1' in text or '"format_version":1' in text
    assert '"model_type":"gmm"' in text.replace(" ", "")
    back = riepbd.load(path)
    np.testing.assert_array_equal(back.score_samples(x), g.score_samples(x))
    again = pickle.loads(pickle.dumps(g))
    np.testing.assert_array_equal(again.score_samples(x), g.score_samples(x))
    assert again.get_params() == g.get_params()
    gmr = pickle.loads(pickle.dumps(riepbd.GMR(g, [0])))
    np.testing.assert_array_equal(gmr.predict(x[:5, :1])[0], riepbd.GMR(g, [0]).predict(x[:5, :1])[0])
    clone = riepbd.GMM(**g.get_params()).set_params(n_components=2)
    assert clone.n_components == 2 and not hasattr(clone, "model_")
    sklearn_base = pytest.importorskip("sklearn.base")
    cloned = sklearn_base.clone(g)
    assert cloned.get_params() == g.get_params() and not hasattr(cloned, "model_")


def test_bad_inputs_raise_each_exception_class(tmp_path):
    x = np.random.default_rng(8).normal(size=(20, 2))
    with pytest.raises(riepbd.StatsError):
        riepbd.GMM("R2", 50).fit(x)
    with pytest.raises(riepbd.ShapeError):
        riepbd.GMM("R3", 2).fit(x)
    with pytest.raises(riepbd.ManifoldError):
        riepbd.GMM("S2", 1).fit(np.ones((5, 3)))
    with pytest.raises(riepbd.FileError, match="nothing.json"):
        riepbd.load(tmp_path / "nothing.json")
    (tmp_path / "bad.json").write_text('{"format_version": 1, "spec": "R2"}')
    with pytest.raises(riepbd.FileError, match="bad.json"):
        riepbd.load(tmp_path / "bad.json")
    with pytest.raises(ValueError, match="init"):
        riepbd.GMM("R2", 1, init="random").fit(x)
    with pytest.raises(AttributeError, match="not fitted"):
        riepbd.GMM("R2", 1).score(x)
    with pytest.raises(riepbd.StatsError):
        riepbd.GMM("R2", 1, reg=-1.0).fit(x)


def test_fits_release_the_interpreter():
    # While a fit runs in another thread, this one keeps running Python.
    x = mixture(np.random.default_rng(9), 60000, k=8, d=5)
    done = threading.Event()

    def work():
        riepbd.GMM("R5", 8, tol=0, max_iter=40, random_state=0).fit(x)
        done.set()

    worker = threading.Thread(target=work)
    start = time.perf_counter()
    worker.start()
    ticks = 0
    while not done.is_set():
        ticks += 1
        time.sleep(0.001)
    worker.join()
    elapsed = time.perf_counter() - start
    assert elapsed > 0.05
    # With the interpreter held for the whole fit there would be 1 or 2 ticks.
    assert ticks > 10, (ticks, elapsed)


def test_ten_thousand_calls_do_not_grow_memory():
    rng = np.random.default_rng(10)
    x = mixture(rng, 500, k=2, d=2)
    g = riepbd.GMM("R1*R1", 2, random_state=0).fit(x)
    gmr = riepbd.GMR(g, [0])
    q = x[:20, :1]

    def rss_kb():
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024

    for _ in range(500):
        g.score_samples(x[:20])
        gmr.predict(q)
    before = rss_kb()
    for _ in range(10000):
        g.score_samples(x[:20])
        gmr.predict(q)
    grown = rss_kb() - before
    assert grown < 4096, f"{grown} kB more after 10^4 calls"


def test_two_threads_fitting_at_once_run_in_parallel():
    # Fits of fewer rows than one EM chunk (256) run on one core each: two
    # threads fitting at once take about the time of one when the
    # interpreter is released, twice it when it is not.
    if os.cpu_count() < 2:
        pytest.skip("needs two cores")
    x = mixture(np.random.default_rng(11), 250, k=3, d=4)

    def work():
        for seed in range(30):
            riepbd.GMM("R4", 3, tol=0, max_iter=300, reg=1e-3, random_state=seed).fit(x)

    def timed(threads):
        ts = [threading.Thread(target=work) for _ in range(threads)]
        start = time.perf_counter()
        for t in ts:
            t.start()
        for t in ts:
            t.join()
        return time.perf_counter() - start

    timed(1)
    one = min(timed(1) for _ in range(3))
    two = min(timed(2) for _ in range(3))
    # Two threads' work in well under twice one thread's time.
    assert two < 1.6 * one, (one, two)
