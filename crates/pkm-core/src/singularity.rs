//! Type-II (forward) singularity indices: det Φx and the Output Twist Screw (OTS) angle.
//!
//! Column k of Φx⁻¹ is the platform motion produced when only actuator k moves; its angular part
//! is ω_k = θ̇_k·e_y + ψ̇_k·n. The OTS index is the smallest of the six pairwise angles between the
//! ω_k, each folded into [0°, 90°]. The columns of the adjugate (det Φx·Φx⁻¹) give the same
//! directions and stay defined at the singularity itself.

use crate::linalg::det_adjugate4;
use crate::scalar::Scalar;
use nalgebra::Matrix4;
use serde::{Deserialize, Serialize};

/// The lab controller's near-singular threshold on |det Φx|.
pub const NEAR_SINGULAR_DET: f64 = 0.015;
/// The lab controller's near-singular threshold on the OTS angle (deg).
pub const NEAR_SINGULAR_OTS_DEG: f64 = 2.0;

/// The controller compares the OTS angle to 0.01° (rounded): a pose at 1.995° or more is not
/// near singular for it. The lab's own recording kept away from the singularity
/// (`ref_cart_TRR15_CF1_VNS1`) hovers at 1.99509°.
pub const NEAR_SINGULAR_OTS_RESOLUTION_DEG: f64 = 0.005;

/// The OTS angle below which the lab controller calls a pose near singular (deg): 2° to its
/// resolution.
pub const LAB_OTS_FLOOR_DEG: f64 = NEAR_SINGULAR_OTS_DEG - NEAR_SINGULAR_OTS_RESOLUTION_DEG;

/// A robot's near-singular criterion as its lab controller applies it: a pose is near singular
/// when |det Φx| is below `min_abs_det` or the OTS angle below `min_ots_deg` (0: that test is
/// not applied).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LabCriterion {
    /// The |det Φx| floor.
    pub min_abs_det: f64,
    /// The OTS-angle floor (deg), to the controller's resolution; 0 when not applied.
    pub min_ots_deg: f64,
}

impl Default for LabCriterion {
    /// The 3UPS-RPU controller's: |det Φx| < 0.015 or OTS < 2° (to its 0.01°).
    fn default() -> Self {
        LabCriterion {
            min_abs_det: NEAR_SINGULAR_DET,
            min_ots_deg: LAB_OTS_FLOOR_DEG,
        }
    }
}

impl LabCriterion {
    /// Which tests fire for these values: (OTS, det).
    pub fn flags(&self, ots_deg: f64, abs_det: f64) -> (bool, bool) {
        (ots_deg < self.min_ots_deg, abs_det < self.min_abs_det)
    }

    /// True when either test fires.
    pub fn near_singular(&self, ots_deg: f64, abs_det: f64) -> bool {
        let (a, b) = self.flags(ots_deg, abs_det);
        a || b
    }

    /// The det test as people read it: `|det Φx| < 0.015`.
    pub fn det_label(&self) -> String {
        format!("|det Φx| < {}", self.min_abs_det)
    }

    /// The OTS test as people read it, `OTS < 2°` (the floor sits half the controller's
    /// resolution below the round threshold); none when the test is not applied.
    pub fn ots_label(&self) -> Option<String> {
        self.ots_threshold_deg().map(|t| format!("OTS < {t}°"))
    }

    /// The OTS threshold as the controller states it (the floor rounded to its 0.01°, 2° on the
    /// 3UPS-RPU); none when the test is not applied.
    pub fn ots_threshold_deg(&self) -> Option<f64> {
        (self.min_ots_deg > 0.0).then(|| (self.min_ots_deg * 100.0).round() / 100.0)
    }

    /// The labels of the tests that fire, given which do (OTS, det).
    pub fn labels(&self, ots: bool, det: bool) -> Vec<String> {
        let mut out = Vec::new();
        if ots {
            out.extend(self.ots_label());
        }
        if det {
            out.push(self.det_label());
        }
        out
    }

    /// The criterion for people: `|det Φx| < 0.015 or OTS < 2°`.
    pub fn describe(&self) -> String {
        match self.ots_label() {
            Some(ots) => format!("{} or {ots}", self.det_label()),
            None => self.det_label(),
        }
    }

