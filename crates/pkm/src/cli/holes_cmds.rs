//! `pkm holes` and `pkm plan`: layouts on the holes bored in the platforms.

use super::args::{outln, print_json, ModelArgs};
use super::args::{GridArgs, LimitsArgs, LoadArgs};
use clap::Args;
use pkm_core::error::{Error, Result};
use pkm_core::holes::{self, Catalogue, HoleLayout};
use pkm_core::request::Question;
use pkm_core::request::{ExerciseSpec, HolesReply, HolesRequest, NewHoles, PlanRequest};
use pkm_core::robot::Robot;
use pkm_report::plot::{render_sheet, Format};
use pkm_report::text::{geometry_values, hole_csv, hole_table, hole_text, layout_line};
use std::path::PathBuf;
use std::sync::Arc;

/// Options shared by `pkm holes` and `pkm plan`.
#[derive(Debug, Args)]
pub struct CatalogueArgs {
    /// Hole catalogue: `built` (the holes bored for the robot's configurations, CF0-CF8 on the
    /// 3UPS-RPU, mixed and matched) or a TOML file.
    #[arg(long, default_value = "built", value_name = "built|FILE")]
    pub catalogue: String,
    /// The patient's force along the (single) exercise, replacing the constant load (as for
    /// `pkm check --force-file`); a lab folder or a trajectory TOML's `force_file` brings its own.
    #[arg(long, value_name = "FILE")]
    pub force_file: Option<PathBuf>,
    #[command(flatten)]
    pub sampling: GridArgs,
    /// The most layouts a search examines (those whose limbs each keep their own limits;
    /// default 2e7, a few minutes for 10 s at 100 Hz on 2 cores): a larger one is refused with
    /// its estimate. Not with --suggest.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    pub max_layouts: Option<f64>,
    #[command(flatten)]
    pub load: LoadArgs,
    #[command(flatten)]
    pub limits: LimitsArgs,
    /// JSON output.
    #[arg(long)]
    pub json: bool,
}

/// Arguments of `pkm holes`.
#[derive(Debug, Args)]
pub struct HolesArgs {
    /// Built-in exercise or trajectory file; with --suggest, several separated by commas.
    #[arg(value_name = "TRAJ")]
    pub traj: String,
    #[command(flatten)]
    pub common: CatalogueArgs,
    /// Runners-up listed after the best.
    #[arg(long, default_value_t = pkm_core::request::DEFAULT_RANKING)]
    pub ranking: usize,
    /// When the catalogue cannot serve the exercise(s): the fewest new holes to bore (up to
    /// three more per exercise; holes chosen for one exercise serve the others too).
    #[arg(long)]
    pub suggest: bool,
    /// With --suggest: the candidate new holes, a catalogue file (default: radii every 10 mm and
    /// angles every 5° within the robot's design bounds, the paper's (16) on the 3UPS-RPU).
    #[arg(long, value_name = "FILE")]
    pub grid: Option<PathBuf>,
    /// Skip the continuous 11-number optimum reported beside the catalogue's best.
    #[arg(long)]
    pub no_continuous: bool,
    /// Accept a layout only with an interval certificate (`pkm certify`) over every instant,
    /// and every build within --tolerance if given: the best layouts are tried in order.
    #[arg(long)]
    pub certify: bool,
    /// Write the hole drawings (holes_base_mobile.svg), the hole table (holes.csv) and the
    /// answer (holes.json) into this directory; with --suggest, per exercise that needs new
    /// holes holes_EXERCISE_base_mobile.svg and holes_EXERCISE.csv, and suggest.json.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

/// Arguments of `pkm plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// The session's exercises, separated by commas (built-in names or trajectory files).
    #[arg(value_name = "EX1,EX2,...")]
    pub exercises: String,
    #[command(flatten)]
    pub common: CatalogueArgs,
}

impl CatalogueArgs {
    fn catalogue(&self, robot: &Robot) -> Result<Catalogue> {
        pkm_core::request::catalogue_for(&self.catalogue, robot, "catalogue")
    }
}

