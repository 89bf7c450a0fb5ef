//! `coupled_step/icub_left_torso`: one step of Eq. 7-8 (tool ELM 6 -> 6 with R = 700 and IK ELM
//! 6 -> 10 with R = 800, the reproduction's sizes) on the iCub left arm with the torso released.
//! `coupled_grasp/icub_left_torso`: one whole `CoupledModel::grasp` call from the rest posture
//! (until both nets converge; the benchmarked one does, checked before timing);
//! `coupled_grasp/icub_left_torso_fine` the same with the fine IK stage after it
//! (`FineIkConfig::standard`: R = 800, at most 20 steps). `grasp_data/icub_left_torso_100`: 100 grasp
//! samples drawn and solved by the ground-truth solver. The nets are trained on 300 samples
//! (the step cost does not depend on the data, only on R and the dimensions).
//! `grasp_answer/icub_left_torso` (and `_fine`): the `grasp` binary's whole answer to one
//! request line, `ServedModel::respond`: the JSON parsed and checked, the same grasp from rest,
//! the verdict through FK against the stick, the answer serialised.
//! `bimanual_grasp/icub_both_arms`: one whole `BimanualModel::grasp` call from both rest
//! postures (tool ELM 6 -> 12 and two IK ELMs 6 -> 7, R = 500 each, the reproduction's sizes;
//! trained on 300 samples). `bimanual_data/icub_both_arms_100`: 100 bimanual samples (both arms
//! solved per draw).

#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec3;
use state_prediction::{ApproachFamily, Cascade, SpConfig, Variance};
use stick_tool::{EndThumbs, GraspMorphology, Stick, ToolConfigRange};
use tool_use::data::{GraspDataConfig, generate};
use tool_use::{ArmDescription, CoupledConfig, CoupledModel, Placement};

struct Setup {
    arm: ArmDescription,
    stick: Stick,
    placement: Placement,
    range: ToolConfigRange,
}

fn setup() -> Setup {
    // The embodied stick of the reproduction (docs/REPRODUCTION.md, "Tool use on the arm").
    let axis = DVec3::new(0.0, 0.5, -0.87).normalize();
    Setup {
        arm: ArmDescription::icub_left_v2_torso().unwrap(),
        stick: Stick {
            length_m: 0.525,
            morphology: GraspMorphology {
                indifference_half_width_m: 0.13125,
                end_thumbs: EndThumbs::Outward,
            },
        },
        placement: Placement::through(
            DVec3::new(-0.220, -0.331, 0.055) + 0.1 * axis,
            axis,
            DVec3::X,
        )
        .unwrap(),
        range: ToolConfigRange {
            max_translation_m: 0.025,
            max_angle_rad: 10f64.to_radians(),
        },
    }
}

fn model(s: &Setup) -> (CoupledModel, CoupledModel) {
    let mut cfg = GraspDataConfig::standard(s.range, 11);
    cfg.n_samples = 300;
    let (samples, _) = generate(&s.arm, &s.stick, &s.placement, &cfg).unwrap();
    let mut tool_sp = SpConfig::paper().with_dt(1.0).with_unit_block(3..6);
    tool_sp.elm = tool_sp.elm.with_input_weight_scale(0.2).with_n_hidden(700);
    let mut ik_sp = SpConfig::paper().with_dt(1.0);
    ik_sp.elm = ik_sp.elm.with_n_hidden(800);
    // Approach sequences from the rest posture, as the reproduction trains them: without them a
    // run from rest leaves the data and the states run off (and time non-finite arithmetic).
    let (rest, _) = s.arm.grasp_of(s.arm.rest_posture()).unwrap();
    let rest_e = s.placement.grasp_to_tool(&rest);
    let approach = |start: Vec<f64>, variance: f64, unit: bool| ApproachFamily {
        starts: vec![start],
        n_sequences: 2,
        n_steps: 10,
        weight: 0.1,
        variance: Variance::Isotropic(variance),
        unit_blocks: if unit {
            std::iter::once(3..6).collect()
        } else {
            Vec::new()
        },
    };
    let tool_family = approach(rest_e.to_array().to_vec(), 0.003, true);
    let ik_family = approach(s.arm.rest_posture().to_vec(), 0.01, false);
    let tool = tool_use::coupled::train_tool_net(
        &tool_sp,
        &[&tool_family],
        &samples.iter().map(|x| x.p()).collect::<Vec<_>>(),
        &samples.iter().map(|x| x.e_tool()).collect::<Vec<_>>(),
        1,
    )
    .unwrap();
    let ik = tool_use::coupled::train_ik_net(
        &ik_sp,
        &[&ik_family],
        &samples.iter().map(|x| x.e_root()).collect::<Vec<_>>(),
        &samples.iter().map(|x| x.q.clone()).collect::<Vec<_>>(),
        1,
    )
    .unwrap();
    let plain =
        CoupledModel::new(tool, ik, s.placement, CoupledConfig::standard(), &s.arm).unwrap();
    let fine = tool_use::coupled::train_fine_ik(
        &tool_use::FineIkConfig::standard(),
        &samples.iter().map(|x| x.e_root()).collect::<Vec<_>>(),
        &samples.iter().map(|x| x.q.clone()).collect::<Vec<_>>(),
        1,
    )
    .unwrap();
    let refined = plain.clone().with_fine_ik(fine).unwrap();
    // Both models' nets are clones in fresh allocations: where the weights lie moves the grasp's
    // time by up to 10% (measured: 1.50 ms for the original against 1.42 ms for a clone with
    // the fine stage after it), which would hide the stage's cost.
    (plain.clone(), refined)
}

