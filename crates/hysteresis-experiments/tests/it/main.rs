//! API tests of `hysteresis-experiments`: datasets, files, configs, protocols on small inputs.

mod embodied;
mod fig56;
mod fig9_variants;
mod graspability;
mod ik_figs;
mod plots_arm;
mod start;
mod stats;

use std::path::{Path, PathBuf};

use glam::DVec3;
use hysteresis_experiments::ExperimentError;
use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::dataset::{self, ToolDataConfig};
use hysteresis_experiments::io::write_atomic;
use hysteresis_experiments::placement::Placement;
use hysteresis_experiments::robot_data::{self, RobotDataConfig};
use icub_kinematics::icub;
use stick_tool::{Grasp, Stick, Tool};

/// A fresh folder under the target directory for one test.
fn scratch_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn small_tool_config() -> ToolDataConfig {
    ToolDataConfig {
        n_samples: 50,
        ..ToolDataConfig::paper()
    }
}

#[test]
fn tool_dataset_is_valid_deterministic_and_round_trips_bit_for_bit() {
    let cfg = small_tool_config();
    let a = dataset::generate_tool_dataset(&cfg);
    assert_eq!(a, dataset::generate_tool_dataset(&cfg));
    let stick = Stick::paper();
    for s in &a {
        assert!(cfg.range.contains(&s.config));
        assert!(stick.position_error(&s.config, &s.grasp) < 1e-12);
        assert!(stick.respects_morphology(&s.config, &s.grasp));
    }
    let csv = dataset::tool_csv(&a);
    assert!(csv.starts_with("s1,s2,s3,theta1,theta2,theta3,px,py,pz,dx,dy,dz\n"));
    let back = dataset::parse_tool_csv(Path::new("mem.csv"), &csv).unwrap();
    assert_eq!(back, a, "shortest round-trip formatting keeps every bit");
    assert_eq!(dataset::tool_csv(&back), csv);
}

/// Each malformed file gives a dataset error naming the file and the line.
#[test]
fn malformed_tool_csv_is_rejected_with_file_and_line() {
    let good = dataset::tool_csv(&dataset::generate_tool_dataset(&small_tool_config()));
    let header = good.lines().next().unwrap();
    let row = good.lines().nth(1).unwrap();
    let cases: Vec<(String, usize, &str)> = vec![
        (String::new(), 1, "empty"),
        (format!("{header}\n"), 1, "no data rows"),
        (format!("a,b\n{row}\n"), 1, "header"),
        (format!("{header}\n{row}\n1,2,3\n"), 3, "fields"),
        (format!("{header}\n{row},7\n"), 2, "13 fields"),
        (format!("{header}\n0,0,0,0,0,0,0,0,0,x,0,0\n"), 2, "`dx`"),
        (
            format!("{header}\n0,0,0,0,0,0,0,0,0,NaN,0,0\n"),
            2,
            "not a finite number",
        ),
        (
            format!("{header}\n0,0,0,0,0,0,0,0,0,2,0,0\n"),
            2,
            "length 2",
        ),
    ];
    for (text, line, needle) in cases {
        match dataset::parse_tool_csv(Path::new("fixtures/bad.csv"), &text) {
            Err(e @ ExperimentError::Dataset { line: l, .. }) => {
                let msg = e.to_string();
                assert_eq!(l, line, "{msg}");
                assert!(msg.starts_with("fixtures/bad.csv:"), "{msg}");
                assert!(msg.contains(needle), "{msg} should mention {needle}");
            }
            other => panic!("expected a dataset error for {text:?}, got {other:?}"),
        }
    }
}

#[test]
fn missing_dataset_file_names_the_path() {
    let err = dataset::read_tool_csv(Path::new("/nonexistent/tool_train.csv")).unwrap_err();
    assert!(matches!(err, ExperimentError::Io { .. }));
    assert!(err.to_string().contains("/nonexistent/tool_train.csv"));
}

