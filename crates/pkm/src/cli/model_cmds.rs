//! `pkm robot`, `pkm geometry`, `pkm pose`, `pkm fk`, `pkm ik`.

use super::{print_json, ModelArgs};
use clap::Args;
use nalgebra::Vector4;
use pkm_core::error::{Error, Result};
use pkm_core::evaluation::PoseEvaluation;
use pkm_core::kinematics::{
    check_pose, describe_pose, fk as fk_solver, FkOptions, Pose, PoseKinematics,
};
use pkm_core::robot::{parse_list, Geometry, DESIGN7_NAMES, GEOMETRY_NAMES, GEOMETRY_PRESETS};
use pkm_core::trajectory::lab;
use serde_json::json;
use std::path::PathBuf;

/// Arguments of `pkm pose`.
#[derive(Debug, Args)]
pub struct PoseArgs {
    /// Pose xm,zm,θ,ψ (m, m, rad, rad).
    #[arg(long, allow_hyphen_values = true, value_name = "X,Z,THETA,PSI")]
    pub pose: String,
    /// Pose rate ẋm,żm,θ̇,ψ̇ (m/s, rad/s): gives actuator velocities, friction and power.
    #[arg(long, allow_hyphen_values = true, value_name = "4 NUMBERS")]
    pub velocity: Option<String>,
    #[command(flatten)]
    pub load: super::traj_cmds::LoadArgs,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm fk`.
#[derive(Debug, Args)]
pub struct FkArgs {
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
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm ik`.
#[derive(Debug, Args)]
pub struct IkArgs {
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
        print_json(&serde_json::to_value(&robot).expect("robot serializes"));
    } else {
        print!("{}", robot.to_toml_string());
    }
    Ok(0)
}

fn geometry_json(g: &Geometry) -> serde_json::Value {
    json!(g.to_array())
}

fn design7_json(g: &Geometry) -> serde_json::Value {
    match g.to_design7() {
        Some(d) => {
            let m: serde_json::Map<String, serde_json::Value> = DESIGN7_NAMES
                .iter()
                .zip(d.to_array())
                .map(|(n, v)| (n.to_string(), json!(v)))
                .collect();
            serde_json::Value::Object(m)
        }
        None => serde_json::Value::Null,
    }
}

fn print_geometry_table(g: &Geometry) {
    let a = g.to_array();
    for (i, name) in GEOMETRY_NAMES.iter().enumerate() {
        let angle = matches!(i, 4 | 5 | 9 | 10);
        if angle {
            println!(
                "  {name:<7} {:>10.4} deg  ({:.6} rad)",
                a[i].to_degrees(),
                a[i]
            );
        } else {
            println!("  {name:<7} {:>10.1} mm   ({:.6} m)", a[i] * 1000.0, a[i]);
        }
    }
}

pub(super) fn geometry_show(model: &ModelArgs, json_out: bool) -> Result<i32> {
    let (g, label) = model.geometry()?;
    if json_out {
        print_json(&json!({
            "label": label,
            "geometry": geometry_json(&g),
            "geometry_names": GEOMETRY_NAMES,
            "design7": design7_json(&g),
        }));
        return Ok(0);
    }
    println!("geometry {label} (the 11 numbers of --geometry-values, m and rad):");
    print_geometry_table(&g);
    match g.to_design7() {
        Some(d) => {
            println!("paper's 7 variables:");
            for (n, v) in DESIGN7_NAMES.iter().zip(d.to_array()) {
                println!("  {n:<8} {v:.6}");
            }
        }
        None => println!("not in the paper's 7-variable family (radii differ between limbs)"),
    }
    println!("as a geometry file:\n{}", g.to_toml_string());
    Ok(0)
}

pub(super) fn geometry_list(json_out: bool) -> Result<i32> {
    let names = &GEOMETRY_PRESETS[..9];
    if json_out {
        let m: serde_json::Map<String, serde_json::Value> = names
            .iter()
            .map(|n| {
                (
                    n.to_string(),
                    geometry_json(&Geometry::preset(n).expect("preset")),
                )
            })
            .collect();
        print_json(&serde_json::Value::Object(m));
        return Ok(0);
    }
    println!(
        "{:<5} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}",
        "name", "R1mm", "R2mm", "R3mm", "R4mm", "β2°", "β3°", "r1mm", "r2mm", "r3mm", "α2°", "α3°"
    );
    for n in names {
        let a = Geometry::preset(n).expect("preset").to_array();
        let cells: Vec<String> = a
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
        println!("{n:<5} {}", cells.join(" "));
    }
    println!("(cf0 = original, the paper's layout (25); cf1 is the lab's default)");
    Ok(0)
}