fn bench(c: &mut Criterion) {
    let s = setup();
    let (m, refined) = model(&s);
    let p = [0.01, -0.005, 0.0, 0.05, -0.02, 0.03];
    let e0 = m.start_state(&s.arm, s.arm.rest_posture()).unwrap();
    let mut cascade = Cascade::new(
        &m.tool_net,
        &m.ik_net,
        &p,
        tool_use::coupled::tool_to_root_map(m.placement),
    )
    .unwrap();
    let (lo, hi) = s.arm.joint_box();
    cascade.second_mut().set_state_box(&lo, &hi).unwrap();
    let mut e = e0;
    let mut q = s.arm.rest_posture().to_vec();
    let mut steps = 0_u64;
    c.bench_function("coupled_step/icub_left_torso", |b| {
        b.iter(|| {
            // Restart every 400 steps (a grasp's length) so the state stays where grasps run.
            steps += 1;
            if steps.is_multiple_of(400) || !e[0].is_finite() {
                e = e0;
                q.copy_from_slice(s.arm.rest_posture());
            }
            black_box(cascade.step(&mut e, &mut q))
        })
    });
    let mut group = c.benchmark_group("coupled_grasp");
    group.sample_size(20);
    let out = m.grasp(&s.arm, &p, s.arm.rest_posture()).unwrap();
    assert!(
        out.converged && !out.diverged,
        "the benchmarked grasp converges: {out:?}"
    );
    group.bench_function("icub_left_torso", |b| {
        b.iter(|| black_box(m.grasp(&s.arm, &p, s.arm.rest_posture()).unwrap()))
    });
    let out = refined.grasp(&s.arm, &p, s.arm.rest_posture()).unwrap();
    assert!(
        out.refinement.is_some_and(|r| r.kept),
        "the benchmarked fine stage is kept: {out:?}"
    );
    group.bench_function("icub_left_torso_fine", |b| {
        b.iter(|| black_box(refined.grasp(&s.arm, &p, s.arm.rest_posture()).unwrap()))
    });
    group.finish();
    // The `grasp` binary's whole answer: the request parsed, the grasp from rest, the verdict
    // through FK against the stick, the answer serialised.
    let mut group = c.benchmark_group("grasp_answer");
    group.sample_size(20);
    let request = format!("{{\"tool_pose\":{p:?}}}");
    let opts = tool_use::serve::ServeOptions::default();
    for (name, m) in [("icub_left_torso", &m), ("icub_left_torso_fine", &refined)] {
        let served = tool_use::serve::ServedModel::OneArm {
            arm: Box::new(s.arm.clone()),
            model: Box::new(
                m.clone()
                    .with_domain(tool_use::ModelDomain {
                        tool: tool_use::pipeline::ToolSpec::Stick(s.stick),
                        tool_range: s.range,
                        judge: tool_use::trials::SuccessRule::standard(),
                    })
                    .unwrap(),
            ),
        };
        let mut answer = String::new();
        served
            .respond(1, &request, &opts, &mut |l| answer = l)
            .unwrap();
        assert!(answer.contains("\"verdict\":{"), "{answer}");
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut n = 0;
                served
                    .respond(1, black_box(&request), &opts, &mut |l| n += l.len())
                    .unwrap();
                black_box(n)
            })
        });
    }
    group.finish();
    let mut group = c.benchmark_group("grasp_data");
    group.sample_size(10);
    let mut cfg = GraspDataConfig::standard(s.range, 5);
    cfg.n_samples = 100;
    group.bench_function("icub_left_torso_100", |b| {
        b.iter(|| black_box(generate(&s.arm, &s.stick, &s.placement, &cfg).unwrap()))
    });
    group.finish();
}

