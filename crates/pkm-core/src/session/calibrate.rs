//! Calibration from recorded sessions: the layout's 11 numbers and the four length offsets that
//! best explain the motion capture, as a regularized least-squares problem, judged on sessions
//! the fit did not see.
//!
//! For each motion-capture row (pose x_k at t_k) and limb i the residual is
//! `q_i(g; x_k) − (m_i(t_k + lag) + o_i)`: the model's length for the mocap pose minus the
//! encoder's length (interpolated, the session's mocap lag applied) plus the limb's offset. The
//! fit minimizes `Σ (r/σ_r)² + Σ ((p − p0)/σ_p)²` by Gauss-Newton with exact derivatives
//! (dual numbers): the prior keeps every parameter near its nominal value unless the data move
//! it, so directions the sessions cannot see stay put instead of soaking up noise.

use super::align::{best_lag, interpolate_sorted};
use super::{Recording, Series, SignalKind, MAX_LAG_S};
use crate::error::{Error, Result};
use crate::kinematics::{lengths, Pose};
use crate::robot::Geometry;
use crate::scalar::Gradient;
use nalgebra::{DMatrix, DVector, SymmetricEigen};
use num_dual::DualSVec64;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The 15 parameters' names: the layout's 11 numbers, then the four length offsets.
pub const PARAMETER_NAMES: [&str; 15] = [
    "R1", "R2", "R3", "R4", "beta2", "beta3", "r1", "r2", "r3", "alpha2", "alpha3", "offset1",
    "offset2", "offset3", "offset4",
];

/// Prior standard deviation of a radius (m): holes are placed to a few millimetres.
pub const PRIOR_LENGTH_M: f64 = 0.005;
/// Prior standard deviation of an angle (rad, about 1.1°).
pub const PRIOR_ANGLE_RAD: f64 = 0.02;
/// Prior standard deviation of a length offset (m).
pub const PRIOR_OFFSET_M: f64 = 0.005;
/// The residual scale the prior is weighed against (m): the mocap's disagreement per limb.
pub const RESIDUAL_SCALE_M: f64 = 0.001;
/// Every how many mocap rows one is fitted (100 Hz rows are strongly correlated).
pub const DEFAULT_STRIDE: usize = 5;
/// A parameter counts as identified when the data shrink its uncertainty below this fraction
/// of the prior's.
pub const IDENTIFIED_FRACTION: f64 = 0.5;

/// The prior standard deviations, parameter by parameter.
pub fn prior_sigmas() -> [f64; 15] {
    std::array::from_fn(|j| match j {
        4 | 5 | 9 | 10 => PRIOR_ANGLE_RAD,
        11..=14 => PRIOR_OFFSET_M,
        _ => PRIOR_LENGTH_M,
    })
}

/// One session's pairs of a mocap pose and the encoders' lengths at that instant.
#[derive(Debug, Clone)]
pub struct SessionData {
    /// The folder.
    pub dir: String,
    /// The mocap's delay behind the encoders (s), the one that best aligns them under the
    /// parameters it was last aligned under ([`SessionData::aligned`]).
    pub lag_s: f64,
    /// Mocap poses.
    pub poses: Vec<Pose>,
    /// Encoder lengths at the same instants (m).
    pub measured: Vec<[f64; 4]>,
    mocap: Series,
    encoders: Series,
    stride: usize,
}

impl SessionData {
    /// Read a recorder folder's `x_mocap` and `joint_position`, every `stride`-th mocap row,
    /// aligned under the parameters `p`.
    pub fn read(dir: &Path, p: &[f64; 15], stride: usize) -> Result<SessionData> {
        let rec = Recording::read(dir)?;
        let take = |k: SignalKind| -> Result<Series> {
            let s = rec.get(k).ok_or_else(|| {
                Error::input(format!(
                    "{}: calibration needs {}.txt (the session has none, or it is empty)",
                    dir.display(),
                    k.name()
                ))
            })?;
            Ok(super::series(&rec, s, [f64::NEG_INFINITY, f64::INFINITY]))
        };
        let mut d = SessionData {
            dir: dir.display().to_string(),
            lag_s: 0.0,
            poses: Vec::new(),
            measured: Vec::new(),
            mocap: take(SignalKind::XMocap)?,
            encoders: take(SignalKind::JointPosition)?,
            stride: stride.max(1),
        };
        d.align(p);
        if d.poses.len() < 20 {
            return Err(Error::input(format!(
                "{}: {} motion-capture rows (every {}th) overlap the encoders' recording; \
                 calibration needs at least 20 (a smaller stride takes more)",
                dir.display(),
                d.poses.len(),
                d.stride
            )));
        }
        Ok(d)
    }

