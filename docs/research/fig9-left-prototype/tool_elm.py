"""Quick NumPy prototype of the paper's tool ELM with configurable state-prediction (SP) schemes.

Conventions (see /work/shared/design/reading-the-paper.md and the research brief):
- stick on tool-frame x, t in [-0.5, 0.5]; p = (s1,s2,s3, th1,th2,th3), s ~ U(-0.1,0.1)^3 m,
  th ~ U(-30,30)^3 deg; R = Rz(th3) Ry(th2) Rx(th1); point = s + t R e_x; axis a = R e_x.
- D1: N samples, t ~ U(-0.5,0.5); d = +a if t < -0.25, -a if t > 0.25, +-a (p=1/2) in between.
- ELM: u = (p, x) scaled per dim to [-1,1] (ranges fitted on D1 (p_i, e_i)); h = sigmoid(W u + b),
  W ~ U(-w, w), b ~ U(-1, 1), slope 1; ridge W_out = (H^T H + alpha I)^-1 H^T Q.
- SP rows: input (p_n, x(k)), target (x(k+1) - x(k)) / dt, k = 1..K-1.
- closed loop: x <- x + dt y, d renormalised after every step.
"""
import numpy as np

DEG = np.pi / 180.0


# ----------------------------------------------------------------------------- geometry / data
def rot(th):
    """th: (..., 3) roll, pitch, yaw [rad] -> (..., 3, 3) R = Rz(th3) Ry(th2) Rx(th1)."""
    th = np.asarray(th, float)
    c1, s1 = np.cos(th[..., 0]), np.sin(th[..., 0])
    c2, s2 = np.cos(th[..., 1]), np.sin(th[..., 1])
    c3, s3 = np.cos(th[..., 2]), np.sin(th[..., 2])
    R = np.empty(th.shape[:-1] + (3, 3))
    R[..., 0, 0] = c3 * c2
    R[..., 0, 1] = c3 * s2 * s1 - s3 * c1
    R[..., 0, 2] = c3 * s2 * c1 + s3 * s1
    R[..., 1, 0] = s3 * c2
    R[..., 1, 1] = s3 * s2 * s1 + c3 * c1
    R[..., 1, 2] = s3 * s2 * c1 - c3 * s1
    R[..., 2, 0] = -s2
    R[..., 2, 1] = c2 * s1
    R[..., 2, 2] = c2 * c1
    return R


def sample_p(rng, n):
    s = rng.uniform(-0.1, 0.1, (n, 3))
    th = rng.uniform(-30, 30, (n, 3)) * DEG
    return np.hstack([s, th])


def stick_axis(p):
    return rot(p[:, 3:6])[..., :, 0]  # R e_x


def make_d1(rng, n=1000):
    p = sample_p(rng, n)
    a = stick_axis(p)
    t = rng.uniform(-0.5, 0.5, n)
    pos = p[:, :3] + t[:, None] * a
    sgn = np.where(t < -0.25, 1.0, np.where(t > 0.25, -1.0, rng.choice([-1.0, 1.0], n)))
    d = sgn[:, None] * a
    return dict(p=p, e=np.hstack([pos, d]), t=t, sgn=sgn, a=a)


# ----------------------------------------------------------------------------- ELM
def sigmoid(z):
    return 1.0 / (1.0 + np.exp(-z))


