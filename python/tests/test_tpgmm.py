"""TP-GMM from Python: equivariance of synthesis (exact for affine maps),
recovery of a context, recognition, frames as dicts or numpy (A, b), files."""

import pickle

import numpy as np
import pytest

import riepbd


def rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def shape(kind, t):
    if kind == "arc":
        return np.stack([6 * np.cos(np.pi * t), 4 * np.sin(np.pi * t)], axis=1)
    return np.stack([8 * t - 4, 2 * np.sign(np.sin(4 * np.pi * t)) * np.abs(np.sin(4 * np.pi * t)) ** 0.5], axis=1)


def demos(kind, count=6, seed=0):
    rng = np.random.default_rng(seed)
    t = np.linspace(0, 1, 100)
    out, frames = [], []
    for _ in range(count):
        a, v = rng.uniform(-np.pi, np.pi), rng.uniform(-20, 20, size=2)
        x = (shape(kind, t) + 0.05 * rng.normal(size=(100, 2))) @ rot(a).T + v
        out.append(np.column_stack([t, x]))
        frames.append([{"se2": {"angle": float(a), "translation": v.tolist()}}])
    return out, frames


def test_synthesis_is_equivariant_and_inference_recovers_the_context():
    x, f = demos("arc")
    model = riepbd.TPGMM("R1*R2", 6).fit(x, f)
    assert model.n_frames_ == 1 and model.converged_
    assert model.roles_ == ["time", "position"]
    t = np.linspace(0, 1, 50)
    identity, _ = model.synthesize([{"translation": [0.0, 0.0]}], t)
    a, v = 0.7, np.array([4.0, -3.0])
    moved, covs = model.synthesize([(rot(a), v)], t)
    np.testing.assert_allclose(moved, identity @ rot(a).T + v, atol=1e-9)
    assert covs.shape == (50, 2, 2)
    # The synthesised motion placed by (a, v) is inferred back, to within
    # what separates GMR's conditional means from the maximum of the joint
    # density over (t, x) (about 1e-4 of the 12-unit figure).
    got = model.infer(np.column_stack([t, moved]), "se2")
    assert got["converged"] and got["uncertainty"][0]["identifiable"]
    frame = got["frames"][0]["aff2"]
    np.testing.assert_allclose(frame["matrix"], rot(a), atol=1e-4)
    np.testing.assert_allclose(frame["translation"], v, atol=1e-2)
    # The inference result is a context: synthesis there is the identity
    # synthesis moved by the inferred transform.
    again, _ = model.synthesize(got, t)
    q, w = np.array(frame["matrix"]), np.array(frame["translation"])
    np.testing.assert_allclose(again, identity @ q.T + w, atol=1e-9)


def test_frames_as_dicts_and_as_numpy_pairs_give_one_model():
    x, f = demos("arc", seed=1)
    pairs = [[(rot(fr[0]["se2"]["angle"]), np.array(fr[0]["se2"]["translation"]))] for fr in f]
    a = riepbd.TPGMM("R1*R2", 4).fit(x, f)
    b = riepbd.TPGMM("R1*R2", 4).fit(x, pairs)
    t = np.linspace(0, 1, 20)
    ctx = [{"se2": {"angle": 0.3, "translation": [1.0, 2.0]}}]
    np.testing.assert_allclose(a.synthesize(ctx, t)[0], b.synthesize(ctx, t)[0], atol=1e-12)


def test_recognition_names_the_shape():
    arcs, fa = demos("arc", seed=2)
    zigs, fz = demos("zigzag", seed=3)
    models = [riepbd.TPGMM("R1*R2", 6).fit(arcs, fa), riepbd.TPGMM("R1*R2", 8).fit(zigs, fz)]
    t = np.linspace(0, 1, 100)
    query = np.column_stack([t, shape("zigzag", t) @ rot(-1.1).T + [5.0, 7.0]])
    result = riepbd.classify(models, query, "se2", labels=["arc", "zigzag"])
    assert result["label"] == "zigzag"
    assert result["log_likelihoods"]["zigzag"] > result["log_likelihoods"]["arc"]
    frame = result["context"]["frames"][0]["aff2"]
    np.testing.assert_allclose(frame["translation"], [5.0, 7.0], atol=0.2)


def test_files_pickles_and_errors(tmp_path):
    x, f = demos("arc", seed=4)
    model = riepbd.TPGMM("R1*R2", 4, kind="classic").fit(x, f)
    path = tmp_path / "tp.json"
    model.save(path)
    back = riepbd.load(path)
    assert isinstance(back, riepbd.TPGMM)
    t = np.linspace(0, 1, 10)
    ctx = [{"translation": [1.0, 1.0]}]
    np.testing.assert_array_equal(back.synthesize(ctx, t)[0], model.synthesize(ctx, t)[0])
    clone = pickle.loads(pickle.dumps(model))
    np.testing.assert_array_equal(clone.synthesize(ctx, t)[0], model.synthesize(ctx, t)[0])
    with pytest.raises(riepbd.ShapeError, match="frames"):
        model.synthesize([ctx[0], ctx[0]], t)
    with pytest.raises(riepbd.ShapeError, match="group"):
        model.infer(x[0], "se4")
    with pytest.raises(riepbd.FileError, match="angle"):
        riepbd.TPGMM("R1*R2", 2).fit(x[:2], [[{"se2": {"angle": "fast", "translation": [0, 0]}}]] * 2)
    with pytest.raises(riepbd.TpGmmError):
        riepbd.TPGMM("R1*R2", 2, roles=["time", "orientation"]).fit(x[:2], f[:2])
    with pytest.raises(riepbd.ShapeError, match="frame lists"):
        riepbd.TPGMM("R1*R2", 2).fit(x, f[:2])
