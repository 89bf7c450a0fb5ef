//! API tests of `state-prediction`.

// `vec![1..3]` is a list of unit blocks here, not a mistaken range.
#![allow(clippy::single_range_in_vec_init)]

use elm_core::ElmConfig;
use faer::{Mat, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use state_prediction::{
    Cascade, DynamicElm, GaussianFamily, PerturbationConfig, PerturbationSampler,
    PerturbationSpace, SequenceFamily, SpConfig, SpError, Variance, WideMixture, fit_scaling,
    synthesize, synthesize_families, train, train_families, train_with_sampler,
};

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn grid(n: usize, lo: f64, hi: f64) -> Mat<f64> {
    Mat::from_fn(n, 1, |i, _| lo + (hi - lo) * i as f64 / (n - 1) as f64)
}

fn bits_of(net: &DynamicElm) -> String {
    net.to_json().unwrap()
}

/// A sampler that returns a fixed perturbation per sequence, to check the formula.
struct Fixed(Vec<Vec<f64>>);

impl PerturbationSampler for Fixed {
    fn sample<R: Rng + ?Sized>(
        &self,
        _n: usize,
        s: usize,
        _p: &[f64],
        _x: &[f64],
        _rng: &mut R,
        nu: &mut [f64],
    ) {
        nu.copy_from_slice(&self.0[s]);
    }
}

// ---------------------------------------------------------------------------------------
// Synthesis.

#[test]
fn sequences_follow_sect_2_2() {
    let cfg = SpConfig {
        n_sequences: 2,
        n_steps: 5,
        ..SpConfig::paper()
    };
    let params = Mat::from_fn(3, 2, |i, j| (i * 10 + j) as f64);
    let states = Mat::from_fn(3, 2, |i, j| 0.5 * i as f64 - j as f64);
    let nus = vec![vec![0.4, -0.2], vec![-1.0, 2.0]];
    let data = synthesize(
        &cfg,
        params.as_ref(),
        states.as_ref(),
        &Fixed(nus.clone()),
        &mut rng(0),
    )
    .unwrap();
    assert_eq!(data.inputs.nrows(), 3 * 2 * 4);
    assert_eq!((data.inputs.ncols(), data.targets.ncols()), (4, 2));
    let decay = |k: usize| (1.0 - k as f64 / 5.0).powi(2);
    let mut row = 0;
    for n in 0..3 {
        for (s, nu) in nus.iter().enumerate() {
            for k in 1..5 {
                for j in 0..2 {
                    assert_eq!(data.inputs[(row, j)], params[(n, j)]);
                    let now = states[(n, j)] + decay(k) * nu[j];
                    let next = states[(n, j)] + decay(k + 1) * nu[j];
                    assert!(
                        (data.inputs[(row, 2 + j)] - now).abs() < 1e-15,
                        "n {n} s {s} k {k}"
                    );
                    assert!((data.targets[(row, j)] - (next - now)).abs() < 1e-15);
                }
                row += 1;
            }
        }
    }
    // The last target of every sequence lands exactly on x_n.
    let last = 3; // k = K - 1 of the first sequence of sample 0
    for j in 0..2 {
        let reached = data.inputs[(last, 2 + j)] + data.targets[(last, j)];
        assert!((reached - states[(0, j)]).abs() < 1e-15);
    }
}

#[test]
fn paper_synthesis_has_28000_rows_and_the_paper_spread() {
    let mut g = rng(1);
    let params = Mat::from_fn(1000, 6, |_, _| {
        rand::RngExt::random_range(&mut g, -1.0..1.0)
    });
    let states = Mat::from_fn(1000, 6, |_, _| {
        rand::RngExt::random_range(&mut g, -1.0..1.0)
    });
    let cfg = SpConfig::paper();
    let scaling = fit_scaling(params.as_ref(), states.as_ref()).unwrap();
    let sampler = state_prediction::GaussianPerturbation::from_config(
        &cfg.perturbation,
        7,
        &scaling.scale()[6..],
    )
    .unwrap();
    let data = synthesize(&cfg, params.as_ref(), states.as_ref(), &sampler, &mut g).unwrap();
    assert_eq!(data.inputs.nrows(), 28_000);
    // First row of each sequence: x + 0.64 nu, so (input - x) / 0.64 estimates nu.
    let mut sum_sq = 0.0;
    let mut count = 0.0;
    for n in 0..1000 {
        for s in 0..7 {
            let row = n * 28 + s * 4;
            for j in 0..6 {
                let nu = (data.inputs[(row, 6 + j)] - states[(n, j)]) / 0.64;
                sum_sq += nu * nu;
                count += 1.0;
            }
        }
    }
    let var = sum_sq / count;
    assert!((var - 0.001).abs() < 0.0001, "sample variance {var}");
}

#[test]
fn normalised_and_mixture_perturbations_scale_as_configured() {
    // State range [0, 10] -> scale factor 0.2: a normalised variance v becomes raw v / 0.04.
    let states = Mat::from_fn(400, 1, |i, _| 10.0 * i as f64 / 399.0);
    let params = Mat::<f64>::zeros(400, 0);
    let scaling = fit_scaling(params.as_ref(), states.as_ref()).unwrap();
    let pert = PerturbationConfig {
        variance: Variance::Isotropic(0.01),
        space: PerturbationSpace::Normalised,
        wide: Some(WideMixture {
            n_sequences: 2,
            variance: Variance::PerComponent(vec![1.0]),
        }),
    };
    let g = state_prediction::GaussianPerturbation::from_config(&pert, 7, scaling.scale()).unwrap();
    assert!((g.std_devs[0] - 0.1 / 0.2).abs() < 1e-12);
    assert!((g.wide_std_devs[0] - 1.0 / 0.2).abs() < 1e-12);
    assert_eq!(g.first_wide, 5);
}

// ---------------------------------------------------------------------------------------
// Sequence families and unit blocks.

/// A family with deterministic points `x^(k) = x_n + 0.1 (n + 1) (s + 1) k` (one rng draw per
/// sequence, to check the draw order).
struct Ramp {
    k: usize,
    s: usize,
    w: f64,
}

impl SequenceFamily for Ramp {
    fn n_sequences(&self) -> usize {
        self.s
    }
    fn n_steps(&self) -> usize {
        self.k
    }
    fn weight(&self) -> f64 {
        self.w
    }
    fn sequence(
        &self,
        n: usize,
        s: usize,
        _p: &[f64],
        x: &[f64],
        rng: &mut dyn rand::Rng,
        points: &mut [f64],
    ) {
        let _ = rng.next_u64();
        for (k, point) in points.chunks_exact_mut(x.len()).enumerate() {
            for (v, xi) in point.iter_mut().zip(x) {
                *v = xi + 0.1 * ((n + 1) * (s + 1) * (k + 1)) as f64;
            }
        }
    }
}

/// A family whose points are NaN.
struct Poison;

impl SequenceFamily for Poison {
    fn n_sequences(&self) -> usize {
        1
    }
    fn n_steps(&self) -> usize {
        3
    }
    fn weight(&self) -> f64 {
        1.0
    }
    fn sequence(
        &self,
        _n: usize,
        _s: usize,
        _p: &[f64],
        _x: &[f64],
        _rng: &mut dyn rand::Rng,
        points: &mut [f64],
    ) {
        points.fill(f64::NAN);
    }
}

fn gaussian(p: &Mat<f64>, x: &Mat<f64>, cfg: &SpConfig) -> state_prediction::GaussianPerturbation {
    let scaling = fit_scaling(p.as_ref(), x.as_ref()).unwrap();
    state_prediction::GaussianPerturbation::from_config(
        &cfg.perturbation,
        cfg.n_sequences,
        &scaling.scale()[p.ncols()..],
    )
    .unwrap()
}

#[test]
fn family_rows_follow_the_standard_rows_with_their_points_and_weight() {
    let p = Mat::from_fn(3, 1, |i, _| i as f64);
    let x = Mat::from_fn(3, 2, |i, j| 0.5 * i as f64 - j as f64);
    let cfg = SpConfig {
        n_sequences: 2,
        ..SpConfig::paper()
    };
    let sampler = gaussian(&p, &x, &cfg);
    let plain = synthesize(&cfg, p.as_ref(), x.as_ref(), &sampler, &mut rng(4)).unwrap();
    let ramp = Ramp { k: 4, s: 2, w: 0.3 };
    let empty = Ramp { k: 9, s: 0, w: 1.0 };
    let mut g = rng(4);
    let data = synthesize_families(
        &cfg,
        p.as_ref(),
        x.as_ref(),
        &sampler,
        &[&ramp, &empty],
        &mut g,
    )
    .unwrap();
    let standard = 3 * 2 * 4;
    assert_eq!(data.inputs.nrows(), standard + 3 * 2 * 3);
    assert_eq!(data.weights.len(), data.inputs.nrows());
    // The standard rows come first, unchanged (same draws), with weight 1.
    for r in 0..standard {
        for c in 0..3 {
            assert_eq!(
                data.inputs[(r, c)].to_bits(),
                plain.inputs[(r, c)].to_bits()
            );
        }
        for c in 0..2 {
            assert_eq!(
                data.targets[(r, c)].to_bits(),
                plain.targets[(r, c)].to_bits()
            );
        }
        assert_eq!(data.weights[r], 1.0);
    }
    assert!(plain.weights.iter().all(|w| *w == 1.0));
    // Then the family, by sample, sequence, step, with its weight.
    let mut row = standard;
    for n in 0..3 {
        for s in 0..2 {
            for k in 1..4 {
                let step = 0.1 * ((n + 1) * (s + 1)) as f64;
                for j in 0..2 {
                    let now = x[(n, j)] + step * k as f64;
                    let next = x[(n, j)] + step * (k + 1) as f64;
                    assert_eq!(data.inputs[(row, 0)], p[(n, 0)]);
                    assert!((data.inputs[(row, 1 + j)] - now).abs() < 1e-15);
                    assert!((data.targets[(row, j)] - (next - now)).abs() < 1e-15);
                }
                assert_eq!(data.weights[row], 0.3, "row {row}");
                row += 1;
            }
        }
    }
    // The family drew after the standard perturbations: 6 draws.
    let mut after = rng(4);
    synthesize(&cfg, p.as_ref(), x.as_ref(), &sampler, &mut after).unwrap();
    for _ in 0..6 {
        let _ = rand::Rng::next_u64(&mut after);
    }
    assert_eq!(rand::Rng::next_u64(&mut g), rand::Rng::next_u64(&mut after));
}

#[test]
fn without_families_training_keeps_its_bits() {
    let p = grid(120, -1.0, 1.0);
    let x = Mat::from_fn(120, 2, |i, j| toy_attractor(p[(i, 0)])[j]);
    let cfg = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(40));
    let a = train(&cfg, p.as_ref(), x.as_ref(), &mut rng(3)).unwrap();
    let b = train_families(&cfg, p.as_ref(), x.as_ref(), &[], &mut rng(3)).unwrap();
    assert_eq!(bits_of(&a), bits_of(&b));
    // A family of weight 0 adds rows that change nothing but the rounding of the sums.
    let zero = GaussianFamily {
        n_sequences: 2,
        n_steps: 6,
        weight: 0.0,
        variance: Variance::Isotropic(0.5),
        unit_blocks: Vec::new(),
    };
    let c = train_families(&cfg, p.as_ref(), x.as_ref(), &[&zero], &mut rng(3)).unwrap();
    let (wa, wc) = (a.elm().output_weights(), c.elm().output_weights());
    let scale = (0..wa.ncols())
        .map(|j| wa[(0, j)].abs().max(wa[(1, j)].abs()))
        .fold(0.0, f64::max);
    for i in 0..wa.nrows() {
        for j in 0..wa.ncols() {
            assert!((wa[(i, j)] - wc[(i, j)]).abs() < 1e-6 * scale, "({i}, {j})");
        }
    }
}