pub(super) fn pose(model: &ModelArgs, a: &PoseArgs) -> Result<i32> {
    let robot = model.robot()?;
    let (g, label) = model.geometry()?;
    let x = Pose::from(parse_list::<4>(&a.pose, "--pose")?);
    let v = match &a.velocity {
        Some(s) => Pose::from(parse_list::<4>(s, "--velocity")?),
        None => Pose::zeros(),
    };
    let load = a.load.load()?;
    let opts = a.load.statics();
    let e = PoseEvaluation::new(&robot, &g, &x, &v, &load, &opts)?;
    let stroke = e.stroke_excess(&robot);
    let angle = e.angle_excess(&robot);
    if a.json {
        let (ups, q41) = e.base_joint_angles_deg();
        print_json(&json!({
            "geometry_label": label,
            "geometry": geometry_json(&g),
            "pose": x.as_slice(),
            "velocity": v.as_slice(),
            "q": e.lengths.as_slice(),
            "qdot": e.actuator_velocities.as_slice(),
            "det": e.det,
            "ots_min_deg": e.ots.min_deg,
            "ots_pair": e.ots.pair,
            "near_singular": e.near_singular(),
            "joint_angles_deg": e.joint_angles_deg,
            "joint_angle_limits_deg": robot.joint_limits.max_angle_deg,
            "base_joint_angles_deg": {"ups": ups, "rpu_q41": q41},
            "stroke_excess_m": stroke,
            "forces_N": e.forces.map(|f| f.as_slice().to_vec()),
            "power_W": e.powers.map(|p| p.as_slice().to_vec()),
            "forces_note": if e.forces.is_none() { "undefined: Φx is singular at this pose" } else { "quasi-static" },
        }));
        return Ok(0);
    }
    println!("geometry {label}, robot {}", robot.name);
    println!("pose          {}", describe_pose(&x.into(), 6));
    println!("limb                      1           2           3           4");
    let row = |name: &str, vals: [f64; 4], prec: usize| {
        let cells: Vec<String> = vals.iter().map(|v| format!("{v:>11.prec$}")).collect();
        println!("{name:<17}{}", cells.join(" "));
    };
    row("length (m)", e.lengths.into(), 6);
    row("stroke excess mm", stroke.map(|s| s * 1000.0), 2);
    row("joint angle (°)", e.joint_angles_deg, 3);
    row("angle excess (°)", angle, 3);
    if a.velocity.is_some() {
        row("q̇ (m/s)", e.actuator_velocities.into(), 6);
    }
    match (e.forces, e.powers) {
        (Some(f), Some(p)) => {
            row("force (N)", f.into(), 2);
            if a.velocity.is_some() {
                row("power (W)", p.into(), 3);
            }
        }
        _ => println!("force (N)        undefined: Φx is singular at this pose"),
    }
    println!("det Φx        {:.7}", e.det);
    println!(
        "OTS angle     {:.3}° (limbs {} and {})",
        e.ots.min_deg, e.ots.pair[0], e.ots.pair[1]
    );
    if e.near_singular() {
        println!("warning: near singular (lab thresholds |det Φx| < 0.015 or OTS < 2°)");
    }
    Ok(0)
}

/// `pkm fk --qinde FILE`: forward kinematics with continuation along a joint file.
fn fk_continuation(g: &Geometry, a: &FkArgs, file: &std::path::Path) -> Result<i32> {
    let rows = lab::read_rows(file)?;
    let source = file.display().to_string();
    let lengths: Vec<Vector4<f64>> = rows.iter().map(|r| Vector4::from(*r)).collect();
    let opts = FkOptions::default();
    let first = match &a.guess {
        Some(s) => Pose::from(parse_list::<4>(s, "--guess")?),
        None => {
            fk_solver::solve_working_mode(g, &lengths[0], &opts)
                .map_err(|e| Error::input(format!("{source}:1: {e}")))?
                .0
                .pose
        }
    };
    let steps = fk_solver::track(g, &lengths, &first, &opts)
        .map_err(|e| Error::input(format!("{source}: {e}")))?;
    let poses: Vec<[f64; 4]> = steps.iter().map(|s| s.solution.pose.into()).collect();
    let changes: Vec<f64> = steps
        .iter()
        .enumerate()
        .filter(|(_, s)| s.mode_change)
        .map(|(k, _)| k as f64 * lab::LAB_TICK_S)
        .collect();
    match &a.out {
        Some(path) => {
            let mut text = Vec::new();
            lab::write_rows(&mut text, &poses).expect("memory");
            std::fs::write(path, text)
                .map_err(|e| Error::Io(format!("{}: cannot write: {e}", path.display())))?;
        }
        None if !a.json => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::new(stdout.lock());
            match lab::write_rows(&mut w, &poses).and_then(|_| std::io::Write::flush(&mut w)) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    return Err(Error::Io(format!("stdout: {e}")))
                }
                _ => {}
            }
        }
        None => {}
    }
    if a.json {
        print_json(&json!({
            "rows": poses.len(),
            "det_sign_changes_t": changes,
            "max_residual": steps.iter().map(|s| s.solution.residual_m).fold(0.0, f64::max),
            "poses": if a.out.is_none() { json!(poses) } else { serde_json::Value::Null },
        }));
    } else if !changes.is_empty() {
        let ts: Vec<String> = changes.iter().take(8).map(|t| format!("{t:.2}")).collect();
        eprintln!(
            "pkm: det Φx changes sign at t = {} s (10 ms rows): a singularity crossing or another assembly mode",
            ts.join(", ")
        );
    }
    Ok(0)
}

