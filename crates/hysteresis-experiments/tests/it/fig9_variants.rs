//! Fig. 9 left: repeated sweeps, the variant comparison and the rule that picks one.

use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::dataset::{self, ToolDataConfig};
use hysteresis_experiments::fig7::{Fig7Result, SolutionStats};
use hysteresis_experiments::fig9::{
    self, Fig9LeftConfig, Switches, VariantChoice, VariantRun, VariantSummary,
};
use hysteresis_experiments::model;
use hysteresis_experiments::stats::MeanStd;
use stick_tool::Stick;

fn fig7_with(within: f64, orientation_deg: f64) -> Fig7Result {
    let s = SolutionStats {
        trials: 50,
        position_cm: MeanStd {
            mean: 0.4,
            std: 0.1,
        },
        orientation_deg: MeanStd {
            mean: orientation_deg,
            std: 0.1,
        },
    };
    Fig7Result {
        left: s,
        right: s,
        within_1cm_1deg: within,
        morphology_violations: 0.0,
        beyond_ends: 0.0,
    }
}

fn run(seed: u64, fwd: Option<f64>, bwd: Option<f64>, persistent: bool, within: f64) -> VariantRun {
    let sw = Switches {
        forward_m: fwd,
        backward_m: bwd,
    };
    VariantRun {
        seed,
        fig7: fig7_with(within, 1.0 - within),
        repeats: vec![sw; 3],
        max_drift_m: persistent.then_some(0.0),
        persistent,
    }
}

#[test]
fn an_open_loop_needs_a_flip_each_way_beyond_the_range_of_indifference() {
    let s = |f, b| Switches {
        forward_m: f,
        backward_m: b,
    };
    assert!(s(Some(0.3), Some(-0.3)).open_beyond(0.25));
    assert!(
        !s(Some(0.2), Some(-0.3)).open_beyond(0.25),
        "flip in the middle"
    );
    assert!(!s(Some(0.3), Some(-0.1)).open_beyond(0.25));
    assert!(!s(Some(0.3), None).open_beyond(0.25), "no flip back");
    assert!(!s(None, None).open_beyond(0.25));
    assert_eq!(s(Some(0.4), Some(-0.35)).loop_width_m(), Some(0.75));
    assert_eq!(s(Some(0.4), None).loop_width_m(), None);
}

#[test]
fn the_rule_picks_the_most_accurate_variant_with_an_open_persistent_loop_on_every_seed() {
    let h = 0.25;
    let closed = VariantSummary::new(
        "no loop, most accurate",
        "",
        vec![
            run(1, None, None, true, 0.99),
            run(2, None, None, true, 0.99),
        ],
        h,
    );
    let one_seed_open = VariantSummary::new(
        "open on one seed only",
        "",
        vec![
            run(1, Some(0.4), Some(-0.4), true, 0.95),
            run(2, None, None, true, 0.95),
        ],
        h,
    );
    let drifting = VariantSummary::new(
        "open but drifting",
        "",
        vec![
            run(1, Some(0.4), Some(-0.4), false, 0.9),
            run(2, Some(0.4), Some(-0.4), true, 0.9),
        ],
        h,
    );
    let good = VariantSummary::new(
        "open and persistent",
        "",
        vec![
            run(1, Some(0.38), Some(-0.42), true, 0.85),
            run(2, Some(0.41), Some(-0.39), true, 0.81),
        ],
        h,
    );
    let worse = VariantSummary::new(
        "open, less accurate",
        "",
        vec![
            run(1, Some(0.35), Some(-0.35), true, 0.5),
            run(2, Some(0.35), Some(-0.35), true, 0.5),
        ],
        h,
    );
    assert!(!closed.eligible() && !one_seed_open.eligible() && !drifting.eligible());
    assert!(good.eligible() && worse.eligible());
    assert_eq!(good.switch_forward_range_m, Some([0.38, 0.41]));
    assert_eq!(good.switch_backward_range_m, Some([-0.42, -0.39]));
    assert!((good.fig7_within.mean - 0.83).abs() < 1e-12);
    let all = [closed, one_seed_open, drifting, worse, good];
    assert_eq!(fig9::select_variant(&all), Some(4));
    assert_eq!(fig9::select_variant(&all[..3]), None);
}