    /// Check the floors: finite, |det| floor in [0, 1), OTS floor in [0, 45) deg.
    pub fn validate(&self, field: &str) -> crate::error::Result<()> {
        if !(self.min_abs_det.is_finite() && (0.0..1.0).contains(&self.min_abs_det)) {
            return Err(crate::error::Error::input(format!(
                "field {field}.min_abs_det: must be in [0, 1), got {}",
                self.min_abs_det
            )));
        }
        if !(self.min_ots_deg.is_finite() && (0.0..45.0).contains(&self.min_ots_deg)) {
            return Err(crate::error::Error::input(format!(
                "field {field}.min_ots_deg: must be in [0, 45) deg, got {}",
                self.min_ots_deg
            )));
        }
        Ok(())
    }
}

/// The OTS-angle index of one pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct OtsIndex {
    /// Smallest pairwise angle (deg), in [0, 90].
    pub min_deg: f64,
    /// The limb pair (1-based, i < j) where the smallest angle occurs.
    pub pair: [usize; 2],
}

/// The adjugate of a 4×4 matrix (transposed cofactor matrix), defined also when it is singular.
pub fn adjugate<T: Scalar>(m: &Matrix4<T>) -> Matrix4<T> {
    det_adjugate4(m).1
}

/// The OTS angle index from Φx.
///
/// ω_k's components on the orthonormal pair (e_y, n) are the θ and ψ rows of the adjugate's
/// column k. A column with no angular part (that actuator alone only translates the platform)
/// has no direction to compare: its pairs count as 90°.
pub fn ots_index(jacobian: &Matrix4<f64>) -> OtsIndex {
    ots_from_adjugate(&adjugate(jacobian))
}

/// The OTS angle index from adj(Φx) (see [`ots_index`]).
pub fn ots_from_adjugate(adj: &Matrix4<f64>) -> OtsIndex {
    let scale = adj.amax();
    let omega: [(f64, f64); 4] = std::array::from_fn(|k| (adj[(2, k)], adj[(3, k)]));
    let mut best = OtsIndex {
        min_deg: 90.0,
        pair: [1, 2],
    };
    if scale == 0.0 || !scale.is_finite() {
        // Rank ≤ 2: every motion direction is lost together; call it fully singular.
        best.min_deg = 0.0;
        return best;
    }
    // Rank the pairs by tan(angle) = |cross|/|dot| without trigonometry (cross-multiplied),
    // then take one atan2 for the smallest.
    let tiny = (1e-14 * scale) * (1e-14 * scale);
    let mut winner: Option<(usize, usize, f64, f64)> = None;
    for i in 0..4 {
        for j in i + 1..4 {
            let (a, b) = (omega[i], omega[j]);
            if a.0 * a.0 + a.1 * a.1 <= tiny || b.0 * b.0 + b.1 * b.1 <= tiny {
                continue;
            }
            let cross = (a.0 * b.1 - a.1 * b.0).abs();
            let dot = (a.0 * b.0 + a.1 * b.1).abs();
            let smaller = match winner {
                None => true,
                Some((_, _, c, d)) => cross * d < c * dot,
            };
            if smaller {
                winner = Some((i, j, cross, dot));
            }
        }
    }
    if let Some((i, j, cross, dot)) = winner {
        best = OtsIndex {
            min_deg: cross.atan2(dot).to_degrees(),
            pair: [i + 1, j + 1],
        };
    }
    best
}

