//! Hole catalogues: the positions bored for each anchor on the base and on the mobile platform,
//! and the named configurations they form.
//!
//! An anchor may be moved to any hole bored for its limb on its platform, so a catalogue allows
//! every combination of one hole per anchor (mix and match), not only its named
//! configurations. The seven anchors ([`Slot`]) and what a hole of each is:
//!
//! | slot | hole | on the platform |
//! |---|---|---|
//! | base limb 1 | radius R1 (m) | (−R1, 0) |
//! | base limb 2 | (R2 m, β2 deg) | R2·(cos β2, sin β2) |
//! | base limb 3 | (R3 m, β3 deg) | R3·(cos β3, −sin β3) |
//! | base limb 4 | offset R4 = ds (m), signed | (ds, 0) |
//! | mobile limb 1 | radius r1 (m) | (−r1, 0) |
//! | mobile limb 2 | (r2 m, α2 deg) | r2·(cos α2, sin α2) |
//! | mobile limb 3 | (r3 m, α3 deg) | r3·(cos α3, −sin α3) |
//!
//! Limb 4's platform joint is the platform origin: it has no holes to choose.

use crate::error::{Error, Result};
use crate::robot::Geometry;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use toml::Spanned;

/// Largest number of holes of one anchor (a grid included).
pub const MAX_HOLES_PER_ANCHOR: usize = 100_000;

/// Largest number of layouts (mix-and-match combinations) of a catalogue searched exactly.
pub const MAX_LAYOUTS: f64 = 1e9;

/// Two holes closer than this (m, and the same in degrees for angles) are the same hole.
const SAME_HOLE: f64 = 1e-9;

/// One of the seven anchors whose hole can be chosen.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Slot {
    /// Limb 1's base joint, on the −x axis.
    Base1,
    /// Limb 2's base joint.
    Base2,
    /// Limb 3's base joint.
    Base3,
    /// Limb 4's base hinge, along x.
    Base4,
    /// Limb 1's platform joint, on the platform's −x axis.
    Mobile1,
    /// Limb 2's platform joint.
    Mobile2,
    /// Limb 3's platform joint.
    Mobile3,
}

/// The seven slots in their fixed order (the order of a layout's hole indices).
pub const SLOTS: [Slot; 7] = [
    Slot::Base1,
    Slot::Base2,
    Slot::Base3,
    Slot::Base4,
    Slot::Mobile1,
    Slot::Mobile2,
    Slot::Mobile3,
];

/// Which platform a hole is bored in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Platform {
    /// The fixed base.
    Base,
    /// The mobile platform.
    Mobile,
}

impl Slot {
    /// The platform it is on.
    pub fn platform(&self) -> Platform {
        match self {
            Slot::Base1 | Slot::Base2 | Slot::Base3 | Slot::Base4 => Platform::Base,
            _ => Platform::Mobile,
        }
    }

    /// Its limb (1-4).
    pub fn limb(&self) -> usize {
        match self {
            Slot::Base1 | Slot::Mobile1 => 1,
            Slot::Base2 | Slot::Mobile2 => 2,
            Slot::Base3 | Slot::Mobile3 => 3,
            Slot::Base4 => 4,
        }
    }

    /// True when its holes have an angle (limbs 2 and 3).
    pub fn has_angle(&self) -> bool {
        matches!(self.limb(), 2 | 3)
    }

    /// The key in a catalogue file, e.g. `base.limb2`.
    pub fn key(&self) -> String {
        let side = match self.platform() {
            Platform::Base => "base",
            Platform::Mobile => "mobile",
        };
        format!("{side}.limb{}", self.limb())
    }

    /// The slot of a platform and limb.
    pub fn of(platform: Platform, limb: usize) -> Option<Slot> {
        SLOTS
            .iter()
            .copied()
            .find(|s| s.platform() == platform && s.limb() == limb)
    }

