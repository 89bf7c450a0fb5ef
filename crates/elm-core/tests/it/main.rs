//! API tests of `elm-core`.

use elm_core::{BipConfig, Elm, ElmConfig, ElmError, HiddenLayer, InputScaling, RidgeAccumulator};
use faer::prelude::*;
use faer::{Mat, MatRef};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Seeded data: inputs U(-2, 3) per column, smooth nonlinear targets.
fn data(rows: usize, n_in: usize, n_out: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    let mut g = rng(seed);
    let x = Mat::from_fn(rows, n_in, |_, _| g.random_range(-2.0_f64..3.0));
    let y = Mat::from_fn(rows, n_out, |r, o| {
        let s: f64 = (0..n_in)
            .map(|i| x[(r, i)] * (1.0 + (i + o) as f64 * 0.3))
            .sum();
        (0.5 * s).sin() + 0.1 * o as f64
    });
    (x, y)
}

fn max_abs(m: MatRef<'_, f64>) -> f64 {
    let mut v = 0.0_f64;
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            v = v.max(m[(i, j)].abs());
        }
    }
    v
}

fn bits(m: MatRef<'_, f64>) -> Vec<u64> {
    let mut v = Vec::new();
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            v.push(m[(i, j)].to_bits());
        }
    }
    v
}

fn record_bits(e: &Elm) -> Vec<u64> {
    let r = e.to_record();
    [
        r.scaling_scale,
        r.scaling_offset,
        r.input_weights,
        r.slopes,
        r.biases,
        r.output_weights_t,
    ]
    .concat()
    .into_iter()
    .map(f64::to_bits)
    .collect()
}

// ---------------------------------------------------------------------------------------
// Eq. 3 against an independent dense solve.

