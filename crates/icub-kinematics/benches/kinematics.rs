//! FK, Jacobian and IK of the iCub left arm v2 fixture, this crate against the `k` crate on the
//! same URDF. Seeded inputs; the IK benches first print their success rate over a fixed set of
//! reachable full-pose targets (FK of random q inside the limits and iKin's constraints) from
//! random seeds, with the acceptance 0.1 mm and 0.1 deg checked by an independent FK.

#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Instant;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{DAffine3, DMat3, DVec3};
use icub_kinematics::{Chain, IkTarget, JointLimits, LinearConstraints, icub, solve};
use k::prelude::InverseKinematicsSolver;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N_SAMPLES: usize = 1000;
const POSITION_ACCEPT_M: f64 = 1e-4;
const ANGLE_ACCEPT_DEG: f64 = 0.1;

fn fixture_path() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(icub::LEFT_ARM_V2_FIXTURE_PATH)
}

fn random_q(rng: &mut ChaCha8Rng, limits: &[JointLimits], c: &LinearConstraints) -> Vec<f64> {
    loop {
        let q: Vec<f64> = limits
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        if c.is_satisfied(&q, 0.0) {
            return q;
        }
    }
}

struct Problems {
    configurations: Vec<Vec<f64>>,
    targets: Vec<DAffine3>,
    seeds: Vec<Vec<f64>>,
}

fn problems(chain: &Chain) -> Problems {
    let constraints = icub::left_arm_v2_constraints();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut p = Problems {
        configurations: Vec::new(),
        targets: Vec::new(),
        seeds: Vec::new(),
    };
    for _ in 0..N_SAMPLES {
        let q = random_q(&mut rng, chain.limits(), &constraints);
        p.targets.push(chain.forward(&q).unwrap());
        p.configurations.push(q);
        p.seeds
            .push(random_q(&mut rng, chain.limits(), &constraints));
    }
    p
}

fn angle_between(a: &DMat3, b: &DMat3) -> f64 {
    let r = *a * b.transpose();
    let cos = ((r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) / 2.0).clamp(-1.0, 1.0);
    let sin = 0.5
        * DVec3::new(
            r.y_axis.z - r.z_axis.y,
            r.z_axis.x - r.x_axis.z,
            r.x_axis.y - r.y_axis.x,
        )
        .length();
    sin.atan2(cos)
}

fn accepted(chain: &Chain, q: &[f64], target: &DAffine3) -> bool {
    let reached = chain.forward(q).unwrap();
    (reached.translation - target.translation).length() <= POSITION_ACCEPT_M
        && angle_between(&reached.matrix3, &target.matrix3).to_degrees() <= ANGLE_ACCEPT_DEG
}

fn report(name: &str, successes: usize, times_us: &mut [f64], extra: &str) {
    times_us.sort_by(f64::total_cmp);
    let n = times_us.len();
    println!(
        "{name}: success {:.1} % ({successes}/{n}) within {} mm and {ANGLE_ACCEPT_DEG} deg; \
         time per solve median {:.1} us, p90 {:.1} us, max {:.1} us{extra}",
        100.0 * successes as f64 / n as f64,
        POSITION_ACCEPT_M * 1e3,
        times_us[n / 2],
        times_us[n * 9 / 10],
        times_us[n - 1],
    );
}

fn k_arm() -> k::SerialChain<f64> {
    let chain = k::Chain::<f64>::from_urdf_file(fixture_path()).unwrap();
    let end = chain
        .find(&format!("{}_fixed_joint", icub::TIP_LINK))
        .unwrap();
    let arm = k::SerialChain::from_end(end);
    assert_eq!(arm.dof(), 7);
    arm
}

