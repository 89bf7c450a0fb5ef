//! The `grasp` binary: JSON lines in and out, a refused line answered by an error line (and on
//! stderr) and a non-zero exit at the end, never a panic. Cargo builds the binary for this test
//! (`CARGO_BIN_EXE_grasp`).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use glam::DVec3;
use state_prediction::SpConfig;
use stick_tool::{GraspMorphology, Stick, ToolConfigRange};
use tool_use::pipeline::ToolSpec;
use tool_use::trials::SuccessRule;
use tool_use::{ArmDescription, CoupledConfig, CoupledModel, ModelDomain, Placement};

fn binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_grasp"))
}

/// A small coupled model of the iCub left arm on a 10 cm stick (as the crate's doc example),
/// with its domain, saved to `path`.
fn small_model(path: &Path) -> (ArmDescription, CoupledModel, Stick) {
    let (arm, model, stick) = train_small(60, 60, CoupledConfig::standard());
    model.save(&arm, path).unwrap();
    (arm, model, stick)
}

/// The trained range of [`train_small`]'s models: +-1 cm, +-0.05 rad.
pub(crate) fn small_range() -> ToolConfigRange {
    ToolConfigRange {
        max_translation_m: 0.01,
        max_angle_rad: 0.05,
    }
}

/// A coupled model of the iCub left arm on a 10 cm stick, nets of `n_hidden` neurons trained
/// on `n_samples` grasps within [`small_range`], recording its domain (judge 1 cm, 5 deg).
pub(crate) fn train_small(
    n_samples: usize,
    n_hidden: usize,
    config: CoupledConfig,
) -> (ArmDescription, CoupledModel, Stick) {
    let arm = ArmDescription::icub_left_v2().unwrap();
    let axis = DVec3::new(-0.13, 0.48, -0.87).normalize();
    let placement = Placement::through(DVec3::new(-0.191, -0.378, 0.065), axis, DVec3::X).unwrap();
    let stick = Stick {
        length_m: 0.1,
        morphology: GraspMorphology {
            indifference_half_width_m: 0.05,
            ..GraspMorphology::paper()
        },
    };
    let range = small_range();
    let mut cfg = tool_use::data::GraspDataConfig::standard(range, 1);
    cfg.n_samples = n_samples;
    let (samples, _) = tool_use::data::generate(&arm, &stick, &placement, &cfg).unwrap();
    let mut sp = SpConfig::paper().with_dt(1.0);
    sp.elm = sp.elm.with_n_hidden(n_hidden);
    let rows = |f: &dyn Fn(&tool_use::data::GraspSample) -> Vec<f64>| {
        samples.iter().map(f).collect::<Vec<_>>()
    };
    let tool = tool_use::coupled::train_tool_net(
        &sp.clone().with_unit_block(3..6),
        &[],
        &rows(&|s| s.p()),
        &rows(&|s| s.e_tool()),
        1,
    )
    .unwrap();
    let ik = tool_use::coupled::train_ik_net(
        &sp,
        &[],
        &rows(&|s| s.e_root()),
        &rows(&|s| s.q.clone()),
        1,
    )
    .unwrap();
    let model = CoupledModel::new(tool, ik, placement, config, &arm)
        .unwrap()
        .with_tool_outline(stick_tool::Tool::outline(
            &stick,
            &stick_tool::ToolConfig::NOMINAL,
        ))
        .with_domain(ModelDomain {
            tool: ToolSpec::Stick(stick),
            tool_range: range,
            judge: SuccessRule::standard(),
        })
        .unwrap();
    (arm, model, stick)
}

pub(crate) fn run(model: &Path, input: &str) -> (bool, String, String) {
    let (code, out, err) = run_with(model, &[], input);
    (code == Some(0), out, err)
}

/// Runs the binary on `model` with `flags`, `input` on stdin: its exit code, stdout, stderr.
pub(crate) fn run_with(model: &Path, flags: &[&str], input: &str) -> (Option<i32>, String, String) {
    let mut child = Command::new(binary())
        .args(["--model", model.to_str().unwrap()])
        .args(flags)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(input.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    (
        out.status.code(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn grasp_answers_tool_poses_with_joints_and_rejects_bad_lines() {
    let dir = std::env::temp_dir().join(format!("tool-use-grasp-{}", std::process::id()));
    let path = dir.join("model.json");
    let (arm, model, stick) = small_model(&path);
    let q0 = arm.rest_posture().to_vec();
    let input = format!(
        "{{\"tool_pose\":[0.005,0,0,0,0.02,0]}}\n{{\"tool_pose\":[0,0,0,0,0,0],\"q0\":{q0:?}}}\n"
    );
    let (ok, stdout, stderr) = run(&path, &input);
    assert!(ok, "{stderr}");
    let lines: Vec<serde_json::Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 2);
    for (line, pose) in lines
        .iter()
        .zip([[0.005, 0.0, 0.0, 0.0, 0.02, 0.0], [0.0; 6]])
    {
        // The same answer as the library, and position/axis are FK of the returned q.
        let want = model.grasp(&arm, &pose, &q0).unwrap();
        let q: Vec<f64> = serde_json::from_value(line["q"].clone()).unwrap();
        assert_eq!(q, want.q);
        let (hand, _) = arm.grasp_of(&q).unwrap();
        let position: [f64; 3] = serde_json::from_value(line["position"].clone()).unwrap();
        assert_eq!(position, hand.position.to_array());
        let ends: Vec<[f64; 3]> = serde_json::from_value(line["stick"].clone()).unwrap();
        let p = stick_tool::ToolConfig::from_slice(&pose).unwrap();
        let (a, b) = stick.ends(&p);
        let placed = [
            model.placement.point_to_root(a),
            model.placement.point_to_root(b),
        ];
        for (got, want) in ends.iter().zip(placed) {
            assert!(DVec3::from(*got).distance(want) < 1e-12);
        }
        assert_eq!(line["steps"], want.steps);
        assert_eq!(line["converged"], want.converged);
    }
    for (bad, says) in [
        ("{\"tool_pose\":[0,0,0]}\n", "line 1"),
        ("{\"tool_pose\":[0,0,0,0,0,0],\"q0\":[0,0]}\n", "q0"),
        ("not json\n", "line 1"),
        ("{\"tool_pose\":[0,0,0,0,0,0],\"extra\":1}\n", "extra"),
    ] {
        let (code, stdout, stderr) = run_with(&path, &[], bad);
        assert_eq!(code, Some(1), "{bad}");
        assert!(
            stderr.contains(says) && !stderr.contains("panicked"),
            "{bad}: {stderr}"
        );
        // The controller's view: one error line on stdout.
        let v: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
        assert_eq!(v["kind"], "error", "{stdout}");
        assert_eq!(v["line"], 1, "{stdout}");
    }
    // A file that is not a model.
    std::fs::write(dir.join("bad.json"), "{\"arm\": \"icub-left\"}").unwrap();
    let (code, _, stderr) = run_with(&dir.join("bad.json"), &[], "");
    assert!(
        code == Some(2) && stderr.contains("bad.json") && !stderr.contains("panicked"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
