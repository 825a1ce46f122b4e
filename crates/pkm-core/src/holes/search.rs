//! The exact search of a hole catalogue: the layout of least Σ F² among all its mix-and-match
//! layouts that pass the dense check.
//!
//! Every constraint is the dense check's own ([`crate::feasibility`]), computed from the same
//! per-limb kinematics ([`PoseFrame::limb`]) and the same Laplace expansion of det Φx, so a
//! layout passes here exactly when `pkm check` passes it. The search is organized around what
//! couples the limbs:
//!
//! 1. strokes and joint angles read one limb only: each limb's (base hole, platform hole) pairs
//!    are checked on their own, along the whole exercise, and pruned;
//! 2. det Φx is a sum of products of the 2×2 minors of rows (1, 2) and of rows (3, 4): the
//!    minors of every surviving (limb 1, limb 2) and (limb 3, limb 4) pair of pairs are computed
//!    once, and each layout's det at a sample costs six products;
//! 3. the objective (at the via points) and the coupled limits that need Φx's adjugate (the
//!    OTS angle, force caps) are computed only for the layouts left.
//!
//! Samples are visited in a van der Corput order so an infeasible layout is usually found out
//! after a few samples; layouts are searched in parallel.

use super::catalogue::{Catalogue, Hole, Platform, SLOTS};
use crate::check::{check, CheckOptions, CheckReport};
use crate::dynamics::{limb_inertial_force, platform_inertial_force, Dynamics, PlatformMotion};
use crate::error::{Error, Result};
use crate::evaluation::checked_forces;
use crate::feasibility::{reference_index, Constraint, Limits, PointValues, Profile};
use crate::kinematics::{LimbKinematics, Pose, PoseFrame};
use crate::linalg::{det_adjugate4, det_from_minors, row_minors};
use crate::model::{Model, MIN_LIMB_LENGTH_M};
use crate::robot::{Geometry, Robot};
use crate::singularity::ots_from_adjugate;
use crate::statics::{
    external_at, forces_from_demand, limb_gravity_force, platform_gravity_forces, sum_gravity,
    ExternalLoad, StaticsOptions,
};
use crate::trajectory::{via_points, DenseGrid, Samples, Trajectory};
use crate::wrench::{sensitivities_from, unit_wrench_forces, worst_case_forces, WrenchFrame};
use nalgebra::{Matrix4, Vector3, Vector4};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// What a hole search respects and how it samples the exercise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct HoleOptions {
    /// The limits (profile and margins) every sample must keep.
    pub limits: Limits,
    /// External load (the paper's F = (45, 0, −45) N by default).
    pub load: ExternalLoad,
    /// Payload and friction.
    pub statics: StaticsOptions,
    /// The dense grid every sample of which a layout must keep.
    pub grid: DenseGrid,
    /// Via points of the objective (the paper's 11).
    pub via: usize,
    /// How many layouts to rank after the best.
    pub ranking: usize,
    /// The most layouts the search examines along the exercise (those whose limbs each keep
    /// their own limits); a larger search is refused with its estimate up front.
    #[serde(default = "default_max_examined")]
    pub max_examined: f64,
    /// Look for the best layout alone (`ranking` 0): a layout whose Σ F² at the via points is
    /// above a feasible layout's found before is not followed along the exercise, so the
    /// search's `feasible` counts only the layouts it followed (the rest are
    /// `coupled.above_best`). The best is the same (every layout of Σ F² at or below the best's
    /// is followed, and ties go to the hole indices).
    #[serde(default)]
    pub best_only: bool,
}

/// The layouts a hole search examines at most unless asked for more: about 2.5 min for a 10 s
/// exercise at 100 Hz on 2 cores (see [`EXAMINED_SAMPLES_PER_S`]).
pub const DEFAULT_MAX_EXAMINED: f64 = 2e7;

/// The rate of the search's coupled stage, layouts × samples per second, measured on the
/// project's 2-core machine: what the estimate of a refused search assumes, with
/// [`EXAMINED_LAYOUT_OVERHEAD_SAMPLES`]. The built catalogue on Tr1 (112,896 layouts × 1,001
/// samples) takes 0.8 s; a 19-hole catalogue on Tr1 every 0.5 s (6.6e8 layouts × 21 samples)
/// takes about 15 min.
pub const EXAMINED_SAMPLES_PER_S: f64 = 1.6e8;

/// What a layout costs beyond its samples (its objective at the via points, the bookkeeping),
/// in samples.
pub const EXAMINED_LAYOUT_OVERHEAD_SAMPLES: f64 = 170.0;

fn default_max_examined() -> f64 {
    DEFAULT_MAX_EXAMINED
}

impl HoleOptions {
    /// The study's set-up: the robot's limits (paper profile), the paper's load, friction on,
    /// every 10 ms, 11 via points, five runners-up.
    pub fn of(robot: &Robot) -> HoleOptions {
        HoleOptions {
            limits: Limits::of(robot),
            load: ExternalLoad::paper(),
            statics: StaticsOptions::default(),
            grid: DenseGrid::default(),
            via: 11,
            ranking: 5,
            max_examined: DEFAULT_MAX_EXAMINED,
            best_only: false,
        }
    }

    /// The dense check's options for the same set-up.
    pub fn check_options(&self) -> CheckOptions {
        CheckOptions {
            load: self.load,
            statics: self.statics,
            limits: self.limits.clone(),
        }
    }
}

/// The candidate holes of each slot, each either bored already or new (to be bored).
#[derive(Debug, Clone, PartialEq)]
pub struct Candidates {
    /// Holes per slot, in the order of [`SLOTS`].
    pub holes: [Vec<Hole>; 7],
    /// Whether each is new.
    pub new: [Vec<bool>; 7],
    /// How many new holes a layout must use: `Some(k)` exactly k, `None` any number.
    pub new_holes: Option<usize>,
}

impl Candidates {
    /// A catalogue's holes, all bored.
    pub fn of(catalogue: &Catalogue) -> Candidates {
        Candidates {
            new: std::array::from_fn(|s| vec![false; catalogue.holes[s].len()]),
            holes: catalogue.holes.clone(),
            new_holes: None,
        }
    }

    /// These candidates with `holes` added to slot `s` as new holes.
    pub fn with_new(mut self, s: usize, holes: &[Hole]) -> Candidates {
        self.holes[s].extend(holes);
        self.new[s].extend(std::iter::repeat_n(true, holes.len()));
        self
    }

    /// The layout of hole indices `idx`.
    pub fn geometry(&self, idx: &[usize; 7]) -> Geometry {
        let mut a = [0.0; 11];
        for (s, slot) in SLOTS.iter().enumerate() {
            slot.set(&mut a, &self.holes[s][idx[s]]);
        }
        Geometry::from_array(a)
    }
}