/// The exercises of a comma-separated list, the force file going with a single one.
fn exercise_specs(list: &str, force_file: Option<&std::path::Path>) -> Result<Vec<ExerciseSpec>> {
    let names: Vec<&str> = list.split(',').map(str::trim).collect();
    if names.iter().all(|s| s.is_empty()) {
        return Err(Error::input("no exercise given"));
    }
    if names.iter().any(|s| s.is_empty()) {
        return Err(Error::input(format!(
            "an empty name in the list of exercises '{list}' (names separated by single commas)"
        )));
    }
    let mut out: Vec<ExerciseSpec> = names.into_iter().map(ExerciseSpec::named).collect();
    if let Some(f) = force_file {
        if out.len() != 1 {
            return Err(Error::input(format!(
                "--force-file: goes with one exercise, got {} (give each its force in a lab \
                 folder or a trajectory file's force_file)",
                out.len()
            )));
        }
        out[0].force_file = Some(f.to_path_buf());
    }
    Ok(out)
}

fn write_outputs(
    dir: &PathBuf,
    catalogue: &Catalogue,
    layout: &HoleLayout,
    json: String,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), "create", e))?;
    let sheet = render_sheet(
        "Holes of the layout: base and mobile platform",
        &pkm_report::figures::catalogue_holes(catalogue, layout),
        2,
        Format::Svg,
        1200,
        620,
    )?;
    pkm_report::fs::write_all_atomic(&[
        (dir.join("holes_base_mobile.svg"), sheet),
        (dir.join("holes.csv"), hole_csv(layout).into_bytes()),
        (dir.join("holes.json"), json.into_bytes()),
    ])
}

/// Per exercise that needs a new hole: its drawing and hole table; and the answer.
fn write_suggestion(
    dir: &PathBuf,
    catalogue: &Catalogue,
    s: &pkm_core::workflow::Suggestion,
    json: String,
) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir.display(), "create", e))?;
    let mut files = vec![(dir.join("suggest.json"), json.into_bytes())];
    for (e, layout) in s.layouts.iter().filter(|(_, l)| l.new_holes > 0) {
        let sheet = render_sheet(
            &format!("Holes of the layout for {e}: new holes to bore"),
            &pkm_report::figures::catalogue_holes(catalogue, layout),
            2,
            Format::Svg,
            1200,
            620,
        )?;
        // Exercise names are unique (checked on input); keep them file-name safe.
        let stem: String = e
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        files.push((dir.join(format!("holes_{stem}_base_mobile.svg")), sheet));
        files.push((
            dir.join(format!("holes_{stem}.csv")),
            hole_csv(layout).into_bytes(),
        ));
    }
    pkm_report::fs::write_all_atomic(&files)
}