    /// The hole of this slot in a layout.
    pub fn hole_of(&self, g: &Geometry) -> Hole {
        let a = g.to_array();
        let (r, angle) = match self {
            Slot::Base1 => (a[0], None),
            Slot::Base2 => (a[1], Some(a[4])),
            Slot::Base3 => (a[2], Some(a[5])),
            Slot::Base4 => (a[3], None),
            Slot::Mobile1 => (a[6], None),
            Slot::Mobile2 => (a[7], Some(a[9])),
            Slot::Mobile3 => (a[8], Some(a[10])),
        };
        Hole {
            radius_m: r,
            angle_deg: angle.map(f64::to_degrees),
        }
    }

    /// Put `hole` into the layout's numbers (m, rad, in the order of
    /// [`crate::robot::GEOMETRY_NAMES`]).
    pub fn set(&self, a: &mut [f64; 11], hole: &Hole) {
        let angle = hole.angle_deg.unwrap_or(0.0).to_radians();
        match self {
            Slot::Base1 => a[0] = hole.radius_m,
            Slot::Base2 => (a[1], a[4]) = (hole.radius_m, angle),
            Slot::Base3 => (a[2], a[5]) = (hole.radius_m, angle),
            Slot::Base4 => a[3] = hole.radius_m,
            Slot::Mobile1 => a[6] = hole.radius_m,
            Slot::Mobile2 => (a[7], a[9]) = (hole.radius_m, angle),
            Slot::Mobile3 => (a[8], a[10]) = (hole.radius_m, angle),
        }
    }
}

/// A bored (or candidate) hole: its radius (limb 4's base: the signed offset ds along x) and,
/// for limbs 2 and 3, its angle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Hole {
    /// Radius from the platform's centre (m); for limb 4's base hinge, the offset ds along x.
    pub radius_m: f64,
    /// Angle (deg), limbs 2 and 3 only.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub angle_deg: Option<f64>,
}

impl Hole {
    /// Its position (x, y) on its platform (m), for `slot`.
    pub fn position(&self, slot: Slot) -> [f64; 2] {
        let r = self.radius_m;
        let a = self.angle_deg.unwrap_or(0.0).to_radians();
        match slot.limb() {
            1 => [-r, 0.0],
            2 => [r * a.cos(), r * a.sin()],
            3 => [r * a.cos(), -r * a.sin()],
            _ => [r, 0.0],
        }
    }

    fn same(&self, other: &Hole) -> bool {
        (self.radius_m - other.radius_m).abs() < SAME_HOLE
            && match (self.angle_deg, other.angle_deg) {
                (Some(a), Some(b)) => (a - b).abs() < SAME_HOLE * 1e3,
                (None, None) => true,
                _ => false,
            }
    }

    /// `0.40 m` or `(0.40 m, 90°)`.
    pub fn describe(&self) -> String {
        match self.angle_deg {
            Some(a) => format!("({} m, {}°)", self.radius_m, a),
            None => format!("{} m", self.radius_m),
        }
    }
}

/// How far holes may lie from a platform's centre: the platforms' size.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Extent {
    /// Largest radius of a base hole of limbs 1-3 (m).
    #[serde(default = "Extent::default_base")]
    pub base_radius_max_m: f64,
    /// Largest radius of a mobile-platform hole (m).
    #[serde(default = "Extent::default_mobile")]
    pub mobile_radius_max_m: f64,
    /// Largest |ds| of limb 4's base hinge (m).
    #[serde(default = "Extent::default_ds")]
    pub strut_offset_max_m: f64,
}

impl Extent {
    fn default_base() -> f64 {
        0.50
    }
    fn default_mobile() -> f64 {
        0.30
    }
    fn default_ds() -> f64 {
        0.15
    }
}

impl Default for Extent {
    /// The paper's bounds (16): base radii up to 0.50 m, platform radii up to 0.30 m, |ds| up
    /// to 0.15 m.
    fn default() -> Self {
        Extent {
            base_radius_max_m: Self::default_base(),
            mobile_radius_max_m: Self::default_mobile(),
            strut_offset_max_m: Self::default_ds(),
        }
    }
}

/// A hole catalogue: the holes of each of the seven anchors and the named configurations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Catalogue {
    /// Its name (`built` for the lab's).
    pub name: String,
    /// The holes of each slot, in the order of [`SLOTS`].
    pub holes: [Vec<Hole>; 7],
    /// Named configurations: one hole index per slot.
    pub configurations: Vec<(String, [usize; 7])>,
    /// The platforms' size the holes were checked against.
    pub extent: Extent,
}