/// Why the pairs of one limb were ruled out, and how many are left.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LimbPrune {
    /// The limb (1-4).
    pub limb: usize,
    /// Its (base hole, platform hole) pairs.
    pub pairs: usize,
    /// Pairs that keep the limb's own limits along the whole exercise.
    pub survivors: usize,
    /// Pairs ruled out, by the constraint found violated (`limb 1 below its stroke (21)`, …).
    pub ruled_out: BTreeMap<String, usize>,
}

/// Layouts (of limbs that each pass on their own) ruled out by what couples the limbs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct CoupledCounts {
    /// Layouts examined (every survivor pair of every limb combined).
    pub layouts: u64,
    /// det Φx changes sign or vanishes (the paper's (20)).
    pub singularity: u64,
    /// |det Φx| below its floor.
    pub near_singular_det: u64,
    /// OTS angle below its floor.
    pub ots: u64,
    /// A force over its cap.
    pub force: u64,
    /// Forces undefined at a via point (the objective cannot be computed).
    pub forces_undefined: u64,
    /// Not followed along the exercise: Σ F² above a feasible layout's (a search for the best
    /// alone).
    #[serde(default)]
    pub above_best: u64,
}

impl CoupledCounts {
    fn add(mut self, o: CoupledCounts) -> CoupledCounts {
        self.layouts += o.layouts;
        self.singularity += o.singularity;
        self.near_singular_det += o.near_singular_det;
        self.ots += o.ots;
        self.force += o.force;
        self.forces_undefined += o.forces_undefined;
        self.above_best += o.above_best;
        self
    }
}

/// The hole one anchor of a layout uses.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct UsedHole {
    /// The platform it is bored in.
    pub platform: Platform,
    /// The limb (1-4).
    pub limb: usize,
    /// Its number among the anchor's holes (1-based); for a new hole, among the candidates.
    pub hole: usize,
    /// Radius (m); for limb 4's base hinge, the offset ds along x.
    pub radius_m: f64,
    /// Angle (deg), limbs 2 and 3.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angle_deg: Option<f64>,
    /// Position on its platform (mm).
    pub x_mm: f64,
    /// Position on its platform (mm).
    pub y_mm: f64,
    /// True when the hole is not bored yet.
    pub new: bool,
    /// The named configurations that use it.
    pub configurations: Vec<String>,
}

/// One layout of a catalogue that runs the exercise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct HoleLayout {
    /// Its 11 numbers.
    pub geometry: Geometry,
    /// Σ F² at the via points (N²), the study's objective.
    #[serde(rename = "objective_N2")]
    pub objective_n2: f64,
    /// The hole index of each slot (0-based, in the order of [`SLOTS`]).
    pub indices: [usize; 7],
    /// The named configuration it is, if it is one.
    pub configuration: Option<String>,
    /// How many of its holes are new.
    pub new_holes: usize,
    /// The hole of each anchor, keyed `base.limb1` … `mobile.limb3`.
    pub holes: BTreeMap<String, UsedHole>,
}

/// What a search found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct HoleSearch {
    /// The exercise.
    pub trajectory: String,
    /// The profile of the limits.
    pub profile: Profile,
    /// The limits kept.
    pub limits: Limits,
    /// The layout of least Σ F² that passes, if any.
    pub best: Option<HoleLayout>,
    /// The next best, in order.
    pub ranking: Vec<HoleLayout>,
    /// Layouts the search covered (all of the candidates').
    pub searched: u64,
    /// Layouts that pass the dense check (in a search for the best alone, of those it
    /// followed: see [`HoleOptions::best_only`]).
    pub feasible: u64,
    /// Per limb: pairs and why they were ruled out.
    pub limbs: Vec<LimbPrune>,
    /// Layouts ruled out by what couples the limbs.
    pub coupled: CoupledCounts,
    /// Dense samples of the exercise.
    pub samples: usize,
    /// Wall-clock time (s).
    pub seconds: f64,
}

impl HoleSearch {
    /// Why no layout runs the exercise (empty when one does): which limb and constraint rule
    /// the holes out, then what rules out the layouts left.
    pub fn reasons(&self) -> Vec<String> {
        if self.best.is_some() {
            return Vec::new();
        }
        let mut out = Vec::new();
        for l in &self.limbs {
            if l.survivors == 0 || l.survivors < l.pairs {
                let why: Vec<String> = l
                    .ruled_out
                    .iter()
                    .map(|(c, n)| format!("{c}: {n}"))
                    .collect();
                out.push(format!(
                    "limb {}: {} of {} hole pairs pass on their own ({})",
                    l.limb,
                    l.survivors,
                    l.pairs,
                    why.join(", ")
                ));
            }
        }
        let c = &self.coupled;
        if c.layouts > 0 {
            let mut parts = Vec::new();
            for (n, what) in [
                (c.singularity, "a singularity (det Φx changes sign)"),
                (c.near_singular_det, "|det Φx| below its floor"),
                (c.ots, "OTS angle below its floor"),
                (c.force, "a force over its cap"),
                (c.forces_undefined, "forces undefined at a via point"),
            ] {
                if n > 0 {
                    parts.push(format!("{n} by {what}"));
                }
            }
            out.push(format!(
                "of the {} layouts whose limbs each pass, {}",
                c.layouts,
                parts.join(", ")
            ));
        }
        out
    }
}

/// The exercise's samples and everything at them that no anchor changes.
struct Sampled {
    frames: Vec<PoseFrame>,
    normals: Vec<Vector3<f64>>,
    rates: Vec<Pose>,
    platform: Vec<[Option<Vector4<f64>>; 2]>,
    /// Q_ext, less the platform's Q_in under full dynamics (both independent of the anchors).
    external: Vec<Vector4<f64>>,
    /// The platform's motion at each sample under full dynamics (empty otherwise), from which
    /// each limb's Q_in follows.
    motions: Vec<PlatformMotion<f64>>,
    /// The unit wrenches' generalized forces of the limits' wrench box (empty without one).
    unit_wrenches: Vec<[Vector4<f64>; 6]>,
}

impl Sampled {
    fn new(robot: &Arc<Robot>, samples: &Samples, opts: &HoleOptions) -> Result<Sampled> {
        // Any layout gives the same pose-only terms; the poses are checked as the check would.
        let reference = Model::new(robot.clone(), robot.default_layout()?.0)?;
        let mut out = Sampled {
            frames: Vec::with_capacity(samples.len()),
            normals: Vec::with_capacity(samples.len()),
            rates: Vec::with_capacity(samples.len()),
            platform: Vec::with_capacity(samples.len()),
            external: Vec::with_capacity(samples.len()),
            motions: Vec::new(),
            unit_wrenches: Vec::new(),
        };
        let full = opts.statics.dynamics == Dynamics::Full;
        for (t, s) in samples.times.iter().zip(&samples.states) {
            let kin = reference
                .checked_kinematics(&s.pose)
                .map_err(|e| e.context(format!("t = {t} s")))?;
            let frame = PoseFrame::new(&s.pose);
            out.normals.push(frame.normal());
            out.frames.push(frame);
            out.rates.push(s.velocity);
            out.platform
                .push(platform_gravity_forces(robot, &kin, &opts.statics));
            let mut external = external_at(&kin, &opts.load, s.wrench.as_ref());
            if full {
                let motion = PlatformMotion::new(&kin, &s.velocity, &s.acceleration);
                external -= platform_inertial_force(robot, &kin, &motion, opts.statics.payload);
                out.motions.push(motion);
            }
            out.external.push(external);
            if let Some(b) = &opts.limits.wrench_box {
                let point = match b.frame {
                    WrenchFrame::Platform if s.wrench.is_none() => opts.load.point_m,
                    _ => [0.0; 3],
                };
                out.unit_wrenches
                    .push(unit_wrench_forces(&kin, b.frame, point));
            }
        }
        Ok(out)
    }

