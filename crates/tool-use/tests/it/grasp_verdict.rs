//! The `grasp` command's answers say whether they grasp: the verdict through FK (a failed
//! grasp reported as failed, with errors re-measured here against the placed stick's segment),
//! bad and out-of-range input answered or refused naming the field, `--strict`, old model
//! files, `--trajectory`, and a fuzz of mutated model files and requests (no panic).

use std::panic::{AssertUnwindSafe, catch_unwind};

use glam::DVec3;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;
use tool_use::serve::{ServeOptions, ServedModel, error_line};
use tool_use::{ArmDescription, CoupledConfig, CoupledModel};

use crate::grasp_command::{run_with, small_range, train_small};

/// The lines `model` emits for request `text` (the answer last), or the error.
fn respond(model: &ServedModel, text: &str, opts: ServeOptions) -> Result<Vec<Value>, String> {
    let mut lines = Vec::new();
    model
        .respond(1, text, &opts, &mut |l| lines.push(l))
        .map_err(|e| error_line(1, &e))?;
    Ok(lines
        .iter()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect())
}

fn served(arm: &ArmDescription, model: &CoupledModel) -> ServedModel {
    ServedModel::OneArm {
        arm: Box::new(arm.clone()),
        model: Box::new(model.clone()),
    }
}

