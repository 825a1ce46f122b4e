//! Changes to a layout's numbers by name (`R=0.3`, `betaFD=90°`), checked once when they are
//! read: known names, finite values, degrees only on angles, and no number set twice.

use crate::error::{Error, Result};
use crate::robot::{Geometry, GEOMETRY_NAMES};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::str::FromStr;

/// Named changes to a layout, in the order they apply: each a name (the 11 `R1`..`alpha3` or the
/// paper's 7 `R`, `Rm`, `ds`, `betaFD`, `betaFI`, `betaMD`, `betaMI`; `β`, `α`, `_` and `-`
/// accepted)
/// and its value in m or rad. A group (`R`: R1..R3, `Rm`: r1..r3) may be refined by one of its
/// limbs after it (`Rm=0.2,r2=0.25`); any other second setting of a number is refused, so no
/// value wins silently.
///
/// JSON: an object of name → value (m, rad), e.g. `{"R": 0.3, "betaFD": 1.5708}` (groups apply
/// before their limbs), or the command line's text `"R=0.3,betaFD=90deg"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(try_from = "ChangesJson", into = "ChangesJson")]
pub struct LayoutChanges(Vec<(String, f64)>);

/// The JSON forms of [`LayoutChanges`].
#[derive(Serialize, Deserialize, schemars::JsonSchema)]
#[serde(
    untagged,
    expecting = "an object of layout variable → value (m, rad), or the text NAME=VALUE,..."
)]
enum ChangesJson {
    /// Layout variable → value (m for lengths, rad for angles).
    Values(BTreeMap<String, f64>),
    /// The command line's form: `R=0.3,ds=0.1,betaFD=90deg` (m, rad, or deg with the suffix).
    Text(String),
}

impl TryFrom<ChangesJson> for LayoutChanges {
    type Error = Error;
    fn try_from(j: ChangesJson) -> Result<LayoutChanges> {
        match j {
            ChangesJson::Text(t) => t.parse(),
            ChangesJson::Values(map) => {
                // An object has no order: the groups go first, so their limbs refine them.
                let (groups, single): (Vec<_>, Vec<_>) = map
                    .into_iter()
                    .partition(|(n, _)| touched_by(n).is_ok_and(|t| t.len() > 1));
                LayoutChanges::new(groups.into_iter().chain(single).collect())
            }
        }
    }
}

impl From<LayoutChanges> for ChangesJson {
    fn from(c: LayoutChanges) -> ChangesJson {
        ChangesJson::Values(c.0.into_iter().collect())
    }
}

/// `name` without separators, and its indices among the 11 numbers (more than one: a group).
fn touched_by(name: &str) -> Result<Vec<usize>> {
    // Separators go before the case is looked at: `r_1` is r1 (platform), `R_1` is R1.
    let stripped = (name.trim().replace('β', "beta").replace('α', "alpha")).replace(['_', '-'], "");
    let key = stripped.to_ascii_lowercase();
    Ok(match key.as_str() {
        "r1" if stripped == "r1" => vec![6],
        "r2" if stripped == "r2" => vec![7],
        "r3" if stripped == "r3" => vec![8],
        "r1" => vec![0],
        "r2" => vec![1],
        "r3" => vec![2],
        "r4" | "ds" => vec![3],
        "beta2" | "betafd" => vec![4],
        "beta3" | "betafi" => vec![5],
        "alpha2" | "betamd" => vec![9],
        "alpha3" | "betami" => vec![10],
        "r" if stripped == "R" => vec![0, 1, 2],
        "rm" => vec![6, 7, 8],
        _ => {
            return Err(Error::input(format!(
                "unknown geometry variable '{name}' (known: R1, R2, R3, R4, beta2, beta3, r1, \
                 r2, r3, alpha2, alpha3, R, Rm, ds, betaFD, betaFI, betaMD, betaMI)"
            )))
        }
    })
}

/// True for the angles among the 11 numbers (β2, β3, α2, α3).
fn is_angle(index: usize) -> bool {
    matches!(index, 4 | 5 | 9 | 10)
}