#[test]
fn gaussian_family_draws_its_own_spread_and_projects() {
    let n = 2000;
    let p = Mat::<f64>::zeros(n, 0);
    let x = Mat::from_fn(n, 3, |i, j| [0.1 * (i % 5) as f64, 1.0, 0.0][j]);
    let cfg = SpConfig {
        n_sequences: 1,
        ..SpConfig::paper()
    };
    let fam = GaussianFamily {
        n_sequences: 1,
        n_steps: 10,
        weight: 0.05,
        variance: Variance::PerComponent(vec![0.25, 0.04, 0.04]),
        unit_blocks: vec![1..3],
    };
    let data = synthesize_families(
        &cfg,
        p.as_ref(),
        x.as_ref(),
        &gaussian(&p, &x, &cfg),
        &[&fam],
        &mut rng(12),
    )
    .unwrap();
    let first = n * 4;
    assert_eq!(data.inputs.nrows(), first + n * 9);
    // First point of each family sequence: x_n + 0.81 nu; component 0 is not projected.
    let var = (0..n)
        .map(|s| ((data.inputs[(first + 9 * s, 0)] - x[(s, 0)]) / 0.81).powi(2))
        .sum::<f64>()
        / n as f64;
    assert!((var - 0.25).abs() < 0.025, "sample variance {var}");
    for r in first..data.inputs.nrows() {
        let norm = (data.inputs[(r, 1)].powi(2) + data.inputs[(r, 2)].powi(2)).sqrt();
        assert!((norm - 1.0).abs() < 1e-14, "row {r}: block norm {norm}");
        assert_eq!(data.weights[r], 0.05);
    }
}