    /// The same session aligned under `p`: the lag is a property of the session's clocks, but
    /// estimating it with a wrong model biases it, so it is found again for each model judged.
    pub fn aligned(&self, p: &[f64; 15]) -> SessionData {
        let mut d = self.clone();
        d.align(p);
        d
    }

    fn align(&mut self, p: &[f64; 15]) {
        let g = Geometry::from_array(std::array::from_fn(|j| p[j]));
        let ik: Vec<[f64; 4]> = self
            .mocap
            .rows
            .iter()
            .map(|x| {
                let q = lengths(&g, &Pose::from(*x));
                std::array::from_fn(|i| q[i] - p[11 + i])
            })
            .collect();
        let (mocap, enc) = (&self.mocap, &self.encoders);
        self.lag_s = best_lag(&mocap.t, &ik, &enc.t, &enc.rows, MAX_LAG_S);
        let shifted: Vec<f64> = mocap.t.iter().map(|t| t + self.lag_s).collect();
        let at = interpolate_sorted(&enc.t, &enc.rows, &shifted);
        self.poses.clear();
        self.measured.clear();
        for (k, (x, m)) in mocap.rows.iter().zip(&at).enumerate() {
            if let (true, Some(m)) = (k % self.stride == 0, m) {
                self.poses.push(Pose::from(*x));
                self.measured.push(*m);
            }
        }
    }

    /// Residual rms per limb (m) under parameters `p`.
    pub fn rms(&self, p: &[f64; 15]) -> [f64; 4] {
        self.rms_registered(p, &[0.0; 4])
    }

    /// Residual rms per limb (m) under parameters `p`, each pose registered by `registration`
    /// (see [`register`]; missing values are zero).
    pub fn rms_registered(&self, p: &[f64; 15], registration: &[f64]) -> [f64; 4] {
        let g = Geometry::from_array(std::array::from_fn(|j| p[j]));
        let mut sq = [0.0; 4];
        let b: [f64; REGISTRATION_PARAMETERS] =
            std::array::from_fn(|k| registration.get(k).copied().unwrap_or(0.0));
        for (x, m) in self.poses.iter().zip(&self.measured) {
            let q = lengths(&g, &register(x, &b));
            for i in 0..4 {
                sq[i] += (q[i] - m[i] - p[11 + i]).powi(2);
            }
        }
        sq.map(|s| (s / self.poses.len() as f64).sqrt())
    }
}

/// The integrated autocorrelation time of the residuals under `p` (in fitted rows, at
/// least 1): `1 + 2·Σ ρ(l)` over the lags until the autocorrelation first drops below 0.05,
/// averaged over the limbs and sessions. It says how many consecutive rows are one
/// independent observation.
pub fn correlation_rows(data: &[SessionData], p: &[f64; 15]) -> f64 {
    let g = Geometry::from_array(std::array::from_fn(|j| p[j]));
    let mut taus = Vec::new();
    for d in data {
        for i in 0..4 {
            let r: Vec<f64> = d
                .poses
                .iter()
                .zip(&d.measured)
                .map(|(x, m)| lengths(&g, x)[i] - m[i] - p[11 + i])
                .collect();
            let n = r.len();
            let mean = r.iter().sum::<f64>() / n as f64;
            let var = r.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
            if var <= 0.0 {
                continue;
            }
            let mut tau = 1.0;
            for l in 1..n / 2 {
                let c = (0..n - l)
                    .map(|k| (r[k] - mean) * (r[k + l] - mean))
                    .sum::<f64>()
                    / ((n - l) as f64 * var);
                if c < 0.05 {
                    break;
                }
                tau += 2.0 * c;
            }
            taus.push(tau);
        }
    }
    if taus.is_empty() {
        1.0
    } else {
        (taus.iter().sum::<f64>() / taus.len() as f64).max(1.0)
    }
}

/// The mean of a per-limb rms (m).
pub fn mean_rms(r: &[f64; 4]) -> f64 {
    r.iter().sum::<f64>() / 4.0
}

