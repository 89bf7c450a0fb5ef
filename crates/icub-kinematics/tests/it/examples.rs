//! The `fk` and `ik` command-line examples: JSON lines in and out, errors to stderr with a
//! non-zero exit. `cargo test` builds the examples next to this test binary.

use std::io::Write;
use std::process::{Command, Stdio};

use icub_kinematics::icub::{self, Side, Torso};

use crate::{fixture_path, workspace_root};

fn example(name: &str) -> std::path::PathBuf {
    // target/<profile>/deps/it-<hash> -> target/<profile>/examples/<name>
    let exe = std::env::current_exe().unwrap();
    let path = exe
        .parent()
        .unwrap()
        .parent()
        .unwrap()
        .join("examples")
        .join(name);
    assert!(path.exists(), "{} not built", path.display());
    path
}

/// Runs an example with the iCub left-arm fixture, feeding `input`; returns (success, stdout,
/// stderr).
fn run(name: &str, extra: &[&str], input: &str) -> (bool, String, String) {
    run_on(Side::Left, name, extra, input)
}

/// Runs an example with one arm's 7-joint fixture.
fn run_on(side: Side, name: &str, extra: &[&str], input: &str) -> (bool, String, String) {
    let fixture = workspace_root().join(side.fixture_path(Torso::Blocked));
    let mut child = Command::new(example(name))
        .args(["--urdf", fixture.to_str().unwrap(), "--base", "root_link"])
        .args(["--tip", side.tip_link()])
        .args(extra)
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
        out.status.success(),
        String::from_utf8(out.stdout).unwrap(),
        String::from_utf8(out.stderr).unwrap(),
    )
}

