"""Riemannian GMM and GMR in the conventions of scikit-learn and gmr."""

from __future__ import annotations

import inspect
import os
from typing import Any, Dict, Optional, Sequence, Tuple, Union

import numpy as np

from . import _riepbd
from ._riepbd import Manifold, ShapeError

ArrayLike = Any
_SEED_LIMIT = 2**63


def _rows(x: ArrayLike, width: int, what: str) -> np.ndarray:
    """``x`` as a C-contiguous float64 (n, width) array: copied once when it
    is not already one (another dtype, a transposed or strided view), read in
    place otherwise; a single point of ``width`` numbers is one row."""
    a = np.asarray(x, dtype=np.float64)
    if a.ndim == 1 and a.shape[0] == width:
        a = a[None, :]
    if a.ndim != 2:
        raise ShapeError(f"{what} has shape {a.shape}; it must be (n, {width})")
    if a.shape[1] != width:
        raise ShapeError(f"{what} has {a.shape[1]} columns where {width} are needed (shape (n, {width}))")
    return np.ascontiguousarray(a)


def _manifold(m: Union[Manifold, str]) -> Manifold:
    if isinstance(m, Manifold):
        return m
    if isinstance(m, str):
        return Manifold(m)
    raise TypeError(f"manifold must be a riepbd.Manifold or a spec string, got {type(m).__name__}")


def _seed(random_state: Any) -> int:
    """An integer seed from scikit-learn's ``random_state`` forms."""
    if random_state is None:
        return int(np.random.default_rng().integers(_SEED_LIMIT))
    if isinstance(random_state, (int, np.integer)) and not isinstance(random_state, bool):
        if random_state < 0:
            raise ValueError(f"random_state must be non-negative, got {random_state}")
        return int(random_state)
    if isinstance(random_state, np.random.Generator):
        return int(random_state.integers(_SEED_LIMIT))
    if isinstance(random_state, np.random.RandomState):
        return int(random_state.randint(0, 2**31 - 1))
    raise TypeError(f"random_state must be None, an int or a numpy random generator, got {random_state!r}")


class _Params:
    """get_params / set_params from the constructor's keyword arguments, as
    scikit-learn's ``BaseEstimator`` (so ``sklearn.base.clone`` works)."""

    @classmethod
    def _param_names(cls):
        sig = inspect.signature(cls.__init__)
        return [p for p in sig.parameters if p != "self"]

    def get_params(self, deep: bool = True) -> Dict[str, Any]:
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params: Any):
        names = self._param_names()
        for key, value in params.items():
            if key not in names:
                raise ValueError(f"{key!r} is not a parameter of {type(self).__name__} ({', '.join(names)})")
            setattr(self, key, value)
        return self

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self.get_params().items())
        return f"{type(self).__name__}({args})"


class _Fitted(_Params):
    """What the fitted models share: the Rust model ``model_``, which is the
    command line's model file, written by :meth:`save` and carried through
    pickling as its JSON (the fitted attributes are derived from it again)."""

    _extension: Any = None  # the extension class of the model
    _fit_call = "fit"

    def _model(self):
        model = getattr(self, "model_", None)
        if model is None:
            raise AttributeError(f"this {type(self).__name__} is not fitted yet; call {self._fit_call} first")
        return model

    def save(self, path: Union[str, os.PathLike]) -> None:
        """Write the command line's model file (what ``riepbd fit --out`` or
        ``riepbd tp fit --out`` writes)."""
        self._model().save(os.fspath(path))

    def __getstate__(self) -> Dict[str, Any]:
        params = self.get_params()
        if isinstance(params.get("manifold"), Manifold):
            params["manifold"] = params["manifold"].spec
            params["_manifold_was_object"] = True
        model = getattr(self, "model_", None)
        params["_model_json"] = None if model is None else model.to_json()
        return params

    def __setstate__(self, state: Dict[str, Any]) -> None:
        text = state.pop("_model_json", None)
        if state.pop("_manifold_was_object", False):
            state["manifold"] = Manifold(state["manifold"])
        self.__dict__.update(state)
        if text is not None:
            self.model_ = self._extension.from_json(text)
            self._publish()

    @classmethod
    def _from_model(cls, model):
        out = cls(model.manifold, int(model.n_components))
        out.model_ = model
        out._publish()
        return out


