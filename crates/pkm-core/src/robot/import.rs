//! Reading the lab controller's own robot configuration (`config_params.yaml` of the lab's ROS 2
//! controller, `src/pr_bringup/config/`) into a pkm robot.
//!
//! Per robot (`robot_3ups_rpu`, `robot_5p`) the file gives `geometry` (the 11 numbers per
//! configuration number, m and rad), `physical_properties` (per body m, cx, cy, cz, Ixx, Ixy, Ixz,
//! Iyy, Iyz, Izz: `p11`, `p21`, `p31` the cylinders of limbs 1-3, `p12`, `p22`, `p32` their rods,
//! `p41`, `p42` limb 4's cylinder and rod, `pm` the platform) and `q_lim` (`min`, `max`, m).
//! What the file does not hold (joint limits, friction, the boot, the actuator capacity, the
//! near-singular criterion, design bounds) comes from the matching preset.

use super::description::{Body, Robot};
use super::presets::{rpu_rod_inertia_from_lab, upv_3ups_rpu, upv_5p};
use crate::error::{Error, Result};
use serde_yaml_ng::Value;

/// The robots a lab configuration file names, with the pkm preset each maps to.
pub const LAB_ROBOT_KEYS: [(&str, &str); 2] =
    [("robot_3ups_rpu", "upv-3ups-rpu"), ("robot_5p", "upv-5p")];

fn at<'a>(v: &'a Value, key: &str, path: &str, source: &str) -> Result<&'a Value> {
    v.get(key).ok_or_else(|| {
        if path.is_empty() {
            Error::input(format!("{source}: no key `{key}`"))
        } else {
            Error::input(format!("{source}: {path}: no key `{key}`"))
        }
    })
}

/// The largest configuration file read (bytes): the lab's is 4 kB.
pub const MAX_CONFIG_BYTES: u64 = 1 << 20;

fn numbers<const N: usize>(v: &Value, path: &str, source: &str) -> Result<[f64; N]> {
    let seq = v
        .as_sequence()
        .ok_or_else(|| Error::input(format!("{source}: {path}: expected a list of {N} numbers")))?;
    if seq.len() != N {
        return Err(Error::input(format!(
            "{source}: {path}: {} numbers, expected {N}",
            seq.len()
        )));
    }
    let mut out = [0.0; N];
    for (i, x) in seq.iter().enumerate() {
        let v = x.as_f64().filter(|v| v.is_finite()).ok_or_else(|| {
            Error::input(format!(
                "{source}: {path}[{i}]: {} is not a finite number",
                serde_yaml_ng::to_string(x).unwrap_or_default().trim()
            ))
        })?;
        out[i] = v;
    }
    Ok(out)
}