#[test]
fn unit_blocks_project_every_standard_point_and_reach_the_net() {
    let p = grid(30, -1.0, 1.0);
    let x = Mat::from_fn(30, 3, |i, j| {
        let a = p[(i, 0)];
        [0.4 * a, a.cos(), a.sin()][j]
    });
    let cfg = SpConfig {
        n_sequences: 3,
        ..SpConfig::paper()
    }
    .with_perturbation(PerturbationConfig {
        variance: Variance::Isotropic(0.05),
        ..PerturbationConfig::paper()
    })
    .with_unit_block(1..3)
    .with_elm(ElmConfig::paper().with_n_hidden(40));
    let sampler = gaussian(&p, &x, &cfg);
    let data = synthesize(&cfg, p.as_ref(), x.as_ref(), &sampler, &mut rng(1)).unwrap();
    let block_norm = |v: [f64; 2]| (v[0] * v[0] + v[1] * v[1]).sqrt();
    for r in 0..data.inputs.nrows() {
        let now = [data.inputs[(r, 2)], data.inputs[(r, 3)]];
        let next = [now[0] + data.targets[(r, 1)], now[1] + data.targets[(r, 2)]];
        assert!((block_norm(now) - 1.0).abs() < 1e-14, "row {r}");
        assert!((block_norm(next) - 1.0).abs() < 1e-14, "row {r}");
    }
    // Without the block the same draws leave the sphere.
    let mut free = cfg.clone();
    free.unit_blocks.clear();
    let raw = synthesize(&free, p.as_ref(), x.as_ref(), &sampler, &mut rng(1)).unwrap();
    let off = (0..raw.inputs.nrows())
        .map(|r| (block_norm([raw.inputs[(r, 2)], raw.inputs[(r, 3)]]) - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(off > 1e-3, "max distance from the sphere {off}");
    // The trained net projects the same block, once, also if it is added again.
    let net = train(&cfg, p.as_ref(), x.as_ref(), &mut rng(1)).unwrap();
    assert_eq!(net.unit_blocks(), &[1..3]);
    let again = net.clone().with_unit_block(1..3).unwrap();
    assert_eq!(again, net);
}

/// Fraction of far starts (distance `radius` from the attractor, 8 directions, 6 parameters)
/// that end within 0.02 of the attractor, and the number of non-converged runs.
fn basin_fraction(net: &DynamicElm, radius: f64) -> (f64, usize) {
    let mut hits = 0;
    let mut total = 0;
    let mut stuck = 0;
    for &pv in &[-0.83, -0.5, -0.11, 0.27, 0.61, 0.9] {
        let target = toy_attractor(pv);
        for d in 0..8 {
            let a = std::f64::consts::TAU * (d as f64 + 0.5) / 8.0;
            let mut x = [target[0] + radius * a.cos(), target[1] + radius * a.sin()];
            let mut trial = net.trial(&[pv]);
            trial.set_state_bound(1e3);
            let report = trial.run(&mut x, 20_000, 1e-9);
            let err = ((x[0] - target[0]).powi(2) + (x[1] - target[1]).powi(2)).sqrt();
            stuck += usize::from(!report.converged);
            hits += usize::from(report.converged && err < 0.02);
            total += 1;
        }
    }
    (hits as f64 / total as f64, stuck)
}

#[test]
fn a_wide_family_with_a_small_weight_enlarges_the_basin() {
    // W_in ~ U(-1, 1): a more nonlinear layer whose field, away from the standard sequences
    // (std 0.03), does not lead back to the attractor. Three extra sequences per sample with
    // std 1, K = 10 and weight 0.05 teach the way back. Measured (seeds 5, 6): from distance
    // 1.0 the standard scheme reaches the attractor from 15-17% of the starts (the others
    // stop at spurious fixpoints), the widened one from 100%; from distance 0.05 both 100%.
    let p = grid(200, -1.0, 1.0);
    let x = Mat::from_fn(200, 2, |i, j| toy_attractor(p[(i, 0)])[j]);
    let cfg = SpConfig::paper().with_elm(ElmConfig::cor_lab(200));
    let wide = GaussianFamily {
        n_sequences: 3,
        n_steps: 10,
        weight: 0.05,
        variance: Variance::Isotropic(1.0),
        unit_blocks: Vec::new(),
    };
    for seed in [5, 6] {
        let standard = train(&cfg, p.as_ref(), x.as_ref(), &mut rng(seed)).unwrap();
        let widened =
            train_families(&cfg, p.as_ref(), x.as_ref(), &[&wide], &mut rng(seed)).unwrap();
        let (far_std, _) = basin_fraction(&standard, 1.0);
        let (far_wide, _) = basin_fraction(&widened, 1.0);
        let (near_std, _) = basin_fraction(&standard, 0.05);
        let (near_wide, _) = basin_fraction(&widened, 0.05);
        eprintln!(
            "seed {seed}: far {far_std:.2} -> {far_wide:.2}, near {near_std:.2} -> {near_wide:.2}"
        );
        assert!(
            far_std <= 0.5,
            "seed {seed}: standard far fraction {far_std}"
        );
        assert!(
            far_wide >= 0.95,
            "seed {seed}: widened far fraction {far_wide}"
        );
        assert!(
            near_std >= 0.95 && near_wide >= 0.95,
            "seed {seed}: near {near_std} {near_wide}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Dynamics on toy problems.

fn toy_attractor(p: f64) -> [f64; 2] {
    [0.5 * (2.0 * p).sin(), 0.3 * p]
}

fn toy_net(seed: u64) -> DynamicElm {
    let p = grid(200, -1.0, 1.0);
    let x = Mat::from_fn(200, 2, |i, j| toy_attractor(p[(i, 0)])[j]);
    let cfg = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(200));
    train(&cfg, p.as_ref(), x.as_ref(), &mut rng(seed)).unwrap()
}

#[test]
fn converges_from_perturbed_starts_to_the_right_fixpoint() {
    let net = toy_net(5);
    let mut g = rng(99);
    // Unseen parameters between the training grid points.
    for &p in &[-0.873, -0.31, 0.0025, 0.444, 0.91] {
        let target = toy_attractor(p);
        for _ in 0..4 {
            let mut x = [
                target[0] + rand::RngExt::random_range(&mut g, -0.05..0.05),
                target[1] + rand::RngExt::random_range(&mut g, -0.05..0.05),
            ];
            let report = net.run(&[p], &mut x, 10_000, 1e-10);
            assert!(report.converged, "p {p}: {report:?}");
            let err = ((x[0] - target[0]).powi(2) + (x[1] - target[1]).powi(2)).sqrt();
            assert!(
                err < 5e-3,
                "p {p}: ended at {x:?}, attractor {target:?} (error {err})"
            );
        }
    }
}

#[test]
fn two_attractors_the_start_picks_the_basin() {
    // For every p both x = +0.5 and x = -0.5 are training samples.
    let n = 100;
    let p = Mat::from_fn(2 * n, 1, |i, _| {
        -1.0 + 2.0 * (i / 2) as f64 / (n - 1) as f64
    });
    let x = Mat::from_fn(2 * n, 1, |i, _| if i % 2 == 0 { 0.5 } else { -0.5 });
    // Perturbations wide enough to cover the space between the attractors (std 0.2).
    let cfg = SpConfig::paper()
        .with_elm(ElmConfig::paper().with_n_hidden(150))
        .with_perturbation(PerturbationConfig {
            variance: Variance::Isotropic(0.04),
            ..PerturbationConfig::paper()
        });
    let net = train(&cfg, p.as_ref(), x.as_ref(), &mut rng(8)).unwrap();
    for &pv in &[-0.77, 0.0, 0.52] {
        for &(start, want) in &[(0.25, 0.5), (0.8, 0.5), (-0.25, -0.5), (-0.8, -0.5)] {
            let mut s = [start];
            let report = net.run(&[pv], &mut s, 20_000, 1e-10);
            assert!(report.converged, "p {pv}, start {start}: {report:?}");
            assert!(
                (s[0] - want).abs() < 0.02,
                "p {pv}, start {start}: ended at {}",
                s[0]
            );
        }
    }
}

#[test]
fn trial_step_equals_plain_step_bitwise() {
    let net = toy_net(6);
    let mut scratch = net.scratch();
    let mut a = [0.1, -0.2];
    let mut b = a;
    let mut trial = net.trial(&[0.3]);
    for _ in 0..50 {
        net.step(&[0.3], &mut a, &mut scratch);
        trial.step(&mut b);
        assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
    }
}

#[test]
fn projection_keeps_unit_blocks_and_imposed_components_stay() {
    // State (position, 2-d direction); the direction is a unit vector.
    let p = grid(50, -1.0, 1.0);
    let x = Mat::from_fn(50, 3, |i, j| {
        let a = p[(i, 0)];
        [0.4 * a, a.cos(), a.sin()][j]
    });
    let cfg = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(100));
    let net = train(&cfg, p.as_ref(), x.as_ref(), &mut rng(2))
        .unwrap()
        .with_unit_block(1..3)
        .unwrap();
    let mut trial = net.trial(&[0.2]);
    trial.impose(0, -0.123);
    let mut s = [0.0, 0.7, 0.1];
    let report = trial.run(&mut s, 3_000, 1e-12);
    assert_eq!(s[0], -0.123);
    assert!((s[1] * s[1] + s[2] * s[2] - 1.0).abs() < 1e-14);
    assert!(report.steps > 0);
    // Released, the component moves towards its attractor 0.4 p = 0.08.
    trial.release(0);
    trial.run(&mut s, 3_000, 1e-12);
    assert!((s[0] - 0.08).abs() < 0.01, "released position {}", s[0]);
}

#[test]
fn run_reports_max_steps_without_convergence() {
    let net = toy_net(5);
    let mut x = [0.3, 0.3];
    let r = net.run(&[0.0], &mut x, 3, 0.0);
    assert_eq!((r.steps, r.converged), (3, false));
    assert!(r.final_step_norm > 0.0 && r.final_step_norm.is_finite());
    let r0 = net.run(&[0.0], &mut x, 0, 1.0);
    assert_eq!((r0.steps, r0.converged), (0, false));
    assert!(r0.final_step_norm.is_infinite());
}

/// A dynamic ELM with 1 parameter and 1 state whose output is `sum_j w h_j`, R = 4: a
/// constant-sign drift (runaway) for moderate `w`, an overflow to infinity for huge `w`.
fn drifting_net(w: f64) -> DynamicElm {
    let hidden = elm_core::HiddenLayer::from_parts(
        vec![0.1; 8],
        vec![1.0; 4],
        vec![0.0; 4],
        elm_core::InputScaling::identity(2),
    )
    .unwrap();
    let w_out = Mat::from_fn(4, 1, |_, _| w);
    let elm = elm_core::Elm::from_parts(hidden, w_out.as_ref()).unwrap();
    DynamicElm::new(elm, 1, 0.1).unwrap()
}

#[test]
fn runaway_and_non_finite_states_are_reported_as_diverged() {
    // (name, net, start, state bound, expected steps, expected final state finite)
    type Case = (&'static str, DynamicElm, f64, f64, usize, bool);
    let cases: Vec<Case> = vec![
        // h ~ 0.5, y ~ 2 w, dx ~ 0.2 w per step: |x| > 10 after about 50 steps for w = 1.
        (
            "runaway past the bound",
            drifting_net(1.0),
            0.0,
            10.0,
            0,
            true,
        ),
        (
            "overflow to infinity",
            drifting_net(1e308),
            0.0,
            f64::INFINITY,
            1,
            false,
        ),
        (
            "NaN start",
            drifting_net(1.0),
            f64::NAN,
            f64::INFINITY,
            0,
            false,
        ),
        (
            "start beyond the bound",
            drifting_net(1.0),
            20.0,
            10.0,
            0,
            true,
        ),
    ];
    for (name, net, start, bound, steps, finite) in cases {
        let mut trial = net.trial(&[0.0]);
        trial.set_state_bound(bound);
        let mut x = [start];
        let report = trial.run(&mut x, 10_000, 1e-12);
        assert!(report.diverged && !report.converged, "{name}: {report:?}");
        if name.starts_with("runaway") {
            assert!((40..70).contains(&report.steps), "{name}: {report:?}");
            assert!(
                x[0].abs() > 10.0 && x[0].abs() < 11.0,
                "{name}: x = {}",
                x[0]
            );
        } else {
            assert_eq!(report.steps, steps, "{name}: {report:?}");
        }
        assert_eq!(x[0].is_finite(), finite, "{name}: x = {}", x[0]);
        assert!(trial.is_diverged(&x), "{name}");
    }
    // Without a bound the runaway is finite: it runs to max_steps, not diverged.
    let net = drifting_net(1.0);
    let mut x = [0.0];
    let report = net.run(&[0.0], &mut x, 500, 1e-12);
    assert_eq!(
        (report.steps, report.converged, report.diverged),
        (500, false, false)
    );
    // A converging net is not diverged.
    let mut y = [0.3, 0.3];
    let report = toy_net(5).run(&[0.0], &mut y, 10_000, 1e-10);
    assert!(report.converged && !report.diverged, "{report:?}");
    // The cascade reports it too.
    let (first, second) = (drifting_net(1e308), drifting_net(1.0));
    let mut cascade = Cascade::new(&first, &second, &[0.0], state_prediction::Identity).unwrap();
    let (mut e, mut q) = ([0.0], [0.0]);
    let report = cascade.run(&mut e, &mut q, 100, 1e-12);
    assert!(
        report.diverged && !report.converged && report.steps == 1,
        "{report:?}"
    );
}

#[test]
fn a_state_box_holds_a_runaway_state_and_rejects_bad_bounds() {
    // The drifting net moves x by about +0.2 per step: with the box [-1, 0.5] it stops at 0.5
    // and then converges (the clamped state no longer changes).
    let net = drifting_net(1.0);
    let mut trial = net.trial(&[0.0]);
    trial.set_state_box(&[-1.0], &[0.5]).unwrap();
    let mut x = [0.0];
    let report = trial.run(&mut x, 10_000, 1e-12);
    assert_eq!(x[0], 0.5);
    assert!(report.converged && !report.diverged, "{report:?}");
    // Imposed components win over the box.
    trial.impose(0, 3.0);
    trial.step(&mut x);
    assert_eq!(x[0], 3.0);
    // Bad boxes are typed errors and leave the old box in place.
    for (lower, upper) in [
        (vec![0.0, 0.0], vec![1.0, 1.0]),
        (vec![1.0], vec![0.0]),
        (vec![f64::NAN], vec![0.0]),
    ] {
        assert!(
            trial.set_state_box(&lower, &upper).is_err(),
            "{lower:?} {upper:?}"
        );
    }
    assert_eq!(trial.state_box(), Some((&[-1.0][..], &[0.5][..])));
    // Infinite bounds leave a side open: the same bits as no box.
    let mut open = net.trial(&[0.0]);
    open.set_state_box(&[f64::NEG_INFINITY], &[f64::INFINITY])
        .unwrap();
    let mut a = [0.1];
    for _ in 0..20 {
        open.step(&mut a);
    }
    let mut c = [0.1];
    let mut plain = net.trial(&[0.0]);
    for _ in 0..20 {
        plain.step(&mut c);
    }
    assert_eq!(a[0].to_bits(), c[0].to_bits());
}

// ---------------------------------------------------------------------------------------
// Cascade (Eq. 7-8).

#[test]
fn cascade_uses_the_first_state_at_time_k_and_converges() {
    // First net: e*(p) = 0.5 p. Second net: parameter e, state q, q*(e) = -e + 0.2.
    let p = grid(101, -1.0, 1.0);
    let e = Mat::from_fn(101, 1, |i, _| 0.5 * p[(i, 0)]);
    let e2 = grid(101, -0.6, 0.6);
    let q = Mat::from_fn(101, 1, |i, _| -e2[(i, 0)] + 0.2);
    let cfg = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(120));
    let first = train(&cfg, p.as_ref(), e.as_ref(), &mut rng(1)).unwrap();
    let second = train(&cfg, e2.as_ref(), q.as_ref(), &mut rng(2)).unwrap();

    // One cascade step equals: map e^k, step the first, step the second with e^k.
    let mut cascade = Cascade::new(&first, &second, &[0.4], state_prediction::Identity).unwrap();
    let (mut ce, mut cq) = ([0.1], [0.5]);
    let (mut me, mut mq) = (ce, cq);
    let mut s1 = first.scratch();
    let mut s2 = second.scratch();
    for _ in 0..20 {
        cascade.step(&mut ce, &mut cq);
        let e_k = me;
        first.step(&[0.4], &mut me, &mut s1);
        second.step(&e_k, &mut mq, &mut s2);
        assert_eq!(ce[0].to_bits(), me[0].to_bits());
        assert_eq!(cq[0].to_bits(), mq[0].to_bits());
    }

    // With a mapping closure (here: the identity written out) the cascade converges.
    let map = |e: &[f64], out: &mut [f64]| out.copy_from_slice(e);
    let mut cascade = Cascade::new(&first, &second, &[0.4], map).unwrap();
    let (mut e0, mut q0) = ([0.15], [0.1]);
    let report = cascade.run(&mut e0, &mut q0, 20_000, 1e-10);
    assert!(report.converged, "{report:?}");
    assert!((e0[0] - 0.2).abs() < 5e-3, "e = {}", e0[0]);
    assert!((q0[0] - 0.0).abs() < 1e-2, "q = {}", q0[0]);
}

// ---------------------------------------------------------------------------------------
// Determinism and persistence.

#[test]
fn same_seed_same_bits_on_one_and_two_threads() {
    let p = grid(300, -1.0, 1.0);
    let x = Mat::from_fn(300, 2, |i, j| toy_attractor(p[(i, 0)])[j]);
    let cfg = SpConfig::paper().with_elm(
        ElmConfig::paper()
            .with_n_hidden(80)
            .with_bip(Some(elm_core::BipConfig::neumann_steil())),
    );
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| train(&cfg, p.as_ref(), x.as_ref(), &mut rng(4)).unwrap())
    };
    assert_eq!(bits_of(&on(1)), bits_of(&on(2)));
    // With a weighted family (more than one block of rows of each kind) too.
    let wide = GaussianFamily {
        n_sequences: 3,
        n_steps: 10,
        weight: 0.05,
        variance: Variance::Isotropic(0.3),
        unit_blocks: Vec::new(),
    };
    let with_family = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                train_families(&cfg, p.as_ref(), x.as_ref(), &[&wide], &mut rng(4)).unwrap()
            })
    };
    let one = with_family(1);
    assert_eq!(bits_of(&one), bits_of(&with_family(2)));
    assert_ne!(
        bits_of(&one),
        bits_of(&on(1)),
        "the family changes the model"
    );
}