class ELM:
    def __init__(self, rng, lo, hi, R=1000, w_scale=0.2, n_in=12, w_scale_pos=None, w_scale_d=None):
        self.lo, self.hi = lo, hi
        self.W = rng.uniform(-1, 1, (R, n_in))
        col = np.full(n_in, float(w_scale))  # per-input-column scale: p block, position, grasp axis
        if w_scale_pos is not None:
            col[6:9] = w_scale_pos
        if w_scale_d is not None:
            col[9:12] = w_scale_d
        self.W *= col
        self.b = rng.uniform(-1, 1, R)
        self.Wout = None

    def scale(self, u):
        return 2.0 * (u - self.lo) / (self.hi - self.lo) - 1.0

    def hidden(self, u):
        return sigmoid(self.scale(u) @ self.W.T + self.b)

    def fit(self, U, Q, alpha=1e-6, weights=None, weights_pos=None, batch=20000):
        """Ridge regression. weights: row weights (all outputs); weights_pos: separate row weights
        for the position outputs 0..2 (the d outputs 3..5 use `weights`). Outputs are independent
        ridge problems, so this is two solves sharing H."""
        R = self.W.shape[0]
        if weights is None:
            weights = np.ones(len(U))
        wp = weights if weights_pos is None else weights_pos
        A = np.zeros((R, R)); Ap = np.zeros((R, R)) if weights_pos is not None else None
        B = np.zeros((R, Q.shape[1]))
        for i in range(0, len(U), batch):
            H = self.hidden(U[i:i + batch])
            w = weights[i:i + batch, None]
            A += H.T @ (H * w)
            B[:, 3:] += H.T @ (Q[i:i + batch, 3:] * w)
            w2 = wp[i:i + batch, None]
            if Ap is not None:
                Ap += H.T @ (H * w2)
            B[:, :3] += H.T @ (Q[i:i + batch, :3] * w2)
        A[np.diag_indices(R)] += alpha
        self.Wout = np.linalg.solve(A, B)
        if Ap is not None:
            Ap[np.diag_indices(R)] += alpha
            self.Wout[:, :3] = np.linalg.solve(Ap, B[:, :3])

    def __call__(self, p, x):
        return self.hidden(np.hstack([p, x])) @ self.Wout


# ----------------------------------------------------------------------------- SP sequences
def rotate_towards(d, d0, frac):
    """Points on the great circle from d (frac=0) to d0 (frac=1); d, d0 unit (n,3); frac (n,k)."""
    cosang = np.clip(np.sum(d * d0, 1), -1, 1)
    ang = np.arccos(cosang)
    perp = d0 - cosang[:, None] * d
    nrm = np.linalg.norm(perp, axis=1)
    # antipodal / identical: pick any perpendicular
    bad = nrm < 1e-9
    if bad.any():
        rnd = np.random.default_rng(0).normal(size=(bad.sum(), 3))
        rnd -= np.sum(rnd * d[bad], 1)[:, None] * d[bad]
        perp[bad] = rnd
        nrm[bad] = np.linalg.norm(rnd, axis=1)
    perp = perp / nrm[:, None]
    phi = frac * ang[:, None]  # (n,k)
    return np.cos(phi)[..., None] * d[:, None, :] + np.sin(phi)[..., None] * perp[:, None, :]


def random_unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def cone_around(rng, c, max_ang):
    """Random unit vectors within angle max_ang [rad] (uniform in angle) around unit c (n,3)."""
    n = len(c)
    ang = rng.uniform(0, max_ang, n)
    r = rng.normal(size=(n, 3))
    r -= np.sum(r * c, 1)[:, None] * c
    r /= np.linalg.norm(r, axis=1, keepdims=True)
    return np.cos(ang)[:, None] * c + np.sin(ang)[:, None] * r


