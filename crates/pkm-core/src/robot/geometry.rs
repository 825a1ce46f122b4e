//! Anchor layouts: the general 11-number geometry, the lab's hole configurations CF0-CF8, and the
//! paper's 7- and 4-variable design families.
//!
//! Fixed anchors A_i lie on the base (z = 0), mobile anchors P_i in the platform frame:
//! A1 = (−R1, 0, 0), A2 = R2 (cos β2, sin β2, 0), A3 = R3 (cos β3, −sin β3, 0), A4 = (R4, 0, 0);
//! P1 = (−r1, 0, 0), P2 = r2 (cos α2, sin α2, 0), P3 = r3 (cos α3, −sin α3, 0), P4 = 0.
//! All lengths in metres, angles in radians.

use crate::error::{Error, Result};
use crate::scalar::Scalar;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The general anchor layout (11 numbers), generic over the number type so that derivatives with
/// respect to the layout come from dual numbers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Geometry<T = f64> {
    /// Base radii of limbs 1-3, R1..R3 (m).
    pub base_radius: [T; 3],
    /// Offset of limb 4's base joint along X, R4 (the paper's d_s) (m).
    pub strut_offset: T,
    /// Base angle of limb 2, β2 (the paper's β_FD) (rad).
    pub beta2: T,
    /// Base angle of limb 3, β3 (the paper's β_FI) (rad).
    pub beta3: T,
    /// Platform radii of limbs 1-3, r1..r3 (m).
    pub platform_radius: [T; 3],
    /// Platform angle of limb 2, α2 (the paper's β_MD) (rad).
    pub alpha2: T,
    /// Platform angle of limb 3, α3 (the paper's β_MI) (rad).
    pub alpha3: T,
}

/// Names of the 11 numbers, in the order of [`Geometry::to_array`] (m and rad).
pub const GEOMETRY_NAMES: [&str; 11] = [
    "R1", "R2", "R3", "R4", "beta2", "beta3", "r1", "r2", "r3", "alpha2", "alpha3",
];

/// The lab's hole configurations, angles in degrees: R1 R2 R3 R4 β2 β3 r1 r2 r3 α2 α3.
pub(crate) const HOLE_CONFIGS: [(&str, [f64; 11]); 9] = [
    (
        "cf0",
        [0.40, 0.40, 0.40, 0.00, 50., 40., 0.20, 0.20, 0.20, 30., 40.],
    ),
    (
        "cf1",
        [0.40, 0.40, 0.40, 0.15, 90., 45., 0.30, 0.30, 0.30, 50., 90.],
    ),
    (
        "cf2",
        [0.40, 0.40, 0.40, 0.15, 90., 45., 0.25, 0.25, 0.25, 5., 90.],
    ),
    (
        "cf3",
        [0.30, 0.30, 0.30, 0.00, 5., 90., 0.20, 0.20, 0.20, 70., 30.],
    ),
    (
        "cf4",
        [0.40, 0.40, 0.40, 0.15, 90., 5., 0.15, 0.15, 0.15, 45., 90.],
    ),
    (
        "cf5",
        [0.30, 0.30, 0.30, 0.15, 50., 90., 0.15, 0.15, 0.15, 90., 45.],
    ),
    (
        "cf6",
        [0.25, 0.25, 0.25, 0.15, 5., 90., 0.15, 0.15, 0.15, 80., 75.],
    ),
    (
        "cf7",
        [0.35, 0.35, 0.35, 0.15, 90., 25., 0.20, 0.20, 0.20, 60., 90.],
    ),
    (
        "cf8",
        [0.35, 0.35, 0.35, 0.15, 35., 30., 0.15, 0.15, 0.15, 5., 90.],
    ),
];

/// Names of the built-in geometry presets (`original` is an alias of `cf0`).
pub const GEOMETRY_PRESETS: [&str; 10] = [
    "cf0", "cf1", "cf2", "cf3", "cf4", "cf5", "cf6", "cf7", "cf8", "original",
];

