//! The cartesian solver.

use glam::{DAffine3, DMat3, DVec3};
use icub_kinematics::icub::{self, Family};
use icub_kinematics::{
    Chain, IkSolution, IkTarget, JointLimits, Kinematics, KinematicsError, Orientation, Priority,
    SolverConfig, solve,
};
use proptest::prelude::*;

use crate::{random_q, rng, rotation_angle};

fn arm() -> Chain {
    icub::left_arm_v2().unwrap()
}

fn deg(values: [f64; 7]) -> Vec<f64> {
    values.iter().map(|v| v.to_radians()).collect()
}

/// A relaxed arm in front of the body (inside iKin's constraints).
fn relaxed() -> Vec<f64> {
    deg([-30.0, 30.0, 0.0, 50.0, 0.0, 0.0, 0.0])
}

fn within_limits(limits: &[JointLimits], q: &[f64]) -> bool {
    limits.iter().zip(q).all(|(l, v)| l.contains(*v))
}

/// The solution's own claims, checked against an independent FK evaluation.
fn check_claims(chain: &Chain, target: &IkTarget, solution: &IkSolution) {
    let pose = chain.forward(&solution.q).unwrap();
    let position_error = (pose.translation - target.position).length();
    assert!((position_error - solution.position_error_m).abs() < 1e-12);
    let orientation_error = match target.orientation {
        Orientation::None => 0.0,
        Orientation::Full(r) => rotation_angle(&pose.matrix3, &r),
        Orientation::Axis { tip_axis, target } => {
            (pose.matrix3 * tip_axis.normalize()).angle_between(target.normalize())
        }
    };
    assert!(
        (orientation_error - solution.orientation_error_rad).abs() < 1e-7,
        "{orientation_error} vs {}",
        solution.orientation_error_rad
    );
    assert!(within_limits(chain.limits(), &solution.q));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// For random q within the limits and iKin's constraints, solving for FK(q) from another
    /// random seed converges, and FK of the solution matches the target.
    #[test]
    fn solving_for_a_reachable_pose_recovers_it(target_seed in any::<u64>(), start_seed in any::<u64>()) {
        let chain = arm();
        let constraints = icub::left_arm_v2_constraints();
        let q_target = random_q(&mut rng(target_seed), chain.limits(), Some(&constraints));
        let seed = random_q(&mut rng(start_seed), chain.limits(), Some(&constraints));
        let goal = chain.forward(&q_target).unwrap();
        let cfg = icub::left_arm_v2_solver_config();
        let target = IkTarget::pose(&goal);
        let solution = solve(&chain, &target, &seed, &cfg).unwrap();
        prop_assert!(solution.converged, "{solution:?}");
        let reached = chain.forward(&solution.q).unwrap();
        prop_assert!((reached.translation - goal.translation).length() <= cfg.position_tolerance_m);
        prop_assert!(rotation_angle(&reached.matrix3, &goal.matrix3) <= cfg.orientation_tolerance_rad);
        prop_assert!(constraints.is_satisfied(&solution.q, 1e-9));
        check_claims(&chain, &target, &solution);
    }

    /// The same for the paper's e = (p, d): position plus the grasp axis direction.
    #[test]
    fn solving_for_a_reachable_grasp_axis_recovers_it(target_seed in any::<u64>()) {
        let chain = arm();
        let constraints = icub::left_arm_v2_constraints();
        let q_target = random_q(&mut rng(target_seed), chain.limits(), Some(&constraints));
        let goal = chain.forward(&q_target).unwrap();
        let target = IkTarget::axis(goal.translation, icub::GRASP_AXIS, goal.matrix3 * icub::GRASP_AXIS);
        for priority in [Priority::Weighted, Priority::PositionFirst] {
            let cfg = icub::left_arm_v2_solver_config().with_priority(priority);
            let solution = solve(&chain, &target, &relaxed(), &cfg).unwrap();
            prop_assert!(solution.converged, "{priority:?}: {solution:?}");
            prop_assert!(constraints.is_satisfied(&solution.q, 1e-9));
            check_claims(&chain, &target, &solution);
        }
    }
}

