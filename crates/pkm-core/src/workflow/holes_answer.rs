//! The whole answer of `pkm holes`: the exact search, the dense check of the best layout (its
//! margins), robustness to a build tolerance, and the continuous 11-number optimum beside it.

use crate::certify::{certify, Certificate, CertifyOptions};
use crate::check::{check, check_builds, MarginsAchieved, ToleranceReport};
use crate::design::{
    optimize, DesignSpace, OptimizeOptions, ProblemSettings, VerificationSettings,
};
use crate::error::Result;
use crate::feasibility::{Limits, Profile, Tolerance};
use crate::holes::catalogue::Catalogue;
use crate::holes::search::{
    describe_layout, feasible_layouts, Candidates, CoupledCounts, HoleLayout, HoleOptions,
    LimbPrune,
};
use crate::model::Model;
use crate::robot::{Geometry, Robot};
use crate::trajectory::Trajectory;
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use std::time::Instant;

/// What to add to the search.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AnswerOptions {
    /// The search's set-up.
    pub search: HoleOptions,
    /// A build tolerance every build of the answer must keep.
    pub tolerance: Option<Tolerance>,
    /// Quasi-random builds checked per layout under a tolerance (beyond the nominal one and the
    /// sensitivity corners).
    pub robust_builds: usize,
    /// Under a tolerance: how many of the best nominal layouts are tried, in order.
    pub robust_candidates: usize,
    /// Starts of the continuous 11-number optimization beside the catalogue's best; `None`
    /// skips it.
    pub continuous_starts: Option<usize>,
    /// Accept a layout only with an interval certificate ([`crate::certify`]) over every
    /// instant (and every build within the tolerance): the best layouts that pass are tried in
    /// order, at most `robust_candidates` of them.
    pub certify: bool,
}

impl AnswerOptions {
    /// Defaults: 128 builds, 32 candidates under a tolerance, a 40-start continuous bound.
    pub fn of(robot: &Robot) -> AnswerOptions {
        AnswerOptions {
            search: HoleOptions::of(robot),
            tolerance: None,
            robust_builds: 128,
            robust_candidates: 32,
            continuous_starts: Some(40),
            certify: false,
        }
    }
}

/// The answer (`pkm holes --json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct HolesAnswer {
    /// The catalogue.
    pub catalogue: String,
    /// The exercise.
    pub trajectory: String,
    /// The profile of the limits.
    pub profile: Profile,
    /// The limits kept.
    pub limits: Limits,
    /// The layout of least Σ F² that passes (every build within the tolerance, when one is
    /// given), if any.
    pub best: Option<HoleLayout>,
    /// The next best, in order.
    pub ranking: Vec<HoleLayout>,
    /// Layouts covered by the search.
    pub searched: u64,
    /// Layouts that pass the dense check (nominal builds).
    pub feasible: u64,
    /// The margins the best layout keeps along the exercise (its dense check).
    pub margins: Option<MarginsAchieved>,
    /// The best layout's builds within the tolerance.
    pub tolerance: Option<ToleranceReport>,
    /// Under a tolerance: nominal layouts tried before the answer (or all tried).
    pub robust_tried: usize,
    /// The best layout's interval certificate, when certificates were asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certificate: Option<Certificate>,
    /// With certificates: layouts certified (or refused) before the answer.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub certify_tried: Option<usize>,
    /// Σ F² of the continuous optimum over all 11 numbers within the robot's design bounds (the
    /// paper's (16) on the 3UPS-RPU), under the
    /// same limits (what boring new holes could still gain), when it was computed and found.
    #[serde(rename = "continuous_optimum_N2")]
    pub continuous_optimum_n2: Option<f64>,
    /// Its layout.
    pub continuous_geometry: Option<Geometry>,
    /// Per limb: hole pairs and why they were ruled out.
    pub limbs: Vec<LimbPrune>,
    /// Layouts ruled out by what couples the limbs.
    pub coupled: CoupledCounts,
    /// Why no layout runs the exercise (empty when one does).
    pub reasons: Vec<String>,
    /// Dense samples of the exercise.
    pub samples: usize,
    /// Time of the exact search alone (s).
    pub search_seconds: f64,
    /// Wall-clock time of the whole answer (s).
    pub seconds: f64,
}

impl HolesAnswer {
    /// The tests behind the answer: a layout that passes the dense check, its builds within the
    /// tolerance and its certificate, when those were asked for.
    pub fn acceptance(&self) -> crate::acceptance::Acceptance {
        crate::acceptance::Acceptance {
            nominal: Some(self.best.is_some()),
            builds: self.tolerance.as_ref().map(|t| t.robust),
            certified: self.certificate.as_ref().map(|c| c.certified),
        }
    }
}

