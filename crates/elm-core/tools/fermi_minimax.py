"""Fits the coefficients of the Fermi function's exp (crates/elm-core/src/activation.rs).

e^r ~ P(r) / P(-r), P(r) = E(s) + r O(s), s = r^2, |r| <= ln(2) / 2, with
E(s) = 1 + e1 s + e2 s^2 and O(s) = 1/2 + o1 s + o2 s^2 (the form of the [5/5] Pade
approximant). P(r) / P(-r) = e^r is the same as r O / E = tanh(r / 2), a linear condition
on the coefficients; Lawson's iteration (weighted least squares, the weights multiplied by
the error each round) drives the maximum relative error of e^r towards the minimax one.

Run: python3 crates/elm-core/tools/fermi_minimax.py  (needs mpmath; about a minute).
Prints the coefficients as f64 and the maximum relative error before and after rounding.
"""

import mpmath as m

m.mp.dps = 50
R = m.log(2) / 2 * (1 + m.mpf("1e-6"))
N = 1500
RS = [R * m.mpf(i + 0.5) / N for i in range(N)]
S = [r * r for r in RS]
G = [m.tanh(r / 2) / r for r in RS]


def rel_err(c):
    o0, o1, o2, e1, e2 = c
    out = []
    for r, s in zip(RS, S):
        e = 1 + e1 * s + e2 * s * s
        o = o0 + o1 * s + o2 * s * s
        out.append((e + r * o) / (e - r * o) / m.exp(r) - 1)
    return out


def fit(w):
    # o1 s + o2 s^2 - g e1 s - g e2 s^2 = g - 1/2, weighted.
    a = m.matrix(N, 4)
    b = m.matrix(N, 1)
    for i in range(N):
        s, g = S[i], G[i]
        a[i, 0] = w[i] * s
        a[i, 1] = w[i] * s * s
        a[i, 2] = -w[i] * g * s
        a[i, 3] = -w[i] * g * s * s
        b[i] = w[i] * (g - m.mpf(1) / 2)
    x = m.lu_solve(a.T * a, a.T * b)
    return [m.mpf(1) / 2] + [x[i] for i in range(4)]


def main():
    pade = [m.mpf(1) / 2, m.mpf(1) / 72, m.mpf(1) / 30240, m.mpf(1) / 9, m.mpf(1) / 1008]
    print("Pade [5/5] max rel err", m.nstr(max(abs(e) for e in rel_err(pade)), 5))
    w = [2 * r for r in RS]
    c = fit(w)
    for _ in range(80):
        err = rel_err(c)
        worst = max(abs(e) for e in err)
        w = [wi * (abs(ei) + worst * 1e-6) for wi, ei in zip(w, err)]
        total = sum(w)
        w = [wi / total * N for wi in w]
        c = fit(w)
    print("fitted max rel err", m.nstr(max(abs(e) for e in rel_err(c)), 5))
    rounded = [m.mpf(float(x)) for x in c]
    print("rounded to f64", m.nstr(max(abs(e) for e in rel_err(rounded)), 5))
    names = ["o0", "o1", "o2", "e1", "e2"]
    for name, x in zip(names, c):
        print(name, repr(float(x)))


if __name__ == "__main__":
    main()
