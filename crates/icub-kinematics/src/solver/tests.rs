//! Unit tests of `solver`.

use super::*;

#[test]
fn rotation_vector_matches_axis_angle() {
    let cases = [
        (DVec3::X, 0.3),
        (DVec3::new(1.0, 2.0, -1.0).normalize(), 2.0),
        (DVec3::Z, 1e-9),
        (DVec3::Y, std::f64::consts::PI - 1e-6),
    ];
    for (axis, angle) in cases {
        let r = rotation_vector(DMat3::from_axis_angle(axis, angle));
        assert!((r - axis * angle).length() < 1e-12, "{axis} {angle}: {r}");
    }
}

#[test]
fn cholesky_solves_spd_system() {
    let mut a = [4.0, 2.0, 0.4, 2.0, 5.0, 1.0, 0.4, 1.0, 3.0];
    let x = [1.0, -2.0, 0.5];
    let mut b = [0.0; 3];
    for i in 0..3 {
        b[i] = (0..3).map(|k| a[i * 3 + k] * x[k]).sum();
    }
    assert!(cholesky(&mut a, 3));
    cholesky_solve(&a, 3, &mut b);
    for i in 0..3 {
        assert!((b[i] - x[i]).abs() < 1e-14);
    }
}
