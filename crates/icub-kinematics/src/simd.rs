//! Run-time choice of the instruction set for the FK and Jacobian sweep (the pattern of
//! `elm-core`'s activation module).
//!
//! The sweep is plain Rust on `[f64; 4]` columns; compiled for AVX2 + FMA (pulp's `V3`, chosen at
//! run time when the CPU has it) each column operation is one 256-bit instruction with
//! non-destructive operands, instead of two SSE2 instructions plus register copies. Only the
//! vector width changes: the same IEEE operations run in the same order. Products and sums are
//! fused only where the code says so (`f64::mul_add`: one instruction with FMA hardware, a
//! correctly rounded software routine without it; Rust never fuses `a * b + c` on its own), so
//! every path gives the same bits (tested against the SSE2 baseline and the per-step reference
//! path in `src/chain/tests.rs`, `every_code_path_gives_the_same_bits`). On an x86-64 CPU
//! without FMA (before 2013) the software routine makes FK several times slower.

use pulp::{Arch, Simd, WithSimd};

/// A computation to be compiled for the best SIMD instruction set available at run time.
pub(crate) trait Kernel {
    /// Its result.
    type Output;
    /// Runs it; everything it calls must be `#[inline(always)]` to get the SIMD features.
    fn run(self) -> Self::Output;
}

/// Runs `kernel` compiled for the best instruction set the CPU offers (AVX2 or SSE2 on x86-64).
#[inline(always)]
pub(crate) fn dispatch<K: Kernel>(kernel: K) -> K::Output {
    struct Op<K>(K);
    impl<K: Kernel> WithSimd for Op<K> {
        type Output = K::Output;
        #[inline(always)]
        fn with_simd<S: Simd>(self, _simd: S) -> K::Output {
            self.0.run()
        }
    }
    Arch::new().dispatch(Op(kernel))
}

/// [`dispatch`] without run-time detection: the baseline (SSE2 on x86-64) code path, so that
/// tests can check it gives the same bits.
#[cfg(test)]
pub(crate) fn baseline<K: Kernel>(kernel: K) -> K::Output {
    kernel.run()
}