def make_family(rng, D, fam, dt):
    """One family of SP sequences. fam keys:
      S: sequences per selected sample; K: steps; where: 'all' | 'ends' | 'middle'
      ends_margin: |t| > ends_margin counts as end zone (default 0.25)
      pos_var: variance of the Gaussian position perturbation (raw m^2)
      d_mode: 'gauss' (linear perturbation nu_d ~ N(0, d_var I), like the paper)
              'gauss_consistent' (as gauss, but for middle samples the start is mirrored into
                                  the hemisphere of d, so middle samples never teach a flip)
              'sphere_uniform' (start d0 uniform on the sphere; path = great circle with angle
                                (1-k/K)^2 * angle(d, d0))
              'sphere_consistent' (as sphere_uniform, middle samples: d0 in d's hemisphere)
              'sphere_opposite' (d0 within cone of half-angle cone_deg around -d)
      d_var: for gauss modes; cone_deg for sphere_opposite.
    Returns U (rows, 12) and Q (rows, 6)."""
    S, K = fam.get('S', 7), fam.get('K', 5)
    where = fam.get('where', 'all')
    m = fam.get('ends_margin', 0.25)
    t = D['t']
    if where == 'all':
        idx = np.arange(len(t))
    elif where == 'ends':
        idx = np.nonzero(np.abs(t) > m)[0]
    elif where == 'middle':
        idx = np.nonzero(np.abs(t) <= m)[0]
    else:
        raise ValueError(where)
    idx = np.repeat(idx, S)
    n = len(idx)
    p = D['p'][idx]
    pos = D['e'][idx, :3]
    d = D['e'][idx, 3:]
    middle = np.abs(t[idx]) <= m
    k = np.arange(fam.get('k0', 1), K + 1)  # paper: k = 1..K; k0 = 0 also uses the start itself
    c = (1.0 - k / K) ** 2
    nu_p = rng.normal(0, np.sqrt(fam.get('pos_var', 0.001)), (n, 3))
    xp = pos[:, None, :] + c[None, :, None] * nu_p[:, None, :]  # (n,K,3)
    mode = fam.get('d_mode', 'gauss')
    if mode == 'potential':
        # sequences that follow a SMOOTH gradient flow on the sphere from a uniform random start:
        #   middle samples (bistable): v = lam (d.dn) (dn - (d.dn) d)   [same field for dn = +a and -a]
        #   end samples (monostable):  v = lam (dn - (d.dn) d)           [wrong pole is a repeller]
        # integrated with the closed-loop rule d <- normalise(d + dt v), K points.
        lam = fam.get('lam', 2.0)
        cur = random_unit(rng, n)
        if fam.get('min_angle_deg', 0) > 0:  # keep starts away from both poles of the line
            ang0 = np.arccos(np.clip(np.abs(np.sum(d * cur, 1)), 0, 1))
            mn = fam['min_angle_deg'] * DEG
            bad = ang0 < mn
            while bad.any():
                cur[bad] = random_unit(rng, bad.sum())
                ang0 = np.arccos(np.clip(np.abs(np.sum(d * cur, 1)), 0, 1))
                bad = ang0 < mn
        pts = [cur]
        for _ in range(len(c) - 1):
            cd = np.sum(cur * d, 1)[:, None]
            tang = d - cd * cur
            v = lam * np.where(middle[:, None], cd * tang, tang)
            cur = cur + dt * v
            cur = cur / np.linalg.norm(cur, axis=1, keepdims=True)
            pts.append(cur)
        xd = np.stack(pts, 1)
    elif mode == 'repel':
        # reversed SP around the FORBIDDEN pole -d_n: x(k) = -d_n + (k/K)^2 nu, moving away from it
        # (a local repeller with SP-sized velocities); use with where='ends' (and d_norm)
        nu_d = rng.normal(0, np.sqrt(fam.get('d_var', 0.001)), (n, 3))
        g = (k / K) ** 2
        xd = -d[:, None, :] + g[None, :, None] * nu_d[:, None, :]
    elif mode.startswith('gauss'):
        nu_d = rng.normal(0, np.sqrt(fam.get('d_var', 0.001)), (n, 3))
        if mode == 'gauss_consistent':
            # middle samples: keep the start d + nu_d in d's hemisphere
            st = d + nu_d
            flip = middle & (np.sum(st * d, 1) < 0)
            # mirror the start through the plane normal to d: st' = st - 2 (st.d) d
            st[flip] = st[flip] - 2 * np.sum(st[flip] * d[flip], 1)[:, None] * d[flip]
            nu_d = st - d
        xd = d[:, None, :] + c[None, :, None] * nu_d[:, None, :]
    else:
        if mode == 'sphere_uniform':
            d0 = random_unit(rng, n)
        elif mode == 'sphere_consistent':
            d0 = random_unit(rng, n)
            flip = middle & (np.sum(d0 * d, 1) < 0)
            d0[flip] = d0[flip] - 2 * np.sum(d0[flip] * d[flip], 1)[:, None] * d[flip]
        elif mode == 'sphere_opposite':
            d0 = cone_around(rng, -d, fam.get('cone_deg', 60) * DEG)
        elif mode == 'sphere_cap':  # d0 within cone around +d (local on the sphere)
            d0 = cone_around(rng, d, fam.get('cone_deg', 30) * DEG)
        else:
            raise ValueError(mode)
        if fam.get('min_angle_deg', 0) > 0 and not fam.get('flow', False):
            # push starts closer than min_angle_deg to d out along the same geodesic
            ang0 = np.arccos(np.clip(np.sum(d * d0, 1), -1, 1))
            want = np.maximum(ang0, fam['min_angle_deg'] * DEG)
            d0 = rotate_towards(d, d0, (want / np.maximum(ang0, 1e-9))[:, None])[:, 0, :]
        if fam.get('flow', False):
            # speed-capped geodesic flow instead of the SP schedule: angle to d follows
            # phi(k+1) = phi(k) - dt * v_max * tanh(lam * phi(k) / v_max), phi(first) = angle(d0, d)
            # (pushed out to at least min_angle_deg), K points
            vmax, lam = fam.get('v_max', 0.3), fam.get('lam', 5.0)
            phi0 = np.arccos(np.clip(np.sum(d * d0, 1), -1, 1))
            phi0 = np.maximum(phi0, fam.get('min_angle_deg', 0.0) * DEG)
            phis = [phi0]
            for _ in range(len(c) - 1):
                ph = phis[-1]
                phis.append(ph - dt * vmax * np.tanh(lam * ph / vmax))
            phis = np.stack(phis, 1)  # (n, K)
            # rotate_towards uses the angle between d and d0: pass a target on the same geodesic
            ang = np.arccos(np.clip(np.sum(d * d0, 1), -1, 1))
            xd = rotate_towards(d, d0, phis / np.maximum(ang, 1e-9)[:, None])
        else:
            xd = rotate_towards(d, d0, np.broadcast_to(c, (n, len(c))))
    if fam.get('d_norm', False):  # put every sequence point of the d block on the unit sphere
        xd = xd / np.linalg.norm(xd, axis=2, keepdims=True)
    X = np.concatenate([xp, xd], 2)  # (n,K,6)
    if fam.get('kmax') is not None:  # keep only the sequence up to step kmax (drop the part near d)
        X = X[:, :fam['kmax'] - fam.get('k0', 1) + 1, :]
    Uin = X[:, :-1, :].reshape(-1, 6)
    Q = ((X[:, 1:, :] - X[:, :-1, :]) / dt).reshape(-1, 6)
    if fam.get('tangent', False):  # keep only the d-velocity tangential to the sphere at the input
        u = Uin[:, 3:] / np.linalg.norm(Uin[:, 3:], axis=1, keepdims=True)
        Q[:, 3:] -= np.sum(Q[:, 3:] * u, 1)[:, None] * u
    P = np.repeat(p, X.shape[1] - 1, axis=0)
    w = np.full(len(Q), fam.get('weight', 1.0))
    wp = np.full(len(Q), fam.get('weight_pos', fam.get('weight', 1.0)))
    return np.hstack([P, Uin]), Q, np.stack([w, wp], 1)


