//! API tests of `state-prediction`.

use elm_core::ElmConfig;
use faer::{Mat, MatRef};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use state_prediction::{
    Cascade, DynamicElm, PerturbationConfig, PerturbationSampler, PerturbationSpace, SpConfig,
    SpError, Variance, WideMixture, fit_scaling, synthesize, train, train_with_sampler,
};

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn grid(n: usize, lo: f64, hi: f64) -> Mat<f64> {
    Mat::from_fn(n, 1, |i, _| lo + (hi - lo) * i as f64 / (n - 1) as f64)
}

fn bits_of(net: &DynamicElm) -> String {
    net.to_json()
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
    let json = toy_net(1).to_json();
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
