//! The self-contained HTML report: tables, verdicts, every figure inline (and as an SVG file
//! beside the page), and an animated view of the robot along each exercise. No network access is
//! needed to open it.

use crate::table::{Cell, CellStatus, Table};
use pkm_core::error::Result;
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One figure: its SVG text and the file it is also written to.
#[derive(Debug, Clone)]
pub struct Figure {
    /// File name beside the report (e.g. `tr1_det.svg`).
    pub file: String,
    /// Caption under the figure.
    pub caption: String,
    /// The SVG document.
    pub svg: String,
}

/// One frame of the robot animation (fixed frame, m).
#[derive(Debug, Clone, Serialize)]
pub struct Frame {
    /// Time (s).
    pub t: f64,
    /// Platform anchors O + R·P_i.
    pub p: [[f64; 3]; 4],
    /// Per limb, the margin to its nearest limit (stroke or joint angle) in [0, 1].
    pub margin: [f64; 4],
    /// Near singular at this frame (lab thresholds).
    pub near: bool,
}

/// The animation of one exercise on one layout.
#[derive(Debug, Clone, Serialize)]
pub struct Animation {
    /// Base anchors A_i.
    pub base: [[f64; 3]; 4],
    /// Frames in time order.
    pub frames: Vec<Frame>,
    /// Near-singular stretches [t0, t1] (s).
    pub near: Vec<[f64; 2]>,
}

/// A section of the report (one exercise, typically).
#[derive(Debug, Clone)]
pub struct Section {
    /// Heading.
    pub title: String,
    /// Verdict lines (plain text, one per layout).
    pub verdict: Vec<String>,
    /// Tables under the verdict (margins, crossings and violations, alternatives).
    pub tables: Vec<Table>,
    /// Figures.
    pub figures: Vec<Figure>,
    /// Robot animations with a caption each.
    pub animations: Vec<(String, Animation)>,
}

/// The whole report.
#[derive(Debug, Clone)]
pub struct Report {
    /// Page title.
    pub title: String,
    /// Introductory lines (plain text).
    pub intro: Vec<String>,
    /// Result tables shown first.
    pub tables: Vec<Table>,
    /// Figures shown before the sections (e.g. the hole configurations).
    pub figures: Vec<Figure>,
    /// Sections.
    pub sections: Vec<Section>,
}

/// The terms of the paper and of pkm a report uses, for a person: each report ends with them.
pub const GLOSSARY: &[(&str, &str)] = &[
    ("3UPS-RPU, upv-5p", "The UPV's knee-rehabilitation robots: three UPS limbs and a central RPU strut (limb 4) moving the platform in 2 translations (xm, zm) and 2 rotations (θ about Y, ψ about the platform normal). upv-3ups-rpu is the paper's prototype, upv-5p the lab's current one."),
    ("CF0–CF8", "The hole configurations: the anchor layouts the robot's bored holes give. CF0 is the paper's original layout, CF1 the lab's usual one; a layout \"on the bored holes\" takes each anchor from a hole of some configuration."),
    ("R, Rm, ds", "Base radius R (R1 = R2 = R3) and platform radius Rm (r1 = r2 = r3) of the UPS anchors, and ds = R4, the offset along X of limb 4's base hinge (mm)."),
    ("βFD, βFI, βMD, βMI", "Angular positions of limbs 2 and 3's anchors: on the base (fixed) platform βFD = β2 and βFI = β3, on the mobile platform βMD = α2 and βMI = α3 (degrees, from the X axis)."),
    ("7v, 4v, 11v", "The design stages: 7 variables (R, ds, βFD, βFI, Rm, βMD, βMI) optimized per exercise; 4 variables (R, ds, βFD, βFI) with the mobile platform fixed (its median over the exercises, so one platform serves all); 11 variables, every anchor free."),
    ("via points", "The instants at which the optimization evaluates the exercise (11 by default, both ends included); every layout found is then checked densely, every 10 ms."),
    ("Σ F²", "The paper's objective: the sum of the squared actuator forces at the via points (N²). Smaller is gentler on the actuators."),
    ("Φx, det Φx", "The forward Jacobian Φx = ∂q/∂x of the actuated lengths q with respect to the pose x. det Φx = 0 is a Type-II (forward) singularity: the robot loses control of the platform and forces grow without bound."),
    ("det_ref", "The paper's reference determinant: the via-point det Φx of largest magnitude. The paper's constraint 2·det_ref·det − det² > 0 keeps every instant on det_ref's side, no sign change, no zero."),
    ("OTS angle", "Output Twist Screw angle: the smallest angle between the platform rotations each single actuator produces (0° to 90°). It goes to 0° at a Type-II singularity; the lab's controller calls a pose near singular below its floor (2° on the 3UPS-RPU)."),
    ("near singular", "The lab controller's criterion: OTS below its floor or |det Φx| below its floor (0.015 on the 3UPS-RPU). A layout that passes every limit but comes this near is NEAR SINGULAR, not FEASIBLE."),
    ("stroke margin", "How far each actuator stays from both ends of its stroke (mm); negative: outside its stroke."),
    ("joint angle", "The angle between a limb and the platform normal at its platform joint; the paper's limit is 45°, the lab profile's the robot's own (38° on limbs 1-3, 90° on limb 4 of the 3UPS-RPU)."),
    ("capacity headroom", "Each actuator's force capacity (the controller's command clamp: 142.3 N on limbs 1-3, 1233.4 N on limb 4 of the lab's robots) minus its largest force (N). A limit under the lab profile only: under the paper profile it is shown, not checked."),
    ("profiles: paper, lab", "paper: the paper's limits (strokes, 45° joint angles, det Φx keeps its sign). lab: the robot's lab joint limits, its actuator capacity and its controller's near-singular criterion at every instant. Every verdict states its profile."),
    ("buildable", "A layout whose every build within a tolerance (e.g. ±1 mm, ±0.5° on each anchor) passes too, not only the nominal one."),
    ("✓ certified", "Proven by interval arithmetic over every instant of the exercise (and every build within the tolerance for the buildable row), not only at samples, under the profile its row states."),
    ("fallback", "An exercise no 4-variable layout runs is shown with its 7-variable layout instead, marked."),
    ("verdicts", "FEASIBLE (every limit holds), NEAR SINGULAR (it holds, but the lab's criterion fires), INFEASIBLE (a limit fails: the reason says which and when), NOT USABLE (the nominal layout passes, a build within the tolerance or the certificate does not)."),
];