#[test]
fn train_equals_explicit_pipeline() {
    let p = grid(120, -1.0, 1.0);
    let x = Mat::from_fn(120, 2, |i, j| toy_attractor(p[(i, 0)])[j]);
    let cfg = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(40));
    let a = train(&cfg, p.as_ref(), x.as_ref(), &mut rng(3)).unwrap();
    let scaling = fit_scaling(p.as_ref(), x.as_ref()).unwrap();
    let sampler = state_prediction::GaussianPerturbation::from_config(
        &cfg.perturbation,
        cfg.n_sequences,
        &scaling.scale()[1..],
    )
    .unwrap();
    let b =
        train_with_sampler(&cfg, p.as_ref(), x.as_ref(), scaling, &sampler, &mut rng(3)).unwrap();
    assert_eq!(a, b);
}

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("state-prediction-it-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn save_load_round_trip() {
    let net = toy_net(7).with_unit_block(0..2).unwrap();
    let path = temp_path("dyn.json");
    net.save(&path).unwrap();
    let back = DynamicElm::load(&path).unwrap();
    assert_eq!(net, back);
    let (mut a, mut b) = ([0.2, 0.1], [0.2, 0.1]);
    net.run(&[0.1], &mut a, 100, 0.0);
    back.run(&[0.1], &mut b, 100, 0.0);
    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
}