/// The OTS angle (rad) from adj(Φx) over any number type: the pair of smallest angle is chosen
/// by value (as [`ots_from_adjugate`] ranks them) and its angle `atan2(|ω_i × ω_j|, |ω_i·ω_j|)`
/// carries the derivatives. `None` when the adjugate vanishes (rank ≤ 2, fully singular).
pub fn ots_angle<T: Scalar>(adj: &Matrix4<T>) -> Option<T> {
    let omega: [(T, T); 4] = std::array::from_fn(|k| (adj[(2, k)], adj[(3, k)]));
    let scale = adj.iter().fold(0.0f64, |m, v| m.max(v.value().abs()));
    if scale == 0.0 || !scale.is_finite() {
        return None;
    }
    let tiny = (1e-14 * scale) * (1e-14 * scale);
    let mut winner: Option<(T, T)> = None;
    let mut best = (f64::INFINITY, 0.0f64);
    for i in 0..4 {
        for j in i + 1..4 {
            let (a, b) = (omega[i], omega[j]);
            if (a.0.sq() + a.1.sq()).value() <= tiny || (b.0.sq() + b.1.sq()).value() <= tiny {
                continue;
            }
            let cross = (a.0 * b.1 - a.1 * b.0).abs();
            let dot = (a.0 * b.0 + a.1 * b.1).abs();
            // tan(angle) = cross/dot, compared without dividing: cross·best_dot < best_cross·dot.
            let smaller = winner.is_none() || cross.value() * best.1 < best.0 * dot.value();
            if smaller {
                best = (cross.value(), dot.value());
                winner = Some((cross, dot));
            }
        }
    }
    Some(match winner {
        Some((cross, dot)) => cross.atan2(dot),
        // No column has an angular part: no two motions to confuse.
        None => T::from_f64(std::f64::consts::FRAC_PI_2),
    })
}

/// The paper's singularity constraint (20) at one via point: `2·det_ref·det_i − det_i²`, which
/// must stay positive (no sign change, no zero); det_ref is the via-point det of largest
/// magnitude, sign kept.
pub fn det_margin<T: Scalar>(det_ref: T, det: T) -> T {
    (det_ref + det_ref) * det - det.sq()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ots_of_a_singular_jacobian_is_zero_and_of_a_diagonal_is_ninety() {
        // Columns of the adjugate of diag(1, 1, 1, 1): ω_3 = e_y-part only, ω_4 = n-part only.
        let ots = ots_index(&Matrix4::identity());
        assert_eq!(ots.min_deg, 90.0);
        // Rows 3 and 4 proportional: θ and ψ motions cannot be told apart.
        let mut m = Matrix4::identity();
        m[(3, 2)] = 2.0;
        m[(3, 3)] = 0.0;
        m[(2, 3)] = 0.0;
        let ots = ots_index(&m);
        assert!(ots.min_deg < 1e-9, "{ots:?}");
    }

    #[test]
    fn generic_ots_angle_agrees_with_the_index_and_has_exact_derivatives() {
        use crate::model::Model;
        use crate::scalar::Gradient;
        use nalgebra::Vector4;
        use num_dual::DualSVec64;
        let m = Model::preset("cf1").unwrap();
        let x = Vector4::new(0.03, 0.72, 0.1, 0.05);
        let adj = adjugate(&m.kinematics(&x).jacobian);
        let a = ots_angle(&adj).unwrap();
        assert!((a.to_degrees() - ots_from_adjugate(&adj).min_deg).abs() < 1e-12);
        // d(angle)/dθ by a dual number in the pose against central differences.
        let g = m.geometry().cast::<DualSVec64<1>>();
        let md = Model::derived(m.shared_robot().clone(), g);
        let xd = Vector4::new(
            DualSVec64::from(x[0]),
            DualSVec64::from(x[1]),
            DualSVec64::from_re(x[2]).derivative(0),
            DualSVec64::from(x[3]),
        );
        let ad = ots_angle(&adjugate(&md.kinematics(&xd).jacobian)).unwrap();
        let mut d = [0.0];
        ad.gradient_into(&mut d);
        let h = 1e-6;
        let at = |t: f64| {
            ots_angle(&adjugate(
                &m.kinematics(&Vector4::new(x[0], x[1], t, x[3])).jacobian,
            ))
            .unwrap()
        };
        let fd = (at(x[2] + h) - at(x[2] - h)) / (2.0 * h);
        assert!(
            (d[0] - fd).abs() < 1e-6 * fd.abs().max(1.0),
            "{} vs {fd}",
            d[0]
        );
        assert!(ots_angle(&Matrix4::<f64>::zeros()).is_none());
    }

    #[test]
    fn margin_follows_eq_20() {
        assert!(det_margin(2.0, 1.0) > 0.0);
        assert!(det_margin(2.0, -0.1) < 0.0);
        assert_eq!(det_margin(2.0, 0.0), 0.0);
        assert!(det_margin(-2.0, -1.0) > 0.0);
    }
}