impl<T: Scalar> Geometry<T> {
    /// The 11 numbers in the order of [`GEOMETRY_NAMES`].
    pub fn to_array(&self) -> [T; 11] {
        let [r1, r2, r3] = self.base_radius;
        let [p1, p2, p3] = self.platform_radius;
        [
            r1,
            r2,
            r3,
            self.strut_offset,
            self.beta2,
            self.beta3,
            p1,
            p2,
            p3,
            self.alpha2,
            self.alpha3,
        ]
    }

    /// Build from the 11 numbers in the order of [`GEOMETRY_NAMES`] (no validation).
    pub fn from_array(v: [T; 11]) -> Self {
        Geometry {
            base_radius: [v[0], v[1], v[2]],
            strut_offset: v[3],
            beta2: v[4],
            beta3: v[5],
            platform_radius: [v[6], v[7], v[8]],
            alpha2: v[9],
            alpha3: v[10],
        }
    }

    /// Fixed anchors A_1..A_4 in the fixed frame (z = 0).
    pub fn base_anchors(&self) -> [Vector3<T>; 4] {
        let z = T::zero();
        let [r1, r2, r3] = self.base_radius;
        let (s2, c2) = self.beta2.sin_cos();
        let (s3, c3) = self.beta3.sin_cos();
        [
            Vector3::new(-r1, z, z),
            Vector3::new(r2 * c2, r2 * s2, z),
            Vector3::new(r3 * c3, -r3 * s3, z),
            Vector3::new(self.strut_offset, z, z),
        ]
    }

    /// Mobile anchors P_1..P_4 in the platform frame (P_4 is the platform origin).
    pub fn platform_anchors(&self) -> [Vector3<T>; 4] {
        let z = T::zero();
        let [p1, p2, p3] = self.platform_radius;
        let (s2, c2) = self.alpha2.sin_cos();
        let (s3, c3) = self.alpha3.sin_cos();
        [
            Vector3::new(-p1, z, z),
            Vector3::new(p2 * c2, p2 * s2, z),
            Vector3::new(p3 * c3, -p3 * s3, z),
            Vector3::new(z, z, z),
        ]
    }
}

/// The smallest anchor radius a layout may have (m).
pub const MIN_RADIUS_M: f64 = 1e-3;

impl Geometry<f64> {
    /// A hole configuration by name (`cf0`..`cf8`, `original` = `cf0`), case-insensitive.
    pub fn preset(name: &str) -> Result<Geometry> {
        let key = name.to_ascii_lowercase();
        let key = if key == "original" {
            "cf0".to_string()
        } else {
            key
        };
        HOLE_CONFIGS
            .iter()
            .find(|(n, _)| *n == key)
            .map(|(_, v)| Geometry::from_degrees(*v))
            .ok_or_else(|| {
                Error::input(format!(
                    "unknown geometry preset '{name}' (known: {})",
                    GEOMETRY_PRESETS.join(", ")
                ))
            })
    }

    /// From the 11 numbers with the four angles in degrees (R1 R2 R3 R4 m, β2 β3 deg, r1 r2 r3
    /// m, α2 α3 deg), as hole tables give them; no validation.
    pub fn from_degrees(v: [f64; 11]) -> Geometry {
        let mut a = v;
        for i in [4, 5, 9, 10] {
            a[i] = a[i].to_radians();
        }
        Geometry::from_array(a)
    }

    /// The 11 numbers with the four angles in degrees (see [`Geometry::from_degrees`]).
    pub fn to_degrees(&self) -> [f64; 11] {
        let mut a = self.to_array();
        for i in [4, 5, 9, 10] {
            a[i] = a[i].to_degrees();
        }
        a
    }

    /// Cast to another number type (e.g. a dual number with zero derivative part).
    pub fn cast<T: Scalar>(&self) -> Geometry<T> {
        Geometry::from_array(self.to_array().map(T::from_f64))
    }

