//! Enclosures: closed intervals of reals with outward rounding, and first-order interval
//! gradients, both [`Scalar`]s so that the model written once evaluates over them.
//!
//! An [`Interval`] holds every value its real counterpart can take: `+ − × ÷ √` round their
//! bounds outward by one ulp (IEEE 754 makes them correctly rounded), the library functions
//! (`sin`, `cos`, `tanh`, `atan2`) by a few ulps more than their documented error, and the
//! extrema of `sin`/`cos` inside an interval are included generously. An operation with no
//! finite enclosure (a division by an interval holding 0, the square root of a negative
//! interval) gives [`Interval::ENTIRE`], which is never finite: whoever reads it cannot
//! conclude anything, which is the sound answer.
//!
//! [`Gradient`] carries, besides the enclosure of a value over a box, an enclosure of its
//! partial derivatives over the same box: the mean-value form
//! `f(X) ⊆ f(c) + ∇f(X)·(X − c)` then curbs the overestimation of plain interval evaluation
//! (the dependency problem) on small boxes.

mod gradient;

pub use gradient::Gradient;

use crate::scalar::{Scalar, Sign};
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A closed interval `[lo, hi]` of reals, `lo ≤ hi`; bounds may be infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

#[inline]
fn down(x: f64) -> f64 {
    x.next_down()
}

#[inline]
fn up(x: f64) -> f64 {
    x.next_up()
}

/// Outward padding for library functions, whose results are within an ulp or two of the truth
/// but not correctly rounded: eight ulps of relative room and an absolute floor.
#[inline]
fn lib_down(x: f64) -> f64 {
    (x - (x.abs() * 8.0 * f64::EPSILON + 1e-300)).next_down()
}

#[inline]
fn lib_up(x: f64) -> f64 {
    (x + (x.abs() * 8.0 * f64::EPSILON + 1e-300)).next_up()
}

impl Interval {
    /// Every real number: the enclosure that says nothing.
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// `[lo, hi]`; a NaN bound or `lo > hi` gives [`Interval::ENTIRE`] (nothing is known).
    pub fn new(lo: f64, hi: f64) -> Interval {
        if lo <= hi {
            Interval { lo, hi }
        } else {
            Interval::ENTIRE
        }
    }

    /// The degenerate interval `[v, v]` (a NaN gives [`Interval::ENTIRE`]).
    pub fn point(v: f64) -> Interval {
        Interval::new(v, v)
    }

    /// Lower bound.
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// Upper bound.
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// Width `hi − lo` (rounded up).
    pub fn width(&self) -> f64 {
        up(self.hi - self.lo)
    }

    /// Midpoint (a finite bound or 0 when a bound is infinite).
    pub fn mid(&self) -> f64 {
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, true) => 0.5 * self.lo + 0.5 * self.hi,
            (true, false) => self.lo,
            (false, true) => self.hi,
            (false, false) => 0.0,
        }
    }

    /// Largest magnitude `max(|lo|, |hi|)`.
    pub fn mag(&self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// True when `x` lies in the interval.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// The smallest interval holding both.
    pub fn hull(&self, other: &Interval) -> Interval {
        Interval::new(self.lo.min(other.lo), self.hi.max(other.hi))
    }

    /// The intersection of two enclosures of the same quantity (both sound, so the
    /// intersection is too); disjoint ones (impossible unless one is wrong) give `self`.
    pub fn intersect(&self, other: &Interval) -> Interval {
        let lo = self.lo.max(other.lo);
        let hi = self.hi.min(other.hi);
        if lo <= hi {
            Interval { lo, hi }
        } else {
            *self
        }
    }

    /// The two halves at the midpoint.
    pub fn bisect(&self) -> (Interval, Interval) {
        let m = self.mid();
        (Interval::new(self.lo, m), Interval::new(m, self.hi))
    }

    fn from_candidates(c: [f64; 4]) -> Interval {
        if c.iter().any(|v| v.is_nan()) {
            return Interval::ENTIRE;
        }
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::new(down(lo), up(hi))
    }

    fn sin_range(lo: f64, hi: f64, phase_max: f64, phase_min: f64, f: fn(f64) -> f64) -> Interval {
        if !(lo.is_finite() && hi.is_finite()) || hi - lo >= TAU {
            return Interval::new(-1.0, 1.0);
        }
        let (a, b) = (f(lo), f(hi));
        let mut l = lib_down(a.min(b)).max(-1.0);
        let mut h = lib_up(a.max(b)).min(1.0);
        if holds_phase(lo, hi, phase_max) {
            h = 1.0;
        }
        if holds_phase(lo, hi, phase_min) {
            l = -1.0;
        }
        Interval::new(l, h)
    }
}

