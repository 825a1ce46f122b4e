//! The model: a robot description and an anchor layout, with the layout's anchors computed once.
//!
//! A [`Model`] is immutable and cheap to clone (the robot is shared); everything computed at a
//! pose lives in the per-evaluation workspace [`PoseKinematics`]. `Model<f64>` is validated on
//! construction; a `Model<T>` over dual numbers or enclosures is derived from one for exact
//! derivatives with respect to the layout.

use crate::error::{Error, Result};
use crate::kinematics::{Pose, PoseKinematics};
use crate::robot::{Geometry, Robot};
use crate::scalar::Scalar;
use nalgebra::Vector3;
use std::sync::Arc;

/// Smallest limb length accepted at a pose (m): below it the limb axis is undefined.
pub const MIN_LIMB_LENGTH_M: f64 = 1e-6;

/// Largest |xm| and |zm| of a pose (m): far outside any workspace of this robot.
pub const MAX_POSITION_M: f64 = 100.0;

/// Largest |angle| accepted anywhere (rad): 2π, so that degrees typed as radians are caught.
pub const MAX_ANGLE_RAD: f64 = std::f64::consts::TAU;

/// A robot and one anchor layout.
#[derive(Debug, Clone)]
pub struct Model<T: Scalar = f64> {
    robot: Arc<Robot>,
    geometry: Geometry<T>,
    base_anchors: [Vector3<T>; 4],
    platform_anchors: [Vector3<T>; 4],
    label: String,
}

impl Model<f64> {
    /// A validated model; the label names the layout in reports (e.g. `cf1`).
    pub fn new(robot: impl Into<Arc<Robot>>, geometry: Geometry) -> Result<Model> {
        let robot = robot.into();
        robot.validate()?;
        geometry.validate()?;
        Ok(Model::derived(robot, geometry))
    }

    /// The lab's robot (preset `upv-3ups-rpu`) with a layout preset (`cf0`..`cf8`), labelled so.
    pub fn preset(layout: &str) -> Result<Model> {
        Ok(
            Model::new(Robot::upv_3ups_rpu(), Geometry::preset(layout)?)?
                .with_label(layout.to_ascii_lowercase()),
        )
    }

    /// The same robot with another (validated) layout.
    pub fn with_geometry(&self, geometry: Geometry) -> Result<Model> {
        geometry.validate()?;
        Ok(Model::derived(self.robot.clone(), geometry))
    }

    /// Name the layout (shown in reports).
    pub fn with_label(mut self, label: impl Into<String>) -> Model {
        self.label = label.into();
        self
    }

    /// The layout's name (empty when none was given).
    pub fn label(&self) -> &str {
        &self.label
    }

    /// The inverse kinematics of `pose`, rejecting poses that are not finite, that put the
    /// platform origin on or below the base plane, or that collapse a limb; names the coordinate
    /// at fault.
    #[inline]
    pub fn checked_kinematics(&self, pose: &Pose) -> Result<PoseKinematics> {
        for (v, name) in pose.iter().zip(["xm", "zm", "theta", "psi"]) {
            if !v.is_finite() {
                return Err(Error::input(format!(
                    "pose {name}: {v} is not a finite number"
                )));
            }
        }
        for (v, name) in [(pose[0], "xm"), (pose[1], "zm")] {
            if v.abs() > MAX_POSITION_M {
                return Err(Error::input(format!(
                    "pose {name} = {v} m is not plausible (|{name}| ≤ {MAX_POSITION_M} m)"
                )));
            }
        }
        for (v, name) in [(pose[2], "theta"), (pose[3], "psi")] {
            if v.abs() > MAX_ANGLE_RAD {
                return Err(Error::input(format!(
                    "pose {name} = {v} rad is outside ±2π: angles are in radians (degrees typed \
                     as radians?)"
                )));
            }
        }
        if pose[1] <= 0.0 {
            return Err(Error::input(format!(
                "pose zm = {} m: the platform origin must lie above the base plane (zm > 0)",
                pose[1]
            )));
        }
        let k = self.kinematics(pose);
        for i in 0..4 {
            if k.lengths[i].is_nan() || k.lengths[i] < MIN_LIMB_LENGTH_M {
                return Err(Error::input(format!(
                    "pose ({}, {}, {}, {}) puts limb {}'s platform anchor on its base anchor",
                    pose[0],
                    pose[1],
                    pose[2],
                    pose[3],
                    i + 1
                )));
            }
        }
        Ok(k)
    }
}

impl<T: Scalar> Model<T> {
    /// A model over any number type, without validation (the layout may carry derivatives).
    pub fn derived(robot: Arc<Robot>, geometry: Geometry<T>) -> Model<T> {
        Model {
            base_anchors: geometry.base_anchors(),
            platform_anchors: geometry.platform_anchors(),
            robot,
            geometry,
            label: String::new(),
        }
    }

    /// The robot description.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The shared robot description.
    pub fn shared_robot(&self) -> &Arc<Robot> {
        &self.robot
    }

    /// The anchor layout.
    pub fn geometry(&self) -> &Geometry<T> {
        &self.geometry
    }

    /// Base anchors A_1..A_4 (fixed frame).
    pub fn base_anchors(&self) -> &[Vector3<T>; 4] {
        &self.base_anchors
    }

    /// Platform anchors P_1..P_4 (platform frame).
    pub fn platform_anchors(&self) -> &[Vector3<T>; 4] {
        &self.platform_anchors
    }

    /// The inverse kinematics of `pose` (no checks: see [`Model::checked_kinematics`]).
    #[inline]
    pub fn kinematics(&self, pose: &Pose<T>) -> PoseKinematics<T> {
        PoseKinematics::from_anchors(&self.base_anchors, &self.platform_anchors, pose)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn models_validate_and_check_poses() {
        let m = Model::preset("CF1").unwrap();
        assert_eq!(m.label(), "cf1");
        let k = m
            .checked_kinematics(&Pose::new(0.0, 0.7, 0.0, 0.0))
            .unwrap();
        assert!((k.lengths[3] - (0.15f64.hypot(0.7))).abs() < 1e-12);
        let e = m
            .checked_kinematics(&Pose::new(0.0, -0.1, 0.0, 0.0))
            .unwrap_err();
        assert!(e.to_string().contains("above the base plane"), "{e}");
        let e = m
            .checked_kinematics(&Pose::new(f64::NAN, 0.7, 0.0, 0.0))
            .unwrap_err();
        assert!(e.to_string().contains("xm"), "{e}");
        let mut g = *m.geometry();
        g.platform_radius[1] = -0.1;
        assert!(m.with_geometry(g).unwrap_err().to_string().contains("r2"));
        assert!(Model::preset("cf42").is_err());
    }
}
