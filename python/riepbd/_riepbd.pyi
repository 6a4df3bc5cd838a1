"""Type stubs of the Rust extension module (shapes in the docstrings)."""

from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

__version__: str

class RiepbdError(ValueError): ...
class ManifoldError(RiepbdError): ...
class StatsError(RiepbdError): ...
class TpGmmError(RiepbdError): ...
class ControlError(RiepbdError): ...
class KinematicsError(RiepbdError): ...
class FileError(RiepbdError): ...
class ShapeError(RiepbdError): ...
class InternalError(RiepbdError): ...

Array = npt.NDArray[np.float64]

class Manifold:
    def __init__(self, spec: str) -> None: ...
    @property
    def spec(self) -> str: ...
    @property
    def label(self) -> str: ...
    @property
    def dim(self) -> int: ...
    @property
    def ambient_dim(self) -> int: ...
    @property
    def parts(self) -> List[str]: ...
    def origin(self) -> Array:
        """Shape (ambient_dim,)."""
    def check(self, x: Array) -> None:
        """x: (n, ambient_dim); raises ManifoldError naming the first bad row."""
    def exp(self, x: Array, v: Array) -> Array:
        """x (n, ambient_dim), v (n, dim) -> (n, ambient_dim)."""
    def log(self, x: Array, y: Array) -> Array:
        """x, y (n, ambient_dim) -> (n, dim)."""
    def dist(self, x: Array, y: Array) -> Array:
        """x, y (n, ambient_dim) -> (n,)."""
    def transport(self, x: Array, y: Array, v: Array) -> Array:
        """x, y (n, ambient_dim), v (n, dim) -> (n, dim)."""
    def __mul__(self, other: "Manifold") -> "Manifold": ...
    def __eq__(self, other: object) -> bool: ...

def spec_tokens() -> List[Tuple[str, bool, str]]: ...

class GmmModel:
    @staticmethod
    def from_json(text: str) -> "GmmModel": ...
    def to_json(self) -> str: ...
    def save(self, path: str) -> None: ...
    @staticmethod
    def load(path: str) -> "GmmModel": ...
    @property
    def manifold(self) -> Manifold: ...
    @property
    def n_components(self) -> int: ...
    @property
    def columns(self) -> List[str]: ...
    @property
    def weights(self) -> Array:
        """(K,)."""
    @property
    def means(self) -> Array:
        """(K, ambient_dim)."""
    @property
    def covariances(self) -> Array:
        """(K, dim, dim)."""
    @property
    def converged(self) -> bool: ...
    @property
    def n_iter(self) -> int: ...
    @property
    def train_log_likelihood(self) -> float: ...
    @property
    def runs(self) -> List[float]: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def parameter_count(self) -> int: ...
    def joint_log_densities(self, x: Array) -> Array:
        """(n, ambient_dim) -> (n, K)."""
    def responsibilities(self, x: Array) -> Array:
        """(n, ambient_dim) -> (n, K)."""
    def log_pdf(self, x: Array) -> Array:
        """(n, ambient_dim) -> (n,)."""
    def sample(self, n: int, seed: int) -> Array:
        """-> (n, ambient_dim)."""
    def regression(self, inputs: List[int]) -> "Regression": ...

class Regression:
    @property
    def dims(self) -> Tuple[int, int, int]:
        """(input ambient, output ambient, output dim)."""
    def predict(self, x_in: Array) -> Tuple[Array, Array]:
        """(n, input ambient) -> means (n, output ambient), covariances (n, d, d)."""
    def predict_means(self, x_in: Array) -> Array:
        """(n, input ambient) -> means (n, output ambient)."""
    def predict_mixture(self, x_in: Array) -> Tuple[Array, Tuple[Array, Array]]:
        """(1, input ambient) -> weights (K',), (means (K', output ambient), covariances (K', d, d))."""

def fit_gmm(
    spec: str,
    x: Array,
    n_components: int,
    init: str,
    n_init: int,
    reg: float,
    tol: float,
    max_iter: int,
    seed: int,
    lengths: Optional[List[int]] = ...,
    times: Optional[List[float]] = ...,
    columns: Optional[List[str]] = ...,
) -> GmmModel: ...

def solve_riccati(kind: str, a: Array, b: Array, q: Array, r: Array) -> Tuple[Array, Array, float, int]:
    """kind "care" or "dare" -> (X (n, n), K (m, n), relative residual, iterations)."""
def time_regression(regression: Regression, x_in: Array, repeats: int) -> float:
    """Seconds per call of the regression looped in Rust."""