/// Solves the ridge problem by QR of [H; sqrt(alpha) I] and compares with the Cholesky path.
fn check_ridge_against_qr(rows: usize, n_hidden: usize, alpha: f64, seed: u64) {
    let (x, y) = data(rows, 3, 2, seed);
    let cfg = ElmConfig::cor_lab(n_hidden).with_ridge_alpha(alpha);
    let hidden =
        HiddenLayer::random(&cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(seed)).unwrap();
    let mut acc = RidgeAccumulator::new(&hidden, 2);
    acc.push(x.as_ref(), y.as_ref()).unwrap();
    let w = acc.finish().unwrap().solve(alpha).unwrap();

    let h = hidden.activations(x.as_ref());
    let sa = alpha.sqrt();
    let a = Mat::from_fn(rows + n_hidden, n_hidden, |i, j| {
        if i < rows {
            h[(i, j)]
        } else if i - rows == j {
            sa
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(
        rows + n_hidden,
        2,
        |i, o| if i < rows { y[(i, o)] } else { 0.0 },
    );
    let w_qr = a.qr().solve_lstsq(&b);
    let diff = &w - &w_qr;
    let rel = max_abs(diff.as_ref()) / max_abs(w_qr.as_ref());
    assert!(
        rel < 1e-8,
        "rows {rows}, R {n_hidden}, alpha {alpha:e}: relative difference {rel:e}"
    );
}

#[test]
fn ridge_solution_equals_dense_qr_solve() {
    check_ridge_against_qr(300, 40, 1e-3, 1);
    check_ridge_against_qr(500, 80, 1e-2, 2);
    check_ridge_against_qr(2500, 60, 1e-1, 3); // more than two blocks
    check_ridge_against_qr(100, 150, 1.0, 4); // fewer rows than neurons
}

// ---------------------------------------------------------------------------------------
// Weighted rows.

/// Seeded row weights in [0, 3), with some exact zeros and ones.
fn weights(rows: usize, seed: u64) -> Vec<f64> {
    let mut g = rng(seed);
    (0..rows)
        .map(|r| match r % 7 {
            0 => 0.0,
            1 => 1.0,
            _ => g.random_range(0.0..3.0),
        })
        .collect()
}

fn weighted_solve(
    hidden: &HiddenLayer,
    x: MatRef<'_, f64>,
    y: MatRef<'_, f64>,
    w: &[f64],
    alpha: f64,
) -> Mat<f64> {
    let mut acc = RidgeAccumulator::new(hidden, y.ncols());
    acc.push_weighted(x, y, w).unwrap();
    acc.finish().unwrap().solve(alpha).unwrap()
}

/// The weighted ridge solution against QR of [sqrt(W) H; sqrt(alpha) I] and [sqrt(W) Y; 0].
fn check_weighted_against_qr(rows: usize, n_hidden: usize, alpha: f64, seed: u64) {
    let (x, y) = data(rows, 3, 2, seed);
    let w = weights(rows, seed + 1000);
    let cfg = ElmConfig::cor_lab(n_hidden).with_ridge_alpha(alpha);
    let hidden =
        HiddenLayer::random(&cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(seed)).unwrap();
    let sol = weighted_solve(&hidden, x.as_ref(), y.as_ref(), &w, alpha);

    let h = hidden.activations(x.as_ref());
    let sa = alpha.sqrt();
    let a = Mat::from_fn(rows + n_hidden, n_hidden, |i, j| {
        if i < rows {
            w[i].sqrt() * h[(i, j)]
        } else if i - rows == j {
            sa
        } else {
            0.0
        }
    });
    let b = Mat::from_fn(rows + n_hidden, 2, |i, o| {
        if i < rows {
            w[i].sqrt() * y[(i, o)]
        } else {
            0.0
        }
    });
    let w_qr = a.qr().solve_lstsq(&b);
    let rel = max_abs((&sol - &w_qr).as_ref()) / max_abs(w_qr.as_ref());
    assert!(
        rel < 1e-8,
        "rows {rows}, R {n_hidden}, alpha {alpha:e}: relative difference {rel:e}"
    );
}

#[test]
fn weighted_ridge_equals_dense_weighted_qr_solve() {
    check_weighted_against_qr(300, 40, 1e-3, 1);
    check_weighted_against_qr(2500, 60, 1e-1, 3); // more than two blocks
    check_weighted_against_qr(100, 150, 1.0, 4); // fewer rows than neurons
}

#[test]
fn weighted_sums_equal_unweighted_sums_of_rows_scaled_by_sqrt_w() {
    // sum_r w_r h_r h_r^T and sum_r w_r h_r y_r^T against H^T H of the rows of H and Y scaled
    // by sqrt(w_r), formed densely.
    let rows = 1500;
    let (x, y) = data(rows, 4, 2, 5);
    let w = weights(rows, 6);
    let hidden = HiddenLayer::random(
        &ElmConfig::paper().with_n_hidden(30),
        InputScaling::fit(x.as_ref()).unwrap(),
        &mut rng(5),
    )
    .unwrap();
    let mut acc = RidgeAccumulator::new(&hidden, 2);
    acc.push_weighted(x.as_ref(), y.as_ref(), &w).unwrap();
    let normal = acc.finish().unwrap();
    let h = hidden.activations(x.as_ref());
    let hs = Mat::from_fn(rows, 30, |i, j| w[i].sqrt() * h[(i, j)]);
    let ys = Mat::from_fn(rows, 2, |i, o| w[i].sqrt() * y[(i, o)]);
    let gram = hs.transpose() * &hs;
    let cross = hs.transpose() * &ys;
    let lower = Mat::from_fn(30, 30, |i, j| if i >= j { gram[(i, j)] } else { 0.0 });
    let got_lower = Mat::from_fn(30, 30, |i, j| {
        if i >= j {
            normal.gram_lower()[(i, j)]
        } else {
            0.0
        }
    });
    let rel_gram = max_abs((&got_lower - &lower).as_ref()) / max_abs(lower.as_ref());
    let rel_cross = max_abs((normal.cross() - &cross).as_ref()) / max_abs(cross.as_ref());
    assert!(
        rel_gram < 1e-13,
        "H^T W H: relative difference {rel_gram:e}"
    );
    assert!(
        rel_cross < 1e-13,
        "H^T W Y: relative difference {rel_cross:e}"
    );
}

#[test]
fn unit_weights_keep_the_bits_and_zero_weights_drop_rows() {
    let rows = 2600;
    let (x, y) = data(rows, 3, 2, 8);
    // Well conditioned (W_in ~ U(-1, 1), alpha = 1e-2), so that the rounding of another block
    // grouping is not amplified.
    let alpha = 1e-2;
    let cfg = ElmConfig::cor_lab(40).with_ridge_alpha(alpha);
    let hidden =
        HiddenLayer::random(&cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(8)).unwrap();
    let plain = |x: MatRef<'_, f64>, y: MatRef<'_, f64>| {
        let mut acc = RidgeAccumulator::new(&hidden, 2);
        acc.push(x, y).unwrap();
        acc.finish().unwrap().solve(alpha).unwrap()
    };
    let reference = plain(x.as_ref(), y.as_ref());
    // All weights 1, pushed weighted: the same bits.
    let ones = vec![1.0; rows];
    let same = weighted_solve(&hidden, x.as_ref(), y.as_ref(), &ones, alpha);
    assert_eq!(bits(reference.as_ref()), bits(same.as_ref()));
    // Mixed: unweighted pushes and weighted pushes of ones interleaved, same bits.
    let mut acc = RidgeAccumulator::new(&hidden, 2);
    acc.push(x.as_ref().subrows(0, 700), y.as_ref().subrows(0, 700))
        .unwrap();
    acc.push_weighted(
        x.as_ref().subrows(700, 1000),
        y.as_ref().subrows(700, 1000),
        &ones[..1000],
    )
    .unwrap();
    acc.push(x.as_ref().subrows(1700, 900), y.as_ref().subrows(1700, 900))
        .unwrap();
    let mixed = acc.finish().unwrap().solve(alpha).unwrap();
    assert_eq!(bits(reference.as_ref()), bits(mixed.as_ref()));

    // Weight 0 on every third row equals dropping those rows (up to the rounding of the other
    // block grouping), and weight 2 equals pushing the row twice.
    let w: Vec<f64> = (0..rows)
        .map(|r| if r % 3 == 0 { 0.0 } else { 1.0 })
        .collect();
    let kept: Vec<usize> = (0..rows).filter(|r| r % 3 != 0).collect();
    let xk = Mat::from_fn(kept.len(), 3, |i, j| x[(kept[i], j)]);
    let yk = Mat::from_fn(kept.len(), 2, |i, j| y[(kept[i], j)]);
    let dropped = plain(xk.as_ref(), yk.as_ref());
    let zeroed = weighted_solve(&hidden, x.as_ref(), y.as_ref(), &w, alpha);
    let rel = max_abs((&dropped - &zeroed).as_ref()) / max_abs(dropped.as_ref());
    assert!(rel < 1e-8, "weight 0 vs dropped rows: {rel:e}");

    let w2: Vec<f64> = (0..rows)
        .map(|r| if r % 5 == 0 { 2.0 } else { 1.0 })
        .collect();
    let twice: Vec<usize> = (0..rows)
        .flat_map(|r| if r % 5 == 0 { vec![r, r] } else { vec![r] })
        .collect();
    let xd = Mat::from_fn(twice.len(), 3, |i, j| x[(twice[i], j)]);
    let yd = Mat::from_fn(twice.len(), 2, |i, j| y[(twice[i], j)]);
    let doubled = plain(xd.as_ref(), yd.as_ref());
    let weighted = weighted_solve(&hidden, x.as_ref(), y.as_ref(), &w2, alpha);
    let rel = max_abs((&doubled - &weighted).as_ref()) / max_abs(doubled.as_ref());
    assert!(rel < 1e-8, "weight 2 vs duplicated rows: {rel:e}");
}

#[test]
fn weighted_accumulation_is_deterministic_across_threads_and_pieces() {
    let rows = 6000;
    let (x, y) = data(rows, 4, 2, 13);
    let w = weights(rows, 14);
    let cfg = ElmConfig::paper().with_n_hidden(50);
    let hidden =
        HiddenLayer::random(&cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(13)).unwrap();
    let solve = |threads: usize, piece: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let mut acc = RidgeAccumulator::new(&hidden, 2);
                let mut a = 0;
                while a < rows {
                    let n = piece.min(rows - a);
                    acc.push_weighted(
                        x.as_ref().subrows(a, n),
                        y.as_ref().subrows(a, n),
                        &w[a..a + n],
                    )
                    .unwrap();
                    a += n;
                }
                acc.finish().unwrap().solve(1e-6).unwrap()
            })
    };
    let reference = bits(solve(1, rows).as_ref());
    for (threads, piece) in [(2, rows), (1, 1), (2, 333), (2, 1024), (1, 1025)] {
        assert_eq!(
            reference,
            bits(solve(threads, piece).as_ref()),
            "{threads} threads, pieces of {piece}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Per-input weight scales.

#[test]
fn per_input_weight_scales() {
    let scaling = InputScaling::identity(4);
    let draw = |cfg: &ElmConfig| HiddenLayer::random(cfg, scaling.clone(), &mut rng(9)).unwrap();
    let base = ElmConfig::paper().with_n_hidden(300);
    // The scalar path is unchanged by the new field, and a list of equal scales gives its bits.
    let scalar = draw(&base);
    let listed = draw(&base.clone().with_input_weight_scales(vec![0.2; 4]));
    assert_eq!(
        bits(scalar.input_weights()),
        bits(listed.input_weights()),
        "a list of equal scales draws the same bits"
    );
    assert_eq!(scalar.biases(), listed.biases());
    // Different scales per input: each column stays within its own range and uses it.
    let scales = [0.15, 0.15, 0.2, 1.5];
    let mixed = draw(&base.clone().with_input_weight_scales(scales.to_vec()));
    let w = mixed.input_weights();
    for (i, s) in scales.iter().enumerate() {
        let col_max = (0..300).map(|j| w[(j, i)].abs()).fold(0.0, f64::max);
        assert!(
            col_max <= *s && col_max > 0.9 * s,
            "input {i}: max |w| {col_max}"
        );
    }
    // Same number of draws as the scalar path: the biases (drawn after W_in) agree.
    assert_eq!(scalar.biases(), mixed.biases());
    // Serde: the field is optional (old files load) and round-trips.
    let cfg = base.clone().with_input_weight_scales(scales.to_vec());
    let json = serde_json::to_string(&cfg).unwrap();
    assert_eq!(serde_json::from_str::<ElmConfig>(&json).unwrap(), cfg);
    let old = serde_json::to_string(&base).unwrap();
    assert!(!old.contains("input_weight_scales"), "None is not written");
    assert_eq!(serde_json::from_str::<ElmConfig>(&old).unwrap(), base);
}

// ---------------------------------------------------------------------------------------
// Streaming and determinism.

#[test]
fn block_streamed_fit_equals_one_shot_bitwise() {
    let (x, y) = data(5000, 4, 3, 11);
    let cfg = ElmConfig::paper().with_n_hidden(64);
    let one_shot = Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng(5)).unwrap();

    // Same hidden layer, rows fed in uneven pieces.
    let hidden =
        HiddenLayer::random(&cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(5)).unwrap();
    let cuts = [0, 1, 700, 1024, 1025, 3000, 4999, 5000];
    let blocks: Vec<(Mat<f64>, Mat<f64>)> = cuts
        .windows(2)
        .map(|w| {
            let (a, n) = (w[0], w[1] - w[0]);
            (
                x.as_ref().subrows(a, n).to_owned(),
                y.as_ref().subrows(a, n).to_owned(),
            )
        })
        .collect();
    let streamed = Elm::fit_blocks(hidden, 3, cfg.ridge_alpha, blocks).unwrap();
    assert_eq!(record_bits(&one_shot), record_bits(&streamed));
}

#[test]
fn block_size_changes_only_rounding() {
    let (x, y) = data(3000, 4, 2, 12);
    // A well-conditioned problem (W_in ~ U(-1, 1), alpha = 1e-2), so that rounding
    // differences are not amplified beyond a few digits.
    let cfg = ElmConfig::cor_lab(50).with_ridge_alpha(1e-2);
    let hidden =
        HiddenLayer::random(&cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(1)).unwrap();
    let solve = |block_rows: usize| {
        let mut acc = RidgeAccumulator::new(&hidden, 2).with_block_rows(block_rows);
        acc.push(x.as_ref(), y.as_ref()).unwrap();
        acc.finish().unwrap().solve(cfg.ridge_alpha).unwrap()
    };
    let a = solve(3000);
    let b = solve(128);
    assert_ne!(
        bits(a.as_ref()),
        bits(b.as_ref()),
        "different trees, different rounding"
    );
    let rel = max_abs((&a - &b).as_ref()) / max_abs(a.as_ref());
    assert!(rel < 1e-10, "relative difference {rel:e}");
}

#[test]
fn same_seed_gives_same_bits_on_one_and_two_threads() {
    let (x, y) = data(9000, 6, 3, 21);
    let cfg = ElmConfig::paper()
        .with_n_hidden(120)
        .with_bip(Some(BipConfig::neumann_steil()));
    let fit_on = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng(77)).unwrap())
    };
    let one = fit_on(1);
    let two = fit_on(2);
    assert_eq!(record_bits(&one), record_bits(&two));
    // And a different seed really changes the model.
    let other = Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng(78)).unwrap();
    assert_ne!(record_bits(&one), record_bits(&other));
}