# ----------------------------------------------------------------------------- evaluation
def run_loop(net, p, x, steps, dt, impose=None):
    x = x.copy()
    for _ in range(steps):
        x = x + dt * net(p, x)
        x[:, 3:] /= np.linalg.norm(x[:, 3:], axis=1, keepdims=True)
        if impose is not None:
            x[:, 0] = impose
    return x


def fig7(net, dt, rng_seed=12345, trials=100, steps=1000):
    rng = np.random.default_rng(rng_seed)
    p = sample_p(rng, trials)
    x0 = np.hstack([rng.uniform(-1, 1, (trials, 3)), random_unit(rng, trials)])
    x = run_loop(net, p, x0, steps, dt)
    a = stick_axis(p)
    rel = x[:, :3] - p[:, :3]
    tt = np.clip(np.sum(rel * a, 1), -0.5, 0.5)
    pe = np.linalg.norm(rel - tt[:, None] * a, axis=1) * 100  # cm
    d = x[:, 3:] / np.linalg.norm(x[:, 3:], axis=1, keepdims=True)
    da = np.sum(d * a, 1)
    oe = np.arccos(np.clip(np.abs(da), 0, 1)) / DEG
    tproj = np.sum(rel * a, 1)
    ok = np.all(np.isfinite(x), 1)
    pe[~ok] = 1e3
    oe[~ok] = 90
    return dict(pe=pe, oe=oe, sol=np.sign(da), t=tproj)