/// Whether `[lo, hi]` may hold `phase + 2πk` for some integer k, decided generously (a
/// candidate within a small slack outside counts): including an extremum that is not there only
/// widens the enclosure.
fn holds_phase(lo: f64, hi: f64, phase: f64) -> bool {
    let slack = 1e-9 * (1.0 + lo.abs() + hi.abs());
    let k = ((lo - phase) / TAU).ceil();
    [k - 1.0, k, k + 1.0].iter().any(|k| {
        let x = phase + TAU * k;
        x >= lo - slack && x <= hi + slack
    })
}

impl Add for Interval {
    type Output = Interval;
    #[inline]
    fn add(self, o: Interval) -> Interval {
        Interval::new(down(self.lo + o.lo), up(self.hi + o.hi))
    }
}

impl Sub for Interval {
    type Output = Interval;
    #[inline]
    fn sub(self, o: Interval) -> Interval {
        Interval::new(down(self.lo - o.hi), up(self.hi - o.lo))
    }
}

impl Mul for Interval {
    type Output = Interval;
    #[inline]
    fn mul(self, o: Interval) -> Interval {
        Interval::from_candidates([
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ])
    }
}

impl Div for Interval {
    type Output = Interval;
    #[inline]
    fn div(self, o: Interval) -> Interval {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            return Interval::ENTIRE;
        }
        Interval::from_candidates([
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        ])
    }
}

