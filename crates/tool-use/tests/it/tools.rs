//! Any tool through D1 and a tool ELM: the steering wheel, and a toy tool written here, in this
//! file only, to show that a new tool needs no change in any crate.

use glam::DVec3;
use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use state_prediction::DynamicElm;
use stick_tool::{Grasp, Stick, Tool, ToolConfig, ToolConfigRange, Wheel, sample_dataset};
use tool_use::coupled::{tool_net_preset, train_tool_net};

/// A toy tool: a short bar of 0.2 m along the tool frame's y axis, 5 cm above the origin on z,
/// held anywhere with the grasp axis along the bar and the thumb toward +y.
struct Bar;

impl Bar {
    fn point(&self, p: &ToolConfig, t: f64) -> DVec3 {
        let r = p.rotation();
        p.s + 0.05 * r.z_axis + t * r.y_axis
    }
}

impl Tool for Bar {
    fn sample_grasp<R: Rng + ?Sized>(&self, p: &ToolConfig, rng: &mut R) -> Grasp {
        let t = rng.random_range(-0.1..=0.1);
        Grasp::new(self.point(p, t), p.rotation().y_axis)
    }

    fn position_error(&self, p: &ToolConfig, g: &Grasp) -> f64 {
        let t = (g.position - self.point(p, 0.0))
            .dot(p.rotation().y_axis)
            .clamp(-0.1, 0.1);
        g.position.distance(self.point(p, t))
    }

    fn orientation_error(&self, p: &ToolConfig, g: &Grasp) -> f64 {
        g.axis.angle_between(p.rotation().y_axis)
    }

    fn allows(&self, p: &ToolConfig, g: &Grasp) -> bool {
        g.axis.dot(p.rotation().y_axis) > 0.0
    }

    fn nearest_grasp(&self, p: &ToolConfig, g: &Grasp) -> Grasp {
        let t = (g.position - self.point(p, 0.0))
            .dot(p.rotation().y_axis)
            .clamp(-0.1, 0.1);
        Grasp::new(self.point(p, t), p.rotation().y_axis)
    }

    fn outline(&self, p: &ToolConfig) -> Vec<DVec3> {
        vec![self.point(p, -0.1), self.point(p, 0.1)]
    }
}

fn range() -> ToolConfigRange {
    ToolConfigRange {
        max_translation_m: 0.03,
        max_angle_rad: 15f64.to_radians(),
    }
}

/// D1 of `tool` (`n` samples, seed 9) and a tool ELM with R hidden neurons trained on it by SP.
fn trained<T: Tool>(tool: &T, n: usize, r: usize) -> DynamicElm {
    let d1 = sample_dataset(tool, &range(), n, &mut ChaCha8Rng::seed_from_u64(9));
    let poses: Vec<Vec<f64>> = d1.iter().map(|(p, _)| p.to_array().to_vec()).collect();
    let grasps: Vec<Vec<f64>> = d1.iter().map(|(_, g)| g.to_array().to_vec()).collect();
    let mut sp = tool_net_preset();
    sp.elm = sp.elm.with_n_hidden(r);
    train_tool_net(&sp, &[], &poses, &grasps, 1).unwrap()
}

/// One run of a tool ELM, judged by the tool's own geometry.
struct Run {
    p: ToolConfig,
    end: Grasp,
    position_m: f64,
    axis_rad: f64,
    allowed: bool,
}

/// Runs the net from valid grasps moved off the tool (up to 1.2 cm per coordinate, the axis
/// turned by up to about 10 deg) for tool poses drawn in the range.
fn settle<T: Tool>(tool: &T, net: &DynamicElm, n: usize) -> Vec<Run> {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    (0..n)
        .map(|_| {
            let p = range().sample(&mut rng);
            let g = tool.sample_grasp(&p, &mut rng);
            let mut x = g.to_array();
            for v in &mut x[..3] {
                *v += rng.random_range(-0.012..0.012);
            }
            for v in &mut x[3..] {
                *v += rng.random_range(-0.1..0.1);
            }
            net.project(&mut x);
            net.run(&p.to_array(), &mut x, 2000, 1e-9);
            let end = Grasp::from_slice(&x).unwrap();
            Run {
                p,
                end,
                position_m: tool.position_error(&p, &end),
                axis_rad: tool.orientation_error(&p, &end),
                allowed: tool.allows(&p, &end),
            }
        })
        .collect()
}

fn median(v: Vec<f64>) -> f64 {
    tool_use::trials::median(&v)
}

#[test]
fn a_toy_tool_defined_in_a_test_runs_through_d1_and_a_tool_elm() {
    let net = trained(&Bar, 800, 400);
    let runs = settle(&Bar, &net, 60);
    let pos = median(runs.iter().map(|r| r.position_m).collect());
    let ang = median(runs.iter().map(|r| r.axis_rad).collect());
    assert!(pos < 0.005, "median position error {pos} m");
    assert!(ang < 3f64.to_radians(), "median axis error {ang} rad");
    assert!(runs.iter().filter(|r| r.allowed).count() >= 57, "thumbs");
}

