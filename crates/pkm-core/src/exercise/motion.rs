//! Motion shapes of one coordinate's sweep from a start to an end value.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// How a sweep moves between its ends.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default, schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum Motion {
    /// Minimum jerk, s(τ) = 10τ³ − 15τ⁴ + 6τ⁵: zero speed and acceleration at both ends; peak
    /// speed 1.875·Δ/T at mid-sweep.
    #[default]
    MinJerk,
    /// Trapezoidal speed: constant acceleration a up to the cruise speed, cruise, constant
    /// deceleration; peak speed the cruise speed.
    Trapezoidal,
    /// Half a cosine, s(τ) = (1 − cos πτ)/2: zero speed at both ends; peak speed (π/2)·Δ/T.
    Sinusoidal,
}

impl Motion {
    /// The names accepted.
    pub const NAMES: [&'static str; 3] = ["min-jerk", "trapezoidal", "sinusoidal"];

    /// The shape's name.
    pub fn as_str(self) -> &'static str {
        match self {
            Motion::MinJerk => "min-jerk",
            Motion::Trapezoidal => "trapezoidal",
            Motion::Sinusoidal => "sinusoidal",
        }
    }
}

impl std::str::FromStr for Motion {
    type Err = Error;
    fn from_str(s: &str) -> Result<Motion> {
        match s.trim().to_ascii_lowercase().as_str() {
            "min-jerk" | "minjerk" | "minimum-jerk" => Ok(Motion::MinJerk),
            "trapezoidal" | "trapezoid" => Ok(Motion::Trapezoidal),
            "sinusoidal" | "sine" | "cosine" => Ok(Motion::Sinusoidal),
            _ => Err(Error::input(format!(
                "unknown motion '{s}': expected {}",
                Motion::NAMES.join(", ")
            ))),
        }
    }
}

/// A sweep of one coordinate from `from` to `to` over `duration` seconds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sweep {
    /// Start value.
    pub from: f64,
    /// End value.
    pub to: f64,
    /// Duration (s), > 0.
    pub duration: f64,
    /// Shape.
    pub motion: Motion,
    /// Trapezoidal only: the time spent accelerating (and decelerating), ≤ duration / 2.
    ramp: f64,
}

impl Sweep {
    /// The sweep whose peak speed is `speed` (units/s, > 0); a trapezoidal sweep accelerates at
    /// `accel` (units/s²) and must be long enough to reach `speed`.
    pub fn by_speed(from: f64, to: f64, motion: Motion, speed: f64, accel: f64) -> Result<Sweep> {
        let delta = (to - from).abs();
        let duration = match motion {
            Motion::MinJerk => 1.875 * delta / speed,
            Motion::Sinusoidal => std::f64::consts::FRAC_PI_2 * delta / speed,
            Motion::Trapezoidal => {
                if speed * speed / accel > delta {
                    return Err(Error::input(format!(
                        "a trapezoidal sweep of {} at an acceleration of {} per s² never reaches \
                         the speed {} per s (its peak would be {}): lower the speed or raise the \
                         acceleration",
                        crate::text::number(delta),
                        crate::text::number(accel),
                        crate::text::number(speed),
                        crate::text::fixed((accel * delta).sqrt(), 3)
                    )));
                }
                delta / speed + speed / accel
            }
        };
        let ramp = if motion == Motion::Trapezoidal {
            speed / accel
        } else {
            0.0
        };
        Ok(Sweep {
            from,
            to,
            duration,
            motion,
            ramp,
        })
    }

    /// The sweep lasting `duration` seconds; a trapezoidal one accelerates at `accel` and needs
    /// `accel·duration² ≥ 4·|to − from|`.
    pub fn by_duration(
        from: f64,
        to: f64,
        motion: Motion,
        duration: f64,
        accel: f64,
    ) -> Result<Sweep> {
        let delta = (to - from).abs();
        let ramp = if motion == Motion::Trapezoidal {
            let disc = accel * accel * duration * duration - 4.0 * accel * delta;
            if disc < 0.0 {
                return Err(Error::input(format!(
                    "a trapezoidal sweep of {} in {} s needs an acceleration of at least {} per \
                     s², got {}",
                    crate::text::number(delta),
                    crate::text::number(duration),
                    crate::text::fixed(4.0 * delta / (duration * duration), 3),
                    crate::text::number(accel)
                )));
            }
            let cruise = (accel * duration - disc.sqrt()) / 2.0;
            cruise / accel
        } else {
            0.0
        };
        Ok(Sweep {
            from,
            to,
            duration,
            motion,
            ramp,
        })
    }