/// A fit: the parameters, their standard errors and what the data could identify.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Fit {
    /// The 15 parameters (m and rad), in the order of [`PARAMETER_NAMES`].
    pub parameters: Vec<f64>,
    /// Their change from the nominal (m and rad).
    pub change: Vec<f64>,
    /// Standard errors (m and rad) from the posterior covariance, the residual scale taken
    /// from the fit.
    pub standard_errors: Vec<f64>,
    /// The parameters the data identify: their uncertainty shrinks below half the prior's.
    pub identifiable: Vec<String>,
    /// Each parameter's standard error over its prior's (1: the data say nothing about it).
    pub shrinkage: Vec<f64>,
    /// Condition number of the identification Jacobian, each column scaled by its prior
    /// (without the prior): how unequally the data see the parameters.
    pub condition_number: f64,
    /// Gauss-Newton iterations.
    pub iterations: usize,
    /// False when the fit stopped at [`MAX_ITERATIONS`] still improving.
    pub converged: bool,
    /// Residual rows fitted (4 per mocap row).
    pub residuals: usize,
    /// Each training session's mocap registration, when fitted: the pose offset (x, z in m,
    /// θ, ψ in rad) and the point the mocap reports (ex, ey, ez in the platform frame, m).
    pub registrations: Vec<Vec<f64>>,
}

/// How a fit is set up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FitOptions {
    /// Which of the 15 robot parameters may move (the others stay at `p0`).
    pub free: [bool; 15],
    /// Fit each session's motion-capture registration too: an offset (x, z, θ, ψ) added to
    /// its poses, a nuisance of that session (the mocap's frame is set up anew each day).
    pub registration: bool,
    /// Rows of one session that count as one independent observation (residuals 10 ms apart
    /// are not independent): the data's weight is divided by it.
    pub correlated_rows: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            free: [true; 15],
            registration: true,
            correlated_rows: DEFAULT_CORRELATED_ROWS,
        }
    }
}

/// Parameters of one session's mocap registration: an offset of its poses (x, z in m, θ, ψ
/// in rad). (A rigid-body point offset as well, three more per session, generalized worse on
/// the shared sessions: it soaks up what the layout should explain.)
pub const REGISTRATION_PARAMETERS: usize = 4;

/// Prior standard deviations of a session's mocap registration: loose, the data decide it.
pub const PRIOR_REGISTRATION: [f64; REGISTRATION_PARAMETERS] = [0.02, 0.02, 0.1, 0.1];

/// The platform pose a registered mocap pose stands for: the pose plus the session's offset.
pub fn register<T: crate::scalar::Scalar>(
    x: &Pose<T>,
    b: &[T; REGISTRATION_PARAMETERS],
) -> Pose<T> {
    Pose::new(x[0] + b[0], x[1] + b[1], x[2] + b[2], x[3] + b[3])
}

/// Default [`FitOptions::correlated_rows`]: fitted rows within about 0.5 s (at the default
/// stride, 5 of 100 Hz) count as one observation.
pub const DEFAULT_CORRELATED_ROWS: f64 = 10.0;

/// Dual numbers carrying the 11 layout numbers' and the registration parameters'
/// derivatives.
type DualRobot = DualSVec64<{ 11 + REGISTRATION_PARAMETERS }>;

/// The residuals and their Jacobian in all parameters: the 15 robot parameters, then
/// [`REGISTRATION_PARAMETERS`] per session when the registration is fitted.
fn jacobian_rows(data: &[SessionData], p: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
    let n: usize = data.iter().map(|d| d.poses.len() * 4).sum();
    let np = p.len();
    let mut jac = DMatrix::zeros(n, np);
    let mut r = DVector::zeros(n);
    let g: Geometry<DualRobot> = Geometry::from_array(std::array::from_fn(|j| {
        DualRobot::from_re(p[j]).derivative(j)
    }));
    let mut row = 0;
    let mut grad = [0.0; 11 + REGISTRATION_PARAMETERS];
    for (s, d) in data.iter().enumerate() {
        let b = 15 + REGISTRATION_PARAMETERS * s;
        let fitted = b + REGISTRATION_PARAMETERS <= np;
        let reg: [DualRobot; REGISTRATION_PARAMETERS] = std::array::from_fn(|k| {
            let v = if fitted { p[b + k] } else { 0.0 };
            DualRobot::from_re(v).derivative(11 + k)
        });
        for (x, m) in d.poses.iter().zip(&d.measured) {
            let xd = register(&x.map(DualRobot::from), &reg);
            let q = lengths(&g, &xd);
            for i in 0..4 {
                r[row] = q[i].re - m[i] - p[11 + i];
                q[i].gradient_into(&mut grad);
                for j in 0..11 {
                    jac[(row, j)] = grad[j];
                }
                jac[(row, 11 + i)] = -1.0;
                if fitted {
                    for k in 0..REGISTRATION_PARAMETERS {
                        jac[(row, b + k)] = grad[11 + k];
                    }
                }
                row += 1;
            }
        }
    }
    (jac, r)
}