#[test]
fn robot_dataset_records_the_reached_pose_and_is_thread_count_independent() {
    let arm = ExperimentConfig::paper_arm().unwrap();
    let chain = icub::left_arm_v2().unwrap();
    let cfg = RobotDataConfig::paper();
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| robot_data::generate_robot_dataset(&cfg, &arm, 12, 99).unwrap())
    };
    let (a, stats_a) = run(1);
    let (b, stats_b) = run(2);
    assert_eq!(a, b);
    assert_eq!(stats_a, stats_b);
    let constraints = icub::left_arm_v2_constraints();
    for s in &a {
        let pose = chain.forward(&s.q).unwrap();
        // e = FK(q), exactly.
        assert_eq!(pose.translation, s.position);
        assert!(
            (pose.matrix3 * icub::GRASP_AXIS)
                .normalize()
                .distance(s.axis)
                < 1e-15
        );
        // The family label agrees with the reached point axis.
        assert_eq!(icub::family_of(&pose.matrix3), Some(s.family));
        assert!(constraints.is_satisfied(&s.q, 1e-9));
        for i in 0..3 {
            assert!(
                s.position[i] > cfg.box_min_m[i] - 1e-3 && s.position[i] < cfg.box_max_m[i] + 1e-3
            );
        }
    }
    let kept: usize = stats_a.families.values().map(|f| f.accepted).sum();
    assert_eq!(kept, 12);
    // CSV round trip.
    let csv = robot_data::robot_csv(&arm, &a).unwrap();
    assert!(csv.starts_with("px,py,pz,dx,dy,dz,q1,q2,q3,q4,q5,q6,q7,family\n"));
    assert_eq!(
        robot_data::parse_robot_csv(Path::new("m.csv"), &csv, &arm).unwrap(),
        a
    );
    // A file of another arm's width is named as a header error.
    let torso = tool_use::ArmDescription::icub_left_v2_torso().unwrap();
    let err = robot_data::parse_robot_csv(Path::new("m.csv"), &csv, &torso).unwrap_err();
    assert!(
        matches!(err, ExperimentError::Dataset { line: 1, .. }),
        "{err}"
    );
    // An unknown family is named.
    let bad = csv
        .replacen("upper", "sideways", 1)
        .replacen("lower", "sideways", 1);
    let err = robot_data::parse_robot_csv(Path::new("m.csv"), &bad, &arm).unwrap_err();
    assert!(err.to_string().contains("sideways"), "{err}");
}

#[test]
fn unreachable_box_is_a_generation_error_not_a_hang() {
    let arm = ExperimentConfig::paper_arm().unwrap();
    let cfg = RobotDataConfig {
        box_min_m: [2.0, 2.0, 2.0],
        box_max_m: [2.1, 2.1, 2.1],
        max_draws_per_sample: 3,
        ..RobotDataConfig::paper()
    };
    let err = robot_data::generate_robot_dataset(&cfg, &arm, 2, 1).unwrap_err();
    assert!(matches!(err, ExperimentError::Generation { .. }), "{err}");
}

#[test]
fn a_posture_of_the_wrong_length_is_a_typed_error_for_d2_and_table_1() {
    use hysteresis_experiments::start::StartPosture;
    use hysteresis_experiments::table1::{self, StartPostures, Table1Config};
    let arm = ExperimentConfig::paper_arm().unwrap();
    let is_6_of_7 = |err: &ExperimentError| {
        matches!(
            err,
            ExperimentError::Posture {
                expected: 7,
                found: 6,
                ..
            }
        )
    };
    // D2: a 6-angle solver start for the 7-joint arm.
    let mut cfg = RobotDataConfig::paper();
    cfg.start_posture_rad.pop();
    let err = robot_data::generate_robot_dataset(&cfg, &arm, 2, 1).unwrap_err();
    assert!(is_6_of_7(&err), "{err}");
    assert!(
        err.to_string().contains("robot_data.start_posture_rad"),
        "{err}"
    );
    assert!(is_6_of_7(
        &cfg.validate_for("robot_data", &arm).unwrap_err()
    ));
    let mut exp = ExperimentConfig::paper();
    exp.robot_data = cfg;
    assert!(is_6_of_7(&exp.validate().unwrap_err()));

    // Table 1: a given 6-angle start, in the config and as start postures.
    let (train, _) =
        robot_data::generate_robot_dataset(&RobotDataConfig::paper(), &arm, 4, 7).unwrap();
    let t1 = Table1Config {
        start: StartPosture::Posture(vec![0.0; 6]),
        ..Table1Config::paper()
    };
    t1.validate("table1").unwrap();
    assert!(is_6_of_7(&t1.validate_for("table1", &arm).unwrap_err()));
    let err = table1::start_postures(&t1, &arm, &train).unwrap_err();
    assert!(is_6_of_7(&err), "{err}");
    let mut sp = ExperimentConfig::paper().ik_net;
    sp.elm = sp.elm.with_n_hidden(20);
    let net = hysteresis_experiments::model::train_ik_net(&sp, &[], &train, 1).unwrap();
    let starts = StartPostures {
        upper: vec![0.0; 6],
        lower: vec![0.0; 7],
    };
    let err = table1::run_samples(&Table1Config::paper(), &net, &arm, &starts, &train).unwrap_err();
    assert!(is_6_of_7(&err), "{err}");
    // The right length runs.
    let starts = table1::start_postures(&Table1Config::paper(), &arm, &train).unwrap();
    let runs = table1::run_samples(&Table1Config::paper(), &net, &arm, &starts, &train).unwrap();
    assert_eq!(runs.len(), train.len());
}