#[test]
fn config_serde_round_trip() {
    let cfg = SpConfig::paper().with_perturbation(PerturbationConfig {
        variance: Variance::PerComponent(vec![0.001, 0.002]),
        space: PerturbationSpace::Normalised,
        wide: Some(WideMixture {
            n_sequences: 3,
            variance: Variance::Isotropic(2.0),
        }),
    });
    let json = serde_json::to_string(&cfg).unwrap();
    assert_eq!(serde_json::from_str::<SpConfig>(&json).unwrap(), cfg);
    assert!(serde_json::from_str::<SpConfig>(r#"{"n_sequence": 3}"#).is_err());
    // Unit blocks: not written when empty (old files stay as they were), round trip else.
    assert!(!json.contains("unit_blocks"));
    let blocks = cfg.clone().with_unit_block(3..6);
    let json = serde_json::to_string(&blocks).unwrap();
    assert!(
        json.contains(r#""unit_blocks":[{"start":3,"end":6}]"#),
        "{json}"
    );
    assert_eq!(serde_json::from_str::<SpConfig>(&json).unwrap(), blocks);
    // The Gaussian family is a serde record too.
    let fam = GaussianFamily {
        n_sequences: 3,
        n_steps: 10,
        weight: 0.05,
        variance: Variance::Isotropic(1.0),
        unit_blocks: vec![3..6],
    };
    let json = serde_json::to_string(&fam).unwrap();
    assert_eq!(serde_json::from_str::<GaussianFamily>(&json).unwrap(), fam);
}

// ---------------------------------------------------------------------------------------
// Errors.

#[test]
fn bad_inputs_give_typed_errors() {
    let p = grid(20, -1.0, 1.0);
    let x = Mat::from_fn(20, 2, |i, _| p[(i, 0)]);
    let small = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(10));
    let fit = |cfg: &SpConfig, p: MatRef<'_, f64>, x: MatRef<'_, f64>| {
        train(cfg, p, x, &mut rng(0)).unwrap_err()
    };
    let mut x_nan = x.clone();
    x_nan[(4, 1)] = f64::NAN;
    let json = toy_net(1).to_json().unwrap();
    let fam_err = |f: &dyn SequenceFamily| {
        train_families(&small, p.as_ref(), x.as_ref(), &[f], &mut rng(0)).unwrap_err()
    };
    type Case = (&'static str, SpError, fn(&SpError) -> bool);
    let cases: Vec<Case> = vec![
        (
            "K = 1",
            fit(
                &SpConfig {
                    n_steps: 1,
                    ..small.clone()
                },
                p.as_ref(),
                x.as_ref(),
            ),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "n_steps",
                        ..
                    }
                )
            },
        ),
        (
            "S = 0",
            fit(
                &SpConfig {
                    n_sequences: 0,
                    ..small.clone()
                },
                p.as_ref(),
                x.as_ref(),
            ),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "n_sequences",
                        ..
                    }
                )
            },
        ),
        (
            "dt = 0",
            fit(&small.clone().with_dt(0.0), p.as_ref(), x.as_ref()),
            |e| matches!(e, SpError::InvalidConfig { field: "dt", .. }),
        ),
        (
            "negative variance",
            fit(
                &small.clone().with_perturbation(PerturbationConfig {
                    variance: Variance::Isotropic(-1.0),
                    ..PerturbationConfig::paper()
                }),
                p.as_ref(),
                x.as_ref(),
            ),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "perturbation.variance",
                        ..
                    }
                )
            },
        ),
        (
            "too many wide sequences",
            fit(
                &small.clone().with_perturbation(PerturbationConfig {
                    wide: Some(WideMixture {
                        n_sequences: 8,
                        variance: Variance::Isotropic(1.0),
                    }),
                    ..PerturbationConfig::paper()
                }),
                p.as_ref(),
                x.as_ref(),
            ),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "perturbation.wide.n_sequences",
                        ..
                    }
                )
            },
        ),
        (
            "per-component variance of the wrong length",
            fit(
                &small.clone().with_perturbation(PerturbationConfig {
                    variance: Variance::PerComponent(vec![0.1; 3]),
                    ..PerturbationConfig::paper()
                }),
                p.as_ref(),
                x.as_ref(),
            ),
            |e| {
                matches!(
                    e,
                    SpError::DimensionMismatch {
                        expected: 2,
                        found: 3,
                        ..
                    }
                )
            },
        ),
        (
            "row mismatch",
            fit(&small, p.as_ref().subrows(0, 19), x.as_ref()),
            |e| {
                matches!(
                    e,
                    SpError::DimensionMismatch {
                        expected: 20,
                        found: 19,
                        ..
                    }
                )
            },
        ),
        ("NaN state", fit(&small, p.as_ref(), x_nan.as_ref()), |e| {
            matches!(
                e,
                SpError::Elm(elm_core::ElmError::NonFinite { row: 4, col: 2, .. })
            )
        }),
        (
            "empty",
            fit(&small, p.as_ref().subrows(0, 0), x.as_ref().subrows(0, 0)),
            |e| matches!(e, SpError::Elm(elm_core::ElmError::EmptyTrainingSet)),
        ),
        (
            "family with K = 1",
            fam_err(&Ramp { k: 1, s: 1, w: 1.0 }),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "families.n_steps",
                        ..
                    }
                )
            },
        ),
        (
            "family with a negative weight",
            fam_err(&Ramp {
                k: 3,
                s: 1,
                w: -0.1,
            }),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "families.weight",
                        ..
                    }
                )
            },
        ),
        (
            "family with a NaN weight",
            fam_err(&Ramp {
                k: 3,
                s: 1,
                w: f64::NAN,
            }),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "families.weight",
                        ..
                    }
                )
            },
        ),
        (
            "Gaussian family variances of the wrong length",
            fam_err(&GaussianFamily {
                n_sequences: 1,
                n_steps: 4,
                weight: 1.0,
                variance: Variance::PerComponent(vec![1.0; 5]),
                unit_blocks: Vec::new(),
            }),
            |e| {
                matches!(
                    e,
                    SpError::DimensionMismatch {
                        expected: 2,
                        found: 5,
                        ..
                    }
                )
            },
        ),
        (
            "Gaussian family unit block outside the state",
            fam_err(&GaussianFamily {
                n_sequences: 1,
                n_steps: 4,
                weight: 1.0,
                variance: Variance::Isotropic(1.0),
                unit_blocks: vec![1..3],
            }),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "unit_blocks",
                        ..
                    }
                )
            },
        ),
        (
            "config unit block outside the state",
            fit(&small.clone().with_unit_block(0..3), p.as_ref(), x.as_ref()),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "unit_blocks",
                        ..
                    }
                )
            },
        ),
        (
            "empty config unit block",
            fit(&small.clone().with_unit_block(1..1), p.as_ref(), x.as_ref()),
            |e| {
                matches!(
                    e,
                    SpError::InvalidConfig {
                        field: "unit_blocks",
                        ..
                    }
                )
            },
        ),
        (
            "NaN in a family's points",
            fam_err(&Poison),
            // 20 samples x 28 standard rows come first; the first family row has NaN inputs.
            |e| {
                matches!(
                    e,
                    SpError::Elm(elm_core::ElmError::NonFinite {
                        what: "inputs",
                        row: 560,
                        col: 1
                    })
                )
            },
        ),
        (
            "wrong version",
            DynamicElm::from_json(&json.replacen("\"version\":1", "\"version\":7", 1)).unwrap_err(),
            |e| {
                matches!(
                    e,
                    SpError::UnsupportedVersion {
                        found: 7,
                        supported: 1
                    }
                )
            },
        ),
        (
            "corrupt",
            DynamicElm::from_json("{\"format\": ").unwrap_err(),
            |e| matches!(e, SpError::ModelFormat { .. }),
        ),
        (
            "missing file",
            DynamicElm::load(&temp_path("nope.json")).unwrap_err(),
            |e| matches!(e, SpError::Io { .. }),
        ),
    ];
    for (name, err, ok) in cases {
        assert!(ok(&err), "{name}: got {err:?}");
    }
}