impl Neg for Interval {
    type Output = Interval;
    #[inline]
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

macro_rules! with_f64 {
    ($tr:ident, $f:ident, $atr:ident, $af:ident) => {
        impl $tr<f64> for Interval {
            type Output = Interval;
            #[inline]
            fn $f(self, o: f64) -> Interval {
                self.$f(Interval::point(o))
            }
        }
        impl $atr for Interval {
            #[inline]
            fn $af(&mut self, o: Interval) {
                *self = (*self).$f(o);
            }
        }
    };
}

with_f64!(Add, add, AddAssign, add_assign);
with_f64!(Sub, sub, SubAssign, sub_assign);
with_f64!(Mul, mul, MulAssign, mul_assign);
with_f64!(Div, div, DivAssign, div_assign);

impl num_traits::Zero for Interval {
    fn zero() -> Self {
        Interval::point(0.0)
    }
    fn is_zero(&self) -> bool {
        self.lo == 0.0 && self.hi == 0.0
    }
}

impl num_traits::One for Interval {
    fn one() -> Self {
        Interval::point(1.0)
    }
}

impl Scalar for Interval {
    #[inline]
    fn from_f64(v: f64) -> Self {
        Interval::point(v)
    }
    #[inline]
    fn value(&self) -> f64 {
        self.mid()
    }
    fn sqrt(self) -> Self {
        if self.hi < 0.0 || self.lo.is_nan() {
            return Interval::ENTIRE;
        }
        // Only the part of the interval inside sqrt's domain has an image.
        let lo = self.lo.max(0.0);
        Interval::new(down(lo.sqrt()).max(0.0), up(self.hi.sqrt()))
    }
    fn sin_cos(self) -> (Self, Self) {
        (
            Interval::sin_range(self.lo, self.hi, FRAC_PI_2, -FRAC_PI_2, f64::sin),
            Interval::sin_range(self.lo, self.hi, 0.0, PI, f64::cos),
        )
    }
    fn atan2(self, x: Self) -> Self {
        let y = self;
        // atan2 is monotone in each argument over a box that stays off its branch cut (x ≤ 0,
        // y = 0) and off the origin: its extremes are then at the corners.
        let monotone = x.lo > 0.0 || y.lo > 0.0 || y.hi < 0.0;
        if !(monotone && x.is_finite() && y.is_finite()) {
            return Interval::new(lib_down(-PI), lib_up(PI));
        }
        let c = [
            y.lo.atan2(x.lo),
            y.lo.atan2(x.hi),
            y.hi.atan2(x.lo),
            y.hi.atan2(x.hi),
        ];
        let lo = c.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = c.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::new(lib_down(lo), lib_up(hi))
    }
    fn tanh(self) -> Self {
        Interval::new(
            lib_down(self.lo.tanh()).max(-1.0),
            lib_up(self.hi.tanh()).min(1.0),
        )
    }
    fn abs(self) -> Self {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Interval::new(0.0, (-self.lo).max(self.hi))
        }
    }
    fn sign(&self) -> Sign {
        if self.lo > 0.0 {
            Sign::Positive
        } else if self.hi < 0.0 {
            Sign::Negative
        } else if self.lo == 0.0 && self.hi == 0.0 {
            Sign::Zero
        } else {
            Sign::Unknown
        }
    }
    fn signum0(self) -> Self {
        Interval::new(self.lo.signum0(), self.hi.signum0())
    }
    fn is_finite(&self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }
    fn sq(self) -> Self {
        let (a, b) = (self.lo * self.lo, self.hi * self.hi);
        if self.lo >= 0.0 {
            Interval::new(down(a).max(0.0), up(b))
        } else if self.hi <= 0.0 {
            Interval::new(down(b).max(0.0), up(a))
        } else {
            Interval::new(0.0, up(a.max(b)))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sample points of an interval: its ends and points inside.
    fn points(x: Interval) -> Vec<f64> {
        (0..=16)
            .map(|k| x.lo + (x.hi - x.lo) * k as f64 / 16.0)
            .collect()
    }

    fn encloses(e: Interval, v: f64) -> bool {
        e.contains(v)
    }

    #[test]
    fn arithmetic_encloses_every_pointwise_result() {
        let xs = [
            Interval::new(-1.5, 2.0),
            Interval::new(0.1, 0.3),
            Interval::new(-3.0, -2.0),
            Interval::point(1.0 / 3.0),
        ];
        for &x in &xs {
            for &y in &xs {
                let (s, d, p, q) = (x + y, x - y, x * y, x / y);
                for a in points(x) {
                    for b in points(y) {
                        assert!(encloses(s, a + b) && encloses(d, a - b) && encloses(p, a * b));
                        if y.lo > 0.0 || y.hi < 0.0 {
                            assert!(encloses(q, a / b), "{x:?}/{y:?} at {a}/{b}");
                        }
                    }
                }
            }
        }
        assert!(!(Interval::new(1.0, 2.0) / Interval::new(-1.0, 1.0)).is_finite());
        // Rounding is outward: 0.1 + 0.2 is not 0.3 in f64, both are held.
        let s = Interval::point(0.1) + Interval::point(0.2);
        assert!(s.contains(0.1 + 0.2) && s.lo < 0.1 + 0.2 && s.hi > 0.1 + 0.2);
        // The square is not x·x: [-1, 2]² = [0, 4].
        assert_eq!(Interval::new(-1.0, 2.0).sq().lo, 0.0);
        assert!((Interval::new(-1.0, 2.0) * Interval::new(-1.0, 2.0)).lo < 0.0);
    }

    #[test]
    fn functions_enclose_their_range_including_interior_extrema() {
        for (lo, hi) in [
            (0.2, 0.4),
            (1.0, 2.0),
            (-2.0, -1.0),
            (3.0, 3.3),
            (-0.1, 0.1),
            (4.0, 5.0),
            (-7.0, -6.0),
            (0.0, 7.0),
        ] {
            let x = Interval::new(lo, hi);
            let (s, c) = x.sin_cos();
            let t = x.tanh();
            let a = x.abs();
            for v in points(x) {
                assert!(s.contains(v.sin()) && c.contains(v.cos()), "{x:?} at {v}");
                assert!(t.contains(v.tanh()) && a.contains(v.abs()));
                if v >= 0.0 {
                    assert!(x.sqrt().contains(v.sqrt()));
                }
            }
        }
        // cos over [1, 2] holds no extremum: tight; sin over [1, 2] holds π/2.
        let (s, c) = Interval::new(1.0, 2.0).sin_cos();
        assert_eq!(s.hi, 1.0);
        assert!(c.hi < 0.55 && c.lo > -0.42);
        for (y, x) in [
            (Interval::new(0.1, 0.5), Interval::new(-2.0, 1.0)),
            (Interval::new(-0.5, 0.5), Interval::new(0.2, 1.0)),
            (Interval::new(-0.5, -0.1), Interval::new(-1.0, -0.2)),
        ] {
            let e = y.atan2(x);
            for a in points(y) {
                for b in points(x) {
                    assert!(e.contains(a.atan2(b)), "atan2({a}, {b}) not in {e:?}");
                }
            }
        }
        // Straddling the branch cut: the whole circle.
        let e = Interval::new(-0.1, 0.1).atan2(Interval::new(-1.0, -0.5));
        assert!(e.lo <= -PI && e.hi >= PI);
        assert_eq!(Interval::new(-1.0, 2.0).sign(), Sign::Unknown);
        assert_eq!(Interval::new(0.5, 2.0).sign(), Sign::Positive);
        assert_eq!(Interval::new(-1.0, 2.0).signum0(), Interval::new(-1.0, 1.0));
    }
}