    /// Check the layout: finite numbers and positive radii; the message names the field.
    pub fn validate(&self) -> Result<()> {
        for (v, name) in self.to_array().iter().zip(GEOMETRY_NAMES) {
            if !v.is_finite() {
                return Err(Error::input(format!(
                    "geometry {name}: {v} is not a finite number"
                )));
            }
        }
        for (i, (v, name)) in self.to_array().iter().zip(GEOMETRY_NAMES).enumerate() {
            let angle = matches!(i, 4 | 5 | 9 | 10);
            if angle && v.abs() > std::f64::consts::TAU {
                return Err(Error::input(format!(
                    "geometry {name}: {v} rad is outside ±2π: angles are in radians (degrees typed as radians?)"
                )));
            }
            // Limbs 2 and 3 are anchored on their own halves of each platform (as the hole
            // catalogues are): a negative angle would mirror limb 2 onto limb 3's side.
            if angle && !(0.0..=std::f64::consts::PI).contains(v) {
                return Err(Error::input(format!(
                    "geometry {name}: {} rad ({}°) is outside [0, π]: each of limbs 2 and 3 is \
                     anchored on its own half of the platform, at an angle from 0 to 180°",
                    crate::text::number(*v),
                    crate::text::fixed(v.to_degrees(), 1)
                )));
            }
            if !angle && v.abs() > 10.0 {
                return Err(Error::input(format!(
                    "geometry {name}: {} m is not plausible for this robot (|{name}| ≤ 10 m)",
                    crate::text::number(*v)
                )));
            }
        }
        // A radius near zero puts a limb's anchor on the axis: Φx is singular everywhere and
        // the forces undefined at every sample.
        for (i, r) in self.base_radius.iter().enumerate() {
            if *r < MIN_RADIUS_M {
                return Err(Error::input(format!(
                    "geometry R{}: base radius must be at least {} mm, got {} m",
                    i + 1,
                    MIN_RADIUS_M * 1e3,
                    crate::text::number(*r)
                )));
            }
        }
        for (i, r) in self.platform_radius.iter().enumerate() {
            if *r < MIN_RADIUS_M {
                return Err(Error::input(format!(
                    "geometry r{}: platform radius must be at least {} mm, got {} m",
                    i + 1,
                    MIN_RADIUS_M * 1e3,
                    crate::text::number(*r)
                )));
            }
        }
        Ok(())
    }

    /// The 7-variable form, when R1 = R2 = R3 and r1 = r2 = r3 (within 1e-12 m).
    pub fn to_design7(&self) -> Option<Design7> {
        let [a, b, c] = self.base_radius;
        let [p, q, r] = self.platform_radius;
        let same = |x: f64, y: f64| (x - y).abs() <= 1e-12;
        (same(a, b) && same(a, c) && same(p, q) && same(p, r)).then_some(Design7 {
            base_radius: a,
            platform_radius: p,
            strut_offset: self.strut_offset,
            beta_fd: self.beta2,
            beta_fi: self.beta3,
            beta_md: self.alpha2,
            beta_mi: self.alpha3,
        })
    }

    /// Apply `name=value` assignments (comma-separated), the command line's form of
    /// [`LayoutChanges`](crate::robot::LayoutChanges): names the 11 (`R1`..`alpha3`) or the
    /// paper's 7 (`R`, `Rm`, `ds`, `betaFD`, `betaFI`, `betaMD`, `betaMI`; Greek `β` accepted);
    /// lengths in m, angles in rad, or in degrees with a `deg` suffix (`betaFD=90deg`).
    pub fn apply_assignments(&mut self, spec: &str) -> Result<()> {
        self.apply_changes(&spec.parse()?);
        Ok(())
    }

    /// Parse the 11 numbers `R1,R2,R3,R4,β2,β3,r1,r2,r3,α2,α3` (m and rad).
    pub fn from_values(spec: &str) -> Result<Geometry> {
        let v = crate::robot::parse_list::<11>(spec, "geometry values")?;
        let g = Geometry::from_array(v);
        g.validate()?;
        Ok(g)
    }

    /// Parse a geometry TOML file: either `preset = "cf1"`, an `[anchors]` table with the 11
    /// numbers (`R1_m` .. `R4_m`, `beta2_deg`, `beta3_deg`, `r1_m` .. `r3_m`, `alpha2_deg`,
    /// `alpha3_deg`), or a `[design]` table with the paper's 7 (`R_m`, `Rm_m`, `ds_m`,
    /// `beta_FD_deg`, `beta_FI_deg`, `beta_MD_deg`, `beta_MI_deg`).
    pub fn from_toml_str(text: &str, source: &str) -> Result<Geometry> {
        Geometry::from_toml_str_with(text, source, &Geometry::preset)
    }

