//! Wrench sets: the patient's force known only within bounds, and the worst actuator force it
//! can cause.
//!
//! The actuator forces are affine in the external wrench w: from `Φxᵀ·f = ∇ₓV − Q_ext(w)` with
//! Q_ext linear in w, `f(w) = f⁰ + S·(w − w⁰)` with the sensitivities
//! `S_ik = ∂f_i/∂w_k = −(adj(Φx)ᵀ·Q_k)_i / det Φx`, Q_k the generalized force of the unit wrench
//! along component k (friction depends on the velocity only). Over a box `|w_k − w⁰_k| ≤ r_k`
//! the largest |f_i| is therefore exactly
//!
//! `|f_i⁰| + Σ_k |S_ik|·r_k`,
//!
//! attained at the corner `w_k = w⁰_k + sign(f_i⁰)·sign(S_ik)·r_k`: no corner is sampled, and the
//! same expression, evaluated on intervals, lets a certificate prove the capacity over the box.

use crate::error::{Error, Result};
use crate::kinematics::PoseKinematics;
use crate::linalg::mat4_tr_vec;
use crate::scalar::Scalar;
use crate::statics::{external_generalized, wrench_generalized, ExternalLoad};
use nalgebra::{Matrix4, Vector4};
use serde::{Deserialize, Serialize};

/// The frame a wrench box's components are given in.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum WrenchFrame {
    /// The platform's (mobile) frame, as the paper's load: the force acts at the load's point.
    #[default]
    Platform,
    /// The fixed frame's axes, about the platform origin, as the lab's force files.
    Fixed,
}

impl std::str::FromStr for WrenchFrame {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "platform" => Ok(WrenchFrame::Platform),
            "fixed" => Ok(WrenchFrame::Fixed),
            other => Err(Error::input(format!(
                "wrench frame: '{other}' is neither platform nor fixed"
            ))),
        }
    }
}

/// The most a half-width may be (N or N·m): far past any patient.
pub const MAX_HALF_WIDTH: f64 = 1e5;

/// A box of wrenches by the patient on the platform around the nominal one (the constant load,
/// or the force file's wrench at each instant): `|F_k − F⁰_k| ≤ r_k` (N) and `|T_k − T⁰_k| ≤ r_{3+k}` (N·m).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct WrenchBox {
    /// Half-widths `[Fx, Fy, Fz, Tx, Ty, Tz]` (N, N·m).
    #[serde(alias = "half_widths_N_Nm")]
    pub half_widths: [f64; 6],
    /// The frame of the components.
    #[serde(default)]
    pub frame: WrenchFrame,
    /// When not empty, the set is a **polytope**: the convex hull of these offsets from the
    /// nominal wrench (`[Fx, Fy, Fz, Tx, Ty, Tz]`, N and N·m, in `frame`), and `half_widths` is
    /// its bounding box. The forces are affine in the wrench, so their largest |f_i| over the
    /// hull is reached at a vertex: the worst case is the largest over the vertices, exactly.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub vertices: Vec<[f64; 6]>,
}

/// The most vertices a wrench polytope may have.
pub const MAX_VERTICES: usize = 1024;

/// A wrench polytope file: `frame` and the vertices.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PolytopeFile {
    #[serde(default)]
    frame: WrenchFrame,
    vertices: Vec<Vec<f64>>,
}

impl WrenchBox {
    /// A box, checked: every half-width finite, ≥ 0 and at most [`MAX_HALF_WIDTH`].
    pub fn new(half_widths: [f64; 6], frame: WrenchFrame) -> Result<WrenchBox> {
        let b = WrenchBox {
            // −0 prints as "±(-0, …)".
            half_widths: half_widths.map(|r| r + 0.0),
            frame,
            vertices: Vec::new(),
        };
        b.validate()?;
        Ok(b)
    }