class GMM(_Fitted):
    """A Gaussian mixture model on a Riemannian manifold, fitted by EM
    (thesis Alg. 2.1; ``riepbd fit`` on the command line).

    Parameters
    ----------
    manifold : Manifold or str
        The manifold of the data, e.g. ``riepbd.Euclidean(1) * riepbd.Quaternion()``
        or ``"R1*R3*Quat"``.
    n_components : int
        K.
    init : {"kmeans", "kbins"}
        Riemannian K-means seeded by K-means++, or K equal bins over time
        (``times``, else the first coordinate when the first part is R^1,
        else the position of each row within its demonstration).
    n_init : int
        Independent K-means initialisations, each followed by EM; the most
        likely mixture is kept.
    reg : float
        Variance floor added to every covariance at each M-step.
    tol : float
        EM stops when the average log-likelihood per sample changes by less.
    max_iter : int
        Cap on EM iterations.
    random_state : None, int or numpy generator
        The seed of K-means' draws.

    Attributes
    ----------
    weights_ : (K,) array
    means_ : (K, ambient_dim) array
        Points of the manifold.
    covariances_ : (K, dim, dim) array
        In the tangent space at each mean.
    converged_ : bool
    n_iter_ : int
    lower_bound_ : float
        Average log-likelihood per sample of the training data.
    """

    _extension = _riepbd.GmmModel
    _fit_call = "fit(X)"

    def __init__(
        self,
        manifold: Union[Manifold, str],
        n_components: int = 1,
        *,
        init: str = "kmeans",
        n_init: int = 1,
        reg: float = 1e-6,
        tol: float = 1e-5,
        max_iter: int = 200,
        random_state: Any = None,
    ):
        self.manifold = manifold
        self.n_components = n_components
        self.init = init
        self.n_init = n_init
        self.reg = reg
        self.tol = tol
        self.max_iter = max_iter
        self.random_state = random_state

    # -- fitting ---------------------------------------------------------
    def fit(
        self,
        X: Union[ArrayLike, Sequence[ArrayLike]],
        demos: Optional[ArrayLike] = None,
        times: Optional[ArrayLike] = None,
        y: Any = None,
    ) -> "GMM":
        """Fit the mixture to ``X`` (n, ambient_dim) rows of points.

        ``X`` may also be a list of (n_i, ambient_dim) arrays, one per
        demonstration; ``demos`` (n,) labels the demonstration of each row
        otherwise (rows of one label keep their order; labels in order of
        first appearance). ``times`` (n,) are K-bins' labels. Returns self.
        The interpreter is released while EM runs.
        """
        m = _manifold(self.manifold)
        a = m.ambient_dim
        if isinstance(X, (list, tuple)):
            parts = [_rows(x, a, f"X[{i}]") for i, x in enumerate(X)]
            lengths = [p.shape[0] for p in parts]
            data = np.ascontiguousarray(np.concatenate(parts)) if parts else np.empty((0, a))
            order = None
        else:
            data = _rows(X, a, "X")
            lengths, order = _group(demos, data.shape[0])
            if order is not None:
                data = np.ascontiguousarray(data[order])
        t = None
        if times is not None:
            t = np.asarray(times, dtype=np.float64).ravel()
            if t.shape[0] != data.shape[0]:
                raise ShapeError(f"{t.shape[0]} times for {data.shape[0]} rows of X")
            if order is not None:
                t = t[order]
            t = t.tolist()
        if self.init not in ("kmeans", "kbins"):
            raise ValueError(f'init is {self.init!r}; it must be "kmeans" or "kbins"')
        self.model_ = _riepbd.fit_gmm(
            m.spec,
            data,
            int(self.n_components),
            self.init,
            int(self.n_init),
            float(self.reg),
            float(self.tol),
            int(self.max_iter),
            _seed(self.random_state),
            lengths,
            t,
        )
        self._publish()
        return self

    def fit_shards(
        self,
        shards: Optional[Sequence[Any]] = None,
        *,
        init: Any,
        map: Optional[Any] = None,
        rows: Optional[int] = None,
        demonstrations: int = 1,
    ) -> "GMM":
        """Fit by EM over data held in shards (thesis Alg. 2.1 with the
        passes over the data done where the data are).

        ``shards`` are :class:`riepbd.EmShard` objects in this process; for
        shards elsewhere (Ray actors holding ``EmShard`` objects, say) give
        instead ``map(method, *args)``, which calls ``method`` on every shard
        and returns the results in shard order, and the total number of
        ``rows``. The shards' sums are added in that order, so shards of
        whole 256-row chunks give the model a single-process fit from the
        same start gives, bit for bit. ``init`` is where EM starts: a fitted
        :class:`GMM`, or an array of rows (a sample of the data) to
        initialise one on with this estimator's ``init``, ``n_init`` and
        ``random_state``. Returns self.
        """
        if map is None:
            if shards is None:
                raise ValueError("fit_shards needs shards or a map over remote shards")
            local = list(shards)
            map = lambda method, *args: [getattr(s, method)(*args) for s in local]  # noqa: E731
            rows = sum(s.rows for s in local)
        if rows is None:
            raise ValueError("fit_shards with a map needs the total number of rows")
        if not isinstance(init, GMM):
            init = GMM(
                self.manifold,
                self.n_components,
                init=self.init,
                n_init=self.n_init,
                reg=self.reg,
                tol=self.tol,
                max_iter=self.max_iter,
                random_state=self.random_state,
            ).fit(init)
        self.model_ = _riepbd.fit_gmm_shards(
            init._model(), map, int(rows), float(self.reg), float(self.tol), int(self.max_iter), int(demonstrations)
        )
        self._publish()
        return self

    def _publish(self) -> None:
        m = self.model_
        self.weights_ = m.weights
        self.means_ = m.means
        self.covariances_ = m.covariances
        self.converged_ = m.converged
        self.n_iter_ = m.n_iter
        self.lower_bound_ = m.train_log_likelihood
        self.manifold_ = m.manifold


    # -- scoring -----------------------------------------------------------
    def _x(self, X: ArrayLike) -> np.ndarray:
        return _rows(X, self._model().manifold.ambient_dim, "X")

    def score_samples(self, X: ArrayLike) -> np.ndarray:
        """ln p(x) of every row, shape (n,)."""
        return self._model().log_pdf(self._x(X))

    def score(self, X: ArrayLike, y: Any = None) -> float:
        """The mean log-likelihood per sample of ``X``."""
        return float(np.mean(self.score_samples(X)))

    def predict_proba(self, X: ArrayLike) -> np.ndarray:
        """The responsibilities of the components, shape (n, K)."""
        return self._model().responsibilities(self._x(X))

    def predict(self, X: ArrayLike) -> np.ndarray:
        """The most responsible component of every row, shape (n,)."""
        return np.argmax(self.predict_proba(X), axis=1)

    def _n_parameters(self) -> int:
        return self._model().parameter_count

    def bic(self, X: ArrayLike) -> float:
        """-2 ln L(X) + p ln n (lower is better)."""
        x = self._x(X)
        return float(-2.0 * self.score(x) * x.shape[0] + self._n_parameters() * np.log(x.shape[0]))

    def aic(self, X: ArrayLike) -> float:
        """-2 ln L(X) + 2 p (lower is better)."""
        x = self._x(X)
        return float(-2.0 * self.score(x) * x.shape[0] + 2.0 * self._n_parameters())

    def sample(self, n_samples: int = 1, random_state: Any = None) -> np.ndarray:
        """``n_samples`` points drawn from the mixture, shape (n_samples, ambient_dim)."""
        return self._model().sample(int(n_samples), _seed(random_state if random_state is not None else self.random_state))