    /// [`Geometry::from_toml_str`] with `preset = "…"` resolved by `preset` (a robot's own
    /// hole configurations, see [`crate::robot::Robot::layout`]).
    pub fn from_toml_str_with(
        text: &str,
        source: &str,
        preset: &dyn Fn(&str) -> Result<Geometry>,
    ) -> Result<Geometry> {
        let file: GeometryFile =
            toml::from_str(text).map_err(|e| crate::error::toml_error(text, source, &e))?;
        let given = [
            file.preset.is_some(),
            file.anchors.is_some(),
            file.design.is_some(),
        ];
        if given.iter().filter(|g| **g).count() != 1 {
            return Err(Error::input(format!(
                "{source}: give exactly one of `preset`, `[anchors]` or `[design]`"
            )));
        }
        let g = if let Some(p) = file.preset {
            preset(&p).map_err(|e| Error::input(format!("{source}: {e}")))?
        } else if let Some(a) = file.anchors {
            Geometry::from_array([
                a.r1_base,
                a.r2_base,
                a.r3_base,
                a.r4_base,
                a.beta2_deg.to_radians(),
                a.beta3_deg.to_radians(),
                a.r1_platform,
                a.r2_platform,
                a.r3_platform,
                a.alpha2_deg.to_radians(),
                a.alpha3_deg.to_radians(),
            ])
        } else if let Some(d) = file.design {
            Design7 {
                base_radius: d.r_m,
                platform_radius: d.rm_m,
                strut_offset: d.ds_m,
                beta_fd: d.beta_fd_deg.to_radians(),
                beta_fi: d.beta_fi_deg.to_radians(),
                beta_md: d.beta_md_deg.to_radians(),
                beta_mi: d.beta_mi_deg.to_radians(),
            }
            .geometry()
        } else {
            unreachable!("exactly one of the three was counted above")
        };
        g.validate()
            .map_err(|e| Error::input(format!("{source}: {e}")))?;
        Ok(g)
    }

    /// The geometry as a TOML `[anchors]` file (lengths in m, angles in degrees).
    pub fn to_toml_string(&self) -> String {
        let a = AnchorsTable {
            r1_base: self.base_radius[0],
            r2_base: self.base_radius[1],
            r3_base: self.base_radius[2],
            r4_base: self.strut_offset,
            beta2_deg: self.beta2.to_degrees(),
            beta3_deg: self.beta3.to_degrees(),
            r1_platform: self.platform_radius[0],
            r2_platform: self.platform_radius[1],
            r3_platform: self.platform_radius[2],
            alpha2_deg: self.alpha2.to_degrees(),
            alpha3_deg: self.alpha3.to_degrees(),
        };
        let file = GeometryFile {
            preset: None,
            anchors: Some(a),
            design: None,
        };
        toml::to_string_pretty(&file).expect("a geometry always serializes")
    }
}

/// Serialized as the 11 numbers in the order of [`GEOMETRY_NAMES`] (m and rad), as JSON output
/// calls `geometry`; deserializing validates them.
impl Serialize for Geometry<f64> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        self.to_array().serialize(s)
    }
}

impl schemars::JsonSchema for Geometry<f64> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        "Geometry".into()
    }
    fn json_schema(g: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let mut s = <[f64; 11]>::json_schema(g);
        s.insert(
            "description".into(),
            format!(
                "A layout: the 11 numbers {} (m and rad)",
                GEOMETRY_NAMES.join(", ")
            )
            .into(),
        );
        s
    }
}

impl<'de> Deserialize<'de> for Geometry<f64> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let a = <[f64; 11]>::deserialize(d)?;
        let g = Geometry::from_array(a);
        g.validate().map_err(serde::de::Error::custom)?;
        Ok(g)
    }
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct GeometryFile {
    #[serde(skip_serializing_if = "Option::is_none")]
    preset: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    anchors: Option<AnchorsTable>,
    #[serde(skip_serializing_if = "Option::is_none")]
    design: Option<DesignTable>,
}

