//! Extra sequence families as configs name them.

use tool_use::rand::SeedableRng;
use tool_use::rand_chacha::ChaCha8Rng;
use tool_use::state_prediction::{GaussianFamily, SequenceFamily, Variance};
use tool_use::stick_tool::{Stick, Wheel};
use tool_use::{AlongAxisSequences, ExtraFamily, GraspAxisSequences};

fn gaussian() -> ExtraFamily {
    ExtraFamily::Gaussian(GaussianFamily {
        n_sequences: 3,
        n_steps: 5,
        weight: 0.3,
        variance: Variance::Isotropic(0.3),
        unit_blocks: Vec::new(),
    })
}

fn along() -> ExtraFamily {
    ExtraFamily::AlongAxis(AlongAxisSequences::standard())
}

#[test]
fn every_kind_reads_back_as_written_and_keeps_its_shape_on_any_tool() {
    let axis = ExtraFamily::GraspAxis(GraspAxisSequences::standard());
    for f in [gaussian(), axis.clone(), along()] {
        let json = serde_json::to_string(&f).unwrap();
        assert_eq!(serde_json::from_str::<ExtraFamily>(&json).unwrap(), f);
    }
    assert!(
        serde_json::to_string(&axis)
            .unwrap()
            .starts_with(r#"{"grasp_axis":{"#)
    );
    assert!(
        serde_json::to_string(&gaussian())
            .unwrap()
            .starts_with(r#"{"gaussian":{"#)
    );
    assert!(
        serde_json::to_string(&along())
            .unwrap()
            .starts_with(r#"{"along_axis":{"#)
    );
    let (stick, wheel) = (Stick::paper(), Wheel::standard());
    for f in [gaussian(), axis, along()] {
        for family in [f.on(&stick), f.on(&wheel)] {
            assert_eq!(family.weight(), f.weight());
            assert_eq!(family.n_steps(), if f.needs_tool() { 10 } else { 5 });
        }
        let w = f.with_weight(0.125);
        assert_eq!(w.weight(), 0.125);
        assert_eq!(w.with_weight(f.weight()), f);
    }
}

#[test]
fn the_grasp_families_are_refused_on_a_net_whose_state_is_no_grasp() {
    for f in [
        ExtraFamily::GraspAxis(GraspAxisSequences::standard()),
        along(),
    ] {
        assert!(f.without_tool().is_none());
        f.validate(6, 6, true).unwrap();
        let e = f.validate(6, 7, false).unwrap_err().to_string();
        assert!(
            e.contains("needs a tool ELM") && e.contains(f.name()),
            "{e}"
        );
        // On a tool ELM the state must be a grasp.
        assert!(f.validate(6, 7, true).is_err());
    }
    assert!(gaussian().without_tool().is_some());
    gaussian().validate(6, 7, false).unwrap();
    // A Gaussian family's variance must fit the state.
    let mut g = gaussian();
    if let ExtraFamily::Gaussian(f) = &mut g {
        f.variance = Variance::PerComponent(vec![0.1; 3]);
    }
    assert!(g.validate(6, 7, false).is_err());
}

#[test]
fn along_axis_sequences_start_along_the_grasp_axis_and_run_back_onto_the_sample() {
    // A grasp on a turned stick: its axis is no frame axis.
    let d = tool_use::glam::DVec3::new(0.6, -0.64, 0.48).normalize();
    let x = [0.1, -0.2, 0.05, d.x, d.y, d.z];
    let f = AlongAxisSequences {
        along_variance: 0.04,
        variance: 1e-6,
        ..AlongAxisSequences::standard()
    };
    f.validate(6, 6).unwrap();
    let k = f.n_steps();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut along, mut across) = (0.0, 0.0);
    for s in 0..200 {
        let mut points = vec![0.0; 6 * k];
        f.sequence(0, s, &[0.0; 6], &x, &mut rng, &mut points);
        assert_eq!(&points[6 * (k - 1)..], &x, "the last point is the sample");
        let start = tool_use::glam::DVec3::from_slice(&points[..3])
            - tool_use::glam::DVec3::from_slice(&x[..3]);
        along += start.dot(d).powi(2);
        across += start.reject_from(d).length_squared();
        // Each point's axis is a unit vector, and the steps shrink toward the sample.
        let mut last_step = f64::INFINITY;
        for (a, b) in points.chunks_exact(6).zip(points.chunks_exact(6).skip(1)) {
            let axis = tool_use::glam::DVec3::from_slice(&a[3..]);
            assert!((axis.length() - 1.0).abs() < 1e-12);
            let step = tool_use::glam::DVec3::from_slice(&b[..3])
                .distance(tool_use::glam::DVec3::from_slice(&a[..3]));
            assert!(step <= last_step + 1e-15);
            last_step = step;
        }
    }
    // The start's offset: variance (1 - 1/K)^4 0.04 along the axis, about 1e-6 across it.
    let c4 = (1.0 - 1.0 / k as f64).powi(4);
    let (along, across) = (along / 200.0, across / 200.0);
    assert!((along / (c4 * 0.04) - 1.0).abs() < 0.25, "{along}");
    assert!(across < 1e-5, "{across}");
    // Bad variances are refused by name.
    for bad in [f64::NAN, -1.0] {
        let e = AlongAxisSequences {
            along_variance: bad,
            ..f
        }
        .validate(6, 6)
        .unwrap_err()
        .to_string();
        assert!(e.contains("along_variance"), "{e}");
    }
}
