//! The scalar type of the runtimes: f32 on most microcontrollers, f64 on the host.

use core::ops::{Add, AddAssign, Div, Mul, MulAssign, Neg, Sub, SubAssign};

/// The arithmetic the controller runtimes need; implemented for `f32` and `f64`.
pub trait Real:
    Copy
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + core::fmt::Debug
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The smallest positive normal number.
    const MIN_POSITIVE: Self;
    /// Conversion from f64 (rounding to nearest for f32), used to load designed gains.
    fn from_f64(x: f64) -> Self;
    /// Conversion to f64.
    fn to_f64(self) -> f64;
    /// Zero for a subnormal value, the value otherwise. Runtimes flush their states with it:
    /// a state decaying toward zero would otherwise spend thousands of samples in the
    /// subnormal range, where each operation costs up to 100 times more on common CPUs (and
    /// in software floating point on microcontrollers), while those values carry nothing
    /// a controller can use.
    #[inline(always)]
    fn flush_subnormal(self) -> Self {
        if self.magnitude() < Self::MIN_POSITIVE {
            Self::ZERO
        } else {
            self
        }
    }
    /// |self| (a sign-bit mask, so a loop of them vectorises).
    fn magnitude(self) -> Self;
    /// Clamps to [lo, hi].
    fn clamp_to(self, lo: Self, hi: Self) -> Self {
        if self < lo {
            lo
        } else if self > hi {
            hi
        } else {
            self
        }
    }
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const MIN_POSITIVE: Self = f32::MIN_POSITIVE;
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn magnitude(self) -> Self {
        self.abs()
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const MIN_POSITIVE: Self = f64::MIN_POSITIVE;
    fn from_f64(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn magnitude(self) -> Self {
        self.abs()
    }
}
