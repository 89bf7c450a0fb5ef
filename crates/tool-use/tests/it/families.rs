//! Extra sequence families as configs name them.

use tool_use::ExtraFamily;
use tool_use::GraspAxisSequences;
use tool_use::state_prediction::{GaussianFamily, Variance};
use tool_use::stick_tool::{Stick, Wheel};

fn gaussian() -> ExtraFamily {
    ExtraFamily::Gaussian(GaussianFamily {
        n_sequences: 3,
        n_steps: 5,
        weight: 0.3,
        variance: Variance::Isotropic(0.3),
        unit_blocks: Vec::new(),
    })
}

#[test]
fn both_kinds_read_back_as_written_and_keep_their_shape_on_any_tool() {
    let axis = ExtraFamily::GraspAxis(GraspAxisSequences::standard());
    for f in [gaussian(), axis.clone()] {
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
    let (stick, wheel) = (Stick::paper(), Wheel::standard());
    for f in [gaussian(), axis] {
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
fn the_grasp_axis_family_is_refused_on_a_net_whose_state_is_no_grasp() {
    let axis = ExtraFamily::GraspAxis(GraspAxisSequences::standard());
    assert!(axis.without_tool().is_none());
    assert!(gaussian().without_tool().is_some());
    axis.validate(6, 6, true).unwrap();
    let e = axis.validate(6, 7, false).unwrap_err().to_string();
    assert!(e.contains("needs a tool ELM"), "{e}");
    gaussian().validate(6, 7, false).unwrap();
    // A Gaussian family's variance must fit the state.
    let mut g = gaussian();
    if let ExtraFamily::Gaussian(f) = &mut g {
        f.variance = Variance::PerComponent(vec![0.1; 3]);
    }
    assert!(g.validate(6, 7, false).is_err());
}