#[test]
fn the_fig7_net_opens_a_persistent_loop_beyond_the_zones_and_not_without_its_grasp_axis_family() {
    // The paper's D1 and the preset's committee of tool ELMs, which the preset reports as
    // Fig. 9 left: the property, not the published numbers.
    use tool_use::ExtraFamily;
    let data = dataset::generate_tool_dataset(&ToolDataConfig::paper());
    let cfg = ExperimentConfig::paper();
    assert_eq!(
        cfg.hysteresis.choice,
        VariantChoice::Named(fig9::FIG7_NET.into())
    );
    let stick = cfg.tool_data.stick;
    let half_width = stick.morphology.indifference_half_width_m;
    let protocol = &cfg.hysteresis.fig9_left;
    let without_axis: Vec<ExtraFamily> = cfg
        .tool_families
        .iter()
        .filter(|f| !matches!(f, ExtraFamily::GraspAxis(_)))
        .cloned()
        .collect();
    assert_eq!(without_axis.len() + 1, cfg.tool_families.len());
    let committee = |families: &[ExtraFamily], seed| {
        model::train_tool_committee(
            &cfg.tool_net,
            families,
            &cfg.tool_committee,
            &stick,
            &data,
            seed,
        )
        .unwrap()
    };
    for seed in [1, 2] {
        let net = committee(&cfg.tool_families, seed);
        assert_eq!(net.nets().len(), cfg.tool_committee.size);
        let r = fig9::run(protocol, &net).unwrap();
        assert_eq!(r.repeats.len(), protocol.repeats);
        assert_eq!(r.repeats[0], r.switches());
        // Every sweep flips each way only beyond the range of indifference, and the later
        // sweeps retrace the first within the tolerance.
        for sw in &r.repeats {
            assert!(sw.open_beyond(half_width), "seed {seed}: {sw:?}");
            let (f, b) = (sw.forward_m.unwrap(), sw.backward_m.unwrap());
            assert!(
                (f - r.repeats[0].forward_m.unwrap()).abs() <= protocol.persistence_tolerance_m
            );
            assert!(
                (b - r.repeats[0].backward_m.unwrap()).abs() <= protocol.persistence_tolerance_m
            );
        }
        assert!(r.persistent, "seed {seed}");
        // Without the grasp-axis family the same net has no such loop: that family opens it.
        let local = committee(&without_axis, seed);
        let l = fig9::run(protocol, &local).unwrap();
        assert!(!l.switches().open_beyond(half_width), "seed {seed}: {l:?}");
        // Deterministic: the same net gives the same sweeps.
        assert_eq!(fig9::run(protocol, &net).unwrap(), r);
    }
}

#[test]
fn hysteresis_config_errors_name_the_field() {
    let err = |f: &dyn Fn(&mut ExperimentConfig)| {
        let mut cfg = ExperimentConfig::paper();
        f(&mut cfg);
        cfg.validate().unwrap_err().to_string()
    };
    assert!(
        err(&|c| {
            let v = c.hysteresis.variants[0].clone();
            c.hysteresis.variants.push(v);
        })
        .contains("used twice")
    );
    assert!(
        err(&|c| c.hysteresis.choice = VariantChoice::Named("nope".into()))
            .contains("hysteresis.choice")
    );
    assert!(
        err(&|c| {
            c.hysteresis.choice = VariantChoice::Rule;
            c.hysteresis.compare_seeds = 0;
        })
        .contains("hysteresis.compare_seeds")
    );
    assert!(err(&|c| c.hysteresis.fig9_left.repeats = 0).contains("hysteresis.fig9_left.repeats"));
    assert!(
        err(&|c| c.hysteresis.variants[1].tool_net.n_steps = 1)
            .contains("hysteresis.variants[1].tool_net")
    );
    // The preset and its JSON round trip.
    let cfg = ExperimentConfig::paper();
    cfg.validate().unwrap();
    let json = serde_json::to_string(&cfg).unwrap();
    let back: ExperimentConfig = serde_json::from_str(&json).unwrap();
    assert_eq!(back, cfg);
}