#[test]
fn cross_family_sequences_start_at_the_nearest_other_family_where_only_one_family_lies() {
    use hysteresis_experiments::model::{self, CrossFamilySequences, IkSequences};
    use icub_kinematics::icub::Family;
    let sample = |x: f64, family, q0: f64| robot_data::RobotSample {
        position: DVec3::new(x, 0.0, 0.0),
        axis: DVec3::Y,
        q: vec![q0; 7],
        family,
    };
    // Upper at 0 and 0.03 m, lower at 0.02 m (near both) and at 0.5 m (alone).
    let data = [
        sample(0.0, Family::Upper, 1.0),
        sample(0.03, Family::Upper, 2.0),
        sample(0.02, Family::Lower, 3.0),
        sample(0.5, Family::Lower, 4.0),
    ];
    let cross = CrossFamilySequences::preset();
    cross.validate("ik_cross_sequences").unwrap();
    let starts = cross.starts(&data);
    let first: Vec<f64> = starts.iter().map(|q| q[0]).collect();
    // Near samples keep their own posture; the lonely lower one starts at the nearest upper
    // sample's (0.03 m, q = 2).
    assert_eq!(first, [1.0, 2.0, 3.0, 2.0]);
    // An axis beyond the angle makes the neighbour not count: with the near lower sample's
    // axis turned by 90 deg every sample is alone, and starts at the nearest other-family
    // sample by position, whatever its axis.
    let mut turned = data.clone();
    turned[2].axis = DVec3::X;
    let first: Vec<f64> = cross.starts(&turned).iter().map(|q| q[0]).collect();
    assert_eq!(first, [3.0, 3.0, 2.0, 2.0]);
    // They change the net, deterministically.
    let arm = ExperimentConfig::paper_arm().unwrap();
    let (train, _) =
        robot_data::generate_robot_dataset(&RobotDataConfig::paper(), &arm, 6, 7).unwrap();
    let mut sp = ExperimentConfig::paper().ik_net;
    sp.elm = sp.elm.with_n_hidden(30);
    let net = |cross: Option<&CrossFamilySequences>| {
        let seqs = IkSequences {
            families: &[],
            start: None,
            cross,
            revisits: None,
        };
        model::train_ik_net_with(&sp, &seqs, &train, 1)
            .unwrap()
            .to_json()
            .unwrap()
    };
    assert_eq!(net(Some(&cross)), net(Some(&cross)));
    assert_ne!(net(Some(&cross)), net(None));
    assert_eq!(
        net(None),
        model::train_ik_net(&sp, &[], &train, 1)
            .unwrap()
            .to_json()
            .unwrap()
    );
    // Bad values are refused by field, in the experiment config too.
    for (bad, field) in [
        (
            CrossFamilySequences {
                n_steps: 1,
                ..cross
            },
            "n_steps",
        ),
        (
            CrossFamilySequences {
                radius_m: f64::NAN,
                ..cross
            },
            "radius_m",
        ),
        (
            CrossFamilySequences {
                weight: -0.1,
                ..cross
            },
            "weight",
        ),
    ] {
        let mut cfg = ExperimentConfig::paper();
        cfg.ik_cross_sequences = Some(bad);
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("ik_cross_sequences.{field}")), "{e}");
    }
}

