#!/usr/bin/env python3
"""NumPy + OpenBLAS peer of the `elm_fit/28000x500` and `elm_step/500` criterion benches.

The same fit as `Elm::fit` with `ElmConfig::paper().with_n_hidden(500)`: 28,000 rows,
I = 12, R = 500, O = 6; inputs scaled to [-1, 1] per column, W_in ~ U(-0.2, 0.2),
b ~ U(-1, 1), a = 1, H = f(a (W_in u') + b), W_out from (H^T H + alpha I) W = H^T Y with
alpha = 1e-6 by Cholesky. Seeded data of the same shape and distribution (not the same
values: the timing does not depend on them).

The step is one closed-loop step of Eq. 2 as `Trial::step` runs it: the parameters' part of
the pre-activations computed once (6 parameters), then per step the 6 state inputs' part,
the Fermi function, the readout (O = 6), `x += dt y` and the norm of the change.

Usage: python3 crates/elm-core/benches/numpy_peer.py [repeats]
Prints median and minimum wall time of the full fit (and its CPU time summed over threads,
which is less sensitive to other load on the machine), of H^T H alone, and the median time
per closed-loop step.
"""
import sys
import time

import numpy as np


def fit(x, y, rng, n_hidden=500, scale=0.2, alpha=1e-6):
    lo, hi = x.min(axis=0), x.max(axis=0)
    half = 0.5 * (hi - lo)
    xs = (x - 0.5 * (lo + hi)) / half
    w_in = rng.uniform(-scale, scale, size=(n_hidden, x.shape[1]))
    b = rng.uniform(-1.0, 1.0, size=n_hidden)
    h = xs @ w_in.T
    h += b
    np.negative(h, out=h)
    np.exp(h, out=h)
    h += 1.0
    np.reciprocal(h, out=h)
    g = h.T @ h  # NumPy dispatches A.T @ A to syrk
    g[np.diag_indices_from(g)] += alpha
    c = h.T @ y
    l = np.linalg.cholesky(g)
    # Two triangular solves through the generic solver (NumPy has no triangular solve).
    z = np.linalg.solve(l, c)
    return np.linalg.solve(l.T, z)


def step_time(rng, steps=20_000, repeats=5):
    """Median seconds per closed-loop step (I = 12 = 6 parameters + 6 state, R = 500, O = 6)."""
    w_in = rng.uniform(-0.2, 0.2, size=(500, 12))
    b = rng.uniform(-1.0, 1.0, size=500)
    w_out = rng.uniform(-1.0, 1.0, size=(6, 500)) * 1e-3
    p = rng.uniform(-1.0, 1.0, size=6)
    partial = w_in[:, :6] @ p + b
    w_state = np.ascontiguousarray(w_in[:, 6:])
    dt = 1.0
    per_step = []
    for _ in range(repeats):
        x = rng.uniform(-1.0, 1.0, size=6)
        t = time.perf_counter()
        for _ in range(steps):
            h = w_state @ x
            h += partial
            np.negative(h, out=h)
            np.exp(h, out=h)
            h += 1.0
            np.reciprocal(h, out=h)
            v = w_out @ h
            prev = x.copy()
            x += dt * v
            _ = np.linalg.norm(x - prev)
        per_step.append((time.perf_counter() - t) / steps)
    return float(np.median(per_step))


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    rng = np.random.default_rng(2024)
    x = rng.uniform(-1.0, 1.0, size=(28_000, 12))
    y = np.sin(2.0 * x[:, :6] + x[:, 6:])
    fit(x, y, np.random.default_rng(1))  # warm-up
    times = []
    cpu = []
    for _ in range(repeats):
        t, c = time.perf_counter(), time.process_time()
        fit(x, y, np.random.default_rng(1))
        times.append(time.perf_counter() - t)
        cpu.append(time.process_time() - c)
    h = np.random.default_rng(3).uniform(0.0, 1.0, size=(28_000, 500))
    gram = []
    for _ in range(repeats):
        t = time.perf_counter()
        _ = h.T @ h
        gram.append(time.perf_counter() - t)
    print(f"numpy {np.__version__}: elm fit 28000x500: median {1e3 * np.median(times):.1f} ms, "
          f"min {1e3 * min(times):.1f} ms over {repeats} runs; "
          f"CPU time (all threads) median {1e3 * np.median(cpu):.1f} ms")
    print(f"numpy H^T H alone: median {1e3 * np.median(gram):.1f} ms, min {1e3 * min(gram):.1f} ms")
    print(f"numpy closed-loop step (R = 500): median {1e6 * step_time(np.random.default_rng(5)):.1f} us")


if __name__ == "__main__":
    main()