    fn len(&self) -> usize {
        self.frames.len()
    }
}

/// One limb's anchor pair that keeps the limb's own limits, with its rows of Φx (and its part
/// of ∇V) at every sample.
struct Pair {
    base: usize,
    mobile: usize,
    new: usize,
    rows: Vec<[f64; 4]>,
    gravity: Vec<Vector4<f64>>,
    via_rows: Vec<[f64; 4]>,
    via_gravity: Vec<Vector4<f64>>,
}

/// The slot indices of limb `li`'s base and platform holes (limb 4 has no platform slot).
fn limb_slots(li: usize) -> (usize, Option<usize>) {
    match li {
        0 => (0, Some(4)),
        1 => (1, Some(5)),
        2 => (2, Some(6)),
        _ => (3, None),
    }
}

/// The anchors of limb `li` with these holes, computed as the layout computes them.
fn anchors(li: usize, base: &Hole, mobile: Option<&Hole>) -> (Vector3<f64>, Vector3<f64>) {
    let (bs, ms) = limb_slots(li);
    let mut a = [0.4, 0.4, 0.4, 0.0, 1.0, 1.0, 0.2, 0.2, 0.2, 1.0, 1.0];
    SLOTS[bs].set(&mut a, base);
    if let (Some(ms), Some(h)) = (ms, mobile) {
        SLOTS[ms].set(&mut a, h);
    }
    let g = Geometry::from_array(a);
    (g.base_anchors()[li], g.platform_anchors()[li])
}

/// Samples in van der Corput order: early ones spread over the whole exercise.
fn spread_order(n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&k| ((k as u64).reverse_bits(), k));
    order
}

struct LimbContext<'a> {
    robot: &'a Robot,
    limits: &'a Limits,
    dense: &'a Sampled,
    via: &'a Sampled,
    order: &'a [usize],
    keep_gravity: bool,
}

/// Check one limb's pair along the exercise: `Ok(())` or the constraint it violates. Nothing is
/// stored: most pairs of a large grid fail within a few samples, and only survivors keep rows.
fn limb_pair_passes(
    cx: &LimbContext,
    li: usize,
    (a, p): (&Vector3<f64>, &Vector3<f64>),
) -> std::result::Result<(), String> {
    for &k in cx.order {
        limb_at(cx, li, (a, p), k)?;
    }
    Ok(())
}

/// Limb `li`'s kinematics at sample `k` with anchors (a, p), or the limit of its own (stroke,
/// joint angle) that it violates there.
fn limb_at(
    cx: &LimbContext,
    li: usize,
    (a, p): (&Vector3<f64>, &Vector3<f64>),
    k: usize,
) -> std::result::Result<LimbKinematics, String> {
    let lk = cx.dense.frames[k].limb(a, p);
    if lk.length.is_nan() || lk.length < MIN_LIMB_LENGTH_M {
        return Err(format!("limb {} collapses", li + 1));
    }
    let cos = lk.cos_joint_angle(&cx.dense.normals[k]);
    for c in [
        Constraint::StrokeMin(li + 1),
        Constraint::StrokeMax(li + 1),
        Constraint::JointAngle(li + 1),
    ] {
        let g = c.limb_value(cx.limits, lk.length, cos);
        if g.is_nan() || g < 0.0 {
            return Err(c.describe());
        }
    }
    Ok(lk)
}

/// A surviving pair's rows of Φx (and parts of ∇V) at the samples and via points.
fn limb_pair(
    cx: &LimbContext,
    li: usize,
    (base, mobile, new): (usize, usize, usize),
    (a, p): (&Vector3<f64>, &Vector3<f64>),
) -> Pair {
    // The limb's part of ∇V − Q_in (what sum_gravity subtracts): Q_in under full dynamics.
    let demand = |sampled: &Sampled, k: usize, lk: &LimbKinematics| {
        let g = limb_gravity_force(cx.robot, li, lk);
        match sampled.motions.get(k) {
            Some(m) => g - limb_inertial_force(cx.robot, li, lk, m),
            None => g,
        }
    };
    let mut rows = Vec::with_capacity(cx.dense.len());
    let mut gravity = Vec::new();
    for (k, f) in cx.dense.frames.iter().enumerate() {
        let lk = f.limb(a, p);
        rows.push(lk.row);
        if cx.keep_gravity {
            gravity.push(demand(cx.dense, k, &lk));
        }
    }
    let (mut via_rows, mut via_gravity) = (Vec::new(), Vec::new());
    for (k, f) in cx.via.frames.iter().enumerate() {
        let lk = f.limb(a, p);
        via_rows.push(lk.row);
        via_gravity.push(demand(cx.via, k, &lk));
    }
    Pair {
        base,
        mobile,
        new,
        rows,
        gravity,
        via_rows,
        via_gravity,
    }
}

/// Bytes a surviving pair keeps.
fn pair_bytes(cx: &LimbContext) -> f64 {
    let per_sample = if cx.keep_gravity { 64.0 } else { 32.0 };
    cx.dense.len() as f64 * per_sample + cx.via.len() as f64 * 64.0
}

/// A limb's (base hole, platform hole, new holes among the two).
type Job = (usize, usize, usize);

/// Every pair of limb `li` that passes on its own, with the prune report.
fn limb_survivors(cx: &LimbContext, li: usize, cands: &Candidates) -> (Vec<Job>, LimbPrune) {
    let (mut jobs, mut prune) = limb_jobs(li, cands);
    let verdicts: Vec<std::result::Result<(), String>> = jobs
        .par_iter()
        .map(|j| {
            if crate::interrupt::requested() {
                return Err("interrupted".into());
            }
            let (a, p) = job_anchors(li, cands, j);
            limb_pair_passes(cx, li, (&a, &p))
        })
        .collect();
    let kept = keep(&mut jobs, verdicts, &mut prune);
    (kept, prune)
}

/// Most combinations of the other limbs' pairs for which a limb's pairs are screened by det Φx
/// along with their own limits.
const MAX_SCREEN_COMBINATIONS: usize = 64;

