//! Prints the numbers quoted in `docs/frames.md`: the hand axes at q = 0, the fraction of the
//! joint box inside iKin's constraints, and position-first solves of upper and lower family
//! targets. `cargo run --release -p icub-kinematics --example frames_facts`
use glam::DVec3;
use icub_kinematics::icub::{self, Family};
use icub_kinematics::*;
use rand::{RngExt, SeedableRng};
fn main() {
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