// ---------------------------------------------------------------------------------------
// Laws.

mod laws {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 32, ..ProptestConfig::default() })]

        /// Within a sequence the K - 1 targets telescope: the input of step k plus the
        /// targets of steps k..K-1 is the attractor x_n, for any perturbation and any K.
        #[test]
        fn sequence_targets_telescope_onto_the_sample(
            k_max in 2usize..9,
            nu in proptest::collection::vec(-3.0f64..3.0, 2),
            x0 in proptest::collection::vec(-5.0f64..5.0, 2),
        ) {
            let cfg = SpConfig { n_sequences: 1, n_steps: k_max, ..SpConfig::paper() };
            let params = Mat::<f64>::zeros(1, 1);
            let states = Mat::from_fn(1, 2, |_, j| x0[j]);
            let data = synthesize(
                &cfg, params.as_ref(), states.as_ref(), &Fixed(vec![nu.clone()]), &mut rng(0),
            ).unwrap();
            prop_assert_eq!(data.inputs.nrows(), k_max - 1);
            for start in 0..k_max - 1 {
                for (j, want) in x0.iter().enumerate() {
                    let mut v = data.inputs[(start, 1 + j)];
                    for k in start..k_max - 1 {
                        v += data.targets[(k, j)];
                    }
                    prop_assert!((v - want).abs() < 1e-12, "start {} comp {}: {}", start, j, v);
                }
            }
        }

        /// After any step the unit block has norm 1 and imposed components hold their value.
        #[test]
        fn projection_and_imposition_hold_after_every_step(
            x0 in proptest::collection::vec(-2.0f64..2.0, 3),
            value in -1.0f64..1.0,
            p in -1.0f64..1.0,
            steps in 1usize..20,
        ) {
            prop_assume!(x0[1].abs() + x0[2].abs() > 1e-3);
            let net = projection_net();
            let mut trial = net.trial(&[p]);
            trial.impose(0, value);
            let mut x = [x0[0], x0[1], x0[2]];
            for _ in 0..steps {
                trial.step(&mut x);
                prop_assert_eq!(x[0], value);
                prop_assert!((x[1] * x[1] + x[2] * x[2] - 1.0).abs() < 1e-14);
            }
        }
    }

    fn projection_net() -> DynamicElm {
        static NET: std::sync::OnceLock<DynamicElm> = std::sync::OnceLock::new();
        NET.get_or_init(|| {
            let p = grid(40, -1.0, 1.0);
            let x = Mat::from_fn(40, 3, |i, j| {
                let a = p[(i, 0)];
                [0.4 * a, a.cos(), a.sin()][j]
            });
            let cfg = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(30));
            train(&cfg, p.as_ref(), x.as_ref(), &mut rng(2))
                .unwrap()
                .with_unit_block(1..3)
                .unwrap()
        })
        .clone()
    }
}

#[test]
fn family_weight_settings_equal_separate_trainings_and_do_not_depend_on_each_other() {
    let p = grid(120, -1.0, 1.0);
    let x = Mat::from_fn(120, 2, |i, j| toy_attractor(p[(i, 0)])[j]);
    let cfg = SpConfig::paper().with_elm(ElmConfig::cor_lab(80));
    let family = |weight| GaussianFamily {
        n_sequences: 2,
        n_steps: 8,
        weight,
        variance: Variance::Isotropic(0.5),
        unit_blocks: Vec::new(),
    };
    let (w1, w2) = (family(1.0), family(1.0));
    let fams: [&dyn SequenceFamily; 2] = [&w1, &w2];
    let settings = [vec![0.05, 0.0], vec![0.2, 0.01], vec![0.0, 0.0]];
    let nets = state_prediction::train_family_weights(
        &cfg,
        p.as_ref(),
        x.as_ref(),
        &fams,
        &settings,
        &mut rng(9),
    )
    .unwrap();
    assert_eq!(nets.len(), 3);
    for (net, w) in nets.iter().zip(&settings) {
        // The same weights trained in one pass over weighted rows: equal up to rounding.
        let (a, b) = (family(w[0]), family(w[1]));
        let direct = train_families(&cfg, p.as_ref(), x.as_ref(), &[&a, &b], &mut rng(9)).unwrap();
        // Compared is the function the nets compute, not W_out: the ridge system is
        // ill-conditioned (alpha 1e-6, 80 neurons), so rounding-level differences in the sums move
        // W_out along near-null directions that change no prediction.
        let (mut s1, mut s2) = ([0.3, -0.2], [0.3, -0.2]);
        net.run(&[0.4], &mut s1, 500, 0.0);
        direct.run(&[0.4], &mut s2, 500, 0.0);
        eprintln!(
            "setting {w:?}: end states differ by {:e}",
            (s1[0] - s2[0]).abs().max((s1[1] - s2[1]).abs())
        );
        assert!((s1[0] - s2[0]).abs() < 1e-9 && (s1[1] - s2[1]).abs() < 1e-9);
    }
    // A setting's net does not depend on the others trained beside it.
    let alone = state_prediction::train_family_weights(
        &cfg,
        p.as_ref(),
        x.as_ref(),
        &fams,
        &settings[1..2],
        &mut rng(9),
    )
    .unwrap();
    assert_eq!(bits_of(&alone[0]), bits_of(&nets[1]));
    // A setting with the wrong length or a bad weight is an error naming the field.
    for bad in [vec![0.1], vec![0.1, f64::NAN], vec![-1.0, 0.0]] {
        let err = state_prediction::train_family_weights(
            &cfg,
            p.as_ref(),
            x.as_ref(),
            &fams,
            &[bad],
            &mut rng(9),
        )
        .unwrap_err();
        assert!(err.to_string().contains("family_weights"), "{err}");
    }
}

