//! The design variables: the paper's 7 (R, Rm, ds, β_FD, β_FI, β_MD, β_MI) with bounds (16), or
//! the 4 base variables (R, ds, β_FD, β_FI) with bounds (23) and a fixed mobile platform.

use crate::error::{Error, Result};
use crate::robot::{
    Design4, Design7, Geometry, MobilePlatform, DESIGN4_NAMES, DESIGN7_BOUNDS, DESIGN7_NAMES,
};
use nalgebra::RealField;
use serde::Serialize;

/// Which variables are free.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Variables {
    /// All 7 of the paper's variables.
    Seven,
    /// The base's 4, with this mobile platform.
    Four(MobilePlatform),
}

/// The design space: free variables and their bounds (m, rad).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSpace {
    /// Free variables.
    pub variables: Variables,
    /// Lower and upper bound of each free variable, in the order of [`DesignSpace::names`].
    pub bounds: Vec<(f64, f64)>,
}

fn cast<T: RealField + Copy>(x: f64) -> T {
    nalgebra::convert(x)
}

impl DesignSpace {
    /// The paper's 7-variable problem with bounds (16).
    pub fn seven() -> Self {
        DesignSpace {
            variables: Variables::Seven,
            bounds: DESIGN7_BOUNDS.to_vec(),
        }
    }

    /// The paper's 4-variable problem with bounds (23) and the given mobile platform.
    pub fn four(mobile: MobilePlatform) -> Self {
        DesignSpace {
            variables: Variables::Four(mobile),
            bounds: [0, 2, 3, 4].iter().map(|&i| DESIGN7_BOUNDS[i]).collect(),
        }
    }

    /// Replace the bounds, checking lo ≤ hi, finiteness and positive radii; names the variable.
    pub fn with_bounds(mut self, bounds: Vec<(f64, f64)>) -> Result<Self> {
        if bounds.len() != self.dim() {
            return Err(Error::input(format!(
                "bounds: expected {} pairs, got {}",
                self.dim(),
                bounds.len()
            )));
        }
        for (name, (lo, hi)) in self.names().iter().zip(&bounds) {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(Error::input(format!("bounds of {name}: not finite")));
            }
            if lo > hi {
                return Err(Error::input(format!(
                    "bounds of {name}: lower bound {lo} is above upper bound {hi}"
                )));
            }
            if (*name == "R" || *name == "Rm") && *lo <= 0.0 {
                return Err(Error::input(format!(
                    "bounds of {name}: a radius must stay positive, lower bound {lo}"
                )));
            }
        }
        self.bounds = bounds;
        Ok(self)
    }

    /// Number of free variables.
    pub fn dim(&self) -> usize {
        match self.variables {
            Variables::Seven => 7,
            Variables::Four(_) => 4,
        }
    }

    /// Names of the free variables.
    pub fn names(&self) -> &'static [&'static str] {
        match self.variables {
            Variables::Seven => &DESIGN7_NAMES,
            Variables::Four(_) => &DESIGN4_NAMES,
        }
    }

    /// The layout of a design vector.
    pub fn geometry<T: RealField + Copy>(&self, x: &[T]) -> Geometry<T> {
        self.design7(x).geometry()
    }

    /// The full 7-variable design of a design vector.
    pub fn design7<T: RealField + Copy>(&self, x: &[T]) -> Design7<T> {
        match &self.variables {
            Variables::Seven => Design7::from_array([x[0], x[1], x[2], x[3], x[4], x[5], x[6]]),
            Variables::Four(m) => {
                Design4::from_array([x[0], x[1], x[2], x[3]]).with_mobile(&MobilePlatform {
                    platform_radius: cast(m.platform_radius),
                    beta_md: cast(m.beta_md),
                    beta_mi: cast(m.beta_mi),
                })
            }
        }
    }

    /// The design vector of a layout in the 7-variable family (e.g. CF0, the paper's start).
    pub fn project(&self, g: &Geometry) -> Result<Vec<f64>> {
        let d = g.to_design7().ok_or_else(|| {
            Error::input("the start layout is not in the paper's 7-variable family")
        })?;
        Ok(match self.variables {
            Variables::Seven => d.to_array().to_vec(),
            Variables::Four(_) => d.split().0.to_array().to_vec(),
        })
    }

    /// Clamp a design vector into the bounds.
    pub fn clamp(&self, x: &mut [f64]) {
        for (v, (lo, hi)) in x.iter_mut().zip(&self.bounds) {
            *v = v.clamp(*lo, *hi);
        }
    }

    /// A point of the box from unit-cube coordinates u ∈ [0, 1]^dim.
    pub fn from_unit(&self, u: &[f64]) -> Vec<f64> {
        u.iter()
            .zip(&self.bounds)
            .map(|(u, (lo, hi))| lo + u * (hi - lo))
            .collect()
    }
}