fn bench_bimanual(c: &mut Criterion) {
    use stick_tool::{BimanualStick, Hand};
    use tool_use::bimanual::{self, AXIS_BLOCKS, BimanualArms, BimanualModel};
    // The bimanual stick of the reproduction (docs/REPRODUCTION.md, "Both arms").
    let arms = BimanualArms::icub_v2().unwrap();
    let tool = BimanualStick {
        length_m: 0.5,
        left_zone_m: [-0.225, -0.075],
        right_zone_m: [0.075, 0.225],
        min_separation_m: 0.1,
    };
    let placement = Placement::through(DVec3::new(-0.35, 0.0, 0.175), DVec3::Y, DVec3::Z).unwrap();
    let range = ToolConfigRange {
        max_translation_m: 0.02,
        max_angle_rad: 5f64.to_radians(),
    };
    let mut cfg = GraspDataConfig::standard(range, 31);
    cfg.n_samples = 300;
    let (samples, _) = bimanual::generate(&arms, &tool, &placement, &cfg).unwrap();
    let mut tool_sp = SpConfig::paper().with_dt(1.0);
    for b in AXIS_BLOCKS {
        tool_sp = tool_sp.with_unit_block(b);
    }
    tool_sp.elm = tool_sp.elm.with_input_weight_scale(0.2).with_n_hidden(500);
    let mut ik_sp = SpConfig::paper().with_dt(1.0);
    ik_sp.elm = ik_sp.elm.with_n_hidden(500);
    let mut rest_e = Vec::new();
    for hand in Hand::BOTH {
        let arm = arms.arm(hand);
        let (rest, _) = arm.grasp_of(arm.rest_posture()).unwrap();
        rest_e.extend(placement.grasp_to_tool(&rest).to_array());
    }
    let tool_family = ApproachFamily {
        starts: vec![rest_e],
        n_sequences: 2,
        n_steps: 10,
        weight: 0.1,
        variance: Variance::Isotropic(0.003),
        unit_blocks: AXIS_BLOCKS.to_vec(),
    };
    let tool_net = bimanual::train_tool_net(&tool_sp, &[&tool_family], &samples, 1).unwrap();
    let ik = Hand::BOTH.map(|hand| {
        let family = ApproachFamily {
            starts: vec![arms.arm(hand).rest_posture().to_vec()],
            n_sequences: 2,
            n_steps: 10,
            weight: 0.1,
            variance: Variance::Isotropic(0.01),
            unit_blocks: Vec::new(),
        };
        bimanual::train_ik_net(&ik_sp, &[&family], &samples, hand, 1).unwrap()
    });
    let model =
        BimanualModel::new(tool_net, ik, placement, CoupledConfig::standard(), &arms).unwrap();
    let p = [0.01, -0.005, 0.0, 0.03, -0.02, 0.02];
    let rest = arms.rest_posture();
    let out = model.grasp(&arms, &p, &rest).unwrap();
    assert!(
        out.converged && !out.diverged,
        "the benchmarked grasp converges: {} steps",
        out.steps
    );
    let mut group = c.benchmark_group("bimanual_grasp");
    group.sample_size(20);
    group.bench_function("icub_both_arms", |b| {
        b.iter(|| black_box(model.grasp(&arms, &p, &rest).unwrap()))
    });
    group.finish();
    let mut group = c.benchmark_group("bimanual_data");
    group.sample_size(10);
    cfg.n_samples = 100;
    group.bench_function("icub_both_arms_100", |b| {
        b.iter(|| black_box(bimanual::generate(&arms, &tool, &placement, &cfg).unwrap()))
    });
    group.finish();
}

criterion_group!(benches, bench, bench_bimanual);
criterion_main!(benches);