/// An id for an anchor of the page: the text's letters and digits, lowercased, joined by `-`.
pub fn anchor(text: &str) -> String {
    let mut out = String::new();
    for c in text.chars() {
        if c.is_alphanumeric() {
            out.extend(c.to_lowercase());
        } else if !out.ends_with('-') && !out.is_empty() {
            out.push('-');
        }
    }
    out.trim_end_matches('-').to_string()
}

/// Escape text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A result table as HTML; each cell's class says what it shows (`bad` for no feasible
/// layout, `fallback` for a fallback).
pub fn table_html(t: &Table) -> String {
    let class = |c: &Cell| match c.status {
        CellStatus::Infeasible => " class=\"bad\"",
        CellStatus::Fallback => " class=\"fallback\"",
        CellStatus::Feasible | CellStatus::Plain | CellStatus::Copy => "",
    };
    let mut out = format!(
        "<h2 id=\"{}\">{}</h2>\n<table>\n<tr><th></th>",
        anchor(&t.title),
        escape(&t.title)
    );
    for c in &t.header {
        let _ = write!(out, "<th{}>{}</th>", class(c), escape(&c.text));
    }
    out.push_str("</tr>\n");
    for (label, cells) in &t.rows {
        let _ = write!(out, "<tr><th>{}</th>", escape(label));
        // A row of one value in a table of several columns (a layout's 11 numbers under its
        // margins) spans them all: every row has the header's width.
        let span = if cells.len() == 1 && t.header.len() > 1 {
            format!(" colspan=\"{}\"", t.header.len())
        } else {
            String::new()
        };
        for c in cells {
            if c.status == CellStatus::Copy {
                let _ = write!(
                    out,
                    "<td class=\"copy\"{span}><code>{0}</code> <button type=\"button\" class=\"pkm-copy\" data-copy=\"{0}\">copy</button></td>",
                    escape(&c.text)
                );
            } else {
                let _ = write!(out, "<td{}{span}>{}</td>", class(c), escape(&c.text));
            }
        }
        out.push_str("</tr>\n");
    }
    out.push_str("</table>\n");
    if !t.notes.is_empty() {
        out.push_str("<ul class=\"notes\">\n");
        for n in &t.notes {
            let _ = writeln!(out, "<li>{}</li>", escape(n));
        }
        out.push_str("</ul>\n");
    }
    out
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0;font-size:90%}th,td{border:1px solid #bbb;padding:3px 8px;text-align:right}\
th{background:#eef}td.bad{color:#b00;font-weight:bold}.fallback{color:#a60}figure{display:inline-block;margin:0.5em;vertical-align:top}\
figcaption{font-size:85%;color:#444;max-width:640px}.verdict p{margin:0.2em 0;font-weight:600}td.copy{text-align:left}td.copy code{font-size:85%}h3{font-size:100%;margin:0.8em 0 0}\
.anim{display:inline-block;border:1px solid #ccc;padding:0.5em;margin:0.5em}section{border-top:2px solid #ccd;margin-top:1.5em}\
figure{max-width:100%}figure svg,.anim canvas{max-width:100%;height:auto}table{display:block;overflow-x:auto;max-width:100%}\
.anim{max-width:calc(100% - 2em)}nav.contents ol{columns:2;font-size:90%}dl.glossary dt{font-weight:600;margin-top:0.4em}dl.glossary dd{margin-left:1.5em}";

/// The copy buttons: the clipboard where the browser allows it (a page opened from a file may
/// not), else the value selected for Ctrl-C.
const COPY_JS: &str = "document.querySelectorAll('button.pkm-copy').forEach(function(b){b.addEventListener('click',function(){\
var v=b.getAttribute('data-copy');var done=function(){b.textContent='copied';setTimeout(function(){b.textContent='copy';},1500);};\
var pick=function(){var r=document.createRange();r.selectNodeContents(b.previousElementSibling);var s=window.getSelection();s.removeAllRanges();s.addRange(r);\
try{if(document.execCommand('copy')){done();}}catch(e){}};\
if(navigator.clipboard&&window.isSecureContext){navigator.clipboard.writeText(v).then(done,pick);}else{pick();}});});";

fn figure_html(f: &Figure) -> String {
    // Inline SVG: strip any XML prolog so it nests in HTML.
    let svg = match f.svg.find("<svg") {
        Some(i) => &f.svg[i..],
        None => f.svg.as_str(),
    };
    format!(
        "<figure>{svg}<figcaption>{} (<a href=\"{}\">{}</a>)</figcaption></figure>\n",
        escape(&f.caption),
        escape(&f.file),
        escape(&f.file)
    )
}

fn section_id(k: usize, title: &str) -> String {
    format!("s{}-{}", k + 1, anchor(title))
}

/// The table of contents: the result tables, the figures shown first, each section with its
/// tables, and the glossary.
fn contents_html(report: &Report) -> String {
    let mut h = String::from("<nav class=\"contents\"><h2 id=\"contents\">Contents</h2>\n<ol>\n");
    for t in &report.tables {
        let _ = writeln!(
            h,
            "<li><a href=\"#{}\">{}</a></li>",
            anchor(&t.title),
            escape(&t.title)
        );
    }
    if !report.figures.is_empty() {
        let _ = writeln!(
            h,
            "<li><a href=\"#figures\">Figures: {}</a></li>",
            escape(
                &report
                    .figures
                    .iter()
                    .map(|f| f.caption.as_str())
                    .collect::<Vec<_>>()
                    .join("; ")
            )
        );
    }
    for (k, s) in report.sections.iter().enumerate() {
        let _ = write!(
            h,
            "<li><a href=\"#{}\">{}</a>",
            section_id(k, &s.title),
            escape(&s.title)
        );
        if !s.tables.is_empty() {
            h.push_str("<ul>");
            for t in &s.tables {
                let _ = write!(
                    h,
                    "<li><a href=\"#{}-{}\">{}</a></li>",
                    section_id(k, &s.title),
                    anchor(&t.title),
                    escape(&t.title)
                );
            }
            h.push_str("</ul>");
        }
        h.push_str("</li>\n");
    }
    h.push_str("<li><a href=\"#glossary\">Glossary</a></li>\n</ol></nav>\n");
    h
}

/// The glossary of the paper's and pkm's terms ([`GLOSSARY`]).
fn glossary_html() -> String {
    let mut h =
        String::from("<section id=\"glossary\"><h2>Glossary</h2>\n<dl class=\"glossary\">\n");
    for (term, meaning) in GLOSSARY {
        let _ = writeln!(h, "<dt>{}</dt><dd>{}</dd>", escape(term), escape(meaning));
    }
    h.push_str("</dl></section>\n");
    h
}

/// The page as one HTML string.
pub fn render(report: &Report) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><meta name=\"viewport\" content=\"width=device-width\"><title>{}</title><style>{STYLE}</style></head>\n<body>\n<h1>{}</h1>\n",
        escape(&report.title),
        escape(&report.title)
    );
    for l in &report.intro {
        let _ = writeln!(h, "<p>{}</p>", escape(l));
    }
    h.push_str(&contents_html(report));
    for t in &report.tables {
        h.push_str(&table_html(t));
    }
    if !report.figures.is_empty() {
        h.push_str("<div id=\"figures\"></div>\n");
    }
    for f in &report.figures {
        h.push_str(&figure_html(f));
    }
    for (k, s) in report.sections.iter().enumerate() {
        let _ = writeln!(
            h,
            "<section id=\"{}\"><h2>{}</h2>",
            section_id(k, &s.title),
            escape(&s.title)
        );
        if !s.verdict.is_empty() {
            h.push_str("<div class=\"verdict\">");
            for l in &s.verdict {
                let _ = write!(h, "<p>{}</p>", escape(l));
            }
            h.push_str("</div>\n");
        }
        for t in &s.tables {
            // A section's tables are its sub-headings, their anchors under the section's.
            let id = format!("{}-{}", section_id(k, &s.title), anchor(&t.title));
            h.push_str(
                &table_html(t)
                    .replacen(
                        &format!("<h2 id=\"{}\">", anchor(&t.title)),
                        &format!("<h3 id=\"{id}\">"),
                        1,
                    )
                    .replacen("</h2>", "</h3>", 1),
            );
        }
        for (caption, a) in &s.animations {
            // An animation is numbers and booleans only: it always serializes.
            let data = serde_json::to_string(a)
                .unwrap_or_default()
                .replace("</", "<\\/");
            let _ = write!(
                h,
                "<script type=\"application/json\" class=\"pkm-animation\">{data}</script>\n\
                 <div class=\"anim\"><canvas width=\"640\" height=\"440\"></canvas><br>\
                 <button type=\"button\">play</button> <input type=\"range\" min=\"0\" value=\"0\"> \
                 <span class=\"pkm-time\"></span><div>{}</div></div>\n",
                escape(caption)
            );
        }
        for f in &s.figures {
            h.push_str(&figure_html(f));
        }
        h.push_str("</section>\n");
    }
    h.push_str(&glossary_html());
    let _ = write!(
        h,
        "<script>{}</script>\n<script>{COPY_JS}</script>\n</body></html>\n",
        include_str!("assets/robot_view.js")
    );
    h
}

/// Write `report.html` and every figure's SVG into `dir`; returns the page's path.
pub fn write(dir: &Path, report: &Report) -> Result<PathBuf> {
    write_with(dir, report, &[])
}

/// [`write()`], with more files (name, bytes) written into `dir` together with the page: every
/// file is staged first and then renamed, so a failure leaves the previous set in place.
pub fn write_with(dir: &Path, report: &Report, extra: &[(&str, Vec<u8>)]) -> Result<PathBuf> {
    let page = dir.join("report.html");
    let mut files: Vec<(PathBuf, Vec<u8>)> = report
        .figures
        .iter()
        .chain(report.sections.iter().flat_map(|s| s.figures.iter()))
        .map(|f| (dir.join(&f.file), f.svg.clone().into_bytes()))
        .collect();
    files.extend(extra.iter().map(|(n, b)| (dir.join(n), b.clone())));
    files.push((page.clone(), render(report).into_bytes()));
    crate::fs::write_all_atomic(&files)?;
    Ok(page)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tables_become_html_with_status_classes() {
        let t = Table {
            title: "Table 2: objective".into(),
            header: vec![
                Cell::new("tr1", CellStatus::Plain),
                Cell::new("tr6 (7v fallback)", CellStatus::Fallback),
            ],
            rows: vec![(
                "F 7v".into(),
                vec![
                    Cell::new("1.5e5", CellStatus::Feasible),
                    Cell::new("infeasible", CellStatus::Infeasible),
                ],
            )],
            notes: vec!["tr6: note".into()],
        };
        let h = table_html(&t);
        assert!(h.contains("<h2 id=\"table-2-objective\">Table 2: objective</h2>"));
        assert!(h.contains("<th>tr1</th>") && h.contains("<td>1.5e5</td>"));
        assert!(h.contains("<td class=\"bad\">infeasible</td>"));
        assert!(h.contains("<th class=\"fallback\">tr6 (7v fallback)</th>"));
        assert!(h.contains("<li>tr6: note</li>"));
    }

    #[test]
    fn page_is_self_contained() {
        let r = Report {
            title: "t <1>".into(),
            intro: vec!["hello".into()],
            tables: vec![],
            figures: vec![Figure {
                file: "a.svg".into(),
                caption: "cap".into(),
                svg: "<?xml version=\"1.0\"?><svg xmlns=\"http://www.w3.org/2000/svg\"></svg>"
                    .into(),
            }],
            sections: vec![],
        };
        let h = render(&r);
        assert!(h.contains("<title>t &lt;1&gt;</title>"));
        assert!(h.contains("<figure><svg xmlns=\"http://www.w3.org/2000/svg\"></svg>"));
        // Nothing is fetched: the only address left is the SVG namespace, which names, not loads.
        let rest = h.replace("xmlns=\"http://www.w3.org/2000/svg\"", "");
        assert!(
            !rest.contains("http:") && !rest.contains("https:"),
            "{rest}"
        );
        assert!(!h.contains("<script src") && !h.contains("<link"));
    }
}
