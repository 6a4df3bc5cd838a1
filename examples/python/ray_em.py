"""One GMM fitted by EM over data shards held by Ray actors.

Each actor keeps its rows and their responsibilities in a `riepbd.EmShard`;
the driver runs EM's loop and, for every pass over the data, asks all
actors at once and adds their sums in actor order (`GMM.fit_shards`). With
shards of whole 256-row chunks the model is bit-identical to a fit in one
process from the same start.

    python examples/python/ray_em.py          # a local Ray of 2 CPUs
"""

import numpy as np
import ray

import riepbd


@ray.remote
class ShardActor:
    """Rows of the data and their EM state, in one Ray worker."""

    def __init__(self, spec, x):
        self.shard = riepbd.EmShard(spec, x)

    def rows(self):
        return self.shard.rows

    def e_step(self, model_json):
        return self.shard.e_step(model_json)

    def residual_pass(self, model_json, means, active):
        return self.shard.residual_pass(model_json, means, active)


def fit_on_ray(spec, parts, init, **params):
    """A GMM on `spec` fitted from `init` (a fitted riepbd.GMM) over the row
    arrays `parts`, one actor each."""
    actors = [ShardActor.remote(spec, p) for p in parts]
    rows = sum(ray.get([a.rows.remote() for a in actors]))

    def on_every_shard(method, *args):
        return ray.get([getattr(a, method).remote(*args) for a in actors])

    gmm = riepbd.GMM(spec, len(init.weights_), **params)
    return gmm.fit_shards(map=on_every_shard, rows=rows, init=init)


def pose_data(n, seed=0):
    """Time, a position on a curve and an orientation turning about z."""
    rng = np.random.default_rng(seed)
    t = rng.uniform(0, 1, n)
    p = np.stack([np.sin(3 * t), np.cos(2 * t), t], axis=1) + 0.02 * rng.normal(size=(n, 3))
    theta = 2.0 * t + 0.05 * rng.normal(size=n)
    q = np.stack([np.cos(theta / 2), 0 * t, 0 * t, np.sin(theta / 2)], axis=1)
    return np.column_stack([t, p, q])


def main():
    ray.init(num_cpus=2, include_dashboard=False)
    spec = "R1*R3*Quat"
    x = pose_data(40 * 256)
    init = riepbd.GMM(spec, 6, init="kbins").fit(x[::20])
    parts = np.array_split(x, 8)
    gmm = fit_on_ray(spec, parts, init)
    print(f"{len(parts)} shards, {len(x)} rows: {gmm.n_iter_} EM iterations, "
          f"mean log-likelihood {gmm.lower_bound_:.4f}, converged {gmm.converged_}")
    ray.shutdown()


if __name__ == "__main__":
    main()