#[test]
fn families_give_the_expected_point_axis_sign_inside_the_constraints() {
    // Positions inside the per-family boxes of the reading notes; grasp axis along root -y.
    let chain = arm();
    let constraints = icub::left_arm_v2_constraints();
    let cfg = icub::left_arm_v2_solver_config().with_priority(Priority::PositionFirst);
    let cases: [(Family, [f64; 3]); 8] = [
        (Family::Upper, [-0.25, -0.20, 0.20]),
        (Family::Upper, [-0.30, -0.15, 0.25]),
        (Family::Upper, [-0.22, -0.25, 0.10]),
        (Family::Upper, [-0.20, -0.30, 0.05]),
        (Family::Lower, [-0.18, -0.20, -0.05]),
        (Family::Lower, [-0.15, -0.15, -0.10]),
        (Family::Lower, [-0.22, -0.25, 0.00]),
        (Family::Lower, [-0.12, -0.28, -0.12]),
    ];
    for (family, position) in cases {
        let rotation = icub::grasp_orientation(-DVec3::Y, family).unwrap();
        let target = IkTarget {
            position: DVec3::from_array(position),
            orientation: Orientation::Full(rotation),
        };
        let solution = solve(&chain, &target, &relaxed(), &cfg).unwrap();
        check_claims(&chain, &target, &solution);
        let reached = chain.forward(&solution.q).unwrap();
        assert!(
            solution.position_error_m <= cfg.position_tolerance_m,
            "{family:?} {position:?}: position not held: {solution:?}"
        );
        assert_eq!(
            icub::family_of(&reached.matrix3),
            Some(family),
            "{position:?}: point axis {}",
            reached.matrix3 * icub::POINT_AXIS
        );
        assert!(
            constraints.is_satisfied(&solution.q, 1e-9),
            "{:?}",
            solution.q
        );
    }
}

#[test]
fn position_first_holds_the_position_when_the_orientation_is_out_of_reach() {
    // A grasp axis along root +y in front of the left shoulder is out of reach (reading notes).
    let chain = arm();
    let rotation = icub::grasp_orientation(DVec3::Y, Family::Upper).unwrap();
    let target = IkTarget {
        position: DVec3::new(-0.25, -0.20, 0.10),
        orientation: Orientation::Full(rotation),
    };
    let weighted = icub::left_arm_v2_solver_config();
    let first = weighted.clone().with_priority(Priority::PositionFirst);
    let by_weight = solve(&chain, &target, &relaxed(), &weighted).unwrap();
    let by_priority = solve(&chain, &target, &relaxed(), &first).unwrap();
    for solution in [&by_weight, &by_priority] {
        check_claims(&chain, &target, solution);
        assert!(
            !solution.converged,
            "the orientation is not reachable: {solution:?}"
        );
        assert!(solution.orientation_error_rad > 0.1);
    }
    assert!(
        by_priority.position_error_m <= first.position_tolerance_m,
        "{by_priority:?}"
    );
    assert!(
        by_weight.position_error_m > 10.0 * by_priority.position_error_m,
        "the weighted compromise gives up position: {} vs {}",
        by_weight.position_error_m,
        by_priority.position_error_m
    );
}

#[test]
fn an_unreachable_position_gives_the_best_effort_and_says_so() {
    let chain = arm();
    let cfg = SolverConfig {
        max_restarts: 3,
        ..icub::left_arm_v2_solver_config()
    };
    let far = IkTarget::position(DVec3::new(-1.0, -0.2, 0.3));
    let solution = solve(&chain, &far, &relaxed(), &cfg).unwrap();
    check_claims(&chain, &far, &solution);
    assert!(!solution.converged);
    assert_eq!(solution.restarts, 3);
    // The best effort reaches toward the target: the arm is about 0.42 m long from the
    // shoulder, which sits about 0.1 m in front of x = -1 m's line... so the remaining distance
    // is below the distance from the hanging pose.
    let hanging = chain.forward(&[0.0, 0.0, 0.0, 0.1, 0.0, 0.0, 0.0]).unwrap();
    assert!(solution.position_error_m < (hanging.translation - far.position).length() - 0.2);
}

#[test]
fn solving_is_deterministic() {
    let chain = arm();
    let goal = chain
        .forward(&deg([-60.0, 40.0, 20.0, 70.0, 10.0, -20.0, 5.0]))
        .unwrap();
    let cfg = icub::left_arm_v2_solver_config().with_rng_seed(9);
    let seed = deg([0.0, 90.0, 90.0, 100.0, 40.0, 0.0, 20.0]);
    let a = solve(&chain, &IkTarget::pose(&goal), &seed, &cfg).unwrap();
    let b = solve(&chain, &IkTarget::pose(&goal), &seed, &cfg).unwrap();
    assert_eq!(a, b);
    assert!(a.converged);
}

