//! A prescription for a patient turned into platform poses at the control rate.

use super::patient::Patient;
use super::prescription::{Kind, PatientSource, Phase, Prescription, MAX_EXERCISE_SAMPLES};
use crate::error::{Error, Result};
use crate::kinematics::rotation;
use crate::trajectory::{ForceSeries, Pose, Recorded, Trajectory};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The prescription's derived values.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Derived {
    /// Total duration (s), the last hold lengthened by less than a tick to end on the grid.
    pub duration_s: f64,
    /// Samples per second.
    pub rate_hz: f64,
    /// Number of samples.
    pub samples: usize,
    /// What the sweeps drive: `knee_flexion_deg`, `tibial_rotation_deg` or `drawer_shift_mm`.
    pub driven: String,
    /// Number of sweeps.
    pub sweeps: usize,
    /// The longest sweep (s).
    pub sweep_s: f64,
    /// Peak speed of the driven coordinate (°/s, or mm/s for a drawer).
    pub peak_speed: f64,
    /// Peak acceleration of the driven coordinate (°/s², or mm/s² for a drawer).
    pub peak_acceleration: f64,
    /// Knee flexion range over the samples (°).
    pub knee_deg: [f64; 2],
    /// Hip flexion range over the samples (°).
    pub hip_deg: [f64; 2],
    /// The largest |K − H| − Lf over the samples (m): rounding only.
    pub max_thigh_residual_m: f64,
    /// Peak platform speed of the origin (m/s), by central differences of the samples.
    pub peak_platform_speed_m_s: f64,
    /// Peak |θ̇| and |ψ̇| (°/s), by central differences of the samples.
    pub peak_platform_rate_deg_s: f64,
}

/// The samples at the control rate (JSON `samples`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ExerciseSamples {
    /// Times (s), k / rate.
    pub t: Vec<f64>,
    /// Platform poses `[xm, zm, θ, ψ]` (m, rad).
    pub pose: Vec<[f64; 4]>,
    /// Knee flexion (°).
    pub knee_deg: Vec<f64>,
    /// Hip flexion (°).
    pub hip_deg: Vec<f64>,
    /// The patient's force on the platform `[Fx, Fz, My, Mz]` (N, N·m; fixed-frame axes, about
    /// the platform origin, the lab's force-file columns): a drawer's reaction and, when the
    /// patient file gives masses, the leg's weight.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force: Option<Vec<[f64; 4]>>,
}

/// A generated exercise.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Exercise {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// The prescription with its defaults written out and the patient inline.
    pub prescription: Prescription,
    /// Derived values.
    pub derived: Derived,
    /// The samples.
    pub samples: ExerciseSamples,
    /// Warnings for the user (angles that look like radians).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
    /// The full wrench rows `[Fx, Fy, Fz, Mx, My, Mz]` behind `samples.force`.
    #[serde(skip)]
    wrenches: Option<Vec<[f64; 6]>>,
    /// The exact platform velocity and acceleration at every sample, from the prescription's
    /// analytic schedule (empty when the exercise was read back from JSON without them).
    #[serde(skip)]
    derivatives: Option<(Vec<Pose>, Vec<Pose>)>,
}

/// The step (in the driven coordinate: degrees, or the drawer's fraction) of the central
/// differences that give the leg model's first and second derivatives with respect to the driven
/// coordinate. The map is analytic: at 0.01° the truncation error is about 1e-9 of the
/// derivatives and the rounding error about 1e-8 of them.
const DRIVEN_STEP: f64 = 1e-2;

/// The difference `a − b` of two poses, angles taken the short way round (θ is wrapped into
/// (−π, π], so two neighbouring poses may straddle the cut).
fn pose_difference(a: &Pose, b: &Pose) -> Pose {
    let d = a - b;
    Pose::new(d[0], d[1], wrap(d[2]), wrap(d[3]))
}

/// First and second derivatives of the pose with respect to the driven coordinate at `q`, from
/// the leg model at `q` and two neighbours: central differences, or one-sided (second order) when
/// the leg cannot reach one side (an end of its range).
fn pose_derivatives(pose_of: &dyn Fn(f64) -> Result<Pose>, q: f64, h: f64) -> Result<(Pose, Pose)> {
    let p0 = pose_of(q)?;
    if let (Ok(pp), Ok(pm)) = (pose_of(q + h), pose_of(q - h)) {
        let (dp, dm) = (pose_difference(&pp, &p0), pose_difference(&pm, &p0));
        return Ok(((dp - dm) / (2.0 * h), (dp + dm) / (h * h)));
    }
    let s = if pose_of(q + h).is_ok() { 1.0 } else { -1.0 };
    let (p1, p2) = (pose_of(q + s * h)?, pose_of(q + 2.0 * s * h)?);
    let (d1, d2) = (pose_difference(&p1, &p0), pose_difference(&p2, &p0));
    // f' ≈ (4·Δ1 − Δ2)/(2h), f'' ≈ (Δ2 − 2·Δ1)/h² on the side that exists.
    Ok((s * (4.0 * d1 - d2) / (2.0 * h), (d2 - 2.0 * d1) / (h * h)))
}

