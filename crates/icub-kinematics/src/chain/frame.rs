//! The running frame of forward kinematics and the Jacobian, held as four columns of four lanes.
//!
//! glam's `DVec3` is three scalars, so its products compile to scalar instructions. Here each
//! column (x, y, z axes and translation) is `[x, y, z, 0]`: an element-wise operation on a column
//! becomes one AVX2 instruction (two SSE2 ones; LLVM's SLP vectoriser does this from the plain
//! loops below); the fourth lane stays 0. Sums of products use fused multiply-adds
//! (`f64::mul_add`, one rounding) in a fixed order, the same on every instruction set, so every
//! path gives the same bits.

use glam::{DAffine3, DVec3};

/// One column: `[x, y, z, 0]`.
pub(super) type Lanes = [f64; 4];

/// `a * s`, lane by lane.
#[inline(always)]
pub(super) fn scale(a: Lanes, s: f64) -> Lanes {
    [a[0] * s, a[1] * s, a[2] * s, a[3] * s]
}

/// `a * b`, lane by lane (`b` by reference: a memory operand of the product).
#[inline(always)]
pub(super) fn mul(a: Lanes, b: &Lanes) -> Lanes {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2], a[3] * b[3]]
}

/// `a + b`, lane by lane.
#[inline(always)]
pub(super) fn add(a: Lanes, b: Lanes) -> Lanes {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
}

/// `a * s + b`, lane by lane, each with one rounding (`f64::mul_add`).
#[inline(always)]
pub(super) fn scale_add(a: Lanes, s: f64, b: Lanes) -> Lanes {
    [
        a[0].mul_add(s, b[0]),
        a[1].mul_add(s, b[1]),
        a[2].mul_add(s, b[2]),
        a[3].mul_add(s, b[3]),
    ]
}

/// `a * b + c`, lane by lane, each with one rounding (`f64::mul_add`).
#[inline(always)]
pub(super) fn mul_add(a: Lanes, b: &Lanes, c: Lanes) -> Lanes {
    [
        a[0].mul_add(b[0], c[0]),
        a[1].mul_add(b[1], c[1]),
        a[2].mul_add(b[2], c[2]),
        a[3].mul_add(b[3], c[3]),
    ]
}

/// `-a`, lane by lane (exact).
#[inline(always)]
pub(super) fn neg(a: Lanes) -> Lanes {
    [-a[0], -a[1], -a[2], -a[3]]
}

/// A rigid transform: rotation columns `x`, `y`, `z` and `translation`, each `[x, y, z, 0]`.
#[derive(Debug, Clone, Copy)]
#[repr(align(32))]
pub(super) struct Frame {
    pub(super) x: Lanes,
    pub(super) y: Lanes,
    pub(super) z: Lanes,
    pub(super) translation: Lanes,
}

fn lanes(v: DVec3) -> Lanes {
    [v.x, v.y, v.z, 0.0]
}

fn vec3(l: Lanes) -> DVec3 {
    DVec3::new(l[0], l[1], l[2])
}

impl Frame {
    pub(super) fn from_affine(a: &DAffine3) -> Self {
        Self {
            x: lanes(a.matrix3.x_axis),
            y: lanes(a.matrix3.y_axis),
            z: lanes(a.matrix3.z_axis),
            translation: lanes(a.translation),
        }
    }

    #[inline(always)]
    pub(super) fn to_affine(self) -> DAffine3 {
        DAffine3 {
            matrix3: glam::DMat3::from_cols(vec3(self.x), vec3(self.y), vec3(self.z)),
            translation: vec3(self.translation),
        }
    }

    /// `self * Rz(angle)` for `s = sin(angle)`, `c = cos(angle)`.
    #[inline(always)]
    pub(super) fn rotate_z(&mut self, s: f64, c: f64) {
        let (x, y) = (self.x, self.y);
        self.x = scale_add(x, c, scale(y, s));
        self.y = scale_add(y, c, neg(scale(x, s)));
    }
}
