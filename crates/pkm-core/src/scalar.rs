//! The number type the model is written in.
//!
//! Kinematics, statics, the constraints and trajectory evaluation are written once, generic over
//! [`Scalar`], and evaluated with `f64`, with `num-dual`'s dual numbers (exact derivatives with
//! respect to the design variables or to time), and with enclosures such as intervals. The trait
//! asks only for what such a type can answer soundly: field arithmetic, `sqrt`, `sin_cos`,
//! `atan2`, conversions, and a sign that may be [`Sign::Unknown`] (an interval that straddles 0).
//! Nothing in the model branches on a comparison of two numbers of the generic type; where a
//! choice is made (pivoting, a reference sample), it is made on [`Scalar::value`].

use num_dual::{Dual64, DualSVec64};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// The sign of a number, or of every value an enclosure holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// Every value is negative.
    Negative,
    /// The number is exactly zero.
    Zero,
    /// Every value is positive.
    Positive,
    /// The enclosure holds values of both signs (or zero and another).
    Unknown,
}

/// The model's number type: `f64`, a dual number, or (later) an interval.
pub trait Scalar:
    nalgebra::Scalar
    + Copy
    + Send
    + Sync
    + num_traits::Zero
    + num_traits::One
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant (zero derivative, a point enclosure).
    fn from_f64(v: f64) -> Self;
    /// The value: `f64` itself, a dual number's real part, an enclosure's midpoint.
    fn value(&self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Sine and cosine.
    fn sin_cos(self) -> (Self, Self);
    /// Four-quadrant arctangent of `self / x`.
    fn atan2(self, x: Self) -> Self;
    /// Hyperbolic tangent (monotone, so an enclosure maps to the hull of its ends).
    fn tanh(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// The sign, possibly unknown for an enclosure.
    fn sign(&self) -> Sign;
    /// The sign as a number with sign(0) = 0 (Coulomb friction's form): −1, 0 or 1, and for an
    /// enclosure that holds 0 with other values, the hull of the signs it holds.
    fn signum0(self) -> Self;
    /// True when the value (every bound of an enclosure) is finite.
    fn is_finite(&self) -> bool;
    /// Square.
    #[inline]
    fn sq(self) -> Self {
        self * self
    }
}

impl Scalar for f64 {
    #[inline]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline]
    fn value(&self) -> f64 {
        *self
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    #[inline]
    fn tanh(self) -> Self {
        f64::tanh(self)
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn sign(&self) -> Sign {
        if *self > 0.0 {
            Sign::Positive
        } else if *self < 0.0 {
            Sign::Negative
        } else if *self == 0.0 {
            Sign::Zero
        } else {
            Sign::Unknown
        }
    }
    #[inline]
    fn signum0(self) -> Self {
        if self > 0.0 {
            1.0
        } else if self < 0.0 {
            -1.0
        } else {
            0.0
        }
    }
    #[inline]
    fn is_finite(&self) -> bool {
        f64::is_finite(*self)
    }
}

/// Dual numbers carry derivatives; their sign and `signum0` are those of the real part (the sign
/// function's derivative is zero away from 0).
macro_rules! impl_scalar_for_dual {
    ($t:ty, $re:ident) => {
        #[inline]
        fn from_f64(v: f64) -> Self {
            <$t>::from(v)
        }
        #[inline]
        fn value(&self) -> f64 {
            self.$re
        }
        #[inline]
        fn sqrt(self) -> Self {
            num_dual::DualNum::sqrt(&self)
        }
        #[inline]
        fn sin_cos(self) -> (Self, Self) {
            num_dual::DualNum::sin_cos(&self)
        }
        #[inline]
        fn atan2(self, x: Self) -> Self {
            num_dual::DualNum::atan2(&self, x)
        }
        #[inline]
        fn tanh(self) -> Self {
            num_dual::DualNum::tanh(&self)
        }
        #[inline]
        fn abs(self) -> Self {
            num_traits::Signed::abs(&self)
        }
        #[inline]
        fn sign(&self) -> Sign {
            self.$re.sign()
        }
        #[inline]
        fn signum0(self) -> Self {
            <$t>::from(self.$re.signum0())
        }
        #[inline]
        fn is_finite(&self) -> bool {
            self.$re.is_finite()
        }
    };
}

impl<const N: usize> Scalar for DualSVec64<N> {
    impl_scalar_for_dual!(DualSVec64<N>, re);
}

impl Scalar for Dual64 {
    impl_scalar_for_dual!(Dual64, re);
}

/// The derivative part of a dual number as a slice of partial derivatives (for gradients).
pub trait Gradient: Scalar {
    /// Write the partial derivatives into `out` (zeros when none are carried).
    fn gradient_into(&self, out: &mut [f64]);
}

impl Gradient for f64 {
    fn gradient_into(&self, out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
    }
}

impl<const N: usize> Gradient for DualSVec64<N> {
    fn gradient_into(&self, out: &mut [f64]) {
        match &self.eps.0 {
            Some(m) => out.copy_from_slice(m.as_slice()),
            None => out.iter_mut().for_each(|v| *v = 0.0),
        }
    }
}

/// Seed `x` as the independent variables of `N`-derivative duals.
pub fn seeded<const N: usize>(x: &[f64]) -> Vec<DualSVec64<N>> {
    (0..N)
        .map(|i| DualSVec64::<N>::from_re(x[i]).derivative(i))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f64_signs_and_friction_form() {
        assert_eq!(2.0f64.sign(), Sign::Positive);
        assert_eq!((-0.5f64).sign(), Sign::Negative);
        assert_eq!(0.0f64.sign(), Sign::Zero);
        assert_eq!(f64::NAN.sign(), Sign::Unknown);
        assert_eq!(0.0f64.signum0(), 0.0);
        assert_eq!((-3.0f64).signum0(), -1.0);
    }

    #[test]
    fn duals_carry_exact_derivatives() {
        let x = seeded::<2>(&[0.3, 2.0]);
        // f = sqrt(x0² + x1²)·sin(x0) + atan2(x1, x0)
        let f = (x[0].sq() + x[1].sq()).sqrt() * x[0].sin_cos().0 + x[1].atan2(x[0]);
        let mut g = [0.0; 2];
        f.gradient_into(&mut g);
        let h = 1e-6;
        let fv = |a: f64, b: f64| (a * a + b * b).sqrt() * a.sin() + b.atan2(a);
        let fd0 = (fv(0.3 + h, 2.0) - fv(0.3 - h, 2.0)) / (2.0 * h);
        let fd1 = (fv(0.3, 2.0 + h) - fv(0.3, 2.0 - h)) / (2.0 * h);
        assert!(
            (g[0] - fd0).abs() < 1e-8 && (g[1] - fd1).abs() < 1e-8,
            "{g:?}"
        );
        assert!((f.value() - fv(0.3, 2.0)).abs() < 1e-15);
        // sign(0) = 0 keeps a zero derivative; |x| has the derivative of the sign.
        let y = x[0] * -1.0;
        assert_eq!(y.sign(), Sign::Negative);
        let mut gy = [0.0; 2];
        y.abs().gradient_into(&mut gy);
        assert_eq!(gy, [1.0, 0.0]);
        y.signum0().gradient_into(&mut gy);
        assert_eq!(gy, [0.0, 0.0]);
    }
}