pub(super) fn holes_cmd(model: &ModelArgs, a: &HolesArgs) -> Result<i32> {
    let robot = Arc::new(model.robot()?);
    let catalogue = a.common.catalogue(&robot)?;
    let request = HolesRequest {
        model: model.spec()?.robot_only(),
        catalogue: a.common.catalogue.as_str().into(),
        exercises: exercise_specs(&a.traj, a.common.force_file.as_deref())?,
        sampling: a.common.sampling.spec(),
        load: a.common.load.spec()?,
        limits: a.common.limits.spec()?,
        ranking: a.ranking,
        suggest: a.suggest,
        grid: a.grid.as_ref().map(|g| g.display().to_string()),
        no_continuous: a.no_continuous,
        certify: a.certify,
        max_layouts: a.common.max_layouts,
    };
    request.validate()?;
    if super::args::print_request(&request)? {
        // Printing the request writes nothing: the directory is not made.
        return Ok(0);
    }
    if let Some(dir) = &a.out {
        // Said before the search, not after it.
        pkm_report::fs::ensure_output_dir(dir, "--out")?;
    }
    let bar = super::progress::Progress::delayed(
        1,
        if a.suggest { "exercises" } else { "layouts" },
        a.common.json,
        std::time::Duration::from_millis(500),
    );
    let reply = bar.run(&request)?;
    let ans = match reply {
        HolesReply::Suggest(s) => return suggest_output(&catalogue, a, &s),
        HolesReply::Best(b) => *b,
    };
    let usable = ans.usable;
    let reply = &ans;
    let ans = &ans.answer;
    let json = serde_json::to_string_pretty(reply)
        .map_err(|e| Error::Output(format!("cannot write JSON: {e}")))?;
    if let (Some(dir), Some(best)) = (&a.out, &ans.best) {
        write_outputs(dir, &catalogue, best, format!("{json}\n"))?;
    }
    if a.common.json {
        print_json(reply)?;
    } else {
        outln!(
            "{} on catalogue {} ({} profile): {} layouts searched, {} pass the dense check ({} samples); search {:.2} s",
            ans.trajectory,
            ans.catalogue,
            ans.profile,
            ans.searched,
            ans.feasible,
            ans.samples,
            ans.search_seconds
        );
        match &ans.best {
            Some(b) => {
                outln!("best: {}", layout_line(b));
                super::args::print_text(&hole_table(b))?;
                outln!("--geometry-values {}", geometry_values(&b.geometry));
                if let Some(m) = &ans.margins {
                    outln!("margins: {}", m.summary());
                }
                if let Some(t) = &ans.tolerance {
                    outln!("{}", t.summary());
                }
                if let Some(c) = &ans.certificate {
                    outln!(
                        "certificate: {} ({} layout(s) tried)",
                        c.summary(),
                        ans.certify_tried.unwrap_or(1)
                    );
                }
                for (k, r) in ans.ranking.iter().enumerate() {
                    outln!("{}. {}", k + 2, layout_line(r));
                }
                match ans.continuous_optimum_n2 {
                    Some(c) => outln!(
                        "continuous optimum over all 11 numbers (the robot's design bounds): Σ F² = {:.4e} N² (the catalogue's best costs {:+.1} % more)",
                        c,
                        (b.objective_n2 / c - 1.0) * 100.0
                    ),
                    None if !a.no_continuous => {
                        outln!("continuous optimum over all 11 numbers: none found")
                    }
                    None => {}
                }
                if let Some(dir) = &a.out {
                    outln!(
                        "wrote {}/holes_base_mobile.svg, holes.csv, holes.json",
                        dir.display()
                    );
                }
            }
            None => {
                outln!("no layout of the catalogue runs {}:", ans.trajectory);
                for r in &ans.reasons {
                    outln!("  {r}");
                }
                outln!("(`--suggest` finds the fewest new holes to bore)");
            }
        }
    }
    Ok(if usable { 0 } else { 1 })
}

