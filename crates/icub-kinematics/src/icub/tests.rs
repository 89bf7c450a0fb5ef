//! Unit tests of `icub`.

use super::*;

#[test]
fn rpy_of_inverts_the_urdf_convention() {
    let cases: [[f64; 3]; 5] = [
        [0.0, 0.0, 0.0],
        [0.3, -0.2, 0.1],
        [
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            0.0,
        ],
        [-1.0, std::f64::consts::FRAC_PI_2, 0.0],
        [2.5, 1.0, -3.0],
    ];
    for rpy in cases {
        let m = crate::chain::origin_transform([0.0; 3], rpy).matrix3;
        let rows = [
            [m.x_axis.x, m.y_axis.x, m.z_axis.x],
            [m.x_axis.y, m.y_axis.y, m.z_axis.y],
            [m.x_axis.z, m.y_axis.z, m.z_axis.z],
        ];
        let back = crate::chain::origin_transform([0.0; 3], rpy_of(&rows)).matrix3;
        assert!(back.abs_diff_eq(m, 1e-12), "{rpy:?}");
    }
    // H0 is exactly (pi/2, -pi/2, 0).
    assert_eq!(
        rpy_of(&LEFT_ARM_V2_H0),
        [
            std::f64::consts::FRAC_PI_2,
            -std::f64::consts::FRAC_PI_2,
            0.0
        ]
    );
}