#[test]
fn the_wheel_tool_elm_settles_on_the_rim_all_the_way_round() {
    let wheel = Wheel::standard();
    // A ring that moves and turns with p needs more than the bar: with R = 400 and 800 samples
    // the median ends 1.8 cm off the rim; R = 1000 and 2000 samples give about 0.3 cm
    // (measured).
    let net = trained(&wheel, 2000, 1000);
    let runs = settle(&wheel, &net, 100);
    let pos = median(runs.iter().map(|r| r.position_m).collect());
    let ang = median(runs.iter().map(|r| r.axis_rad).collect());
    assert!(pos < 0.005, "median position error {pos} m");
    assert!(ang < 2f64.to_radians(), "median axis error {ang} rad");
    // Measured (this net, these starts): median 0.26 cm and 0.44 deg; on the rim within 1 cm
    // and 5 deg 90 of these 100 runs (185 of 200), with the thumb the morphology allows as
    // well 85 (173 of 200). The runs are seeded, so the bounds below catch a regression. The
    // misses start anywhere on
    // the rim and cross the wheel's inside, or slide into a side with the other side's thumb:
    // D1's local sequences never run between the sides, so the flow there is not trained.
    let near: Vec<&Run> = runs
        .iter()
        .filter(|r| r.position_m < 0.01 && r.axis_rad < 5f64.to_radians())
        .collect();
    assert!(
        near.len() >= 88,
        "{} of 100 runs end on the rim",
        near.len()
    );
    let allowed = near.iter().filter(|r| r.allowed).count();
    assert!(
        allowed >= 80,
        "{allowed} of 100 on the rim with an allowed thumb"
    );
    // A closed ring of fixpoints, not a few points: the runs end in every 45 deg sector of
    // the rim (the starts are spread round it).
    let mut sectors = [0usize; 8];
    for r in &runs {
        let phi = wheel.angle_of(&r.p, r.end.position) + std::f64::consts::PI;
        sectors[((phi / std::f64::consts::FRAC_PI_4) as usize).min(7)] += 1;
    }
    assert!(sectors.iter().all(|&c| c > 0), "sectors {sectors:?}");
}

/// The grasp-axis sequences on `tool`: from sample `x` (nominal pose) they end on the sample
/// with unit axes throughout, and their starts lie in the sample's hemisphere exactly where the
/// tool allows both thumbs.
fn grasp_axis_sequences_mirror_where_both_thumbs_are_allowed<T: Tool>(tool: &T, x: [f64; 6]) {
    use state_prediction::SequenceFamily;
    let family = tool_use::GraspAxisSequences::standard().on(tool);
    family.validate(6, 6).unwrap();
    assert!(family.validate(6, 7).is_err());
    let k = family.n_steps();
    let at = Grasp::from_array(x);
    let d = at.axis;
    let both = tool.allows(&ToolConfig::NOMINAL, &at)
        && tool.allows(&ToolConfig::NOMINAL, &Grasp::new(at.position, -d));
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let mut against = 0;
    for s in 0..200 {
        let mut points = vec![0.0; k * 6];
        family.sequence(0, s, &[0.0; 6], &x, &mut rng, &mut points);
        assert_eq!(&points[(k - 1) * 6..], &x, "the last point is the sample");
        for p in points.chunks_exact(6) {
            assert!((DVec3::new(p[3], p[4], p[5]).length() - 1.0).abs() < 1e-12);
        }
        against += usize::from(DVec3::new(points[3], points[4], points[5]).dot(d) < 0.0);
    }
    if both {
        assert_eq!(against, 0, "{x:?}: no start against the sample's direction");
    } else {
        assert!(against > 40, "{x:?}: starts anywhere ({against}/200)");
    }
}

#[test]
fn grasp_axis_sequences_teach_any_tools_morphology() {
    // The paper's stick: both thumbs over |t| <= 0.25 m, the inward one beyond.
    let stick = Stick::paper();
    for (t, dir) in [(0.0, 1.0), (0.1, -1.0), (-0.4, 1.0), (0.45, -1.0)] {
        grasp_axis_sequences_mirror_where_both_thumbs_are_allowed(
            &stick,
            [t, 0.0, 0.0, dir, 0.0, 0.0],
        );
    }
    // The wheel: both about 12 and 6 o'clock, thumb up at 3 and 9 o'clock.
    let wheel = Wheel::standard();
    for phi in [90f64, -90.0, 0.0, 180.0, 30.0] {
        let g = wheel.nearest_grasp(
            &ToolConfig::NOMINAL,
            &Grasp::new(
                wheel.rim_point(&ToolConfig::NOMINAL, phi.to_radians()),
                DVec3::Y,
            ),
        );
        let [a, b, c] = g.position.to_array();
        let [d, e, f] = g.axis.to_array();
        grasp_axis_sequences_mirror_where_both_thumbs_are_allowed(&wheel, [a, b, c, d, e, f]);
    }
}
