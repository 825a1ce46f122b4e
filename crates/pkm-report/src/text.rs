//! Answers as people read them at a terminal: the check, the certificate, an optimization and
//! its alternatives, hole tables. The library's answers carry data (and one-line reasons); their long text lives here.

use pkm_core::certify::Certificate;
use pkm_core::check::CheckReport;
use pkm_core::design::{Alternative, Objective, OptimizeOutcome};
use pkm_core::holes::{HoleLayout, Platform, SLOTS};
use pkm_core::kinematics::describe_pose;
use pkm_core::robot::Geometry;
use pkm_core::text::fixed;
use std::fmt::Write;

/// The inertia line of a check: how much of the forces inertia asks, and whether leaving it
/// out was safe.
fn inertia_lines(s: &mut String, i: &pkm_core::check::InertiaSummary) {
    use pkm_core::dynamics::Dynamics;
    let l = i.limb - 1;
    let pct = 100.0 * i.largest_share;
    let _ = writeln!(
        s,
        "inertia: at most {pct:.1} % of a limb's largest {} force (limb {}, {:.2} N at t = {:.2} \
         s); {}",
        match i.dynamics {
            Dynamics::Full => "full-dynamics",
            Dynamics::QuasiStatic => "quasi-static",
        },
        i.limb,
        i.max_abs_inertial_force_n[l],
        i.t_max_abs_inertial_force[l],
        match (i.dynamics, i.quasi_static_valid) {
            (Dynamics::Full, _) => "included (full dynamics)".to_string(),
            (Dynamics::QuasiStatic, true) => format!("quasi-static valid to {pct:.1} %"),
            (Dynamics::QuasiStatic, false) => "left out (quasi-static)".to_string(),
        }
    );
    if !i.point_masses.is_empty() {
        let _ = writeln!(
            s,
            "  (taken as point masses, without inertia data: {})",
            i.point_masses.join(", ")
        );
    }
    if i.dynamics == Dynamics::QuasiStatic && !i.quasi_static_valid {
        let _ = writeln!(
            s,
            "warning: inertia asks {pct:.1} % of limb {}'s largest force, above the {:.0} % \
             the quasi-static model is trusted to: check with --dynamics full",
            i.limb,
            100.0 * i.threshold
        );
    }
}