/// [`limb_survivors`] for a limb whose pairs are many while the other limbs' pairs make few
/// layouts (`others`, the other limbs' pairs in limb order): each pair is followed along the
/// samples with its own limits and, with every combination of the others, the det tests of
/// the coupled stage (the same products, so a pair dropped here fails there too). Most pairs of
/// a grid of new holes for both anchors of one limb are singular with every combination within
/// a few samples, and never keep rows.
fn limb_survivors_screened(
    cx: &LimbContext,
    li: usize,
    cands: &Candidates,
    others: [&[Pair]; 3],
    floor: f64,
) -> (Vec<Job>, LimbPrune) {
    let (mut jobs, mut prune) = limb_jobs(li, cands);
    let combos: Vec<[&Pair; 3]> = others[0]
        .iter()
        .flat_map(|a| others[1].iter().map(move |b| (a, b)))
        .flat_map(|(a, b)| others[2].iter().map(move |c| [a, b, c]))
        .collect();
    const SINGULAR: &str = "singular (det Φx) with every layout of the other limbs";
    let verdicts: Vec<std::result::Result<(), String>> = jobs
        .par_iter()
        .map(|j| {
            if crate::interrupt::requested() {
                return Err("interrupted".into());
            }
            let (a, p) = job_anchors(li, cands, j);
            // Per combination: the sign of its det so far (0 before the first), NaN once out.
            let mut sign = vec![0.0f64; combos.len()];
            let mut alive = combos.len();
            for &k in cx.order {
                let lk = limb_at(cx, li, (&a, &p), k)?;
                for (combo, sg) in combos.iter().zip(sign.iter_mut()) {
                    if sg.is_nan() {
                        continue;
                    }
                    let mut rows = [&lk.row; 4];
                    for (slot, pair) in (0..4).filter(|&l| l != li).zip(combo) {
                        rows[slot] = &pair.rows[k];
                    }
                    let d = det_from_minors(
                        &row_minors(rows[0], rows[1]),
                        &row_minors(rows[2], rows[3]),
                    );
                    let out = d == 0.0
                        || d.is_nan()
                        || (*sg != 0.0 && d.signum() != *sg)
                        || d.abs() < floor;
                    if out {
                        *sg = f64::NAN;
                        alive -= 1;
                    } else {
                        *sg = d.signum();
                    }
                }
                if alive == 0 {
                    // The limb's own limits are not followed further: the pair is out anyway.
                    return Err(SINGULAR.to_string());
                }
            }
            Ok(())
        })
        .collect();
    let kept = keep(&mut jobs, verdicts, &mut prune);
    (kept, prune)
}

/// A limb's candidate pairs (with at most the new holes asked for) and an empty prune report.
fn limb_jobs(li: usize, cands: &Candidates) -> (Vec<Job>, LimbPrune) {
    let (bs, ms) = limb_slots(li);
    let mobiles = ms.map_or(1, |m| cands.holes[m].len());
    let max_new = cands.new_holes.unwrap_or(usize::MAX);
    let jobs: Vec<Job> = (0..cands.holes[bs].len())
        .flat_map(|b| (0..mobiles).map(move |m| (b, m)))
        .map(|(b, m)| {
            let new =
                usize::from(cands.new[bs][b]) + ms.map_or(0, |ms| usize::from(cands.new[ms][m]));
            (b, m, new)
        })
        .filter(|j| j.2 <= max_new)
        .collect();
    let prune = LimbPrune {
        limb: li + 1,
        pairs: jobs.len(),
        survivors: 0,
        ruled_out: BTreeMap::new(),
    };
    (jobs, prune)
}

/// How many pairs limb `li` has among the candidates (those [`limb_jobs`] lists), counted
/// without listing them.
fn candidate_pair_count(li: usize, cands: &Candidates) -> usize {
    let (bs, ms) = limb_slots(li);
    let max_new = cands.new_holes.unwrap_or(usize::MAX);
    let count = |s: usize, new: bool| cands.new[s].iter().filter(|&&n| n == new).count();
    let (b, m) = (
        [count(bs, false), count(bs, true)],
        ms.map(|m| [count(m, false), count(m, true)]),
    );
    let mut n = 0;
    for (nb, cb) in b.iter().enumerate() {
        match m {
            None => n += if nb <= max_new { *cb } else { 0 },
            Some(m) => {
                for (nm, cm) in m.iter().enumerate() {
                    if nb + nm <= max_new {
                        n += cb * cm;
                    }
                }
            }
        }
    }
    n
}

/// The jobs whose verdict is `Ok`, the others counted by reason.
fn keep(
    jobs: &mut Vec<Job>,
    verdicts: Vec<std::result::Result<(), String>>,
    prune: &mut LimbPrune,
) -> Vec<Job> {
    let mut kept = Vec::new();
    for (j, v) in jobs.drain(..).zip(verdicts) {
        match v {
            Ok(()) => kept.push(j),
            Err(why) => *prune.ruled_out.entry(why).or_default() += 1,
        }
    }
    prune.survivors = kept.len();
    kept
}

fn job_anchors(li: usize, cands: &Candidates, &(b, m, _): &Job) -> (Vector3<f64>, Vector3<f64>) {
    let (bs, ms) = limb_slots(li);
    anchors(li, &cands.holes[bs][b], ms.map(|ms| &cands.holes[ms][m]))
}

/// The pairs (rows and all) of these survivors of limb `li`.
fn build_pairs(cx: &LimbContext, li: usize, cands: &Candidates, jobs: &[Job]) -> Vec<Pair> {
    jobs.par_iter()
        .map(|j| {
            let (a, p) = job_anchors(li, cands, j);
            limb_pair(cx, li, *j, (&a, &p))
        })
        .collect()
}

/// Pairs of pairs: (limb 1, limb 2) on the upper side, (limb 3, limb 4) on the lower.
struct Side {
    entries: Vec<(usize, usize)>,
    new: Vec<usize>,
}

fn side(first: &[Pair], second: &[Pair]) -> Side {
    let mut s = Side {
        entries: Vec::with_capacity(first.len() * second.len()),
        new: Vec::with_capacity(first.len() * second.len()),
    };
    for (i, a) in first.iter().enumerate() {
        for (j, b) in second.iter().enumerate() {
            s.entries.push((i, j));
            s.new.push(a.new + b.new);
        }
    }
    s
}

fn minors_into(out: &mut [[f64; 6]], a: &Pair, b: &Pair) {
    for (k, m) in out.iter_mut().enumerate() {
        *m = row_minors(&a.rows[k], &b.rows[k]);
    }
}

enum Verdict {
    Feasible(f64),
    Fails(fn(&mut CoupledCounts)),
}

struct Coupled<'a> {
    robot: &'a Robot,
    opts: &'a HoleOptions,
    dense: &'a Sampled,
    via: &'a Sampled,
    order: &'a [usize],
    det_constraints: Vec<Constraint>,
    adjugate_constraints: Vec<Constraint>,
    /// The least Σ F² of a feasible layout so far (its f64 bits: for numbers ≥ 0 their order),
    /// in a search for the best alone.
    best_so_far: Option<&'a AtomicU64>,
}

