//! `pkm robot`, `pkm geometry`, `pkm pose`, `pkm fk`, `pkm ik`.

use super::args::{outln, print_json, print_text, ModelArgs};
use clap::Args;
use pkm_core::error::{Error, Result};
use pkm_core::evaluation::JudgedModes;
use pkm_core::kinematics::{describe_pose, Pose};
use pkm_core::request::{FkAnswer, FkFileRequest, FkRequest, PoseRequest};
use pkm_core::request::{Question, RunContext};
use pkm_core::robot::{
    parse_list, Geometry, GeometryReport, PresetList, DESIGN7_NAMES, GEOMETRY_NAMES,
};
use pkm_core::trajectory::lab;
use std::path::PathBuf;

/// Arguments of `pkm pose`.
#[derive(Debug, Args)]
pub struct PoseArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// Pose xm,zm,θ,ψ (m, m, rad, rad).
    #[arg(long, allow_hyphen_values = true, value_name = "X,Z,THETA,PSI")]
    pub pose: String,
    /// Pose rate ẋm,żm,θ̇,ψ̇ (m/s, rad/s): gives actuator velocities, friction and power.
    #[arg(long, allow_hyphen_values = true, value_name = "4 NUMBERS")]
    pub velocity: Option<String>,
    /// Pose acceleration ẍm,z̈m,θ̈,ψ̈ (m/s², rad/s²): gives the inertial share of each force
    /// (included in the forces with --dynamics full).
    #[arg(long, allow_hyphen_values = true, value_name = "4 NUMBERS")]
    pub acceleration: Option<String>,
    #[command(flatten)]
    pub load: super::args::LoadArgs,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// Actuator lengths q13,q23,q33,q42 (m).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "Q1,Q2,Q3,Q4",
        required_unless_present = "qinde",
        conflicts_with = "qinde"
    )]
    pub lengths: Option<String>,
    /// Continuation along a lab joint file (rows q13 q23 q33 q42): each row solved from the
    /// previous pose, the first from --guess or a level start; writes `ref_cart` rows (stdout or
    /// --out) and reports where det Φx changes sign (a crossing or an assembly-mode change).
    #[arg(long, value_name = "FILE")]
    pub qinde: Option<PathBuf>,
    /// With --qinde: write the poses here.
    #[arg(long, value_name = "FILE", requires = "qinde")]
    pub out: Option<PathBuf>,
    /// Starting pose for Newton-Raphson (m, rad); default: above limb 4's base, level.
    #[arg(long, allow_hyphen_values = true, value_name = "X,Z,THETA,PSI")]
    pub guess: Option<String>,
    /// Every assembly mode: all real solutions with the platform above the base (interval
    /// branch-and-prune with the Krawczyk test), each with its det Φx and whether its joint
    /// angles are within the --profile's limits, and the one a level start reaches.
    #[arg(long, conflicts_with_all = ["qinde", "guess"])]
    pub all: bool,
    /// With --all: the joint limits `within_limits` is judged by (default paper).
    #[arg(long, value_name = "paper|lab", requires = "all")]
    pub profile: Option<String>,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm ik`.
#[derive(Debug, Args)]
pub struct IkArgs {
    #[command(flatten)]
    pub layout: super::args::LayoutArgs,
    /// Lab `ref_cart` file: rows `x z θ ψ` (m, rad).
    #[arg(long, value_name = "FILE")]
    pub cart: PathBuf,
    /// Write the `ref_qinde` rows here instead of stdout.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

pub(super) fn robot_show(model: &ModelArgs, json_out: bool) -> Result<i32> {
    let robot = model.robot()?;
    if json_out {
        print_json(&robot)?;
    } else {
        print_text(&robot.to_toml_string())?;
    }
    Ok(0)
}

pub(super) fn robot_import(
    model: &ModelArgs,
    file: &std::path::Path,
    out: Option<&std::path::Path>,
) -> Result<i32> {
    let robot = pkm_core::robot::import::import_lab_config_file(file, &model.robot)?;
    let text = format!(
        "# pkm robot file imported from {} ({}).\n{}",
        file.display(),
        robot.name,
        robot.to_toml_string()
    );
    match out {
        None => print_text(&text)?,
        Some(p) => {
            pkm_report::fs::write_all_atomic(&[(p.to_path_buf(), text.into_bytes())])?;
            eprintln!(
                "wrote {} ({} hole configurations: {})",
                p.display(),
                robot.layouts.hole_configs_deg.len(),
                robot.layouts.names().join(", ")
            );
        }
    }
    Ok(0)
}

fn print_geometry_table(g: &Geometry) -> Result<()> {
    let a = g.to_array();
    for (i, name) in GEOMETRY_NAMES.iter().enumerate() {
        if matches!(i, 4 | 5 | 9 | 10) {
            outln!(
                "  {name:<7} {:>10.4} deg  ({:.6} rad)",
                a[i].to_degrees(),
                a[i]
            );
        } else {
            outln!("  {name:<7} {:>10.1} mm   ({:.6} m)", a[i] * 1000.0, a[i]);
        }
    }
    Ok(())
}

pub(super) fn geometry_show(model: &ModelArgs, json_out: bool) -> Result<i32> {
    let (g, label) = model.geometry()?;
    if json_out {
        print_json(&GeometryReport::new(&label, &g))?;
        return Ok(0);
    }
    outln!("geometry {label} (the 11 numbers of --geometry-values, m and rad):");
    print_geometry_table(&g)?;
    match g.to_design7() {
        Some(d) => {
            outln!("paper's 7 variables:");
            for (n, v) in DESIGN7_NAMES.iter().zip(d.to_array()) {
                outln!("  {n:<8} {v:.6}");
            }
        }
        None => outln!("not in the paper's 7-variable family (radii differ between limbs)"),
    }
    outln!("as a geometry file:\n{}", g.to_toml_string());
    Ok(0)
}

pub(super) fn geometry_list(model: &ModelArgs, json_out: bool) -> Result<i32> {
    let list = PresetList::of(&model.robot()?);
    if json_out {
        print_json(&list)?;
        return Ok(0);
    }
    outln!(
        "{:<5} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "name",
        "R1mm",
        "R2mm",
        "R3mm",
        "R4mm",
        "β2°",
        "β3°",
        "r1mm",
        "r2mm",
        "r3mm",
        "α2°",
        "α3°"
    );
    for (n, g) in &list.0 {
        let cells: Vec<String> = g
            .to_array()
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if matches!(i, 4 | 5 | 9 | 10) {
                    format!("{:>6.0}", v.to_degrees())
                } else {
                    format!("{:>6.0}", v * 1000.0)
                }
            })
            .collect();
        outln!("{n:<5} {}", cells.join(" "));
    }
    let robot = model.robot()?;
    if robot.layouts.hole_configs_deg.contains_key("cf0") {
        outln!("(cf0 = original, the paper's layout (25); cf1 is the lab's default)");
    } else {
        outln!(
            "({} is {}'s default; {})",
            robot.layouts.default,
            robot.name,
            robot.layouts.note
        );
    }
    Ok(0)
}

pub(super) fn pose(model: &ModelArgs, a: &PoseArgs) -> Result<i32> {
    let request = PoseRequest {
        model: model.spec()?,
        pose: parse_list::<4>(&a.pose, "--pose")?,
        velocity: a
            .velocity
            .as_deref()
            .map(|s| parse_list::<4>(s, "--velocity"))
            .transpose()?,
        acceleration: a
            .acceleration
            .as_deref()
            .map(|s| parse_list::<4>(s, "--acceleration"))
            .transpose()?,
        load: a.load.spec()?,
    };
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    let r = request.run(&RunContext::new())?;
    if a.json {
        print_json(&r)?;
        return Ok(0);
    }
    let m = request.model.model()?;
    let x = r.pose;
    outln!("geometry {}, robot {}", r.geometry_label, m.robot().name);
    outln!("pose          {}", describe_pose(&x.into(), 6));
    outln!("limb                      1           2           3           4");
    let row = |name: &str, vals: [f64; 4], prec: usize| -> Result<()> {
        let cells: Vec<String> = vals.iter().map(|v| format!("{v:>11.prec$}")).collect();
        outln!("{name:<17}{}", cells.join(" "));
        Ok(())
    };
    row("length (m)", r.q.into(), 6)?;
    row("stroke excess mm", r.stroke_excess_m.map(|s| s * 1000.0), 2)?;
    row("joint angle (°)", r.joint_angles_deg, 3)?;
    row("angle excess (°)", r.angle_excess_deg, 3)?;
    if a.velocity.is_some() {
        row("q̇ (m/s)", r.qdot.into(), 6)?;
    }
    let moving = a.velocity.is_some() || a.acceleration.is_some();
    match (r.forces_n, r.power_w) {
        (Some(f), Some(p)) => {
            row("force (N)", f.into(), 2)?;
            if a.velocity.is_some() {
                row("power (W)", p.into(), 3)?;
            }
            if let (true, Some(fi)) = (moving, r.inertial_forces_n) {
                row("inertial (N)", fi.into(), 3)?;
            }
        }
        _ => outln!("force (N)        undefined: Φx is singular at this pose"),
    }
    if let (Some(w), Some(b)) = (&r.worst_case, &r.wrench_box) {
        row("worst |force| N", w.forces_n, 2)?;
        outln!("  over the wrench box {}", b.describe());
    }
    if let Some(h) = r.force_headroom_n {
        row("headroom (N)", h, 2)?;
    }
    if moving {
        outln!(
            "forces: {}{}",
            r.forces_note,
            match r.dynamics {
                pkm_core::dynamics::Dynamics::QuasiStatic =>
                    " (the inertial share is left out of them; --dynamics full adds it)",
                pkm_core::dynamics::Dynamics::Full => " (the inertial share is included)",
            }
        );
        outln!(
            "energy        kinetic {:.6} J, potential {:.4} J",
            r.kinetic_energy_j,
            r.potential_energy_j
        );
    }
    outln!("det Φx        {:.7}", r.det);
    outln!(
        "OTS angle     {:.3}° (limbs {} and {})",
        r.ots_min_deg,
        r.ots_pair[0],
        r.ots_pair[1]
    );
    let lab = &m.robot().near_singular_for(m.geometry());
    if r.near_singular {
        outln!("warning: near singular (lab thresholds {})", lab.describe());
    }
    Ok(0)
}

/// `pkm fk --qinde FILE`: forward kinematics with continuation along a joint file.
fn fk_continuation(model: &ModelArgs, a: &FkArgs, file: &std::path::Path) -> Result<i32> {
    let request = FkFileRequest {
        model: model.spec()?,
        qinde: file.to_path_buf(),
        guess: a
            .guess
            .as_deref()
            .map(|s| parse_list::<4>(s, "--guess"))
            .transpose()?,
    };
    let mut report = request.run()?;
    let poses: Vec<[f64; 4]> = report.poses.iter().flatten().map(|p| (*p).into()).collect();
    let mut text = Vec::new();
    // Writing into memory cannot fail.
    let _ = lab::write_rows(&mut text, &poses);
    match &a.out {
        Some(path) => {
            pkm_report::fs::write_atomic(path, &text)?;
            report.poses = None;
        }
        None if !a.json => print_text(&String::from_utf8_lossy(&text))?,
        None => {}
    }
    if a.json {
        print_json(&report)?;
    } else if !report.det_sign_changes_t.is_empty() {
        let ts: Vec<String> = report
            .det_sign_changes_t
            .iter()
            .take(8)
            .map(|t| format!("{t:.2}"))
            .collect();
        eprintln!(
            "pkm: det Φx changes sign at t = {} s (10 ms rows): a singularity crossing or another assembly mode",
            ts.join(", ")
        );
    }
    Ok(0)
}

pub(super) fn fk(model: &ModelArgs, a: &FkArgs) -> Result<i32> {
    if a.out.is_some() && a.qinde.is_none() {
        return Err(Error::input(
            "--out writes the poses of --qinde FILE; with --lengths the pose is printed",
        ));
    }
    if let Some(file) = &a.qinde {
        if super::args::printing_requests() {
            return Err(Error::input(
                "--print-request: a joint file's continuation is not a question the server \
                 answers; give --lengths",
            ));
        }
        return fk_continuation(model, a, file);
    }
    let spec = a
        .lengths
        .as_deref()
        .ok_or_else(|| Error::input("give --lengths Q1,Q2,Q3,Q4 or --qinde FILE"))?;
    let request = FkRequest {
        model: model.spec()?,
        lengths: parse_list::<4>(spec, "--lengths")?,
        guess: a
            .guess
            .as_deref()
            .map(|s| parse_list::<4>(s, "--guess"))
            .transpose()?,
        all: a.all,
        profile: a
            .profile
            .as_deref()
            .map(|p| p.parse().map_err(|e: Error| e.context("--profile")))
            .transpose()?,
    };
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    let r = match request.run(&RunContext::new())? {
        FkAnswer::All(all) => return fk_all(&all, a.json),
        FkAnswer::One(r) => r,
    };
    if a.json {
        print_json(&r)?;
        return Ok(0);
    }
    outln!("pose  {}", describe_pose(&r.pose.into(), 6));
    outln!(
        "Newton iterations {}, residual {:.2e} m, det Φx {:.6}, OTS {:.3}°",
        r.iterations,
        r.residual,
        r.det,
        r.ots_min_deg
    );
    if let (Some(false), Some(w)) = (r.working_assembly_mode, r.working_mode_pose) {
        outln!(
            "note: another assembly mode than the working one, which a level start reaches at {}",
            describe_pose(&w.into(), 6)
        );
    }
    if !r.same_assembly_mode_as_guess {
        outln!(
            "note: the solution lies in another assembly mode than the guess \
             (det Φx changes sign between them)"
        );
    }
    Ok(0)
}

fn fk_all(all: &JudgedModes, json: bool) -> Result<i32> {
    if json {
        print_json(all)?;
    } else {
        outln!(
            "{} solution(s) with the platform above the base{} ({} boxes)",
            all.solutions.len(),
            if all.complete {
                ", complete: every solution"
            } else {
                "; INCOMPLETE: some boxes could not be resolved"
            },
            all.boxes
        );
        for (k, s) in all.solutions.iter().enumerate() {
            outln!(
                "{}. {}  det Φx {:+.6}{}{}{}",
                k + 1,
                describe_pose(&s.solution.pose.into(), 6),
                s.solution.det,
                if s.within_limits {
                    ""
                } else {
                    ", joint angles beyond the limits"
                },
                if s.solution.verified {
                    ""
                } else {
                    ", not proven unique"
                },
                if all.level_start == Some(k) {
                    "  <- a level start reaches this one"
                } else {
                    ""
                }
            );
        }
    }
    Ok(if all.solutions.is_empty() { 1 } else { 0 })
}

pub(super) fn ik(model: &ModelArgs, a: &IkArgs) -> Result<i32> {
    let m = model.model()?;
    let source = a.cart.display().to_string();
    let rows = lab::read_rows(&a.cart)?;
    let mut out_rows = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let k = m
            .checked_kinematics(&Pose::from(*r))
            .map_err(|e| e.context(format!("{source}: row {}", i + 1)))?;
        out_rows.push(<[f64; 4]>::from(k.lengths));
    }
    let mut text = Vec::new();
    // Writing into memory cannot fail.
    let _ = lab::write_rows(&mut text, &out_rows);
    match &a.out {
        Some(path) => {
            pkm_report::fs::write_atomic(path, &text)?;
            eprintln!("pkm: wrote {} ({} rows)", path.display(), out_rows.len());
        }
        None => print_text(&String::from_utf8_lossy(&text))?,
    }
    Ok(0)
}