impl LayoutChanges {
    /// These changes (m, rad), checked: known names, finite values, no number set twice.
    pub fn new(items: Vec<(String, f64)>) -> Result<LayoutChanges> {
        if items.is_empty() {
            return Err(Error::input("no assignment: give NAME=VALUE,..."));
        }
        // Which item set each of the 11 numbers, and whether as a group.
        let mut set_by: [Option<(String, bool)>; 11] = Default::default();
        for (name, v) in &items {
            let touched = touched_by(name)?;
            if !v.is_finite() {
                return Err(Error::input(format!("{name}: {v} is not finite")));
            }
            let group = touched.len() > 1;
            let item = format!("{}={}", name.trim(), crate::text::number(*v));
            for i in touched {
                if let Some((first, first_group)) = &set_by[i] {
                    if !*first_group || group {
                        return Err(Error::input(format!(
                            "'{item}' sets {} again after '{first}'",
                            GEOMETRY_NAMES[i]
                        )));
                    }
                }
                set_by[i] = Some((item.clone(), group));
            }
        }
        Ok(LayoutChanges(
            items
                .into_iter()
                .map(|(n, v)| (n.trim().to_string(), v))
                .collect(),
        ))
    }

    /// The changes, in the order they apply (m, rad).
    pub fn items(&self) -> &[(String, f64)] {
        &self.0
    }
}

impl FromStr for LayoutChanges {
    type Err = Error;
    /// The command line's form: `R=0.3,ds=0.1,betaFD=90deg` (m, rad, or deg with the suffix).
    fn from_str(spec: &str) -> Result<LayoutChanges> {
        if spec.trim().is_empty() {
            return Err(Error::input("no assignment: give NAME=VALUE,..."));
        }
        let mut items = Vec::new();
        for item in spec.split(',').map(str::trim) {
            if item.is_empty() {
                return Err(Error::input(format!(
                    "an empty assignment in '{spec}' (separate NAME=VALUE pairs by single commas)"
                )));
            }
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| Error::input(format!("'{item}' is not of the form name=value")))?;
            let (name, value) = (name.trim(), value.trim());
            let (number, in_degrees) = match value.strip_suffix("deg") {
                Some(v) => (v.trim(), true),
                None => (value, false),
            };
            let v: f64 = number
                .parse()
                .map_err(|_| Error::input(format!("{name}: '{value}' is not a number")))?;
            if !v.is_finite() {
                return Err(Error::input(format!("{name}: '{value}' is not finite")));
            }
            let v = if in_degrees {
                if !touched_by(name)?.iter().all(|i| is_angle(*i)) {
                    return Err(Error::input(format!(
                        "{name}: 'deg' applies to angles only"
                    )));
                }
                v.to_radians()
            } else {
                v
            };
            items.push((name.to_string(), v));
        }
        LayoutChanges::new(items)
    }
}

impl std::fmt::Display for LayoutChanges {
    /// The command line's form, angles in degrees: `R=0.3,betaFD=90deg`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let items: Vec<String> = self
            .0
            .iter()
            .map(|(n, v)| match touched_by(n) {
                Ok(t) if t.iter().all(|i| is_angle(*i)) => {
                    // Four decimals of a degree: 60° read as radians and back prints 60, not
                    // 59.99…, and 1 rad prints 57.2958.
                    let deg = (v.to_degrees() * 1e4).round() / 1e4;
                    format!("{n}={}deg", crate::text::number(deg))
                }
                _ => format!("{n}={}", crate::text::number(*v)),
            })
            .collect();
        f.write_str(&items.join(","))
    }
}

impl Geometry<f64> {
    /// Apply these changes (checked when they were made; the layout is not validated here).
    pub fn apply_changes(&mut self, changes: &LayoutChanges) {
        let mut v = self.to_array();
        for (name, value) in &changes.0 {
            for i in touched_by(name).unwrap_or_default() {
                v[i] = *value;
            }
        }
        *self = Geometry::from_array(v);
    }