/// The check as people read it (`pkm check`).
pub fn check_text(r: &CheckReport) -> String {
    let mut s = String::new();
    // The gate's verdict, as the JSON's and the page's: a usable layout the lab's criterion
    // flags near singular is NEAR SINGULAR, not FEASIBLE.
    use pkm_core::request::CheckVerdict;
    let verdict = match CheckVerdict::of(r) {
        CheckVerdict::Feasible => "FEASIBLE".to_string(),
        CheckVerdict::NearSingular => "NEAR SINGULAR (usable; see the stretches below)".to_string(),
        CheckVerdict::NotUsable => "NOT USABLE (a build within the tolerance fails)".to_string(),
        CheckVerdict::Infeasible => {
            let names: Vec<&str> = r.difficulties.iter().map(|d| d.as_str()).collect();
            format!("INFEASIBLE: {}", names.join(", "))
        }
    };
    let _ = writeln!(
        s,
        "{}: {} samples over {:.2} s, profile {}, {}\nverdict: {verdict}",
        r.trajectory,
        r.samples,
        r.duration_s,
        r.profile,
        r.load_text()
    );
    let _ = writeln!(s, "margins: {}", r.margins.summary());
    if let (Some(h), None) = (r.margins.force_headroom_n, r.limits.capacity_n) {
        for (i, v) in h.iter().enumerate().filter(|(_, v)| **v < 0.0) {
            let _ = writeln!(
                s,
                "warning: limb {} exceeds its actuator capacity by {:.1} N, which profile {} \
                 does not hold (the lab profile or a capacity limit does)",
                i + 1,
                -v,
                r.profile
            );
        }
    }
    if let Some(i) = &r.inertia {
        inertia_lines(&mut s, i);
    }
    if r.crossings.is_empty() {
        let _ = writeln!(s, "Type-II crossings: none");
    } else {
        let _ = writeln!(s, "Type-II crossings: {}", r.crossings.len());
        for c in &r.crossings {
            let _ = writeln!(
                s,
                "  t = {:.4} s at {} (limbs {} and {})",
                c.t,
                describe_pose(&c.pose, 4),
                c.ots_pair[0],
                c.ots_pair[1]
            );
        }
    }
    let _ = writeln!(
        s,
        "min |det Φx| = {:.6} at t = {:.2} s (det from {:.6} to {:.6})",
        r.min_abs_det, r.t_min_abs_det, r.det_range[0], r.det_range[1]
    );
    let _ = writeln!(
        s,
        "min OTS angle = {:.3}° at t = {:.2} s (limbs {} and {})",
        r.min_ots_deg, r.t_min_ots, r.ots_pair[0], r.ots_pair[1]
    );
    if r.near_singular.is_empty() {
        let _ = writeln!(
            s,
            "near-singular ({}): never",
            r.limits.lab_criterion.describe()
        );
    } else {
        let _ = writeln!(s, "near-singular ({}):", r.limits.lab_criterion.describe());
        for n in r.near_singular.iter().take(10) {
            let _ = writeln!(
                s,
                "  {:.2} to {:.2} s: min OTS {:.3}° (limbs {} and {}), min |det| {:.6}",
                n.t_start, n.t_end, n.min_ots_deg, n.ots_pair[0], n.ots_pair[1], n.min_abs_det
            );
        }
        if r.near_singular.len() > 10 {
            let _ = writeln!(s, "  ... and {} more stretches", r.near_singular.len() - 10);
        }
    }
    if r.stroke_violations.is_empty() {
        let _ = writeln!(s, "strokes: all limbs within");
    }
    for v in &r.stroke_violations {
        let _ = writeln!(
            s,
            "stroke: limb {} {} ({:.4} m) {} ({} samples), worst {:.1} mm at t = {:.2} s",
            v.limb,
            v.side.describe(),
            v.limit_m,
            describe_intervals(v.first_t, v.last_t, &v.intervals),
            v.samples,
            v.worst_excess_mm,
            v.worst_t
        );
    }
    if r.angle_violations.is_empty() {
        let _ = writeln!(s, "joint angles: all within their limits");
    }
    for v in &r.angle_violations {
        let _ = writeln!(
            s,
            "joint angle: limb {} over {:.0}° {} ({} samples), worst {:.2}° at t = {:.2} s",
            v.limb,
            v.limit_deg,
            describe_intervals(v.first_t, v.last_t, &v.intervals),
            v.samples,
            v.worst_angle_deg,
            v.worst_t
        );
    }
    for v in &r.limit_violations {
        let _ = writeln!(
            s,
            "{}: {} ({} samples), worst {} at t = {:.2} s (limit {})",
            v.constraint,
            describe_intervals(v.first_t, v.last_t, &v.intervals),
            v.samples,
            readable(v.worst),
            v.worst_t,
            readable(v.limit)
        );
    }
    let f = r.max_abs_force_n.map(readable);
    let _ = writeln!(
        s,
        "max |force| (N):  {}, {}, {}, {} at t = {:.2}, {:.2}, {:.2}, {:.2} s",
        f[0],
        f[1],
        f[2],
        f[3],
        r.t_max_abs_force[0],
        r.t_max_abs_force[1],
        r.t_max_abs_force[2],
        r.t_max_abs_force[3]
    );
    let p = r.max_abs_power_w;
    let _ = writeln!(
        s,
        "max |power| (W):  {:.2}, {:.2}, {:.2}, {:.2}",
        p[0], p[1], p[2], p[3]
    );
    if let Some(t) = &r.tolerance {
        let _ = writeln!(s, "{}", t.summary());
    }
    if r.samples_without_forces > 0 {
        let _ = writeln!(
            s,
            "forces undefined at {} exactly singular sample(s)",
            r.samples_without_forces
        );
    }
    s
}

