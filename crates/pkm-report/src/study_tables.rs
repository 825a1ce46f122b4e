//! The study's Tables 2 and 3 (the paper's, with this tool's extra rows) and the notes under
//! them, as data ([`Table`]) and as the Markdown files `pkm study` writes.

use crate::table::{Cell, CellStatus, Table};
use pkm_core::certify::Certificate;
use pkm_core::check::MarginsAchieved;
use pkm_core::design::OptimizeOutcome;
use pkm_core::robot::Geometry;
use pkm_core::workflow::{ExerciseResult, StudyResults};

/// A margins row of Table 3: its label and the cell text of a layout's margins.
type MarginRow = (&'static str, fn(&MarginsAchieved) -> String);

/// A row of Table 3: its label, the value read from a layout, and the display scale.
type TableRow = (&'static str, fn(&Geometry) -> f64, f64);

/// Row labels of the margins in Table 2.
const MARGINS_LABEL_7V: &str =
    "margins 7v (stroke mm, joint-angle margin °, min OTS °, min abs det)";
const MARGINS_LABEL_4V: &str = "margins 4v";
const MARGINS_LABEL_BUILDABLE: &str = "margins buildable";

/// The margins of a usable layout in one cell; marked when the lab controller would flag it.
fn margin_cell(o: &OptimizeOutcome) -> Cell {
    let m = o.margins();
    let mut text = format!(
        "{:.1}, {:.1}, {:.2}, {:.4}",
        m.least_stroke_mm(),
        m.least_joint_angle_deg(),
        m.min_ots_deg,
        m.min_abs_det
    );
    if m.lab_flagged() {
        text.push_str(" (lab: near singular)");
        Cell::new(text, CellStatus::Fallback)
    } else {
        Cell::new(text, CellStatus::Feasible)
    }
}

/// The mark of an interval-certified layout in the tables.
pub const CERTIFIED_MARK: &str = "✓";

fn certified_mark(c: Option<&Certificate>) -> &'static str {
    match c {
        Some(c) if c.certified => " ✓",
        _ => "",
    }
}

fn objective_cell(o: &OptimizeOutcome) -> Cell {
    if o.usable() {
        Cell::new(
            format!(
                "{:.3e}{}",
                o.objective_n2,
                certified_mark(o.certificate.as_ref())
            ),
            CellStatus::Feasible,
        )
    } else {
        Cell::new("infeasible", CellStatus::Infeasible)
    }
}

fn header(results: &StudyResults) -> Vec<Cell> {
    results
        .exercises
        .iter()
        .map(|(n, _)| Cell::new(n.clone(), CellStatus::Plain))
        .collect()
}

/// Table 2: objective (N²) per exercise, 7 and 4 variables.
pub fn table2(results: &StudyResults) -> Table {
    let row = |label: String, f: &dyn Fn(&ExerciseResult) -> Option<&OptimizeOutcome>| {
        let cells = results
            .exercises
            .iter()
            .map(|(_, e)| f(e).map_or(Cell::new("-", CellStatus::Plain), objective_cell))
            .collect();
        (label, cells)
    };
    let mut rows = vec![row("F 7v".into(), &|e| Some(&e.seven))];
    if results.exercises.iter().any(|(_, e)| e.eleven.is_some()) {
        rows.push(row("F 11v (every anchor free)".into(), &|e| {
            e.eleven.as_ref()
        }));
    }
    let m = &results.median_mobile;
    rows.push(row(
        format!(
            "F 4v (median Rm = {:.0} mm, βMD = {:.0}°, βMI = {:.0}°)",
            m.rm_m * 1e3,
            m.beta_md_deg,
            m.beta_mi_deg
        ),
        &|e| Some(&e.four),
    ));
    if let Some(o) = &results.optimized_mobile {
        rows.push(row(
            format!(
                "F 4v (optimized Rm = {:.0} mm, βMD = {:.0}°, βMI = {:.0}°)",
                o.rm_m * 1e3,
                o.beta_md_deg,
                o.beta_mi_deg
            ),
            &|e| e.four_optimized.as_ref(),
        ));
    }
    if let Some(rule) = &results.settings.buildable {
        rows.push((
            format!(
                "F buildable ({}, ±{} mm / ±{}° builds, 7v)",
                rule.profile, rule.tolerance.mm, rule.tolerance.deg
            ),
            results
                .exercises
                .iter()
                .map(|(_, e)| match (&e.buildable, e.robustness_cost_percent()) {
                    (Some(b), Some(cost)) if b.usable() => Cell::new(
                        format!(
                            "{:.3e} ({cost:+.1} %){}",
                            b.objective_n2,
                            certified_mark(b.certificate.as_ref())
                        ),
                        CellStatus::Feasible,
                    ),
                    (Some(b), None) if b.usable() => Cell::new(
                        format!(
                            "{:.3e}{}",
                            b.objective_n2,
                            certified_mark(b.certificate.as_ref())
                        ),
                        CellStatus::Feasible,
                    ),
                    _ => Cell::new("none", CellStatus::Infeasible),
                })
                .collect(),
        ));
    }
    if let Some(name) = &results.settings.catalogue {
        rows.push((
            format!("F on bored holes (catalogue {name}, exact best)"),
            results
                .exercises
                .iter()
                .map(|(_, e)| {
                    let best = e.catalogue.as_ref().and_then(|c| c.best.as_ref());
                    let cert = e.catalogue_certificate.as_ref();
                    let refuted = e.catalogue_builds.as_ref().filter(|b| !b.robust);
                    match best {
                        Some(b) if refuted.is_some() => Cell::new(
                            format!(
                                "{:.3e} (not robust: {} of {} sampled builds fail)",
                                b.objective_n2,
                                refuted.map_or(0, |r| r.builds_checked - r.builds_feasible),
                                refuted.map_or(0, |r| r.builds_checked)
                            ),
                            CellStatus::Infeasible,
                        ),
                        Some(b) if cert.is_none_or(|c| c.certified) => Cell::new(
                            match &b.configuration {
                                Some(cf) => format!(
                                    "{:.3e} ({}){}",
                                    b.objective_n2,
                                    cf.to_uppercase(),
                                    certified_mark(cert)
                                ),
                                None => format!(
                                    "{:.3e} (holes of several CFs: see its section){}",
                                    b.objective_n2,
                                    certified_mark(cert)
                                ),
                            },
                            CellStatus::Feasible,
                        ),
                        Some(b) => Cell::new(
                            format!("{:.3e} (not certified)", b.objective_n2),
                            CellStatus::Infeasible,
                        ),
                        None => Cell::new("none", CellStatus::Infeasible),
                    }
                })
                .collect(),
        ));
    }
    let margin_row = |label: &str, f: &dyn Fn(&ExerciseResult) -> Option<&OptimizeOutcome>| {
        let cells = results
            .exercises
            .iter()
            .map(|(_, e)| match f(e) {
                Some(o) if o.usable() => margin_cell(o),
                _ => Cell::new("-", CellStatus::Plain),
            })
            .collect();
        (label.to_string(), cells)
    };
    rows.push(margin_row(MARGINS_LABEL_7V, &|e| Some(&e.seven)));
    rows.push(margin_row(MARGINS_LABEL_4V, &|e| Some(&e.four)));
    if results.settings.buildable.is_some() {
        rows.push(margin_row(MARGINS_LABEL_BUILDABLE, &|e| {
            e.buildable.as_ref()
        }));
    }
    let profile = results
        .settings
        .options
        .problem
        .limits
        .as_ref()
        .map_or(pkm_core::feasibility::Profile::Paper, |l| l.profile);
    Table {
        title: format!(
            "Table 2: objective Σ F² (N²) over the via points, {profile} profile{}",
            if results.settings.buildable.is_some() {
                " (the buildable row: its own)"
            } else {
                ""
            }
        ),
        header: header(results),
        rows,
        notes: notes(results),
    }
}

/// Why an exercise lacks a layout, one line each.
pub fn notes(results: &StudyResults) -> Vec<String> {
    let mut notes = Vec::new();
    if results.settings.options.verification.certify {
        notes.push(format!(
            "{CERTIFIED_MARK}: interval-certified over every instant of the \
             exercise under the profile its row states (the table's, or the buildable row's own), \
             the buildable row over every build within its tolerance too; a layout without its \
             certificate is not accepted."
        ));
    }
    for (name, e) in &results.exercises {
        let seven_ok = e.seven.usable();
        if !seven_ok {
            let why = e
                .seven
                .binding()
                .map(|w| format!(" ({w})"))
                .unwrap_or_default();
            notes.push(format!(
                "{name}: no feasible 7-variable layout was found{why}."
            ));
        }
        for (label, o) in [
            ("median", Some(&e.four)),
            ("optimized", e.four_optimized.as_ref()),
        ] {
            let Some(o) = o else { continue };
            if o.usable() {
                continue;
            }
            let fallback = if seven_ok {
                "; its 7-variable layout is the fallback"
            } else {
                ""
            };
            let why = o
                .violations
                .first()
                .map(|v| format!(" (best attempt: {} at t = {:.2} s)", v.constraint, v.t))
                .unwrap_or_default();
            notes.push(format!(
                "{name}: no feasible 4-variable layout with the {label} mobile platform{why}{fallback}."
            ));
        }
        if let Some(b) = &e.buildable {
            if let Some(why) = b.binding() {
                notes.push(format!("{name}: no buildable layout: {why}."));
            }
        }
        for (label, o) in [("7-variable", &e.seven), ("4-variable", &e.four)] {
            if o.usable() && o.margins().lab_flagged() {
                notes.push(format!(
                    "{name}: the {label} layout is near singular by the lab controller's criterion (min OTS {:.2}°, min |det Φx| {:.4}).",
                    o.margins().min_ots_deg, o.margins().min_abs_det
                ));
            }
        }
    }
    notes
}

/// Table 3 (and 3b with an optimized platform): the 4-variable layouts (mm, deg); an exercise
/// without one shows its 7-variable fallback, marked.
pub fn table3(results: &StudyResults) -> Vec<Table> {
    let one = |title: &str, pick: &dyn Fn(&ExerciseResult) -> Option<&OptimizeOutcome>| {
        let chosen: Vec<Option<(&OptimizeOutcome, bool)>> = results
            .exercises
            .iter()
            .map(|(_, e)| {
                pick(e).and_then(|o| {
                    if o.usable() {
                        Some((o, false))
                    } else if e.seven.usable() {
                        Some((&e.seven, true))
                    } else {
                        None
                    }
                })
            })
            .collect();
        let header = results
            .exercises
            .iter()
            .zip(&chosen)
            .map(|((n, _), c)| match c {
                Some((_, true)) => Cell::new(format!("{n} (7v fallback)"), CellStatus::Fallback),
                _ => Cell::new(n.clone(), CellStatus::Plain),
            })
            .collect();
        let deg = 180.0 / std::f64::consts::PI;
        let rows: [TableRow; 7] = [
            ("ds (mm)", |g| g.strut_offset, 1e3),
            ("R (mm)", |g| g.base_radius[0], 1e3),
            ("Rm (mm)", |g| g.platform_radius[0], 1e3),
            ("βFD (°)", |g| g.beta2, deg),
            ("βFI (°)", |g| g.beta3, deg),
            ("βMD (°)", |g| g.alpha2, deg),
            ("βMI (°)", |g| g.alpha3, deg),
        ];
        let mut rows: Vec<(String, Vec<Cell>)> = rows
            .iter()
            .map(|(label, value, scale)| {
                let cells = chosen
                    .iter()
                    .map(|c| match c {
                        Some((o, fallback)) if o.geometry.to_design7().is_some() => Cell::new(
                            format!("{:.0}", value(&o.geometry) * scale),
                            if *fallback {
                                CellStatus::Fallback
                            } else {
                                CellStatus::Feasible
                            },
                        ),
                        Some(_) => Cell::new("n/a (11 numbers)", CellStatus::Plain),
                        None => Cell::new("none", CellStatus::Infeasible),
                    })
                    .collect();
                (label.to_string(), cells)
            })
            .collect();
        let margin: [MarginRow; 5] = [
            ("stroke margin (mm)", |m| {
                format!("{:.1}", m.least_stroke_mm())
            }),
            ("joint-angle margin (°)", |m| {
                format!("{:.1}", m.least_joint_angle_deg())
            }),
            ("min OTS (°)", |m| format!("{:.2}", m.min_ots_deg)),
            ("min abs det Φx", |m| format!("{:.4}", m.min_abs_det)),
            ("lab controller", |m| {
                if m.lab_flagged() {
                    "near singular".into()
                } else {
                    "ok".into()
                }
            }),
        ];
        for (label, f) in margin {
            let cells = chosen
                .iter()
                .map(|c| match c {
                    Some((o, _)) => Cell::new(
                        f(o.margins()),
                        if o.margins().lab_flagged() {
                            CellStatus::Fallback
                        } else {
                            CellStatus::Plain
                        },
                    ),
                    None => Cell::new("-", CellStatus::Plain),
                })
                .collect();
            rows.push((label.to_string(), cells));
        }
        Table {
            title: title.to_string(),
            header,
            rows,
            notes: Vec::new(),
        }
    };
    let mut tables = vec![one(
        "Table 3: 4-variable layouts, median mobile platform",
        &|e| Some(&e.four),
    )];
    if results.optimized_mobile.is_some() {
        tables.push(one(
            "Table 3b: 4-variable layouts, optimized mobile platform",
            &|e| e.four_optimized.as_ref(),
        ));
    }
    if let Some(last) = tables.last_mut() {
        last.notes = notes(results);
    }
    tables
}

/// `table2.md` as written.
pub fn table2_markdown(results: &StudyResults) -> String {
    table2(results).to_markdown()
}

/// `table3.md` as written.
pub fn table3_markdown(results: &StudyResults) -> String {
    table3(results)
        .iter()
        .map(Table::to_markdown)
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests {
    use super::*;
    use pkm_core::robot::Robot;
    use pkm_core::workflow::{run_study, MobileRule, StudySetup};

    #[test]
    fn tables_2_and_3_of_a_small_study() {
        let text = "exercises = [\"tr1\", \"tr3\"]\nstarts = 8\n";
        let setup = StudySetup::new(Some((text, "small.toml")), MobileRule::Median).unwrap();
        let r = run_study(&Robot::upv_3ups_rpu(), &setup, &|_| {}).unwrap();
        assert!(r.every_exercise_served());
        let md = table2_markdown(&r);
        assert!(
            md.starts_with("# Table 2") && md.contains("| F 7v |"),
            "{md}"
        );
        // One column per exercise, and each served exercise's objective in its row.
        let t2 = table2(&r);
        assert_eq!(t2.header.len(), 2);
        let f7 = &t2.rows.iter().find(|(l, _)| l == "F 7v").unwrap().1;
        for (k, (_, e)) in r.exercises.iter().enumerate() {
            assert!(
                f7[k]
                    .text
                    .starts_with(&format!("{:.3e}", e.seven.objective_n2)),
                "{}",
                f7[k].text
            );
            assert_eq!(f7[k].status, CellStatus::Feasible);
        }
        let t3 = table3(&r);
        // 7 layout rows, then 5 margin rows.
        assert_eq!(t3[0].rows.len(), 12);
        assert!(t3[0].rows[..7]
            .iter()
            .all(|(_, cells)| cells.iter().all(|c| c.status == CellStatus::Feasible)));
        // The certified mark and its note.
        assert!(f7.iter().all(|c| c.text.ends_with(CERTIFIED_MARK)));
        assert!(notes(&r).iter().any(|n| n.starts_with(CERTIFIED_MARK)));
        assert_eq!(table3_markdown(&r).matches("# Table 3").count(), t3.len());
    }
}