    /// A polytope, the convex hull of `vertices` (offsets from the nominal wrench), checked: 1
    /// to [`MAX_VERTICES`] vertices of finite components of at most [`MAX_HALF_WIDTH`].
    pub fn polytope(vertices: Vec<[f64; 6]>, frame: WrenchFrame) -> Result<WrenchBox> {
        if vertices.is_empty() {
            return Err(Error::input(format!(
                "wrench polytope: no vertices: it needs 1 to {MAX_VERTICES}"
            )));
        }
        let mut half_widths = [0.0f64; 6];
        for v in &vertices {
            for k in 0..6 {
                half_widths[k] = half_widths[k].max(v[k].abs());
            }
        }
        let b = WrenchBox {
            half_widths: half_widths.map(|r| if r.is_finite() { r } else { f64::NAN }),
            frame,
            vertices,
        };
        b.validate()?;
        Ok(b)
    }

    /// Read a wrench polytope (TOML): `frame = "platform" | "fixed"` (default platform) and
    /// `vertices = [[Fx, Fy, Fz, Tx, Ty, Tz], …]`, offsets (N, N·m) from the nominal wrench by
    /// the patient on the platform. `source` names the text in messages.
    pub fn from_toml_str(text: &str, source: &str) -> Result<WrenchBox> {
        let file: PolytopeFile =
            toml::from_str(text).map_err(|e| crate::error::toml_error(text, source, &e))?;
        let mut vertices = Vec::with_capacity(file.vertices.len());
        for (i, v) in file.vertices.iter().enumerate() {
            let v: [f64; 6] = v.as_slice().try_into().map_err(|_| {
                Error::input(format!(
                    "{source}: vertices[{i}]: {} numbers, expected 6 (Fx, Fy, Fz in N, Tx, Ty, \
                     Tz in N·m)",
                    v.len()
                ))
            })?;
            vertices.push(v);
        }
        WrenchBox::polytope(vertices, file.frame).map_err(|e| e.context(source))
    }

    /// Read a wrench polytope file (see [`WrenchBox::from_toml_str`]).
    pub fn from_toml_file(path: &std::path::Path) -> Result<WrenchBox> {
        let text = crate::files::read_text(path).map_err(|e| match e {
            // An input error, so that the option that named the file can say so.
            Error::Io { .. } => Error::input(format!("cannot read the wrench polytope: {e}")),
            e => e,
        })?;
        WrenchBox::from_toml_str(&text, &path.display().to_string())
    }

    /// True for a polytope (a vertex list), false for a box.
    pub fn is_polytope(&self) -> bool {
        !self.vertices.is_empty()
    }

    /// Check the half-widths and the vertices.
    pub fn validate(&self) -> Result<()> {
        if self.is_polytope() {
            if self.vertices.len() > MAX_VERTICES {
                return Err(Error::input(format!(
                    "wrench polytope: {} vertices: at most {MAX_VERTICES}",
                    self.vertices.len()
                )));
            }
            for (i, v) in self.vertices.iter().enumerate() {
                if let Some(k) =
                    (0..6).find(|&k| !(v[k].is_finite() && v[k].abs() <= MAX_HALF_WIDTH))
                {
                    return Err(Error::input(format!(
                        "wrench polytope: vertices[{i}] component {} ({}) is {}: it must be \
                         finite and at most {MAX_HALF_WIDTH:e} {} in size",
                        k + 1,
                        COMPONENTS[k],
                        crate::text::number(v[k]),
                        if k < 3 { "N" } else { "N·m" }
                    )));
                }
            }
        }
        if let Some((k, r)) = self
            .half_widths
            .iter()
            .enumerate()
            .find(|(_, r)| !(r.is_finite() && (0.0..=MAX_HALF_WIDTH).contains(*r)))
        {
            return Err(Error::input(format!(
                "wrench box: half-width {} ({}) is {}: it must lie in [0, {MAX_HALF_WIDTH:e}] {}",
                k + 1,
                COMPONENTS[k],
                crate::text::number(*r),
                if k < 3 { "N" } else { "N·m" }
            )));
        }
        Ok(())
    }