impl Coupled<'_> {
    /// Σ F² at the via points of the layout of pairs `p`, as the design problem computes it;
    /// none where the forces are undefined.
    fn objective(&self, p: [&Pair; 4]) -> Option<f64> {
        let mut objective = 0.0;
        for v in 0..self.via.len() {
            let j = Matrix4::from_fn(|i, c| p[i].via_rows[v][c]);
            let (det, adj) = det_adjugate4(&j);
            let g = [0, 1, 2, 3].map(|i| p[i].via_gravity[v]);
            let demand = sum_gravity(&g, &self.via.platform[v]) - self.via.external[v];
            let f = forces_from_demand(
                self.robot,
                &j,
                det,
                &adj,
                &demand,
                &self.via.rates[v],
                &self.opts.statics,
            )
            .filter(|f| f.iter().all(|x| x.is_finite()))?;
            objective += f.dot(&f);
        }
        objective.is_finite().then_some(objective)
    }

    /// The coupled verdict of the layout of pairs `p` (limbs 1-4), with its dets at the samples
    /// computed from the minors `upper` (rows 1, 2) and `lower` (rows 3, 4).
    fn verdict(
        &self,
        p: [&Pair; 4],
        upper: &[[f64; 6]],
        lower: &[[f64; 6]],
        dets: &mut [f64],
    ) -> Verdict {
        let limits = &self.opts.limits;
        let floor = limits.abs_det_floor();
        // Looking for the best alone, the objective (11 samples) comes first: most layouts
        // are then above the best found so far and need no dense check.
        let early = match self.best_so_far {
            Some(best) => match self.objective(p) {
                None => return Verdict::Fails(|c| c.forces_undefined += 1),
                Some(f) if f > f64::from_bits(best.load(Ordering::Relaxed)) => {
                    return Verdict::Fails(|c| c.above_best += 1)
                }
                Some(f) => Some(f),
            },
            None => None,
        };
        let mut sign = 0.0;
        let mut least = (f64::INFINITY, 0usize);
        // A few samples spread over the exercise find most infeasible layouts; the rest are
        // visited in time order, which streams the minors from memory instead of jumping.
        let probe = &self.order[..self.order.len().min(SPREAD_PROBE)];
        for k in probe.iter().copied().chain(0..upper.len().min(lower.len())) {
            let d = det_from_minors(&upper[k], &lower[k]);
            if d == 0.0 || d.is_nan() {
                return Verdict::Fails(|c| c.singularity += 1);
            }
            if sign == 0.0 {
                sign = d.signum();
            } else if d.signum() != sign {
                return Verdict::Fails(|c| c.singularity += 1);
            }
            if d.abs() < floor {
                return Verdict::Fails(|c| c.near_singular_det += 1);
            }
            if d.abs() < least.0 {
                least = (d.abs(), k);
            }
            dets[k] = d;
        }
        // The verdict of the check's own constraint values, det_ref as the check takes it. With
        // every det of det_ref's sign, both det constraints grow with |det| (the ratio r = det /
        // det_ref is in (0, 1], where 2r − r² rises), so the sample of least |det| decides them.
        let det_ref = dets[reference_index(dets.iter().copied())];
        if let Some(&d) = dets.get(least.1) {
            let point = PointValues {
                det: d,
                lengths: Vector4::zeros(),
                cos_joint_angles: [0.0; 4],
                ots_angle: None,
                forces: None,
                worst_forces: None,
            };
            for c in &self.det_constraints {
                if c.value(limits, &point, det_ref) < 0.0 {
                    return Verdict::Fails(match c {
                        Constraint::Singularity => |c| c.singularity += 1,
                        _ => |c| c.near_singular_det += 1,
                    });
                }
            }
        }
        // The limits that need the adjugate before the objective: a force cap or an OTS floor
        // usually fails at the first samples of the spread order, the objective never.
        if !self.adjugate_constraints.is_empty() {
            let needs_ots = limits.needs_ots();
            let needs_forces = limits.needs_forces();
            for &k in self.order {
                let j = Matrix4::from_fn(|i, c| p[i].rows[k][c]);
                let (det, adj) = det_adjugate4(&j);
                let forces = needs_forces.then(|| {
                    checked_forces(
                        self.robot,
                        &j,
                        det,
                        &adj,
                        &self.dense.rates[k],
                        &self.opts.statics,
                        || {
                            let g = [0, 1, 2, 3].map(|i| p[i].gravity[k]);
                            sum_gravity(&g, &self.dense.platform[k]) - self.dense.external[k]
                        },
                    )
                });
                // Over a wrench box the force limits read the worst case (see `crate::wrench`).
                let worst_forces = match (&limits.wrench_box, forces) {
                    (Some(b), Some(Some(f0))) => {
                        let s = sensitivities_from(det, &adj, &self.dense.unit_wrenches[k]);
                        Some(worst_case_forces(&f0, &s, b))
                    }
                    _ => None,
                };
                let point = PointValues {
                    det,
                    lengths: Vector4::zeros(),
                    cos_joint_angles: [0.0; 4],
                    ots_angle: needs_ots.then(|| ots_from_adjugate(&adj).min_deg.to_radians()),
                    forces,
                    worst_forces,
                };
                for c in &self.adjugate_constraints {
                    if c.value(limits, &point, det_ref) < 0.0 {
                        return Verdict::Fails(match c {
                            Constraint::Ots => |c| c.ots += 1,
                            _ => |c| c.force += 1,
                        });
                    }
                }
            }
        }
        // The objective at the via points, as the design problem computes it.
        let Some(objective) = early.or_else(|| self.objective(p)) else {
            return Verdict::Fails(|c| c.forces_undefined += 1);
        };
        if let Some(best) = self.best_so_far {
            best.fetch_min(objective.to_bits(), Ordering::Relaxed);
        }
        Verdict::Feasible(objective)
    }
}

/// Samples of the spread order a layout's dets are first checked at.
const SPREAD_PROBE: usize = 48;

/// Largest memory for the limb pairs' per-sample rows (bytes, an upper bound before pruning).
const MAX_PAIR_BYTES: f64 = 4e9;

/// Largest memory for the minors kept of one side (bytes); beyond it they are recomputed.
const MAX_STORED_MINORS_BYTES: usize = 1 << 30;