#[test]
fn start_sequences_need_start_postures_of_the_state_length_and_change_the_ik_net() {
    use hysteresis_experiments::model::{StartSequences, train_ik_net, train_ik_net_from_starts};
    use hysteresis_experiments::table1::{self, Table1Config};
    let arm = ExperimentConfig::paper_arm().unwrap();
    let (train, _) =
        robot_data::generate_robot_dataset(&RobotDataConfig::paper(), &arm, 6, 7).unwrap();
    let mut sp = ExperimentConfig::paper().ik_net;
    sp.elm = sp.elm.with_n_hidden(30);
    let seq = StartSequences::preset();
    seq.validate("ik_start_sequences").unwrap();
    let starts = table1::start_postures(&Table1Config::paper(), &arm, &train).unwrap();
    let with = |s: &StartSequences| {
        train_ik_net_from_starts(&sp, &[], Some((s, &starts)), &train, 1).unwrap()
    };
    // Deterministic, and another net than without them (their rows enter the ridge sums).
    let a = with(&seq);
    assert_eq!(a.to_json().unwrap(), with(&seq).to_json().unwrap());
    let plain = train_ik_net(&sp, &[], &train, 1).unwrap();
    assert_ne!(a.to_json().unwrap(), plain.to_json().unwrap());
    // A start posture of the wrong length is refused before anything is drawn.
    let short = table1::StartPostures {
        upper: vec![0.0; 6],
        lower: vec![0.0; 6],
    };
    assert!(train_ik_net_from_starts(&sp, &[], Some((&seq, &short)), &train, 1).is_err());
    // Bad values are refused by field, in the experiment config too.
    for (bad, field) in [
        (StartSequences { n_steps: 1, ..seq }, "n_steps"),
        (
            StartSequences {
                variance: -1.0,
                ..seq
            },
            "variance",
        ),
        (
            StartSequences {
                weight: f64::NAN,
                ..seq
            },
            "weight",
        ),
    ] {
        let mut cfg = ExperimentConfig::paper();
        cfg.ik_start_sequences = Some(bad);
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains(&format!("ik_start_sequences.{field}")), "{e}");
    }
}

#[test]
fn placement_maps_the_nominal_stick_in_front_of_the_left_shoulder() {
    let pl = Placement::paper();
    pl.validate("placement").unwrap();
    let right_end = pl.grasp_to_root(&Grasp::new(DVec3::new(0.5, 0.0, 0.0), DVec3::X));
    assert!(right_end.position.distance(DVec3::new(-0.225, 0.30, 0.125)) < 1e-15);
    assert!(right_end.axis.distance(DVec3::Y) < 1e-15);
    let g = Grasp::new(DVec3::new(0.1, -0.2, 0.3), DVec3::new(0.0, 0.6, 0.8));
    let back = pl.grasp_to_tool(&pl.grasp_to_root(&g));
    assert!(back.position.distance(g.position) < 1e-15 && back.axis.distance(g.axis) < 1e-15);
    let bad = Placement {
        tool_z_in_root: DVec3::Y,
        ..Placement::paper()
    };
    let err = bad.validate("placement").unwrap_err();
    assert!(
        err.to_string().contains("placement.tool_z_in_root"),
        "{err}"
    );
}

