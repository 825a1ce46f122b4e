//! Figures, the HTML report (rendered in headless Chromium) and the controller export.

use crate::common::{pkm, pkm_fails, pkm_json};
use std::path::{Path, PathBuf};
use std::process::Command;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pkm-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn every_plot_kind_renders_an_svg_with_title_and_axes() {
    let dir = temp_dir("plots");
    let cases: [(&str, &str, &[&str]); 10] = [
        (
            "det",
            "det Phi_x vs time",
            &["time (s)", "det Phi_x (m^2)", "det = 0 at 12.40 s"],
        ),
        (
            "ots",
            "min OTS angle vs time",
            &[
                "time (s)",
                "min OTS angle (deg)",
                "2 deg (lab near-singular)",
            ],
        ),
        (
            "forces",
            "actuator forces",
            &["time (s)", "force (N)", "limb 4"],
        ),
        ("power", "actuator power", &["time (s)", "power (W)"]),
        (
            "lengths",
            "actuator lengths and strokes",
            &["time (s)", "length (m)", "stroke"],
        ),
        (
            "angles",
            "joint angles",
            &["time (s)", "angle to platform normal (deg)", "limit 45 deg"],
        ),
        (
            "track",
            "forward-kinematics tracking",
            &["time (s)", "xm (m)", "assembly-mode change"],
        ),
        (
            "layout",
            "Layout",
            &["X (m)", "Y (m)", "Z (m)", "base anchors A1-A3"],
        ),
        (
            "map",
            "Singularity map",
            &["xm (m)", "zm (m)", "tr1-experiment"],
        ),
        (
            "holes",
            "Hole configurations CF0-CF8",
            &["CF0", "CF8", "X (m)"],
        ),
    ];
    for (kind, title, labels) in cases {
        let out = dir.join(format!("{kind}.svg"));
        // A map is of one layout (it refuses --compare); the holes' sheet draws the robot's
        // configurations alone (it refuses an exercise and layouts); the others draw both.
        let mut args = vec!["plot", kind];
        if kind != "holes" {
            args.extend(["tr1-experiment", "--geometry", "cf0"]);
        }
        if kind != "map" && kind != "holes" {
            args.extend(["--compare", "cf1"]);
        }
        args.extend(["--out", out.to_str().unwrap()]);
        let o = pkm(&args);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{kind}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let svg = std::fs::read_to_string(&out).unwrap();
        assert!(svg.len() > 1000 && svg.contains("<svg"), "{kind}: empty");
        assert!(svg.contains(title), "{kind}: no title '{title}'");
        for l in labels {
            assert!(svg.contains(l), "{kind}: no '{l}'");
        }
    }
    // PNG on request.
    let png = dir.join("det.png");
    let o = pkm(&[
        "plot",
        "det",
        "tr5",
        "--geometry",
        "cf3",
        "--out",
        png.to_str().unwrap(),
        "--width",
        "640",
        "--height",
        "400",
    ]);
    assert_eq!(o.status.code(), Some(0));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert_eq!(u32::from_be_bytes(bytes[16..20].try_into().unwrap()), 640);
    assert_eq!(u32::from_be_bytes(bytes[20..24].try_into().unwrap()), 400);
    // Side views at chosen times.
    let lay = dir.join("at.svg");
    let o = pkm(&[
        "plot",
        "layout",
        "tr1",
        "--at",
        "0,5",
        "--out",
        lay.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0));
    let svg = std::fs::read_to_string(&lay).unwrap();
    assert!(svg.contains("t = 5.0 s") && !svg.contains("t = 10.0 s"));
    pkm_fails(
        &[
            "plot",
            "layout",
            "tr1",
            "--at",
            "0,x",
            "--out",
            lay.to_str().unwrap(),
        ],
        2,
        "--at",
    );
    pkm_fails(
        &[
            "plot",
            "layout",
            "tr1",
            "--at",
            "99",
            "--out",
            lay.to_str().unwrap(),
        ],
        2,
        "outside",
    );
    pkm_fails(
        &[
            "plot",
            "det",
            "tr1",
            "--out",
            dir.join("x.txt").to_str().unwrap(),
        ],
        2,
        "x.txt",
    );
    pkm_fails(
        &["plot", "det", "--out", dir.join("x.svg").to_str().unwrap()],
        2,
        "needs an exercise",
    );
    pkm_fails(
        &[
            "plot",
            "det",
            "tr1",
            "--compare",
            "cf12",
            "--out",
            dir.join("x.svg").to_str().unwrap(),
        ],
        2,
        "--compare 'cf12'",
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Headless Chromium: the DOM after scripts ran, and every console line it printed.
fn chromium_dom(page: &Path, profile: &Path) -> Option<(String, Vec<String>)> {
    let exe = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .into_iter()
        .find(|p| Path::new(p).exists());
    let Some(exe) = exe else {
        // Skipping is explicit: a silent pass would hide that the page was never rendered.
        if std::env::var_os("PKM_SKIP_CHROMIUM").is_some() && std::env::var_os("CI").is_none() {
            eprintln!("notice: PKM_SKIP_CHROMIUM is set: the browser check is skipped");
            return None;
        }
        panic!(
            "chromium is not installed: install Debian's `chromium` (.ci/run does), or set \
             PKM_SKIP_CHROMIUM=1 to skip the browser check outside CI"
        );
    };
    let out = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=3000",
            // Narrower than a laptop: the page must fit without scrolling sideways.
            "--window-size=1000,900",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .arg("--dump-dom")
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("chromium runs");
    let console = String::from_utf8_lossy(&out.stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    Some((String::from_utf8_lossy(&out.stdout).to_string(), console))
}

/// The longest block of text lines on a page: a verdict's lines, or a preformatted block's.
fn longest_text_block(html: &str) -> usize {
    let blocks = |open: &str, close: &str, count: &dyn Fn(&str) -> usize| -> usize {
        html.split(open)
            .skip(1)
            .map(|b| count(b.split(close).next().unwrap_or("")))
            .max()
            .unwrap_or(0)
    };
    let verdicts = blocks("<div class=\"verdict\">", "</div>", &|b| {
        b.matches("<p>").count()
    });
    let pre = blocks("<pre", "</pre>", &|b| b.lines().count());
    verdicts.max(pre)
}

#[test]
fn study_report_renders_in_headless_chromium() {
    let dir = temp_dir("study-report");
    let file = dir.join("s.toml");
    std::fs::write(&file, "exercises = [\"tr1\", \"tr6\"]\nstarts = 8\n").unwrap();
    let out = dir.join("out");
    let o = pkm(&[
        "study",
        "--file",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let page = out.join("report.html");
    let html = std::fs::read_to_string(&page).unwrap();
    // The page says what the study minimized.
    assert!(
        html.contains("minimized: Σ F² (the paper&#39;s)")
            || html.contains("minimized: Σ F² (the paper's)"),
        "objective not stated"
    );
    // Self-contained: no external scripts, styles or images.
    assert!(
        !html.contains("<script src")
            && !html.contains("<link")
            && !html.contains("<img src=\"http")
    );
    // Every figure it shows is also a file beside it.
    for f in [
        "holes.svg",
        "tr1_det.svg",
        "tr1_forces.svg",
        "tr6_lengths.svg",
        "tr6_track.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
        assert!(html.contains(&format!("href=\"{f}\"")), "{f} not linked");
    }
    // The buildable column, the margins and the alternatives are on the page.
    assert!(
        html.contains("buildable layout (lab profile"),
        "no buildable section"
    );
    assert!(html.contains("margins 7v"), "no margins row");
    // Each exercise reads as a verdict line per layout and tables, not terminal output.
    assert!(longest_text_block(&html) <= 8, "a text block over 8 lines");
    assert!(!html.contains("white-space:pre"));
    for t in [
        "margins on cf0 (original)",
        "margins on 4v layout",
        "margins on the buildable layout",
    ] {
        assert!(html.contains(&format!("\">{t}</h3>")), "no table {t}");
    }
    // CF0 on Tr1: the crossing at 2.4 s as a row with its time.
    let cf0 = html
        .split("\">crossings and violations on cf0 (original)</h3>")
        .nth(1)
        .expect("CF0's crossings table");
    let row = cf0.split("<tr><th>Type-II crossing</th>").nth(1).unwrap();
    assert!(
        row.split("</tr>")
            .next()
            .unwrap()
            .contains("<td>2.400</td>"),
        "{row}"
    );
    // The buildable layout's 11 numbers come with a copy button.
    assert!(html.contains("class=\"pkm-copy\" data-copy=\""));
    let results: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("results.json")).unwrap()).unwrap();
    // Every table is rectangular: each row as wide as its header (a cell's colspan counted).
    for table in html.split("<table>").skip(1) {
        let table = table.split("</table>").next().unwrap();
        let widths: Vec<usize> = table
            .split("<tr>")
            .skip(1)
            .map(|row| {
                row.split("<t")
                    .skip(1)
                    .filter(|c| c.starts_with('h') || c.starts_with('d'))
                    .map(|c| {
                        c.split("colspan=\"")
                            .nth(1)
                            .and_then(|v| v.split('"').next())
                            .map_or(1, |v| v.parse::<usize>().unwrap())
                    })
                    .sum()
            })
            .collect();
        assert!(
            widths.windows(2).all(|w| w[0] == w[1]),
            "{widths:?} in {table}"
        );
    }
    // Contents link every table and section; a glossary of the paper's terms closes the page.
    let contents = html.split("<nav class=\"contents\">").nth(1).unwrap();
    let contents = contents.split("</nav>").next().unwrap();
    for id in contents.split("href=\"#").skip(1) {
        let id = id.split('"').next().unwrap();
        assert!(
            html.contains(&format!("id=\"{id}\"")),
            "contents link #{id} leads nowhere"
        );
    }
    assert!(contents.contains("Table 2: objective") && contents.contains("Glossary"));
    for term in [
        "7v, 4v, 11v",
        "via points",
        "det_ref",
        "OTS angle",
        "βFD, βFI, βMD, βMI",
        "CF0–CF8",
        "profiles: paper, lab",
    ] {
        assert!(
            html.contains(&format!("<dt>{term}</dt>")),
            "glossary lacks {term}"
        );
    }
    // Each exercise's layout on the bored holes names the hole of each anchor.
    for ex in ["tr1", "tr6"] {
        let best = &results["exercises"][ex]["catalogue"]["best"];
        if best.is_null() {
            continue;
        }
        let section = html.split(&format!("<h2>{ex}")).nth(1).unwrap();
        let section = section.split("</section>").next().unwrap();
        let table = section
            .split("holes of the layout on the bored holes (catalogue built")
            .nth(1)
            .unwrap_or_else(|| panic!("{ex}: no hole table"));
        let table = table.split("</table>").next().unwrap();
        assert_eq!(table.matches("<tr><th>base.limb").count(), 4, "{table}");
        assert_eq!(table.matches("<tr><th>mobile.limb").count(), 3, "{table}");
        assert!(table.contains("CF"), "{table}");
    }
    let alts = results["exercises"]["tr1"]["7v"]["alternatives"]
        .as_array()
        .unwrap();
    assert_eq!(
        html.contains("alternatives to the 7-variable layout"),
        !alts.is_empty()
            || !results["exercises"]["tr6"]["7v"]["alternatives"]
                .as_array()
                .unwrap()
                .is_empty()
    );
    let Some((dom, console)) = chromium_dom(&page, &dir.join("profile")) else {
        return;
    };
    assert!(console.is_empty(), "console output: {console:?}");
    assert!(dom.contains("data-ready=\"4\""), "animations did not start");
    assert!(
        dom.contains("data-fits=\"true\""),
        "the page overflows a 1000 px window"
    );
    assert!(dom.contains("Table 2: objective") && dom.contains("Table 3: 4-variable layouts"));
    assert!(dom.contains("<th>tr1</th>") && dom.contains("<th>tr6"));
    assert!(dom.contains("<canvas"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn report_command_writes_a_page() {
    let dir = temp_dir("report");
    let o = pkm(&[
        "report",
        "tr5",
        "--geometry",
        "cf3",
        "--compare",
        "cf0",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(
        html.contains("tr5")
            && html.contains("<p>cf3: FEASIBLE (paper profile): stroke margin")
            && html.contains("<p>cf0: INFEASIBLE (stroke; paper profile): limb"),
        "verdict lines"
    );
    assert!(longest_text_block(&html) <= 8);
    // Per limb: stroke margin, joint angle, force (and headroom where a capacity is known).
    let margins = html.split("\">margins on cf3</h3>").nth(1).unwrap();
    let margins = margins.split("</table>").next().unwrap();
    assert_eq!(margins.matches("<tr><th>limb ").count(), 4);
    assert!(margins.contains("stroke margin (mm)") && margins.contains("max |F| (N)"));
    let cf3 = pkm_json(&["--geometry", "cf3", "check", "tr5", "--json"], 0);
    let m = &cf3["margins"];
    let stroke = format!("<td>{:.1}</td>", m["stroke_mm"][0].as_f64().unwrap());
    assert!(margins.contains(&stroke), "{stroke} not in {margins}");
    assert!(html.contains("\">crossings and violations on cf0</h3>"));
    // CF3 runs it: its table, if any, lists only near-singular stretches.
    if let Some(t) = html.split("\">crossings and violations on cf3</h3>").nth(1) {
        let t = t.split("</table>").next().unwrap();
        assert_eq!(
            t.matches("<tr><th>").count() - 1,
            t.matches("<tr><th>near singular</th>").count(),
            "{t}"
        );
    }
    if let Some((dom, console)) = chromium_dom(&dir.join("report.html"), &dir.join("profile")) {
        assert!(console.is_empty(), "console output: {console:?}");
        assert!(dom.contains("data-ready=\"2\""));
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn export_reads_back_with_the_same_verdict_and_ik() {
    let dir = temp_dir("export");
    let d = dir.to_str().unwrap();
    let v = pkm_json(
        &[
            "export",
            "tr5",
            "--geometry",
            "cf3",
            "--profile",
            "paper",
            "--out",
            d,
            "--json",
        ],
        0,
    );
    assert_eq!(v["exported"], true);
    // Tr5 lasts 7.0711 s: 708 rows on the 10 ms grid, then the end pose itself.
    assert_eq!(v["rows"], 709);
    let cart = dir.join("ref_cart_tr5_cf3.txt");
    let qinde = dir.join("ref_qinde_tr5_cf3.txt");
    let text = std::fs::read_to_string(&cart).unwrap();
    assert_eq!(
        text.lines().last().unwrap(),
        "0.150000 0.800000 0.349066 -0.174533",
        "the last row is the end of the exercise"
    );
    let first = text.lines().next().unwrap();
    assert_eq!(first, "0.050000 0.700000 0.349066 -0.174533");
    // Read back: the same verdict as the analytic exercise.
    let a = pkm_json(&["check", "tr5", "--geometry", "cf3", "--json"], 0);
    let b = pkm_json(
        &[
            "check",
            "--cart",
            cart.to_str().unwrap(),
            "--geometry",
            "cf3",
            "--json",
        ],
        0,
    );
    assert_eq!(a["feasible"], b["feasible"]);
    assert_eq!(a["difficulties"], b["difficulties"]);
    // The joint file is the IK of the cart file within 1e-6 m.
    let ik = pkm(&["ik", "--geometry", "cf3", "--cart", cart.to_str().unwrap()]);
    let ours =
        pkm_core::trajectory::lab::parse_rows(&String::from_utf8_lossy(&ik.stdout), "ik").unwrap();
    let written = pkm_core::trajectory::lab::read_rows(&qinde).unwrap();
    assert_eq!(ours.len(), written.len());
    for (x, y) in ours.iter().zip(&written) {
        for i in 0..4 {
            assert!((x[i] - y[i]).abs() <= 1e-6, "{x:?} vs {y:?}");
        }
    }
    // An exercise the layout cannot run is refused with the reason, exit 1.
    let o = pkm(&["export", "tr1", "--geometry", "cf0", "--out", d]);
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr)
        .contains("refusing to export tr1: geometry cf0 cannot run it (singularity"));
    assert!(!dir.join("ref_cart_tr1_cf0.txt").exists());
    pkm_fails(&["export", "tr1", "--rate", "0", "--out", d], 2, "--rate");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn exported_files_are_named_after_the_geometry_files_stem() {
    let dir = temp_dir("export-name");
    let g = dir.join("opt7.toml");
    std::fs::write(&g, "preset = \"cf1\"\n").unwrap();
    let out = dir.join("out");
    let o = pkm(&[
        "export",
        "tr1",
        "--geometry-file",
        g.to_str().unwrap(),
        "--profile",
        "paper",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("ref_cart_tr1_opt7.txt").exists());
    assert!(out.join("ref_qinde_tr1_opt7.txt").exists());
    assert!(out.join("pkm_tr1_opt7.json").exists());
}

#[test]
fn a_map_draws_one_layout_and_says_so_when_asked_for_two() {
    let dir = temp_dir("map-compare");
    let out = dir.join("map.svg");
    pkm_fails(
        &[
            "plot",
            "map",
            "tr1",
            "--compare",
            "cf0",
            "--out",
            out.to_str().unwrap(),
        ],
        2,
        "--compare",
    );
    assert!(!out.exists());
    let out = pkm(&[
        "plot",
        "map",
        "tr1",
        "--out",
        dir.join("map.svg").to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let svg = std::fs::read_to_string(dir.join("map.svg")).unwrap();
    assert!(
        svg.contains("lab near-singular"),
        "threshold contours in the legend"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `export --tolerance` checks the builds within it: ±50 mm / ±20° around CF1 holds builds that
/// cannot run Tr1, so nothing is written (exit 1, the reason names the builds); a tolerance the
/// builds survive exports as before. Printing a request makes no directory.
#[test]
fn export_with_a_tolerance_refuses_when_a_build_fails_and_print_request_writes_nothing() {
    let dir = temp_dir("export-tolerance");
    let d = dir.join("wide");
    let ds = d.to_str().unwrap();
    let v = pkm_json(
        &[
            "--geometry",
            "cf1",
            "export",
            "tr1",
            "--out",
            ds,
            "--tolerance",
            "50,20",
            "--json",
        ],
        1,
    );
    let reason = v["reason"].as_str().unwrap();
    assert!(
        reason.contains("builds of geometry cf1 within ±50 mm / ±20° cannot run it"),
        "{reason}"
    );
    assert_eq!(v["exported"], false);
    assert_eq!(v["check"]["tolerance"]["robust"], false);
    assert!(std::fs::read_dir(&d).map_or(true, |mut e| e.next().is_none()));
    let narrow = dir.join("narrow");
    let v = pkm_json(
        &[
            "--geometry",
            "cf1",
            "export",
            "tr1",
            "--out",
            narrow.to_str().unwrap(),
            "--tolerance",
            "0.5,0.2",
            "--json",
        ],
        0,
    );
    assert_eq!(v["check"]["tolerance"]["robust"], true, "{v}");
    assert!(narrow.join("ref_cart_tr1_cf1.txt").is_file());
    for args in [
        vec!["holes", "tr1", "--print-request", "--out"],
        vec!["study", "--print-request", "--out"],
    ] {
        let out_dir = dir.join(format!("never-{}", args[0]));
        let mut a = args.clone();
        a.push(out_dir.to_str().unwrap());
        let out = pkm(&a);
        assert!(out.status.success(), "{a:?}");
        assert!(!out_dir.exists(), "{a:?} made {}", out_dir.display());
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn report_goes_through_its_request_and_prints_it() {
    let out = temp_dir("report-request");
    let _ = std::fs::remove_dir_all(&out);
    let v = pkm_json(
        &[
            "--geometry",
            "cf1",
            "report",
            "tr1",
            "tr7",
            "--compare",
            "cf0",
            "--out",
            out.to_str().unwrap(),
            "--print-request",
        ],
        0,
    );
    assert_eq!(v["model"]["geometry"], "cf1");
    assert_eq!(v["compare_label"], "cf0");
    assert_eq!(v["compare"].as_array().unwrap().len(), 11);
    assert_eq!(v["exercises"][1]["name"], "tr7");
    assert!(!out.exists(), "printing the request writes nothing");
    // The request's cap holds at the command line too.
    let many: Vec<String> = (0..17).map(|k| format!("tr{}", 1 + k % 8)).collect();
    let mut args = vec!["report".to_string()];
    args.extend(many);
    args.extend(["--out".into(), out.display().to_string()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    pkm_fails(
        &args,
        2,
        "TRAJ...: a report holds 1 to 16 exercises, got 17",
    );
    // And the page it writes draws both layouts.
    let o = pkm(&[
        "--geometry",
        "cf1",
        "report",
        "tr1",
        "--compare",
        "cf0",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let page = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(page.contains("cf0") && page.contains("cf1"));
}