    /// Value, speed and acceleration at `t` seconds into the sweep (clamped to [0, duration]).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let big_t = self.duration;
        let t = t.clamp(0.0, big_t);
        let delta = self.to - self.from;
        let (s, ds, dds) = match self.motion {
            Motion::MinJerk => {
                let tau = t / big_t;
                let (t2, t3) = (tau * tau, tau * tau * tau);
                (
                    t3 * (10.0 - 15.0 * tau + 6.0 * t2),
                    30.0 * t2 * (1.0 - 2.0 * tau + t2) / big_t,
                    60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (big_t * big_t),
                )
            }
            Motion::Sinusoidal => {
                let w = std::f64::consts::PI / big_t;
                (
                    0.5 * (1.0 - (w * t).cos()),
                    0.5 * w * (w * t).sin(),
                    0.5 * w * w * (w * t).cos(),
                )
            }
            Motion::Trapezoidal => {
                // Normalized: acceleration a over the ramp, cruise speed v = a·ramp, total 1.
                let r = self.ramp;
                let v = 1.0 / (big_t - r);
                let a = v / r;
                if t < r {
                    (0.5 * a * t * t, a * t, a)
                } else if t <= big_t - r {
                    (0.5 * a * r * r + v * (t - r), v, 0.0)
                } else {
                    let u = big_t - t;
                    (1.0 - 0.5 * a * u * u, a * u, -a)
                }
            }
        };
        (self.from + delta * s, delta * ds, delta * dds)
    }

    /// The largest |speed| over the sweep (units/s).
    pub fn peak_speed(&self) -> f64 {
        let delta = (self.to - self.from).abs();
        match self.motion {
            Motion::MinJerk => 1.875 * delta / self.duration,
            Motion::Sinusoidal => std::f64::consts::FRAC_PI_2 * delta / self.duration,
            Motion::Trapezoidal => delta / (self.duration - self.ramp),
        }
    }

    /// The largest |acceleration| over the sweep (units/s²).
    pub fn peak_acceleration(&self) -> f64 {
        let delta = (self.to - self.from).abs();
        let t2 = self.duration * self.duration;
        match self.motion {
            // s'' peaks at τ = (3 ∓ √3)/6 with |s''| = 10/√3.
            Motion::MinJerk => 10.0 / 3f64.sqrt() * delta / t2,
            Motion::Sinusoidal => std::f64::consts::PI.powi(2) / 2.0 * delta / t2,
            Motion::Trapezoidal => self.peak_speed() / self.ramp,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_derivatives(s: &Sweep) {
        let h = 1e-6;
        for k in 1..40 {
            let t = s.duration * k as f64 / 40.0 + 1e-4;
            let (p0, v0, a0) = s.at(t);
            let (pp, vp, _) = s.at(t + h);
            let (pm, vm, _) = s.at(t - h);
            assert!(
                ((pp - pm) / (2.0 * h) - v0).abs() < 1e-5 * (1.0 + v0.abs()),
                "{s:?} {t}"
            );
            assert!(
                ((vp - vm) / (2.0 * h) - a0).abs() < 1e-3 * (1.0 + a0.abs()),
                "{s:?} {t}"
            );
            assert!(p0.is_finite());
        }
    }

    #[test]
    fn sweeps_reach_their_ends_with_the_prescribed_peak_speed() {
        for motion in [Motion::MinJerk, Motion::Trapezoidal, Motion::Sinusoidal] {
            let s = Sweep::by_speed(30.0, 90.0, motion, 10.0, 20.0).unwrap();
            assert_eq!(s.at(0.0).0, 30.0);
            assert!((s.at(s.duration).0 - 90.0).abs() < 1e-12);
            // The peak of a dense scan equals the prescribed speed.
            let peak = (0..=100_000)
                .map(|k| s.at(s.duration * k as f64 / 100_000.0).1.abs())
                .fold(0.0, f64::max);
            assert!((peak - 10.0).abs() < 1e-6, "{motion:?}: {peak}");
            assert!((s.peak_speed() - 10.0).abs() < 1e-12);
            let peak_a = (0..=100_000)
                .map(|k| s.at(s.duration * k as f64 / 100_000.0).2.abs())
                .fold(0.0, f64::max);
            assert!((peak_a - s.peak_acceleration()).abs() < 1e-6, "{motion:?}");
            check_derivatives(&s);
        }
        // The closed-form durations: 1.875·60/10, 60/10 + 10/20, (π/2)·60/10.
        let d = |m| Sweep::by_speed(30.0, 90.0, m, 10.0, 20.0).unwrap().duration;
        assert!((d(Motion::MinJerk) - 11.25).abs() < 1e-12);
        assert!((d(Motion::Trapezoidal) - 6.5).abs() < 1e-12);
        assert!((d(Motion::Sinusoidal) - 3.0 * std::f64::consts::PI).abs() < 1e-12);
    }

    #[test]
    fn min_jerk_and_sine_start_and_stop_at_rest() {
        let s = Sweep::by_duration(90.0, 30.0, Motion::MinJerk, 4.0, 0.0).unwrap();
        for t in [0.0, 4.0] {
            let (_, v, a) = s.at(t);
            assert!(v.abs() < 1e-12 && a.abs() < 1e-12, "{t}: {v} {a}");
        }
        let s = Sweep::by_duration(90.0, 30.0, Motion::Sinusoidal, 4.0, 0.0).unwrap();
        assert!(s.at(0.0).1.abs() < 1e-12 && s.at(4.0).1.abs() < 1e-12);
    }

    #[test]
    fn trapezoidal_by_duration_and_its_refusals() {
        let s = Sweep::by_duration(0.0, 60.0, Motion::Trapezoidal, 8.0, 20.0).unwrap();
        assert!((s.at(8.0).0 - 60.0).abs() < 1e-12);
        // v = (a·T − √(a²T² − 4aΔ))/2 = (160 − √(25600 − 4800))/2.
        let v = (160.0 - (25600.0f64 - 4800.0).sqrt()) / 2.0;
        assert!((s.peak_speed() - v).abs() < 1e-12);
        check_derivatives(&s);
        let e = Sweep::by_duration(0.0, 60.0, Motion::Trapezoidal, 2.0, 20.0).unwrap_err();
        assert!(e.to_string().contains("at least 60"), "{e}");
        let e = Sweep::by_speed(0.0, 4.0, Motion::Trapezoidal, 10.0, 20.0).unwrap_err();
        assert!(e.to_string().contains("never reaches"), "{e}");
        assert_eq!("Min-Jerk".parse::<Motion>().unwrap(), Motion::MinJerk);
        assert!("linear".parse::<Motion>().is_err());
    }
}
