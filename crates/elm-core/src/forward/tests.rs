use faer::Mat;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::*;
use crate::simd4::Portable;
use crate::{ElmConfig, fermi};

/// The forward pass written out in the order the module docs define, one value at a time.
fn reference(elm: &Elm, u: &[f64]) -> Vec<f64> {
    let layer = &elm.hidden;
    let r = layer.n_hidden();
    // Pre-activations: the fixed inputs first (as `partial_input` adds them), then the rest,
    // each input in order, one fused multiply-add per term.
    let h: Vec<f64> = (0..r)
        .map(|j| {
            let mut a = layer.b_eff[j];
            for (i, ui) in u.iter().enumerate() {
                a = layer.w_eff[i * r + j].mul_add(*ui, a);
            }
            fermi(a)
        })
        .collect();
    let groups = r.div_ceil(GROUP);
    (0..elm.n_outputs())
        .map(|o| {
            let row = &elm.w_out_t[o * r..(o + 1) * r];
            let w = |j: usize| if j < r { row[j] } else { 0.0 };
            let hv = |j: usize| if j < r { h[j] } else { 0.5 };
            let mut a = [0.0_f64; 4];
            for g in 0..groups {
                for (l, al) in a.iter_mut().enumerate() {
                    let (j0, j1) = (g * GROUP + l, g * GROUP + 4 + l);
                    *al += w(j1).mul_add(hv(j1), w(j0) * hv(j0));
                }
            }
            (a[0] + a[1]) + (a[2] + a[3])
        })
        .collect()
}

fn model(n_hidden: usize, n_in: usize, n_out: usize, seed: u64) -> Elm {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let x = Mat::from_fn(60, n_in, |_, _| rng.random_range(-1.0_f64..1.0));
    let y = Mat::from_fn(60, n_out, |i, o| (x[(i, 0)] * (o as f64 + 1.0)).sin());
    let cfg = ElmConfig::paper()
        .with_n_hidden(n_hidden)
        .with_ridge_alpha(1e-6);
    Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng).unwrap()
}

#[test]
fn every_path_gives_the_documented_bits() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for &r in &[1, 4, 7, 8, 9, 15, 16, 17, 24, 41, 500] {
        for &n_out in &[1, 2, 3, 5, 6, 7, 8, 9, 10, 12, 13, 17] {
            let elm = model(r, 5, n_out, (r * 100 + n_out) as u64);
            let u: Vec<f64> = (0..5).map(|_| rng.random_range(-1.5..1.5)).collect();
            let want = reference(&elm, &u);
            let mut scratch = elm.scratch();
            let mut out = vec![0.0; n_out];
            // The dispatched path (AVX2 registers on a CPU that has them).
            elm.predict_into(&u, &mut out, &mut scratch);
            for (o, (got, w)) in out.iter().zip(&want).enumerate() {
                assert_eq!(got.to_bits(), w.to_bits(), "R {r}, O {n_out}, output {o}");
            }
            // With the first two inputs fixed.
            let partial = elm.partial_input(&u[..2]);
            let mut out_p = vec![0.0; n_out];
            elm.predict_with_partial_into(&partial, &u[2..], &mut out_p, &mut scratch);
            assert_eq!(out_p, out, "R {r}, O {n_out}: partial input");
            // The array path, whatever this CPU has.
            let mut out_a = vec![0.0; n_out];
            let mut h = vec![0.0; r];
            Forward {
                elm: &elm,
                start: &elm.hidden.b_eff,
                first: 0,
                rest: &u,
                out: &mut out_a,
                h: &mut h,
            }
            .sweep(Portable);
            assert_eq!(out_a, out, "R {r}, O {n_out}: arrays");
        }
    }
}