/// Distance from `x` to the segment [a, b] and the angle (rad) of `axis` to its line: the
/// stick's geometry by hand, not through `stick_tool`.
fn to_segment(x: DVec3, axis: DVec3, [a, b]: [DVec3; 2]) -> (f64, f64) {
    let ab = b - a;
    let t = ((x - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
    let cos = axis.normalize().dot(ab.normalize()).abs().min(1.0);
    (x.distance(a + t * ab), cos.acos())
}

/// The answer's errors re-measured from its own `q` (FK) and `stick` (the placed ends); the
/// verdict must report them and call the grasp a success exactly when they are within 1 cm and
/// 5 degrees.
fn check_verdict(arm: &ArmDescription, answer: &Value) -> (f64, f64) {
    let q: Vec<f64> = serde_json::from_value(answer["q"].clone()).unwrap();
    let ends: Vec<[f64; 3]> = serde_json::from_value(answer["stick"].clone()).unwrap();
    let (hand, _) = arm.grasp_of(&q).unwrap();
    let (dist, angle) = to_segment(
        hand.position,
        hand.axis,
        [DVec3::from(ends[0]), DVec3::from(ends[1])],
    );
    let v = &answer["verdict"];
    let got_dist = v["position_error_m"].as_f64().unwrap();
    let got_angle = v["axis_error_rad"].as_f64().unwrap();
    assert!((got_dist - dist).abs() < 1e-9, "{got_dist} vs {dist}");
    assert!((got_angle - angle).abs() < 1e-6, "{got_angle} vs {angle}");
    let success = dist <= 0.01 && angle <= 5f64.to_radians();
    assert_eq!(v["success"], success, "{answer}");
    assert_eq!(answer["success"], success, "{answer}");
    (dist, angle)
}

#[test]
fn a_failed_grasp_is_reported_as_failed_with_its_real_errors() {
    // A usable model on a pose 8 cm off its trained +-1 cm (not absurd: under 10 cm), and a
    // deliberately undertrained one (4 neurons, 12 samples) inside its range.
    let (arm, model, _) = train_small(60, 60, CoupledConfig::standard());
    let far = respond(
        &served(&arm, &model),
        r#"{"tool_pose":[0.08,0,0,0,0,0]}"#,
        ServeOptions::default(),
    )
    .unwrap();
    let answer = far.last().unwrap();
    let (dist, _) = check_verdict(&arm, answer);
    assert!(
        dist > 0.01,
        "the stick moved 8 cm is out of this model's reach: {dist}"
    );
    assert_eq!(answer["success"], false);
    assert_eq!(answer["verdict"]["in_trained_range"], false);
    let outside = answer["verdict"]["outside_range"].as_array().unwrap();
    assert_eq!(outside.len(), 1, "{answer}");
    assert_eq!(outside[0]["field"], "tool_pose[0]");
    assert_eq!(outside[0]["limit"], 0.01);

    let (arm, weak, _) = train_small(12, 4, CoupledConfig::standard());
    let answer = respond(
        &served(&arm, &weak),
        r#"{"tool_pose":[0.005,0,0,0,0.02,0]}"#,
        ServeOptions::default(),
    )
    .unwrap()
    .pop()
    .unwrap();
    let (dist, angle) = check_verdict(&arm, &answer);
    assert!(
        dist > 0.01 || angle > 5f64.to_radians(),
        "the undertrained model misses: {dist} m, {angle} rad"
    );
    assert_eq!(answer["verdict"]["in_trained_range"], true);
    assert_eq!(answer["success"], false);
    // Within range and well trained, the verdict is the same rule (whatever it finds).
    for pose in ["[0,0,0,0,0,0]", "[0.005,-0.005,0,0.02,0,-0.02]"] {
        let answer = respond(
            &served(&arm, &model),
            &format!(r#"{{"tool_pose":{pose}}}"#),
            ServeOptions::default(),
        )
        .unwrap()
        .pop()
        .unwrap();
        check_verdict(&arm, &answer);
        assert_eq!(answer["verdict"]["in_trained_range"], true);
    }
}

#[test]
fn bad_and_out_of_range_input_is_refused_naming_the_field_or_answered_with_the_excess() {
    let (arm, model, _) = train_small(60, 60, CoupledConfig::standard());
    let m = served(&arm, &model);
    let rest = arm.rest_posture().to_vec();
    let limits = arm.limits();
    let with_q0 = |j: usize, v: &str| {
        let mut q: Vec<String> = rest.iter().map(|x| x.to_string()).collect();
        q[j] = v.to_owned();
        format!(r#"{{"tool_pose":[0,0,0,0,0,0],"q0":[{}]}}"#, q.join(","))
    };
    let above = limits[3].upper + 0.3;
    let check = |text: &str, strict: bool, field: &str, says: &str| {
        let opts = ServeOptions {
            strict,
            trajectory: false,
        };
        let err = respond(&m, text, opts).expect_err(text);
        let v: Value = serde_json::from_str(&err).unwrap();
        assert_eq!(v["kind"], "error", "{text}: {err}");
        assert_eq!(v["field"], field, "{text}: {err}");
        let message = v["message"].as_str().unwrap();
        assert!(message.contains(says), "{text}: {message}");
    };
    check(
        &with_q0(3, &above.to_string()),
        false,
        "q0[3]",
        &format!(
            "q0[3]: {above} rad outside the limits [{}, {}]",
            limits[3].lower, limits[3].upper
        ),
    );
    check(&with_q0(0, "-9"), false, "q0[0]", "outside the limits");
    check(
        r#"{"tool_pose":[0,0,0,0,0,0],"q0":[0,0]}"#,
        false,
        "q0",
        "expected 7",
    );
    check(
        r#"{"tool_pose":[0,0,0,0,0,0],"q0":[0,0,0,0,0,0,null]}"#,
        false,
        "q0[6]",
        "invalid type",
    );
    check(r#"{"tool_pose":[0,0,0]}"#, false, "tool_pose", "expected 6");
    check(
        r#"{"tool_pose":[0,0.2,0,0,0,0]}"#,
        false,
        "tool_pose[1]",
        "absurd",
    );
    check(
        r#"{"tool_pose":[0,0,0,0,0,3.5]}"#,
        false,
        "tool_pose[5]",
        "absurd",
    );
    check(
        r#"{"tool_pose":[1e308,0,0,0,0,0]}"#,
        false,
        "tool_pose[0]",
        "absurd",
    );
    check(
        r#"{"tool_pose":[0,0,0,"x",0,0]}"#,
        false,
        "tool_pose[3]",
        "invalid type",
    );
    check(
        r#"{"tool_pose":[0,0,0,0,0,0],"x":1}"#,
        false,
        "x",
        "unknown field `x`",
    );
    check("not json", false, "request", "expected");
    check(r#"{"q0":[]}"#, false, "request", "tool_pose");
    // Outside the trained range but not absurd: answered with the excess, refused under strict.
    let pose = r#"{"tool_pose":[0,0,0,0.2,0,0]}"#;
    check(pose, true, "tool_pose[3]", "outside the trained range");
    let answer = respond(&m, pose, ServeOptions::default())
        .unwrap()
        .pop()
        .unwrap();
    assert_eq!(answer["verdict"]["in_trained_range"], false);
    assert_eq!(
        answer["verdict"]["outside_range"][0]["field"],
        "tool_pose[3]"
    );
    assert_eq!(answer["verdict"]["outside_range"][0]["value"], 0.2);
    // Within the range (the corner included), strict answers.
    let r = small_range();
    let corner = format!(
        r#"{{"tool_pose":[{t},{t},-{t},{a},-{a},{a}]}}"#,
        t = r.max_translation_m,
        a = r.max_angle_rad
    );
    let strict = ServeOptions {
        strict: true,
        trajectory: false,
    };
    let answer = respond(&m, &corner, strict).unwrap().pop().unwrap();
    assert_eq!(answer["verdict"]["in_trained_range"], true, "{answer}");
}

#[test]
fn the_binary_keeps_serving_after_a_bad_line_and_old_files_have_no_verdict() {
    let dir = std::env::temp_dir().join(format!("tool-use-verdict-{}", std::process::id()));
    let (arm, model, _) = train_small(60, 60, CoupledConfig::standard());
    let path = dir.join("model.json");
    model.save(&arm, &path).unwrap();
    let input = "{\"tool_pose\":[0,0,0,0,0,0]}\nnot json\n\n{\"tool_pose\":[0,0,0,0.2,0,0]}\n";
    let (code, stdout, stderr) = run_with(&path, &[], input);
    assert_eq!(code, Some(1), "a refused line makes the exit 1: {stderr}");
    let lines: Vec<Value> = stdout
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let kinds: Vec<_> = lines.iter().map(|v| v["kind"].clone()).collect();
    assert_eq!(kinds, ["answer", "error", "answer"], "{stdout}");
    assert_eq!(lines[1]["line"], 2);
    assert_eq!(lines[2]["line"], 4);
    assert!(stderr.contains("line 2"), "{stderr}");
    // --strict refuses the fourth line and still answers the first.
    let (code, stdout, _) = run_with(&path, &["--strict"], input);
    assert_eq!(code, Some(1));
    let kinds: Vec<Value> = stdout
        .lines()
        .map(|l| serde_json::from_str::<Value>(l).unwrap()["kind"].clone())
        .collect();
    assert_eq!(kinds, ["answer", "error", "error"], "{stdout}");
    let (code, _, _) = run_with(&path, &["--strict"], "{\"tool_pose\":[0,0,0,0,0,0]}\n");
    assert_eq!(code, Some(0));

    // The same model as a version 2 file (before the domain): answered, verdict null; refused
    // under --strict.
    let mut old: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    // (Saved from a preset arm, the file holds its description too: version 4.)
    assert_eq!(old["version"], 4);
    old.as_object_mut().unwrap().remove("domain");
    old.as_object_mut().unwrap().remove("arm_description");
    old["version"] = 2.into();
    let old_path = dir.join("old.json");
    std::fs::write(&old_path, old.to_string()).unwrap();
    let (code, stdout, stderr) = run_with(&old_path, &[], "{\"tool_pose\":[0,0,0,0,0,0]}\n");
    assert_eq!(code, Some(0), "{stderr}");
    let v: Value = serde_json::from_str(stdout.trim()).unwrap();
    assert_eq!(v["verdict"], Value::Null);
    assert_eq!(v["success"], Value::Null);
    assert!(stderr.contains("records no domain"), "{stderr}");
    let (code, _, stderr) = run_with(&old_path, &["--strict"], "");
    assert_eq!(code, Some(2), "{stderr}");
    // A version 3 file without its domain is malformed, not old.
    old["version"] = 3.into();
    std::fs::write(&old_path, old.to_string()).unwrap();
    let (code, _, stderr) = run_with(&old_path, &[], "");
    assert!(code == Some(2) && stderr.contains("domain"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_trajectory_streams_every_step_and_ends_with_the_same_answer() {
    let (arm, model, _) = train_small(60, 60, CoupledConfig::standard());
    // A fine IK ELM on postures about the rest posture and their grasps (FK, root frame).
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let postures: Vec<Vec<f64>> = (0..30)
        .map(|_| {
            arm.rest_posture()
                .iter()
                .map(|q| q + rng.random_range(-0.05..0.05))
                .collect()
        })
        .collect();
    let hands: Vec<Vec<f64>> = postures
        .iter()
        .map(|q| arm.grasp_of(q).unwrap().0.to_array().to_vec())
        .collect();
    let fine = tool_use::coupled::train_fine_ik(
        &tool_use::FineIkConfig {
            net: {
                let mut sp = state_prediction::SpConfig::paper().with_dt(1.0);
                sp.elm = sp.elm.with_n_hidden(40);
                sp
            },
            ..tool_use::FineIkConfig::standard()
        },
        &hands,
        &postures,
        1,
    )
    .unwrap();
    let model = model.with_fine_ik(fine).unwrap();
    let m = served(&arm, &model);
    let text = r#"{"tool_pose":[0.005,0,0,0,0.02,0]}"#;
    let plain = respond(&m, text, ServeOptions::default()).unwrap();
    assert_eq!(plain.len(), 1);
    let opts = ServeOptions {
        strict: false,
        trajectory: true,
    };
    let lines = respond(&m, text, opts).unwrap();
    let (answer, steps) = lines.split_last().unwrap();
    assert_eq!(answer, &plain[0], "the hook changes no number");
    let stage = |s: &str| steps.iter().filter(|l| l["stage"] == s).count();
    assert_eq!(stage("coupled") as u64, answer["steps"].as_u64().unwrap());
    assert_eq!(
        stage("fine") as u64,
        answer["fine_ik"]["steps"].as_u64().unwrap()
    );
    assert!(steps.iter().all(|l| l["kind"] == "step" && l["line"] == 1));
    // Steps numbered from 1 in each stage, in order; the last step's posture is the answer's
    // when the fine run is kept.
    for s in ["coupled", "fine"] {
        let numbers: Vec<u64> = steps
            .iter()
            .filter(|l| l["stage"] == s)
            .map(|l| l["step"].as_u64().unwrap())
            .collect();
        assert!(numbers.iter().copied().eq(1..=numbers.len() as u64), "{s}");
    }
    if answer["fine_ik"]["kept"] == true {
        assert_eq!(steps.last().unwrap()["q"], answer["q"]);
    }
}

/// One mutation of a JSON value at a random node.
fn mutate(v: &mut Value, rng: &mut ChaCha8Rng) {
    // Count the nodes, pick one, walk to it.
    fn count(v: &Value) -> usize {
        1 + match v {
            Value::Array(a) => a.iter().map(count).sum(),
            Value::Object(o) => o.values().map(count).sum(),
            _ => 0,
        }
    }
    fn at(v: &mut Value, mut k: usize) -> &mut Value {
        if k == 0 {
            return v;
        }
        k -= 1;
        let children: Vec<&mut Value> = match v {
            Value::Array(a) => a.iter_mut().collect(),
            Value::Object(o) => o.values_mut().collect(),
            _ => unreachable!(),
        };
        for c in children {
            let n = count(c);
            if k < n {
                return at(c, k);
            }
            k -= n;
        }
        unreachable!()
    }
    let n = count(v);
    let node = at(v, rng.random_range(0..n));
    let replacement = match rng.random_range(0..14) {
        0 => Value::Null,
        1 => serde_json::json!(1e308),
        2 => serde_json::json!(-1e308),
        3 => serde_json::json!(-0.0),
        4 => serde_json::json!(0),
        5 => serde_json::json!(u64::MAX),
        6 => serde_json::json!(-1),
        7 => serde_json::json!("x"),
        8 => serde_json::json!(true),
        9 => serde_json::json!([]),
        10 => serde_json::json!({}),
        11 => Value::Array(vec![serde_json::json!(0.5); rng.random_range(1..2000)]),
        12 => {
            // Remove a key (or an element).
            match node {
                Value::Object(o) if !o.is_empty() => {
                    let key = o.keys().nth(rng.random_range(0..o.len())).unwrap().clone();
                    o.remove(&key);
                }
                Value::Array(a) if !a.is_empty() => {
                    a.remove(rng.random_range(0..a.len()));
                }
                _ => {}
            }
            return;
        }
        _ => {
            // Scale a number.
            if let Some(x) = node.as_f64() {
                serde_json::json!(x * 1e6 + 1.0)
            } else {
                Value::Null
            }
        }
    };
    *node = replacement;
}

/// A mutated text: one to three value mutations, sometimes a text-level one (a NaN token, a cut).
fn mutated(base: &Value, rng: &mut ChaCha8Rng) -> String {
    let mut v = base.clone();
    for _ in 0..rng.random_range(1..=3) {
        mutate(&mut v, rng);
    }
    let mut text = v.to_string();
    match rng.random_range(0..20) {
        0 => {
            if let Some(i) = text.find(|c: char| c.is_ascii_digit()) {
                text.replace_range(i..=i, "NaN");
            }
        }
        1 => text.truncate(rng.random_range(0..text.len())),
        _ => {}
    }
    text
}

#[test]
fn mutated_model_files_and_requests_never_panic() {
    let config = CoupledConfig {
        max_steps: 40,
        ..CoupledConfig::standard()
    };
    let (arm, model, _) = train_small(12, 6, config);
    // The file as `save` writes it: with the arm's description (its arm file and URDF).
    let text = model
        .to_json_with_arm(&arm, std::path::Path::new(""))
        .unwrap();
    let base: Value = serde_json::from_str(&text).unwrap();
    assert!(base.get("arm_description").is_some());
    let served_ok = ServedModel::from_json(&text).unwrap();
    let request: Value = serde_json::from_str(&format!(
        r#"{{"tool_pose":[0.005,0,0,0,0.02,0],"q0":{:?}}}"#,
        arm.rest_posture()
    ))
    .unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(26);
    let (mut loaded, mut answered, mut panics) = (0, 0, Vec::new());
    let n = 10_000;
    for i in 0..n {
        let file = mutated(&base, &mut rng);
        let req = mutated(&request, &mut rng);
        let opts = ServeOptions {
            strict: i % 2 == 0,
            trajectory: i % 7 == 0,
        };
        let result = catch_unwind(AssertUnwindSafe(|| {
            let mut lines = Vec::new();
            if let Ok(m) = ServedModel::from_json(&file) {
                loaded += 1;
                let _ = m.respond(1, r#"{"tool_pose":[0,0,0,0,0,0]}"#, &opts, &mut |l| {
                    lines.push(l)
                });
            }
            lines.clear();
            match served_ok.respond(1, &req, &opts, &mut |l| lines.push(l)) {
                Ok(()) => {
                    answered += 1;
                    let last: Value = serde_json::from_str(lines.last().unwrap()).unwrap();
                    assert_eq!(last["kind"], "answer");
                    // Every answered posture lies inside the joint limits.
                    let q: Vec<f64> = serde_json::from_value(last["q"].clone()).unwrap();
                    for (v, l) in q.iter().zip(arm.limits()) {
                        assert!(*v >= l.lower - 1e-9 && *v <= l.upper + 1e-9, "{req}");
                    }
                }
                Err(e) => {
                    let line: Value = serde_json::from_str(&error_line(1, &e)).unwrap();
                    assert_eq!(line["kind"], "error");
                    assert!(!line["message"].as_str().unwrap().is_empty());
                }
            }
        }));
        if result.is_err() {
            panics.push((file, req));
        }
    }
    assert!(
        panics.is_empty(),
        "{} of {n} panicked; first request: {}",
        panics.len(),
        panics[0].1
    );
    // Not vacuous: both kinds of outcome occur for both kinds of input.
    assert!(
        loaded > n / 10 && loaded < n,
        "{loaded} mutated files loaded"
    );
    assert!(
        answered > n / 50 && answered < n,
        "{answered} mutated requests answered"
    );
}
