//! Fig. 8 and Fig. 9 right: the path, the switch extraction, the height bins, the protocol on
//! a small IK ELM, the figures.

use std::path::Path;

use glam::DVec3;
use hysteresis_experiments::ExperimentError;
use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::fig8::{self, Fig8Config};
use hysteresis_experiments::fig9_right::{self, Fig9RightConfig, PAPER_WAYPOINTS_M};
use hysteresis_experiments::robot_data::{self, RobotDataConfig, RobotSample};
use hysteresis_experiments::start::StartPosture;
use hysteresis_experiments::{model, plots_ik};
use icub_kinematics::icub::{self, Family};
use stick_tool::Stick;

use crate::scratch_dir;

fn d2() -> Vec<RobotSample> {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/datasets/robot_train.csv");
    robot_data::read_robot_csv(&path, &arm()).unwrap()
}

fn arm() -> tool_use::ArmDescription {
    ExperimentConfig::paper_arm().unwrap()
}

#[test]
fn the_path_hits_the_papers_three_points_and_is_linear_between_them() {
    let cfg = Fig9RightConfig::paper();
    cfg.validate("fig9_right").unwrap();
    let path = cfg.path();
    assert_eq!(path.len(), 101);
    for (k, w) in [(0, 0), (50, 1), (100, 2)] {
        assert_eq!(path[k], DVec3::from(PAPER_WAYPOINTS_M[w]), "step {k}");
    }
    let [a, b, c] = PAPER_WAYPOINTS_M.map(DVec3::from);
    assert!(path[25].distance((a + b) / 2.0) < 1e-15);
    assert!(path[75].distance((b + c) / 2.0) < 1e-15);
    // Equal spacing within each half.
    for k in 1..50 {
        let (d0, d1) = (path[k].distance(path[k - 1]), path[k + 1].distance(path[k]));
        assert!((d0 - d1).abs() < 1e-12, "step {k}");
    }
    // Beyond the end the path stays at its end; the parameters are (p, d) with d = -y.
    assert_eq!(cfg.path_point(150), c);
    assert_eq!(cfg.params(50), [-0.225, -0.2, 0.025, 0.0, -1.0, 0.0]);
}

#[test]
fn switch_steps_and_ranges_are_read_from_synthetic_sequences() {
    use Family::{Lower as L, Upper as U};
    fn check(families: &[Option<Family>], switch: Option<usize>, changes: usize) {
        let steps: Vec<usize> = (10..10 + families.len()).collect();
        assert_eq!(
            fig9_right::switch_step(&steps, families),
            switch,
            "{families:?}"
        );
        assert_eq!(
            fig9_right::family_changes(families),
            changes,
            "{families:?}"
        );
    }
    check(&[], None, 0);
    check(&[Some(L), Some(L), Some(L)], None, 0);
    check(&[Some(L), Some(L), Some(U), Some(U)], Some(12), 1);
    check(&[Some(U), Some(L)], Some(11), 1);
    check(&[Some(L), Some(U), Some(L), Some(U)], Some(11), 3);
    check(&[None, Some(U), None, Some(U), Some(L)], Some(14), 1);
    check(&[None, None], None, 0);
    // Backward steps (decreasing) report the path step, not the index.
    let back = [100, 99, 98, 97];
    let fam = [Some(U), Some(U), Some(L), Some(L)];
    assert_eq!(fig9_right::switch_step(&back, &fam), Some(98));

    let r = |steps: &[usize], flags: &[bool]| fig9_right::ranges(steps, flags);
    assert_eq!(
        r(&[0, 1, 2, 3, 4], &[false, true, true, false, true]),
        vec![[1, 2], [4, 4]]
    );
    assert_eq!(r(&[0, 1, 2], &[true, true, true]), vec![[0, 2]]);
    assert!(r(&[0, 1], &[false, false]).is_empty());
    assert_eq!(
        r(&[5, 4, 3, 2], &[true, true, false, true]),
        vec![[4, 5], [2, 2]]
    );
}