#[test]
fn the_rest_posture_pulls_the_redundant_joints() {
    // A position-only target leaves 4 redundant degrees of freedom: with a rest posture the
    // solution ends closer to it.
    let chain = arm();
    let rest = deg([-40.0, 50.0, 30.0, 60.0, 0.0, -20.0, 0.0]);
    let target = IkTarget::position(DVec3::new(-0.25, -0.20, 0.05));
    let seed = deg([-10.0, 30.0, -20.0, 90.0, 30.0, 0.0, 20.0]);
    let distance = |q: &[f64]| -> f64 {
        q.iter()
            .zip(&rest)
            .map(|(a, b)| (a - b).powi(2))
            .sum::<f64>()
            .sqrt()
    };
    for priority in [Priority::Weighted, Priority::PositionFirst] {
        let plain = icub::left_arm_v2_solver_config().with_priority(priority);
        let pulled = plain.clone().with_rest_posture(rest.clone(), 0.5);
        let a = solve(&chain, &target, &seed, &plain).unwrap();
        let b = solve(&chain, &target, &seed, &pulled).unwrap();
        assert!(a.converged && b.converged, "{a:?} {b:?}");
        assert!(
            distance(&b.q) < 0.7 * distance(&a.q),
            "{priority:?}: {} vs {}",
            distance(&b.q),
            distance(&a.q)
        );
    }
}

#[test]
fn invalid_inputs_are_typed_errors() {
    let chain = arm();
    let cfg = icub::left_arm_v2_solver_config();
    let ok = IkTarget::position(DVec3::new(-0.2, -0.2, 0.0));
    let is_config = |e: KinematicsError| matches!(e, KinematicsError::InvalidConfig { .. });
    let is_target = |e: KinematicsError| matches!(e, KinematicsError::InvalidTarget { .. });
    assert!(matches!(
        solve(&chain, &ok, &[0.0; 6], &cfg),
        Err(KinematicsError::WrongJointCount { what: "seed", .. })
    ));
    assert!(matches!(
        solve(&chain, &ok, &[f64::NAN; 7], &cfg),
        Err(KinematicsError::NonFinite { .. })
    ));
    let bad_targets = [
        IkTarget::position(DVec3::NAN),
        IkTarget {
            position: DVec3::ZERO,
            orientation: Orientation::Full(DMat3::from_diagonal(DVec3::new(1.0, 1.0, -1.0))),
        },
        IkTarget {
            position: DVec3::ZERO,
            orientation: Orientation::Full(DMat3::from_diagonal(DVec3::splat(2.0))),
        },
        IkTarget::axis(DVec3::ZERO, DVec3::ZERO, DVec3::X),
        IkTarget::axis(DVec3::ZERO, DVec3::X, DVec3::INFINITY),
    ];
    for target in bad_targets {
        assert!(
            is_target(solve(&chain, &target, &[0.0; 7], &cfg).unwrap_err()),
            "{target:?}"
        );
    }
    let bad_configs = [
        SolverConfig {
            position_tolerance_m: -1.0,
            ..cfg.clone()
        },
        SolverConfig {
            orientation_tolerance_rad: f64::NAN,
            ..cfg.clone()
        },
        SolverConfig {
            max_iterations: 0,
            ..cfg.clone()
        },
        cfg.clone().with_rest_posture(vec![0.0; 3], 0.1),
        cfg.clone().with_rest_posture(vec![0.0; 7], 2.0),
        SolverConfig::default().with_constraints(
            icub_kinematics::LinearConstraints::new().with_row(vec![1.0; 3], 0.0),
        ),
        SolverConfig::default().with_constraints(
            icub_kinematics::LinearConstraints::new().with_row(vec![0.0; 7], 0.0),
        ),
    ];
    for bad in bad_configs {
        assert!(
            is_config(solve(&chain, &ok, &[0.0; 7], &bad).unwrap_err()),
            "{bad:?}"
        );
    }
    // The schedule's constants, each refused with its name.
    type Spoil = fn(&mut SolverConfig);
    let schedule: [(&str, Spoil); 8] = [
        ("damping_decrease", |c| c.damping_decrease = 1.0),
        ("damping_increase", |c| c.damping_increase = 0.5),
        ("damping_scale_min", |c| c.damping_scale_min = 0.0),
        ("damping_scale_max", |c| c.damping_scale_max = 1e-4),
        ("min_relative_decrease", |c| {
            c.min_relative_decrease = f64::NAN
        }),
        ("bound_tolerance", |c| c.bound_tolerance = -1e-10),
        ("stall_steps", |c| c.stall_steps = 0),
        ("active_set_passes", |c| c.active_set_passes = 0),
    ];
    for (name, spoil) in schedule {
        let mut bad = cfg.clone();
        spoil(&mut bad);
        let e = solve(&chain, &ok, &[0.0; 7], &bad).unwrap_err();
        assert!(
            matches!(&e, KinematicsError::InvalidConfig { field, .. } if *field == name),
            "{name}: {e}"
        );
    }
}