#[derive(Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct AnchorsTable {
    #[serde(rename = "R1_m")]
    r1_base: f64,
    #[serde(rename = "R2_m")]
    r2_base: f64,
    #[serde(rename = "R3_m")]
    r3_base: f64,
    #[serde(rename = "R4_m")]
    r4_base: f64,
    beta2_deg: f64,
    beta3_deg: f64,
    #[serde(rename = "r1_m")]
    r1_platform: f64,
    #[serde(rename = "r2_m")]
    r2_platform: f64,
    #[serde(rename = "r3_m")]
    r3_platform: f64,
    alpha2_deg: f64,
    alpha3_deg: f64,
}

#[derive(Debug, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
struct DesignTable {
    #[serde(rename = "R_m")]
    r_m: f64,
    #[serde(rename = "Rm_m")]
    rm_m: f64,
    ds_m: f64,
    #[serde(rename = "beta_FD_deg")]
    beta_fd_deg: f64,
    #[serde(rename = "beta_FI_deg")]
    beta_fi_deg: f64,
    #[serde(rename = "beta_MD_deg")]
    beta_md_deg: f64,
    #[serde(rename = "beta_MI_deg")]
    beta_mi_deg: f64,
}

/// The paper's 7 design variables (R, Rm, ds, β_FD, β_FI, β_MD, β_MI), m and rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Design7<T = f64> {
    /// R: radius of the base circle carrying limbs 1-3 (m).
    #[serde(rename = "R_m")]
    pub base_radius: T,
    /// Rm: radius of the platform circle carrying limbs 1-3 (m).
    #[serde(rename = "Rm_m")]
    pub platform_radius: T,
    /// ds: X offset of limb 4's base joint (m).
    #[serde(rename = "ds_m")]
    pub strut_offset: T,
    /// β_FD: base angle of limb 2 (rad).
    #[serde(rename = "beta_FD_rad")]
    pub beta_fd: T,
    /// β_FI: base angle of limb 3 (rad).
    #[serde(rename = "beta_FI_rad")]
    pub beta_fi: T,
    /// β_MD: platform angle of limb 2 (rad).
    #[serde(rename = "beta_MD_rad")]
    pub beta_md: T,
    /// β_MI: platform angle of limb 3 (rad).
    #[serde(rename = "beta_MI_rad")]
    pub beta_mi: T,
}

/// Names of the 7 design variables, in the order of [`Design7::to_array`].
pub const DESIGN7_NAMES: [&str; 7] = ["R", "Rm", "ds", "beta_FD", "beta_FI", "beta_MD", "beta_MI"];

/// The paper's bounds (16) on the 7 variables, in the order of [`DESIGN7_NAMES`] (m, rad).
pub const DESIGN7_BOUNDS: [(f64, f64); 7] = [
    (0.20, 0.50),
    (0.15, 0.30),
    (-0.15, 0.15),
    (0.10, std::f64::consts::PI),
    (0.10, std::f64::consts::PI),
    (0.10, std::f64::consts::PI),
    (0.10, std::f64::consts::PI),
];

impl<T: Scalar> Design7<T> {
    /// The 11-number layout of this design.
    pub fn geometry(&self) -> Geometry<T> {
        Geometry {
            base_radius: [self.base_radius; 3],
            strut_offset: self.strut_offset,
            beta2: self.beta_fd,
            beta3: self.beta_fi,
            platform_radius: [self.platform_radius; 3],
            alpha2: self.beta_md,
            alpha3: self.beta_mi,
        }
    }

    /// The 7 numbers in the order of [`DESIGN7_NAMES`].
    pub fn to_array(&self) -> [T; 7] {
        [
            self.base_radius,
            self.platform_radius,
            self.strut_offset,
            self.beta_fd,
            self.beta_fi,
            self.beta_md,
            self.beta_mi,
        ]
    }