/// Answer `pkm holes` for `traj` on `catalogue`.
pub fn answer(
    robot: &Arc<Robot>,
    catalogue: &Catalogue,
    traj: &Trajectory,
    opts: &AnswerOptions,
    on_progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<HolesAnswer> {
    let clock = Instant::now();
    catalogue.validate()?;
    let cands = Candidates::of(catalogue);
    let (found, all) = feasible_layouts(
        robot,
        &cands,
        &catalogue.configurations,
        traj,
        &opts.search,
        on_progress,
    )?;
    let check_opts = opts.search.check_options();
    let samples = opts.search.grid.sample(traj)?;
    let mut reasons = found.reasons();
    let (mut best, mut ranking, mut tolerance, mut robust_tried) =
        (found.best.clone(), found.ranking.clone(), None, 0);
    // Under a tolerance: the layouts that keep every build, with their reports, best first.
    let mut robust: Vec<(HoleLayout, ToleranceReport)> = Vec::new();
    if let Some(tol) = &opts.tolerance {
        // The best layouts in order until enough keep every build.
        for (idx, f) in all.iter().take(opts.robust_candidates) {
            robust_tried += 1;
            let model = Model::new(robot.clone(), catalogue.geometry(idx))?;
            let report = check_builds(
                &model,
                traj,
                &samples,
                &check_opts,
                tol,
                opts.robust_builds,
                1,
            )?;
            if report.robust {
                let layout = describe_layout(&cands, &catalogue.configurations, idx, *f);
                robust.push((layout, report));
                if robust.len() > opts.search.ranking {
                    break;
                }
            }
        }
        match robust.first() {
            Some((b, t)) => {
                best = Some(b.clone());
                tolerance = Some(t.clone());
            }
            None => {
                best = None;
                if !all.is_empty() {
                    reasons.push(format!(
                        "none of the {robust_tried} best layouts that pass keeps every build within \
                         ±{} mm / ±{}°",
                        tol.mm, tol.deg
                    ));
                }
            }
        }
        ranking = robust.iter().skip(1).map(|(l, _)| l.clone()).collect();
    }
    let (mut certificate, mut certify_tried) = (None, None);
    if opts.certify {
        // The layouts accepted so far, in order; each needs its certificate.
        let candidates: Vec<HoleLayout> = if opts.tolerance.is_some() {
            best.iter().chain(ranking.iter()).cloned().collect()
        } else {
            all.iter()
                .take(opts.robust_candidates)
                .map(|(idx, f)| describe_layout(&cands, &catalogue.configurations, idx, *f))
                .collect()
        };
        let mut certify_opts = CertifyOptions::new(check_opts.clone());
        certify_opts.tolerance = opts.tolerance;
        let mut accepted: Vec<(HoleLayout, Certificate)> = Vec::new();
        let mut first_refusal: Option<Certificate> = None;
        let mut tried = 0;
        for layout in candidates {
            if accepted.len() > opts.search.ranking {
                break;
            }
            tried += 1;
            let model = Model::new(robot.clone(), layout.geometry)?;
            let c = certify(&model, traj, &certify_opts)?;
            if c.certified {
                accepted.push((layout, c));
            } else if first_refusal.is_none() {
                first_refusal = Some(c);
            }
        }
        certify_tried = Some(tried);
        let had_best = best.is_some();
        let mut it = accepted.into_iter();
        match it.next() {
            Some((b, c)) => {
                if opts.tolerance.is_some() {
                    // The builds report of the layout accepted, not of one refused before it.
                    tolerance = robust.iter().find(|(l, _)| *l == b).map(|(_, r)| r.clone());
                }
                best = Some(b);
                certificate = Some(c);
            }
            None => {
                best = None;
                tolerance = None;
                if had_best {
                    let why = first_refusal
                        .map(|c| c.summary())
                        .unwrap_or_else(|| "no certificate".into());
                    reasons.push(format!(
                        "none of the {tried} best layouts that pass has a certificate (the best: {why})"
                    ));
                }
            }
        }
        ranking = it.map(|(l, _)| l).collect();
    }
    let margins = match &best {
        Some(b) => {
            let model = Model::new(robot.clone(), b.geometry)?;
            Some(check(&model, traj, &samples, &check_opts)?.0.margins)
        }
        None => None,
    };
    let (mut continuous_optimum_n2, mut continuous_geometry) = (None, None);
    if let Some(starts) = opts.continuous_starts {
        let o = optimize(
            robot,
            traj,
            &DesignSpace::for_robot(11, None, robot)?,
            &OptimizeOptions {
                problem: ProblemSettings {
                    via: opts.search.via,
                    limits: Some(opts.search.limits.clone()),
                    load: opts.search.load,
                    statics: opts.search.statics,
                    tolerance: opts.tolerance,
                    // The continuous bound of the catalogue's Σ F².
                    objective: crate::design::Objective::SumSquares,
                },
                verification: VerificationSettings {
                    ..VerificationSettings::default().on(opts.search.grid)
                },
                ..OptimizeOptions::default()
            }
            .started_from(robot.design_start()?, starts.max(1)),
            &|| {},
        )?;
        if o.usable() {
            continuous_optimum_n2 = Some(o.objective_n2);
            continuous_geometry = Some(o.geometry);
        }
    }
    Ok(HolesAnswer {
        catalogue: catalogue.name.clone(),
        trajectory: found.trajectory,
        profile: found.profile,
        limits: found.limits,
        best,
        ranking,
        searched: found.searched,
        feasible: found.feasible,
        margins,
        tolerance,
        robust_tried,
        certificate,
        certify_tried,
        continuous_optimum_n2,
        continuous_geometry,
        limbs: found.limbs,
        coupled: found.coupled,
        reasons,
        samples: found.samples,
        search_seconds: found.seconds,
        seconds: clock.elapsed().as_secs_f64(),
    })
}