/// Minimize `w·|r|² + Σ ((p − p0)/σ)²` over the free parameters by damped Gauss-Newton.
fn minimize(
    data: &[SessionData],
    p0: &[f64],
    sigma: &[f64],
    free: &[bool],
    w: f64,
) -> Result<(Vec<f64>, usize, bool)> {
    let np = p0.len();
    let cost = |p: &[f64]| -> f64 {
        let (_, r) = jacobian_rows(data, p);
        let reg: f64 = (0..np).map(|j| ((p[j] - p0[j]) / sigma[j]).powi(2)).sum();
        w * r.norm_squared() + reg
    };
    let mut p = p0.to_vec();
    let mut current = cost(&p);
    let mut iterations = 0;
    let mut converged = false;
    for _ in 0..MAX_ITERATIONS {
        iterations += 1;
        let (mut jac, r) = jacobian_rows(data, &p);
        for (j, f) in free.iter().enumerate() {
            if !f {
                jac.column_mut(j).fill(0.0);
            }
        }
        let prior = DMatrix::from_diagonal(&DVector::from_iterator(
            np,
            sigma.iter().map(|s| 1.0 / (s * s)),
        ));
        let dp = DVector::from_iterator(np, (0..np).map(|j| p[j] - p0[j]));
        let a = jac.transpose() * &jac * w + &prior;
        let b = jac.transpose() * &r * w + &prior * dp;
        let step = a
            .cholesky()
            .ok_or_else(|| {
                Error::NoConvergence("calibration: the normal equations are singular".into())
            })?
            .solve(&(-b));
        let mut scale = 1.0;
        let mut accepted = None;
        for _ in 0..12 {
            let trial: Vec<f64> = (0..np)
                .map(|j| {
                    if free[j] {
                        p[j] + scale * step[j]
                    } else {
                        p[j]
                    }
                })
                .collect();
            let c = cost(&trial);
            if c <= current {
                accepted = Some((trial, current - c));
                current = c;
                break;
            }
            scale *= 0.5;
        }
        match accepted {
            Some((trial, gain)) => {
                p = trial;
                if gain <= 1e-12 * current.max(1.0) {
                    converged = true;
                    break;
                }
            }
            // No step along Gauss-Newton's direction lowers the cost: a minimum.
            None => {
                converged = true;
                break;
            }
        }
    }
    Ok((p, iterations, converged))
}

/// Most Gauss-Newton iterations of one fit; a fit that needs more is reported as not converged.
pub const MAX_ITERATIONS: usize = 30;

/// All parameters' nominal values, priors and free flags for `data` under `opts`.
fn layout(
    data: &[SessionData],
    p0: &[f64; 15],
    opts: &FitOptions,
) -> (Vec<f64>, Vec<f64>, Vec<bool>) {
    let mut p = p0.to_vec();
    let mut sigma = prior_sigmas().to_vec();
    let mut free = opts.free.to_vec();
    if opts.registration {
        for _ in data {
            p.extend([0.0; REGISTRATION_PARAMETERS]);
            sigma.extend(PRIOR_REGISTRATION);
            free.extend([true; REGISTRATION_PARAMETERS]);
        }
    }
    (p, sigma, free)
}

/// Each session's residual rms per limb under robot parameters `p`, its registration (when
/// `opts.registration`) fitted with `p` held.
pub fn judge(data: &[SessionData], p: &[f64; 15], opts: &FitOptions) -> Result<Vec<[f64; 4]>> {
    data.iter()
        .map(|d| {
            let d = &d.aligned(p);
            if !opts.registration {
                return Ok(d.rms(p));
            }
            let one = std::slice::from_ref(d);
            let held = FitOptions {
                free: [false; 15],
                ..*opts
            };
            let (p_all, sigma, free) = layout(one, p, &held);
            let (fitted, _, _) = minimize(one, &p_all, &sigma, &free, weight(one, opts))?;
            Ok(d.rms_registered(p, &fitted[15..15 + REGISTRATION_PARAMETERS]))
        })
        .collect()
}