/// Read `robot_key`'s configuration from the text of a lab `config_params.yaml`; `source`
/// names the file in messages (with the key path of a bad entry).
pub fn import_lab_config(text: &str, source: &str, robot_key: &str) -> Result<Robot> {
    // A byte-order mark is not part of the first key.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let doc: Value = serde_yaml_ng::from_str(text).map_err(|e| {
        let at = e
            .location()
            .map(|l| format!(":{}:{}", l.line(), l.column()))
            .unwrap_or_default();
        Error::input(format!(
            "{source}{at}: not YAML the lab's controller reads: {e}"
        ))
    })?;
    let Some((key, preset)) = LAB_ROBOT_KEYS
        .iter()
        .find(|(k, p)| robot_key.eq_ignore_ascii_case(k) || robot_key.eq_ignore_ascii_case(p))
    else {
        return Err(crate::error::RequestError::new(
            "robot",
            robot_key,
            format!(
                "not a robot of the lab's configuration (known: {})",
                LAB_ROBOT_KEYS
                    .iter()
                    .map(|(k, _)| *k)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )
        .into());
    };
    let mut robot = if *preset == "upv-5p" {
        upv_5p()
    } else {
        upv_3ups_rpu()
    };
    let r = at(&doc, key, "", source)?;
    // Geometries: numbered configurations, named cf<N>.
    let geo = at(r, "geometry", key, source)?
        .as_mapping()
        .ok_or_else(|| Error::input(format!("{source}: {key}.geometry: expected a mapping")))?;
    let mut configs = std::collections::BTreeMap::new();
    for (k, v) in geo {
        let n = k
            .as_u64()
            .or_else(|| k.as_str().and_then(|s| s.trim().parse().ok()))
            .ok_or_else(|| {
                Error::input(format!(
                    "{source}: {key}.geometry: configuration key {} is not a number",
                    serde_yaml_ng::to_string(k).unwrap_or_default().trim()
                ))
            })?;
        let path = format!("{key}.geometry.{n}");
        let mut g = numbers::<11>(v, &path, source)?;
        for i in [4, 5, 9, 10] {
            g[i] = g[i].to_degrees();
        }
        super::Geometry::from_degrees(g)
            .validate()
            .map_err(|e| Error::input(format!("{source}: {path}: {e}")))?;
        configs.insert(format!("cf{n}"), g);
    }
    if configs.is_empty() {
        return Err(Error::input(format!(
            "{source}: {key}.geometry: no configurations"
        )));
    }
    robot.layouts.default = if configs.contains_key("cf1") {
        "cf1".into()
    } else {
        configs.keys().next().cloned().unwrap_or_default()
    };
    if !configs.contains_key(&robot.layouts.design_start) {
        robot.layouts.design_start = robot.layouts.default.clone();
    }
    // The controller's per-configuration criteria follow the configurations the file holds.
    robot
        .near_singular_by_layout
        .retain(|name, _| configs.contains_key(name));
    robot.layouts.hole_configs_deg = configs;
    robot.layouts.note = format!("imported from {source} ({key}.geometry)");
    // Bodies.
    let props = at(r, "physical_properties", key, source)?;
    let body = |name: &str| -> Result<Body> {
        let path = format!("{key}.physical_properties.{name}");
        let p = numbers::<10>(at(props, name, &path, source)?, &path, source)?;
        Ok(Body::from_lab(p))
    };
    let rods = [body("p12")?, body("p22")?, body("p32")?];
    if rods[1] != rods[0] || rods[2] != rods[0] {
        return Err(Error::input(format!(
            "{source}: {key}.physical_properties: p12, p22 and p32 differ; pkm models the three \
             rods of limbs 1-3 alike"
        )));
    }
    robot.mass.ups_cylinders = [body("p11")?, body("p21")?, body("p31")?];
    robot.mass.ups_rod = rods[0];
    robot.mass.rpu_cylinder = body("p41")?;
    let rod4 = body("p42")?;
    robot.mass.rpu_rod_mass_kg = rod4.mass_kg;
    // The lab gives limb 4's rod with the limb along y: its centre of mass sits at cy behind
    // the platform joint.
    robot.mass.rpu_rod_offset_m = rod4.com_m[1];
    robot.mass.rpu_rod_inertia_kg_m2 = rod4.inertia_kg_m2.map(rpu_rod_inertia_from_lab);
    robot.mass.platform = body("pm")?;
    // Strokes.
    let q = at(r, "q_lim", key, source)?;
    let path = format!("{key}.q_lim");
    let lo = numbers::<4>(at(q, "min", &path, source)?, &format!("{path}.min"), source)?;
    let hi = numbers::<4>(at(q, "max", &path, source)?, &format!("{path}.max"), source)?;
    for i in 0..4 {
        if !(lo[i] > 0.0 && hi[i] > lo[i]) {
            return Err(Error::input(format!(
                "{source}: {path}: limb {}: needs 0 < min < max, got min {} m, max {} m",
                i + 1,
                lo[i],
                hi[i]
            )));
        }
    }
    robot.strokes.min_length_m = lo;
    robot.strokes.stroke_m = std::array::from_fn(|i| hi[i] - lo[i]);
    robot.strokes.note = format!(
        "{}q_lim of {key} in {source}",
        if robot.strokes.provisional {
            "provisional (marked in the lab's file as still to be corrected): "
        } else {
            ""
        }
    );
    robot.description = format!(
        "{key} imported from {source}; what the file does not hold (joint limits, friction, \
         boot, actuator capacity, near-singular criterion, design bounds) from pkm's {preset}"
    );
    robot.name = format!("{preset}-imported");
    robot
        .validate()
        .map_err(|e| Error::input(format!("{source}: {key}: {e}")))?;
    Ok(robot)
}

/// [`import_lab_config`] of a file.
pub fn import_lab_config_file(file: &std::path::Path, robot_key: &str) -> Result<Robot> {
    if let Ok(m) = std::fs::metadata(file) {
        if m.len() > MAX_CONFIG_BYTES {
            return Err(Error::input(format!(
                "{}: {} bytes is not a controller configuration (at most {MAX_CONFIG_BYTES})",
                file.display(),
                m.len()
            )));
        }
    }
    let text = crate::files::read_text(file)?;
    import_lab_config(&text, &file.display().to_string(), robot_key)
}

/// The entries of the lab controller's `config_params.yaml` for one layout of a robot: what
/// [`controller_config`] writes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize, schemars::JsonSchema)]
pub struct ControllerConfig {
    /// The controller's robot key (`robot_3ups_rpu`, `robot_5p`).
    pub robot_key: String,
    /// The configuration number the layout is written under: its hole configuration's (`CF<N>`)
    /// when it equals one of the robot's, else the first number the robot does not use.
    pub number: u32,
    /// True when the layout is one of the robot's hole configurations.
    pub is_hole_configuration: bool,
    /// The YAML text.
    #[serde(skip)]
    pub text: String,
}

fn lab_numbers(v: &[f64]) -> String {
    let items: Vec<String> = v.iter().map(|x| format!("{x:.9}")).collect();
    format!("[{}]", items.join(", "))
}

fn lab_body(b: &Body) -> [f64; 10] {
    let i = b.inertia_kg_m2.unwrap_or([0.0; 6]);
    [
        b.mass_kg, b.com_m[0], b.com_m[1], b.com_m[2], i[0], i[1], i[2], i[3], i[4], i[5],
    ]
}