/// The certificate as people read it (`pkm certify`).
pub fn certificate_text(c: &Certificate) -> String {
    let mut s = String::new();
    let over = match &c.tolerance {
        Some(t) => format!(
            "every instant and every build within ±{} mm / ±{}°",
            t.mm, t.deg
        ),
        None => "every instant".to_string(),
    };
    let _ = writeln!(
        s,
        "certify {}: profile {}, {} constraints, over {over}",
        c.trajectory,
        c.profile,
        c.constraints.len()
    );
    match c.verdict() {
        "certified" => {
            let _ = writeln!(s, "verdict: CERTIFIED (every constraint proven)");
        }
        v => {
            let _ = writeln!(
                s,
                "verdict: {} ({} interval{})",
                v.to_uppercase(),
                c.failures.len(),
                if c.failures.len() == 1 { "" } else { "s" }
            );
            for f in &c.failures {
                let _ = writeln!(s, "  {}", f.describe());
            }
        }
    }
    for x in &c.det_crossings {
        let _ = writeln!(
            s,
            "det Φx changes sign ({} to {}) between {:.4} and {:.4} s{}",
            if x.sign_before > 0 { "+" } else { "−" },
            if x.sign_after > 0 { "+" } else { "−" },
            x.t[0],
            x.t[1],
            if x.proven {
                " (proven: opposite signs at both ends)"
            } else {
                " (sampled)"
            }
        );
    }
    if c.budget_exhausted {
        let _ = writeln!(
            s,
            "the box budget ran out: raise --boxes to decide what is left"
        );
    }
    let _ = writeln!(
        s,
        "{}{}; margins on the 10 ms samples: {}",
        match (&c.force_file, &c.load) {
            (Some(f), _) => f.describe(),
            (None, Some(l)) => l.describe(),
            (None, None) => "no load stated".to_string(),
        },
        match c.statics.dynamics {
            pkm_core::dynamics::Dynamics::QuasiStatic => "",
            pkm_core::dynamics::Dynamics::Full => ", full inverse dynamics",
        },
        c.sampled_margins.summary()
    );
    let _ = writeln!(
        s,
        "{} boxes, {:.2} s; det_ref = {:.6} (10 ms samples)",
        c.boxes, c.seconds, c.det_ref
    );
    s
}

/// One line for a person: the alternative's objective, how far it is from the best, its
/// margins, and its 11 numbers as the command line takes them (`--geometry-values`).
pub fn alternative_line(a: &Alternative) -> String {
    let g: Vec<String> = a
        .geometry
        .to_array()
        .iter()
        .map(|v| format!("{v:.6}"))
        .collect();
    format!(
        "Σ F² = {:.4e} N² (+{:.2} %), differs by up to {:.0} mm / {:.0}°; {}; --geometry-values {}",
        a.objective_n2,
        a.above_best_percent,
        a.differs_by[0],
        a.differs_by[1],
        a.margins.summary(),
        g.join(",")
    )
}