#[test]
fn fig8_bins_count_every_sample_once() {
    let mut data = d2();
    // Two samples beyond the bins: they go to the end bins.
    let mut low = data[0].clone();
    low.position.z = -1.0;
    low.family = Family::Upper;
    let mut high = data[0].clone();
    high.position.z = 2.0;
    high.family = Family::Lower;
    data.extend([low, high]);
    let cfg = Fig8Config::paper();
    cfg.validate("fig8").unwrap();
    let r = fig8::run(&cfg, &data);
    assert_eq!(r.n_samples, data.len());
    assert_eq!(r.n_upper + r.n_lower, data.len());
    assert_eq!(r.upper_positions_m.len(), r.n_upper);
    assert_eq!(r.bins.len(), 10);
    let binned: usize = r.bins.iter().map(|b| b.upper + b.lower).sum();
    assert_eq!(binned, data.len());
    assert_eq!(r.bins.iter().map(|b| b.upper).sum::<usize>(), r.n_upper);
    assert!(r.bins[0].upper >= 1 && r.bins[9].lower >= 1);
    for b in &r.bins {
        let (u, l) = (b.fraction_upper.unwrap(), b.fraction_lower.unwrap());
        assert!((u + l - 1.0).abs() < 1e-15);
        assert!((b.z_range_m[1] - b.z_range_m[0] - 0.05).abs() < 1e-12);
    }
    // The paper's statement on D2: the upper family lives higher than the lower one.
    assert!(r.upper_mean_z_m.unwrap() > r.lower_mean_z_m.unwrap());
    assert!(r.bins[0].fraction_lower.unwrap() > 0.5 && r.bins[9].fraction_upper.unwrap() > 0.5);
    // An empty data set: no fractions, no means, no panic.
    let empty = fig8::run(&cfg, &[]);
    assert!(empty.bins.iter().all(|b| b.fraction_upper.is_none()));
    assert_eq!(empty.upper_mean_z_m, None);
    // Bad configs name their field, and do not make `run` panic.
    for (bad, field) in [
        (
            Fig8Config {
                n_bins: 0,
                ..Fig8Config::paper()
            },
            "fig8.n_bins",
        ),
        (
            Fig8Config {
                bin_width_m: 0.0,
                ..Fig8Config::paper()
            },
            "fig8.bin_width_m",
        ),
        (
            Fig8Config {
                z_min_m: f64::NAN,
                ..Fig8Config::paper()
            },
            "fig8.z_min_m",
        ),
    ] {
        let msg = bad.validate("fig8").unwrap_err().to_string();
        assert!(msg.contains(field), "{msg}");
        let _ = fig8::run(&bad, &data);
    }
}

