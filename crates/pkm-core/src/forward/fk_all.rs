//! Every assembly mode: all real forward-kinematics solutions for four actuator lengths, by
//! interval branch-and-prune with the Krawczyk test.
//!
//! The unknowns are the pose (xm, zm, θ, ψ) over the box `xm ∈ [ds − q4, ds + q4]`,
//! `zm ∈ [0, q4]` (limb 4 joins the platform origin to its base anchor, so the origin lies on
//! that circle) and `θ, ψ ∈ [−π, π]`; the equations are `|O + R·P_i − A_i|² − q_i² = 0`. A box is
//! discarded when an equation's enclosure (natural, or mean-value with interval derivatives)
//! excludes 0, or when the Krawczyk operator `K = c − Y·F(c) + (I − Y·J(X))·(X − c)` misses the
//! box; it holds exactly one solution when K lies inside it, which Newton then refines.
//! Otherwise it is bisected along its widest side. The search is **complete** when every box is
//! either discarded or proven to hold a unique solution: then the list is every solution with
//! the platform origin above the base plane. Boxes left at the resolution without a proof (a
//! solution where det Φx vanishes, where uniqueness cannot be proven) or a budget that runs
//! out make it incomplete, and say so.

use super::fk::{solve_working_mode, FkOptions};
use crate::error::{Error, Result};
use crate::interval::{Gradient, Interval};
use crate::kinematics::{Pose, PoseFrame};
use crate::linalg::{det4, mat3_vec};
use crate::model::Model;
use crate::robot::Geometry;
use crate::scalar::Scalar;
use nalgebra::{Matrix4, Vector3, Vector4};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Boxes the search may examine by default.
pub const DEFAULT_FK_BOXES: usize = 2_000_000;

/// One solution.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ModeSolution {
    /// The pose (m, m, rad, rad).
    #[schemars(with = "[f64; 4]")]
    pub pose: Pose,
    /// det Φx there: its sign labels the assembly mode.
    pub det: f64,
    /// Proven unique in a box around it (Krawczyk); false for a solution only located to the
    /// resolution (det Φx near 0).
    pub verified: bool,
    /// max |q(x) − q| at the pose (m).
    pub residual_m: f64,
}

/// Every forward-kinematics solution (`pkm fk --all --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AllModes {
    /// The solutions, by decreasing zm.
    pub solutions: Vec<ModeSolution>,
    /// True when the whole pose box was resolved: the list is every solution.
    pub complete: bool,
    /// The solution (index in `solutions`) Newton reaches from a level start, the pose the
    /// controller starts from; none when Newton fails or reaches none of them.
    pub level_start: Option<usize>,
    /// Boxes examined.
    pub boxes: usize,
}

/// The equations `|O + R·P_i − A_i|² − q_i²` over any number type.
fn residuals<T: Scalar>(geometry: &Geometry<T>, q: &Vector4<f64>, pose: &Pose<T>) -> [T; 4] {
    let frame = PoseFrame::new(pose);
    let (a, p) = (geometry.base_anchors(), geometry.platform_anchors());
    let origin = Vector3::new(pose[0], T::zero(), pose[1]);
    std::array::from_fn(|i| {
        let d = origin + mat3_vec(&frame.rotation, &p[i]) - a[i];
        d.x.sq() + d.y.sq() + d.z.sq() - q[i] * q[i]
    })
}

type IBox = [Interval; 4];

enum Verdict {
    Empty,
    Unique(IBox),
    Open(IBox),
}

/// Prune, then the Krawczyk test on one box.
fn examine(geometry: &Geometry, q: &Vector4<f64>, x: &IBox) -> Verdict {
    let gi = geometry.cast::<Interval>();
    let gg = geometry.cast::<Gradient<4>>();
    let c: [f64; 4] = x.map(|v| v.mid());
    let fc = residuals(&gi, q, &Pose::from_fn(|i, _| Interval::point(c[i])));
    let over = residuals(
        &gg,
        q,
        &Pose::from_fn(|i, _| Gradient::<4>::variable(x[i], i)),
    );
    for k in 0..4 {
        let e = over[k].mean_value(fc[k], x, &c);
        if e.lo() > 0.0 || e.hi() < 0.0 {
            return Verdict::Empty;
        }
    }
    // Y: the inverse of the derivative's midpoint.
    let mid = Matrix4::from_fn(|r, k| over[r].partials[k].mid());
    let Some(y) = mid
        .try_inverse()
        .filter(|y| y.iter().all(|v| v.is_finite()))
    else {
        return Verdict::Open(*x);
    };
    let mut k_box = [Interval::point(0.0); 4];
    for r in 0..4 {
        let mut acc = Interval::point(c[r]);
        for j in 0..4 {
            acc -= fc[j] * y[(r, j)];
        }
        for j in 0..4 {
            // (I − Y·J(X)) row r, column j.
            let mut m = Interval::point(if r == j { 1.0 } else { 0.0 });
            for l in 0..4 {
                m -= over[l].partials[j] * y[(r, l)];
            }
            acc += m * (x[j] - c[j]);
        }
        k_box[r] = acc;
    }
    if !k_box.iter().all(|v| v.is_finite()) {
        return Verdict::Open(*x);
    }
    if (0..4).any(|r| k_box[r].hi() < x[r].lo() || k_box[r].lo() > x[r].hi()) {
        return Verdict::Empty;
    }
    if (0..4).all(|r| k_box[r].lo() > x[r].lo() && k_box[r].hi() < x[r].hi()) {
        return Verdict::Unique(k_box);
    }
    Verdict::Open(std::array::from_fn(|r| x[r].intersect(&k_box[r])))
}