/// The coupled stage over the pairs of each limb: every layout (of `want_new` new holes, when
/// set) that passes, with its hole indices and Σ F², and the counts of what was ruled out.
fn coupled_stage(
    coupled: &Coupled,
    pairs: [&[Pair]; 4],
    n: usize,
    want_new: Option<usize>,
    on_progress: &(dyn Fn(usize, usize) + Sync),
) -> (Vec<RankedIndices>, CoupledCounts) {
    let upper = side(pairs[0], pairs[1]);
    let lower = side(pairs[2], pairs[3]);
    // The smaller side's minors are kept (when they fit); the larger side is the outer loop,
    // its minors computed per entry.
    let upper_outer = upper.entries.len() >= lower.entries.len();
    let (outer, inner, outer_limbs, inner_limbs) = if upper_outer {
        (&upper, &lower, (0, 1), (2, 3))
    } else {
        (&lower, &upper, (2, 3), (0, 1))
    };
    let minors_of = |out: &mut [[f64; 6]], limbs: (usize, usize), (a, b): (usize, usize)| {
        minors_into(out, &pairs[limbs.0][a], &pairs[limbs.1][b])
    };
    let store_inner =
        inner.entries.len().saturating_mul(n).saturating_mul(48) <= MAX_STORED_MINORS_BYTES;
    let inner_minors: Vec<[f64; 6]> = if store_inner {
        let mut m = vec![[0.0; 6]; inner.entries.len() * n];
        m.par_chunks_mut(n.max(1))
            .zip(&inner.entries)
            .for_each(|(out, &e)| minors_of(out, inner_limbs, e));
        m
    } else {
        Vec::new()
    };
    let done = AtomicUsize::new(0);
    let total = outer.entries.len();
    let index_of = |u: usize, l: usize| -> [usize; 7] {
        let (i1, i2) = upper.entries[u];
        let (i3, i4) = lower.entries[l];
        let (p1, p2, p3, p4) = (&pairs[0][i1], &pairs[1][i2], &pairs[2][i3], &pairs[3][i4]);
        [
            p1.base, p2.base, p3.base, p4.base, p1.mobile, p2.mobile, p3.mobile,
        ]
    };
    (0..outer.entries.len())
        .into_par_iter()
        .fold(
            || {
                (
                    Vec::new(),
                    CoupledCounts::default(),
                    vec![[0.0; 6]; n],
                    vec![[0.0; 6]; n],
                    vec![0.0; n],
                )
            },
            |(mut found, mut counts, mut om, mut im, mut dets), o| {
                let on = outer.new[o];
                // Ctrl-C (or a failing progress callback) ends the stage; the caller reports it.
                if want_new.is_some_and(|k| on > k) || crate::interrupt::requested() {
                    return (found, counts, om, im, dets);
                }
                minors_of(&mut om, outer_limbs, outer.entries[o]);
                for (i, &e) in inner.entries.iter().enumerate() {
                    if want_new.is_some_and(|k| on + inner.new[i] != k) {
                        continue;
                    }
                    let stored: &[[f64; 6]] = if store_inner {
                        &inner_minors[i * n..(i + 1) * n]
                    } else {
                        minors_of(&mut im, inner_limbs, e);
                        &im
                    };
                    let (u, l, up, low) = if upper_outer {
                        (o, i, &om[..], stored)
                    } else {
                        (i, o, stored, &om[..])
                    };
                    let (i1, i2) = upper.entries[u];
                    let (i3, i4) = lower.entries[l];
                    counts.layouts += 1;
                    let p = [&pairs[0][i1], &pairs[1][i2], &pairs[2][i3], &pairs[3][i4]];
                    match coupled.verdict(p, up, low, &mut dets) {
                        Verdict::Feasible(f) => found.push((index_of(u, l), f)),
                        Verdict::Fails(count) => count(&mut counts),
                    }
                }
                let d = done.fetch_add(1, Ordering::Relaxed) + 1;
                if d.is_multiple_of(16) || d == total {
                    on_progress(d, total);
                }
                (found, counts, om, im, dets)
            },
        )
        .map(|(f, c, ..)| (f, c))
        .reduce(
            || (Vec::new(), CoupledCounts::default()),
            |(mut a, ca), (b, cb)| {
                a.extend(b);
                (a, ca.add(cb))
            },
        )
}