    /// The box for a person: `±(0, 0, 134) N, ±(0, 5, 0) N·m in the platform frame`; a
    /// polytope: `the polytope of 6 vertices within ±(…) N, ±(…) N·m in the platform frame`.
    pub fn describe(&self) -> String {
        let r = self.half_widths;
        format!(
            "{}±({}, {}, {}) N, ±({}, {}, {}) N·m in the {} frame",
            if self.is_polytope() {
                format!("the polytope of {} vertices within ", self.vertices.len())
            } else {
                String::new()
            },
            r[0],
            r[1],
            r[2],
            r[3],
            r[4],
            r[5],
            match self.frame {
                WrenchFrame::Platform => "platform",
                WrenchFrame::Fixed => "fixed",
            }
        )
    }
}

/// The components' names, in order.
pub const COMPONENTS: [&str; 6] = ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"];

/// The generalized force Q_k of a unit wrench along each component at this pose: in the
/// platform frame a unit force at `point` (m, platform frame) or a unit torque; in the fixed
/// frame a unit component of a force file's wrench about the platform origin.
pub fn unit_wrench_forces<T: Scalar>(
    kin: &PoseKinematics<T>,
    frame: WrenchFrame,
    point: [f64; 3],
) -> [Vector4<T>; 6] {
    std::array::from_fn(|k| match frame {
        WrenchFrame::Platform => {
            let mut unit = ExternalLoad {
                point_m: point,
                ..ExternalLoad::none()
            };
            if k < 3 {
                unit.force_n[k] = 1.0;
            } else {
                unit.torque_n_m[k - 3] = 1.0;
            }
            external_generalized(kin, &unit)
        }
        WrenchFrame::Fixed => {
            let mut w = [T::zero(); 6];
            w[k] = T::one();
            wrench_generalized(kin, &w)
        }
    })
}

/// `S[i][k] = ∂f_i/∂w_k` (N per N or per N·m) from det Φx and its adjugate.
pub fn force_sensitivities<T: Scalar>(
    kin: &PoseKinematics<T>,
    det: T,
    adjugate: &Matrix4<T>,
    frame: WrenchFrame,
    point: [f64; 3],
) -> [[T; 6]; 4] {
    sensitivities_from(det, adjugate, &unit_wrench_forces(kin, frame, point))
}

/// [`force_sensitivities`] from the unit wrenches' generalized forces already computed (they
/// depend on the pose only, not on the anchors).
pub fn sensitivities_from<T: Scalar>(
    det: T,
    adjugate: &Matrix4<T>,
    unit: &[Vector4<T>; 6],
) -> [[T; 6]; 4] {
    let minus_inv_det = -(T::one() / det);
    let columns = unit.map(|q| mat4_tr_vec(adjugate, &q));
    std::array::from_fn(|i| std::array::from_fn(|k| columns[k][i] * minus_inv_det))
}

/// The largest |f_i| over the set, per limb (exact: f is affine in the wrench): over a box
/// `|f_i⁰| + Σ_k |S_ik|·r_k`; over a polytope the largest `|f_i⁰ + Σ_k S_ik·v_k|` over its
/// vertices v (the maximum of two enclosures taken as `(a + b + |a − b|)/2`, sound on intervals).
pub fn worst_case_forces<T: Scalar>(
    nominal: &Vector4<T>,
    sensitivities: &[[T; 6]; 4],
    b: &WrenchBox,
) -> Vector4<T> {
    if b.is_polytope() {
        return Vector4::from_fn(|i, _| {
            let at = |v: &[f64; 6]| {
                let mut f = nominal[i];
                for (s, w) in sensitivities[i].iter().zip(v) {
                    if *w != 0.0 {
                        f += *s * *w;
                    }
                }
                f.abs()
            };
            let mut m = at(&b.vertices[0]);
            for v in &b.vertices[1..] {
                let a = at(v);
                m = (m + a + (m - a).abs()) * 0.5;
            }
            m
        });
    }
    Vector4::from_fn(|i, _| {
        let mut m = nominal[i].abs();
        for (s, r) in sensitivities[i].iter().zip(b.half_widths) {
            if r != 0.0 {
                m += s.abs() * r;
            }
        }
        m
    })
}