#[test]
fn the_coupled_sweep_leaves_the_tool_elm_unchanged_and_reads_the_arm_through_fk() {
    use hysteresis_experiments::placement::Placement;
    let data = dataset::generate_tool_dataset(&ToolDataConfig {
        n_samples: 60,
        ..ToolDataConfig::paper()
    });
    let mut sp = ExperimentConfig::paper().tool_net;
    sp.elm = sp.elm.with_n_hidden(60);
    let tool = model::train_tool_net(&sp, &[], &Stick::paper(), &data, 3).unwrap();
    let arm = ExperimentConfig::paper_arm().unwrap();
    let robot_cfg = hysteresis_experiments::robot_data::RobotDataConfig::paper();
    let (train, _) =
        hysteresis_experiments::robot_data::generate_robot_dataset(&robot_cfg, &arm, 40, 5)
            .unwrap();
    let mut ik_sp = ExperimentConfig::paper().ik_net;
    ik_sp.elm = ik_sp.elm.with_n_hidden(60);
    let ik = model::train_ik_net(&ik_sp, &[], &train, 3).unwrap();
    let cfg = Fig9LeftConfig {
        settle_steps: 5,
        ramp_points: 12,
        steps_per_point: 3,
        repeats: 1,
        ..Fig9LeftConfig::paper()
    };
    let q0 = train[0].q.clone();
    let c = fig9::run_coupled(&cfg, &tool, &ik, &q0, &Placement::paper(), &arm, 0.02).unwrap();
    // The coupling runs one way: the tool ELM's sweep is the uncoupled one, bit for bit.
    let alone = fig9::run(&cfg, &tool).unwrap();
    assert_eq!(c.tool_d1_forward, alone.d1_forward);
    assert_eq!(c.tool_d1_backward, alone.d1_backward);
    assert_eq!(c.e1_forward_m, alone.e1_forward_m);
    for (d, err) in c.arm_d1_forward.iter().zip(&c.arm_error_forward_m) {
        assert!(d.abs() <= 1.0 + 1e-12 && err.is_finite() && *err >= 0.0);
    }
    // The follow range is where both sweeps are within the tolerance (recomputed here).
    let n = c.e1_forward_m.len();
    let following: Vec<f64> = (0..n)
        .filter(|&i| c.arm_error_forward_m[i] <= 0.02 && c.arm_error_backward_m[n - 1 - i] <= 0.02)
        .map(|i| c.e1_forward_m[i])
        .collect();
    assert_eq!(
        c.follow_range_m,
        following
            .first()
            .zip(following.last())
            .map(|(a, b)| [*a, *b])
    );
    // Nets of the wrong shape are an error, not a panic.
    assert!(fig9::run_coupled(&cfg, &ik, &tool, &q0, &Placement::paper(), &arm, 0.02).is_err());
    // So is a start posture that is not one angle per joint.
    let err =
        fig9::run_coupled(&cfg, &tool, &ik, &q0[..6], &Placement::paper(), &arm, 0.02).unwrap_err();
    assert!(
        matches!(
            err,
            hysteresis_experiments::ExperimentError::Posture {
                expected: 7,
                found: 6,
                ..
            }
        ),
        "{err}"
    );
}

#[test]
fn drift_is_the_largest_switch_change_and_a_gained_or_lost_flip_breaks_the_loop() {
    let s = |f, b| Switches {
        forward_m: f,
        backward_m: b,
    };
    let same = [s(Some(0.40), Some(-0.41)); 3];
    assert_eq!(fig9::max_drift(&same), Some(0.0));
    let drifting = [
        s(Some(0.40), Some(-0.41)),
        s(Some(0.42), Some(-0.41)),
        s(Some(0.39), Some(-0.36)),
    ];
    let d = fig9::max_drift(&drifting).unwrap();
    assert!((d - 0.05).abs() < 1e-12, "{d}");
    // No flips at all, every time, is the same (absent) loop.
    assert_eq!(fig9::max_drift(&[s(None, None), s(None, None)]), Some(0.0));
    // A later sweep that loses or gains a flip is not the same loop.
    assert_eq!(
        fig9::max_drift(&[s(Some(0.4), Some(-0.4)), s(Some(0.4), None)]),
        None
    );
    assert_eq!(
        fig9::max_drift(&[s(None, Some(-0.4)), s(Some(0.45), Some(-0.4))]),
        None
    );
    assert_eq!(fig9::max_drift(&[]), Some(0.0));
}

