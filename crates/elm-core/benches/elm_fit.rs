//! `elm_fit/28000x500`: full training (scaling, hidden layer, normal equations, solve) of an
//! ELM with I = 12, R = 500, O = 6 on 28,000 seeded rows. `hidden_activations/1024x1000`: the
//! hidden layer of one ridge block (1024 rows, I = 12, R = 1000), pre-activations and Fermi.
//! `ridge_block/1024x1000`: one whole block of the normal equations (its activations and the
//! lower triangle of `[H Y]^T [H Y]`, 1024 x 1006, about 1.04e9 multiply-adds), the reference
//! for this machine's speed in `docs/PERFORMANCE.md`.

#![allow(missing_docs)]

use criterion::{Criterion, criterion_group, criterion_main};
use elm_core::{Elm, ElmConfig, HiddenLayer, InputScaling, RidgeAccumulator};
use faer::Mat;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn data(rows: usize, n_in: usize, n_out: usize) -> (Mat<f64>, Mat<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let x = Mat::from_fn(rows, n_in, |_, _| rng.random_range(-1.0_f64..1.0));
    let y = Mat::from_fn(rows, n_out, |i, o| {
        let v: f64 = x[(i, o)] * 2.0 + x[(i, o + n_out)];
        v.sin()
    });
    (x, y)
}

fn bench_fit(c: &mut Criterion) {
    let (x, y) = data(28_000, 12, 6);
    let cfg = ElmConfig::paper().with_n_hidden(500);
    let mut group = c.benchmark_group("elm_fit");
    group.sample_size(10);
    group.bench_function("28000x500", |b| {
        b.iter(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            Elm::fit(&cfg, x.as_ref(), y.as_ref(), &mut rng).unwrap()
        })
    });
    group.finish();
}

fn bench_activations(c: &mut Criterion) {
    let (x, _) = data(1024, 12, 6);
    let cfg = ElmConfig::paper().with_n_hidden(1000);
    let scaling = InputScaling::fit(x.as_ref()).unwrap();
    let hidden = HiddenLayer::random(&cfg, scaling, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
    let mut h = Mat::zeros(1024, 1000);
    c.bench_function("hidden_activations/1024x1000", |b| {
        b.iter(|| hidden.activations_into(x.as_ref(), h.as_mut()))
    });
}

fn bench_ridge_block(c: &mut Criterion) {
    let (x, y) = data(1024, 12, 6);
    let cfg = ElmConfig::paper().with_n_hidden(1000);
    let scaling = InputScaling::fit(x.as_ref()).unwrap();
    let hidden = HiddenLayer::random(&cfg, scaling, &mut ChaCha8Rng::seed_from_u64(1)).unwrap();
    let mut group = c.benchmark_group("ridge_block");
    group.sample_size(10);
    group.bench_function("1024x1000", |b| {
        b.iter(|| {
            let mut acc = RidgeAccumulator::new(&hidden, 6);
            acc.push(x.as_ref(), y.as_ref()).unwrap();
            acc.finish().unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench_fit, bench_activations, bench_ridge_block);
criterion_main!(benches);
