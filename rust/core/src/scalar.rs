//! The number types the structured linear solver runs on: `f64` for the real Radau system and
//! `Complex64` for its complex-conjugate pair (Radau IIA needs one real and one complex solve).

use num_complex::Complex64;
use std::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// Field operations used by the articulated-body solver; complex symmetric (not Hermitian) algebra.
pub trait Scalar:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + Mul<f64, Output = Self>
    + From<f64>
    + Send
    + Sync
    + 'static
{
    /// Additive identity.
    fn zero() -> Self {
        Self::from(0.0)
    }
    /// Real and imaginary parts.
    fn parts(self) -> (f64, f64);
    /// Build from real and imaginary parts (the imaginary part is dropped for `f64`).
    fn from_parts(re: f64, im: f64) -> Self;
}

impl Scalar for f64 {
    fn parts(self) -> (f64, f64) {
        (self, 0.0)
    }
    fn from_parts(re: f64, _im: f64) -> Self {
        re
    }
}

impl Scalar for Complex64 {
    fn parts(self) -> (f64, f64) {
        (self.re, self.im)
    }
    fn from_parts(re: f64, im: f64) -> Self {
        Complex64::new(re, im)
    }
}