/// Every forward-kinematics solution of `model` for `lengths` with the platform origin above the
/// base plane (see the module docs). Whether a solution keeps the joint-angle limits is
/// feasibility's to say ([`crate::evaluation::JudgedModes`]).
pub fn all_modes(model: &Model, lengths: &Vector4<f64>, max_boxes: usize) -> Result<AllModes> {
    for (i, l) in lengths.iter().enumerate() {
        if !(l.is_finite() && *l > 0.0 && *l < 10.0) {
            return Err(Error::input(format!(
                "length of limb {}: {} m is not a plausible actuator length",
                i + 1,
                crate::text::number(*l)
            )));
        }
    }
    if max_boxes == 0 {
        return Err(Error::input("the box budget must be at least 1"));
    }
    let g = *model.geometry();
    let (ds, q4) = (g.strut_offset, lengths[3]);
    let root: IBox = [
        Interval::new(ds - q4 - 1e-9, ds + q4 + 1e-9),
        Interval::new(0.0, q4 + 1e-9),
        Interval::new(-PI - 1e-9, PI + 1e-9),
        Interval::new(-PI - 1e-9, PI + 1e-9),
    ];
    let resolution = 1e-10;
    let mut stack = vec![root];
    let mut boxes = 0;
    let mut complete = true;
    let mut unique: Vec<IBox> = Vec::new();
    let mut unverified: Vec<IBox> = Vec::new();
    while let Some(mut x) = stack.pop() {
        if boxes >= max_boxes {
            complete = false;
            break;
        }
        boxes += 1;
        // Contract with Krawczyk while it shrinks the box well, then bisect.
        let mut settled = false;
        for _ in 0..4 {
            match examine(&g, lengths, &x) {
                Verdict::Empty => {
                    settled = true;
                    break;
                }
                Verdict::Unique(k) => {
                    unique.push(k);
                    settled = true;
                    break;
                }
                Verdict::Open(y) => {
                    let shrink = (0..4)
                        .map(|i| y[i].width() / x[i].width().max(1e-300))
                        .fold(0.0f64, f64::max);
                    x = y;
                    if shrink > 0.9 {
                        break;
                    }
                }
            }
        }
        if settled {
            continue;
        }
        let widest = (0..4)
            .max_by(|&a, &b| x[a].width().total_cmp(&x[b].width()))
            .unwrap_or(0);
        if x[widest].width() <= resolution {
            // A solution on a bisection plane (a level pose sits on θ = ψ = 0) defeats the test
            // on every box around it: try once more on a box inflated around Newton's answer,
            // which holds this one.
            let guess = Pose::from_fn(|i, _| x[i].mid());
            let inflated = super::fk::solve(model, lengths, &guess, &FkOptions::default())
                .ok()
                .map(|s| -> IBox {
                    std::array::from_fn(|i| {
                        let d = 1e-7 * (1.0 + s.pose[i].abs());
                        Interval::new(x[i].lo().min(s.pose[i]) - d, x[i].hi().max(s.pose[i]) + d)
                    })
                });
            match inflated.map(|b| examine(&g, lengths, &b)) {
                Some(Verdict::Unique(k)) => unique.push(k),
                Some(Verdict::Empty) => {}
                _ => {
                    unverified.push(x);
                    complete = false;
                }
            }
            continue;
        }
        let (l, r) = x[widest].bisect();
        let (mut a, mut b) = (x, x);
        a[widest] = l;
        b[widest] = r;
        stack.push(b);
        stack.push(a);
    }
    let opts = FkOptions::default();
    let mut solutions: Vec<ModeSolution> = Vec::new();
    let candidates = unique
        .iter()
        .map(|b| (b, true))
        .chain(unverified.iter().map(|b| (b, false)));
    for (b, verified) in candidates {
        let guess = Pose::from_fn(|i, _| b[i].mid());
        let pose = match super::fk::solve(model, lengths, &guess, &opts) {
            Ok(s) if verified || (0..4).all(|i| b[i].contains(s.pose[i])) => s.pose,
            _ => guess,
        };
        let pose = Pose::new(pose[0], pose[1], wrap(pose[2]), wrap(pose[3]));
        if pose[1] <= 0.0 {
            continue;
        }
        if solutions.iter().any(|s| same_pose(&s.pose, &pose)) {
            continue;
        }
        let k = model.kinematics(&pose);
        let residual_m = (k.lengths - lengths).amax();
        solutions.push(ModeSolution {
            pose,
            det: det4(&k.jacobian),
            verified,
            residual_m,
        });
    }
    solutions.sort_by(|a, b| b.pose[1].total_cmp(&a.pose[1]));
    let level_start = solve_working_mode(model, lengths, &opts)
        .ok()
        .and_then(|(s, _)| {
            let p = Pose::new(s.pose[0], s.pose[1], wrap(s.pose[2]), wrap(s.pose[3]));
            solutions.iter().position(|m| same_pose(&m.pose, &p))
        });
    Ok(AllModes {
        solutions,
        complete,
        level_start,
        boxes,
    })
}