impl Catalogue {
    /// `built`: the holes bored on the lab's robot for CF0-CF8, each anchor at any position its
    /// limb has in one of them (4 × 7 × 7 × 2 × 4 × 9 × 8 = 112,896 layouts).
    pub fn built() -> Catalogue {
        Catalogue::built_for(&crate::robot::Robot::upv_3ups_rpu())
    }

    /// `built` for a robot: every hole of its hole configurations (the 3UPS-RPU's CF0-CF8 give
    /// [`Catalogue::built`]; the 5p's CF1-CF8 give 1 × 7 × 7 × 1 × 1 × 1 × 1 = 49 layouts).
    pub fn built_for(robot: &crate::robot::Robot) -> Catalogue {
        let mut holes: [Vec<Hole>; 7] = Default::default();
        let mut configurations = Vec::new();
        for (name, v) in &robot.layouts.hole_configs_deg {
            let g = Geometry::from_degrees(*v);
            let mut idx = [0usize; 7];
            for (s, slot) in SLOTS.iter().enumerate() {
                let h = slot.hole_of(&g);
                // Presets are typed in whole degrees: round away the radian round trip.
                let h = Hole {
                    radius_m: h.radius_m,
                    angle_deg: h.angle_deg.map(|a| (a * 1e9).round() / 1e9),
                };
                idx[s] = match holes[s].iter().position(|o| o.same(&h)) {
                    Some(i) => i,
                    None => {
                        holes[s].push(h);
                        holes[s].len() - 1
                    }
                };
            }
            configurations.push((name.to_string(), idx));
        }
        Catalogue {
            name: "built".into(),
            holes,
            configurations,
            extent: Extent::of(robot),
        }
    }

    /// The number of layouts (one hole per slot), as a float: it may be huge.
    pub fn layouts(&self) -> f64 {
        self.holes.iter().map(|h| h.len() as f64).product()
    }

    /// The layout of hole indices `idx` (one per slot).
    pub fn geometry(&self, idx: &[usize; 7]) -> Geometry {
        let mut a = [0.0; 11];
        for (s, slot) in SLOTS.iter().enumerate() {
            slot.set(&mut a, &self.holes[s][idx[s]]);
        }
        Geometry::from_array(a)
    }

    /// The named configuration that is exactly this layout, if any.
    pub fn configuration_of(&self, idx: &[usize; 7]) -> Option<&str> {
        self.configurations
            .iter()
            .find(|(_, c)| c == idx)
            .map(|(n, _)| n.as_str())
    }

    /// The configurations that use hole `i` of slot `s`.
    pub fn configurations_using(&self, s: usize, i: usize) -> Vec<String> {
        self.configurations
            .iter()
            .filter(|(_, c)| c[s] == i)
            .map(|(n, _)| n.clone())
            .collect()
    }

    /// The hole index of `slot` that `g` uses, if it is one of the catalogue's.
    pub fn index_of(&self, s: usize, hole: &Hole) -> Option<usize> {
        self.holes[s].iter().position(|h| h.same(hole))
    }

    /// Check the catalogue: every anchor has holes, none twice, all on their platform, and not
    /// so many layouts that an exact search is out of reach. Messages name the key.
    pub fn validate(&self) -> Result<()> {
        self.validate_holes()?;
        let n = self.layouts();
        if n > MAX_LAYOUTS {
            return Err(Error::input(format!(
                "{}: {n:.3e} layouts, more than the {MAX_LAYOUTS:e} an exact search covers",
                self.name
            )));
        }
        Ok(())
    }

    /// Check the holes alone (every anchor has holes, none twice, all on their platform): a
    /// grid of candidate new holes is never searched whole, so its layouts are not counted.
    pub fn validate_holes(&self) -> Result<()> {
        for (s, slot) in SLOTS.iter().enumerate() {
            validate_holes(*slot, &self.holes[s], &self.extent, &slot.key())?;
        }
        Ok(())
    }