def _group(demos: Optional[ArrayLike], n: int) -> Tuple[Sequence[int], Optional[np.ndarray]]:
    """Demonstration lengths and the row order that makes each contiguous."""
    if demos is None:
        return [n], None
    labels = np.asarray(demos).ravel()
    if labels.shape[0] != n:
        raise ShapeError(f"{labels.shape[0]} demonstration labels for {n} rows of X")
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.argsort(np.argsort(first))[inverse]
    order = np.argsort(rank, kind="stable")
    lengths = np.bincount(rank).tolist()
    if np.all(order == np.arange(n)):
        order = None
    return lengths, order


class GMR:
    """Gaussian mixture regression (thesis eqs. 2.50-2.57) from the parts
    ``inputs`` of a fitted :class:`GMM`'s product to the other parts, as the
    command line's ``regress --in``: ``GMR(gmm, inputs=[0])`` conditions on
    time when the first part is time.
    """

    def __init__(self, gmm: GMM, inputs: Sequence[int]):
        self.gmm = gmm
        self.inputs = list(inputs)
        self._regression = gmm._model().regression([int(i) for i in self.inputs])
        self._dims = self._regression.dims

    def predict(self, X_in: ArrayLike, return_cov: bool = True):
        """Means (n, output ambient) and, with ``return_cov``, covariances
        (n, d, d) in the tangent spaces at the means; without, the means
        alone (the same numbers, about 1.7 times faster on R^3 x Quat as no
        covariance is transported). The interpreter is released while the
        batch runs."""
        x = _rows(X_in, self._dims[0], "X_in")
        if not return_cov:
            return self._regression.predict_means(x)
        return self._regression.predict(x)

    def predict_mixture(self, x_in: ArrayLike):
        """The conditional mixture at one input: weights (K',), means
        (K', output ambient), covariances (K', d, d)."""
        x = _rows(x_in, self._dims[0], "x_in")
        weights, (means, covs) = self._regression.predict_mixture(x)
        return weights, means, covs

    def __getstate__(self) -> Dict[str, Any]:
        return {"gmm": self.gmm, "inputs": self.inputs}

    def __setstate__(self, state: Dict[str, Any]) -> None:
        self.__init__(state["gmm"], state["inputs"])


def load(path: Union[str, os.PathLike]):
    """Read a model file written by the command line or a model's ``save``:
    a :class:`GMM` (``riepbd fit``) or a :class:`riepbd.TPGMM` (``riepbd tp fit``)."""
    model = _riepbd.load_model(os.fspath(path))
    if isinstance(model, _riepbd.GmmModel):
        return GMM._from_model(model)
    from ._tpgmm import TPGMM

    return TPGMM._from_model(model)
