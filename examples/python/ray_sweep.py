"""A cross-validation sweep on Ray: the number of components K, the
covariance floor and the number of training demonstrations, each setting
scored by the held-out log-likelihood per sample of whole demonstrations.

Every (K, floor, demonstrations, fold) is one Ray task; the table is the mean
over folds, and the best setting the one of largest mean held-out score.

    python examples/python/ray_sweep.py       # a local Ray of 2 CPUs
"""

import itertools

import numpy as np
import ray

import riepbd


def demonstrations(count=12, seed=0):
    """Handwriting-like demonstrations: time and a 2-D stroke, each with its
    own timing and small shape changes."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        t = np.linspace(0, 1, 120)
        s = t + 0.05 * np.sin(np.pi * t) * rng.normal()
        x = np.stack([np.cos(2 * np.pi * s) * (1 + 0.05 * rng.normal()), np.sin(4 * np.pi * s)], axis=1)
        out.append(np.column_stack([t, x + 0.02 * rng.normal(size=x.shape)]))
    return out


@ray.remote
def evaluate(train, test, n_components, reg, seed):
    """The held-out score of one setting on one fold."""
    gmm = riepbd.GMM("R1*R2", n_components, init="kbins", reg=reg, random_state=seed).fit(train)
    return gmm.score(np.concatenate(test))


def sweep(components=(2, 4, 6, 8), regs=(1e-6, 1e-4, 1e-2), n_demos=(6, 9), folds=3, seed=0):
    """Runs the sweep; returns {"table": [...], "best": {...}}."""
    demos = demonstrations(seed=seed)
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(demos))
    held = np.array_split(order, folds)
    tasks, keys = [], []
    for k, reg, n, f in itertools.product(components, regs, n_demos, range(folds)):
        test = [demos[i] for i in held[f]]
        rest = [i for i in order if i not in set(held[f])]
        train = [demos[i] for i in rest[:n]]
        tasks.append(evaluate.remote(train, test, k, reg, seed))
        keys.append((k, reg, n))
    scores = ray.get(tasks)
    table = {}
    for key, score in zip(keys, scores):
        table.setdefault(key, []).append(score)
    rows = [
        {"n_components": k, "reg": reg, "demonstrations": n, "held_out": float(np.mean(v))}
        for (k, reg, n), v in table.items()
    ]
    best = max(rows, key=lambda r: r["held_out"])
    return {"table": rows, "best": best}


def main():
    ray.init(num_cpus=2, include_dashboard=False)
    result = sweep()
    for r in sorted(result["table"], key=lambda r: -r["held_out"])[:5]:
        print(r)
    print("best:", result["best"])
    ray.shutdown()


if __name__ == "__main__":
    main()
