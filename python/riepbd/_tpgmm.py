"""Task-parameterized GMM (thesis ch. 4) in scikit-learn style.

A frame is given as the command line writes it in JSON, as a dict:
``{"se2": {"angle": a, "translation": [x, y]}}``,
``{"se3": {"quaternion": [w, x, y, z], "translation": [x, y, z]}}``,
``{"aff2": {"matrix": [[...], [...]], "translation": [...]}}`` (and ``aff3``),
``{"translation": [...]}``; or as numpy task parameters ``(A, b)``: an n x n
matrix and an n-vector (an affine map of the positions), or A on the tangent
space of the task manifold (d x d) and b a point of it (raw task parameters,
eqs. 4.9-4.10). The output of :meth:`TPGMM.infer` is itself a context.
"""

from __future__ import annotations

import json
from typing import Any, Dict, List, Optional, Sequence, Union

import numpy as np

from . import _riepbd
from ._gmm import _Fitted, _manifold, _rows, _seed
from ._riepbd import Manifold, ShapeError

Frame = Union[Dict[str, Any], Sequence[Any]]


def _frame_doc(frame: Frame, where: str) -> Dict[str, Any]:
    """One frame as its JSON document."""
    if isinstance(frame, dict):
        return frame
    if isinstance(frame, (tuple, list)) and len(frame) == 2:
        a = np.asarray(frame[0], dtype=np.float64)
        b = np.asarray(frame[1], dtype=np.float64)
        if a.ndim != 2 or b.ndim != 1:
            raise ShapeError(f"{where}: (A, b) needs a matrix A and a vector b, got shapes {a.shape} and {b.shape}")
        return {"A": a.tolist(), "b": b.tolist()}
    raise TypeError(f"{where}: a frame is a dict (the command line's JSON forms) or a pair (A, b), got {type(frame).__name__}")


def _context_doc(frames: Union[Dict[str, Any], Sequence[Frame]]) -> str:
    """A context document: a list of frames, or a dict with ``frames`` (e.g.
    the result of :meth:`TPGMM.infer`)."""
    if isinstance(frames, dict):
        if "frames" not in frames:
            raise ValueError("a context dict needs a 'frames' list (as TPGMM.infer returns)")
        frames = frames["frames"]
    docs = [_frame_doc(f, f"frames[{p}]") for p, f in enumerate(frames)]
    return json.dumps({"frames": docs}, allow_nan=False)