/// The lab controller's `config_params.yaml` entries for `geometry` (named `label`) on `robot`: the robot's
/// key, the layout as a numbered configuration (the 11 numbers in m and rad, as the controller
/// reads them), the bodies' physical properties and the stroke limits, such that
/// [`import_lab_config`] of the text gives the layout back (as `cf<N>`) with the same bodies
/// and strokes.
pub fn controller_config(
    robot: &Robot,
    geometry: &super::Geometry,
    label: &str,
) -> Result<ControllerConfig> {
    let base = robot.name.trim_end_matches("-imported");
    let Some((key, _)) = LAB_ROBOT_KEYS
        .iter()
        .find(|(_, preset)| base == *preset || base.starts_with(&format!("{preset}-")))
    else {
        return Err(Error::input(format!(
            "robot {}: the lab's controller knows {} (pkm's {}); a robot file for it keeps its \
             preset's name, optionally with a suffix after '-'",
            robot.name,
            LAB_ROBOT_KEYS
                .iter()
                .map(|(k, _)| *k)
                .collect::<Vec<_>>()
                .join(" and "),
            LAB_ROBOT_KEYS
                .iter()
                .map(|(_, p)| *p)
                .collect::<Vec<_>>()
                .join(" and ")
        )));
    };
    let g = geometry.to_array();
    let numbered = |name: &str| -> Option<u32> { name.strip_prefix("cf")?.parse().ok() };
    let same = robot.layouts.hole_configs_deg.iter().find_map(|(name, _)| {
        let l = robot.layouts.geometry(name)?;
        let equal = l
            .to_array()
            .iter()
            .zip(&g)
            .all(|(a, b)| (a - b).abs() <= 1e-9);
        equal.then(|| numbered(name)).flatten()
    });
    let used: Vec<u32> = robot
        .layouts
        .hole_configs_deg
        .keys()
        .filter_map(|n| numbered(n))
        .collect();
    let number = same.unwrap_or_else(|| (0..).find(|n| !used.contains(n)).unwrap_or(99));
    let m = &robot.mass;
    let rod4 = Body {
        mass_kg: m.rpu_rod_mass_kg,
        com_m: [0.0, m.rpu_rod_offset_m, 0.0],
        // The lab's axes for limb 4's rod: the permutation is its own inverse.
        inertia_kg_m2: m
            .rpu_rod_inertia_kg_m2
            .map(super::presets::rpu_rod_inertia_from_lab),
    };
    let bodies: [(&str, &Body); 9] = [
        ("p11", &m.ups_cylinders[0]),
        ("p12", &m.ups_rod),
        ("p21", &m.ups_cylinders[1]),
        ("p22", &m.ups_rod),
        ("p31", &m.ups_cylinders[2]),
        ("p32", &m.ups_rod),
        ("p41", &m.rpu_cylinder),
        ("p42", &rod4),
        ("pm", &m.platform),
    ];
    let s = &robot.strokes;
    // q_lim is the encoders': a calibrated robot's strokes are in the model's lengths.
    let offsets = robot
        .calibration
        .as_ref()
        .map_or([0.0; 4], |c| c.length_offsets_m);
    let min: Vec<f64> = (0..4).map(|i| s.min_length_m[i] - offsets[i]).collect();
    let max: Vec<f64> = (0..4).map(|i| s.max_length(i) - offsets[i]).collect();
    let mut text = format!(
        "# The lab controller's configuration for layout {} of {} (pkm {}), as configuration {}{}.\n\
         # Geometry: R1 R2 R3 R4 (m), beta2 beta3 (rad), r1 r2 r3 (m), alpha2 alpha3 (rad).\n\
         {key}:\n  geometry:\n    {number}: {}\n  physical_properties:\n",
        label,
        robot.name,
        env!("CARGO_PKG_VERSION"),
        number,
        if same.is_some() {
            format!(" (its hole configuration CF{number})")
        } else {
            " (a layout of no hole configuration: the first number the robot does not use)"
                .to_string()
        },
        lab_numbers(&g)
    );
    for (name, b) in bodies {
        text.push_str(&format!("    {name}: {}\n", lab_numbers(&lab_body(b))));
    }
    text.push_str(&format!(
        "  q_lim:\n    min: {}\n    max: {}\n",
        lab_numbers(&min),
        lab_numbers(&max)
    ));
    if let Some(c) = &robot.calibration {
        text.push_str(&format!(
            "# The robot is calibrated: its encoders read the model's lengths minus {} m (limbs \
             1-4). The controller's file has no place for them: apply them to the encoders' \
             zero, or the controller's own kinematics will disagree with the calibrated model by \
             that much.\n",
            lab_numbers(&c.length_offsets_m)
        ));
    }
    Ok(ControllerConfig {
        robot_key: key.to_string(),
        number,
        is_hole_configuration: same.is_some(),
        text,
    })
}
