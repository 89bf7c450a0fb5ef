//! Which posture families the cartesian solver finds for one grasp on a stick in front of the
//! Franka Emika Panda: the measurement behind [`tool_use::ArmDescription::panda`]'s families
//! and typical postures.
//!
//! 40 grasps on a stick 0.5 m in front of the base and 0.3 m up, across it (along +y), the
//! grasp axis (hand x) alternately +y and -y; each solved from 40 starts uniform in the joint
//! limits (seed 5, no restarts). It prints each joint's histogram over the solutions, the
//! approach axis' (hand z) vertical component, whether the approach down and up are both found
//! at every grasp, each approach family's medoid posture, and for each joint whether its sign
//! (about 0 and about the middle of its limits) splits the solutions of every grasp.
//!
//! ```sh
//! cargo run --release -p tool-use --example panda_families
//! ```
use glam::DVec3;
use icub_kinematics::{Chain, IkTarget, Orientation, SolverConfig, solve};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn main() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/robots/franka_panda/panda.urdf"
    );
    let chain = Chain::from_urdf_file(path, "panda_link0", "panda_hand_tcp").unwrap();
    let limits = chain.limits().to_vec();
    let cfg = SolverConfig {
        max_restarts: 0,
        max_iterations: 200,
        ..SolverConfig::default()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut all: Vec<(usize, Vec<f64>, f64)> = Vec::new();
    let n_grasps = 40;
    for g in 0..n_grasps {
        let t = -0.2 + 0.4 * g as f64 / (n_grasps - 1) as f64;
        let axis = if g % 2 == 0 { DVec3::Y } else { DVec3::NEG_Y };
        let target = IkTarget {
            position: DVec3::new(0.5, t, 0.3),
            orientation: Orientation::Axis {
                tip_axis: DVec3::X,
                target: axis,
            },
        };
        for _ in 0..40 {
            let seed: Vec<f64> = limits
                .iter()
                .map(|l| rng.random_range(l.lower..l.upper))
                .collect();
            let s = solve(&chain, &target, &seed, &cfg).unwrap();
            if s.position_error_m < 1e-4 && s.orientation_error_rad < 1e-3 {
                let pose = chain.forward(&s.q).unwrap();
                let approach_z = (pose.matrix3 * DVec3::Z).z;
                all.push((g, s.q.clone(), approach_z));
            }
        }
    }
    println!("{} solutions over {n_grasps} grasps", all.len());
    for j in 0..7 {
        let (lo, hi) = (limits[j].lower, limits[j].upper);
        let mut hist = [0usize; 10];
        for (_, q, _) in &all {
            let k = (((q[j] - lo) / (hi - lo) * 10.0) as usize).min(9);
            hist[k] += 1;
        }
        println!("q{} [{lo:.2}, {hi:.2}]: {:?}", j + 1, hist);
    }
    let mut hist = [0usize; 10];
    for (_, _, z) in &all {
        hist[(((z + 1.0) / 2.0 * 10.0) as usize).min(9)] += 1;
    }
    println!("approach z [-1, 1]: {hist:?}");
    // The approach axis (tcp z, the finger direction) down or up: per grasp, both present?
    let mut both = 0;
    for g in 0..n_grasps {
        let z: Vec<f64> = all.iter().filter(|a| a.0 == g).map(|a| a.2).collect();
        if z.iter().any(|v| *v < 0.0) && z.iter().any(|v| *v > 0.0) {
            both += 1;
        }
    }
    println!("approach down and up both found at {both} of {n_grasps} grasps");
    for (name, down) in [
        ("from above (approach down)", true),
        ("from below (approach up)", false),
    ] {
        let fam: Vec<&Vec<f64>> = all
            .iter()
            .filter(|a| (a.2 < 0.0) == down)
            .map(|a| &a.1)
            .collect();
        let mean: Vec<f64> = (0..7)
            .map(|j| fam.iter().map(|q| q[j]).sum::<f64>() / fam.len() as f64)
            .collect();
        let medoid = fam
            .iter()
            .min_by(|a, b| {
                let d = |q: &Vec<f64>| {
                    q.iter()
                        .zip(&mean)
                        .map(|(x, m)| (x - m).powi(2))
                        .sum::<f64>()
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let deg: Vec<String> = medoid
            .iter()
            .map(|v| format!("{:.0}", v.to_degrees()))
            .collect();
        println!(
            "{name}: {} solutions, medoid (deg) [{}]",
            fam.len(),
            deg.join(", ")
        );
    }
    // Candidate classifiers: per joint, the sign of q_j - c for c = 0 and the limits' mid.
    for j in 0..7 {
        for c in [0.0, 0.5 * (limits[j].lower + limits[j].upper)] {
            let mut both = 0;
            let mut above = 0;
            for g in 0..n_grasps {
                let qs: Vec<&Vec<f64>> = all.iter().filter(|a| a.0 == g).map(|a| &a.1).collect();
                let a = qs.iter().filter(|q| q[j] > c).count();
                above += a;
                if a > 0 && a < qs.len() {
                    both += 1;
                }
            }
            println!(
                "q{} > {c:.3}: {above} of {} above; both families at {both} of {n_grasps} grasps",
                j + 1,
                all.len()
            );
        }
    }
}