#[test]
fn fk_prints_one_pose_per_line_and_the_joints() {
    let (ok, stdout, _) = run("fk", &["--joints"], "");
    assert!(ok);
    let joints: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(joints["joints"][0]["name"], "l_shoulder_pitch");
    assert_eq!(joints["joints"].as_array().unwrap().len(), 7);
    assert!(stdout.starts_with(r#"{"joints":[{"name":"l_shoulder_pitch","lower":"#));

    let q = [-0.5, 0.6, 0.3, 0.9, 0.1, -0.2, 0.1];
    let input = format!("{}\n[0,0,0,0,0,0,0]\n", serde_json::to_string(&q).unwrap());
    let (ok, stdout, stderr) = run("fk", &[], &input);
    assert!(ok, "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 2);
    let pose: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    let expected = icub_kinematics::icub::left_arm_v2()
        .unwrap()
        .forward(&q)
        .unwrap();
    for i in 0..3 {
        let got = pose["position"][i].as_f64().unwrap();
        assert!((got - expected.translation[i]).abs() < 1e-15);
        for j in 0..3 {
            // rotation[i][j]: row i, column j; column j is tip axis j in the base frame.
            let got = pose["rotation"][i][j].as_f64().unwrap();
            assert!((got - expected.matrix3.col(j)[i]).abs() < 1e-15);
        }
    }
}

#[test]
fn ik_prints_one_solution_per_line() {
    let chain = icub_kinematics::icub::left_arm_v2().unwrap();
    let goal = chain
        .forward(&[-0.5, 0.6, 0.3, 0.9, 0.1, -0.2, 0.1])
        .unwrap();
    let r = goal.matrix3;
    let rows: Vec<[f64; 3]> = (0..3)
        .map(|i| [r.x_axis[i], r.y_axis[i], r.z_axis[i]])
        .collect();
    let p = goal.translation;
    let input = format!(
        "{}\n{}\n{}\n",
        serde_json::json!({"position": [p.x, p.y, p.z], "rotation": rows}),
        serde_json::json!({"position": [-0.25, -0.2, 0.1], "axis": [0, -1, 0], "tip_axis": [0, 1, 0],
            "seed": [-0.5, 0.5, 0, 0.9, 0, 0, 0]}),
        serde_json::json!({"position": [3.0, 0.0, 0.0]}),
    );
    let (ok, stdout, stderr) = run("ik", &[], &input);
    assert!(ok, "{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 3);
    assert!(lines[0].starts_with(r#"{"q":["#));
    let first: serde_json::Value = serde_json::from_str(lines[0]).unwrap();
    assert_eq!(first["converged"], true);
    assert!(first["position_error_m"].as_f64().unwrap() < 1e-5);
    let second: serde_json::Value = serde_json::from_str(lines[1]).unwrap();
    assert_eq!(second["converged"], true);
    let unreachable: serde_json::Value = serde_json::from_str(lines[2]).unwrap();
    assert_eq!(unreachable["converged"], false, "best effort, flagged");
    assert!(unreachable["iterations"].as_u64().unwrap() > 0);
}

#[test]
fn fk_and_ik_run_unchanged_on_the_right_arm() {
    let (ok, stdout, _) = run_on(Side::Right, "fk", &["--joints"], "");
    assert!(ok);
    let joints: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    let names: Vec<&str> = joints["joints"]
        .as_array()
        .unwrap()
        .iter()
        .map(|j| j["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, icub::RIGHT_ARM_JOINTS);

    let chain = icub::right_arm_v2().unwrap();
    let q = [-0.5, 0.6, 0.3, 0.9, 0.1, -0.2, 0.1];
    let goal = chain.forward(&q).unwrap();
    let (ok, stdout, stderr) = run_on(
        Side::Right,
        "fk",
        &[],
        &format!("{}\n", serde_json::to_string(&q).unwrap()),
    );
    assert!(ok, "{stderr}");
    let pose: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    for i in 0..3 {
        let got = pose["position"][i].as_f64().unwrap();
        assert!((got - goal.translation[i]).abs() < 1e-15);
    }
    // The grasp-axis target of the left arm's test, mirrored to the right side.
    let p = goal.translation;
    let input = format!(
        "{}\n",
        serde_json::json!({"position": [p.x, p.y, p.z], "axis": goal.matrix3.y_axis.to_array(),
            "tip_axis": [0, 1, 0], "seed": [-0.5, 0.5, 0, 0.9, 0, 0, 0]}),
    );
    let (ok, stdout, stderr) = run_on(Side::Right, "ik", &[], &input);
    assert!(ok, "{stderr}");
    let solution: serde_json::Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(solution["converged"], true, "{stdout}");
    let q_found: Vec<f64> = serde_json::from_value(solution["q"].clone()).unwrap();
    let reached = chain.forward(&q_found).unwrap();
    assert!((reached.translation - p).length() < 1e-5);
}

#[test]
fn bad_input_fails_on_stderr_without_panicking() {
    let cases: [(&str, &[&str], &str); 8] = [
        ("fk", &[], "[0,0]\n"),
        ("fk", &[], "not json\n"),
        ("fk", &[], "[0,0,0,0,0,0,\"x\"]\n"),
        ("fk", &["--bogus"], ""),
        ("ik", &[], "{\"position\":[0,0]}\n"),
        ("ik", &[], "{\"position\":[0,0,0],\"axis\":[0,0,1]}\n"),
        ("ik", &[], "{\"position\":[0,0,0],\"seed\":[1,2]}\n"),
        ("ik", &["--config", "/nonexistent.json"], ""),
    ];
    for (name, extra, input) in cases {
        let (ok, _, stderr) = run(name, extra, input);
        assert!(!ok, "{name} {extra:?} {input:?} should fail");
        assert!(stderr.starts_with(&format!("{name}: ")), "{stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    // A missing link is a loader error, not a panic.
    let out = Command::new(example("fk"))
        .args([
            "--urdf",
            fixture_path().to_str().unwrap(),
            "--base",
            "root_link",
            "--tip",
            "x",
        ])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("link `x` not found"));
}