def fig7_summary(r):
    out = {}
    for name, m in (('plus', r['sol'] > 0), ('minus', r['sol'] <= 0)):
        out[name] = dict(n=int(m.sum()), pe_mean=float(r['pe'][m].mean()) if m.any() else np.nan,
                         pe_std=float(r['pe'][m].std()) if m.any() else np.nan,
                         oe_mean=float(r['oe'][m].mean()) if m.any() else np.nan,
                         oe_std=float(r['oe'][m].std()) if m.any() else np.nan)
    div = r['pe'] > 50.0  # diverged / lost trials (> 50 cm from the stick)
    out['n_div'] = int(div.sum())
    out['pe_mean_nodiv'] = float(r['pe'][~div].mean())
    out['oe_mean_nodiv'] = float(r['oe'][~div].mean())
    out['pe_median'] = float(np.median(r['pe']))
    out['oe_median'] = float(np.median(r['oe']))
    out['in1cm'] = float(np.mean(r['pe'] < 1.0))
    out['in1deg'] = float(np.mean(r['oe'] < 1.0))
    out['both1'] = float(np.mean((r['pe'] < 1.0) & (r['oe'] < 1.0)))
    return out


def fig9(net, dt, n_ramp=200, steps_per=30, settle=300):
    """p = 0, e_1 imposed: -0.5 -> 0.5 -> -0.5. Returns ramp values and d_1 traces."""
    p = np.zeros((1, 6))
    x = np.array([[-0.5, 0, 0, 1, 0, 0]], float)
    x = run_loop(net, p, x, settle, dt, impose=-0.5)
    d_start = float(x[0, 3])
    fw = np.linspace(-0.5, 0.5, n_ramp)
    bw = fw[::-1]
    d1f, d1b, pos_f, pos_b = [], [], [], []
    for v in fw:
        x[0, 0] = v
        x = run_loop(net, p, x, steps_per, dt, impose=v)
        d1f.append(x[0, 3]); pos_f.append(x[0, :3].copy())
    for v in bw:
        x[0, 0] = v
        x = run_loop(net, p, x, steps_per, dt, impose=v)
        d1b.append(x[0, 3]); pos_b.append(x[0, :3].copy())
    d1f, d1b = np.array(d1f), np.array(d1b)

    def first_switch(vals, trace, want_sign):
        # first ramp value where d_1 has the wanted sign (the other solution)
        idx = np.nonzero(np.sign(trace) == want_sign)[0]
        return float(vals[idx[0]]) if len(idx) else None

    def n_changes(trace):
        s = np.sign(trace)
        return int(np.sum(s[1:] != s[:-1]))

    sf = first_switch(fw, d1f, -1) if d_start > 0 else None
    # backward: the state should be on -x after the forward ramp
    sb = first_switch(bw, d1b, +1) if d1f[-1] < 0 else None
    # middle stability: forward ramp keeps d1>0 on |e1|<0.25, backward keeps d1<0 there
    midf = np.abs(fw) < 0.25
    stable_mid_f = bool(np.all(d1f[midf] > 0.5))
    stable_mid_b = bool(np.all(d1b[midf] < -0.5))
    # quality of the attractor: |d1| and off-axis position on the middle part
    pf = np.array(pos_f); pb = np.array(pos_b)
    off = float(max(np.abs(pf[:, 1:]).max(), np.abs(pb[:, 1:]).max()))
    return dict(d_start=d_start, switch_fwd=sf, switch_bwd=sb,
                width=(sf - sb) if (sf is not None and sb is not None) else None,
                changes_f=n_changes(d1f), changes_b=n_changes(d1b),
                stable_mid_f=stable_mid_f, stable_mid_b=stable_mid_b,
                min_abs_d1_mid=float(min(np.abs(d1f[midf]).min(), np.abs(d1b[midf]).min())),
                off_axis_max=off, fw=fw, d1f=d1f, bw=bw, d1b=d1b)