// ---------------------------------------------------------------------------------------
// Approach sequences (from given start states).

#[test]
fn approach_sequences_run_from_the_start_to_the_sample() {
    let fam = state_prediction::ApproachFamily {
        starts: vec![vec![2.0, -1.0], vec![-3.0, 0.5]],
        n_sequences: 4,
        n_steps: 5,
        weight: 0.1,
        variance: state_prediction::Variance::Isotropic(0.0),
        unit_blocks: vec![],
    };
    SequenceFamily::validate(&fam, 1, 2).unwrap();
    let x = [0.25, 0.5];
    let mut points = vec![0.0; 5 * 2];
    let mut r = rng(4);
    for _ in 0..8 {
        SequenceFamily::sequence(&fam, 0, 0, &[0.0], &x, &mut r, &mut points);
        // x^(k) = x_n + (1 - k/K)^2 (x_0 - x_n): the start is recovered from the first point.
        let c1 = (1.0 - 1.0 / 5.0_f64).powi(2);
        let start: Vec<f64> = (0..2).map(|i| x[i] + (points[i] - x[i]) / c1).collect();
        assert!(
            fam.starts
                .iter()
                .any(|s| s.iter().zip(&start).all(|(a, b)| (a - b).abs() < 1e-12)),
            "{start:?}"
        );
        for k in 1..=5 {
            let c = (1.0 - k as f64 / 5.0).powi(2);
            for i in 0..2 {
                let want = x[i] + c * (start[i] - x[i]);
                assert!((points[(k - 1) * 2 + i] - want).abs() < 1e-12);
            }
        }
        assert_eq!(&points[8..], &x[..], "the last point is the sample");
    }
    // Bad families are typed errors.
    let mut bad = fam.clone();
    bad.starts = vec![vec![0.0; 3]];
    assert!(SequenceFamily::validate(&bad, 1, 2).is_err());
    bad.starts = vec![];
    assert!(SequenceFamily::validate(&bad, 1, 2).is_err());
    bad.starts = vec![vec![f64::NAN, 0.0]];
    assert!(SequenceFamily::validate(&bad, 1, 2).is_err());
    bad.starts = vec![vec![0.0, 0.0]];
    bad.unit_blocks = vec![1..3];
    assert!(SequenceFamily::validate(&bad, 1, 2).is_err());
}

// ---------------------------------------------------------------------------------------
// Committees.

/// A net on a 2-D state trained on points of the unit circle (the state a unit block, or not).
fn circle_net(seed: u64, hidden: usize, unit: bool) -> DynamicElm {
    let mut cfg = SpConfig::paper().with_dt(1.0);
    if unit {
        cfg = cfg.with_unit_block(0..2);
    }
    cfg.elm = cfg.elm.with_n_hidden(hidden);
    let n = 40;
    let p = grid(n, -1.0, 1.0);
    let x = Mat::from_fn(n, 2, |i, j| {
        let a = 3.0 * p[(i, 0)];
        if j == 0 { a.cos() } else { a.sin() }
    });
    train(&cfg, p.as_ref(), x.as_ref(), &mut rng(seed)).unwrap()
}

#[test]
fn a_committee_of_one_steps_as_its_net_and_of_several_by_the_mean_velocity() {
    use state_prediction::Committee;
    let p = [0.3];
    let x0 = [0.6, -0.8];
    // One net: the same bits as its own trial, step by step, imposed components included.
    let a = circle_net(1, 30, true);
    let one = Committee::new(vec![a.clone()]).unwrap();
    let (mut t1, mut t) = (one.trial(&p), a.trial(&p));
    t1.impose(1, 0.25);
    t.impose(1, 0.25);
    let (mut x1, mut x) = (x0, x0);
    for _ in 0..50 {
        assert_eq!(t1.step(&mut x1).to_bits(), t.step(&mut x).to_bits());
        assert_eq!(x1.map(f64::to_bits), x.map(f64::to_bits));
    }
    // Three nets (of different R, no unit block): x + dt times the mean of their velocities,
    // where each net's own step from x0 is x0 + dt y (dt = 1).
    let raw: Vec<DynamicElm> = [(1, 30), (2, 30), (3, 25)]
        .map(|(seed, r)| circle_net(seed, r, false))
        .into();
    let three = Committee::new(raw.clone()).unwrap();
    assert_eq!(
        (three.n_params(), three.n_state(), three.nets().len()),
        (1, 2, 3)
    );
    let mut x = x0;
    three.trial(&p).step(&mut x);
    let mut expected = [0.0; 2];
    for net in &raw {
        let mut y = x0;
        net.trial(&p).step(&mut y);
        for k in 0..2 {
            expected[k] += y[k] / 3.0;
        }
    }
    assert!((x[0] - expected[0]).abs() < 1e-12 && (x[1] - expected[1]).abs() < 1e-12);
    // New parameters reach every net: the same bits as a trial begun with them.
    let mut moved = three.trial(&[-0.5]);
    moved.set_params(&p);
    let (mut y, mut z) = (x0, x0);
    moved.step(&mut y);
    three.trial(&p).step(&mut z);
    assert_eq!(y.map(f64::to_bits), z.map(f64::to_bits));
    assert_eq!((moved.committee_size(), t.committee_size()), (3, 1));
    // A committee is a `Dynamics`: it runs in a cascade like one net.
    let one_net = Committee::from(a.clone());
    let mut cascade =
        state_prediction::Cascade::new(&one_net, &three, &p, |e: &[f64], q: &mut [f64]| {
            q[0] = e[0];
        })
        .unwrap();
    let (mut e, mut q) = (x0, x0);
    let report = cascade.run(&mut e, &mut q, 20, 0.0);
    assert_eq!(report.steps, 20);
    assert!(e.iter().chain(&q).all(|v| v.is_finite()));
    // With unit blocks the mean step is projected back onto the circle.
    let units: Vec<DynamicElm> = [1, 2].map(|seed| circle_net(seed, 30, true)).into();
    let mut x = [3.0, 4.0];
    Committee::new(units).unwrap().trial(&p).step(&mut x);
    assert!((x[0].hypot(x[1]) - 1.0).abs() < 1e-12);
    // Nets that do not fit together are refused.
    assert!(Committee::new(Vec::new()).is_err());
    assert!(matches!(
        Committee::new(vec![a.clone(), raw[0].clone()]),
        Err(SpError::InvalidConfig { .. })
    ));
    let wider = {
        let mut cfg = SpConfig::paper();
        cfg.elm = cfg.elm.with_n_hidden(10);
        let p = grid(20, -1.0, 1.0);
        let x = Mat::from_fn(20, 3, |i, _| p[(i, 0)]);
        train(&cfg, p.as_ref(), x.as_ref(), &mut rng(5)).unwrap()
    };
    assert!(matches!(
        Committee::new(vec![raw[0].clone(), wider]),
        Err(SpError::DimensionMismatch { .. })
    ));
}