    /// From the 7 numbers in the order of [`DESIGN7_NAMES`].
    pub fn from_array(v: [T; 7]) -> Self {
        Design7 {
            base_radius: v[0],
            platform_radius: v[1],
            strut_offset: v[2],
            beta_fd: v[3],
            beta_fi: v[4],
            beta_md: v[5],
            beta_mi: v[6],
        }
    }

    /// Split into the 4 base variables and the 3 mobile-platform ones.
    pub fn split(&self) -> (Design4<T>, MobilePlatform<T>) {
        (
            Design4 {
                base_radius: self.base_radius,
                strut_offset: self.strut_offset,
                beta_fd: self.beta_fd,
                beta_fi: self.beta_fi,
            },
            MobilePlatform {
                platform_radius: self.platform_radius,
                beta_md: self.beta_md,
                beta_mi: self.beta_mi,
            },
        )
    }
}

/// The paper's 4-variable stage: the base variables (R, ds, β_FD, β_FI), m and rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Design4<T = f64> {
    /// R (m).
    #[serde(rename = "R_m")]
    pub base_radius: T,
    /// ds (m).
    #[serde(rename = "ds_m")]
    pub strut_offset: T,
    /// β_FD (rad).
    #[serde(rename = "beta_FD_rad")]
    pub beta_fd: T,
    /// β_FI (rad).
    #[serde(rename = "beta_FI_rad")]
    pub beta_fi: T,
}

/// Names of the 4 base variables, in the order of [`Design4::to_array`].
pub const DESIGN4_NAMES: [&str; 4] = ["R", "ds", "beta_FD", "beta_FI"];

/// The mobile-platform variables (Rm, β_MD, β_MI) held fixed in the 4-variable stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct MobilePlatform<T = f64> {
    /// Rm (m).
    #[serde(rename = "Rm_m")]
    pub platform_radius: T,
    /// β_MD (rad).
    #[serde(rename = "beta_MD_rad")]
    pub beta_md: T,
    /// β_MI (rad).
    #[serde(rename = "beta_MI_rad")]
    pub beta_mi: T,
}

impl MobilePlatform {
    /// The paper's median mobile platform of its stage 1 (Rm = 0.23 m, β_MD = 90°, β_MI = 100°):
    /// the default fixed platform of a lone 4-variable optimization.
    pub fn paper_median() -> MobilePlatform {
        MobilePlatform {
            platform_radius: 0.23,
            beta_md: 90f64.to_radians(),
            beta_mi: 100f64.to_radians(),
        }
    }
}

impl<T: Scalar> Design4<T> {
    /// Join with a mobile platform into the 7-variable design.
    pub fn with_mobile(&self, m: &MobilePlatform<T>) -> Design7<T> {
        Design7 {
            base_radius: self.base_radius,
            platform_radius: m.platform_radius,
            strut_offset: self.strut_offset,
            beta_fd: self.beta_fd,
            beta_fi: self.beta_fi,
            beta_md: m.beta_md,
            beta_mi: m.beta_mi,
        }
    }

    /// The 4 numbers in the order of [`DESIGN4_NAMES`].
    pub fn to_array(&self) -> [T; 4] {
        [
            self.base_radius,
            self.strut_offset,
            self.beta_fd,
            self.beta_fi,
        ]
    }

    /// From the 4 numbers in the order of [`DESIGN4_NAMES`].
    pub fn from_array(v: [T; 4]) -> Self {
        Design4 {
            base_radius: v[0],
            strut_offset: v[1],
            beta_fd: v[2],
            beta_fi: v[3],
        }
    }
}

/// The paper's 7 variables by name (m, rad), as JSON output calls `design`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct NamedDesign {
    /// R (m).
    #[serde(rename = "R")]
    pub r: f64,
    /// Rm (m).
    #[serde(rename = "Rm")]
    pub rm: f64,
    /// ds (m).
    pub ds: f64,
    /// β_FD (rad).
    #[serde(rename = "beta_FD")]
    pub beta_fd: f64,
    /// β_FI (rad).
    #[serde(rename = "beta_FI")]
    pub beta_fi: f64,
    /// β_MD (rad).
    #[serde(rename = "beta_MD")]
    pub beta_md: f64,
    /// β_MI (rad).
    #[serde(rename = "beta_MI")]
    pub beta_mi: f64,
}

