//! The design variables: a parametrization maps a vector x to the 11-number layout.
//!
//! - the paper's 7 (R, Rm, ds, β_FD, β_FI, β_MD, β_MI) with bounds (16);
//! - the 4 base variables (R, ds, β_FD, β_FI) with bounds (23) and a fixed mobile platform;
//! - all 11 numbers, each radius and angle within the paper's bounds for its kind (R4 within
//!   ds's).
//!
//! Callers never index x by position: [`DesignSpace::geometry`] gives the layout and
//! [`DesignSpace::project`] the vector of a layout.

use crate::error::{Error, Result};
use crate::robot::Robot;
use crate::robot::{
    Design4, Design7, Geometry, MobilePlatform, DESIGN4_NAMES, DESIGN7_BOUNDS, DESIGN7_NAMES,
    GEOMETRY_NAMES,
};
use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// Which variables are free.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Variables {
    /// All 7 of the paper's variables.
    Seven,
    /// The base's 4, with this mobile platform.
    Four(MobilePlatform),
    /// All 11 numbers of the layout.
    Eleven,
}

/// The design space: free variables and their bounds (m, rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DesignSpace {
    variables: Variables,
    bounds: Vec<(f64, f64)>,
}

/// The bounds of the 11 numbers implied by the paper's bounds on the 7 (in that order).
fn eleven_bounds(b7: &[(f64, f64)]) -> Vec<(f64, f64)> {
    // R1..R3 ~ R, R4 ~ ds, β2 ~ β_FD, β3 ~ β_FI, r1..r3 ~ Rm, α2 ~ β_MD, α3 ~ β_MI.
    [0, 0, 0, 2, 3, 4, 1, 1, 1, 5, 6]
        .iter()
        .map(|&i| b7[i])
        .collect()
}

impl DesignSpace {
    /// The space of `vars` variables: 7 (the paper's), 4 (the paper's stage 2, with the mobile
    /// platform `mobile` fixed, by default the paper's median) or 11 (every anchor free).
    pub fn for_vars(vars: usize, mobile: Option<MobilePlatform>) -> Result<Self> {
        if vars != 4 && mobile.is_some() {
            return Err(Error::input(
                "fixed mobile platform: applies to 4 variables only",
            ));
        }
        match vars {
            7 => Ok(DesignSpace::seven()),
            11 => Ok(DesignSpace::eleven()),
            4 => {
                let m = mobile.unwrap_or_else(crate::robot::MobilePlatform::paper_median);
                if m.beta_md.abs() > std::f64::consts::TAU
                    || m.beta_mi.abs() > std::f64::consts::TAU
                {
                    return Err(Error::input(
                        "fixed mobile platform: angles are in radians and must lie within ±2π \
                         (degrees typed as radians?)",
                    ));
                }
                if !(m.platform_radius.is_finite() && m.platform_radius > 0.0) {
                    return Err(Error::input(format!(
                        "fixed mobile platform: Rm must be positive, got {}",
                        m.platform_radius
                    )));
                }
                Ok(DesignSpace::four(m))
            }
            _ => Err(Error::input(format!("variables: 4, 7 or 11, got {vars}"))),
        }
    }

    /// [`DesignSpace::for_vars`] with the robot's own design bounds (the paper's (16) unless the
    /// robot file states others); the 4-variable space's default mobile platform is the paper's
    /// median on a robot with the paper's bounds, else the robot's design start's.
    pub fn for_robot(vars: usize, mobile: Option<MobilePlatform>, robot: &Robot) -> Result<Self> {
        if robot.layouts.design_bounds.is_none() {
            return DesignSpace::for_vars(vars, mobile);
        }
        let mobile = match (vars, mobile) {
            (4, None) => {
                let g = robot.design_start()?;
                Some(MobilePlatform {
                    platform_radius: g.platform_radius[0],
                    beta_md: g.alpha2,
                    beta_mi: g.alpha3,
                })
            }
            (_, m) => m,
        };
        DesignSpace::for_vars(vars, mobile)?.with_bounds7(&robot.layouts.design7_bounds())
    }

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

    /// All 11 numbers free, each within the paper's bounds (16) for its kind.
    pub fn eleven() -> Self {
        DesignSpace {
            variables: Variables::Eleven,
            bounds: eleven_bounds(&DESIGN7_BOUNDS),
        }
    }

    /// The same kind of space with the 7-variable bounds `b7` carried over to its variables.
    pub fn with_bounds7(self, b7: &[(f64, f64)]) -> Result<Self> {
        if b7.len() != 7 {
            return Err(Error::input(format!(
                "bounds: expected 7 pairs for the paper's variables, got {}",
                b7.len()
            )));
        }
        let bounds = match self.variables {
            Variables::Seven => b7.to_vec(),
            Variables::Four(_) => [0, 2, 3, 4].iter().map(|&i| b7[i]).collect(),
            Variables::Eleven => eleven_bounds(b7),
        };
        self.with_bounds(bounds)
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
        for (i, (name, (lo, hi))) in self.names().iter().zip(&bounds).enumerate() {
            if !(lo.is_finite() && hi.is_finite()) {
                return Err(Error::input(format!("bounds of {name}: not finite")));
            }
            if lo > hi {
                return Err(Error::input(format!(
                    "bounds of {name}: lower bound {lo} is above upper bound {hi}"
                )));
            }
            if self.is_angle(i) {
                if let Some(v) = [lo, hi]
                    .into_iter()
                    .find(|v| v.abs() > std::f64::consts::TAU)
                {
                    return Err(Error::input(format!(
                        "bounds of {name}: {} rad is outside ±2π: angles are in radians \
                         (degrees typed as radians?)",
                        crate::text::number(*v)
                    )));
                }
            }
            if self.is_radius(i) && *lo <= 0.0 {
                return Err(Error::input(format!(
                    "bounds of {name}: a radius must stay positive, lower bound {lo}"
                )));
            }
        }
        self.bounds = bounds;
        Ok(self)
    }