#[test]
fn solver_config_round_trips_through_json_with_defaults_filled_in() {
    let cfg = icub::left_arm_v2_solver_config().with_priority(Priority::PositionFirst);
    let text = serde_json::to_string(&cfg).unwrap();
    let back: SolverConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(back, cfg);
    let partial: SolverConfig =
        serde_json::from_str(r#"{"priority":"position_first","max_restarts":2}"#).unwrap();
    assert_eq!(partial.priority, Priority::PositionFirst);
    assert_eq!(partial.max_restarts, 2);
    assert_eq!(
        partial.max_iterations,
        SolverConfig::default().max_iterations
    );
    assert!(serde_json::from_str::<SolverConfig>(r#"{"no_such_field":1}"#).is_err());
}

/// An analytic planar arm (three unit... revolute joints about z, links of 0.3, 0.2, 0.1 m):
/// another implementor of [`Kinematics`], with closed-form FK and Jacobian.
struct PlanarArm {
    limits: Vec<JointLimits>,
}

const PLANAR_LINKS: [f64; 3] = [0.3, 0.2, 0.1];

impl Kinematics for PlanarArm {
    fn dof(&self) -> usize {
        3
    }
    fn limits(&self) -> &[JointLimits] {
        &self.limits
    }
    fn forward(&self, q: &[f64]) -> Result<DAffine3, KinematicsError> {
        if q.len() != 3 {
            return Err(KinematicsError::WrongJointCount {
                what: "q",
                expected: 3,
                got: q.len(),
            });
        }
        let mut angle = 0.0;
        let mut p = DVec3::ZERO;
        for (length, value) in PLANAR_LINKS.iter().zip(q) {
            angle += value;
            p += DVec3::new(angle.cos(), angle.sin(), 0.0) * *length;
        }
        Ok(DAffine3::from_mat3_translation(
            DMat3::from_rotation_z(angle),
            p,
        ))
    }
    fn jacobian(&self, q: &[f64], jacobian: &mut [[f64; 6]]) -> Result<DAffine3, KinematicsError> {
        let tip = self.forward(q)?;
        let mut angle = 0.0;
        let mut joint = DVec3::ZERO;
        for (j, (length, value)) in PLANAR_LINKS.iter().zip(q).enumerate() {
            let r = tip.translation - joint;
            jacobian[j] = [-r.y, r.x, 0.0, 0.0, 0.0, 1.0];
            angle += value;
            joint += DVec3::new(angle.cos(), angle.sin(), 0.0) * *length;
        }
        Ok(tip)
    }
}

#[test]
fn the_solver_works_for_any_kinematics_implementor() {
    let planar = PlanarArm {
        limits: vec![
            JointLimits {
                lower: -3.0,
                upper: 3.0
            };
            3
        ],
    };
    let cfg = SolverConfig::default();
    // An implementor whose limits do not match its dof is an error, not a panic; so is a huge
    // (but valid) limit span when restarts sample from it.
    let broken = PlanarArm {
        limits: planar.limits[..2].to_vec(),
    };
    let target = IkTarget::position(DVec3::new(0.4, 0.2, 0.0));
    assert!(matches!(
        solve(&broken, &target, &[0.0; 3], &cfg),
        Err(KinematicsError::WrongJointCount { .. })
    ));
    let wide = PlanarArm {
        limits: vec![
            JointLimits {
                lower: -1e308,
                upper: 1e308
            };
            3
        ],
    };
    let far = IkTarget::position(DVec3::new(5.0, 0.0, 0.0));
    let best = solve(
        &wide,
        &far,
        &[0.0; 3],
        &SolverConfig {
            max_restarts: 3,
            ..cfg.clone()
        },
    )
    .unwrap();
    assert!(!best.converged);
    // (target position, planar orientation angle or none)
    let cases = [
        (DVec3::new(0.4, 0.2, 0.0), None),
        (DVec3::new(0.0, 0.5, 0.0), None),
        (DVec3::new(0.3, 0.3, 0.0), Some(1.0)),
        (DVec3::new(-0.2, 0.1, 0.0), Some(2.5)),
    ];
    for (position, angle) in cases {
        let target = match angle {
            None => IkTarget::position(position),
            Some(a) => IkTarget {
                position,
                orientation: Orientation::Full(DMat3::from_rotation_z(a)),
            },
        };
        let solution = solve(&planar, &target, &[0.1, 0.1, 0.1], &cfg).unwrap();
        assert!(solution.converged, "{position} {angle:?}: {solution:?}");
        let reached = planar.forward(&solution.q).unwrap();
        assert!((reached.translation - position).length() <= cfg.position_tolerance_m);
    }
}