/// Search the candidates for the layouts that run `traj`: the best and `opts.ranking` more by
/// Σ F², and the counts of what was ruled out. `on_progress(done, total)` reports the search's
/// outer entries done.
pub fn search_candidates(
    robot: &Arc<Robot>,
    cands: &Candidates,
    configurations: &[(String, [usize; 7])],
    traj: &Trajectory,
    opts: &HoleOptions,
    on_progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<HoleSearch> {
    Ok(feasible_layouts(robot, cands, configurations, traj, opts, on_progress)?.0)
}

/// A layout's hole indices (one per slot, in the order of [`SLOTS`]) and its Σ F² (N²).
pub type RankedIndices = ([usize; 7], f64);

/// [`search_candidates`], with every layout that passes (hole indices and Σ F², best first).
pub fn feasible_layouts(
    robot: &Arc<Robot>,
    cands: &Candidates,
    configurations: &[(String, [usize; 7])],
    traj: &Trajectory,
    opts: &HoleOptions,
    on_progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(HoleSearch, Vec<RankedIndices>)> {
    let found = feasible_layouts_within(
        robot,
        cands,
        configurations,
        traj,
        opts,
        on_progress,
        MAX_PAIR_BYTES,
        None,
    )?;
    found.ok_or_else(|| Error::input("hole search: no budget was set"))
}

/// [`feasible_layouts`], or `None` when more than `max_layouts` layouts (of limbs that each
/// pass on their own) would be examined: the caller decides what such a search is worth.
pub(crate) fn feasible_layouts_bounded(
    robot: &Arc<Robot>,
    cands: &Candidates,
    configurations: &[(String, [usize; 7])],
    traj: &Trajectory,
    opts: &HoleOptions,
    max_layouts: f64,
) -> Result<Option<(HoleSearch, Vec<RankedIndices>)>> {
    feasible_layouts_within(
        robot,
        cands,
        configurations,
        traj,
        opts,
        &|_, _| {},
        MAX_PAIR_BYTES,
        Some(max_layouts),
    )
}

/// The layouts the coupled stage examines: one survivor pair per limb, with exactly `want`
/// new holes when set.
fn layouts_to_examine(survivors: &[Vec<Job>], want: Option<usize>) -> f64 {
    let Some(k) = want else {
        return survivors.iter().map(|s| s.len() as f64).product();
    };
    // Counts by number of new holes, convolved limb by limb.
    let mut by_new = vec![1.0f64];
    for limb in survivors {
        let mut h = [0.0f64; 3];
        for j in limb {
            h[j.2.min(2)] += 1.0;
        }
        let mut next = vec![0.0; by_new.len() + 2];
        for (a, &x) in by_new.iter().enumerate() {
            for (b, &y) in h.iter().enumerate() {
                next[a + b] += x * y;
            }
        }
        by_new = next;
    }
    by_new.get(k).copied().unwrap_or(0.0)
}

/// [`feasible_layouts`] with `max_bytes` for the pairs' rows and an optional layout budget.
#[allow(clippy::too_many_arguments)]
fn feasible_layouts_within(
    robot: &Arc<Robot>,
    cands: &Candidates,
    configurations: &[(String, [usize; 7])],
    traj: &Trajectory,
    opts: &HoleOptions,
    on_progress: &(dyn Fn(usize, usize) + Sync),
    max_bytes: f64,
    max_layouts: Option<f64>,
) -> Result<Option<(HoleSearch, Vec<RankedIndices>)>> {
    let clock = Instant::now();
    opts.load.validate()?;
    if cands.holes.iter().any(|h| h.is_empty()) {
        return Err(Error::input(
            "hole search: an anchor has no candidate holes",
        ));
    }
    let samples = opts.grid.sample(traj)?;
    let via = via_points(traj, opts.via)?;
    let dense_s = Sampled::new(robot, &samples, opts)?;
    let via_s = Sampled::new(robot, &via, opts)?;
    let order = spread_order(dense_s.len());
    let limits = &opts.limits;
    let cx = LimbContext {
        robot,
        limits,
        dense: &dense_s,
        via: &via_s,
        order: &order,
        keep_gravity: limits.needs_forces(),
    };
    // The limb with the most candidate pairs comes last: when the others leave few layouts,
    // its pairs are screened by det Φx with each of them as well.
    let candidate_pairs = |li: usize| candidate_pair_count(li, cands);
    let largest = (0..4)
        .max_by_key(|&li| (candidate_pairs(li), 3 - li))
        .unwrap_or(0);
    let mut survivors: Vec<Vec<Job>> = vec![Vec::new(); 4];
    let mut prunes: Vec<Option<LimbPrune>> = vec![None; 4];
    for li in (0..4).filter(|&li| li != largest) {
        let (kept, prune) = limb_survivors(&cx, li, cands);
        survivors[li] = kept;
        prunes[li] = Some(prune);
    }
    let combinations: usize = (0..4)
        .filter(|&li| li != largest)
        .map(|li| survivors[li].len())
        .product();
    let mut screened: Option<[Vec<Pair>; 3]> = None;
    if combinations == 0 {
        // No layout at all: the largest limb's pairs are not worth following.
        let (jobs, mut prune) = limb_jobs(largest, cands);
        prune
            .ruled_out
            .insert("not checked: another limb has no pair".into(), jobs.len());
        prunes[largest] = Some(prune);
    } else if combinations <= MAX_SCREEN_COMBINATIONS && candidate_pairs(largest) > combinations {
        let others: Vec<usize> = (0..4).filter(|&li| li != largest).collect();
        let built: [Vec<Pair>; 3] =
            std::array::from_fn(|i| build_pairs(&cx, others[i], cands, &survivors[others[i]]));
        let (kept, prune) = limb_survivors_screened(
            &cx,
            largest,
            cands,
            [&built[0], &built[1], &built[2]],
            limits.abs_det_floor(),
        );
        survivors[largest] = kept;
        prunes[largest] = Some(prune);
        screened = Some(built);
    } else {
        let (kept, prune) = limb_survivors(&cx, largest, cands);
        survivors[largest] = kept;
        prunes[largest] = Some(prune);
    }
    let prunes: Vec<LimbPrune> = prunes.into_iter().flatten().collect();
    crate::interrupt::check()?;
    let examined = layouts_to_examine(&survivors, cands.new_holes);
    if max_layouts.is_some_and(|max| examined > max) {
        return Ok(None);
    }
    let n = dense_s.len();
    if max_layouts.is_none() && examined > opts.max_examined {
        let layouts: f64 = cands.holes.iter().map(|h| h.len() as f64).product();
        return Err(crate::error::RequestError::new(
            "max_layouts",
            "",
            format!(
                "{}: the hole search would examine {examined:.3e} layouts (of the catalogue's \
                 {layouts:.3e}, those whose limbs each keep their own limits) over {n} samples, \
                 about {} on 2 cores: more than the cap of {:e} layouts; raise the cap, or use \
                 fewer holes or a larger sampling step",
                traj.name(),
                crate::text::duration(
                    examined * (n as f64 + EXAMINED_LAYOUT_OVERHEAD_SAMPLES)
                        / EXAMINED_SAMPLES_PER_S
                ),
                opts.max_examined
            ),
        )
        .into());
    }
    let constraints = limits.constraints();
    if opts.best_only && opts.ranking > 0 {
        return Err(Error::input(
            "hole search: a search for the best layout alone ranks no runners-up",
        ));
    }
    let best_so_far = AtomicU64::new(f64::INFINITY.to_bits());
    let coupled = Coupled {
        robot,
        opts,
        dense: &dense_s,
        via: &via_s,
        order: &order,
        det_constraints: constraints
            .iter()
            .copied()
            .filter(|c| matches!(c, Constraint::Singularity | Constraint::NearSingularDet))
            .collect(),
        adjugate_constraints: constraints
            .iter()
            .copied()
            .filter(|c| matches!(c, Constraint::Ots | Constraint::Force(_)))
            .collect(),
        best_so_far: opts.best_only.then_some(&best_so_far),
    };
    // Each surviving pair keeps its rows of Φx (and, with a force cap, its part of ∇V) per
    // sample. When they do not all fit, the limb with the most survivors is taken in chunks
    // (two anchors of one limb on a grid of new holes make hundreds of thousands of pairs), the
    // coupled stage run once per chunk.
    let bytes = pair_bytes(&cx);
    let streamed = (0..4)
        .max_by_key(|&li| (survivors[li].len(), 3 - li))
        .unwrap_or(0);
    let others: f64 = (0..4)
        .filter(|&li| li != streamed)
        .map(|li| survivors[li].len() as f64 * bytes)
        .sum();
    if others + bytes > max_bytes {
        return Err(Error::input(format!(
            "{}: {} samples × the hole pairs that keep their limb's limits need {:.1} GB, more \
             than the hole search's limit of {:.0} GB: use a larger sampling step or a smaller \
             catalogue",
            traj.name(),
            n,
            (others + survivors[streamed].len() as f64 * bytes) / 1e9,
            max_bytes / 1e9
        )));
    }
    let chunk = ((max_bytes - others) / bytes).floor().max(1.0) as usize;
    let mut reused = screened
        .map(|b| b.into_iter())
        .filter(|_| streamed == largest);
    let fixed: Vec<Option<Vec<Pair>>> = (0..4)
        .map(|li| {
            (li != streamed).then(|| match reused.as_mut().and_then(Iterator::next) {
                Some(built) => built,
                None => build_pairs(&cx, li, cands, &survivors[li]),
            })
        })
        .collect();
    let chunks: Vec<&[Job]> = survivors[streamed].chunks(chunk).collect();
    let mut found: Vec<RankedIndices> = Vec::new();
    let mut counts = CoupledCounts::default();
    for (c, jobs) in chunks.iter().enumerate() {
        let part = build_pairs(&cx, streamed, cands, jobs);
        let pairs: [&[Pair]; 4] =
            std::array::from_fn(|li| fixed[li].as_deref().unwrap_or(&part[..]));
        let progress = |d: usize, total: usize| {
            on_progress(c * total + d, chunks.len() * total);
        };
        let (f, k) = coupled_stage(&coupled, pairs, n, cands.new_holes, &progress);
        crate::interrupt::check()?;
        found.extend(f);
        counts = counts.add(k);
    }
    // Ties in Σ F² are broken by the hole indices, so the answer never depends on threads or
    // chunks.
    found.sort_by(|a, b| a.1.total_cmp(&b.1).then_with(|| a.0.cmp(&b.0)));
    let mut ranked = found
        .iter()
        .take(opts.ranking + 1)
        .map(|(idx, f)| describe_layout(cands, configurations, idx, *f));
    let best = ranked.next();
    let ranking: Vec<HoleLayout> = ranked.collect();
    let searched = cands.holes.iter().map(|h| h.len() as u64).product();
    Ok(Some((
        HoleSearch {
            trajectory: traj.name().to_string(),
            profile: limits.profile,
            limits: limits.clone(),
            best,
            ranking,
            searched,
            feasible: found.len() as u64,
            limbs: prunes,
            coupled: counts,
            samples: n,
            seconds: clock.elapsed().as_secs_f64(),
        },
        found,
    )))
}

/// The report of layout `idx` of the candidates.
pub(crate) fn describe_layout(
    cands: &Candidates,
    configurations: &[(String, [usize; 7])],
    idx: &[usize; 7],
    objective_n2: f64,
) -> HoleLayout {
    let mut holes = BTreeMap::new();
    let mut new_holes = 0;
    for (s, slot) in SLOTS.iter().enumerate() {
        let h = cands.holes[s][idx[s]];
        let new = cands.new[s][idx[s]];
        new_holes += usize::from(new);
        let [x, y] = h.position(*slot);
        holes.insert(
            slot.key(),
            UsedHole {
                platform: slot.platform(),
                limb: slot.limb(),
                hole: idx[s] + 1,
                radius_m: h.radius_m,
                angle_deg: h.angle_deg,
                x_mm: x * 1e3,
                y_mm: y * 1e3,
                new,
                configurations: configurations
                    .iter()
                    .filter(|(_, c)| !new && c[s] == idx[s])
                    .map(|(n, _)| n.clone())
                    .collect(),
            },
        );
    }
    HoleLayout {
        geometry: cands.geometry(idx),
        objective_n2,
        indices: *idx,
        configuration: configurations
            .iter()
            .find(|(_, c)| new_holes == 0 && c == idx)
            .map(|(n, _)| n.clone()),
        new_holes,
        holes,
    }
}

/// Search a catalogue (see [`search_candidates`]).
pub fn search(
    robot: &Arc<Robot>,
    catalogue: &Catalogue,
    traj: &Trajectory,
    opts: &HoleOptions,
    on_progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<HoleSearch> {
    catalogue.validate()?;
    search_candidates(
        robot,
        &Candidates::of(catalogue),
        &catalogue.configurations,
        traj,
        opts,
        on_progress,
    )
}

/// The dense check of a layout found by a search, under the search's limits: its margins.
pub fn verify(
    robot: &Arc<Robot>,
    layout: &HoleLayout,
    traj: &Trajectory,
    opts: &HoleOptions,
) -> Result<CheckReport> {
    let model = Model::new(robot.clone(), layout.geometry)?;
    let samples = opts.grid.sample(traj)?;
    Ok(check(&model, traj, &samples, &opts.check_options())?.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_visited_once_spread_out() {
        let o = spread_order(10);
        let mut s = o.clone();
        s.sort();
        assert_eq!(s, (0..10).collect::<Vec<_>>());
        assert_eq!(&o[..2], &[0, 8]);
    }

    #[test]
    fn a_search_in_chunks_finds_what_a_search_at_once_finds() {
        let robot = Arc::new(Robot::upv_3ups_rpu());
        let built = Catalogue::built();
        let traj = crate::trajectory::builtin("tr2").unwrap();
        let opts = HoleOptions::of(&robot);
        let cands = Candidates::of(&built);
        let search = |max_bytes: f64| {
            feasible_layouts_within(
                &robot,
                &cands,
                &[],
                &traj,
                &opts,
                &|_, _| {},
                max_bytes,
                None,
            )
            .unwrap()
            .unwrap()
        };
        let (whole, all) = search(MAX_PAIR_BYTES);
        // Room for the other limbs and a few of the largest limb's pairs at a time.
        let per_pair = 1001.0 * 32.0 + 11.0 * 64.0;
        let others: usize = whole.limbs.iter().map(|l| l.survivors).sum::<usize>()
            - whole.limbs.iter().map(|l| l.survivors).max().unwrap();
        let largest = whole.limbs.iter().map(|l| l.survivors).max().unwrap();
        assert!(largest > 20, "{largest}: several chunks of 5");
        let (chunked, all_chunked) = search((others as f64 + 5.0) * per_pair);
        assert!(whole.feasible > 1000, "{}", whole.feasible);
        assert_eq!(all, all_chunked);
        assert_eq!(whole.best, chunked.best);
        assert_eq!(whole.ranking, chunked.ranking);
        assert_eq!(whole.coupled, chunked.coupled);
        // Too little room even for the other limbs: refused with the reason.
        let e = feasible_layouts_within(
            &robot,
            &cands,
            &[],
            &traj,
            &opts,
            &|_, _| {},
            others as f64 * per_pair,
            None,
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("more than the hole search's limit"),
            "{e}"
        );
        // The layout budget counts what the coupled stage examines.
        let n = whole.coupled.layouts as f64;
        let bounded = |max| feasible_layouts_bounded(&robot, &cands, &[], &traj, &opts, max);
        assert!(bounded(n - 1.0).unwrap().is_none());
        assert_eq!(bounded(n).unwrap().unwrap().1, all);
    }

    #[test]
    fn pairs_are_counted_as_they_are_listed() {
        let grid = crate::holes::default_grid();
        let built = Catalogue::built();
        for new_holes in [None, Some(0), Some(1), Some(2)] {
            let mut cands = Candidates::of(&built)
                .with_new(1, &grid.holes[1][..40])
                .with_new(5, &grid.holes[5][..30])
                .with_new(3, &grid.holes[3][..5]);
            cands.new_holes = new_holes;
            for li in 0..4 {
                assert_eq!(
                    candidate_pair_count(li, &cands),
                    limb_jobs(li, &cands).1.pairs
                );
            }
        }
    }

    #[test]
    fn layouts_to_examine_counts_by_new_holes() {
        // Limb jobs (base, mobile, new): two limbs with one new pair each, two plain limbs.
        let a = vec![(0, 0, 0), (1, 0, 1)];
        let b = vec![(0, 0, 0), (0, 1, 1), (1, 1, 2)];
        let c = vec![(0, 0, 0)];
        let survivors = [a.clone(), b.clone(), c.clone(), c.clone()];
        assert_eq!(layouts_to_examine(&survivors, None), 6.0);
        // Exactly one new hole: (new a, plain b) or (plain a, one-new b).
        assert_eq!(layouts_to_examine(&survivors, Some(1)), 2.0);
        // Two: (new a, one-new b) or (plain a, two-new b); three: (new a, two-new b).
        assert_eq!(layouts_to_examine(&survivors, Some(2)), 2.0);
        assert_eq!(layouts_to_examine(&survivors, Some(3)), 1.0);
        assert_eq!(layouts_to_examine(&survivors, Some(4)), 0.0);
        assert_eq!(layouts_to_examine(&survivors, Some(0)), 1.0);
    }
}