fn weight(data: &[SessionData], opts: &FitOptions) -> f64 {
    let _ = data;
    1.0 / (RESIDUAL_SCALE_M * RESIDUAL_SCALE_M * opts.correlated_rows.max(1.0))
}

/// Fit the robot parameters to `data`, starting from and regularized towards `p0`.
pub fn fit(data: &[SessionData], p0: &[f64; 15], opts: &FitOptions) -> Result<Fit> {
    let (p_all, sigma, free) = layout(data, p0, opts);
    let w = weight(data, opts);
    let (p, iterations, converged) = minimize(data, &p_all, &sigma, &free, w)?;
    let (mut jac, r) = jacobian_rows(data, &p);
    for (j, f) in free.iter().enumerate() {
        if !f {
            jac.column_mut(j).fill(0.0);
        }
    }
    let n = r.len();
    let np = p.len();
    // Posterior covariance with the residual scale the fit reached.
    let s2 = (r.norm_squared() / n.saturating_sub(np).max(1) as f64).max(1e-18)
        * opts.correlated_rows.max(1.0);
    let prior = DMatrix::from_diagonal(&DVector::from_iterator(
        np,
        sigma.iter().map(|s| 1.0 / (s * s)),
    ));
    let info = jac.transpose() * &jac / s2 + &prior;
    let cov = info
        .try_inverse()
        .ok_or_else(|| Error::NoConvergence("calibration: the posterior is singular".into()))?;
    let standard_errors: Vec<f64> = (0..15).map(|j| cov[(j, j)].max(0.0).sqrt()).collect();
    let identifiable = (0..15)
        .filter(|&j| free[j] && standard_errors[j] < IDENTIFIED_FRACTION * sigma[j])
        .map(|j| PARAMETER_NAMES[j].to_string())
        .collect();
    // The robot parameters' information once the registrations are marginalized (their
    // prior kept), each column scaled by its prior: how unequally the data see them.
    let scaled = DMatrix::from_fn(n, np, |i, j| jac[(i, j)] * sigma[j]);
    let full = scaled.transpose() * scaled;
    let info_robot = if np > 15 {
        let bb = full.view((15, 15), (np - 15, np - 15)).clone_owned()
            + DMatrix::identity(np - 15, np - 15);
        let rb = full.view((0, 15), (15, np - 15)).clone_owned();
        match bb.try_inverse() {
            Some(inv) => full.view((0, 0), (15, 15)).clone_owned() - &rb * inv * rb.transpose(),
            None => full.view((0, 0), (15, 15)).clone_owned(),
        }
    } else {
        full
    };
    let robot_cols: Vec<usize> = (0..15).filter(|j| free[*j]).collect();
    let info_free = DMatrix::from_fn(robot_cols.len(), robot_cols.len(), |a, b| {
        info_robot[(robot_cols[a], robot_cols[b])]
    });
    let eig = SymmetricEigen::new(info_free).eigenvalues;
    let (lo, hi) = eig.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), v| {
        (lo.min(*v), hi.max(*v))
    });
    let condition_number = if lo > 0.0 {
        (hi / lo).sqrt()
    } else {
        f64::INFINITY
    };
    Ok(Fit {
        shrinkage: (0..15).map(|j| standard_errors[j] / sigma[j]).collect(),
        parameters: p[..15].to_vec(),
        change: (0..15).map(|j| p[j] - p0[j]).collect(),
        standard_errors,
        identifiable,
        condition_number,
        iterations,
        converged,
        residuals: n,
        registrations: p[15..]
            .chunks(REGISTRATION_PARAMETERS)
            .map(|c| c.to_vec())
            .collect(),
    })
}

/// The nominal parameters of a layout: its 11 numbers and no offsets (or the robot's).
pub fn nominal(geometry: &Geometry, offsets: [f64; 4]) -> [f64; 15] {
    let g = geometry.to_array();
    std::array::from_fn(|j| if j < 11 { g[j] } else { offsets[j - 11] })
}