#[test]
fn extra_families_are_one_type_for_the_paper_nets_the_variants_and_the_sweep() {
    use hysteresis_experiments::sweep::{self, Net};
    use tool_use::{ExtraFamily, GraspAxisSequences};
    let arm = ExperimentConfig::paper_arm().unwrap();
    let axis = ExtraFamily::GraspAxis(GraspAxisSequences::standard());
    // The tool ELM takes the grasp-axis family, the IK ELM refuses it by field.
    let mut cfg = ExperimentConfig::paper();
    cfg.tool_families = vec![axis.clone()];
    cfg.validate_for(&arm).unwrap();
    cfg.ik_families = vec![axis.clone()];
    let e = cfg.validate_for(&arm).unwrap_err();
    assert!(
        matches!(&e, hysteresis_experiments::ExperimentError::Config { field, .. } if field == "ik_families[0]"),
        "{e}"
    );
    // The preset's tool ELM and the Fig. 9 left variants hold the same type.
    let base = ExperimentConfig::paper();
    let is_axis = |f: &ExtraFamily| matches!(f, ExtraFamily::GraspAxis(_));
    assert!(base.tool_families.iter().any(is_axis));
    assert!(
        base.hysteresis
            .variants
            .iter()
            .any(|v| v.families.contains(&axis))
    );
    // The sweep varies the preset's grasp-axis row weight in place on the tool ELM, the rest
    // of the net as the preset's.
    let points = sweep::default_points(&base);
    let axis_points: Vec<_> = points
        .iter()
        .filter(|p| p.parameter.starts_with("grasp-axis family"))
        .collect();
    assert_eq!(axis_points.len(), 4);
    for p in &axis_points {
        assert_eq!(p.net, Net::Tool);
        assert_eq!(p.config, base.tool_net);
        assert_eq!(p.families.len(), base.tool_families.len());
        for (f, g) in p.families.iter().zip(&base.tool_families) {
            assert_eq!(f.with_weight(1.0), g.with_weight(1.0));
            if !is_axis(f) {
                assert_eq!(f, g);
            }
        }
    }
    let weights: Vec<f64> = axis_points
        .iter()
        .map(|p| p.families.iter().find(|f| is_axis(f)).unwrap().weight())
        .collect();
    assert_eq!(weights, [0.0, 0.02, 0.05, 0.1]);
    // On a centre without one, the family is added.
    let mut bare = ExperimentConfig::paper();
    bare.tool_families.clear();
    let added: Vec<_> = sweep::default_points(&bare)
        .into_iter()
        .filter(|p| p.parameter.starts_with("grasp-axis family"))
        .collect();
    assert!(
        added
            .iter()
            .all(|p| p.families.len() == 1 && is_axis(&p.families[0]))
    );
    // Every point carries its net's committee; the size points vary M alone, right after
    // their net's other points, never at the preset's M.
    for net in [Net::Tool, Net::Ik] {
        let own = match net {
            Net::Tool => base.tool_committee,
            Net::Ik => base.ik_committee,
        };
        let of: Vec<_> = points.iter().filter(|p| p.net == net).collect();
        let sizes: Vec<usize> = of
            .iter()
            .filter(|p| p.parameter.starts_with("committee size"))
            .map(|p| p.committee.unwrap().size)
            .collect();
        assert!(!sizes.is_empty() && !sizes.contains(&own.size), "{sizes:?}");
        for p in &of {
            let c = p.committee.unwrap();
            assert_eq!(c.seed_stride, own.seed_stride);
            if !p.parameter.starts_with("committee size") {
                assert_eq!(c, own, "{}", p.parameter);
            }
        }
    }
    // The units point is the other units than the preset's, and the cross-family points only
    // change the IK ELM's cross-family weight.
    let units = points
        .iter()
        .find(|p| p.net == Net::Ik && p.parameter == "perturbation units")
        .unwrap();
    // No input-scale point repeats its net's preset.
    for p in points
        .iter()
        .filter(|p| p.parameter.starts_with("input weight scale"))
    {
        let preset = match p.net {
            Net::Tool => &base.tool_net,
            Net::Ik => &base.ik_net,
        };
        assert_ne!(&p.config, preset, "{}", p.value);
    }
    assert_ne!(
        units.config.perturbation.space,
        base.ik_net.perturbation.space
    );
    let cross: Vec<f64> = points
        .iter()
        .filter(|p| p.parameter.starts_with("cross-family"))
        .map(|p| {
            assert_eq!((p.net, &p.config), (Net::Ik, &base.ik_net));
            p.cross_sequences.map_or(0.0, |c| c.weight)
        })
        .collect();
    assert_eq!(cross, [0.0, 0.3, 3.0]);
}