// ---------------------------------------------------------------------------------------
// An open fit: sequences added after the net exists.

mod open_fit {
    use super::*;
    use state_prediction::{GaussianFamily, OpenFit, train_families};

    fn wide(weight: f64) -> GaussianFamily {
        GaussianFamily {
            n_sequences: 2,
            n_steps: 6,
            weight,
            variance: Variance::Isotropic(0.2),
            unit_blocks: Vec::new(),
        }
    }

    fn data() -> (Mat<f64>, Mat<f64>) {
        let p = grid(41, -1.0, 1.0);
        let x = Mat::from_fn(41, 1, |i, _| 0.5 * p[(i, 0)]);
        (p, x)
    }

    fn cfg() -> SpConfig {
        SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(40))
    }

    #[test]
    fn new_then_net_is_train_families_and_added_rows_equal_a_longer_training() {
        let (p, x) = data();
        let (a, b) = (wide(1.0), wide(0.3));
        let fit = OpenFit::new(&cfg(), p.as_ref(), x.as_ref(), &[&a], &mut rng(5)).unwrap();
        let once = train_families(&cfg(), p.as_ref(), x.as_ref(), &[&a], &mut rng(5)).unwrap();
        assert_eq!(fit.net().unwrap(), once);
        // Family b added later, from the same generator, draws what a training with [a, b]
        // draws after a: the same net up to the grouping of the sums.
        let mut r = rng(5);
        let mut fit = OpenFit::new(&cfg(), p.as_ref(), x.as_ref(), &[&a], &mut r).unwrap();
        fit.add(p.as_ref(), x.as_ref(), &[&b], &mut r).unwrap();
        let both = train_families(&cfg(), p.as_ref(), x.as_ref(), &[&a, &b], &mut rng(5)).unwrap();
        let (mut u, mut v) = ([0.1], [0.1]);
        let added = fit.net().unwrap();
        added.step(&[0.4], &mut u, &mut added.scratch());
        both.step(&[0.4], &mut v, &mut both.scratch());
        assert!((u[0] - v[0]).abs() < 1e-9, "{} vs {}", u[0], v[0]);
        assert_ne!(added, once, "the added rows change the net");
    }

    #[test]
    fn added_rows_of_another_shape_are_refused() {
        let (p, x) = data();
        let mut fit = OpenFit::new(&cfg(), p.as_ref(), x.as_ref(), &[], &mut rng(5)).unwrap();
        let two_states = Mat::from_fn(41, 2, |i, _| x[(i, 0)]);
        assert!(matches!(
            fit.add(p.as_ref(), two_states.as_ref(), &[&wide(1.0)], &mut rng(6)),
            Err(SpError::DimensionMismatch { .. })
        ));
        let bad = GaussianFamily {
            n_steps: 1,
            ..wide(1.0)
        };
        assert!(matches!(
            fit.add(p.as_ref(), x.as_ref(), &[&bad], &mut rng(6)),
            Err(SpError::InvalidConfig { .. })
        ));
        // Nothing was added by the refused calls.
        let plain = train_families(&cfg(), p.as_ref(), x.as_ref(), &[], &mut rng(5)).unwrap();
        assert_eq!(fit.net().unwrap(), plain);
    }
}

// ---------------------------------------------------------------------------------------
// Coarse-to-fine refinement.

mod refinement {
    use super::*;
    use state_prediction::Refinement;

    /// One parameter p, one state with the attractor x*(p) = p / 2 (the crate's doc example).
    fn half_net() -> DynamicElm {
        let p = grid(101, -1.0, 1.0);
        let x = Mat::from_fn(101, 1, |i, _| 0.5 * p[(i, 0)]);
        let cfg = SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(100));
        train(&cfg, p.as_ref(), x.as_ref(), &mut rng(3)).unwrap()
    }

    fn run(radius: f64) -> Refinement {
        Refinement {
            max_steps: 20_000,
            tolerance: 1e-10,
            trust_radius: radius,
        }
    }

    #[test]
    fn settles_on_the_fine_fixpoint_within_the_radius() {
        let net = half_net();
        let mut fixpoint = [0.3];
        assert!(net.run(&[0.6], &mut fixpoint, 20_000, 1e-12).converged);
        let (mut x, mut start) = ([0.32], [0.0]);
        let report = run(0.1).refine(&net, &[0.6], &mut x, &mut start);
        assert!(report.kept && report.converged);
        assert!(
            (x[0] - fixpoint[0]).abs() < 1e-8,
            "{} vs {}",
            x[0],
            fixpoint[0]
        );
        assert!((report.moved - (0.32 - x[0]).abs()).abs() < 1e-15);
        assert_eq!(start, [0.32]);
    }

    #[test]
    fn a_move_beyond_the_radius_restores_the_start() {
        let net = half_net();
        let (mut x, mut start) = ([0.32], [0.0]);
        let report = run(1e-3).refine(&net, &[0.6], &mut x, &mut start);
        assert!(!report.kept);
        assert!(report.moved > 1e-3);
        assert_eq!(x, [0.32], "the coarse state stands");
    }

    #[test]
    fn a_step_hook_constrains_the_fine_run_and_what_it_measures() {
        // The fixpoint 0.3 lies beyond the constraint x >= 0.31 the hook enforces: the run
        // settles on the constraint, and `moved` is measured there.
        let net = half_net();
        let (mut x, mut start) = ([0.32], [0.0]);
        let mut calls = 0;
        let report = run(0.1).refine_with(&mut net.trial(&[0.6]), &mut x, &mut start, |x| {
            calls += 1;
            x[0] = x[0].max(0.31);
        });
        assert!(report.kept && report.converged);
        assert_eq!(x, [0.31]);
        assert_eq!(calls, report.steps, "once per step");
        assert!((report.moved - 0.01).abs() < 1e-15);
        // Without a hook, `refine_with` is `refine_in` (the same run, bit for bit).
        let (mut a, mut b) = ([0.32], [0.32]);
        let with = run(0.1).refine_with(&mut net.trial(&[0.6]), &mut a, &mut start, |_| {});
        let plain = run(0.1).refine_in(&mut net.trial(&[0.6]), &mut b, &mut start);
        assert_eq!((a, with), (b, plain));
    }

    #[test]
    fn an_infinite_radius_keeps_every_finite_run() {
        let net = half_net();
        let (mut x, mut start) = ([-0.9], [0.0]);
        let report = run(f64::INFINITY).refine(&net, &[0.6], &mut x, &mut start);
        assert!(report.kept);
        assert_ne!(x, [-0.9]);
    }

    #[test]
    fn bad_values_are_named() {
        for (bad, field) in [
            (
                Refinement {
                    max_steps: 0,
                    ..run(1.0)
                },
                "max_steps",
            ),
            (
                Refinement {
                    tolerance: 0.0,
                    ..run(1.0)
                },
                "tolerance",
            ),
            (
                Refinement {
                    tolerance: f64::NAN,
                    ..run(1.0)
                },
                "tolerance",
            ),
            (run(0.0), "trust_radius"),
            (run(f64::NAN), "trust_radius"),
        ] {
            let err = bad.validate().unwrap_err().to_string();
            assert!(err.contains(field), "{err}");
        }
        assert!(run(f64::INFINITY).validate().is_ok());
    }
}