/// The angle in (−π, π].
fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(2.0 * PI);
    if w > PI {
        w - 2.0 * PI
    } else {
        w
    }
}

fn same_pose(a: &Pose, b: &Pose) -> bool {
    (a[0] - b[0]).abs() < 1e-7
        && (a[1] - b[1]).abs() < 1e-7
        && wrap(a[2] - b[2]).abs() < 1e-7
        && wrap(a[3] - b[3]).abs() < 1e-7
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_level_pose_is_among_all_modes_and_each_reproduces_the_lengths() {
        let m = Model::preset("cf1").unwrap();
        for pose in [
            Pose::new(0.0, 0.70, 0.0, 0.0),
            Pose::new(0.05, 0.72, 0.1, -0.05),
            Pose::new(-0.08, 0.65, -0.15, 0.2),
        ] {
            let q = m.kinematics(&pose).lengths;
            let all = all_modes(&m, &q, DEFAULT_FK_BOXES).unwrap();
            assert!(all.complete, "{all:?}");
            assert!(all.solutions.iter().any(|s| same_pose(&s.pose, &pose)));
            for s in &all.solutions {
                let back = m.kinematics(&s.pose).lengths;
                assert!((back - q).amax() < 1e-9, "{s:?}");
                assert!(s.pose[1] > 0.0);
            }
            let l = all
                .level_start
                .expect("Newton from a level start reaches a listed mode");
            assert!(same_pose(&all.solutions[l].pose, &pose));
        }
    }

    #[test]
    fn no_newton_run_from_anywhere_in_the_box_finds_a_solution_the_search_missed() {
        for (preset, pose) in [
            ("cf1", Pose::new(0.02, 0.70, 0.05, 0.1)),
            ("cf0", Pose::new(0.05, 0.72, 0.0, 0.0)),
        ] {
            let m = Model::preset(preset).unwrap();
            let q = m.kinematics(&pose).lengths;
            let all = all_modes(&m, &q, DEFAULT_FK_BOXES).unwrap();
            assert!(all.complete);
            let ds = m.geometry().strut_offset;
            let mut state = 12345u64;
            let mut unit = || {
                state = state.wrapping_mul(6364136223846793005).wrapping_add(1);
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            let mut found = 0;
            for _ in 0..3000 {
                let guess = Pose::new(
                    ds + q[3] * (2.0 * unit() - 1.0),
                    q[3] * unit(),
                    PI * (2.0 * unit() - 1.0),
                    PI * (2.0 * unit() - 1.0),
                );
                let Ok(s) = crate::forward::fk::solve(&m, &q, &guess, &FkOptions::default()) else {
                    continue;
                };
                if s.pose[1] <= 1e-6 {
                    continue;
                }
                found += 1;
                let p = Pose::new(s.pose[0], s.pose[1], wrap(s.pose[2]), wrap(s.pose[3]));
                assert!(
                    all.solutions.iter().any(|m| same_pose(&m.pose, &p)),
                    "{preset}: Newton found {p:?}, not among {:?}",
                    all.solutions
                );
            }
            assert!(found > 100);
        }
    }

    #[test]
    fn a_singular_solution_is_listed_unproven_and_the_search_says_it_is_incomplete() {
        // CF0 at xm = 0 on Tr1's line: det Φx = 0, two assembly modes meet.
        let m = Model::preset("cf0").unwrap();
        let pose = Pose::new(0.0, 0.72, 0.0, 0.0);
        let q = m.kinematics(&pose).lengths;
        let all = all_modes(&m, &q, DEFAULT_FK_BOXES).unwrap();
        assert!(!all.complete);
        let s = all
            .solutions
            .iter()
            .find(|s| (s.pose - pose).amax() < 1e-6)
            .unwrap();
        assert!(!s.verified && s.det.abs() < 1e-6);
    }
}