pub(super) fn fk(model: &ModelArgs, a: &FkArgs) -> Result<i32> {
    let (g, _) = model.geometry()?;
    if let Some(file) = &a.qinde {
        return fk_continuation(&g, a, file);
    }
    let spec = a
        .lengths
        .as_deref()
        .expect("clap requires --lengths without --qinde");
    let q = Vector4::from(parse_list::<4>(spec, "--lengths")?);
    let opts = FkOptions::default();
    let working = fk_solver::solve_working_mode(&g, &q, &opts);
    let (sol, guess) = match &a.guess {
        Some(s) => {
            let guess = Pose::from(parse_list::<4>(s, "--guess")?);
            (fk_solver::solve(&g, &q, &guess, &opts)?, guess)
        }
        None => working.clone()?,
    };
    // Another assembly mode than the guess's: a Type-II singularity lies between them.
    let same_mode = fk_solver::same_assembly_mode(&g, &guess, &sol.pose, 200);
    // The working mode is the one reached from a level platform.
    let in_working_mode = match &working {
        Ok((w, _)) => Some((w.pose - sol.pose).amax() < 1e-8),
        Err(_) => None,
    };
    let ots = pkm_core::singularity::ots_index(&PoseKinematics::new(&g, &sol.pose).jacobian);
    if a.json {
        print_json(&json!({
            "pose": sol.pose.as_slice(),
            "iterations": sol.iterations,
            "residual": sol.residual_m,
            "det": sol.det,
            "ots_min_deg": ots.min_deg,
            "guess": guess.as_slice(),
            "same_assembly_mode_as_guess": same_mode,
            "working_assembly_mode": in_working_mode,
            "working_mode_pose": working.as_ref().ok().map(|(w, _)| w.pose.as_slice().to_vec()),
        }));
    } else {
        println!("pose  {}", describe_pose(&sol.pose.into(), 6));
        println!(
            "Newton iterations {}, residual {:.2e} m, det Φx {:.6}, OTS {:.3}°",
            sol.iterations, sol.residual_m, sol.det, ots.min_deg
        );
        if in_working_mode == Some(false) {
            let w = working.as_ref().expect("checked").0.pose;
            println!(
                "note: another assembly mode than the working one, which a level start reaches at {}",
                describe_pose(&w.into(), 6)
            );
        }
        if !same_mode {
            println!(
                "note: the solution lies in another assembly mode than the guess \
                 (det Φx changes sign between them)"
            );
        }
    }
    Ok(0)
}

pub(super) fn ik(model: &ModelArgs, a: &IkArgs) -> Result<i32> {
    let (g, _) = model.geometry()?;
    let source = a.cart.display().to_string();
    let rows = lab::read_rows(&a.cart)?;
    let mut out_rows = Vec::with_capacity(rows.len());
    for (i, r) in rows.iter().enumerate() {
        let k = check_pose(&g, &Pose::from(*r))
            .map_err(|e| Error::input(format!("{source}: row {}: {e}", i + 1)))?;
        out_rows.push(<[f64; 4]>::from(k.lengths));
    }
    let result = match &a.out {
        Some(path) => std::fs::File::create(path)
            .and_then(|f| {
                let mut w = std::io::BufWriter::new(f);
                lab::write_rows(&mut w, &out_rows)?;
                std::io::Write::flush(&mut w)
            })
            .map_err(|e| Error::Io(format!("{}: cannot write: {e}", path.display()))),
        None => {
            let stdout = std::io::stdout();
            let mut w = std::io::BufWriter::new(stdout.lock());
            match lab::write_rows(&mut w, &out_rows).and_then(|_| std::io::Write::flush(&mut w)) {
                // A closed pipe (`| head`) is the reader's choice, not an error.
                Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
                r => r.map_err(|e| Error::Io(format!("stdout: {e}"))),
            }
        }
    };
    result.map(|_| 0)
}
