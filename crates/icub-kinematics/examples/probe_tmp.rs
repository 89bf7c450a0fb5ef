#![allow(missing_docs)]
use rand::{RngExt, SeedableRng};
use std::hint::black_box;
fn cpu() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap();
    let rest = &s[s.rfind(')').unwrap() + 2..];
    let f: Vec<&str> = rest.split(' ').collect();
    (f[11].parse::<f64>().unwrap() + f[12].parse::<f64>().unwrap()) / 100.0
}
fn main() {
    let chain = icub_kinematics::icub::left_arm_v2().unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let qs: Vec<Vec<f64>> = (0..1000)
        .map(|_| {
            chain
                .limits()
                .iter()
                .map(|l| rng.random_range(l.lower..l.upper))
                .collect()
        })
        .collect();
    let mut frames = vec![glam::DAffine3::IDENTITY; chain.n_links()];
    let mut jac = [[0.0; 6]; 7];
    for _ in 0..3 {
        let n = 3_000_000;
        let t = cpu();
        for i in 0..n {
            black_box(chain.forward(black_box(&qs[i % 1000])).unwrap());
        }
        let fk = (cpu() - t) * 1e9 / n as f64;
        let t = cpu();
        for i in 0..n {
            black_box(chain.jacobian(black_box(&qs[i % 1000]), &mut jac).unwrap());
            black_box(&jac);
        }
        let jt = (cpu() - t) * 1e9 / n as f64;
        let t = cpu();
        for i in 0..n {
            black_box(
                chain
                    .forward_all(black_box(&qs[i % 1000]), &mut frames)
                    .unwrap(),
            );
            black_box(&frames);
        }
        let fa = (cpu() - t) * 1e9 / n as f64;
        println!("cpu ns: fk {fk:.0} jac {jt:.0} forward_all(11 frames, product path) {fa:.0}");
    }
}