/// An optimization's answer as people read it (`pkm optimize`).
pub fn outcome_text(o: &OptimizeOutcome) -> String {
    let mut s = String::new();
    let verdict = match (o.feasible, o.dense_feasible) {
        (true, true) => "feasible layout found (via points and dense grid)",
        (true, false) => "feasible at the via points only: the dense check fails",
        _ => "no feasible layout found",
    };
    let _ = writeln!(s, "{verdict}");
    if o.check.statics.dynamics == pkm_core::dynamics::Dynamics::Full {
        let _ = writeln!(
            s,
            "forces by full inverse dynamics (every body's inertia at the exercise's velocity and \
             acceleration)"
        );
    }
    match o.objective {
        Objective::SumSquares => {}
        Objective::WorstCase => {
            let _ = writeln!(
                s,
                "minimized: the largest actuator force{} over the via points, {:.1} N (smooth maximum)",
                if o.check.margins.worst_case.is_some() {
                    " (worst case over the wrench box)"
                } else {
                    ""
                },
                o.objective_value
            );
        }
        Objective::Headroom => {
            let _ = writeln!(
                s,
                "maximized: the smallest capacity headroom over the via points, {:.1} N (smooth minimum)",
                -o.objective_value
            );
        }
    }
    let _ = writeln!(
        s,
        "objective Σ F² = {:.4e} N² over the via points; {} starts (best from start {}, {}), {} evaluations, {:.2} s, solver {}",
        o.objective_n2,
        o.starts,
        o.start_index,
        serde_json::to_value(o.status).ok().and_then(|v| v.as_str().map(String::from)).unwrap_or_default(),
        o.evaluations,
        o.seconds,
        o.solver.as_str()
    );
    match &o.design {
        Some(d) => {
            let _ = writeln!(
                s,
                "layout: R = {:.1} mm, Rm = {:.1} mm, ds = {:.1} mm, βFD = {:.1}°, βFI = {:.1}°, βMD = {:.1}°, βMI = {:.1}°",
                d.r * 1e3,
                d.rm * 1e3,
                d.ds * 1e3,
                d.beta_fd.to_degrees(),
                d.beta_fi.to_degrees(),
                d.beta_md.to_degrees(),
                d.beta_mi.to_degrees()
            );
        }
        None => {
            let a = o.geometry.to_array();
            let _ = writeln!(
                s,
                "layout: R1..R4 = {:.1}, {:.1}, {:.1}, {:.1} mm, β2 = {:.1}°, β3 = {:.1}°, r1..r3 = {:.1}, {:.1}, {:.1} mm, α2 = {:.1}°, α3 = {:.1}°",
                a[0] * 1e3, a[1] * 1e3, a[2] * 1e3, a[3] * 1e3,
                a[4].to_degrees(), a[5].to_degrees(),
                a[6] * 1e3, a[7] * 1e3, a[8] * 1e3,
                a[9].to_degrees(), a[10].to_degrees()
            );
        }
    }
    let g: Vec<String> = o
        .geometry
        .to_array()
        .iter()
        .map(|v| format!("{v:.6}"))
        .collect();
    let _ = writeln!(s, "--geometry-values {}", g.join(","));
    let c = &o.confidence;
    let _ = writeln!(
        s,
        "confidence: {} local answers, {} distinct, {} reached the best{}",
        c.local_answers,
        c.distinct_optima,
        c.reached_best,
        if c.active_bounds.is_empty() {
            String::new()
        } else {
            format!("; at a bound: {}", c.active_bounds.join(", "))
        }
    );
    if let Some(sp) = &o.seeds {
        let objs: Vec<String> = sp
            .objectives_n2
            .iter()
            .map(|v| format!("{v:.4e}"))
            .collect();
        let _ = writeln!(
            s,
            "seeds {:?}: Σ F² = {} N², spread {:.2} %",
            sp.seeds,
            objs.join(", "),
            sp.spread_percent
        );
    }
    for a in &o.alternatives {
        let _ = writeln!(s, "alternative: {}", alternative_line(a));
    }
    if o.dense_rounds > 0 {
        let _ = writeln!(
            s,
            "dense verification: {} round(s), {} sample(s) added to the constraints",
            o.dense_rounds,
            o.added_times.len()
        );
    }
    for v in o.violations.iter().take(12) {
        let _ = writeln!(
            s,
            "violated: {} at t = {:.2} s (value {:.3e})",
            v.constraint, v.t, v.value
        );
    }
    if o.violations.len() > 12 {
        let _ = writeln!(s, "... and {} more violations", o.violations.len() - 12);
    }
    if let Some(t) = &o.tolerance {
        let _ = writeln!(s, "{}", t.summary());
    }
    if let Some(c) = &o.certificate {
        let _ = writeln!(s, "certificate: {}", c.summary());
    }
    let _ = write!(s, "dense check: {}", check_text(&o.check));
    s
}

/// A hole as people read it: `0.400 m` or `0.400 m,  90.0°`.
pub fn hole_text(radius_m: f64, angle_deg: Option<f64>) -> String {
    match angle_deg {
        Some(a) => format!("{:.3} m, {:>5.1}°", radius_m, a),
        None => format!("{radius_m:.3} m       "),
    }
}

/// The hole table of a layout, one row per anchor: what a technician mounts.
pub fn hole_table(layout: &HoleLayout) -> String {
    anchor_hole_table(&layout.holes)
}