#[test]
fn fig9_right_config_errors_name_the_field() {
    let cases: Vec<(Fig9RightConfig, &str)> = vec![
        (
            Fig9RightConfig {
                n_path_steps: 7,
                ..Fig9RightConfig::paper()
            },
            "n_path_steps",
        ),
        (
            Fig9RightConfig {
                n_path_steps: 0,
                ..Fig9RightConfig::paper()
            },
            "n_path_steps",
        ),
        (
            Fig9RightConfig {
                grasp_axis_root: DVec3::Z,
                ..Fig9RightConfig::paper()
            },
            "grasp_axis_root",
        ),
        (
            Fig9RightConfig {
                grasp_axis_root: DVec3::ZERO,
                ..Fig9RightConfig::paper()
            },
            "grasp_axis_root",
        ),
        (
            Fig9RightConfig {
                steps_per_point: 0,
                ..Fig9RightConfig::paper()
            },
            "steps_per_point",
        ),
        (
            Fig9RightConfig {
                repeats: 0,
                ..Fig9RightConfig::paper()
            },
            "repeats",
        ),
        (
            Fig9RightConfig {
                data_radius_m: -1.0,
                ..Fig9RightConfig::paper()
            },
            "data_radius_m",
        ),
        (
            Fig9RightConfig {
                data_axis_angle_rad: 4.0,
                ..Fig9RightConfig::paper()
            },
            "data_axis_angle_rad",
        ),
        (
            Fig9RightConfig {
                start: StartPosture::Posture(vec![f64::NAN; 7]),
                ..Fig9RightConfig::paper()
            },
            "start",
        ),
        (
            Fig9RightConfig {
                waypoints_m: [[f64::INFINITY; 3]; 3],
                ..Fig9RightConfig::paper()
            },
            "waypoints_m",
        ),
    ];
    let arm = arm();
    for (cfg, field) in cases {
        let msg = cfg
            .validate_for("fig9_right", &arm)
            .unwrap_err()
            .to_string();
        assert!(msg.contains(&format!("fig9_right.{field}")), "{msg}");
    }
    // The arm-free checks alone accept a vertical grasp axis (only the arm's up says so) and
    // the arm's checks reject a start of another length.
    let vertical = Fig9RightConfig {
        grasp_axis_root: DVec3::Z,
        ..Fig9RightConfig::paper()
    };
    vertical.validate("fig9_right").unwrap();
    let short = Fig9RightConfig {
        start: StartPosture::Posture(vec![0.0; 6]),
        ..Fig9RightConfig::paper()
    };
    assert!(matches!(
        short.validate_for("fig9_right", &arm).unwrap_err(),
        ExperimentError::Posture {
            expected: 7,
            found: 6,
            ..
        }
    ));
}

/// A small IK ELM (R = 200) on 300 samples of D2.
fn small_ik_net(train: &[RobotSample]) -> state_prediction::DynamicElm {
    let mut sp = ExperimentConfig::paper().ik_net;
    sp.elm = sp.elm.with_n_hidden(200);
    model::train_ik_net(&sp, &[], train, 1).unwrap()
}

fn small_protocol() -> Fig9RightConfig {
    Fig9RightConfig {
        settle_steps: 40,
        steps_per_point: 4,
        repeats: 2,
        ..Fig9RightConfig::paper()
    }
}

