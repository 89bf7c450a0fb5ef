//! The start posture of the IK ELM's runs: its config shapes, its errors and its means.

use hysteresis_experiments::config::ExperimentConfig;
use hysteresis_experiments::fig9_right::Fig9RightConfig;
use hysteresis_experiments::io::write_atomic;
use hysteresis_experiments::robot_data::{self, RobotDataConfig};
use hysteresis_experiments::start::StartPosture;
use hysteresis_experiments::{ExperimentError, table1};
use icub_kinematics::icub::Family;

use crate::scratch_dir;

#[test]
fn every_start_posture_reads_back_as_written_in_the_configs_shapes() {
    for (start, json) in [
        (StartPosture::TrainingMean, r#""training_mean""#),
        (StartPosture::OwnFamilyMean, r#""family_mean""#),
        (
            StartPosture::FamilyMean(Family::Upper),
            r#"{"family_mean":"upper"}"#,
        ),
        (
            StartPosture::Posture(vec![0.5, -0.25]),
            r#"{"posture":[0.5,-0.25]}"#,
        ),
    ] {
        assert_eq!(serde_json::to_string(&start).unwrap(), json);
        assert_eq!(serde_json::from_str::<StartPosture>(json).unwrap(), start);
    }
}

#[test]
fn a_start_posture_the_type_does_not_know_is_refused_with_the_shapes_it_takes() {
    for (json, says) in [
        (r#""mean""#, "unknown start posture `mean`"),
        (r#"{"family": "upper"}"#, "unknown start posture `family`"),
        (r#"{"family_mean": "middle"}"#, "middle"),
        (r#"{}"#, "empty object"),
        (r#"{"family_mean": "upper", "posture": [0.0]}"#, "one key"),
        ("3", "a start posture"),
    ] {
        let e = serde_json::from_str::<StartPosture>(json)
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{json}: {e}");
    }
}

#[test]
fn means_average_the_chosen_samples_and_a_run_without_a_family_must_name_one() {
    let arm = ExperimentConfig::paper_arm().unwrap();
    let (train, _) =
        robot_data::generate_robot_dataset(&RobotDataConfig::paper(), &arm, 40, 3).unwrap();
    let mean_of = |keep: &dyn Fn(Family) -> bool| {
        let kept: Vec<_> = train.iter().filter(|s| keep(s.family)).collect();
        assert!(!kept.is_empty());
        (0..arm.dof())
            .map(|j| kept.iter().map(|s| s.q[j]).sum::<f64>() / kept.len() as f64)
            .collect::<Vec<f64>>()
    };
    let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
    let resolve = |s: &StartPosture, own| s.resolve("f", &arm, &train, own);
    let upper = mean_of(&|f| f == Family::Upper);
    let lower = mean_of(&|f| f == Family::Lower);
    assert!(!close(&upper, &lower));
    assert!(close(
        &resolve(&StartPosture::TrainingMean, None).unwrap(),
        &mean_of(&|_| true)
    ));
    assert!(close(
        &resolve(&StartPosture::OwnFamilyMean, Some(Family::Lower)).unwrap(),
        &lower
    ));
    for own in [None, Some(Family::Lower)] {
        assert!(close(
            &resolve(&StartPosture::FamilyMean(Family::Upper), own).unwrap(),
            &upper
        ));
    }
    // Table 1 starts each family from its own mean.
    let starts = table1::start_postures(&table1::Table1Config::paper(), &arm, &train).unwrap();
    assert!(close(&starts.upper, &upper) && close(&starts.lower, &lower));

    let e = resolve(&StartPosture::OwnFamilyMean, None).unwrap_err();
    assert!(
        matches!(&e, ExperimentError::Config { field, .. } if field == "f"),
        "{e}"
    );
    assert!(e.to_string().contains("family_mean"), "{e}");
    // A mean over no sample is an error, not a posture of zeros.
    let only_upper: Vec<_> = train
        .iter()
        .filter(|s| s.family == Family::Upper)
        .cloned()
        .collect();
    let e = StartPosture::FamilyMean(Family::Lower)
        .resolve("f", &arm, &only_upper, None)
        .unwrap_err();
    assert!(e.to_string().contains("no sample"), "{e}");
    let e = StartPosture::Posture(vec![f64::NAN; 7])
        .resolve("f", &arm, &train, None)
        .unwrap_err();
    assert!(e.to_string().contains("finite"), "{e}");
}

#[test]
fn fig9_right_refuses_its_own_family_and_a_config_file_may_switch_the_variant() {
    let cfg = Fig9RightConfig {
        start: StartPosture::OwnFamilyMean,
        ..Fig9RightConfig::paper()
    };
    let e = cfg.validate("fig9_right").unwrap_err();
    assert!(
        matches!(&e, ExperimentError::Config { field, .. } if field == "fig9_right.start"),
        "{e}"
    );
    // The preset starts Fig. 9 right from a named family's mean; a file giving a posture
    // replaces that variant (the patch does not merge the two into one object).
    assert!(matches!(
        ExperimentConfig::paper().fig9_right.start,
        StartPosture::FamilyMean(_)
    ));
    let dir = scratch_dir("start_posture_patch");
    let path = dir.join("config.json");
    let q = [0.1, 0.2, 0.0, 0.9, 0.0, 0.0, 0.0];
    let text = serde_json::json!({"fig9_right": {"start": {"posture": q}}}).to_string();
    write_atomic(&path, text.as_bytes()).unwrap();
    let cfg = ExperimentConfig::from_file(&path).unwrap();
    assert_eq!(cfg.fig9_right.start, StartPosture::Posture(q.to_vec()));
    assert_eq!(
        cfg.fig9_right.n_path_steps,
        ExperimentConfig::paper().fig9_right.n_path_steps
    );
}