#[test]
fn a_committee_of_one_is_the_single_net_and_its_members_have_their_own_seeds() {
    use hysteresis_experiments::ExperimentError;
    use hysteresis_experiments::fig7;
    use hysteresis_experiments::model::CommitteeConfig;
    // A small tool ELM (N = 200, R = 60) keeps this quick; the property does not depend on R.
    let data = dataset::generate_tool_dataset(&ToolDataConfig {
        n_samples: 200,
        ..ToolDataConfig::paper()
    });
    let cfg = ExperimentConfig::paper();
    let mut sp = cfg.tool_net.clone();
    sp.elm = sp.elm.with_n_hidden(60);
    let stick = cfg.tool_data.stick;
    let fig7_cfg = fig7::Fig7Config {
        trials: 10,
        ..cfg.fig7.clone()
    };
    let single = model::train_tool_net(&sp, &cfg.tool_families, &stick, &data, 3).unwrap();
    let train = |size| {
        let c = CommitteeConfig {
            size,
            ..CommitteeConfig::preset()
        };
        model::train_tool_committee(&sp, &cfg.tool_families, &c, &stick, &data, 3).unwrap()
    };
    // M = 1: the seed's own net, so every protocol gives its bits.
    let one = train(1);
    assert_eq!(one.nets(), std::slice::from_ref(&single));
    assert_eq!(
        fig7::run_trials(&fig7_cfg, &single, &stick),
        fig7::run_trials(&fig7_cfg, &one, &stick)
    );
    // M = 3: member j is the net of seed 3 + 100 j, in that order.
    let three = train(3);
    for (j, net) in three.nets().iter().enumerate() {
        let s = 3 + 100 * j as u64;
        let alone = model::train_tool_net(&sp, &cfg.tool_families, &stick, &data, s).unwrap();
        assert_eq!(net, &alone, "member {j}");
    }
    assert_eq!(
        CommitteeConfig::preset().member_seeds(7).unwrap(),
        (0..CommitteeConfig::preset().size as u64)
            .map(|j| 7 + 100 * j)
            .collect::<Vec<_>>()
    );
    // Bad committees are config errors naming the field.
    for (c, field) in [
        (
            CommitteeConfig {
                size: 0,
                seed_stride: 100,
            },
            "tool_committee.size",
        ),
        (
            CommitteeConfig {
                size: 2,
                seed_stride: 0,
            },
            "tool_committee.seed_stride",
        ),
    ] {
        let mut bad = ExperimentConfig::paper();
        bad.tool_committee = c;
        match bad.validate() {
            Err(ExperimentError::Config { field: f, .. }) => assert_eq!(f, field),
            other => panic!("{c:?}: {other:?}"),
        }
    }
    let overflow = CommitteeConfig {
        size: 2,
        seed_stride: u64::MAX,
    };
    assert!(matches!(
        overflow.member_seeds(1),
        Err(ExperimentError::Config { .. })
    ));
}