/// The hole table of anchors' holes keyed `base.limb1` … `mobile.limb3`, one row per anchor.
pub fn anchor_hole_table(
    holes: &std::collections::BTreeMap<String, pkm_core::holes::UsedHole>,
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "  anchor          hole  position           x (mm)   y (mm)  in"
    );
    for slot in SLOTS {
        let Some(h) = holes.get(&slot.key()) else {
            continue;
        };
        let _ = writeln!(
            s,
            "  {:<14} {:>5}  {}  {:>7.1}  {:>7.1}  {}",
            slot.key(),
            if h.new {
                "NEW".to_string()
            } else {
                h.hole.to_string()
            },
            hole_text(h.radius_m, h.angle_deg),
            h.x_mm,
            h.y_mm,
            if h.new {
                "to bore".to_string()
            } else {
                h.configurations.join(", ")
            }
        );
    }
    s
}

/// The hole table as CSV (`holes.csv`): one row per anchor, mm and degrees.
pub fn hole_csv(layout: &HoleLayout) -> String {
    let mut s = String::from("anchor,platform,limb,hole,new,radius_m,angle_deg,x_mm,y_mm\n");
    for slot in SLOTS {
        if let Some(h) = layout.holes.get(&slot.key()) {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{:.3},{:.3}",
                slot.key(),
                if slot.platform() == Platform::Base {
                    "base"
                } else {
                    "mobile"
                },
                h.limb,
                h.hole,
                h.new,
                h.radius_m,
                h.angle_deg.map_or(String::new(), |a| a.to_string()),
                h.x_mm,
                h.y_mm
            );
        }
    }
    s
}

/// A layout's 11 numbers (m, rad) as the command line takes them, comma-separated.
pub fn geometry_values(g: &Geometry) -> String {
    let v: Vec<String> = g.to_array().iter().map(|x| format!("{x:.6}")).collect();
    v.join(",")
}

/// One line of a hole layout: its Σ F² and the configuration it is, if one.
pub fn layout_line(l: &HoleLayout) -> String {
    format!(
        "Σ F² = {:.4e} N²{}",
        l.objective_n2,
        match &l.configuration {
            Some(c) => format!(" ({})", c.to_uppercase()),
            None => String::new(),
        }
    )
}

/// "from 1.00 to 2.00 s" for one stretch, or the stretches (at most 6 shown) for several.
fn describe_intervals(first: f64, last: f64, iv: &[[f64; 2]]) -> String {
    if iv.len() <= 1 {
        return format!("from {first:.2} to {last:.2} s");
    }
    let shown: Vec<String> = iv
        .iter()
        .take(6)
        .map(|[a, b]| format!("{a:.2}-{b:.2}"))
        .collect();
    let more = if iv.len() > 6 {
        format!(" and {} more", iv.len() - 6)
    } else {
        String::new()
    };
    format!("in {} stretches: {} s{more}", iv.len(), shown.join(", "))
}

/// A number for a person: fixed-point, or scientific when huge (forces explode at a singularity).
pub(crate) fn readable(v: f64) -> String {
    if v.abs() >= 1e5 {
        format!("{v:.2e}")
    } else if v.abs() < 1.0 {
        fixed(v, 4)
    } else {
        fixed(v, 2)
    }
}