    /// The corners of the box of this space's anchor angles: 2^k for k angles (16 with 7 or 11
    /// variables, 4 with 4).
    pub fn angle_corner_count(&self) -> usize {
        1 << (0..self.dim()).filter(|&i| self.is_angle(i)).count()
    }

    /// Whether free variable `i` is an anchor angle (a β or an α).
    pub(crate) fn is_angle(&self, i: usize) -> bool {
        match self.variables {
            Variables::Seven => i >= 3,
            Variables::Four(_) => i >= 2,
            Variables::Eleven => matches!(i, 4 | 5 | 9 | 10),
        }
    }

    fn is_radius(&self, i: usize) -> bool {
        match self.variables {
            Variables::Seven => i <= 1,
            Variables::Four(_) => i == 0,
            Variables::Eleven => matches!(i, 0..=2 | 6..=8),
        }
    }

    /// Which variables are free.
    pub fn variables(&self) -> &Variables {
        &self.variables
    }

    /// Lower and upper bound of each free variable, in the order of [`DesignSpace::names`].
    pub fn bounds(&self) -> &[(f64, f64)] {
        &self.bounds
    }

    /// Number of free variables.
    pub fn dim(&self) -> usize {
        match self.variables {
            Variables::Seven => 7,
            Variables::Four(_) => 4,
            Variables::Eleven => 11,
        }
    }

    /// Names of the free variables.
    pub fn names(&self) -> &'static [&'static str] {
        match self.variables {
            Variables::Seven => &DESIGN7_NAMES,
            Variables::Four(_) => &DESIGN4_NAMES,
            Variables::Eleven => &GEOMETRY_NAMES,
        }
    }

    /// The fixed mobile platform of the 4-variable space.
    pub fn fixed_mobile(&self) -> Option<MobilePlatform> {
        match self.variables {
            Variables::Four(m) => Some(m),
            _ => None,
        }
    }

    /// The layout of a design vector (any number type); an error when x has the wrong length.
    pub fn geometry<T: Scalar>(&self, x: &[T]) -> Result<Geometry<T>> {
        if x.len() != self.dim() {
            return Err(Error::input(format!(
                "design vector: expected {} numbers ({}), got {}",
                self.dim(),
                self.names().join(", "),
                x.len()
            )));
        }
        Ok(match &self.variables {
            Variables::Seven => {
                Design7::from_array([x[0], x[1], x[2], x[3], x[4], x[5], x[6]]).geometry()
            }
            Variables::Four(m) => Design4::from_array([x[0], x[1], x[2], x[3]])
                .with_mobile(&MobilePlatform {
                    platform_radius: T::from_f64(m.platform_radius),
                    beta_md: T::from_f64(m.beta_md),
                    beta_mi: T::from_f64(m.beta_mi),
                })
                .geometry(),
            Variables::Eleven => Geometry::from_array(std::array::from_fn(|i| x[i])),
        })
    }

    /// The design vector of a layout; an error when the layout is not in this space's family
    /// (for 4 variables, its mobile platform is replaced by the fixed one).
    pub fn project(&self, g: &Geometry) -> Result<Vec<f64>> {
        if let Variables::Eleven = self.variables {
            return Ok(g.to_array().to_vec());
        }
        let d = g.to_design7().ok_or_else(|| {
            Error::input(
                "the start layout is not in the paper's 7-variable family (R1 = R2 = R3, r1 = r2 = r3)",
            )
        })?;
        Ok(match self.variables {
            Variables::Four(_) => d.split().0.to_array().to_vec(),
            _ => d.to_array().to_vec(),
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parametrizations_map_to_layouts() {
        let cf0 = Geometry::preset("cf0").unwrap();
        for space in [
            DesignSpace::seven(),
            DesignSpace::eleven(),
            DesignSpace::four(cf0.to_design7().unwrap().split().1),
        ] {
            let x = space.project(&cf0).unwrap();
            assert_eq!(x.len(), space.dim());
            assert_eq!(space.names().len(), space.dim());
            assert_eq!(space.geometry(&x).unwrap(), cf0);
            assert!(space.geometry(&x[1..]).is_err());
        }
        let e = DesignSpace::seven()
            .with_bounds(vec![(0.3, 0.2); 7])
            .unwrap_err();
        assert!(e.to_string().contains("bounds of R"), "{e}");
        let e = DesignSpace::eleven()
            .with_bounds7(&{
                let mut b = DESIGN7_BOUNDS.to_vec();
                b[1] = (0.0, 0.3);
                b
            })
            .unwrap_err();
        assert!(e.to_string().contains("bounds of r1"), "{e}");
        let mut g = cf0;
        g.base_radius[2] = 0.3;
        assert!(DesignSpace::seven().project(&g).is_err());
        assert_eq!(DesignSpace::eleven().bounds()[3], DESIGN7_BOUNDS[2]);
    }
}
