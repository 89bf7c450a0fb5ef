//! Prints the numbers quoted in `docs/frames.md`: the hand axes at q = 0, the fraction of the
//! joint box inside iKin's constraints, and position-first solves of upper and lower family
//! targets; with `--reachability`, the exact-pose reachability of the notes' box.
//! `cargo run --release -p icub-kinematics --example frames_facts [-- --reachability]`
use glam::DVec3;
use icub_kinematics::icub::{self, Family};
use icub_kinematics::*;
use rand::{RngExt, SeedableRng};
fn main() {
    if std::env::args().any(|a| a == "--reachability") {
        reachability();
        return;
    }
    let arm = icub::left_arm_v2().unwrap();
    let p0 = arm.forward(&[0.0; 7]).unwrap();
    println!("q=0 position {:?}", p0.translation);
    println!(
        "q=0 hand x {:?} y {:?} z {:?}",
        p0.matrix3.x_axis, p0.matrix3.y_axis, p0.matrix3.z_axis
    );
    let c = icub::left_arm_v2_constraints();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let n = 200000;
    let mut inside = 0;
    for _ in 0..n {
        let q: Vec<f64> = arm
            .limits()
            .iter()
            .map(|l| rng.random_range(l.lower..l.upper))
            .collect();
        if c.is_satisfied(&q, 0.0) {
            inside += 1;
        }
    }
    println!("fraction inside constraints {}", inside as f64 / n as f64);
    let relaxed: Vec<f64> = [-30.0f64, 30.0, 0.0, 50.0, 0.0, 0.0, 0.0]
        .iter()
        .map(|v| v.to_radians())
        .collect();
    println!(
        "relaxed pose {:?}",
        arm.forward(&relaxed).unwrap().translation
    );
    let cfg = icub::left_arm_v2_solver_config().with_priority(Priority::PositionFirst);
    for (fam, p) in [
        (Family::Upper, [-0.25, -0.20, 0.20]),
        (Family::Upper, [-0.30, -0.15, 0.25]),
        (Family::Upper, [-0.22, -0.25, 0.10]),
        (Family::Upper, [-0.20, -0.30, 0.05]),
        (Family::Lower, [-0.18, -0.20, -0.05]),
        (Family::Lower, [-0.15, -0.15, -0.10]),
        (Family::Lower, [-0.22, -0.25, 0.0]),
        (Family::Lower, [-0.12, -0.28, -0.12]),
    ] {
        let r = icub::grasp_orientation(-DVec3::Y, fam).unwrap();
        let t = IkTarget {
            position: DVec3::from_array(p),
            orientation: Orientation::Full(r),
        };
        let t0 = std::time::Instant::now();
        let s = solve(&arm, &t, &relaxed, &cfg).unwrap();
        let el = t0.elapsed();
        let pose = arm.forward(&s.q).unwrap();
        println!(
            "{fam:?} {p:?}: conv {} pos {:.2e} ori {:.2} deg, point z {:.3}, grasp {:.3?}, iters {} restarts {} time {:?}",
            s.converged,
            s.position_error_m,
            s.orientation_error_rad.to_degrees(),
            (pose.matrix3 * icub::POINT_AXIS).z,
            pose.matrix3 * icub::GRASP_AXIS,
            s.iterations,
            s.restarts,
            el
        );
    }
    let r = icub::grasp_orientation(DVec3::Y, Family::Upper).unwrap();
    let t = IkTarget {
        position: DVec3::new(-0.25, -0.2, 0.1),
        orientation: Orientation::Full(r),
    };
    for pr in [Priority::Weighted, Priority::PositionFirst] {
        let c2 = icub::left_arm_v2_solver_config().with_priority(pr);
        let t0 = std::time::Instant::now();
        let s = solve(&arm, &t, &relaxed, &c2).unwrap();
        println!(
            "+y unreachable {pr:?}: pos {:.2e} ori {:.2} deg iters {} restarts {} time {:?}",
            s.position_error_m,
            s.orientation_error_rad.to_degrees(),
            s.iterations,
            s.restarts,
            t0.elapsed()
        );
    }
}

/// With `--reachability`: the fraction of exact poses (position uniform in the reading notes'
/// box x [-0.35, -0.10], y [-0.35, -0.05], z [-0.15, 0.35]; grasp axis within 30 deg of +y or -y;
/// psi = +-45 deg) that the weighted solver reaches within tolerance, with 10 restarts. A lower
/// bound: a pose the solver misses may still exist.
fn reachability() {
    let arm = icub::left_arm_v2().unwrap();
    let cfg = SolverConfig {
        max_restarts: 10,
        ..icub::left_arm_v2_solver_config()
    };
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let relaxed: Vec<f64> = [-30.0f64, 30.0, 0.0, 50.0, 0.0, 0.0, 0.0]
        .iter()
        .map(|v| v.to_radians())
        .collect();
    let n = 1000;
    let mut reached = [[0usize; 2]; 2]; // [family][axis sign]
    let mut drawn = [[0usize; 2]; 2];
    for _ in 0..n {
        let p = DVec3::new(
            rng.random_range(-0.35..-0.10),
            rng.random_range(-0.35..-0.05),
            rng.random_range(-0.15..0.35),
        );
        let sign = usize::from(rng.random_bool(0.5));
        let centre = if sign == 0 { DVec3::Y } else { -DVec3::Y };
        // Uniform direction within 30 deg of the centre.
        let cos_max = 30f64.to_radians().cos();
        let cos_t = rng.random_range(cos_max..1.0);
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let sin_t = (1.0 - cos_t * cos_t).sqrt();
        let (u, v) = centre.any_orthonormal_pair();
        let d = centre * cos_t + (u * phi.cos() + v * phi.sin()) * sin_t;
        let family_idx = usize::from(rng.random_bool(0.5));
        let family = if family_idx == 0 {
            Family::Upper
        } else {
            Family::Lower
        };
        let Ok(r) = icub::grasp_orientation(d, family) else {
            continue;
        };
        drawn[family_idx][sign] += 1;
        let t = IkTarget {
            position: p,
            orientation: Orientation::Full(r),
        };
        if solve(&arm, &t, &relaxed, &cfg).unwrap().converged {
            reached[family_idx][sign] += 1;
        }
    }
    for (family_idx, name) in ["upper", "lower"].iter().enumerate() {
        for (sign, axis) in ["+y", "-y"].iter().enumerate() {
            println!(
                "exact {name} poses, grasp axis near {axis}: {}/{} reached",
                reached[family_idx][sign], drawn[family_idx][sign]
            );
        }
    }
    let total: usize = reached.iter().flatten().sum();
    let all: usize = drawn.iter().flatten().sum();
    println!(
        "exact poses reached: {total}/{all} = {:.1} %",
        100.0 * total as f64 / all as f64
    );
}