/// The offset from the nominal wrench (in the box's frame) at which limb `limb`'s (0-based)
/// force reaches its worst case: `sign(f_i⁰)·sign(S_ik)·r_k` (0 where S_ik or r_k is 0).
pub fn attaining_offset(
    nominal: &Vector4<f64>,
    sensitivities: &[[f64; 6]; 4],
    b: &WrenchBox,
    limb: usize,
) -> [f64; 6] {
    if b.is_polytope() {
        let size = |v: &[f64; 6]| {
            let f: f64 = nominal[limb] + (0..6).map(|k| sensitivities[limb][k] * v[k]).sum::<f64>();
            f.abs()
        };
        return b
            .vertices
            .iter()
            .copied()
            .fold((f64::NEG_INFINITY, [0.0; 6]), |(best, bv), v| {
                let s = size(&v);
                if s > best {
                    (s, v)
                } else {
                    (best, bv)
                }
            })
            .1;
    }
    let side = if nominal[limb] < 0.0 { -1.0 } else { 1.0 };
    std::array::from_fn(|k| {
        let s = sensitivities[limb][k];
        if s == 0.0 {
            0.0
        } else {
            side * s.signum() * b.half_widths[k]
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::det_adjugate4;
    use crate::model::Model;
    use crate::statics::{forces_with_adjugate, StaticsOptions};
    use crate::trajectory::builtin;

    /// The forces at a state under a wrench offset from the nominal, evaluated directly.
    fn forces_under(
        m: &Model,
        kin: &PoseKinematics<f64>,
        rate: &Vector4<f64>,
        load: &ExternalLoad,
        b: &WrenchBox,
        offset: [f64; 6],
    ) -> Vector4<f64> {
        let (det, adj) = det_adjugate4(&kin.jacobian);
        let opts = StaticsOptions::default();
        let rate = &crate::statics::PoseMotion::steady(*rate);
        match b.frame {
            WrenchFrame::Platform => {
                let mut l = *load;
                for k in 0..3 {
                    l.force_n[k] += offset[k];
                    l.torque_n_m[k] += offset[3 + k];
                }
                forces_with_adjugate(m.robot(), kin, det, &adj, rate, &l, None, &opts).unwrap()
            }
            WrenchFrame::Fixed => {
                forces_with_adjugate(m.robot(), kin, det, &adj, rate, load, Some(&offset), &opts)
                    .unwrap()
            }
        }
    }

    /// Deterministic pseudo-random numbers in [0, 1).
    fn uniform(seed: &mut u64) -> f64 {
        *seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (*seed >> 11) as f64 / (1u64 << 53) as f64
    }

    #[test]
    fn the_worst_case_is_the_largest_corner_and_no_sampled_wrench_exceeds_it() {
        let mut seed = 7u64;
        let layouts = ["cf0", "cf1", "cf3", "cf6"];
        let traj = builtin("tr5").unwrap();
        for (n, name) in layouts.iter().enumerate() {
            let m = Model::preset(name).unwrap();
            for frame in [WrenchFrame::Platform, WrenchFrame::Fixed] {
                let b = WrenchBox::new(
                    [
                        134.0 * uniform(&mut seed),
                        20.0,
                        89.0,
                        5.0 * uniform(&mut seed),
                        6.0,
                        1.0,
                    ],
                    frame,
                )
                .unwrap();
                let load = ExternalLoad {
                    point_m: [0.0, 0.0, 0.05 * n as f64],
                    ..ExternalLoad::paper()
                };
                for k in 0..5 {
                    let t = traj.duration() * (k as f64 + 0.5) / 5.0;
                    let state = traj.state_at(t).unwrap();
                    let kin = m.kinematics(&state.pose);
                    let (det, adj) = det_adjugate4(&kin.jacobian);
                    let point = match frame {
                        WrenchFrame::Platform => load.point_m,
                        WrenchFrame::Fixed => [0.0; 3],
                    };
                    let nominal_load = match frame {
                        WrenchFrame::Platform => load,
                        WrenchFrame::Fixed => ExternalLoad::none(),
                    };
                    let f0 = forces_under(&m, &kin, &state.velocity, &nominal_load, &b, [0.0; 6]);
                    let s = force_sensitivities(&kin, det, &adj, frame, point);
                    let worst = worst_case_forces(&f0, &s, &b);
                    // Brute force over the 2⁶ corners, evaluated one by one.
                    let mut corner_max = Vector4::<f64>::zeros();
                    for c in 0..64u32 {
                        let offset: [f64; 6] = std::array::from_fn(|j| {
                            if c & (1 << j) != 0 {
                                b.half_widths[j]
                            } else {
                                -b.half_widths[j]
                            }
                        });
                        let f = forces_under(&m, &kin, &state.velocity, &nominal_load, &b, offset);
                        for i in 0..4 {
                            corner_max[i] = corner_max[i].max(f[i].abs());
                        }
                    }
                    for i in 0..4 {
                        let tol = 1e-9 * worst[i].max(1.0);
                        assert!(
                            (worst[i] - corner_max[i]).abs() < tol,
                            "{name} {frame:?} t {t} limb {}: {} against corners {}",
                            i + 1,
                            worst[i],
                            corner_max[i]
                        );
                        // The attaining corner gives it.
                        let at = attaining_offset(&f0, &s, &b, i);
                        let f = forces_under(&m, &kin, &state.velocity, &nominal_load, &b, at);
                        assert!((f[i].abs() - worst[i]).abs() < tol);
                    }
                    // Wrenches sampled inside never exceed it.
                    for _ in 0..50 {
                        let offset: [f64; 6] = std::array::from_fn(|j| {
                            b.half_widths[j] * (2.0 * uniform(&mut seed) - 1.0)
                        });
                        let f = forces_under(&m, &kin, &state.velocity, &nominal_load, &b, offset);
                        for i in 0..4 {
                            assert!(f[i].abs() <= worst[i] * (1.0 + 1e-12) + 1e-12);
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn a_box_is_checked_and_read() {
        assert!(WrenchBox::new([0.0, 0.0, 134.0, 0.0, 5.0, 0.0], WrenchFrame::Platform).is_ok());
        let e = WrenchBox::new([0.0, -1.0, 0.0, 0.0, 0.0, 0.0], WrenchFrame::Fixed).unwrap_err();
        assert!(e.to_string().contains("half-width 2 (Fy) is -1"), "{e}");
        assert!(WrenchBox::new([f64::NAN; 6], WrenchFrame::Fixed).is_err());
        let e = WrenchBox::new([1e308, 0.0, 0.0, 0.0, 0.0, 0.0], WrenchFrame::Fixed).unwrap_err();
        assert!(e.to_string().contains("half-width 1 (Fx) is 1e308:"), "{e}");
        assert_eq!("fixed".parse::<WrenchFrame>().unwrap(), WrenchFrame::Fixed);
        assert!("world".parse::<WrenchFrame>().is_err());
        let b = WrenchBox::new([0.0, 0.0, 134.0, 0.0, 5.0, 0.0], WrenchFrame::Platform).unwrap();
        assert_eq!(
            b.describe(),
            "±(0, 0, 134) N, ±(0, 5, 0) N·m in the platform frame"
        );
        let json = serde_json::to_value(&b).unwrap();
        assert_eq!(json["frame"], "platform");
        assert_eq!(serde_json::from_value::<WrenchBox>(json).unwrap(), b);
    }
}