class TpGmmModel:
    @staticmethod
    def from_json(text: str) -> "TpGmmModel": ...
    def to_json(self) -> str: ...
    def save(self, path: str) -> None: ...
    @staticmethod
    def load(path: str) -> "TpGmmModel": ...
    @property
    def manifold(self) -> Manifold: ...
    @property
    def frame_count(self) -> int: ...
    @property
    def n_components(self) -> int: ...
    @property
    def constant_frames(self) -> List[int]: ...
    @property
    def fit_summary(self) -> Tuple[bool, int, float]: ...
    @property
    def warnings(self) -> List[str]: ...
    @property
    def roles(self) -> List[str]: ...
    def synthesize(self, context_json: str, times: Array, shrinkage: Optional[float]) -> Tuple[Array, Array]:
        """times (n, inputs) -> means (n, output ambient), covariances (n, d, d)."""
    def infer(
        self,
        x: Array,
        group: str,
        starts: str = ...,
        lambda_: Optional[float] = ...,
        reg_steps: int = ...,
        hmm: bool = ...,
        observed: Optional[List[int]] = ...,
    ) -> str:
        """The `tp infer` JSON."""

def fit_tpgmm(
    spec: str,
    demos: List[Array],
    frames_json: str,
    n_components: int,
    kind: str,
    init: str,
    n_init: int,
    reg: float,
    tol: float,
    max_iter: int,
    seed: int,
    roles_names: Optional[List[str]] = ...,
) -> TpGmmModel: ...
def classify(
    models: List[TpGmmModel],
    x: Array,
    group: str,
    min_log_likelihood: float,
    starts: str = ...,
    observed: Optional[List[int]] = ...,
) -> Tuple[int, List[float], bool, str]: ...
def load_model(path: str) -> object:
    """A GmmModel or a TpGmmModel."""

class Chain:
    @staticmethod
    def builtin(name: str) -> "Chain": ...
    @staticmethod
    def from_urdf(path: str, root: Optional[str] = ..., tip: Optional[str] = ...) -> "Chain": ...
    @property
    def dof(self) -> int: ...
    @property
    def name(self) -> str: ...
    @property
    def joint_names(self) -> List[str]: ...
    @property
    def limits(self) -> Array:
        """(dof, 2)."""
    def pose(self, q: Array) -> Array:
        """(1, dof) -> (7,)."""
    def poses(self, q: Array) -> Array:
        """(m, dof) -> (m, 7)."""
    def jacobian(self, q: Array) -> Array:
        """(1, dof) -> (6, dof)."""
    def tangent_jacobian(self, q: Array) -> Tuple[Array, Array]:
        """(1, dof) -> pose (7,), (6, dof)."""
    def gravity(self, q: Array) -> Array:
        """(1, dof) -> (dof,)."""
    def torques(self, q: Array, u: Array) -> Array:
        """(1, dof), (1, 6) -> (dof,)."""
    def ik(
        self, pose: List[float], q0: Array, covariance: Optional[Array] = ..., best: bool = ...
    ) -> Tuple[Array, float, bool]:
        """pose (7,), q0 (1, dof), covariance (6, 6) -> q (dof,), weighted error, converged."""

class Lqr:
    def __init__(
        self,
        manifold: Manifold,
        mean: List[float],
        cov: Array,
        inertia: object,
        damping: object,
        control_cost: object,
        regularization: float,
    ) -> None: ...
    @property
    def gain(self) -> Array:
        """(d, 2d)."""
    @property
    def riccati(self) -> Array:
        """(2d, 2d)."""
    def control(self, point: List[float], velocity: List[float]) -> Array:
        """(d,)."""
    def simulate(
        self, start: List[float], velocity: List[float], rate_hz: float, steps: int
    ) -> Tuple[Array, Array, Array, Array, Array]:
        """times (n,), points (n, ambient), velocities (n, d), controls (n, d), Lyapunov (n,)."""

class EmShard:
    def __init__(self, spec: str, x: Array) -> None: ...
    @property
    def rows(self) -> int: ...
    def e_step(self, model_json: str) -> Tuple[float, Array, Array]:
        """(sum ln p, N_k (K,), sum gamma Log (K, d))."""
    def residual_pass(self, model_json: str, means: Array, active: List[int]) -> Tuple[Array, Array, Array]:
        """(sum gamma u (A, d), sum gamma u u^T (A, d*d), sum gamma |u|^2 (A,))."""

def fit_gmm_shards(
    init: GmmModel, map: object, rows: int, reg: float, tol: float, max_iter: int, demonstrations: int
) -> GmmModel: ...