fn to_isometry(pose: &DAffine3) -> k::Isometry3<f64> {
    let q = glam::DQuat::from_mat3(&pose.matrix3);
    let t = pose.translation;
    k::Isometry3::from_parts(
        k::Translation3::new(t.x, t.y, t.z),
        k::UnitQuaternion::from_quaternion(k::nalgebra::Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}

fn benches(c: &mut Criterion) {
    let chain = icub::left_arm_v2().unwrap();
    let p = problems(&chain);
    let arm = k_arm();
    // Both libraries agree on the fixture (sanity check of the peer setup).
    for (q, target) in p.configurations.iter().zip(&p.targets).take(20) {
        arm.set_joint_positions_unchecked(q);
        let t = arm.end_transform().translation.vector;
        assert!((DVec3::new(t.x, t.y, t.z) - target.translation).length() < 1e-12);
    }

    let mut group = c.benchmark_group("fk");
    let mut i = 0;
    group.bench_function("icub_left_arm", |b| {
        b.iter(|| {
            i = (i + 1) % N_SAMPLES;
            black_box(chain.forward(black_box(&p.configurations[i])).unwrap())
        })
    });
    group.bench_function("k", |b| {
        b.iter(|| {
            i = (i + 1) % N_SAMPLES;
            arm.set_joint_positions_unchecked(black_box(&p.configurations[i]));
            black_box(arm.end_transform())
        })
    });
    group.finish();

    let mut group = c.benchmark_group("jacobian");
    let mut jac = [[0.0; 6]; 7];
    group.bench_function("icub_left_arm", |b| {
        b.iter(|| {
            i = (i + 1) % N_SAMPLES;
            black_box(
                chain
                    .jacobian(black_box(&p.configurations[i]), &mut jac)
                    .unwrap(),
            );
            black_box(&jac);
        })
    });
    group.bench_function("k", |b| {
        b.iter(|| {
            i = (i + 1) % N_SAMPLES;
            arm.set_joint_positions_unchecked(black_box(&p.configurations[i]));
            black_box(k::jacobian(&arm))
        })
    });
    group.finish();

    // Success rates over the whole problem set, timed one solve at a time.
    let cfg = icub::left_arm_v2_solver_config();
    let mut successes = 0;
    let mut times = Vec::with_capacity(N_SAMPLES);
    let mut restarts = 0;
    let mut iterations = 0;
    for (target, seed) in p.targets.iter().zip(&p.seeds) {
        let start = Instant::now();
        let solution = solve(&chain, &IkTarget::pose(target), seed, &cfg).unwrap();
        times.push(start.elapsed().as_secs_f64() * 1e6);
        restarts += solution.restarts;
        iterations += solution.iterations;
        let inside = cfg
            .constraints
            .as_ref()
            .is_none_or(|c| c.is_satisfied(&solution.q, 1e-9));
        if accepted(&chain, &solution.q, target) && inside {
            successes += 1;
        }
    }
    report(
        "ik/icub_left_arm",
        successes,
        &mut times,
        &format!(
            "; mean {:.1} iterations, {:.2} restarts per solve; iKin constraints kept",
            iterations as f64 / N_SAMPLES as f64,
            restarts as f64 / N_SAMPLES as f64
        ),
    );
    let k_solver = k::JacobianIkSolver::new(1e-4, ANGLE_ACCEPT_DEG.to_radians(), 0.5, 100);
    let mut successes = 0;
    let mut times = Vec::with_capacity(N_SAMPLES);
    for (target, seed) in p.targets.iter().zip(&p.seeds) {
        let goal = to_isometry(target);
        let start = Instant::now();
        arm.set_joint_positions_unchecked(seed);
        let result = k_solver.solve(&arm, &goal);
        times.push(start.elapsed().as_secs_f64() * 1e6);
        if result.is_ok() && accepted(&chain, &arm.joint_positions(), target) {
            successes += 1;
        }
    }
    report(
        "ik/k",
        successes,
        &mut times,
        "; k::JacobianIkSolver(1e-4 m, 0.1 deg, 0.5, 100 tries), joint limits only",
    );

    let mut group = c.benchmark_group("ik");
    group.bench_function("icub_left_arm", |b| {
        b.iter(|| {
            i = (i + 1) % N_SAMPLES;
            black_box(solve(&chain, &IkTarget::pose(&p.targets[i]), &p.seeds[i], &cfg).unwrap())
        })
    });
    group.bench_function("k", |b| {
        b.iter(|| {
            i = (i + 1) % N_SAMPLES;
            arm.set_joint_positions_unchecked(&p.seeds[i]);
            black_box(k_solver.solve(&arm, &to_isometry(&p.targets[i])).is_ok())
        })
    });
    group.finish();
}

criterion_group!(kinematics, benches);
criterion_main!(kinematics);