    /// Apply these changes and validate the layout, naming the change that makes it invalid as
    /// it was given (`betaFD=90`, not the `beta2` it sets; `R=-0.3`, not `R1`).
    pub fn apply_changes_checked(&mut self, changes: &LayoutChanges) -> Result<()> {
        let base = *self;
        for k in 0..changes.0.len() {
            let mut g = base;
            g.apply_changes(&LayoutChanges(changes.0[..=k].to_vec()));
            if let Err(e) = g.validate() {
                let (name, value) = &changes.0[k];
                return Err(e.context(format!("{name}={}", crate::text::number(*value))));
            }
        }
        self.apply_changes(changes);
        self.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_and_object_forms_agree() {
        let text: LayoutChanges = "R=0.3, betaFD=60deg, Rm=0.2, r2=0.25, R4=0.12"
            .parse()
            .unwrap();
        let json: LayoutChanges = serde_json::from_str(
            r#"{"r2": 0.25, "R4": 0.12, "Rm": 0.2, "betaFD": 1.0471975511965976, "R": 0.3}"#,
        )
        .unwrap();
        let (mut a, mut b) = (
            Geometry::preset("cf1").unwrap(),
            Geometry::preset("cf1").unwrap(),
        );
        a.apply_changes(&text);
        b.apply_changes(&json);
        assert_eq!(a, b);
        assert_eq!(a.platform_radius, [0.2, 0.25, 0.2]);
        assert_eq!(
            text.to_string(),
            "R=0.3,betaFD=60deg,Rm=0.2,r2=0.25,R4=0.12"
        );
        // Written out and read back: the same changes.
        let back: LayoutChanges =
            serde_json::from_str(&serde_json::to_string(&text).unwrap()).unwrap();
        let mut c = Geometry::preset("cf1").unwrap();
        c.apply_changes(&back);
        assert_eq!(c, a);
    }

    #[test]
    fn an_invalid_change_is_named_as_it_was_given() {
        let e = |s: &str| {
            let mut g = Geometry::preset("cf1").unwrap();
            g.apply_changes_checked(&s.parse().unwrap())
                .unwrap_err()
                .to_string()
        };
        let angle = e("R=0.3,betaFD=90");
        assert!(angle.starts_with("betaFD=90: "), "{angle}");
        assert!(angle.contains("outside ±2π"), "{angle}");
        let radius = e("R=-0.3");
        assert!(radius.starts_with("R=-0.3: "), "{radius}");
        let mut g = Geometry::preset("cf1").unwrap();
        g.apply_changes_checked(&"R=0.3".parse().unwrap()).unwrap();
        assert_eq!(g.base_radius[0], 0.3);
    }

    #[test]
    fn refusals_name_the_variable() {
        let e = |s: &str| s.parse::<LayoutChanges>().unwrap_err().to_string();
        assert!(e("ds=0.1, R4=0.12").contains("sets R4 again after 'ds=0.1'"));
        assert!(e("r2=0.25, Rm=0.2").contains("sets r2 again"));
        assert!(e("foo=1").contains("foo"));
        assert!(e("R=1deg").contains("angles only"));
        // α as β: the names the help gives.
        let a: LayoutChanges = "α2=1.2,β3=0.5".parse().unwrap();
        let mut g = Geometry::preset("cf1").unwrap();
        g.apply_changes(&a);
        assert_eq!((g.alpha2, g.beta3), (1.2, 0.5));
        assert_eq!(a.to_string(), "α2=68.7549deg,β3=28.6479deg");
        assert!(e("R=,").contains("empty assignment") || e("R=,").contains("not a number"));
        let j = serde_json::from_str::<LayoutChanges>(r#"{"R": 0.3, "Rx": 1}"#)
            .unwrap_err()
            .to_string();
        assert!(j.contains("unknown geometry variable 'Rx'"), "{j}");
        let j = serde_json::from_str::<LayoutChanges>("{}")
            .unwrap_err()
            .to_string();
        assert!(j.contains("no assignment"), "{j}");
        assert!(serde_json::from_str::<LayoutChanges>("3").is_err());
    }
}