fn suggest_output(catalogue: &Catalogue, a: &HolesArgs, answer: &NewHoles) -> Result<i32> {
    let s = &answer.suggestion;
    if let Some(dir) = &a.out {
        let json = serde_json::to_string_pretty(answer)
            .map_err(|e| Error::Output(format!("cannot write JSON: {e}")))?;
        write_suggestion(dir, catalogue, s, format!("{json}\n"))?;
    }
    if a.common.json {
        print_json(answer)?;
    } else {
        outln!(
            "new holes from {} for {} (catalogue {}, {} profile)",
            s.grid,
            s.exercises.join(", "),
            s.catalogue,
            s.profile
        );
        for e in &s.served_already {
            outln!("{e}: served by the catalogue already (no new hole)");
            if let Some(l) = s.layouts.get(e) {
                outln!("  --geometry-values {}", geometry_values(&l.geometry));
            }
        }
        for h in &s.new_holes {
            outln!(
                "bore on the {} for limb {}: {} at x = {:.1} mm, y = {:.1} mm (serves {})",
                if h.platform == holes::Platform::Base {
                    "base"
                } else {
                    "mobile platform"
                },
                h.limb,
                if h.platform == holes::Platform::Base && h.limb == 4 {
                    // Limb 4's hinge moves along x: an offset, not a radius.
                    format!("ds = {:.3} m", h.radius_m)
                } else {
                    hole_text(h.radius_m, h.angle_deg).trim_end().to_string()
                },
                h.x_mm,
                h.y_mm,
                h.serves.join(", ")
            );
        }
        for (e, l) in &s.layouts {
            if s.served_already.contains(e) {
                continue;
            }
            outln!("{e}: {}", layout_line(l));
            super::args::print_text(&hole_table(l))?;
            if let Some(m) = s.margins.get(e) {
                outln!("margins: {}", m.summary());
            }
            outln!("--geometry-values {}", geometry_values(&l.geometry));
        }
        for e in &s.unserved {
            outln!(
                "{e}: no layout with up to {} new holes from the grid (beyond those above) runs it",
                pkm_core::workflow::MAX_NEW_HOLES
            );
        }
        for (e, n) in &s.incomplete {
            outln!(
                "{e}: {n} searches of new holes not run (each would examine more than {:.0e} \
                 layouts): its count and Σ F² are not proven",
                pkm_core::workflow::MAX_SUGGEST_LAYOUTS
            );
        }
        if s.unserved.is_empty() && !s.new_holes.is_empty() {
            outln!(
                "{}",
                if s.fewest_proven {
                    "the fewest new holes on the grid (proven: no exercise alone needs fewer)"
                } else {
                    "new holes chosen exercise by exercise: the session might need fewer"
                }
            );
        }
        outln!(
            "{} candidate new holes on the grid, {:.2} s",
            s.candidates,
            s.seconds
        );
    }
    Ok(if answer.usable { 0 } else { 1 })
}

pub(super) fn plan_cmd(model: &ModelArgs, a: &PlanArgs) -> Result<i32> {
    let request = PlanRequest {
        model: model.spec()?.robot_only(),
        catalogue: a.common.catalogue.as_str().into(),
        exercises: exercise_specs(&a.exercises, a.common.force_file.as_deref())?,
        sampling: a.common.sampling.spec(),
        load: a.common.load.spec()?,
        limits: a.common.limits.spec()?,
        max_layouts: a.common.max_layouts,
    };
    if super::args::print_request(&request)? {
        return Ok(0);
    }
    let bar = super::progress::Progress::delayed(
        request.exercises.len() as u64,
        "exercises searched",
        a.common.json,
        std::time::Duration::from_millis(500),
    );
    let answer = bar.run(&request)?;
    let p = &answer.plan;
    if a.common.json {
        print_json(&answer)?;
    } else {
        outln!(
            "{} exercises on catalogue {} ({} profile): {} layout(s){}; {:.2} s",
            p.exercises.len(),
            p.catalogue,
            p.profile,
            p.groups.len(),
            if p.unserved.is_empty() {
                String::new()
            } else {
                format!(", {} exercise(s) unserved", p.unserved.len())
            },
            p.seconds
        );
        for (k, g) in p.groups.iter().enumerate() {
            let objs: Vec<String> = g
                .exercises
                .iter()
                .map(|e| format!("{e} {:.3e} N²", g.objective_n2[e]))
                .collect();
            outln!(
                "layout {}{}: {}",
                k + 1,
                g.layout
                    .configuration
                    .as_ref()
                    .map_or(String::new(), |c| format!(" ({})", c.to_uppercase())),
                objs.join(", ")
            );
            super::args::print_text(&hole_table(&g.layout))?;
            outln!("--geometry-values {}", geometry_values(&g.geometry));
        }
        for e in &p.unserved {
            outln!("{e}: no layout of the catalogue runs it");
            for r in p.reasons.get(e).into_iter().flatten() {
                outln!("  {r}");
            }
        }
    }
    Ok(if answer.usable { 0 } else { 1 })
}