    /// Parse a catalogue file (see GUIDE.md): `[base]` and `[mobile]` tables with `limb1`,
    /// `limb2`, `limb3` (and `limb4` on the base), each a list of holes or a grid, an optional
    /// `[configurations]` table of 11-number layouts (m and deg, in the order of
    /// [`crate::robot::GEOMETRY_NAMES`]) and an optional `[extent]`. Errors name the file, the
    /// line and the key.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Catalogue> {
        let file: CatalogueFile =
            toml::from_str(text).map_err(|e| crate::error::toml_error(text, source, &e))?;
        let extent = file.extent.unwrap_or_default();
        for (v, key) in [
            (extent.base_radius_max_m, "extent.base_radius_max_m"),
            (extent.mobile_radius_max_m, "extent.mobile_radius_max_m"),
            (extent.strut_offset_max_m, "extent.strut_offset_max_m"),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 2.0) {
                return Err(Error::input(format!(
                    "{source}: {key}: must be a positive number of metres up to 2, got {v}"
                )));
            }
        }
        let mut holes: [Vec<Hole>; 7] = Default::default();
        for (s, slot) in SLOTS.iter().enumerate() {
            let side = match slot.platform() {
                Platform::Base => file.base.as_ref(),
                Platform::Mobile => file.mobile.as_ref(),
            };
            let entry = side.and_then(|t| match slot.limb() {
                1 => t.limb1.as_ref(),
                2 => t.limb2.as_ref(),
                3 => t.limb3.as_ref(),
                _ => t.limb4.as_ref(),
            });
            let key = slot.key();
            let Some(entry) = entry else {
                return Err(Error::input(format!(
                    "{source}: {key}: missing (every anchor needs at least one hole)"
                )));
            };
            let at = location(text, source, entry.span().start);
            let h = parse_holes(*slot, entry.get_ref())
                .map_err(|e| Error::input(format!("{at}: {key}: {e}")))?;
            validate_holes(*slot, &h, &extent, &key)
                .map_err(|e| Error::input(format!("{at}: {e}")))?;
            holes[s] = h;
        }
        // Degrees typed as radians (1.5708 for 90°) would pass the range checks as angles of a
        // few degrees: refuse a catalogue whose every hole angle is that small.
        let angles: Vec<f64> = holes.iter().flatten().filter_map(|h| h.angle_deg).collect();
        if !angles.is_empty() && angles.iter().all(|a| a.abs() <= std::f64::consts::PI) {
            return Err(Error::input(format!(
                "{source}: every hole angle is at most {:.2}°: these look like radians, and a catalogue gives its angles in degrees (90, not 1.5708)",
                std::f64::consts::PI
            )));
        }
        if file.mobile.as_ref().is_some_and(|m| m.limb4.is_some()) {
            return Err(Error::input(format!(
                "{source}: mobile.limb4: limb 4's platform joint is the platform origin; it has \
                 no holes"
            )));
        }
        if let Some(n) = &file.name {
            crate::error::refuse_control_chars(&format!("{source}: name"), n)?;
        }
        let mut catalogue = Catalogue {
            name: file.name.unwrap_or_else(|| source.to_string()),
            holes,
            configurations: Vec::new(),
            extent,
        };
        for (name, values) in file.configurations.unwrap_or_default() {
            let at = location(text, source, values.span().start);
            let v = values.get_ref();
            if v.len() != 11 {
                return Err(Error::input(format!(
                    "{at}: configurations.{name}: {} numbers, expected 11 (R1 R2 R3 R4 m, β2 β3 \
                     deg, r1 r2 r3 m, α2 α3 deg)",
                    v.len()
                )));
            }
            let mut a = [0.0; 11];
            for (i, x) in v.iter().enumerate() {
                a[i] = if matches!(i, 4 | 5 | 9 | 10) {
                    x.to_radians()
                } else {
                    *x
                };
            }
            let g = Geometry::from_array(a);
            let mut idx = [0usize; 7];
            for (s, slot) in SLOTS.iter().enumerate() {
                let mut h = slot.hole_of(&g);
                if let (Some(a), Some(deg)) = (h.angle_deg.as_mut(), slot_angle_deg(*slot, v)) {
                    *a = deg;
                }
                idx[s] = catalogue.index_of(s, &h).ok_or_else(|| {
                    Error::input(format!(
                        "{at}: configurations.{name}: {} hole {} is not in the catalogue",
                        slot.key(),
                        h.describe()
                    ))
                })?;
            }
            catalogue.configurations.push((name, idx));
        }
        // The layouts are counted where the catalogue is searched whole, not here: the same
        // files are grids of candidates.
        catalogue
            .validate_holes()
            .map_err(|e| Error::input(format!("{source}: {e}")))?;
        Ok(catalogue)
    }
}

