#!/usr/bin/env python3
"""NumPy + OpenBLAS peer of the `elm_fit/28000x500` criterion bench.

The same fit as `Elm::fit` with `ElmConfig::paper().with_n_hidden(500)`: 28,000 rows,
I = 12, R = 500, O = 6; inputs scaled to [-1, 1] per column, W_in ~ U(-0.2, 0.2),
b ~ U(-1, 1), a = 1, H = f(a (W_in u') + b), W_out from (H^T H + alpha I) W = H^T Y with
alpha = 1e-6 by Cholesky. Seeded data of the same shape and distribution (not the same
values: the timing does not depend on them).

Usage: python3 crates/elm-core/benches/numpy_peer.py [repeats]
Prints median and minimum wall time of the full fit (and its CPU time summed over threads,
which is less sensitive to other load on the machine), and of H^T H alone.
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


if __name__ == "__main__":
    main()