/// A generated exercise as people read it (`pkm exercise`): the prescription, its duration and
/// peaks, the leg's ranges and the platform's.
pub fn exercise_text(ex: &pkm_core::exercise::Exercise) -> String {
    let d = &ex.derived;
    let mut s = String::new();
    let _ = writeln!(s, "{}: {}", ex.name, ex.description);
    let unit = if d.driven == "drawer_shift_mm" {
        "mm"
    } else {
        "°"
    };
    let _ = writeln!(
        s,
        "duration {} s, {} samples at {} Hz; {} sweep(s) of up to {} s, peak {} {unit}/s and {} \
         {unit}/s²",
        fixed(d.duration_s, 2),
        d.samples,
        pkm_core::text::number(d.rate_hz),
        d.sweeps,
        fixed(d.sweep_s, 3),
        fixed(d.peak_speed, 3),
        fixed(d.peak_acceleration, 3)
    );
    let _ = writeln!(
        s,
        "knee flexion {}..{}°, hip flexion {}..{}°; the leg reaches every pose (|K − H| − Lf ≤ \
         {:.1e} m)",
        fixed(d.knee_deg[0], 2),
        fixed(d.knee_deg[1], 2),
        fixed(d.hip_deg[0], 2),
        fixed(d.hip_deg[1], 2),
        d.max_thigh_residual_m.max(1e-16)
    );
    let span = |i: usize, scale: f64| {
        let v = ex.samples.pose.iter().map(|p| p[i] * scale);
        let lo = v.clone().fold(f64::INFINITY, f64::min);
        let hi = v.fold(f64::NEG_INFINITY, f64::max);
        format!("{}..{}", fixed(lo, 3), fixed(hi, 3))
    };
    let deg = 180.0 / std::f64::consts::PI;
    let _ = writeln!(
        s,
        "platform: xm {} m, zm {} m, θ {}°, ψ {}°; peak speed {} m/s, {} °/s",
        span(0, 1.0),
        span(1, 1.0),
        span(2, deg),
        span(3, deg),
        fixed(d.peak_platform_speed_m_s, 3),
        fixed(d.peak_platform_rate_deg_s, 2)
    );
    if let Some(f) = &ex.samples.force {
        let peak = f.iter().map(|r| r[0].hypot(r[1])).fold(0.0, f64::max);
        let _ = writeln!(
            s,
            "the patient's force on the platform: up to {} N (replaces the constant load)",
            fixed(peak, 1)
        );
    }
    s
}