/// The angle of `slot` as typed in an 11-number list in degrees.
fn slot_angle_deg(slot: Slot, v: &[f64]) -> Option<f64> {
    match slot {
        Slot::Base2 => Some(v[4]),
        Slot::Base3 => Some(v[5]),
        Slot::Mobile2 => Some(v[9]),
        Slot::Mobile3 => Some(v[10]),
        _ => None,
    }
}

/// `source:line:column` of a byte offset.
fn location(text: &str, source: &str, offset: usize) -> String {
    let (line, column) = crate::error::line_column(text, offset);
    format!("{source}:{line}:{column}")
}

fn validate_holes(slot: Slot, holes: &[Hole], extent: &Extent, key: &str) -> Result<()> {
    if holes.is_empty() {
        return Err(Error::input(format!("{key}: no holes")));
    }
    if holes.len() > MAX_HOLES_PER_ANCHOR {
        return Err(Error::input(format!(
            "{key}: {} holes, more than the limit of {MAX_HOLES_PER_ANCHOR}",
            holes.len()
        )));
    }
    let max = match (slot.platform(), slot.limb()) {
        (Platform::Base, 4) => extent.strut_offset_max_m,
        (Platform::Base, _) => extent.base_radius_max_m,
        (Platform::Mobile, _) => extent.mobile_radius_max_m,
    };
    for (i, h) in holes.iter().enumerate() {
        let n = i + 1;
        let r = h.radius_m;
        if !r.is_finite() {
            return Err(Error::input(format!(
                "{key}: hole {n}: {r} is not a number"
            )));
        }
        if slot == Slot::Base4 {
            if r.abs() > max {
                return Err(Error::input(format!(
                    "{key}: hole {n}: ds = {r} m is outside the base (|ds| ≤ {max} m)"
                )));
            }
        } else if !(r > 0.0 && r <= max) {
            return Err(Error::input(format!(
                "{key}: hole {n}: radius {r} m is outside the platform (0 < radius ≤ {max} m)"
            )));
        }
        if let Some(a) = h.angle_deg {
            if !(a.is_finite() && (0.0..=180.0).contains(&a)) {
                return Err(Error::input(format!(
                    "{key}: hole {n}: angle {a}° is outside [0°, 180°] (limb {}'s half of the \
                     platform; angles are in degrees)",
                    slot.limb()
                )));
            }
        }
        if let Some(j) = holes[..i].iter().position(|o| o.same(h)) {
            return Err(Error::input(format!(
                "{key}: hole {n} {} duplicates hole {}",
                h.describe(),
                j + 1
            )));
        }
    }
    Ok(())
}

/// A list of numbers: `[a, b, …]` or a range `{ from = a, to = b, step = s }` (both ends
/// included when the step lands on `to`).
fn number_list(v: &toml::Value, what: &str) -> Result<Vec<f64>> {
    let num = |x: &toml::Value| -> Result<f64> {
        match x {
            toml::Value::Float(f) => Ok(*f),
            toml::Value::Integer(i) => Ok(*i as f64),
            other => Err(Error::input(format!(
                "{what}: expected a number, got {}",
                other.type_str()
            ))),
        }
    };
    match v {
        toml::Value::Array(a) => a.iter().map(num).collect(),
        toml::Value::Table(t) => {
            if let Some(k) = t
                .keys()
                .find(|k| !matches!(k.as_str(), "from" | "to" | "step"))
            {
                return Err(Error::input(format!(
                    "{what}: unknown key `{k}` in a range (expected from, to, step)"
                )));
            }
            let get = |k: &str| -> Result<f64> {
                t.get(k)
                    .ok_or_else(|| Error::input(format!("{what}: a range needs `{k}`")))
                    .and_then(num)
            };
            let (from, to, step) = (get("from")?, get("to")?, get("step")?);
            if !(from.is_finite() && to.is_finite() && step.is_finite() && step > 0.0) {
                return Err(Error::input(format!(
                    "{what}: a range needs finite from and to and a positive step"
                )));
            }
            if to < from {
                return Err(Error::input(format!(
                    "{what}: range from {from} to {to}: `to` is below `from`"
                )));
            }
            let n = ((to - from) / step + 1e-9).floor();
            if n + 1.0 > MAX_HOLES_PER_ANCHOR as f64 {
                return Err(Error::input(format!(
                    "{what}: the range has more than {MAX_HOLES_PER_ANCHOR} values"
                )));
            }
            Ok((0..=n as usize).map(|k| from + k as f64 * step).collect())
        }
        other => Err(Error::input(format!(
            "{what}: expected a list or a range, got {}",
            other.type_str()
        ))),
    }
}

