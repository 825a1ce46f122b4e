//! The self-contained HTML report: tables, verdicts, every figure inline (and as an SVG file
//! beside the page), and an animated view of the robot along each exercise. No network access is
//! needed to open it.

use pkm_core::error::{Error, Result};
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
    /// Verdict lines (plain text, one per line).
    pub verdict: Vec<String>,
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
    /// Markdown tables (as `pkm study` writes them) shown first.
    pub tables_markdown: Vec<String>,
    /// Figures shown before the sections (e.g. the hole configurations).
    pub figures: Vec<Figure>,
    /// Sections.
    pub sections: Vec<Section>,
}

/// Escape text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The subset of Markdown that `pkm` writes (headings, pipe tables, bullet notes) as HTML.
pub fn markdown_to_html(md: &str) -> String {
    let mut out = String::new();
    let mut in_table = false;
    let mut header_done = false;
    let mut in_list = false;
    for line in md.lines() {
        let l = line.trim();
        if l.starts_with('|') {
            if in_list {
                out.push_str("</ul>\n");
                in_list = false;
            }
            let cells: Vec<&str> = l.trim_matches('|').split('|').map(str::trim).collect();
            if cells
                .iter()
                .all(|c| !c.is_empty() && c.chars().all(|ch| ch == '-' || ch == ':'))
            {
                continue;
            }
            if !in_table {
                out.push_str("<table>\n");
                in_table = true;
                header_done = false;
            }
            let tag = if header_done { "td" } else { "th" };
            out.push_str("<tr>");
            for c in cells {
                let class = if c.contains("infeasible") || c == "none" {
                    " class=\"bad\""
                } else {
                    ""
                };
                let _ = write!(out, "<{tag}{class}>{}</{tag}>", escape(c));
            }
            out.push_str("</tr>\n");
            header_done = true;
            continue;
        }
        if in_table {
            out.push_str("</table>\n");
            in_table = false;
        }
        if let Some(h) = l.strip_prefix("# ") {
            let _ = writeln!(out, "<h2>{}</h2>", escape(h));
        } else if let Some(item) = l.strip_prefix("- ") {
            if !in_list {
                out.push_str("<ul class=\"notes\">\n");
                in_list = true;
            }
            let _ = writeln!(out, "<li>{}</li>", escape(item));
        } else if !l.is_empty() {
            let _ = writeln!(out, "<p>{}</p>", escape(l));
        }
    }
    if in_table {
        out.push_str("</table>\n");
    }
    if in_list {
        out.push_str("</ul>\n");
    }
    out
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;color:#222}\
table{border-collapse:collapse;margin:1em 0;font-size:90%}th,td{border:1px solid #bbb;padding:3px 8px;text-align:right}\
th{background:#eef}td.bad{color:#b00;font-weight:bold}figure{display:inline-block;margin:0.5em;vertical-align:top}\
figcaption{font-size:85%;color:#444;max-width:640px}.verdict{font-family:monospace;white-space:pre-wrap;background:#f6f6f6;padding:0.5em}\
.anim{display:inline-block;border:1px solid #ccc;padding:0.5em;margin:0.5em}section{border-top:2px solid #ccd;margin-top:1.5em}";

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

/// The page as one HTML string.
pub fn render(report: &Report) -> String {
    let mut h = String::new();
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{}</title><style>{STYLE}</style></head>\n<body>\n<h1>{}</h1>\n",
        escape(&report.title),
        escape(&report.title)
    );
    for l in &report.intro {
        let _ = writeln!(h, "<p>{}</p>", escape(l));
    }
    for t in &report.tables_markdown {
        h.push_str(&markdown_to_html(t));
    }
    for f in &report.figures {
        h.push_str(&figure_html(f));
    }
    for s in &report.sections {
        let _ = writeln!(h, "<section><h2>{}</h2>", escape(&s.title));
        if !s.verdict.is_empty() {
            let _ = writeln!(
                h,
                "<div class=\"verdict\">{}</div>",
                escape(&s.verdict.join("\n"))
            );
        }
        for (caption, a) in &s.animations {
            let data = serde_json::to_string(a)
                .expect("animation serializes")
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
    let _ = write!(
        h,
        "<script>{}</script>\n</body></html>\n",
        include_str!("assets/robot_view.js")
    );
    h
}

/// Write `report.html` and every figure's SVG into `dir`; returns the page's path.
pub fn write(dir: &Path, report: &Report) -> Result<PathBuf> {
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::Io(format!("{}: cannot create: {e}", dir.display())))?;
    let all = report
        .figures
        .iter()
        .chain(report.sections.iter().flat_map(|s| s.figures.iter()));
    for f in all {
        let p = dir.join(&f.file);
        std::fs::write(&p, &f.svg)
            .map_err(|e| Error::Io(format!("{}: cannot write: {e}", p.display())))?;
    }
    let page = dir.join("report.html");
    std::fs::write(&page, render(report))
        .map_err(|e| Error::Io(format!("{}: cannot write: {e}", page.display())))?;
    Ok(page)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn markdown_tables_become_html() {
        let md = "# Table 2: objective\n\n| | tr1 | tr6 |\n|---|---|---|\n| F 7v | 1.5e5 | infeasible |\n\n- tr6: note\n";
        let h = markdown_to_html(md);
        assert!(h.contains("<h2>Table 2: objective</h2>"));
        assert!(h.contains("<th>tr1</th>") && h.contains("<td>1.5e5</td>"));
        assert!(h.contains("<td class=\"bad\">infeasible</td>"));
        assert!(h.contains("<li>tr6: note</li>"));
        assert!(!h.contains("---"));
    }

    #[test]
    fn page_is_self_contained() {
        let r = Report {
            title: "t <1>".into(),
            intro: vec!["hello".into()],
            tables_markdown: vec![],
            figures: vec![Figure {
                file: "a.svg".into(),
                caption: "cap".into(),
                svg: "<?xml version=\"1.0\"?><svg></svg>".into(),
            }],
            sections: vec![],
        };
        let h = render(&r);
        assert!(h.contains("<title>t &lt;1&gt;</title>"));
        assert!(h.contains("<figure><svg></svg>"));
        assert!(!h.contains("http://") || !h.contains("src=\"http"));
        assert!(!h.contains("<script src"));
    }
}