impl From<Design7> for NamedDesign {
    fn from(d: Design7) -> Self {
        NamedDesign {
            r: d.base_radius,
            rm: d.platform_radius,
            ds: d.strut_offset,
            beta_fd: d.beta_fd,
            beta_fi: d.beta_fi,
            beta_md: d.beta_md,
            beta_mi: d.beta_mi,
        }
    }
}

/// The active layout for `pkm geometry show --json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GeometryReport {
    /// The layout's name.
    pub label: String,
    /// The 11 numbers (m, rad).
    pub geometry: Geometry,
    /// Their names, in order.
    pub geometry_names: Vec<String>,
    /// The paper's 7 variables, when the layout is in that family.
    pub design7: Option<NamedDesign>,
}

impl GeometryReport {
    /// The report of `g`, named `label`.
    pub fn new(label: &str, g: &Geometry) -> Self {
        GeometryReport {
            label: label.to_string(),
            geometry: *g,
            geometry_names: GEOMETRY_NAMES.iter().map(|s| s.to_string()).collect(),
            design7: g.to_design7().map(NamedDesign::from),
        }
    }
}

/// Named layouts, serialized as a JSON object keyed by name in order (`pkm geometry list`).
#[derive(Debug, Clone, PartialEq)]
pub struct PresetList(pub Vec<(String, Geometry)>);

impl PresetList {
    /// A robot's hole configurations, in order.
    pub fn of(robot: &crate::robot::Robot) -> Self {
        PresetList(
            robot
                .layouts
                .hole_configs_deg
                .iter()
                .map(|(n, v)| (n.clone(), Geometry::from_degrees(*v)))
                .collect(),
        )
    }

    /// The lab's hole configurations CF0-CF8 of the 3UPS-RPU.
    pub fn builtin() -> Self {
        PresetList(
            HOLE_CONFIGS
                .iter()
                .filter_map(|(n, _)| Geometry::preset(n).ok().map(|g| (n.to_string(), g)))
                .collect(),
        )
    }
}