// ---------------------------------------------------------------------------------------
// Prediction paths.

#[test]
fn single_partial_and_batch_predictions_agree_bitwise() {
    let (x, y) = data(800, 5, 2, 31);
    let elm = Elm::fit(
        &ElmConfig::paper().with_n_hidden(70),
        x.as_ref(),
        y.as_ref(),
        &mut rng(2),
    )
    .unwrap();
    let batch = elm.predict(x.as_ref());
    let mut scratch = elm.scratch();
    let mut out = [0.0; 2];
    let mut out_partial = [0.0; 2];
    for row in [0, 1, 17, 799] {
        let u: Vec<f64> = (0..5).map(|i| x[(row, i)]).collect();
        elm.predict_into(&u, &mut out, &mut scratch);
        let partial = elm.partial_input(&u[..2]);
        elm.predict_with_partial_into(&partial, &u[2..], &mut out_partial, &mut scratch);
        for o in 0..2 {
            assert_eq!(out[o].to_bits(), out_partial[o].to_bits(), "row {row}");
            assert!(
                (out[o] - batch[(row, o)]).abs() <= 1e-12 * (1.0 + out[o].abs()),
                "row {row}: {} vs {}",
                out[o],
                batch[(row, o)]
            );
        }
    }
}

#[test]
fn batch_activations_equal_the_single_sample_preactivations_squashed_bitwise() {
    // The training path (batch activations, column by column) and the closed-loop path
    // (pre-activations of one sample, then the Fermi function) must give the same bits, or the
    // net would not be evaluated as it was trained.
    // Rows below, at and past multiples of 16 (the batch path's register groups), and input
    // counts around the single-sample path's groups of four.
    for (n_hidden, rows, n_in) in [
        (7, 33, 4),
        (64, 200, 4),
        (501, 17, 4),
        (40, 48, 13),
        (9, 5, 1),
    ] {
        let (x, _) = data(rows, n_in, 1, 40 + n_hidden as u64);
        let cfg = ElmConfig::paper().with_n_hidden(n_hidden);
        let scaling = InputScaling::fit(x.as_ref()).unwrap();
        let hidden = HiddenLayer::random(&cfg, scaling, &mut rng(3)).unwrap();
        let h = hidden.activations(x.as_ref());
        let mut pre = vec![0.0; n_hidden];
        for row in 0..rows {
            let u: Vec<f64> = (0..n_in).map(|i| x[(row, i)]).collect();
            hidden.preactivation_into(&u, &mut pre);
            for (j, a) in pre.iter().enumerate() {
                assert_eq!(
                    h[(row, j)].to_bits(),
                    elm_core::fermi(*a).to_bits(),
                    "R {n_hidden}, row {row}, neuron {j}"
                );
            }
        }
    }
}