/// How the leg is held besides the knee angle.
#[derive(Clone, Copy, Debug)]
enum Posture {
    /// The thigh's in-plane direction angle (rad, atan2(z, x)) is fixed.
    ThighHeld(f64),
    /// The ankle's height (m) is fixed.
    FootHeight(f64),
}

/// In-plane unit vector at direction angle `d` (from +X towards +Z).
fn u(d: f64) -> (f64, f64) {
    (d.cos(), d.sin())
}

fn wrap(a: f64) -> f64 {
    let w = a.rem_euclid(std::f64::consts::TAU);
    if w > std::f64::consts::PI {
        w - std::f64::consts::TAU
    } else {
        w
    }
}

/// The platform pose and leg points for one instant.
struct Solved {
    pose: Pose,
    ankle: Vector3<f64>,
    /// Anterior unit normal to the tibia in the XZ plane.
    anterior: Vector3<f64>,
}

impl Patient {
    /// The thigh's in-plane direction angle for a hip flexion `hip` (rad from the downward
    /// vertical, towards the foot).
    fn thigh_direction(&self, hip: f64) -> f64 {
        (-hip.cos()).atan2(self.facing() * hip.sin())
    }

    /// The hip flexion (rad) that puts the tibia along the platform normal (θ = 0) at knee
    /// flexion `knee` and rotation `psi`: θ moves one for one against the thigh's direction.
    fn level_hip(&self, knee: f64, psi: f64) -> Result<f64> {
        let theta = |hip: f64| -> Result<f64> {
            let held = Posture::ThighHeld(self.thigh_direction(hip));
            Ok(self.solve(knee, psi, held, 0.0)?.pose[2])
        };
        let h = 1e-3;
        let t0 = theta(knee)?;
        let slope = (theta(knee + h)? - t0) / h;
        Ok((knee - t0 / slope).clamp(0.0, std::f64::consts::PI))
    }

    /// The platform pose that puts the knee at flexion `knee` (rad) with tibial rotation ψ `psi`
    /// (rad, platform convention) and the posture, the tibia shifted anteriorly by `shift` m.
    fn solve(&self, knee: f64, psi: f64, posture: Posture, shift: f64) -> Result<Solved> {
        let lf = self.thigh_m;
        let lt = self.tibia_m;
        let k = self.knee_in_platform();
        let e = Vector3::from(self.tibia_dir);
        let (s, c) = psi.sin_cos();
        if (e.x * s).abs() > 1e-12 {
            return Err(Error::input(
                "a tibial rotation turns the platform about its normal, and tibia_dir is not \
                 the normal: the tibia would swing out of the sagittal plane",
            ));
        }
        // The knee's offset from the sagittal plane (ψ turns the knee point about Zm).
        let ky = k.x * s + k.y * c;
        if ky.abs() >= lf {
            return Err(Error::input(
                "the knee point lies a thigh's length off the plane",
            ));
        }
        let rho = (lf * lf - ky * ky).sqrt();
        let cos_p = lf * knee.cos() / rho;
        if cos_p.abs() > 1.0 {
            return Err(Error::input(format!(
                "knee flexion {:.2}° needs the knee {:.1} mm off the sagittal plane",
                knee.to_degrees(),
                ky * 1e3
            )));
        }
        let planar = cos_p.acos();
        // The knee bends upwards (above the hip–ankle line): the tibia turns from the thigh's
        // direction by −facing·φ.
        let sigma = -self.facing();
        let thigh = match posture {
            Posture::ThighHeld(d) => d,
            Posture::FootHeight(z) => {
                let p = rho + lt * planar.cos();
                let q = sigma * lt * planar.sin();
                let m = p.hypot(q);
                let dz = z - self.hip_m[1];
                if dz.abs() > m {
                    return Err(Error::input(format!(
                        "the hip-to-ankle span at {:.2}° of knee flexion is {:.1} mm, shorter \
                         than the {:.1} mm height difference between hip and foot",
                        knee.to_degrees(),
                        m * 1e3,
                        dz.abs() * 1e3
                    )));
                }
                let along = (dz / m).asin();
                let dir = if self.facing() > 0.0 {
                    along
                } else {
                    std::f64::consts::PI - along
                };
                dir - q.atan2(p)
            }
        };
        let shank = thigh + sigma * planar;
        let (wx, wz) = u(thigh);
        let (sx, sz) = u(shank);
        let knee_pt = Vector3::new(self.hip_m[0] + rho * wx, ky, self.hip_m[1] + rho * wz);
        let ankle = knee_pt + lt * Vector3::new(sx, 0.0, sz);
        // The tibia points from ankle to knee: direction angle of −u(shank).
        let tibia_angle = (-sz).atan2(-sx);
        // R·e = Ry(θ)·Rz(ψ)·e; with e in the XZ plane, Rz(ψ)·e = (ex·cψ, ·, ez).
        let theta = wrap(e.z.atan2(e.x * c) - tibia_angle);
        let r = rotation(theta, psi);
        let anterior = sigma * Vector3::new(sz, 0.0, -sx);
        let shift_v = shift * anterior;
        let o = ankle - r * Vector3::from(self.ankle_m) + shift_v;
        debug_assert!(o.y.abs() < 1e-9, "platform origin off the plane: {}", o.y);
        Ok(Solved {
            pose: Pose::new(o.x, o.z, theta, psi),
            ankle: ankle + shift_v,
            anterior,
        })
    }
}