fn parse_holes(slot: Slot, v: &toml::Value) -> Result<Vec<Hole>> {
    let single = |r: f64| Hole {
        radius_m: r,
        angle_deg: None,
    };
    let radius_key = if slot == Slot::Base4 {
        "ds_m"
    } else {
        "radii_m"
    };
    match (slot.has_angle(), v) {
        (false, toml::Value::Table(t)) => {
            if let Some(k) = t.keys().find(|k| k.as_str() != radius_key) {
                return Err(Error::input(format!(
                    "unknown key `{k}` (expected `{radius_key}`)"
                )));
            }
            let r = t
                .get(radius_key)
                .ok_or_else(|| Error::input(format!("needs `{radius_key}`")))?;
            Ok(number_list(r, radius_key)?
                .into_iter()
                .map(single)
                .collect())
        }
        (false, v) => Ok(number_list(v, "holes")?.into_iter().map(single).collect()),
        (true, toml::Value::Array(a)) => a
            .iter()
            .enumerate()
            .map(|(i, pair)| {
                let what = format!("hole {}", i + 1);
                let p = number_list(pair, &what)?;
                if p.len() != 2 {
                    return Err(Error::input(format!(
                        "{what}: {} numbers, expected 2 ([radius m, angle deg])",
                        p.len()
                    )));
                }
                Ok(Hole {
                    radius_m: p[0],
                    angle_deg: Some(p[1]),
                })
            })
            .collect(),
        (true, toml::Value::Table(t)) => {
            if let Some(k) = t
                .keys()
                .find(|k| !matches!(k.as_str(), "radii_m" | "angles_deg"))
            {
                return Err(Error::input(format!(
                    "unknown key `{k}` (a grid has `radii_m` and `angles_deg`)"
                )));
            }
            let get = |k: &str| -> Result<Vec<f64>> {
                number_list(
                    t.get(k)
                        .ok_or_else(|| Error::input(format!("a grid needs `{k}`")))?,
                    k,
                )
            };
            let (radii, angles) = (get("radii_m")?, get("angles_deg")?);
            if radii.len().saturating_mul(angles.len()) > MAX_HOLES_PER_ANCHOR {
                return Err(Error::input(format!(
                    "a grid of {} × {} holes is more than the limit of {MAX_HOLES_PER_ANCHOR}",
                    radii.len(),
                    angles.len()
                )));
            }
            Ok(radii
                .iter()
                .flat_map(|r| {
                    angles.iter().map(move |a| Hole {
                        radius_m: *r,
                        angle_deg: Some(*a),
                    })
                })
                .collect())
        }
        (true, other) => Err(Error::input(format!(
            "expected a list of [radius m, angle deg] pairs or a grid, got {}",
            other.type_str()
        ))),
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CatalogueFile {
    name: Option<String>,
    #[allow(dead_code)]
    description: Option<String>,
    base: Option<SideFile>,
    mobile: Option<SideFile>,
    configurations: Option<BTreeMap<String, Spanned<Vec<f64>>>>,
    extent: Option<Extent>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SideFile {
    limb1: Option<Spanned<toml::Value>>,
    limb2: Option<Spanned<toml::Value>>,
    limb3: Option<Spanned<toml::Value>>,
    limb4: Option<Spanned<toml::Value>>,
}

impl Extent {
    /// The platforms' size a robot's design bounds allow (the paper's (16) on the 3UPS-RPU).
    pub fn of(robot: &crate::robot::Robot) -> Extent {
        let b = robot.layouts.design7_bounds();
        Extent {
            base_radius_max_m: b[0].1,
            mobile_radius_max_m: b[1].1,
            strut_offset_max_m: b[2].0.abs().max(b[2].1.abs()),
        }
    }
}

/// The default grid of candidate new holes (within the paper's bounds (16)): base radii 0.20 to
/// 0.50 m and platform radii 0.15 to 0.30 m every 10 mm, angles 10° to 180° every 5°, ds from
/// −0.15 to 0.15 m every 10 mm.
pub fn default_grid() -> Catalogue {
    default_grid_for(&crate::robot::Robot::upv_3ups_rpu())
}

/// The default grid of a robot, within its design bounds: radii every 10 mm, angles every 5°
/// (from the first multiple of 5° at or above the lower bound, at least 10°, to 180°), ds every
/// 10 mm. On the 3UPS-RPU this is [`default_grid`].
pub(crate) fn default_grid_for(robot: &crate::robot::Robot) -> Catalogue {
    let b = robot.layouts.design7_bounds();
    let angle_lo = ((b[3].0.to_degrees() - 1e-9) / 5.0).ceil().max(2.0) * 5.0;
    let angle_hi = ((b[3].1.to_degrees() + 1e-9) / 5.0).floor().min(36.0) * 5.0;
    let range = |a: f64, b: f64, step: f64| -> Vec<f64> {
        let n = ((b - a) / step + 1e-9).floor() as usize;
        (0..=n)
            .map(|k| ((a + k as f64 * step) * 1e9).round() / 1e9)
            .collect()
    };
    let radial = |radii: &[f64]| -> Vec<Hole> {
        radii
            .iter()
            .map(|r| Hole {
                radius_m: *r,
                angle_deg: None,
            })
            .collect()
    };
    let grid = |radii: &[f64]| -> Vec<Hole> {
        radii
            .iter()
            .flat_map(|r| {
                range(angle_lo, angle_hi, 5.0)
                    .into_iter()
                    .map(move |a| Hole {
                        radius_m: *r,
                        angle_deg: Some(a),
                    })
            })
            .collect()
    };
    let base = range(b[0].0, b[0].1, 0.01);
    let mobile = range(b[1].0, b[1].1, 0.01);
    Catalogue {
        name: "default grid".into(),
        holes: [
            radial(&base),
            grid(&base),
            grid(&base),
            radial(&range(b[2].0, b[2].1, 0.01)),
            radial(&mobile),
            grid(&mobile),
            grid(&mobile),
        ],
        configurations: Vec::new(),
        extent: Extent::of(robot),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_catalogue_has_the_labs_holes() {
        let c = Catalogue::built();
        let counts: Vec<usize> = c.holes.iter().map(Vec::len).collect();
        assert_eq!(counts, vec![4, 7, 7, 2, 4, 9, 8]);
        assert_eq!(c.layouts(), 112_896.0);
        c.validate().unwrap();
        assert_eq!(c.configurations.len(), 9);
        for (name, idx) in &c.configurations {
            let g = c.geometry(idx);
            let p = Geometry::preset(name).unwrap();
            for (a, b) in g.to_array().iter().zip(p.to_array()) {
                assert!((a - b).abs() < 1e-12, "{name}");
            }
        }
        // CF1, CF2 and CF4 share limb 2's base hole (0.40 m, 90°).
        let s = SLOTS.iter().position(|s| *s == Slot::Base2).unwrap();
        let cf1 = c.configurations[1].1[s];
        assert_eq!(
            c.configurations_using(s, cf1),
            vec!["cf1".to_string(), "cf2".into(), "cf4".into()]
        );
    }

    #[test]
    fn hole_angles_that_look_like_radians_are_refused() {
        let text = |a2: &str, a3: &str| {
            format!(
                "[base]\nlimb1 = [0.40]\nlimb2 = [[0.40, {a2}]]\nlimb3 = [[0.40, {a3}]]\n\
                 limb4 = [0.15]\n[mobile]\nlimb1 = [0.30]\nlimb2 = [[0.30, {a2}]]\n\
                 limb3 = [[0.30, {a3}]]\n"
            )
        };
        let e = Catalogue::from_toml_str(&text("1.5708", "0.87"), "rad.toml").unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("rad.toml") && msg.contains("look like radians"),
            "{msg}"
        );
        // One angle in degrees is enough to read them all as degrees.
        let c = Catalogue::from_toml_str(&text("90", "0.87"), "deg.toml").unwrap();
        assert_eq!(c.holes[2][0].angle_deg, Some(0.87));
    }

    #[test]
    fn files_parse_with_grids_and_ranges_and_name_the_key_at_fault() {
        let text = r#"
name = "mine"
[base]
limb1 = [0.40, 0.35]
limb2 = { radii_m = [0.40], angles_deg = { from = 80, to = 90, step = 5 } }
limb3 = [[0.40, 45], [0.30, 90]]
limb4 = { ds_m = [0.0, 0.15] }
[mobile]
limb1 = [0.30]
limb2 = [[0.30, 50]]
limb3 = [[0.30, 90]]
[configurations]
a = [0.40, 0.40, 0.40, 0.15, 90, 45, 0.30, 0.30, 0.30, 50, 90]
"#;
        let c = Catalogue::from_toml_str(text, "mine.toml").unwrap();
        assert_eq!(c.holes[1].len(), 3);
        assert_eq!(c.layouts(), 2.0 * 3.0 * 2.0 * 2.0);
        let g = c.geometry(&c.configurations[0].1);
        let cf1 = Geometry::preset("cf1").unwrap();
        assert!((g.beta2 - cf1.beta2).abs() < 1e-12 && (g.alpha3 - cf1.alpha3).abs() < 1e-12);

        let bad = |from: &str, to: &str| {
            Catalogue::from_toml_str(&text.replace(from, to), "mine.toml")
                .unwrap_err()
                .to_string()
        };
        let e = bad("limb1 = [0.30]", "limb1 = []");
        assert!(
            e.contains("mine.toml:9:") && e.contains("mobile.limb1: no holes"),
            "{e}"
        );
        let e = bad("limb3 = [[0.30, 90]]", "limb3 = [[0.30, 90], [0.30, 90.0]]");
        assert!(
            e.contains("mobile.limb3: hole 2") && e.contains("duplicates hole 1"),
            "{e}"
        );
        let e = bad("limb1 = [0.40, 0.35]", "limb1 = [0.40, 0.65]");
        assert!(
            e.contains("mine.toml:4:") && e.contains("outside the platform"),
            "{e}"
        );
        let e = bad("[[0.30, 50]]", "[[0.30, 250]]");
        assert!(e.contains("mobile.limb2") && e.contains("250°"), "{e}");
        let e = bad("name = \"mine\"", "name = \"mine\"\ncolour = 1");
        assert!(e.contains("mine.toml:3:") && e.contains("colour"), "{e}");
        let e = bad("limb4 = { ds_m = [0.0, 0.15] }\n", "");
        assert!(e.contains("base.limb4: missing"), "{e}");
        let e = bad("50, 90]\n", "55, 90]\n");
        assert!(
            e.contains("configurations.a") && e.contains("mobile.limb2"),
            "{e}"
        );
        let e = bad("step = 5", "step = 0");
        assert!(
            e.contains("base.limb2") && e.contains("positive step"),
            "{e}"
        );
    }

    #[test]
    fn the_default_grid_lies_within_the_papers_bounds() {
        let g = default_grid();
        g.validate().unwrap_or_else(|e| {
            // The grid itself is far beyond an exact mix-and-match search; its holes are valid.
            assert!(e.to_string().contains("layouts"), "{e}");
        });
        for (s, slot) in SLOTS.iter().enumerate() {
            validate_holes(*slot, &g.holes[s], &g.extent, &slot.key()).unwrap();
        }
        assert_eq!(g.holes[0].len(), 31);
        assert_eq!(g.holes[5].len(), 16 * 35);
    }
}