#[test]
fn fig9_right_runs_deterministically_and_its_families_are_the_fk_point_axis() {
    let train: Vec<RobotSample> = d2().into_iter().take(300).collect();
    let net = small_ik_net(&train);
    let arm = arm();
    let chain = icub::left_arm_v2().unwrap();
    let cfg = small_protocol();
    let support = fig9_right::path_support(&cfg, &RobotDataConfig::paper(), &arm, &train).unwrap();
    assert_eq!(support.data_upper.len(), 101);
    assert_eq!(support.solver_lower.len(), 101);
    // The support's ranges follow from its counts.
    for k in 0..=100 {
        let both = support.data_upper[k] >= 2 && support.data_lower[k] >= 2;
        let in_range = support
            .both_in_data
            .iter()
            .any(|r| (r[0]..=r[1]).contains(&k));
        assert_eq!(both, in_range, "step {k}");
        for c in [support.solver_upper[k], support.solver_lower[k]] {
            assert!(!c.exact || c.reached);
        }
    }
    assert!(
        support.solver_lower[0].reached,
        "the path's bottom is reachable from below"
    );
    assert!(
        support.solver_upper[100].reached,
        "the path's top is reachable from above"
    );

    let r = fig9_right::run(&cfg, &net, &arm, &train, &support).unwrap();
    assert_eq!(
        r,
        fig9_right::run(&cfg, &net, &arm, &train, &support).unwrap()
    );
    assert_eq!(r.forward.steps, (0..=100).collect::<Vec<_>>());
    assert_eq!(r.backward.steps, (0..=100).rev().collect::<Vec<_>>());
    assert_eq!(r.family_forward, r.forward.family);
    assert_eq!(r.family_backward.len(), 101);
    assert_eq!(r.repeats.len(), 2);
    assert_eq!(
        r.forward_switch_step,
        fig9_right::switch_step(&r.forward.steps, &r.family_forward)
    );
    assert_eq!(
        r.backward_switch_step,
        fig9_right::switch_step(&r.backward.steps, &r.family_backward)
    );
    assert_eq!(
        r.hysteresis_steps,
        r.forward_switch_step
            .zip(r.backward_switch_step)
            .map(|(f, b)| f as i64 - b as i64)
    );
    assert_eq!(
        r.persistent,
        r.repeats
            .iter()
            .all(|x| (x.forward_switch_step, x.backward_switch_step)
                == (
                    r.repeats[0].forward_switch_step,
                    r.repeats[0].backward_switch_step
                ))
    );
    assert_eq!(r.both_in_data, support.both_in_data);

    // The protocol by hand: the lower family's mean posture, settle, then the forward sweep
    // with the posture carried over; every recorded number is FK of that posture.
    let mut q = fig9_right::start_posture(&cfg, &arm, &train).unwrap();
    assert_eq!(q, r.start_posture_rad);
    let mut trial = net.trial(&cfg.params(0));
    for _ in 0..cfg.settle_steps {
        trial.step(&mut q);
    }
    for k in 0..=100 {
        trial.set_params(&cfg.params(k));
        for _ in 0..cfg.steps_per_point {
            trial.step(&mut q);
        }
        let pose = chain.forward(&q).unwrap();
        let z = (pose.matrix3 * icub::POINT_AXIS).z;
        assert_eq!(r.forward.point_axis_z[k], z, "step {k}");
        assert_eq!(
            r.family_forward[k],
            icub::family_of(&pose.matrix3),
            "step {k}"
        );
        assert_eq!(
            r.family_forward[k],
            Some(if z > 0.0 {
                Family::Upper
            } else {
                Family::Lower
            })
        );
        assert_eq!(
            r.forward.position_error_m[k],
            pose.translation.distance(cfg.path_point(k))
        );
    }
    // A state that does not carry over (a fresh start at every point) gives other numbers
    // somewhere: the carried state is what the protocol measures.
    let fresh: Vec<f64> = (0..=100)
        .map(|k| {
            let mut q = r.start_posture_rad.clone();
            net.trial(&cfg.params(k))
                .run(&mut q, cfg.steps_per_point, 0.0);
            (chain.forward(&q).unwrap().matrix3 * icub::POINT_AXIS).z
        })
        .collect();
    assert_ne!(fresh, r.forward.point_axis_z);

    // The figures: axis labels with units, the legend, both sweeps.
    let dir = scratch_dir("ik_figs_svg");
    let path = dir.join("figures/fig9_right.svg");
    plots_ik::fig9_right_svg(&r, "test", &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"));
    for needle in [
        "forward (step 0",
        "backward (step 100",
        "point axis z",
        "path step",
        "(-0.29, -0.2, 0.29) m",
        "<polyline",
    ] {
        assert!(svg.contains(needle), "the Fig. 9 right SVG lacks {needle}");
    }
    if !r.both_in_data.is_empty() {
        assert!(svg.contains("both families in D2"));
    }
    let f8 = fig8::run(&Fig8Config::paper(), &train);
    let path = dir.join("figures/fig8.svg");
    plots_ik::fig8_svg(&f8, "test", &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    for needle in [
        "upper solution",
        "lower solution",
        "fraction upper",
        "hand height (m)",
        "x, root frame (m)",
        "y, root frame (m)",
        "<circle",
    ] {
        assert!(svg.contains(needle), "the Fig. 8 SVG lacks {needle}");
    }
}

#[test]
fn fig9_right_rejects_a_net_of_the_wrong_shape() {
    use hysteresis_experiments::dataset::{self, ToolDataConfig};
    use state_prediction::SpConfig;
    let data = dataset::generate_tool_dataset(&ToolDataConfig {
        n_samples: 30,
        ..ToolDataConfig::paper()
    });
    let mut sp = SpConfig::paper().with_dt(1.0);
    sp.elm = sp.elm.with_n_hidden(30);
    let tool_net = model::train_tool_net(&sp, &[], &Stick::paper(), &data, 1).unwrap();
    let arm = arm();
    let train: Vec<RobotSample> = d2().into_iter().take(20).collect();
    let cfg = Fig9RightConfig {
        n_path_steps: 4,
        ..Fig9RightConfig::paper()
    };
    let support = fig9_right::path_support(&cfg, &RobotDataConfig::paper(), &arm, &train).unwrap();
    let err = fig9_right::run(&cfg, &tool_net, &arm, &train, &support).unwrap_err();
    assert!(matches!(err, ExperimentError::Generation { .. }), "{err}");
    assert!(err.to_string().contains("7 states"), "{err}");
}

/// Table 1 on a small scale: 200 samples of D2, the preset's IK ELM with R = 60, its start
/// postures, the protocol capped at 200 steps.
struct SmallTable1 {
    train: Vec<RobotSample>,
    arm: tool_use::ArmDescription,
    cfg: ExperimentConfig,
    ik_net: state_prediction::SpConfig,
    start: hysteresis_experiments::table1::StartPostures,
    protocol: hysteresis_experiments::table1::Table1Config,
}

fn small_table1() -> SmallTable1 {
    let train: Vec<RobotSample> = d2().into_iter().take(200).collect();
    let arm = arm();
    let cfg = ExperimentConfig::paper();
    let mut ik_net = cfg.ik_net.clone();
    ik_net.elm = ik_net.elm.with_n_hidden(60);
    let start = hysteresis_experiments::table1::start_postures(&cfg.table1, &arm, &train).unwrap();
    let protocol = hysteresis_experiments::table1::Table1Config {
        max_steps: 200,
        ..cfg.table1.clone()
    };
    SmallTable1 {
        train,
        arm,
        cfg,
        ik_net,
        start,
        protocol,
    }
}

#[test]
fn an_ik_committee_of_one_is_the_single_net_and_table1_runs_on_any_committee() {
    use hysteresis_experiments::model::CommitteeConfig;
    use hysteresis_experiments::table1;
    let SmallTable1 {
        train,
        arm,
        cfg,
        ik_net: sp,
        start,
        protocol,
    } = small_table1();
    let starts = cfg.ik_start_sequences.as_ref().map(|s| (s, &start));
    let committee = |size| {
        let c = CommitteeConfig {
            size,
            ..CommitteeConfig::single()
        };
        let sequences = model::IkSequences {
            families: &[],
            start: starts,
            cross: None,
            revisits: None,
        };
        model::train_ik_committee(&sp, &sequences, &c, &train, 4).unwrap()
    };
    let single = model::train_ik_net_from_starts(&sp, &[], starts, &train, 4).unwrap();
    let one = committee(1);
    assert_eq!(one.nets(), std::slice::from_ref(&single));
    let samples = &train[..20];
    let a = table1::run_samples(&protocol, &single, &arm, &start, samples).unwrap();
    let b = table1::run_samples(&protocol, &one, &arm, &start, samples).unwrap();
    assert_eq!(a, b);
    // Two nets: member 1 is seed 4 + 100's net, and Table 1 runs on their mean.
    let two = committee(2);
    let second = model::train_ik_net_from_starts(&sp, &[], starts, &train, 104).unwrap();
    assert_eq!(two.nets()[1], second);
    let c = table1::run_samples(&protocol, &two, &arm, &start, samples).unwrap();
    assert_eq!(c.len(), samples.len());
    assert!(c.iter().all(|r| r.position_error_m.is_finite()));
    assert_ne!(c, a);

    // Revisits: a second pass from where the first pass's committee runs end. It changes
    // both members, deterministically, and keeps every row of the first pass.
    let weighted = |weight| model::StartSequences {
        weight,
        ..model::StartSequences::revisit_preset()
    };
    let (preset, none) = (weighted(0.3), weighted(0.0));
    let with_revisits = |r| model::IkSequences {
        families: &[],
        start: starts,
        cross: None,
        revisits: Some(model::Revisits {
            sequences: r,
            from: &start,
            max_steps: protocol.max_steps,
            tolerance_rad: protocol.tolerance_rad,
        }),
    };
    let committee = CommitteeConfig::ik_preset();
    let revisit =
        |r| model::train_ik_committee(&sp, &with_revisits(r), &committee, &train, 4).unwrap();
    let revisited = revisit(&preset);
    // One net cannot revisit: the runs are a committee's.
    assert!(matches!(
        model::train_ik_net_with(&sp, &with_revisits(&preset), &train, 4),
        Err(ExperimentError::Config { .. })
    ));
    assert_eq!(revisited, revisit(&preset));
    assert_ne!(revisited.nets()[0], two.nets()[0]);
    assert_ne!(revisited.nets()[1], two.nets()[1]);
    // Rows of weight 0 add exact zeros to the first pass's sums: its nets, bit for bit.
    assert_eq!(revisit(&none).nets(), two.nets());
}

#[test]
fn a_revisit_starts_at_the_runs_end_only_within_the_datas_diameter() {
    let sample = [0.0, 0.0, 0.0];
    // 2.9 rad away within a limit of 3: the end; 3.1 rad away, non-finite or of another
    // length: the sample.
    let near = [2.9, 0.0, 0.0];
    assert_eq!(model::revisit_start(&near, &sample, 3.0), &near);
    for end in [
        [0.0, 3.1, 0.0],
        [f64::NAN, 0.0, 0.0],
        [f64::INFINITY, 0.0, 0.0],
    ] {
        assert_eq!(model::revisit_start(&end, &sample, 3.0), &sample, "{end:?}");
    }
    assert_eq!(model::revisit_start(&[0.1, 0.1], &sample, 3.0), &sample);
    // Exactly at the limit still counts as within it.
    assert_eq!(
        model::revisit_start(&[3.0, 0.0, 0.0], &sample, 3.0),
        &[3.0, 0.0, 0.0]
    );
    // The diameter is the farthest pair's distance, whichever samples they are: here the
    // first and the third (3-4-5), not the neighbours.
    let at = |q: Vec<f64>| RobotSample {
        position: DVec3::ZERO,
        axis: DVec3::X,
        q,
        family: Family::Upper,
    };
    let data = vec![at(vec![0.0, 0.0]), at(vec![1.0, 1.0]), at(vec![3.0, 4.0])];
    assert_eq!(model::posture_diameter(&data), 5.0);
    assert_eq!(model::posture_diameter(&data[..1]), 0.0);
    assert_eq!(model::posture_diameter(&[]), 0.0);
}

#[test]
fn the_fine_stage_polishes_where_the_ik_elm_converged_and_only_within_its_radius() {
    use hysteresis_experiments::model::{CommitteeConfig, FineStage, IkRefinement};
    use hysteresis_experiments::table1;
    let SmallTable1 {
        train,
        arm,
        ik_net: coarse_sp,
        start,
        protocol,
        ..
    } = small_table1();
    let mut refinement = IkRefinement::preset();
    refinement.net.elm = refinement.net.elm.with_n_hidden(60);
    refinement.committee = CommitteeConfig::single();
    let coarse = model::train_ik_net(&coarse_sp, &[], &train, 4).unwrap();
    let fine = refinement.train(&train, 4).unwrap();
    // Its own stream: not the IK ELM of the same seed and shape.
    assert_ne!(
        fine.nets()[0].elm(),
        model::train_ik_net(&refinement.net, &[], &train, 4)
            .unwrap()
            .elm()
    );
    let samples = &train[..20];
    let plain = table1::run_samples(&protocol, &coarse, &arm, &start, samples).unwrap();
    let stage = FineStage {
        net: &fine,
        run: &refinement.run,
    };
    let refined =
        table1::run_samples_with(&protocol, &coarse, Some(stage), &arm, &start, samples).unwrap();
    for (p, r) in plain.iter().zip(&refined) {
        assert!(p.refinement.is_none());
        assert_eq!(p.coarse_position_error_m, p.position_error_m);
        // The IK ELM's run is the same; the fine stage starts where it ended.
        assert_eq!((p.steps, p.converged), (r.steps, r.converged));
        assert_eq!(r.coarse_position_error_m, p.position_error_m);
        let f = r.refinement.expect("a fine stage ran");
        assert!(f.steps >= 1 && f.steps <= refinement.run.max_steps);
        if f.kept {
            assert!(f.moved <= refinement.run.trust_radius);
        } else {
            assert_eq!(r.position_error_m, p.position_error_m);
        }
    }
    let cell = table1::summarize(&refined, Family::Upper);
    assert!(
        cell.refinement_kept
            .is_some_and(|k| (0.0..=1.0).contains(&k))
    );
    assert!(
        table1::summarize(&plain, Family::Upper)
            .refinement_kept
            .is_none()
    );
    // A trust radius below any move keeps the IK ELM's postures.
    let tight = state_prediction::Refinement {
        trust_radius: 1e-12,
        ..refinement.run.clone()
    };
    let stage = FineStage {
        net: &fine,
        run: &tight,
    };
    let kept_none =
        table1::run_samples_with(&protocol, &coarse, Some(stage), &arm, &start, samples).unwrap();
    for (p, r) in plain.iter().zip(&kept_none) {
        assert_eq!(p.position_error_m, r.position_error_m);
    }
    // A fine net of another shape is an error, not a silently wrong number.
    let tool_data = hysteresis_experiments::dataset::generate_tool_dataset(
        &hysteresis_experiments::dataset::ToolDataConfig {
            n_samples: 30,
            ..hysteresis_experiments::dataset::ToolDataConfig::paper()
        },
    );
    let mut tool_sp = state_prediction::SpConfig::paper().with_dt(1.0);
    tool_sp.elm = tool_sp.elm.with_n_hidden(30);
    let tool_net = state_prediction::Committee::from(
        model::train_tool_net(&tool_sp, &[], &Stick::paper(), &tool_data, 1).unwrap(),
    );
    let wrong = FineStage {
        net: &tool_net,
        run: &refinement.run,
    };
    let err = table1::run_samples_with(&protocol, &coarse, Some(wrong), &arm, &start, samples)
        .unwrap_err();
    assert!(err.to_string().contains("fine IK ELM"), "{err}");
}

#[test]
fn ik_refinement_errors_name_the_field() {
    let mut cfg = ExperimentConfig::paper();
    cfg.ik_refinement.as_mut().unwrap().run.trust_radius = 0.0;
    let err = cfg.validate().unwrap_err().to_string();
    assert!(
        err.contains("ik_refinement.run") && err.contains("trust_radius"),
        "{err}"
    );
    let mut cfg = ExperimentConfig::paper();
    cfg.ik_refinement.as_mut().unwrap().committee.size = 0;
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.contains("ik_refinement.committee.size"), "{err}");
    let mut cfg = ExperimentConfig::paper();
    cfg.ik_refinement = None;
    assert!(cfg.validate().is_ok());
    // The revisit sequences, by field.
    let mut cfg = ExperimentConfig::paper();
    cfg.ik_revisits = Some(model::StartSequences {
        n_steps: 1,
        ..model::StartSequences::revisit_preset()
    });
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.contains("ik_revisits.n_steps"), "{err}");
    // The tool use's fine stage is named by its own path, once.
    let mut cfg = ExperimentConfig::paper();
    cfg.tool_use.ik_refinement.as_mut().unwrap().run.max_steps = 0;
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.contains("tool_use.ik_refinement.run"), "{err}");
    assert_eq!(err.matches("ik_refinement").count(), 1, "{err}");
    cfg.tool_use.ik_refinement = None;
    assert!(cfg.validate().is_ok());
}
