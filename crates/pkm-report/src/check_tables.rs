//! A check as people read it on a page: one verdict line per layout, the margins per limb, the
//! crossings and violations with their times, and layouts (alternatives, the buildable one)
//! with their 11 numbers ready to copy.

use crate::table::{Cell, CellStatus, Table};
use pkm_core::check::{CheckReport, MarginsAchieved};
use pkm_core::design::Alternative;
use pkm_core::robot::Geometry;

/// Stretches of one kind listed at most, the rest counted.
const MAX_ROWS_PER_KIND: usize = 8;

fn plain(s: impl Into<String>) -> Cell {
    Cell::new(s, CellStatus::Plain)
}

fn value(v: f64, digits: usize, bad: bool) -> Cell {
    Cell::new(
        format!("{v:.digits$}"),
        if bad {
            CellStatus::Infeasible
        } else {
            CellStatus::Plain
        },
    )
}

/// The layout's 11 numbers as `--geometry-values` takes them (m, rad).
pub fn geometry_values(g: &Geometry) -> String {
    g.to_array()
        .iter()
        .map(|v| format!("{v:.6}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// One line: the layout, its verdict and the first reason (or its tightest margins).
pub fn verdict_line(label: &str, r: &CheckReport) -> String {
    if r.feasible {
        let near = if r.near_singular.is_empty() {
            String::new()
        } else {
            format!(
                "; near singular from t = {:.2} s ({} stretch{})",
                r.near_singular[0].t_start,
                r.near_singular.len(),
                if r.near_singular.len() == 1 { "" } else { "es" }
            )
        };
        return format!(
            "{label}: FEASIBLE ({} profile): stroke margin {:.1} mm, {:.1}° of joint angle left, OTS ≥ {:.2}°, |det Φx| ≥ {:.4}{near}",
            r.profile,
            r.margins.least_stroke_mm(),
            r.margins.least_joint_angle_deg(),
            r.margins.min_ots_deg,
            r.margins.min_abs_det
        );
    }
    let first = if let Some(c) = r.crossings.first() {
        format!("Type-II crossing at t = {:.3} s", c.t)
    } else if let Some(v) = r.stroke_violations.first() {
        format!(
            "limb {} leaves its stroke from t = {:.2} s (by up to {:.1} mm)",
            v.limb, v.first_t, v.worst_excess_mm
        )
    } else if let Some(v) = r.angle_violations.first() {
        format!(
            "limb {}'s joint angle exceeds {:.0}° from t = {:.2} s",
            v.limb, v.limit_deg, v.first_t
        )
    } else if let Some(v) = r.limit_violations.first() {
        format!("{} from t = {:.2} s", v.constraint, v.first_t)
    } else if let Some(n) = r.near_singular.first() {
        format!("near singular from t = {:.2} s", n.t_start)
    } else {
        String::new()
    };
    let kinds: Vec<&str> = r.difficulties.iter().map(|d| d.as_str()).collect();
    format!(
        "{label}: INFEASIBLE ({}; {} profile): {first}",
        kinds.join(", "),
        r.profile
    )
}

/// The margins per limb: stroke, joint angle, force and capacity headroom; `profile` is the one
/// the margins were judged under, and `capacity_is_limit` whether it holds the forces to the
/// capacity (the lab's) or the headroom is shown only (the paper's).
pub fn margins_table(
    label: &str,
    m: &MarginsAchieved,
    profile: pkm_core::feasibility::Profile,
    capacity_is_limit: bool,
) -> Table {
    let mut header = vec![
        plain("stroke margin (mm)"),
        plain("max joint angle (°)"),
        plain("joint angle left (°)"),
        plain("max |F| (N)"),
    ];
    if m.force_headroom_n.is_some() {
        header.push(plain(if capacity_is_limit {
            "capacity headroom (N)"
        } else {
            "capacity headroom (N, not a limit)"
        }));
    }
    let rows = (0..4)
        .map(|i| {
            let mut cells = vec![
                value(m.stroke_mm[i], 1, m.stroke_mm[i] < 0.0),
                value(m.max_joint_angle_deg[i], 1, false),
                value(
                    m.joint_angle_margin_deg[i],
                    1,
                    m.joint_angle_margin_deg[i] < 0.0,
                ),
                value(m.limb_max_abs_force_n[i], 1, false),
            ];
            if let Some(h) = m.force_headroom_n {
                cells.push(value(h[i], 1, h[i] < 0.0));
            }
            (format!("limb {}", i + 1), cells)
        })
        .collect();
    let mut notes = vec![format!(
        "{profile} profile; smallest OTS angle {:.3}°, smallest |det Φx| {:.6}",
        m.min_ots_deg, m.min_abs_det
    )];
    if m.force_headroom_n
        .is_some_and(|h| h.iter().any(|x| *x < 0.0))
        && !capacity_is_limit
    {
        notes.push(format!(
            "a negative capacity headroom is beyond the actuator's capacity: the {profile} profile \
             does not hold the forces to it (the lab profile does), so the verdict above stands \
             under the {profile} profile only"
        ));
    }
    Table {
        title: format!("margins on {label}"),
        header,
        rows,
        notes,
    }
}

/// The crossings, near-singular stretches and violations with their times; `None` when there
/// are none.
pub fn events_table(label: &str, r: &CheckReport) -> Option<Table> {
    let mut rows: Vec<(String, Vec<Cell>)> = Vec::new();
    let mut counted = Vec::new();
    let bad = |s: String| Cell::new(s, CellStatus::Infeasible);
    let mut kind = |name: &str, items: Vec<(String, f64, f64, String)>, hard: bool| {
        let n = items.len();
        for (limb, from, to, worst) in items.into_iter().take(MAX_ROWS_PER_KIND) {
            let worst = if hard { bad(worst) } else { plain(worst) };
            rows.push((
                name.to_string(),
                vec![
                    plain(limb),
                    plain(format!("{from:.3}")),
                    plain(format!("{to:.3}")),
                    worst,
                ],
            ));
        }
        if n > MAX_ROWS_PER_KIND {
            counted.push(format!("{} more {name} rows", n - MAX_ROWS_PER_KIND));
        }
    };
    kind(
        "Type-II crossing",
        r.crossings
            .iter()
            .map(|c| {
                (
                    format!("{} and {}", c.ots_pair[0], c.ots_pair[1]),
                    c.t,
                    c.t,
                    "det Φx changes sign".to_string(),
                )
            })
            .collect(),
        true,
    );
    kind(
        "stroke",
        r.stroke_violations
            .iter()
            .map(|v| {
                (
                    v.limb.to_string(),
                    v.first_t,
                    v.last_t,
                    format!("{:.1} mm out at {:.2} s", v.worst_excess_mm, v.worst_t),
                )
            })
            .collect(),
        true,
    );
    kind(
        "joint angle",
        r.angle_violations
            .iter()
            .map(|v| {
                (
                    v.limb.to_string(),
                    v.first_t,
                    v.last_t,
                    format!(
                        "{:.2}° (limit {:.0}°) at {:.2} s",
                        v.worst_angle_deg, v.limit_deg, v.worst_t
                    ),
                )
            })
            .collect(),
        true,
    );
    kind(
        "limit",
        r.limit_violations
            .iter()
            .map(|v| {
                (
                    v.constraint.to_string(),
                    v.first_t,
                    v.last_t,
                    format!(
                        "{} (limit {}) at {:.2} s",
                        crate::text::readable(v.worst),
                        crate::text::readable(v.limit),
                        v.worst_t
                    ),
                )
            })
            .collect(),
        true,
    );
    kind(
        "near singular",
        r.near_singular
            .iter()
            .map(|n| {
                (
                    format!("{} and {}", n.ots_pair[0], n.ots_pair[1]),
                    n.t_start,
                    n.t_end,
                    format!("OTS {:.3}°, |det| {:.6}", n.min_ots_deg, n.min_abs_det),
                )
            })
            .collect(),
        !r.feasible && r.difficulties.iter().any(|d| d.as_str() == "near_singular"),
    );
    if rows.is_empty() {
        return None;
    }
    Some(Table {
        title: format!("crossings and violations on {label}"),
        header: vec![
            plain("limbs"),
            plain("from (s)"),
            plain("to (s)"),
            plain("worst"),
        ],
        rows,
        notes: counted,
    })
}

/// Layouts near the best one, each with its 11 numbers to copy.
pub fn alternatives_table(alternatives: &[Alternative], within_percent: f64) -> Table {
    Table {
        title: format!(
            "alternatives to the 7-variable layout (within {within_percent} % of its Σ F²)"
        ),
        header: vec![
            plain("Σ F² (N²)"),
            plain("above best"),
            plain("differs by"),
            plain("stroke margin (mm)"),
            plain("OTS ≥ (°)"),
            plain("--geometry-values"),
        ],
        rows: alternatives
            .iter()
            .enumerate()
            .map(|(k, a)| {
                (
                    format!("#{}", k + 1),
                    vec![
                        plain(format!("{:.4e}", a.objective_n2)),
                        plain(format!("+{:.2} %", a.above_best_percent)),
                        plain(format!(
                            "{:.0} mm / {:.0}°",
                            a.differs_by[0], a.differs_by[1]
                        )),
                        plain(format!("{:.1}", a.margins.least_stroke_mm())),
                        plain(format!("{:.2}", a.margins.min_ots_deg)),
                        Cell::new(geometry_values(&a.geometry), CellStatus::Copy),
                    ],
                )
            })
            .collect(),
        notes: Vec::new(),
    }
}

/// The hole of each anchor of a layout on a catalogue's holes: what a technician mounts, with the
/// hole configurations each hole belongs to.
pub fn hole_layout_table(layout: &pkm_core::holes::HoleLayout, catalogue: &str) -> Table {
    let header = [
        "hole",
        "radius or ds (mm)",
        "angle (°)",
        "x (mm)",
        "y (mm)",
        "a hole of",
    ]
    .into_iter()
    .map(plain)
    .collect();
    let rows = pkm_core::holes::SLOTS
        .iter()
        .filter_map(|slot| {
            let h = layout.holes.get(&slot.key())?;
            let text = |t: String| Cell::new(t, CellStatus::Plain);
            Some((
                slot.key(),
                vec![
                    text(if h.new {
                        "new".into()
                    } else {
                        h.hole.to_string()
                    }),
                    text(format!("{:.1}", h.radius_m * 1e3)),
                    text(h.angle_deg.map_or("-".into(), |a| format!("{a:.1}"))),
                    text(format!("{:.1}", h.x_mm)),
                    text(format!("{:.1}", h.y_mm)),
                    text(if h.new {
                        "to bore".into()
                    } else if h.configurations.is_empty() {
                        "the catalogue".into()
                    } else {
                        h.configurations
                            .iter()
                            .map(|c| c.to_uppercase())
                            .collect::<Vec<_>>()
                            .join(", ")
                    }),
                ],
            ))
        })
        .collect();
    Table {
        title: format!(
            "holes of the layout on the bored holes (catalogue {catalogue}{})",
            layout
                .configuration
                .as_ref()
                .map_or(String::new(), |c| format!(": {}", c.to_uppercase()))
        ),
        header,
        rows,
        notes: vec![
            "base.limbN / mobile.limbN: limb N's anchor on the base or the mobile platform; hole: \
             its number among that anchor's holes"
                .into(),
        ],
    }
}
