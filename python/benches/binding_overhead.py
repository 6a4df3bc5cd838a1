"""The cost of calling riepbd from Python, measured in one process.

For GMR on R^1 -> R^3 x Quat (K = 10, the Rust benchmark's problem shape) the
same model is queried through the Python API (`GMR.predict`) and by a loop in
Rust inside the extension (`_riepbd.time_regression`, buffers allocated once,
as `cargo bench -p riepbd-stats -- gmr` does), in interleaved rounds, the
order reversed every other round. For EM, `GMM.fit` from Python against
`riepbd fit` on the same data written to CSV (with RIEPBD_BIN set to the
command line binary), also interleaved.

    python benches/binding_overhead.py            # prints the medians and ratios
"""

import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import riepbd
from riepbd import _riepbd

ROUNDS = int(os.environ.get("ROUNDS", "7"))


def pose_data(rng, n):
    t = rng.uniform(0, 1, n)
    p = np.stack([np.sin(3 * t), np.cos(2 * t), t], axis=1) + 0.02 * rng.normal(size=(n, 3))
    angle = 2.0 * t + 0.05 * rng.normal(size=n)
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    q = np.column_stack([np.cos(angle / 2), np.sin(angle / 2)[:, None] * axis])
    return np.column_stack([t, p, q])


def per_call(f, min_time=0.02):
    """Median seconds per call of f over 5 repetitions of at least min_time."""
    reps, start = 1, time.perf_counter()
    f()
    once = time.perf_counter() - start
    reps = max(1, int(min_time / max(once, 1e-9)))
    out = []
    for _ in range(5):
        start = time.perf_counter()
        for _ in range(reps):
            f()
        out.append((time.perf_counter() - start) / reps)
    return statistics.median(out)


def rust_per_call(regression, x, min_time=0.02):
    once = _riepbd.time_regression(regression, x, 1)
    reps = max(1, int(min_time / max(once, 1e-9)))
    return statistics.median(_riepbd.time_regression(regression, x, reps) for _ in range(5))


def main():
    rng = np.random.default_rng(0)
    x = pose_data(rng, 20000)
    spec = "R1*R3*Quat"
    gmm = riepbd.GMM(spec, 10, init="kbins", random_state=0).fit(x)
    gmr = riepbd.GMR(gmm, [0])
    single = np.array([[0.437]])
    batch = np.ascontiguousarray(np.linspace(0, 1, 1000)[:, None])
    cases = {
        "gmr single": (lambda: gmr.predict(single), lambda: rust_per_call(gmr._regression, single)),
        "gmr batch 1000": (lambda: gmr.predict(batch), lambda: rust_per_call(gmr._regression, batch)),
    }
    cli = os.environ.get("RIEPBD_BIN")
    work = tempfile.mkdtemp()
    csv = os.path.join(work, "pose.csv")
    fit_x = x[:20000]
    np.savetxt(csv, fit_x, delimiter=",", header="t,x,y,z,qw,qx,qy,qz", comments="", fmt="%.17g")
    times = {name: ([], []) for name in cases}
    fits = ([], [])
    for r in range(ROUNDS):
        order = list(cases.items()) if r % 2 == 0 else list(cases.items())[::-1]
        for name, (py, rust) in order:
            sides = [("py", py), ("rust", rust)] if r % 2 == 0 else [("rust", rust), ("py", py)]
            for side, f in sides:
                t = per_call(f) if side == "py" else f()
                times[name][0 if side == "py" else 1].append(t)
        if cli:
            steps = [("py", None), ("cli", None)] if r % 2 == 0 else [("cli", None), ("py", None)]
            for side, _ in steps:
                start = time.perf_counter()
                if side == "py":
                    riepbd.GMM(spec, 10, init="kbins", tol=1e-5).fit(fit_x)
                else:
                    subprocess.run([cli, "fit", "--data", csv, "--manifold", spec, "--components", "10",
                                    "--init", "kbins", "--out", os.path.join(work, "m.json")],
                                   check=True, capture_output=True)
                fits[0 if side == "py" else 1].append(time.perf_counter() - start)
    print(f"{ROUNDS} interleaved rounds, {os.cpu_count()} cores, model {spec}, K = 10")
    for name, (py, rust) in times.items():
        ratios = [p / q for p, q in zip(py, rust)]
        print(f"{name}: Python {statistics.median(py) * 1e6:.2f} us, Rust {statistics.median(rust) * 1e6:.2f} us, "
              f"ratio {statistics.median(ratios):.3f} (rounds {min(ratios):.3f}-{max(ratios):.3f}), "
              f"difference {(statistics.median(py) - statistics.median(rust)) * 1e6:.2f} us")
    if cli:
        ratios = [p / q for p, q in zip(*fits)]
        print(f"EM fit, N = {len(fit_x)}: Python {statistics.median(fits[0]):.3f} s, riepbd fit {statistics.median(fits[1]):.3f} s, "
              f"ratio {statistics.median(ratios):.3f} (rounds {min(ratios):.3f}-{max(ratios):.3f})")


if __name__ == "__main__":
    sys.exit(main())
