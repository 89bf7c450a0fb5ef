//! `sp_train/1000`: SP synthesis plus training, N = 1000 samples (28,000 rows), P = X = 6,
//! R = 500. `elm_step/500`: one closed-loop step of Eq. 2 (6 parameters + 6 state, R = 500,
//! O = 6) through a per-trial context. `committee_step/3x500`, `/5x500`: the same step for a
//! committee of three or five such nets (the mean of their velocities; five is the tool-ELM
//! preset's committee), through the same `Trial`. `refine/2x500_20`: one `Refinement` of a
//! committee of two such nets, at most 20 steps from a perturbed start (the fine IK stage's
//! step limit; its trial is set up inside, as a protocol does per run).

#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use elm_core::ElmConfig;
use faer::Mat;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use state_prediction::{Committee, Refinement, SpConfig, train};

fn samples(n: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let p = Mat::from_fn(n, 6, |_, _| rng.random_range(-1.0_f64..1.0));
    let x = Mat::from_fn(n, 6, |i, j| {
        let v: f64 = p[(i, j)] + 0.5 * p[(i, (j + 1) % 6)];
        v.sin()
    });
    (p, x)
}

fn cfg() -> SpConfig {
    SpConfig::paper().with_elm(ElmConfig::paper().with_n_hidden(500))
}

fn bench_train(c: &mut Criterion) {
    let (p, x) = samples(1000, 11);
    let cfg = cfg();
    let mut group = c.benchmark_group("sp_train");
    group.sample_size(10);
    group.bench_function("1000", |b| {
        b.iter(|| {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            train(&cfg, p.as_ref(), x.as_ref(), &mut rng).unwrap()
        })
    });
    group.finish();
}

fn bench_step(c: &mut Criterion) {
    let (p, x) = samples(200, 12);
    let net = train(
        &cfg(),
        p.as_ref(),
        x.as_ref(),
        &mut ChaCha8Rng::seed_from_u64(2),
    )
    .unwrap();
    let mut trial = net.trial(&first_params(&p));
    bench_stepper(c, "elm_step", "500", &x, |state| trial.step(state));
}

/// The parameters of the first sample.
fn first_params(p: &Mat<f64>) -> Vec<f64> {
    (0..6).map(|j| p[(0, j)]).collect()
}

/// Times `step` from near the first sample, restarting there once it has converged.
fn bench_stepper(
    c: &mut Criterion,
    group: &str,
    name: &str,
    x: &Mat<f64>,
    mut step: impl FnMut(&mut [f64]) -> f64,
) {
    let start: Vec<f64> = (0..6).map(|j| x[(0, j)] + 0.03).collect();
    let mut state = start.clone();
    let mut group = c.benchmark_group(group);
    group.bench_function(name, |b| {
        b.iter(|| {
            let norm = step(black_box(&mut state));
            if norm < 1e-12 {
                state.copy_from_slice(&start);
            }
            norm
        })
    });
    group.finish();
}

/// A committee of `m` nets of seeds 2, 3, ... on the samples `(p, x)`.
fn committee(p: &Mat<f64>, x: &Mat<f64>, m: u64) -> Committee {
    let nets = (2..2 + m)
        .map(|seed| {
            train(
                &cfg(),
                p.as_ref(),
                x.as_ref(),
                &mut ChaCha8Rng::seed_from_u64(seed),
            )
            .unwrap()
        })
        .collect();
    Committee::new(nets).unwrap()
}

fn bench_committee_step(c: &mut Criterion) {
    let (p, x) = samples(200, 12);
    // M = 3 and M = 5 (the tool-ELM preset's committee).
    for m in [3u64, 5] {
        let committee = committee(&p, &x, m);
        let mut trial = committee.trial(&first_params(&p));
        let name = format!("{m}x500");
        bench_stepper(c, "committee_step", &name, &x, |state| trial.step(state));
    }
}

fn bench_refine(c: &mut Criterion) {
    let (p, x) = samples(200, 12);
    let committee = committee(&p, &x, 2);
    let refinement = Refinement {
        max_steps: 20,
        tolerance: 1e-12,
        trust_radius: 1.0,
    };
    let params = first_params(&p);
    let start: Vec<f64> = (0..6).map(|j| x[(0, j)] + 0.03).collect();
    let (mut state, mut scratch) = (start.clone(), vec![0.0; 6]);
    let mut group = c.benchmark_group("refine");
    group.bench_function("2x500_20", |b| {
        b.iter(|| {
            state.copy_from_slice(&start);
            refinement.refine(&committee, &params, black_box(&mut state), &mut scratch)
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_train,
    bench_step,
    bench_committee_step,
    bench_refine
);
criterion_main!(benches);