/// The leg along an exercise as people read it (`pkm exercise inspect`).
pub fn inspection_text(
    i: &pkm_core::exercise::Inspection,
    patient: &pkm_core::exercise::Patient,
) -> String {
    let mut s = String::new();
    let who = patient.name.as_deref().unwrap_or("the patient");
    let _ = writeln!(
        s,
        "{} ({} samples) for {who} ({} leg):",
        i.exercise,
        i.samples,
        patient.side.as_str()
    );
    let r = |r: &pkm_core::trajectory::Range| format!("{}..{}", fixed(r.min, 2), fixed(r.max, 2));
    let _ = writeln!(
        s,
        "knee flexion {}°, hip flexion {}°, tibial rotation {}° (internal +)",
        r(&i.knee_deg),
        r(&i.hip_deg),
        r(&i.tibial_rotation_deg)
    );
    let _ = writeln!(
        s,
        "|K − H| − Lf: max {} mm, rms {} mm",
        fixed(1e3 * i.max_abs_thigh_residual_m, 3),
        fixed(1e3 * i.rms_thigh_residual_m, 3)
    );
    match i.first_unreachable_t {
        None => {
            let _ = writeln!(
                s,
                "the leg reaches every pose (within {} mm)",
                fixed(1e3 * i.reach_tolerance_m, 1)
            );
        }
        Some(t) => {
            let _ = writeln!(
                s,
                "unreachable by this leg: {} of {} samples beyond {} mm, the first at t = {} s \
                 (the patient file does not fit this exercise there)",
                i.unreachable_samples,
                i.samples,
                fixed(1e3 * i.reach_tolerance_m, 1),
                fixed(t, 2)
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stretches_read_as_one_range_or_a_list() {
        assert_eq!(
            describe_intervals(0.0, 0.4, &[[0.0, 0.2], [0.4, 0.4]]),
            "in 2 stretches: 0.00-0.20, 0.40-0.40 s"
        );
        assert_eq!(
            describe_intervals(0.0, 0.2, &[[0.0, 0.2]]),
            "from 0.00 to 0.20 s"
        );
        let many: Vec<[f64; 2]> = (0..8).map(|k| [k as f64, k as f64 + 0.5]).collect();
        assert!(describe_intervals(0.0, 7.5, &many).ends_with("s and 2 more"));
    }

    #[test]
    fn numbers_read_fixed_or_scientific_when_huge() {
        assert_eq!(readable(142.333), "142.33");
        assert_eq!(readable(0.01234), "0.0123");
        assert_eq!(readable(-0.00001), "0.0000");
        assert_eq!(readable(2.5e7), "2.50e7");
    }
}

#[cfg(test)]
mod answer_text {
    use super::*;
    use pkm_core::check::{check, CheckOptions};
    use pkm_core::model::Model;
    use pkm_core::trajectory::{builtin, dense};

    #[test]
    fn the_check_reads_its_verdict_crossing_and_margins() {
        let m = Model::preset("cf0").unwrap();
        let tr1 = builtin("tr1").unwrap();
        let samples = dense(&tr1, 0.01).unwrap();
        let (r, _) = check(&m, &tr1, &samples, &CheckOptions::of(&m)).unwrap();
        let text = check_text(&r);
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].starts_with(
                "tr1: 1001 samples over 10.00 s, profile paper, load F = (45, 0, -45) N"
            ),
            "{text}"
        );
        assert_eq!(lines[1], "verdict: INFEASIBLE: singularity");
        assert!(
            text.contains("Type-II crossings: 1\n  t = 2.4000 s at"),
            "{text}"
        );
        assert!(lines[2].starts_with("margins: "));
        assert!(
            !text.contains("--"),
            "no command-line flag in the check's text: {text}"
        );
    }

    #[test]
    fn a_hole_table_lists_every_anchor_once_and_its_csv_the_same_rows() {
        let robot = std::sync::Arc::new(pkm_core::robot::Robot::upv_3ups_rpu());
        let catalogue = pkm_core::holes::Catalogue::built_for(&robot);
        let tr1 = builtin("tr1").unwrap();
        let opts = pkm_core::holes::HoleOptions {
            limits: pkm_core::Limits::of(&robot),
            load: pkm_core::statics::ExternalLoad::paper(),
            statics: pkm_core::statics::StaticsOptions::default(),
            grid: pkm_core::trajectory::DenseGrid::Step(0.05),
            via: 11,
            ranking: 0,
            max_examined: pkm_core::holes::DEFAULT_MAX_EXAMINED,
            best_only: false,
        };
        let found = pkm_core::holes::search(&robot, &catalogue, &tr1, &opts, &|_, _| {}).unwrap();
        let layout = found.best.expect("Tr1 has a layout on the built holes");
        let cf1 = layout.geometry;
        let table = hole_table(&layout);
        assert_eq!(table.lines().count(), 1 + SLOTS.len(), "{table}");
        let csv = hole_csv(&layout);
        assert_eq!(csv.lines().count(), 1 + SLOTS.len(), "{csv}");
        for slot in SLOTS {
            assert_eq!(
                table.matches(&format!("  {} ", slot.key())).count(),
                1,
                "{table}"
            );
        }
        assert_eq!(geometry_values(&cf1).split(',').count(), 11);
        assert!(layout_line(&layout).starts_with("Σ F² = "));
    }
}

/// The seat chosen by `seat = auto`, for a person.
pub fn seat_text(seat: &pkm_core::request::SeatAnswer) -> String {
    let p = &seat.position;
    let moved = |a: f64, b: f64| {
        let d = (a - b) * 1e3;
        if d.abs() < 0.5 {
            "as the patient file".to_string()
        } else {
            format!("{:+.0} mm from the patient file's", d)
        }
    };
    let thigh = p
        .hip_deg
        .map_or(String::new(), |h| format!(", thigh held at {h:.1}°"));
    let verdict = match seat.least_share {
        Some(share) => format!(
            "{} of {} seat positions run it; at this one the smallest margin is {:.1} % of its range",
            seat.running,
            seat.tried,
            share * 100.0
        ),
        None => format!(
            "none of the {} seat positions runs it (the patient file's hip is kept)",
            seat.tried
        ),
    };
    format!(
        "seat (auto, range from {}: hip height {:.3}–{:.3} m): hip at x = {:.3} m, z = {:.3} m \
         (height {}){thigh}; {verdict}\n",
        seat.range_from,
        seat.range.hip_z_m[0],
        seat.range.hip_z_m[1],
        p.hip_m[0],
        p.hip_m[1],
        moved(p.hip_m[1], seat.patient_hip_m[1]),
    )
}