#[test]
fn fits_a_smooth_function() {
    let x = Mat::from_fn(1000, 2, |i, c| {
        let t = i as f64 / 999.0;
        if c == 0 {
            4.0 * t - 2.0
        } else {
            (7.0 * t).sin()
        }
    });
    let y = Mat::from_fn(1000, 1, |i, _| x[(i, 0)].sin() * x[(i, 1)]);
    let elm = Elm::fit(
        &ElmConfig::cor_lab(100).with_ridge_alpha(1e-9),
        x.as_ref(),
        y.as_ref(),
        &mut rng(3),
    )
    .unwrap();
    let err = max_abs((&elm.predict(x.as_ref()) - &y).as_ref());
    assert!(err < 1e-2, "max training error {err}");
}

// ---------------------------------------------------------------------------------------
// Batch intrinsic plasticity.

#[test]
fn bip_gives_mean_activations_near_mu() {
    let (x, _) = data(4000, 6, 1, 41);
    for (mu, tol) in [(0.2, 0.03), (0.1, 0.03), (0.4, 0.04)] {
        let cfg = ElmConfig::cor_lab(100);
        let mut hidden =
            HiddenLayer::random(&cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(9)).unwrap();
        let before = hidden.mean_activations(x.as_ref());
        let bip = BipConfig {
            mu,
            max_samples: 4000,
        };
        hidden.apply_bip(&bip, x.as_ref(), &mut rng(10)).unwrap();
        let after = hidden.mean_activations(x.as_ref());
        // The targets follow an exponential of mean mu truncated to (0, 1), whose mean is
        // mu - e^(-1/mu) / (1 - e^(-1/mu)): 0.1932 for mu = 0.2, 0.3106 for mu = 0.4.
        let q = (-1.0 / mu).exp();
        let target = mu - q / (1.0 - q);
        let mean = after.iter().sum::<f64>() / after.len() as f64;
        let worst = after.iter().map(|m| (m - target).abs()).fold(0.0, f64::max);
        assert!(
            (mean - target).abs() < 0.01,
            "mu {mu}: mean over neurons {mean} vs {target}"
        );
        assert!(worst < tol, "mu {mu}: worst neuron off by {worst}");
        // Before BIP (b ~ U(-1, 1)) the means are spread around 0.5, not near mu.
        let mean_before = before.iter().sum::<f64>() / before.len() as f64;
        assert!(
            (mean_before - mu).abs() > 0.05,
            "mu {mu}: before {mean_before}"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Persistence.

fn temp_path(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("elm-core-it-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn save_load_round_trip_is_bitwise() {
    let (x, y) = data(600, 3, 2, 51);
    let elm = Elm::fit(
        &ElmConfig::paper()
            .with_n_hidden(40)
            .with_bip(Some(BipConfig::neumann_steil())),
        x.as_ref(),
        y.as_ref(),
        &mut rng(4),
    )
    .unwrap();
    let path = temp_path("round_trip.json");
    elm.save(&path).unwrap();
    let back = Elm::load(&path).unwrap();
    assert_eq!(record_bits(&elm), record_bits(&back));
    assert_eq!(
        bits(elm.predict(x.as_ref()).as_ref()),
        bits(back.predict(x.as_ref()).as_ref())
    );
    assert_eq!(elm, back);
}

#[test]
fn a_model_with_a_non_finite_weight_is_not_written() {
    let (x, y) = data(200, 3, 2, 52);
    let elm = Elm::fit(
        &ElmConfig::paper().with_n_hidden(20),
        x.as_ref(),
        y.as_ref(),
        &mut rng(4),
    )
    .unwrap();
    let mut rec = elm.to_record();
    rec.output_weights_t[5] = f64::NAN;
    // A record with NaN may assemble; it must not reach a file (JSON would hold `null`).
    if let Ok(bad) = Elm::from_record(rec) {
        let e = bad.to_json().unwrap_err().to_string();
        assert!(e.contains("output_weights_t[5]"), "{e}");
        let path = temp_path("nan_model.json");
        assert!(bad.save(&path).is_err());
        assert!(!path.exists(), "no file, not even an empty one");
    }
}

#[test]
fn config_serde_round_trip_and_unknown_fields() {
    let cfg = ElmConfig::paper().with_bip(Some(BipConfig::neumann_steil()));
    let json = serde_json::to_string(&cfg).unwrap();
    assert_eq!(serde_json::from_str::<ElmConfig>(&json).unwrap(), cfg);
    // Missing fields fall back to the preset, unknown ones are rejected.
    let partial: ElmConfig = serde_json::from_str(r#"{"n_hidden": 12}"#).unwrap();
    assert_eq!(partial, ElmConfig::paper().with_n_hidden(12));
    assert!(serde_json::from_str::<ElmConfig>(r#"{"n_hiden": 12}"#).is_err());
}

// ---------------------------------------------------------------------------------------
// Scaling.

#[test]
fn scaling_maps_ranges_and_survives_constant_columns() {
    let x = Mat::from_fn(5, 3, |i, c| match c {
        0 => i as f64,        // 0..4
        1 => 7.25,            // constant
        _ => -3.0 + i as f64, // -3..1
    });
    let s = InputScaling::fit(x.as_ref()).unwrap();
    let cases: &[([f64; 3], [f64; 3])] = &[
        ([0.0, 7.25, -3.0], [-1.0, 0.0, -1.0]),
        ([4.0, 7.25, 1.0], [1.0, 0.0, 1.0]),
        ([2.0, 7.75, -1.0], [0.0, 0.5, 0.0]),
    ];
    for (raw, want) in cases {
        let mut u = *raw;
        s.apply(&mut u);
        assert_eq!(&u, want, "raw {raw:?}");
    }
    // A model trained on data with a constant column predicts finite values.
    let y = Mat::from_fn(5, 1, |i, _| i as f64);
    let elm = Elm::fit(
        &ElmConfig::paper().with_n_hidden(8),
        x.as_ref(),
        y.as_ref(),
        &mut rng(1),
    )
    .unwrap();
    assert!(
        elm.predict(x.as_ref())
            .col_as_slice(0)
            .iter()
            .all(|v| v.is_finite())
    );
}

// ---------------------------------------------------------------------------------------
// Every error variant from a bad input.

#[test]
fn every_error_variant_is_produced() {
    let (x, y) = data(50, 3, 2, 61);
    let cfg = ElmConfig::paper().with_n_hidden(20);
    let fit = |cfg: &ElmConfig, x: MatRef<'_, f64>, y: MatRef<'_, f64>| {
        Elm::fit(cfg, x, y, &mut rng(0)).unwrap_err()
    };

    let mut x_nan = x.clone();
    x_nan[(17, 2)] = f64::NAN;
    let mut y_inf = y.clone();
    y_inf[(3, 1)] = f64::INFINITY;
    let repeated = Mat::from_fn(50, 3, |_, c| c as f64 * 0.1);
    let model_json = Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng(0))
        .unwrap()
        .to_json()
        .unwrap();

    let hidden = HiddenLayer::random(&cfg, InputScaling::identity(3), &mut rng(0)).unwrap();
    let push_weighted_err = |hidden: &HiddenLayer, w: &[f64]| {
        let mut acc = RidgeAccumulator::new(hidden, 2);
        let err = acc
            .push_weighted(x.as_ref().subrows(0, 4), y.as_ref().subrows(0, 4), w)
            .unwrap_err();
        assert_eq!(acc.n_rows(), 0, "a failed push adds nothing");
        err
    };

    type Case = (&'static str, ElmError, fn(&ElmError) -> bool);
    let cases: Vec<Case> = vec![
        ("NaN input", fit(&cfg, x_nan.as_ref(), y.as_ref()), |e| {
            matches!(
                e,
                ElmError::NonFinite {
                    row: 17,
                    col: 2,
                    ..
                }
            )
        }),
        (
            "infinite target",
            fit(&cfg, x.as_ref(), y_inf.as_ref()),
            |e| {
                matches!(
                    e,
                    ElmError::NonFinite {
                        row: 3,
                        col: 1,
                        what: "targets"
                    }
                )
            },
        ),
        (
            "target rows",
            fit(&cfg, x.as_ref(), y.as_ref().subrows(0, 49)),
            |e| {
                matches!(
                    e,
                    ElmError::DimensionMismatch {
                        expected: 50,
                        found: 49,
                        ..
                    }
                )
            },
        ),
        (
            "empty",
            fit(&cfg, x.as_ref().subrows(0, 0), y.as_ref().subrows(0, 0)),
            |e| matches!(e, ElmError::EmptyTrainingSet),
        ),
        (
            "alpha = 0, rank-deficient H",
            fit(
                &cfg.clone().with_ridge_alpha(0.0),
                repeated.as_ref(),
                y.as_ref(),
            ),
            |e| {
                matches!(e, ElmError::NotPositiveDefinite { alpha, .. } if *alpha == 0.0)
                    && e.to_string().contains("increase alpha")
            },
        ),
        (
            "n_hidden = 0",
            fit(&cfg.clone().with_n_hidden(0), x.as_ref(), y.as_ref()),
            |e| {
                matches!(
                    e,
                    ElmError::InvalidConfig {
                        field: "n_hidden",
                        ..
                    }
                )
            },
        ),
        (
            "negative alpha",
            fit(&cfg.clone().with_ridge_alpha(-1.0), x.as_ref(), y.as_ref()),
            |e| {
                matches!(
                    e,
                    ElmError::InvalidConfig {
                        field: "ridge_alpha",
                        ..
                    }
                )
            },
        ),
        (
            "wrong version",
            Elm::from_json(&model_json.replace("\"version\":1", "\"version\":99")).unwrap_err(),
            |e| {
                matches!(
                    e,
                    ElmError::UnsupportedVersion {
                        found: 99,
                        supported: 1
                    }
                )
            },
        ),
        (
            "corrupt JSON",
            Elm::from_json(&model_json[..model_json.len() / 2]).unwrap_err(),
            |e| matches!(e, ElmError::ModelFormat { .. }),
        ),
        (
            "wrong format name",
            Elm::from_json(&model_json.replace("elm-core/elm", "other")).unwrap_err(),
            |e| matches!(e, ElmError::ModelFormat { .. }),
        ),
        (
            "inconsistent shapes in file",
            Elm::from_json(&model_json.replace("\"n_outputs\":2", "\"n_outputs\":3")).unwrap_err(),
            |e| matches!(e, ElmError::DimensionMismatch { .. }),
        ),
        (
            "missing file",
            Elm::load(&temp_path("does-not-exist.json")).unwrap_err(),
            |e| matches!(e, ElmError::Io { .. }),
        ),
        (
            "per-input scales of the wrong length",
            fit(
                &cfg.clone().with_input_weight_scales(vec![0.2; 2]),
                x.as_ref(),
                y.as_ref(),
            ),
            |e| {
                matches!(
                    e,
                    ElmError::DimensionMismatch {
                        expected: 3,
                        found: 2,
                        ..
                    }
                )
            },
        ),
        (
            "a per-input scale of 0",
            fit(
                &cfg.clone().with_input_weight_scales(vec![0.2, 0.0, 0.2]),
                x.as_ref(),
                y.as_ref(),
            ),
            |e| {
                matches!(
                    e,
                    ElmError::InvalidConfig {
                        field: "input_weight_scales",
                        ..
                    }
                )
            },
        ),
        (
            "negative row weight",
            push_weighted_err(&hidden, &[1.0, 1.0, -0.5, 1.0]),
            |e| matches!(e, ElmError::NegativeWeight { row: 2, weight } if *weight == -0.5),
        ),
        (
            "NaN row weight",
            push_weighted_err(&hidden, &[1.0, f64::NAN, 1.0, 1.0]),
            |e| {
                matches!(
                    e,
                    ElmError::NonFinite {
                        what: "row weights",
                        row: 1,
                        col: 0
                    }
                )
            },
        ),
        (
            "row weights of the wrong length",
            push_weighted_err(&hidden, &[1.0; 3]),
            |e| {
                matches!(
                    e,
                    ElmError::DimensionMismatch {
                        expected: 4,
                        found: 3,
                        ..
                    }
                )
            },
        ),
    ];
    for (name, err, ok) in cases {
        assert!(ok(&err), "{name}: got {err:?}");
    }
}

// ---------------------------------------------------------------------------------------
// Laws.

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    /// The ridge solution satisfies the normal equations (H^T H + alpha I) W = H^T Y.
    #[test]
    fn ridge_solution_satisfies_normal_equations(
        rows in 5usize..400,
        n_hidden in 1usize..60,
        log_alpha in -6.0f64..1.0,
        seed in 0u64..1000,
    ) {
        let alpha = 10f64.powf(log_alpha);
        let (x, y) = data(rows, 2, 2, seed);
        let cfg = ElmConfig::cor_lab(n_hidden).with_ridge_alpha(alpha);
        let elm = Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng(seed)).unwrap();
        let h = elm.hidden().activations(x.as_ref());
        let w = elm.output_weights().transpose().to_owned(); // R x O
        let lhs = h.transpose() * &h * &w + &w * alpha;
        let rhs = h.transpose() * &y;
        let scale = max_abs(rhs.as_ref()).max(1e-300);
        let res = max_abs((&lhs - &rhs).as_ref()) / scale;
        // Tolerance grows with the conditioning that alpha allows.
        let tol = 1e-13 * (rows as f64) * (1.0 + (rows as f64) / alpha);
        prop_assert!(res < tol, "residual {:e} > {:e}", res, tol);
    }

    /// Any split of the rows into pushes gives the same bits.
    #[test]
    fn push_granularity_does_not_change_bits(piece in 1usize..700, seed in 0u64..100) {
        let (x, y) = data(1500, 2, 1, seed);
        let cfg = ElmConfig::paper().with_n_hidden(16);
        let hidden = HiddenLayer::random(
            &cfg, InputScaling::fit(x.as_ref()).unwrap(), &mut rng(seed)).unwrap();
        let solve = |step: usize| {
            let mut acc = RidgeAccumulator::new(&hidden, 1);
            let mut a = 0;
            while a < 1500 {
                let n = step.min(1500 - a);
                acc.push(x.as_ref().subrows(a, n), y.as_ref().subrows(a, n)).unwrap();
                a += n;
            }
            acc.finish().unwrap().solve(1e-6).unwrap()
        };
        prop_assert_eq!(bits(solve(1500).as_ref()), bits(solve(piece).as_ref()));
    }
}

#[test]
fn weighted_sum_of_parts_equals_weighted_rows_and_rejects_bad_parts() {
    use elm_core::NormalEquations;
    let cfg = ElmConfig::cor_lab(30);
    let x = Mat::from_fn(300, 2, |i, j| ((i * (j + 3)) as f64 * 0.37).sin());
    let y = Mat::from_fn(300, 1, |i, _| x[(i, 0)] * x[(i, 1)]);
    let hidden = elm_core::HiddenLayer::random(
        &cfg,
        elm_core::InputScaling::fit(x.as_ref()).unwrap(),
        &mut rand_chacha::ChaCha8Rng::seed_from_u64(2),
    )
    .unwrap();
    let part = |rows: std::ops::Range<usize>| {
        let mut acc = RidgeAccumulator::new(&hidden, 1);
        acc.push(
            x.as_ref().subrows(rows.start, rows.len()),
            y.as_ref().subrows(rows.start, rows.len()),
        )
        .unwrap();
        acc.finish().unwrap()
    };
    let (a, b) = (part(0..200), part(200..300));
    let sum = NormalEquations::weighted_sum(&[(&a, 1.0), (&b, 0.3)]).unwrap();
    let weights: Vec<f64> = (0..300).map(|i| if i < 200 { 1.0 } else { 0.3 }).collect();
    let mut acc = RidgeAccumulator::new(&hidden, 1);
    acc.push_weighted(x.as_ref(), y.as_ref(), &weights).unwrap();
    let direct = acc.finish().unwrap();
    assert_eq!(sum.n_rows(), 300);
    let g = (sum.gram_lower() - direct.gram_lower()).norm_max();
    let c = (sum.cross() - direct.cross()).norm_max();
    assert!(g <= 1e-12 * direct.gram_lower().norm_max(), "{g}");
    assert!(c <= 1e-12 * direct.cross().norm_max(), "{c}");
    assert!(matches!(
        NormalEquations::weighted_sum(&[]),
        Err(ElmError::EmptyTrainingSet)
    ));
    assert!(matches!(
        NormalEquations::weighted_sum(&[(&a, -0.1)]),
        Err(ElmError::NegativeWeight { .. })
    ));
    assert!(matches!(
        NormalEquations::weighted_sum(&[(&a, f64::INFINITY)]),
        Err(ElmError::NonFinite { .. })
    ));
    let other = ElmConfig::cor_lab(31);
    let h2 = elm_core::HiddenLayer::random(
        &other,
        elm_core::InputScaling::fit(x.as_ref()).unwrap(),
        &mut rand_chacha::ChaCha8Rng::seed_from_u64(2),
    )
    .unwrap();
    let mut acc = RidgeAccumulator::new(&h2, 1);
    acc.push(x.as_ref(), y.as_ref()).unwrap();
    let c = acc.finish().unwrap();
    assert!(matches!(
        NormalEquations::weighted_sum(&[(&a, 1.0), (&c, 1.0)]),
        Err(ElmError::DimensionMismatch { .. })
    ));
}