/// Notes on prescribed angles that all look like radians (every one within ±π and none above
/// 3.2°): the prescription takes degrees.
fn radian_notes(p: &Prescription) -> Vec<String> {
    let mut given: Vec<(&str, f64)> = Vec::new();
    for (k, v) in [
        ("from_deg", p.from_deg),
        ("to_deg", p.to_deg),
        ("knee_deg", p.knee_deg),
        ("start_deg", p.start_deg),
    ] {
        if let Some(v) = v {
            given.push((k, v));
        }
    }
    for v in p.angles_deg.iter().flatten() {
        given.push(("angles_deg", *v));
    }
    let mut notes = Vec::new();
    if !given.is_empty() && given.iter().all(|(_, v)| v.abs() <= 3.2) {
        notes.push(format!(
            "the angles ({}) are in degrees, and all of them are under 3.2°: were they typed in \
             radians?",
            given
                .iter()
                .map(|(k, v)| format!("{k} = {}", crate::text::number(*v)))
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    if let Some(h) = p.hip_deg.filter(|h| *h > 0.0 && *h <= 3.2) {
        notes.push(format!(
            "hip_deg = {} is in degrees (90 = thigh horizontal): was it typed in radians?",
            crate::text::number(h)
        ));
    }
    notes
}

fn span(v: impl Iterator<Item = f64>) -> [f64; 2] {
    v.fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], x| {
        [lo.min(x), hi.max(x)]
    })
}

/// Generate `prescription` for `patient`: every sample satisfies the leg model's identities.
/// The `name` defaults to the prescription's, else its kind.
pub fn generate(prescription: &Prescription, patient: &Patient) -> Result<Exercise> {
    let p = prescription.resolved()?;
    let patient = patient.clone().validated()?;
    let rate = p.rate_hz.unwrap_or(100.0);
    let phases = p.phases()?;
    let starts: Vec<f64> = phases
        .iter()
        .scan(0.0, |t, ph| {
            let s = *t;
            *t += ph.duration();
            Some(s)
        })
        .collect();
    let total: f64 = phases.iter().map(|ph| ph.duration()).sum();
    let ticks = (total * rate - 1e-9).ceil().max(1.0);
    if ticks.is_nan() || ticks >= MAX_EXERCISE_SAMPLES as f64 {
        return Err(Error::input(format!(
            "the prescription lasts {} s: {} samples at {} Hz, more than the {} allowed",
            crate::text::number(total),
            crate::text::number(ticks + 1.0),
            crate::text::number(rate),
            MAX_EXERCISE_SAMPLES
        )));
    }
    let n = ticks as usize + 1;
    let (knee_start, psi_start) = match p.kind {
        Kind::KneeExtension | Kind::HeelSlide => (p.from_deg.unwrap_or(0.0), 0.0),
        Kind::Targets => (p.start_deg.unwrap_or(90.0), 0.0),
        Kind::TibialRotation => (
            p.knee_deg.unwrap_or(0.0),
            patient.side.sign() * p.from_deg.unwrap_or(0.0).to_radians(),
        ),
        Kind::Drawer => (p.knee_deg.unwrap_or(0.0), 0.0),
    };
    let hip = match p.hip_deg {
        Some(h) => h.to_radians(),
        // Rounded to 1e-9°, so the file written shows the angle, not its last bits.
        None => {
            let h = patient.level_hip(knee_start.to_radians(), psi_start)?;
            ((h.to_degrees() * 1e9).round() / 1e9).to_radians()
        }
    };
    let notes = radian_notes(&p);
    let mut p = p;
    p.hip_deg = Some(hip.to_degrees());
    let held = Posture::ThighHeld(patient.thigh_direction(hip));
    let posture = match p.kind {
        Kind::HeelSlide => {
            let start = patient.solve(p.from_deg.unwrap_or(0.0).to_radians(), 0.0, held, 0.0)?;
            Posture::FootHeight(start.ankle.z)
        }
        _ => held,
    };
    let knee_fixed = p.knee_deg.unwrap_or(0.0).to_radians();
    let shift_m = p.shift_mm.unwrap_or(0.0) * 1e-3;
    let force_n = p.force_n.unwrap_or(0.0);
    let has_force = p.kind == Kind::Drawer || patient.mass.is_some();
    let mut t = Vec::with_capacity(n);
    let mut poses = Vec::with_capacity(n);
    let mut knee_deg = Vec::with_capacity(n);
    let mut hip_deg = Vec::with_capacity(n);
    let mut wrenches = has_force.then(|| Vec::with_capacity(n));
    let mut velocities = Vec::with_capacity(n);
    let mut accelerations = Vec::with_capacity(n);
    // The leg's configuration for a value of the driven coordinate.
    let driven = |q: f64| -> (f64, f64, f64, f64) {
        match p.kind {
            Kind::KneeExtension | Kind::HeelSlide | Kind::Targets => {
                (q.to_radians(), 0.0, 0.0, 0.0)
            }
            Kind::TibialRotation => (knee_fixed, patient.side.sign() * q.to_radians(), 0.0, 0.0),
            Kind::Drawer => (knee_fixed, 0.0, q * shift_m, q * force_n),
        }
    };
    let pose_of = |q: f64| -> Result<Pose> {
        let (knee, psi, shift, _) = driven(q);
        Ok(patient.solve(knee, psi, posture, shift)?.pose)
    };
    let step = if p.kind == Kind::Drawer {
        // The drawer's fraction runs over [0, 1]; the pose is linear in it.
        1e-3
    } else {
        DRIVEN_STEP
    };
    let mut max_residual: f64 = 0.0;
    let mut phase = 0;
    for k in 0..n {
        let tk = k as f64 / rate;
        while phase + 1 < phases.len() && tk >= starts[phase + 1] {
            phase += 1;
        }
        let (q, q_rate, q_accel) = phases[phase].at(tk - starts[phase]);
        let (knee, psi, shift, force) = driven(q);
        let unreachable = |e: Error| {
            e.context(format!(
                "the leg cannot reach the prescription at t = {} s (sample {})",
                crate::text::fixed(tk, 2),
                k + 1
            ))
        };
        let solved = patient
            .solve(knee, psi, posture, shift)
            .map_err(unreachable)?;
        // The chain rule through the leg model: ẋ = x'(q)·q̇, ẍ = x''(q)·q̇² + x'(q)·q̈, exact
        // where the schedule is (a hold is at rest).
        if q_rate == 0.0 && q_accel == 0.0 {
            velocities.push(Pose::zeros());
            accelerations.push(Pose::zeros());
        } else {
            let (d1, d2) = pose_derivatives(&pose_of, q, step).map_err(unreachable)?;
            velocities.push(d1 * q_rate);
            accelerations.push(d2 * (q_rate * q_rate) + d1 * q_accel);
        }
        let leg = patient.measure(&solved.pose);
        // The femur's knee point is the tibia's less the drawer's shift.
        let femur_residual = (Vector3::from(leg.knee) - shift * solved.anterior - patient.hip())
            .norm()
            - patient.thigh_m;
        max_residual = max_residual.max(femur_residual.abs());
        if let Some(rows) = wrenches.as_mut() {
            let mut w = patient.leg_weight_wrench(&solved.pose).unwrap_or([0.0; 6]);
            if force != 0.0 {
                // The boot pushes the tibia anteriorly; the patient pushes back on the platform.
                let f = -force * solved.anterior;
                let o = Vector3::new(solved.pose[0], 0.0, solved.pose[1]);
                let m = (solved.ankle - o).cross(&f);
                for (i, v) in [f.x, f.y, f.z, m.x, m.y, m.z].into_iter().enumerate() {
                    w[i] += v;
                }
            }
            rows.push(w);
        }
        t.push(tk);
        poses.push(solved.pose);
        // The drawer's knee angle is the femur's against the tibia, unchanged by the shift.
        knee_deg.push(if p.kind == Kind::Drawer {
            knee.to_degrees()
        } else {
            leg.knee_flexion.to_degrees()
        });
        hip_deg.push(if shift != 0.0 {
            let femur = Vector3::from(leg.knee) - shift * solved.anterior - patient.hip();
            super::patient::angle_between(&femur, &-Vector3::z()).to_degrees()
        } else {
            leg.hip_flexion.to_degrees()
        });
    }
    let duration = ticks / rate;
    let sweeps: Vec<_> = phases
        .iter()
        .filter_map(|ph| match ph {
            Phase::Move(s) => Some(*s),
            Phase::Hold { .. } => None,
        })
        .collect();
    let scale = if p.kind == Kind::Drawer {
        p.shift_mm.unwrap_or(0.0)
    } else {
        1.0
    };
    let peak_speed = sweeps.iter().map(|s| s.peak_speed()).fold(0.0, f64::max) * scale;
    let peak_acceleration = sweeps
        .iter()
        .map(|s| s.peak_acceleration())
        .fold(0.0, f64::max)
        * scale;
    let dt = 1.0 / rate;
    let (mut v_lin, mut v_ang): (f64, f64) = (0.0, 0.0);
    for w in poses.windows(3) {
        let d = (w[2] - w[0]) / (2.0 * dt);
        v_lin = v_lin.max(d[0].hypot(d[1]));
        v_ang = v_ang.max(d[2].abs().max(d[3].abs()));
    }
    let name = p
        .name
        .clone()
        .unwrap_or_else(|| p.kind.as_str().to_string());
    let description = p.description.clone().unwrap_or_else(|| {
        let who = patient.name.as_deref().unwrap_or("patient");
        format!("{} ({who}, {} leg)", p.summary(), patient.side.as_str())
    });
    let mut resolved = p.clone();
    resolved.patient = Some(PatientSource::Inline(Box::new(patient.clone())));
    let derived = Derived {
        duration_s: duration,
        rate_hz: rate,
        samples: n,
        driven: match p.kind {
            Kind::TibialRotation => "tibial_rotation_deg",
            Kind::Drawer => "drawer_shift_mm",
            _ => "knee_flexion_deg",
        }
        .to_string(),
        sweeps: sweeps.len(),
        sweep_s: sweeps.iter().map(|s| s.duration).fold(0.0, f64::max),
        peak_speed,
        peak_acceleration,
        knee_deg: span(knee_deg.iter().copied()),
        hip_deg: span(hip_deg.iter().copied()),
        max_thigh_residual_m: max_residual,
        peak_platform_speed_m_s: v_lin,
        peak_platform_rate_deg_s: v_ang.to_degrees(),
    };
    let force = wrenches
        .as_ref()
        .map(|rows| rows.iter().map(|w| [w[0], w[2], w[4], w[5]]).collect());
    Ok(Exercise {
        name,
        description,
        prescription: resolved,
        derived,
        samples: ExerciseSamples {
            t,
            pose: poses.iter().map(|x| (*x).into()).collect(),
            knee_deg,
            hip_deg,
            force,
        },
        notes,
        wrenches,
        derivatives: Some((velocities, accelerations)),
    })
}

impl Exercise {
    /// The exercise as a sampled trajectory at its rate, with the patient's force when it has
    /// one (every command checks it as any other exercise). Its velocities and accelerations at
    /// the samples are the prescription's exact ones (not a recording's filtered differences), so
    /// inertial forces do not depend on the rate; an exercise read back from JSON without them is
    /// generated again from its prescription.
    pub fn trajectory(&self) -> Result<Trajectory> {
        let (velocities, accelerations) = match &self.derivatives {
            Some(d) => d.clone(),
            None => {
                let again = match self.patient() {
                    Some(patient) => generate(&self.prescription, patient)?,
                    None => {
                        return Err(Error::input(format!(
                            "{}: the exercise's prescription has no inline patient to generate \
                             its velocities and accelerations from",
                            self.name
                        )))
                    }
                };
                again.derivatives.expect("generate fills them")
            }
        };
        let dt = 1.0 / self.derived.rate_hz;
        let poses = self.samples.pose.iter().map(|x| Pose::from(*x)).collect();
        let r = Recorded::from_poses_with_derivatives(
            self.name.clone(),
            dt,
            poses,
            velocities,
            accelerations,
        )?
        .with_description(self.description.clone());
        Ok(Trajectory::Recorded(match &self.wrenches {
            None => r,
            Some(rows) => r.with_force(ForceSeries {
                source: format!("{} (prescribed)", self.name),
                dt_s: dt,
                rows: rows.clone(),
            })?,
        }))
    }

    /// The patient the exercise was generated for.
    pub fn patient(&self) -> Option<&Patient> {
        match &self.prescription.patient {
            Some(PatientSource::Inline(p)) => Some(p),
            _ => None,
        }
    }
}

/// Read a prescription file and generate it (its patient file is found relative to it); the
/// name defaults to the file's stem.
pub fn from_file(path: &std::path::Path) -> Result<Exercise> {
    let text = crate::files::read_text(path)?;
    let source = path.display().to_string();
    let mut p = Prescription::from_toml_str(&text, &source)?;
    let patient = p
        .patient_in(path.parent())
        .map_err(|e| e.context(&source))?;
    if p.name.is_none() {
        p.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    }
    generate(&p, &patient).map_err(|e| e.context(&source))
}

#[cfg(test)]
mod tests {
    use super::super::motion::Motion;
    use super::super::patient::Side;
    use super::*;

    fn patients() -> Vec<Patient> {
        let right = Patient::example();
        let mut left = right.clone();
        left.side = Side::Left;
        // The same leg from the other side of the robot, ankle offset along X.
        let mut mirrored = right.clone();
        mirrored.hip_m = [-0.45, 1.214];
        mirrored.ankle_m = [0.02, 0.0, 0.118];
        mirrored.side = Side::Left;
        vec![right, left, mirrored]
    }

    fn knee_extension() -> Prescription {
        let mut p = Prescription::new(Kind::KneeExtension);
        p.from_deg = Some(90.0);
        p.to_deg = Some(60.0);
        p.speed_deg_s = Some(10.0);
        p.hold_s = Some(2.0);
        p.reps = Some(3);
        p
    }

    fn all_kinds() -> Vec<Prescription> {
        let mut heel = knee_extension();
        heel.kind = Kind::HeelSlide;
        heel.motion = Some(Motion::Sinusoidal);
        let mut targets = Prescription::new(Kind::Targets);
        targets.angles_deg = Some(vec![70.0, 50.0]);
        targets.speed_deg_s = Some(10.0);
        targets.hold_s = Some(5.0);
        let mut rot = Prescription::new(Kind::TibialRotation);
        rot.knee_deg = Some(30.0);
        rot.from_deg = Some(-15.0);
        rot.to_deg = Some(15.0);
        rot.speed_deg_s = Some(10.0);
        rot.motion = Some(Motion::Trapezoidal);
        let mut drawer = Prescription::new(Kind::Drawer);
        drawer.knee_deg = Some(25.0);
        drawer.shift_mm = Some(6.0);
        drawer.force_n = Some(134.0);
        vec![knee_extension(), heel, targets, rot, drawer]
    }

    #[test]
    fn every_sample_keeps_the_thigh_length_and_the_prescribed_angles() {
        for patient in patients() {
            for p in all_kinds() {
                let ex = generate(&p, &patient).unwrap();
                let resolved = p.resolved().unwrap();
                let phases = resolved.phases().unwrap();
                let schedule = |t: f64| {
                    let mut start = 0.0;
                    for ph in &phases {
                        if t < start + ph.duration() {
                            return ph.at(t - start);
                        }
                        start += ph.duration();
                    }
                    phases.last().unwrap().at(f64::INFINITY)
                };
                let hip0 = ex.samples.hip_deg[0];
                for (k, x) in ex.samples.pose.iter().enumerate() {
                    let t = ex.samples.t[k];
                    let leg = patient.measure(&Pose::from(*x));
                    let (q, _, _) = schedule(t);
                    match p.kind {
                        Kind::Drawer => {
                            // The tibia's knee point is d·n in front of the femur's.
                            let shift = q * 6e-3;
                            let s = patient
                                .solve(
                                    25f64.to_radians(),
                                    0.0,
                                    Posture::ThighHeld(patient.thigh_direction(
                                        ex.prescription.hip_deg.unwrap().to_radians(),
                                    )),
                                    0.0,
                                )
                                .unwrap();
                            let femur = Vector3::from(leg.knee) - shift * s.anterior;
                            let r = (femur - patient.hip()).norm() - patient.thigh_m;
                            assert!(r.abs() < 1e-9, "drawer residual {r}");
                            let f = ex.samples.force.as_ref().unwrap()[k];
                            let along = -(f[0] * s.anterior.x + f[1] * s.anterior.z);
                            assert!((along - q * 134.0).abs() < 1e-9, "{f:?}");
                        }
                        _ => {
                            assert!(
                                leg.thigh_residual_m.abs() < 1e-9,
                                "{:?} {t}: {}",
                                p.kind,
                                leg.thigh_residual_m
                            );
                        }
                    }
                    match p.kind {
                        Kind::TibialRotation => {
                            assert!((leg.knee_flexion.to_degrees() - 30.0).abs() < 1e-9);
                            assert!((leg.tibial_rotation.to_degrees() - q).abs() < 1e-9);
                            assert!((x[3] - patient.side.sign() * q.to_radians()).abs() < 1e-12);
                        }
                        Kind::Drawer => {
                            assert!((ex.samples.knee_deg[k] - 25.0).abs() < 1e-12);
                        }
                        _ => {
                            assert!(
                                (leg.knee_flexion.to_degrees() - q).abs() < 1e-9,
                                "{:?} {t}: {} vs {q}",
                                p.kind,
                                leg.knee_flexion.to_degrees()
                            );
                            assert_eq!(x[3], 0.0);
                        }
                    }
                    match p.kind {
                        Kind::HeelSlide => {
                            let z0 = patient.measure(&Pose::from(ex.samples.pose[0])).ankle[2];
                            assert!((leg.ankle[2] - z0).abs() < 1e-9);
                        }
                        Kind::Drawer => assert!((ex.samples.hip_deg[k] - hip0).abs() < 1e-9),
                        // ψ moves an off-axis knee point out of the plane (ax·sin ψ), tilting
                        // the thigh by a few thousandths of a degree.
                        Kind::TibialRotation => {
                            assert!((ex.samples.hip_deg[k] - hip0).abs() < 0.01)
                        }
                        _ => assert!((ex.samples.hip_deg[k] - hip0).abs() < 1e-6),
                    }
                }
                assert!(ex.derived.max_thigh_residual_m < 1e-9);
                // Unless given, the hip puts the tibia along the platform normal at the start.
                if p.hip_deg.is_none() {
                    assert!(ex.samples.pose[0][2].abs() < 1e-9, "{:?}", p.kind);
                }
            }
        }
    }

    #[test]
    fn ends_holds_repetitions_and_peak_speed_are_as_prescribed() {
        let ex = generate(&knee_extension(), &Patient::example()).unwrap();
        let d = &ex.derived;
        // 2 s hold, then 3 × (5.625 s sweep, 2 s hold, 5.625 s sweep, 2 s hold).
        assert!((d.duration_s - (2.0 + 3.0 * 15.25)).abs() < 1e-9, "{d:?}");
        assert_eq!(d.samples, 4776);
        assert_eq!(d.sweeps, 6);
        assert!((d.peak_speed - 10.0).abs() < 1e-6);
        // Ends exactly, to rounding.
        assert!((d.knee_deg[0] - 60.0).abs() < 1e-9 && (d.knee_deg[1] - 90.0).abs() < 1e-9);
        let at = |t: f64| ex.samples.knee_deg[(t * 100.0).round() as usize];
        // Holds at both ends of each repetition.
        for t in [0.0, 1.99, 7.63, 9.6, 15.25, 17.25] {
            let want = if (7.6..9.7).contains(&t) { 60.0 } else { 90.0 };
            assert!((at(t) - want).abs() < 1e-9, "{t}: {}", at(t));
        }
        // The knee's speed by differences of the samples peaks at 10°/s mid-sweep.
        let v = (at(4.82) - at(4.80)) / 0.02;
        assert!((v.abs() - 10.0).abs() < 1e-3, "{v}");
        // Minimum jerk: the platform leaves a hold at rest (a tick moves it by (Δt/T)³ of the
        // sweep, against 0.3 % at mid-sweep).
        let tick = |k: usize| (ex.samples.pose[k + 1][2] - ex.samples.pose[k][2]).abs();
        assert!(
            tick(200) < 1e-6 && tick(481) > 1e-3,
            "{} {}",
            tick(200),
            tick(481)
        );
    }

    #[test]
    fn unreachable_prescriptions_name_the_first_instant() {
        let mut p = Prescription::new(Kind::HeelSlide);
        p.from_deg = Some(90.0);
        p.to_deg = Some(150.0);
        p.duration_s = Some(4.0);
        let e = generate(&p, &Patient::example()).unwrap_err().to_string();
        assert!(e.contains("cannot reach") && e.contains("t = "), "{e}");
        let mut rot = Prescription::new(Kind::TibialRotation);
        rot.knee_deg = Some(30.0);
        rot.from_deg = Some(0.0);
        rot.to_deg = Some(10.0);
        rot.duration_s = Some(2.0);
        let mut tilted = Patient::example();
        tilted.tibia_dir = [0.6, 0.0, 0.8];
        let e = generate(&rot, &tilted).unwrap_err().to_string();
        assert!(e.contains("out of the sagittal plane"), "{e}");
    }

    /// The exercise's velocities and accelerations are the prescription's, to 1e-6: against
    /// the minimum-jerk law typed out here, φ(t) = φ0 + Δ·(10τ³ − 15τ⁴ + 6τ⁵), τ = t/T, and the
    /// leg model's poses at t ± h differentiated in time, for every kind of leg posture.
    #[test]
    fn sampled_prescriptions_carry_the_exact_derivatives_of_their_schedule() {
        let patient = Patient::example();
        let mut p = Prescription::new(Kind::KneeExtension);
        p.from_deg = Some(90.0);
        p.to_deg = Some(80.0);
        p.speed_deg_s = Some(55.0);
        p.hold_s = Some(1.0);
        let ex = generate(&p, &patient).unwrap();
        let traj = ex.trajectory().unwrap();
        let Trajectory::Recorded(r) = &traj else {
            panic!("a sampled exercise")
        };
        assert!(r.has_exact_derivatives());
        let (hold, big_t) = (1.0, 1.875 * 10.0 / 55.0);
        let hip = ex.prescription.hip_deg.unwrap().to_radians();
        let held = Posture::ThighHeld(patient.thigh_direction(hip));
        let knee = |t: f64| -> f64 {
            let tau = ((t - hold) / big_t).clamp(0.0, 1.0);
            90.0 - 10.0 * (10.0 * tau.powi(3) - 15.0 * tau.powi(4) + 6.0 * tau.powi(5))
        };
        let pose = |t: f64| {
            patient
                .solve(knee(t).to_radians(), 0.0, held, 0.0)
                .unwrap()
                .pose
        };
        let h = 1e-4;
        let mut peak: f64 = 0.0;
        for k in 101..(100.0 * (hold + big_t)) as usize {
            let t = k as f64 / 100.0;
            let s = traj.state(t).unwrap();
            let (pp, p0, pm) = (pose(t + h), pose(t), pose(t - h));
            let v = (pp - pm) / (2.0 * h);
            let a = (pp - 2.0 * p0 + pm) / (h * h);
            assert!((s.pose - p0).amax() < 1e-12, "{t}");
            assert!((s.velocity - v).amax() < 1e-6, "{t}: {} vs {v}", s.velocity);
            assert!(
                (s.acceleration - a).amax() < 1e-4 * (1.0 + a.amax()),
                "{t}: {} vs {a}",
                s.acceleration
            );
            peak = peak.max(a[2].abs());
        }
        // The sweep's θ̈ peaks near 10/√3·Δ/T² = 8.7 rad/s²: the filter's ±50 ms window
        // would have taken a tenth off it.
        assert!(peak > 7.0, "{peak}");
        // Every rate samples the same motion: 1 kHz gives the same states at the 100 Hz
        // instants.
        let mut fast = p.clone();
        fast.rate_hz = Some(1000.0);
        let fast = generate(&fast, &patient).unwrap().trajectory().unwrap();
        for k in 0..r.len() {
            // The last hold ends on each rate's own grid.
            let t = (k as f64 / 100.0).min(fast.duration());
            let (a, b) = (traj.state(t).unwrap(), fast.state(t).unwrap());
            assert!((a.acceleration - b.acceleration).amax() < 1e-6, "{t}");
        }
        // A drawer, a tibial rotation and a heel slide hold their derivatives too: checked by
        // differences of the samples themselves at 1 kHz (smooth there, off the holds).
        for mut q in all_kinds().into_iter().skip(1) {
            q.rate_hz = Some(1000.0);
            let ex = generate(&q, &patient).unwrap();
            let traj = ex.trajectory().unwrap();
            let poses = &ex.samples.pose;
            let moving = |k: usize| traj.state(ex.samples.t[k]).unwrap().velocity.amax() > 0.0;
            for k in (2..poses.len() - 2).step_by(97) {
                // Differences across a hold's end straddle the jump of a sine's acceleration.
                if !(moving(k - 1) && moving(k + 1)) {
                    continue;
                }
                let s = traj.state(ex.samples.t[k]).unwrap();
                let [a, b, c] = [k - 1, k, k + 1].map(|i| Pose::from(poses[i]));
                let v = (c - a) / 2e-3;
                assert!(
                    (s.velocity - v).amax() < 1e-4 * (1.0 + v.amax()),
                    "{:?} sample {k}: {} vs {v}",
                    q.kind,
                    s.velocity
                );
                let acc = (c - 2.0 * b + a) / 1e-6;
                assert!(
                    (s.acceleration - acc).amax() < 2e-2 * (1.0 + acc.amax()),
                    "{:?} sample {k}: {} vs {acc}",
                    q.kind,
                    s.acceleration
                );
            }
        }
        // Read back from JSON, the sampled exercise keeps them.
        let back: Trajectory =
            serde_json::from_str(&serde_json::to_string(&traj).unwrap()).unwrap();
        assert_eq!(back, traj);
    }

    #[test]
    fn a_leg_out_of_the_sagittal_plane_or_upside_down_is_refused() {
        let mut off = Patient::example();
        off.ankle_m = [0.0, 0.01, 0.118];
        let e = off.validated().unwrap_err().to_string();
        assert!(e.contains("ankle_m[1]") && e.contains("sagittal"), "{e}");
        let mut upside_down = Patient::example();
        upside_down.tibia_dir = [0.0, 0.0, -1.0];
        let e = upside_down.validated().unwrap_err().to_string();
        assert!(e.contains("tibia_dir") && e.contains("180"), "{e}");
        let mut tilted = Patient::example();
        tilted.tibia_dir = [0.6, 0.0, 0.8];
        assert!(tilted.validated().is_ok());
    }

    #[test]
    fn a_generated_exercise_is_a_trajectory() {
        let ex = generate(&all_kinds()[4], &Patient::example()).unwrap();
        let traj = ex.trajectory().unwrap();
        assert!((traj.duration() - ex.derived.duration_s).abs() < 1e-9);
        let f = traj.force().unwrap();
        assert_eq!(f.len(), ex.samples.t.len());
        let s = traj.state(ex.derived.duration_s / 2.0).unwrap();
        assert!(s.wrench.is_some());
    }
}