impl Serialize for PresetList {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, g) in &self.0 {
            m.serialize_entry(k, g)?;
        }
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn presets_hold_the_lab_table() {
        let cf1 = Geometry::preset("CF1").unwrap();
        assert_eq!(cf1.strut_offset, 0.15);
        assert!((cf1.beta2 - PI / 2.0).abs() < 1e-15);
        assert!((cf1.alpha3 - PI / 2.0).abs() < 1e-15);
        assert_eq!(cf1.platform_radius, [0.30; 3]);
        assert_eq!(
            Geometry::preset("original").unwrap(),
            Geometry::preset("cf0").unwrap()
        );
        let e = Geometry::preset("cf9").unwrap_err().to_string();
        assert!(e.contains("cf9") && e.contains("cf8"), "{e}");
    }

    #[test]
    fn design_families_convert_both_ways() {
        let cf0 = Geometry::preset("cf0").unwrap();
        let d7 = cf0.to_design7().unwrap();
        assert_eq!(d7.base_radius, 0.40);
        assert_eq!(d7.platform_radius, 0.20);
        assert!((d7.beta_fd - 50f64.to_radians()).abs() < 1e-15);
        assert_eq!(d7.geometry(), cf0);
        let (d4, m) = d7.split();
        assert_eq!(d4.with_mobile(&m), d7);
        assert_eq!(Design7::from_array(d7.to_array()), d7);
        assert_eq!(Design4::from_array(d4.to_array()), d4);
        let mut g = cf0;
        g.base_radius[1] = 0.3;
        assert!(g.to_design7().is_none());
    }

    #[test]
    fn anchors_follow_the_model_table() {
        let g = Geometry::preset("cf0").unwrap();
        let a = g.base_anchors();
        let p = g.platform_anchors();
        assert_eq!(a[0], Vector3::new(-0.4, 0.0, 0.0));
        assert!(
            (a[1]
                - Vector3::new(
                    0.4 * 50f64.to_radians().cos(),
                    0.4 * 50f64.to_radians().sin(),
                    0.0
                ))
            .norm()
                < 1e-15
        );
        assert!(a[2].y < 0.0 && p[2].y < 0.0 && p[1].y > 0.0);
        assert_eq!(p[3], Vector3::zeros());
    }

    #[test]
    fn assignments_and_values() {
        let mut g = Geometry::preset("cf1").unwrap();
        g.apply_assignments("R=0.3, betaFD=60deg, Rm=0.2, r2=0.25, R4=0.12")
            .unwrap();
        // ds and R4 are one number: setting it twice is refused, not won by the last.
        let e = Geometry::preset("cf1")
            .unwrap()
            .apply_assignments("ds=0.1, R4=0.12")
            .unwrap_err()
            .to_string();
        assert!(e.contains("sets R4 again after 'ds=0.1'"), "{e}");
        assert_eq!(g.base_radius, [0.3; 3]);
        assert_eq!(g.strut_offset, 0.12);
        assert!((g.beta2 - 60f64.to_radians()).abs() < 1e-15);
        assert_eq!(g.platform_radius, [0.2, 0.25, 0.2]);
        assert!(g
            .apply_assignments("foo=1")
            .unwrap_err()
            .to_string()
            .contains("foo"));
        assert!(g
            .apply_assignments("R=abc")
            .unwrap_err()
            .to_string()
            .contains("R"));
        assert!(g.apply_assignments("R=1deg").is_err());
        // Separators do not change the case: r_1 is the platform's r1, R_1 the base's R1.
        let mut h = Geometry::preset("cf1").unwrap();
        h.apply_assignments("r_1=0.33, R-2=0.31, beta_FD=1.0")
            .unwrap();
        assert_eq!(h.platform_radius[0], 0.33);
        assert_eq!(h.base_radius, [0.40, 0.31, 0.40]);
        assert_eq!(h.beta2, 1.0);
        let json = serde_json::to_string(&h).unwrap();
        let back: Geometry = serde_json::from_str(&json).unwrap();
        assert_eq!(back, h);
        assert!(serde_json::from_str::<Geometry>("[1,2,3]").is_err());
        assert!(
            serde_json::from_str::<Geometry>("[0.4,0.4,-0.4,0.15,1,1,0.3,0.3,0.3,1,1]").is_err()
        );
        let v =
            Geometry::from_values("0.4,0.4,0.4,0.15,1.5707963,0.7,0.3,0.3,0.3,0.87266,1.5707963")
                .unwrap();
        assert!((v.beta3 - 0.7).abs() < 1e-15);
        assert!(Geometry::from_values("1,2,3").is_err());
        let e = Geometry::from_values("0.4,0.4,-0.4,0.15,1,1,0.3,0.3,0.3,1,1").unwrap_err();
        assert!(e.to_string().contains("R3"), "{e}");
    }

    #[test]
    fn geometry_files() {
        let cf3 = Geometry::preset("cf3").unwrap();
        let back = Geometry::from_toml_str(&cf3.to_toml_string(), "g.toml").unwrap();
        for (a, b) in cf3.to_array().iter().zip(back.to_array()) {
            assert!((a - b).abs() < 1e-12);
        }
        let d = "[design]\nR_m = 0.4\nRm_m = 0.2\nds_m = 0.0\nbeta_FD_deg = 50\nbeta_FI_deg = 40\nbeta_MD_deg = 30\nbeta_MI_deg = 40\n";
        let g = Geometry::from_toml_str(d, "d.toml").unwrap();
        assert!((g.beta3 - Geometry::preset("cf0").unwrap().beta3).abs() < 1e-15);
        assert_eq!(
            Geometry::from_toml_str("preset = \"cf2\"", "p.toml").unwrap(),
            Geometry::preset("cf2").unwrap()
        );
        let e = Geometry::from_toml_str("[design]\nR_m = 0.4\n", "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.toml:"), "{e}");
        let e = Geometry::from_toml_str(&d.replace("Rm_m = 0.2", "Rm_m = 0.0"), "z.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("r1"), "{e}");
    }
}
