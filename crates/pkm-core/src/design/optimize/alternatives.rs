//! How sure an answer is, and the distinct layouts near it.

use super::multistart::{distance_in_box, Tracked};
use super::outcome::{Alternative, Confidence};
use super::settings::AlternativeSettings;
use crate::check::CheckReport;
use crate::design::problem::DesignProblem;
use crate::design::solver::LocalResult;
use crate::design::space::DesignSpace;
use crate::error::Result;
use crate::robot::Geometry;

pub(super) fn confidence_of(
    space: &DesignSpace,
    answers: &[Tracked],
    best: &[f64],
    best_obj: f64,
) -> Confidence {
    let feasible: Vec<&LocalResult> = answers
        .iter()
        .map(|r| &r.1)
        .filter(|r| r.feasible)
        .collect();
    let mut distinct: Vec<&[f64]> = Vec::new();
    for r in &feasible {
        if distinct
            .iter()
            .all(|d| distance_in_box(space, d, &r.x) > 0.01)
        {
            distinct.push(&r.x);
        }
    }
    let reached_best = feasible
        .iter()
        .filter(|r| r.values.objective_n2 <= best_obj + 1e-3 * best_obj.abs())
        .count();
    let active_bounds = space
        .names()
        .iter()
        .zip(best)
        .zip(space.bounds())
        .filter_map(|((name, v), (lo, hi))| {
            let tol = 1e-6 * (hi - lo).max(1e-9);
            if (v - lo).abs() <= tol {
                Some(format!("{name} at its lower bound {lo}"))
            } else if (hi - v).abs() <= tol {
                Some(format!("{name} at its upper bound {hi}"))
            } else {
                None
            }
        })
        .collect();
    Confidence {
        local_answers: feasible.len(),
        distinct_optima: distinct.len(),
        reached_best,
        active_bounds,
    }
}

/// Lengths (mm) and angles (deg) of the largest difference between two layouts.
pub(super) fn differs_by(a: &Geometry, b: &Geometry) -> [f64; 2] {
    let (a, b) = (a.to_array(), b.to_array());
    let mut out = [0.0f64; 2];
    for i in 0..11 {
        let d = (a[i] - b[i]).abs();
        if matches!(i, 4 | 5 | 9 | 10) {
            out[1] = out[1].max(d.to_degrees());
        } else {
            out[0] = out[0].max(d * 1e3);
        }
    }
    out
}

/// Up to `settings.count` layouts within `settings.within_percent` of the best, each apart
/// from the best and from one another by more than `settings.apart` (mm, deg), each
/// passing the dense check.
pub(super) fn alternatives_of(
    problem: &DesignProblem,
    answers: &[Tracked],
    best: &[f64],
    best_obj: f64,
    settings: &AlternativeSettings,
    dense_check: &dyn Fn(&[f64]) -> Result<CheckReport>,
) -> Result<Vec<Alternative>> {
    let space = problem.space();
    let best_g = space.geometry(best)?;
    let apart = |a: &Geometry, b: &Geometry| {
        let d = differs_by(a, b);
        d[0] > settings.apart[0] || d[1] > settings.apart[1]
    };
    let mut order: Vec<&LocalResult> = answers
        .iter()
        .map(|r| &r.1)
        .filter(|r| {
            r.feasible
                && r.values.objective_n2 <= best_obj * (1.0 + settings.within_percent / 100.0)
        })
        .collect();
    order.sort_by(|a, b| a.values.objective_n2.total_cmp(&b.values.objective_n2));
    let mut out: Vec<Alternative> = Vec::new();
    for r in order {
        if out.len() == settings.count {
            break;
        }
        let g = space.geometry(&r.x)?;
        if !apart(&g, &best_g) || out.iter().any(|a| !apart(&g, &a.geometry)) {
            continue;
        }
        let report = dense_check(&r.x)?;
        if !report.feasible {
            continue;
        }
        out.push(Alternative {
            geometry: g,
            x: r.x.clone(),
            objective_n2: r.values.objective_n2,
            above_best_percent: 100.0 * (r.values.objective_n2 / best_obj - 1.0),
            differs_by: differs_by(&g, &best_g),
            margins: report.margins,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::problem::ProblemValues;
    use crate::design::solver::SolveStatus;

    fn answer(x: Vec<f64>, objective_n2: f64, feasible: bool) -> Tracked {
        (
            0,
            LocalResult {
                x,
                values: ProblemValues {
                    objective_n2,
                    objective_grad: Vec::new(),
                    constraints: Vec::new(),
                    constraint_grads: Vec::new(),
                    dets: Vec::new(),
                    forces_defined: true,
                },
                feasible,
                evaluations: 1,
                status: SolveStatus::Converged,
            },
        )
    }

    #[test]
    fn layouts_differ_by_their_largest_length_in_mm_and_angle_in_degrees() {
        let (a, b) = (
            Geometry::preset("cf0").unwrap(),
            Geometry::preset("cf1").unwrap(),
        );
        let (x, y) = (a.to_array(), b.to_array());
        let mut mm: f64 = 0.0;
        let mut deg: f64 = 0.0;
        for i in 0..11 {
            // Geometry's order: lengths, then βF1/βF2 at 4-5, lengths, βM1/βM2 at 9-10.
            if [4, 5, 9, 10].contains(&i) {
                deg = deg.max((x[i] - y[i]).abs().to_degrees());
            } else {
                mm = mm.max((x[i] - y[i]).abs() * 1e3);
            }
        }
        assert_eq!(differs_by(&a, &b), [mm, deg]);
        assert!(mm > 0.0 || deg > 0.0, "CF0 and CF1 differ");
        assert_eq!(differs_by(&a, &a), [0.0, 0.0]);
    }

    #[test]
    fn confidence_counts_feasible_distinct_and_best_reaching_answers_and_names_active_bounds() {
        let space = DesignSpace::seven();
        let b = space.bounds();
        let mid: Vec<f64> = b.iter().map(|r| 0.5 * (r.0 + r.1)).collect();
        let mut at_upper = mid.clone();
        at_upper[0] = b[0].1;
        let mut near_mid = mid.clone();
        near_mid[2] += 0.001 * (b[2].1 - b[2].0);
        let answers = vec![
            answer(at_upper.clone(), 100.0, true),
            answer(mid.clone(), 100.05, true),
            answer(near_mid, 100.2, true),
            answer(mid.clone(), 50.0, false),
        ];
        let c = confidence_of(&space, &answers, &at_upper, 100.0);
        assert_eq!(c.local_answers, 3);
        assert_eq!(
            c.distinct_optima, 2,
            "the point 0.1 % away is the same optimum"
        );
        assert_eq!(c.reached_best, 2, "within 0.1 % of the best");
        assert_eq!(c.active_bounds.len(), 1, "{:?}", c.active_bounds);
        assert!(c.active_bounds[0].contains("upper bound"));
        assert!(c.active_bounds[0].starts_with(space.names()[0]));
    }
}