class TPGMM(_Fitted):
    """A task-parameterized Gaussian mixture model on a Riemannian task space
    (thesis Alg. 4.1; ``riepbd tp fit`` on the command line).

    Parameters
    ----------
    manifold : Manifold or str
        The task space, e.g. ``"R1*R2"`` (time, a planar position) or
        ``"R1*R3*Quat"``.
    n_components : int
        K.
    kind : {"joint", "classic"}
        One EM on the stacked frame views (joint), or Calinon's TP-GMM with
        independent frames (classic; better for inference from few
        demonstrations).
    init, n_init, reg, tol, max_iter, random_state
        As :class:`riepbd.GMM` (``init`` is ``"kbins"`` by default).
    roles : list of str, optional
        One per part: ``"time"``, ``"position"``, ``"orientation"``,
        ``"extra"`` (default: an R^1 first part is time, R^2/R^3 positions,
        quaternions orientations, the rest extras).
    """

    _extension = _riepbd.TpGmmModel
    _fit_call = "fit(demos, frames)"

    def __init__(
        self,
        manifold: Union[Manifold, str],
        n_components: int = 1,
        *,
        kind: str = "joint",
        init: str = "kbins",
        n_init: int = 1,
        reg: float = 1e-6,
        tol: float = 1e-5,
        max_iter: int = 200,
        random_state: Any = None,
        roles: Optional[Sequence[str]] = None,
    ):
        self.manifold = manifold
        self.n_components = n_components
        self.kind = kind
        self.init = init
        self.n_init = n_init
        self.reg = reg
        self.tol = tol
        self.max_iter = max_iter
        self.random_state = random_state
        self.roles = roles

    def fit(self, demos: Sequence[Any], frames: Sequence[Sequence[Frame]]) -> "TPGMM":
        """Fit to ``demos``, a list of (n_i, ambient_dim) arrays, each seen
        from its ``frames[i]`` (a list of P frames). Returns self."""
        m = _manifold(self.manifold)
        if len(demos) != len(frames):
            raise ShapeError(f"{len(frames)} frame lists for {len(demos)} demonstrations")
        xs = [_rows(d, m.ambient_dim, f"demos[{i}]") for i, d in enumerate(demos)]
        doc = {"demos": [{"frames": [_frame_doc(f, f"frames[{i}][{p}]") for p, f in enumerate(fs)]} for i, fs in enumerate(frames)]}
        self.model_ = _riepbd.fit_tpgmm(
            m.spec,
            xs,
            json.dumps(doc, allow_nan=False),
            int(self.n_components),
            self.kind,
            self.init,
            int(self.n_init),
            float(self.reg),
            float(self.tol),
            int(self.max_iter),
            _seed(self.random_state),
            None if self.roles is None else list(self.roles),
        )
        self._publish()
        return self

    def _publish(self) -> None:
        m = self.model_
        self.converged_, self.n_iter_, self.lower_bound_ = m.fit_summary
        self.n_frames_ = m.frame_count
        self.constant_frames_ = m.constant_frames
        self.roles_ = m.roles
        self.manifold_ = m.manifold

    def synthesize(self, frames, times, shrinkage: Optional[float] = None):
        """The motion in a new context (``frames``: P frames, or an
        inference result) at ``times`` (n,) or (n, 1): means
        (n, output ambient) and covariances (n, d, d) of every part but time."""
        t = np.asarray(times, dtype=np.float64)
        if t.ndim == 1:
            t = t[:, None]
        return self._model().synthesize(_context_doc(frames), np.ascontiguousarray(t), shrinkage)

    def infer(
        self,
        X,
        group: str,
        *,
        starts: str = "grid",
        lambda_: Optional[float] = None,
        reg_steps: int = 5,
        hmm: bool = False,
        observed: Optional[Sequence[int]] = None,
    ) -> Dict[str, Any]:
        """The context of the trajectory ``X`` (rows of the parts
        ``observed``, all parts by default) in ``group`` (``"t2"``, ``"se2"``,
        ``"se3"``, ``"sim2"``, ``"aff3"``, ...): the command line's ``tp
        infer`` result as a dict (``frames``, ``log_likelihood``,
        ``converged``, ``uncertainty``), itself a context for
        :meth:`synthesize`."""
        x = np.ascontiguousarray(np.asarray(X, dtype=np.float64))
        obs = None if observed is None else [int(i) for i in observed]
        return json.loads(self._model().infer(x, group, starts, lambda_, int(reg_steps), bool(hmm), obs))


def classify(
    models: Sequence[TPGMM],
    X,
    group: str,
    *,
    labels: Optional[Sequence[Any]] = None,
    min_log_likelihood: float = -np.inf,
    starts: str = "grid",
    observed: Optional[Sequence[int]] = None,
) -> Dict[str, Any]:
    """Which model produced ``X`` (thesis §4.4.1): context inference under
    each, the most likely kept. Returns ``label`` (from ``labels``, else the
    index), ``log_likelihoods`` per model, ``reliable`` (the best reaches
    ``min_log_likelihood``) and the best's ``context``."""
    if not models:
        raise ValueError("classify: no models")
    if labels is not None and len(labels) != len(models):
        raise ShapeError(f"{len(labels)} labels for {len(models)} models")
    x = np.ascontiguousarray(np.asarray(X, dtype=np.float64))
    obs = None if observed is None else [int(i) for i in observed]
    best, lls, reliable, context = _riepbd.classify(
        [m._model() for m in models], x, group, float(min_log_likelihood), starts, obs
    )
    names = list(labels) if labels is not None else list(range(len(models)))
    return {
        "label": names[best],
        "log_likelihoods": dict(zip(names, lls)),
        "reliable": reliable,
        "context": json.loads(context),
    }