#[test]
fn config_files_name_the_file_and_the_field() {
    let dir = scratch_dir("config_files");
    // The preset round-trips through JSON.
    let preset = ExperimentConfig::paper();
    let path = dir.join("paper.json");
    write_atomic(&path, serde_json::to_string(&preset).unwrap().as_bytes()).unwrap();
    assert_eq!(ExperimentConfig::from_file(&path).unwrap(), preset);
    // A partial file takes the preset's other values.
    let path = dir.join("partial.json");
    write_atomic(&path, br#"{"network_seeds": [9]}"#).unwrap();
    assert_eq!(
        ExperimentConfig::from_file(&path).unwrap().network_seeds,
        vec![9]
    );
    // ... at every depth: a nested object that names one field keeps the preset's others
    // (here the Table 1 protocol's start posture and tolerances).
    let path = dir.join("nested.json");
    write_atomic(
        &path,
        br#"{"table1": {"max_steps": 20000}, "tool_use": {"trials": {"n_trials": 7}}}"#,
    )
    .unwrap();
    let cfg = ExperimentConfig::from_file(&path).unwrap();
    let mut expected = ExperimentConfig::paper();
    expected.table1.max_steps = 20000;
    expected.tool_use.trials.n_trials = 7;
    assert_eq!(cfg, expected);
    // A wrong type deep inside names its dotted path and the file.
    let path = dir.join("nested_type.json");
    write_atomic(&path, br#"{"table1": {"max_steps": "many"}}"#).unwrap();
    let msg = ExperimentConfig::from_file(&path).unwrap_err().to_string();
    assert!(
        msg.contains("table1.max_steps") && msg.contains("nested_type.json"),
        "{msg}"
    );
    // Text that is not JSON names the file, line and column.
    let path = dir.join("broken.json");
    write_atomic(&path, b"{\n  \"network_seeds\": [9,\n}").unwrap();
    let msg = ExperimentConfig::from_file(&path).unwrap_err().to_string();
    assert!(
        msg.contains("broken.json") && msg.contains("line 3"),
        "{msg}"
    );
    // An unknown field is an error naming the file and the field.
    let path = dir.join("typo.json");
    write_atomic(&path, br#"{"network_sedes": [9]}"#).unwrap();
    let msg = ExperimentConfig::from_file(&path).unwrap_err().to_string();
    assert!(
        msg.contains("typo.json") && msg.contains("network_sedes"),
        "{msg}"
    );
    // A wrong value is a config error naming the field.
    let path = dir.join("bad.json");
    write_atomic(&path, br#"{"fig7": {"trials": 0, "steps": 10, "start_box_m": 1.0, "range": {"max_translation_m": 0.1, "max_angle_rad": 0.5}, "seed": 1}}"#).unwrap();
    let msg = ExperimentConfig::from_file(&path).unwrap_err().to_string();
    assert!(msg.contains("fig7.trials"), "{msg}");
    let mut cfg = ExperimentConfig::paper();
    cfg.robot_data.box_min_m[2] = 1.0;
    assert!(
        cfg.validate()
            .unwrap_err()
            .to_string()
            .contains("robot_data.box_min_m")
    );
    let mut cfg = ExperimentConfig::paper();
    cfg.tool_net.dt = -1.0;
    assert!(cfg.validate().unwrap_err().to_string().contains("tool_net"));
}

#[test]
fn atomic_write_leaves_no_temporary_file() {
    let dir = scratch_dir("atomic");
    let path = dir.join("sub/x.txt");
    write_atomic(&path, b"one").unwrap();
    write_atomic(&path, b"two").unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
    let names: Vec<_> = std::fs::read_dir(dir.join("sub"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(names, vec![std::ffi::OsString::from("x.txt")]);
}

#[test]
fn fig9_left_switches_are_read_from_the_traces_and_the_figure_is_written() {
    use hysteresis_experiments::fig9::{self, Fig9LeftConfig};
    use hysteresis_experiments::model;
    use state_prediction::SpConfig;
    // A tiny paper-local tool ELM: the traces have the ramp's length and ends, and a switch is
    // reported exactly when the d_1 trace changes sign (measured, never assumed).
    let data = dataset::generate_tool_dataset(&small_tool_config());
    let mut sp = SpConfig::paper().with_dt(1.0);
    sp.elm = sp.elm.with_n_hidden(60);
    let net = model::train_tool_net(&sp, &[], &Stick::paper(), &data, 1).unwrap();
    let cfg = Fig9LeftConfig {
        settle_steps: 10,
        ramp_points: 20,
        steps_per_point: 3,
        ..Fig9LeftConfig::paper()
    };
    cfg.validate("fig9_left").unwrap();
    let r = fig9::run(&cfg, &net).unwrap();
    assert_eq!(r.e1_forward_m.len(), 20);
    assert_eq!(r.d1_backward.len(), 20);
    assert_eq!(r.e1_forward_m[0], -0.5);
    assert_eq!(r.e1_backward_m[19], -0.5);
    let flips_fwd = r.d1_forward.windows(2).any(|w| w[0] > 0.0 && w[1] <= 0.0);
    assert_eq!(flips_fwd, r.switch_forward_m.is_some());
    assert_eq!(
        r.loop_width_m.is_some(),
        r.switch_forward_m.is_some() && r.switch_backward_m.is_some()
    );
    // The figure: an SVG with both sweeps, the axis labels with units and the legend.
    let dir = scratch_dir("fig9_svg");
    let path = dir.join("figures/fig9_left.svg");
    hysteresis_experiments::figures::fig9_left_svg(&r, 0.25, "test", &path).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"));
    for needle in [
        "going right",
        "going left",
        "range of indifference",
        "(m)",
        "<polyline",
    ] {
        assert!(svg.contains(needle), "the SVG lacks {needle}");
    }
    let bad = Fig9LeftConfig {
        ramp_points: 1,
        ..Fig9LeftConfig::paper()
    };
    assert!(
        bad.validate("fig9_left")
            .unwrap_err()
            .to_string()
            .contains("fig9_left.ramp_points")
    );
}

#[test]
fn every_committed_experiment_config_reads_and_validates() {
    // The files `cargo xtask reproduce --config` and `golden` take: a config that stops parsing
    // (a renamed field, a changed shape) fails here, not in a reader's hands.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("fixtures/configs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.push(root.join("fixtures/golden/config.json"));
    assert!(files.len() >= 3, "{files:?}");
    let arm = ExperimentConfig::paper_arm().unwrap();
    for f in &files {
        let cfg = ExperimentConfig::from_file(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        cfg.validate_for(&arm)
            .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
    }
}