def end_check(net, dt, steps=1000):
    """p = 0, free dynamics (nothing imposed): start at e1 in {-0.45,-0.35,0.35,0.45} with the
    WRONG direction (d = -x at the left end, +x at the right end), slightly perturbed; report
    final d_1 and the final position along the stick (does the wrong grasp flip or drift?)."""
    rng = np.random.default_rng(7)
    e1 = np.array([-0.45, -0.35, 0.35, 0.45])
    dwrong = np.where(e1 < 0, -1.0, 1.0)
    x = np.zeros((4, 6))
    x[:, 0] = e1
    x[:, 3] = dwrong
    x[:, 3:] += rng.normal(0, 0.05, (4, 3))
    x[:, 3:] /= np.linalg.norm(x[:, 3:], axis=1, keepdims=True)
    xf = run_loop(net, np.zeros((4, 6)), x, steps, dt)
    return dict(e1=e1.tolist(), d1_final=xf[:, 3].round(3).tolist(), x_final=xf[:, 0].round(3).tolist())


# ----------------------------------------------------------------------------- one experiment
def build_and_eval(variant, seed, do_fig7=True, do_fig9=True, verbose=False):
    import time
    t0 = time.time()
    dt = variant.get('dt', 0.1)
    rng_data = np.random.default_rng(seed)
    D = make_d1(rng_data, variant.get('N', 1000))
    lo = np.hstack([D['p'].min(0), D['e'].min(0)])
    hi = np.hstack([D['p'].max(0), D['e'].max(0)])
    rng_sp = np.random.default_rng(seed + 100)
    Us, Qs, Ws = [], [], []
    for fam in variant['families']:
        U, Q, w = make_family(rng_sp, D, fam, dt)
        Us.append(U); Qs.append(Q); Ws.append(w)
    U = np.vstack(Us); Q = np.vstack(Qs); W = np.concatenate(Ws)
    net = ELM(np.random.default_rng(seed + 200), lo, hi, R=variant.get('R', 1000),
              w_scale=variant.get('w_scale', 0.2), w_scale_pos=variant.get('w_scale_pos'),
              w_scale_d=variant.get('w_scale_d'))
    wp = None if np.all(W[:, 1] == W[:, 0]) else W[:, 1]
    net.fit(U, Q, alpha=variant.get('alpha', 1e-6), weights=W[:, 0], weights_pos=wp)
    t1 = time.time()
    res = dict(rows=len(U), t_train=t1 - t0)
    if do_fig7:
        res['fig7'] = fig7_summary(fig7(net, dt))
    if do_fig9:
        res['fig9'] = fig9(net, dt, steps_per=variant.get('fig9_steps', 30))
        res['end'] = end_check(net, dt)
    res['t_total'] = time.time() - t0
    return res, net
