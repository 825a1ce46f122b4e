//! `pkm serve`: the API answers the CLI's JSON for the CLI's requests, refuses bad ones with
//! 400/404/405/413, answers 64 requests at once, streams progress and stops on cancel; the page
//! in headless Chromium shows the CLI's numbers.

use crate::common::{pkm, pkm_json};
use std::io::{BufRead, BufReader, Read};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A running `pkm serve` on a free port, stopped when dropped.
struct Server {
    child: Child,
    url: String,
    token: String,
}

impl Server {
    /// A server whose root is the whole file system (the tests read temporary and lab files),
    /// unless `extra` names one.
    fn start(extra: &[&str]) -> Server {
        let mut args = vec!["serve", "--port", "0"];
        if !extra.contains(&"--root") {
            args.extend(["--root", "/"]);
        }
        let mut child = Command::new(env!("CARGO_BIN_EXE_pkm"))
            .args(&args)
            .args(extra)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("pkm serve starts");
        let mut line = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let link = line
            .split_whitespace()
            .find(|w| w.starts_with("http://"))
            .unwrap_or_else(|| panic!("no URL in {line:?}"));
        let (url, token) = link
            .split_once("/?token=")
            .unwrap_or_else(|| panic!("no token in {link:?}"));
        Server {
            child,
            url: url.to_string(),
            token: token.to_string(),
        }
    }

    /// A request with the token and a JSON body type, as scripts send them.
    fn authed(&self, r: ureq::Request) -> ureq::Request {
        r.set("Authorization", &format!("Bearer {}", self.token))
            .set("Content-Type", "application/json")
    }

    fn api(&self, method: &str, path: &str) -> ureq::Request {
        self.authed(ureq::request(method, &format!("{}{path}", self.url)))
    }

    fn post(&self, question: &str, body: &str) -> (u16, serde_json::Value) {
        let r = self
            .api("POST", &format!("/api/{question}"))
            .send_string(body);
        answer_of(r, question)
    }
}

/// The status and JSON (or text) of an answer, errors included.
fn answer_of(r: Result<ureq::Response, ureq::Error>, what: &str) -> (u16, serde_json::Value) {
    let resp = match r {
        Ok(r) => r,
        Err(ureq::Error::Status(_, r)) => r,
        Err(e) => panic!("{what}: {e}"),
    };
    let code = resp.status();
    let text = resp.into_string().unwrap();
    (
        code,
        serde_json::from_str(&text).unwrap_or(serde_json::Value::String(text)),
    )
}

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Wall-clock fields differ between runs; everything else must be equal.
fn without_times(v: &serde_json::Value) -> serde_json::Value {
    match v {
        serde_json::Value::Object(m) => m
            .iter()
            .filter(|(k, _)| !matches!(k.as_str(), "seconds" | "search_seconds"))
            .map(|(k, v)| (k.clone(), without_times(v)))
            .collect(),
        serde_json::Value::Array(a) => a.iter().map(without_times).collect(),
        v => v.clone(),
    }
}

fn request_of(args: &[&str]) -> String {
    let mut a = args.to_vec();
    a.push("--print-request");
    let out = pkm(&a);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

#[test]
fn the_api_answers_what_the_cli_prints_for_the_same_request() {
    let server = Server::start(&[]);
    let d = std::env::temp_dir().join(format!("pkm-serve-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let patient = d.join("patient.toml");
    std::fs::write(&patient, pkm_core::exercise::EXAMPLE_PATIENT_TOML).unwrap();
    let p = patient.display().to_string();
    let cases: Vec<(&str, Vec<&str>)> = vec![
        ("check", vec!["--geometry", "cf0", "check", "tr1"]),
        (
            "check",
            vec![
                "--geometry",
                "cf1",
                "check",
                "tr5",
                "--profile",
                "lab",
                "--tolerance",
                "1,0.5",
                "--builds",
                "16",
            ],
        ),
        (
            "pose",
            vec![
                "--geometry",
                "cf1",
                "pose",
                "--pose",
                "0.01,0.71,0.05,-0.03",
            ],
        ),
        (
            "fk",
            vec![
                "--geometry",
                "cf1",
                "fk",
                "--lengths",
                "0.707107,0.745754,0.755178,0.715891",
            ],
        ),
        ("certify", vec!["--geometry", "cf1", "certify", "tr1"]),
        ("optimize", vec!["optimize", "tr5", "--starts", "4"]),
        ("holes", vec!["holes", "tr7"]),
        ("plan", vec!["plan", "tr1,tr2"]),
        (
            "exercise",
            vec![
                "exercise",
                "knee-extension",
                "--from",
                "90",
                "--to",
                "80",
                "--speed",
                "10",
                "--patient",
                &p,
            ],
        ),
    ];
    for (question, args) in cases {
        let body = request_of(&args);
        let mut cli_args = args.clone();
        cli_args.push("--json");
        let out = pkm(&cli_args);
        assert!(matches!(out.status.code(), Some(0 | 1)), "{args:?}");
        let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        let (code, api) = server.post(question, &body);
        assert_eq!(code, 200, "{question}: {api}");
        assert_eq!(without_times(&api), without_times(&cli), "{args:?}");
    }
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn the_controller_files_and_dropped_files_come_back_in_the_answer() {
    let server = Server::start(&[]);
    let d = std::env::temp_dir().join(format!("pkm-serve-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let out = d.display().to_string();
    let args = ["--geometry", "cf1", "export", "tr1", "--out", &out];
    let cli = pkm_json(&[&args[..], &["--json"]].concat(), 0);
    let (code, api) = server.post("export", &request_of(&args));
    assert_eq!(code, 200, "{api}");
    assert_eq!(api["check"], cli["check"]);
    assert_eq!(api["rows"], cli["rows"]);
    assert_eq!(api["cart"], "ref_cart_tr1_cf1.txt");
    for f in ["ref_cart_tr1_cf1.txt", "ref_qinde_tr1_cf1.txt"] {
        let written = std::fs::read_to_string(d.join(f)).unwrap();
        assert_eq!(api["files"][f].as_str().unwrap(), written, "{f}");
    }
    // CF0 cannot run Tr1: the reason, and no file.
    let (code, api) = server.post(
        "export",
        &request_of(&["--geometry", "cf0", "export", "tr1", "--out", &out]),
    );
    assert_eq!(code, 200);
    assert!(
        api["reason"].as_str().unwrap().contains("cannot run it"),
        "{api}"
    );
    assert!(api["files"].as_object().unwrap().is_empty());
    // A trajectory file's text and a lab pose file's text become inline exercises.
    let toml = pkm_core::trajectory::builtin_toml("tr2").unwrap();
    let body = serde_json::json!({"kind": "trajectory", "name": "mine.toml", "text": toml});
    let (code, read) = server.post("read", &body.to_string());
    assert_eq!(code, 200, "{read}");
    let request = serde_json::json!({"model": {"geometry": "cf1"}, "exercise": {"inline": read["trajectory"]}});
    let (_, inline) = server.post("check", &request.to_string());
    let named = pkm_json(&["--geometry", "cf1", "check", "tr2", "--json"], 0);
    assert_eq!(inline["margins"], named["margins"]);
    // The file names itself (`name = "tr2"`), as a file read from disk would.
    assert_eq!(inline["trajectory"], "tr2");
    let body = serde_json::json!({"kind": "trajectory", "name": "ref_cart_x.txt", "text": "0 0.7 0 0\n0.001 0.7 0 0\n"});
    let (code, read) = server.post("read", &body.to_string());
    assert_eq!(code, 200, "{read}");
    assert!((read["duration_s"].as_f64().unwrap() - 0.01).abs() < 1e-12);
    let body = serde_json::json!({"kind": "trajectory", "name": "bad.toml", "text": "[start]\nx_m = \"a\"\n"});
    let (code, e) = server.post("read", &body.to_string());
    assert_eq!(code, 400);
    assert!(e["reason"].as_str().unwrap().contains("bad.toml:2"), "{e}");
    // The HTML report, figures inline, for a download.
    let (code, r) = server.post(
        "report",
        r#"{"model": {"geometry": "cf1"}, "exercises": [{"name": "tr1"}]}"#,
    );
    assert_eq!(code, 200);
    let html = r["html"].as_str().unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.contains("<svg") && html.contains("tr1"));
    let (code, e) = server.post("report", r#"{"exercises": []}"#);
    assert_eq!(code, 400);
    assert_eq!(e["field"], "exercises");
    let robot = pkm(&["robot", "show"]);
    let body = serde_json::json!({"kind": "robot", "name": "r.toml", "text": String::from_utf8(robot.stdout).unwrap()});
    let (code, read) = server.post("read", &body.to_string());
    assert_eq!(code, 200, "{read}");
    assert_eq!(read["info"]["layouts"].as_array().unwrap().len(), 9);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn a_lab_folders_files_and_a_catalogue_file_handed_over_as_text_answer_what_the_cli_answers() {
    let server = Server::start(&[]);
    if let Some(mus12) = crate::common::lab_file("bio/mus12") {
        let dir = mus12.to_str().unwrap();
        let files: Vec<serde_json::Value> = ["TrayCart.txt", "TrayPatas.txt", "TrayFuerza.txt"]
            .iter()
            .map(|f| serde_json::json!({"name": f, "text": std::fs::read_to_string(mus12.join(f)).unwrap()}))
            .collect();
        let body =
            serde_json::json!({"kind": "lab", "name": "mus12", "files": files, "robot": "upv-5p"});
        let (code, read) = server.post("read", &body.to_string());
        assert_eq!(code, 200, "{read}");
        assert_eq!(read["triplet"]["rows"], 1531);
        assert_eq!(read["triplet"]["made_for"], "cf1");
        assert!(
            read["summary"].as_str().unwrap().contains("28.5 N"),
            "{read}"
        );
        let request = serde_json::json!({
            "model": {"robot": "upv-5p", "geometry": "cf1"},
            "exercise": {"inline": read["trajectory"]},
            "limits": {"profile": "lab"}});
        let (code, api) = server.post("check", &request.to_string());
        assert_eq!(code, 200, "{api}");
        let cli = pkm_json(
            &[
                "check",
                "--robot",
                "upv-5p",
                "--geometry",
                "cf1",
                "--lab-dir",
                dir,
                "--profile",
                "lab",
                "--json",
            ],
            0,
        );
        for key in [
            "feasible",
            "samples",
            "margins",
            "crossings",
            "near_singular",
        ] {
            assert_eq!(api[key], cli[key], "{key}");
        }
        // The patient's force travels with the poses.
        assert_eq!(
            api["force_file"]["peak_force_N"],
            cli["force_file"]["peak_force_N"]
        );
        // Two of the three files: the missing one named.
        let body = serde_json::json!({"kind": "lab", "name": "mus12", "files": &files[..2], "robot": "upv-5p"});
        let (code, e) = server.post("read", &body.to_string());
        assert_eq!(code, 400);
        assert!(
            e["reason"].as_str().unwrap().contains("no force file"),
            "{e}"
        );
    }
    // A catalogue file's text: the holes request answers what `pkm holes --catalogue FILE` does.
    let d = std::env::temp_dir().join(format!("pkm-serve-cat-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    let file = d.join("two-new.toml");
    let text = CATALOGUE;
    std::fs::write(&file, text).unwrap();
    let path = file.display().to_string();
    let body = serde_json::json!({"kind": "catalogue", "name": path, "text": text});
    let (code, read) = server.post("read", &body.to_string());
    assert_eq!(code, 200, "{read}");
    assert_eq!(read["layouts"], 4.0 * 3.0 * 18.0 * 2.0 * 4.0 * 3.0 * 2.0);
    assert_eq!(read["holes"][1][2]["angle_deg"], 35.0);
    let request =
        serde_json::json!({"catalogue": read["catalogue"], "exercises": [{"name": "tr2"}]});
    let (code, api) = server.post("holes", &request.to_string());
    assert_eq!(code, 200, "{api}");
    let out = pkm(&["holes", "tr2", "--catalogue", &path, "--json"]);
    let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(without_times(&api), without_times(&cli));
    let (code, plan) = server.post(
        "plan",
        &serde_json::json!({"catalogue": read["catalogue"], "exercises": [{"name": "tr1"}, {"name": "tr2"}]}).to_string(),
    );
    assert_eq!(code, 200, "{plan}");
    let out = pkm(&["plan", "tr1,tr2", "--catalogue", &path, "--json"]);
    let cli: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(without_times(&plan), without_times(&cli));
    // A catalogue of another shape, and fields a kind does not read, are refused by name.
    let (code, e) = server.post(
        "holes",
        r#"{"catalogue": {"path": "x.toml"}, "exercises": [{"name": "tr1"}]}"#,
    );
    assert_eq!(code, 400);
    assert!(
        e["reason"]
            .as_str()
            .unwrap()
            .contains("a file's text as {\"source\""),
        "{e}"
    );
    let body = serde_json::json!({"kind": "catalogue", "name": "c.toml", "text": CATALOGUE, "robot": "upv-5p"});
    let (code, e) = server.post("read", &body.to_string());
    assert_eq!((code, e["field"].as_str()), (400, Some("robot")), "{e}");
    let body = serde_json::json!({"kind": "lab", "name": "x", "text": "0 0.7 0 0"});
    let (code, e) = server.post("read", &body.to_string());
    assert_eq!((code, e["field"].as_str()), (400, Some("text")), "{e}");
    // A bad catalogue text names its file and line.
    let body = serde_json::json!({"kind": "catalogue", "name": "bad.toml", "text": "[base]\nlimb1 = \"x\"\n"});
    let (code, e) = server.post("read", &body.to_string());
    assert_eq!(code, 400);
    assert!(e["reason"].as_str().unwrap().contains("bad.toml:2"), "{e}");
    std::fs::remove_dir_all(&d).ok();
}

/// A catalogue with two holes the lab has not bored.
const CATALOGUE: &str = r#"name = "lab, with two new holes"
[base]
limb1 = [0.40, 0.35, 0.30, 0.25]
limb2 = [[0.40, 50], [0.40, 90], [0.35, 35]]
limb3 = { radii_m = [0.35, 0.40], angles_deg = { from = 5, to = 45, step = 5 } }
limb4 = { ds_m = [0.0, 0.15] }
[mobile]
limb1 = [0.15, 0.20, 0.25, 0.30]
limb2 = [[0.15, 90], [0.20, 30], [0.30, 50]]
limb3 = [[0.15, 75], [0.30, 90]]
"#;

#[test]
fn bad_requests_are_refused_with_the_field_and_the_reason() {
    let server = Server::start(&[]);
    let (code, e) = server.post("check", "{\"model\": ");
    assert_eq!(code, 400);
    assert_eq!(e["field"], "body", "{e}");
    let (code, e) = server.post("check", r#"{"exercise": {"name": 5}}"#);
    assert_eq!(code, 400);
    assert!(
        e["reason"].as_str().unwrap().contains("invalid type"),
        "{e}"
    );
    let (code, e) = server.post("check", r#"{"exercise": {"name": "tr1"}, "colour": 1}"#);
    assert_eq!(code, 400);
    assert!(
        e["reason"]
            .as_str()
            .unwrap()
            .contains("unknown field `colour`"),
        "{e}"
    );
    let (code, e) = server.post(
        "check",
        r#"{"exercise": {"name": "tr1"}, "builds": 1000000000, "limits": {"tolerance": [1, 0.5]}}"#,
    );
    assert_eq!(code, 400);
    assert_eq!(e["field"], "builds", "{e}");
    assert_eq!(e["value"], "1000000000");
    let (code, e) = server.post("check", r#"{"exercise": {"name": "tr99"}}"#);
    assert_eq!(code, 400);
    assert!(e["reason"].as_str().unwrap().contains("tr99"), "{e}");
    // A body over the cap: 413 on its announced length, before it is read (a client still
    // sending would see the connection closed, so the request is written by hand).
    {
        use std::io::Write;
        let addr = server.url.trim_start_matches("http://");
        let mut tcp = std::net::TcpStream::connect(addr).unwrap();
        write!(
            tcp,
            "POST /api/check HTTP/1.1\r\nHost: {addr}\r\nContent-Type: application/json\r\n\
             Authorization: Bearer {}\r\nContent-Length: {}\r\n\r\n{{\"pad\": \"",
            server.token,
            17 * 1024 * 1024
        )
        .unwrap();
        tcp.write_all(&[b'x'; 65536]).unwrap();
        let mut status = String::new();
        BufReader::new(tcp).read_line(&mut status).unwrap();
        assert!(status.starts_with("HTTP/1.1 413"), "{status}");
    }
    let (code, e) = server.post("nonsense", "{}");
    assert_eq!(code, 404);
    assert_eq!(e["field"], "question");
    let r = server.api("GET", "/api/check").call();
    assert!(matches!(r, Err(ureq::Error::Status(405, _))));
    let r = server.api("GET", "/no/such/page").call();
    assert!(matches!(r, Err(ureq::Error::Status(404, _))));
    // The page and the catalogue of presets.
    let page = server
        .api("GET", "/")
        .call()
        .unwrap()
        .into_string()
        .unwrap();
    assert!(
        page.contains("pkm designer") && !page.contains("http://") && !page.contains("https://")
    );
    let info: serde_json::Value = server
        .api("GET", "/api/info")
        .call()
        .unwrap()
        .into_json()
        .unwrap();
    assert_eq!(info["robots"][0]["name"], "upv-3ups-rpu");
    assert_eq!(info["max_body_bytes"], 16 * 1024 * 1024);
}

#[test]
fn sixty_four_requests_at_once_are_all_answered_correctly() {
    let server = Server::start(&[]);
    let cli = pkm_json(&["--geometry", "cf0", "check", "tr1", "--json"], 1);
    let body = request_of(&["--geometry", "cf0", "check", "tr1"]);
    let url = format!("{}/api/check", server.url);
    let answers: Vec<serde_json::Value> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..64)
            .map(|_| {
                let (url, body) = (&url, &body);
                let server = &server;
                s.spawn(move || {
                    server
                        .authed(ureq::post(url))
                        .send_string(body)
                        .unwrap()
                        .into_json::<serde_json::Value>()
                        .unwrap()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(answers.len(), 64);
    for a in &answers {
        assert_eq!(a, &cli);
    }
}

/// Read server-sent events until `until` names one; returns them (event, data) with the time
/// the last arrived.
fn events(reader: &mut impl Read, until: &[&str]) -> Vec<(String, String)> {
    let mut buf = BufReader::new(reader);
    let mut out = Vec::new();
    let (mut event, mut line) = (String::new(), String::new());
    loop {
        line.clear();
        if buf.read_line(&mut line).unwrap() == 0 {
            return out;
        }
        let l = line.trim_end();
        if let Some(e) = l.strip_prefix("event: ") {
            event = e.to_string();
        } else if let Some(d) = l.strip_prefix("data: ") {
            out.push((event.clone(), d.to_string()));
            if until.contains(&event.as_str()) {
                return out;
            }
        }
    }
}

#[test]
fn the_studys_stream_follows_its_stages_each_to_its_total() {
    let server = Server::start(&[]);
    let body = request_of(&[
        "study",
        "--starts",
        "8",
        "--catalogue",
        "none",
        "--no-buildable",
    ]);
    let r = server
        .api("POST", "/api/study?stream=1")
        .send_string(&body)
        .unwrap();
    let ev = events(&mut r.into_reader(), &["answer", "error"]);
    assert_eq!(ev.last().unwrap().0, "answer", "{:?}", ev.last());
    let progress: Vec<serde_json::Value> = ev
        .iter()
        .filter(|(e, _)| e == "progress")
        .map(|(_, d)| serde_json::from_str(d).unwrap())
        .collect();
    let mut stages: Vec<String> = Vec::new();
    for p in &progress {
        let stage = p["stage"].as_str().unwrap().to_string();
        assert!(p["done"].as_u64() <= p["total"].as_u64(), "{p}");
        if stages.last() != Some(&stage) {
            stages.push(stage);
        }
    }
    assert_eq!(stages[..2], ["7 variables", "4 variables"]);
    assert!(stages.contains(&"11 numbers".to_string()), "{stages:?}");
    for stage in &stages {
        let last = progress
            .iter()
            .rev()
            .find(|p| p["stage"] == stage.as_str())
            .unwrap();
        assert_eq!(last["done"], last["total"], "{stage}: {last}");
    }
    // The eight exercises, 8 starts each.
    let first = progress
        .iter()
        .find(|p| p["stage"] == "7 variables")
        .unwrap();
    assert_eq!(first["total"], 64);
}

#[test]
fn a_long_computation_streams_progress_and_stops_on_cancel() {
    let server = Server::start(&[]);
    // Progress, then the answer.
    let body = request_of(&["optimize", "tr5", "--starts", "6"]);
    let r = server
        .api("POST", "/api/optimize?stream=1")
        .send_string(&body)
        .unwrap();
    assert_eq!(r.header("content-type"), Some("text/event-stream"));
    let ev = events(&mut r.into_reader(), &["answer", "error"]);
    let progress: Vec<_> = ev.iter().filter(|(e, _)| e == "progress").collect();
    assert!(!progress.is_empty(), "{ev:?}");
    assert_eq!(progress.last().unwrap().1, "{\"done\":6,\"total\":6}");
    let (last, data) = ev.last().unwrap();
    assert_eq!(last, "answer");
    let answer: serde_json::Value = serde_json::from_str(data).unwrap();
    assert_eq!(answer["starts"], 6);
    // With angle corners the total counts them: 8 starts + 16 corners of the 7-variable space's
    // four angles, and the stream ends there.
    let body = request_of(&["optimize", "tr5", "--starts", "8", "--angle-corners", "1"]);
    let r = server
        .api("POST", "/api/optimize?stream=1")
        .send_string(&body)
        .unwrap();
    let ev = events(&mut r.into_reader(), &["answer", "error"]);
    let progress: Vec<&(String, String)> = ev.iter().filter(|(e, _)| e == "progress").collect();
    assert_eq!(
        progress.last().unwrap().1,
        "{\"done\":24,\"total\":24}",
        "{ev:?}"
    );
    assert!(progress.iter().all(|(_, d)| d.ends_with(",\"total\":24}")));
    let answer: serde_json::Value = serde_json::from_str(&ev.last().unwrap().1).unwrap();
    assert_eq!(answer["starts"], 24);
    // A certification with a large box budget says what it allows before it runs, as the CLI
    // does on stderr.
    let body = request_of(&["--geometry", "cf1", "certify", "tr1", "--boxes", "5000000"]);
    let r = server
        .api("POST", "/api/certify?stream=1")
        .send_string(&body)
        .unwrap();
    let ev = events(&mut r.into_reader(), &["answer", "error"]);
    assert_eq!(ev[0].0, "note", "{ev:?}");
    let note: serde_json::Value = serde_json::from_str(&ev[0].1).unwrap();
    assert!(
        note["note"]
            .as_str()
            .unwrap()
            .starts_with("the box budget of 5000000 boxes allows up to about 3 min on 2 cores"),
        "{note}"
    );
    assert_eq!(ev.last().unwrap().0, "answer");
    // A long search, cancelled after a second: it ends within half a second.
    let body = request_of(&["optimize", "tr7", "--starts", "20000"]);
    let url = format!("{}/api/optimize?stream=1", server.url);
    let cancel = format!("{}/api/cancel", server.url);
    let r = server.authed(ureq::post(&url)).send_string(&body).unwrap();
    let mut reader = r.into_reader();
    std::thread::sleep(Duration::from_secs(1));
    // Another long question meanwhile is told to wait.
    let busy = server
        .api("POST", "/api/holes")
        .send_string(&request_of(&["holes", "tr1"]));
    assert!(matches!(busy, Err(ureq::Error::Status(409, _))), "{busy:?}");
    let asked = Instant::now();
    server.authed(ureq::post(&cancel)).send_string("").unwrap();
    let ev = events(&mut reader, &["cancelled", "answer", "error"]);
    let stopped = asked.elapsed();
    assert_eq!(ev.last().unwrap().0, "cancelled", "{:?}", ev.last());
    assert!(
        stopped < Duration::from_millis(500),
        "stopped after {stopped:?}"
    );
    // A client that goes away stops its computation too: the slot is free again soon after.
    let r = server.authed(ureq::post(&url)).send_string(&body).unwrap();
    std::thread::sleep(Duration::from_millis(500));
    drop(r);
    let gone = Instant::now();
    loop {
        let next = server
            .api("POST", "/api/optimize")
            .send_string(&request_of(&["optimize", "tr5", "--starts", "2"]));
        match next {
            Ok(r) => {
                let a: serde_json::Value = r.into_json().unwrap();
                assert_eq!(a["starts"], 2);
                break;
            }
            Err(ureq::Error::Status(409, _)) if gone.elapsed() < Duration::from_secs(3) => {
                std::thread::sleep(Duration::from_millis(50))
            }
            Err(e) => panic!("the abandoned search was not stopped: {e}"),
        }
    }
}

#[test]
fn serving_beyond_this_machine_is_said_and_print_request_refuses_what_is_not_a_question() {
    let mut server = Server::start(&["--host", "0.0.0.0"]);
    let _ = server.child.kill();
    let mut err = String::new();
    server
        .child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert!(err.contains("reachable from other machines"), "{err}");
    crate::common::pkm_fails(
        &["serve", "--host", "localhost:80"],
        2,
        "is not an IP address",
    );
    crate::common::pkm_fails(
        &["geometry", "list", "--print-request"],
        2,
        "not a question",
    );
    crate::common::pkm_fails(
        &["exercise", "patient", "--print-request"],
        2,
        "not a question",
    );
}

/// A raw HTTP/1.1 exchange (headers chosen by the test, as a hostile page or script would send
/// them): the status line and the whole answer.
fn raw(server: &Server, request: &str) -> (String, String) {
    use std::io::Write;
    let addr = server.url.trim_start_matches("http://");
    let mut tcp = std::net::TcpStream::connect(addr).unwrap();
    tcp.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    tcp.write_all(request.replace("{addr}", addr).as_bytes())
        .unwrap();
    let mut text = String::new();
    let _ = tcp.read_to_string(&mut text);
    let status = text.lines().next().unwrap_or("").to_string();
    (status, text)
}

#[test]
fn only_the_token_holder_on_this_server_s_own_origin_gets_in() {
    let server = Server::start(&["--token", "T0ken-of-this-launch"]);
    assert_eq!(server.token, "T0ken-of-this-launch");
    let url = |p: &str| format!("{}{p}", server.url);
    // No token, a wrong one, the right one.
    let (code, e) = answer_of(ureq::get(&url("/api/info")).call(), "info");
    assert_eq!((code, e["field"].as_str()), (401, Some("token")), "{e}");
    let (code, _) = answer_of(
        ureq::get(&url("/api/info"))
            .set("Authorization", "Bearer nope")
            .call(),
        "info",
    );
    assert_eq!(code, 403);
    let (code, info) = answer_of(server.api("GET", "/api/info").call(), "info");
    assert_eq!(code, 200, "{info}");
    // The page without the token says how to get in; the launch link sets the cookie and
    // drops the token from the address.
    let (code, page) = answer_of(ureq::get(&url("/")).call(), "page");
    assert_eq!(code, 401);
    assert!(page.as_str().unwrap().contains("?token="), "{page}");
    let (status, text) = raw(
        &server,
        "GET /?token=T0ken-of-this-launch HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n",
    );
    assert!(status.starts_with("HTTP/1.1 303"), "{text}");
    let lower = text.to_ascii_lowercase();
    assert!(
        lower.contains("set-cookie: pkm_token=t0ken-of-this-launch; httponly; samesite=strict")
            && lower.contains("location: /\r\n"),
        "{text}"
    );
    let cookie = ureq::get(&url("/api/info"))
        .set("Cookie", "pkm_token=T0ken-of-this-launch")
        .call()
        .unwrap();
    assert_eq!(cookie.status(), 200);
    let page = ureq::get(&url("/"))
        .set("Cookie", "other=1; pkm_token=T0ken-of-this-launch")
        .call()
        .unwrap();
    let csp = page.header("content-security-policy").unwrap().to_string();
    assert!(
        csp.contains("frame-ancestors 'none'") && csp.contains("script-src 'self'"),
        "{csp}"
    );
    assert_eq!(page.header("x-content-type-options"), Some("nosniff"));
    let html = page.into_string().unwrap();
    assert!(html.contains("<script src=\"/page.js\"></script>") && !html.contains("<script>"));
    // A DNS-rebinding page (another Host), a page of another origin, a form's text body.
    let auth = format!("Authorization: Bearer {}\r\n", server.token);
    for (req, status, field) in [
        (
            format!("GET /api/info HTTP/1.1\r\nHost: evil.example:80\r\n{auth}Connection: close\r\n\r\n"),
            "403",
            "Host",
        ),
        (
            format!("GET /api/info HTTP/1.1\r\nHost: {{addr}}\r\nOrigin: http://localhost:3000\r\n{auth}Connection: close\r\n\r\n"),
            "403",
            "Origin",
        ),
        (
            format!("POST /api/cancel HTTP/1.1\r\nHost: {{addr}}\r\nContent-Type: text/plain\r\nContent-Length: 2\r\n{auth}Connection: close\r\n\r\n{{}}"),
            "415",
            "Content-Type",
        ),
        (
            format!("POST /api/check HTTP/1.1\r\nHost: {{addr}}\r\nContent-Type: application/json\r\nContent-Length: 2\r\n{auth}Connection: close\r\n\r\n[]"),
            "400",
            "body",
        ),
        (
            format!("DELETE /api/check HTTP/1.1\r\nHost: {{addr}}\r\n{auth}Connection: close\r\n\r\n"),
            "405",
            "method",
        ),
    ] {
        let (s, text) = raw(&server, &req);
        assert!(s.contains(status), "{req}: {text}");
        let body = text.split("\r\n\r\n").nth(1).unwrap_or("");
        let j: serde_json::Value = serde_json::from_str(body).unwrap_or_else(|_| panic!("{text}"));
        assert_eq!(j["field"], field, "{text}");
    }
    // The server's own origin is welcome.
    let own = server
        .api("GET", "/api/info")
        .set("Origin", &server.url)
        .call()
        .unwrap();
    assert_eq!(own.status(), 200);
    assert_eq!(own.header("cache-control"), Some("no-store"));
    // `stream` takes 0, 1, true or false; false is not a stream.
    let body = r#"{"exercise": {"name": "tr1"}}"#;
    let r = server
        .api("POST", "/api/check?stream=false")
        .send_string(body)
        .unwrap();
    assert_eq!(r.header("content-type"), Some("application/json"));
    let (code, e) = answer_of(
        server
            .api("POST", "/api/check?stream=yes")
            .send_string(body),
        "check",
    );
    assert_eq!((code, e["field"].as_str()), (400, Some("stream")));
    // A field's path, not `request`.
    let (code, e) = server.post(
        "check",
        r#"{"exercise": {"name": "tr1"}, "limits": {"tolerance": "x"}}"#,
    );
    assert_eq!(
        (code, e["field"].as_str()),
        (400, Some("limits.tolerance")),
        "{e}"
    );
    // /api/read's body cap answers JSON too (on the announced length, before the body).
    let (s, text) = raw(
        &server,
        &format!(
            "POST /api/read HTTP/1.1\r\nHost: {{addr}}\r\nContent-Type: application/json\r\n\
             {auth}Content-Length: {}\r\n\r\n{{\"kind\": \"",
            17 << 20
        ),
    );
    assert!(s.contains("413"), "{text}");
    assert!(text.contains("\"field\":\"body\""), "{text}");
    // The token from the environment.
    let mut child = Command::new(env!("CARGO_BIN_EXE_pkm"))
        .args(["serve", "--port", "0"])
        .env("PKM_TOKEN", "from-the-environment")
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(child.stdout.take().unwrap())
        .read_line(&mut line)
        .unwrap();
    let _ = child.kill();
    let _ = child.wait();
    assert!(line.contains("/?token=from-the-environment "), "{line}");
    crate::common::pkm_fails(
        &["serve", "--token", "a b"],
        2,
        "--token: a token is printable ASCII",
    );
    crate::common::pkm_fails(
        &["serve", "--root", "/no/such/folder"],
        2,
        "--root: /no/such/folder: cannot resolve",
    );
    crate::common::pkm_fails(
        &["serve", "--root", "/etc/hostname"],
        2,
        "the root must be a folder",
    );
    crate::common::pkm_fails(
        &["serve", "--timeout", "0"],
        2,
        "--timeout: 0 s is not in 1..=3600",
    );
}

#[test]
fn paths_outside_the_root_are_refused_without_a_byte_of_the_file() {
    let root = std::env::temp_dir().join(format!("pkm-root-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    std::fs::create_dir_all(root.join("lab")).unwrap();
    let inside = "0 0.70 0 0\n0.001 0.70 0 0\n0.002 0.70 0 0\n";
    std::fs::write(root.join("lab/ref_cart_mine.txt"), inside).unwrap();
    std::os::unix::fs::symlink("/etc/os-release", root.join("out.txt")).unwrap();
    let fifo = root.join("fifo.txt");
    assert!(Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let server = Server::start(&["--root", root.to_str().unwrap()]);
    let check = |name: &str| {
        let body = serde_json::json!({"model": {"geometry": "cf1"}, "exercise": {"name": name}});
        let t0 = Instant::now();
        let r = server.post("check", &body.to_string());
        (r, t0.elapsed())
    };
    // Inside the root, by a relative or an absolute path.
    for name in [
        "lab/ref_cart_mine.txt".to_string(),
        root.join("lab/ref_cart_mine.txt").display().to_string(),
    ] {
        let ((code, a), _) = check(&name);
        assert_eq!(code, 200, "{name}: {a}");
        assert_eq!(a["trajectory"], "ref_cart_mine");
    }
    let secret = std::fs::read_to_string("/etc/os-release").unwrap_or_default();
    let first_line = secret.lines().next().unwrap_or("PRETTY_NAME").to_string();
    for (name, why) in [
        ("/etc/os-release", "outside the server's root"),
        ("lab/../../../etc/os-release", "outside the server's root"),
        ("out.txt", "outside the server's root"),
        ("/proc/self/environ", "outside the server's root"),
        ("/dev/zero", "outside the server's root"),
        ("fifo.txt", "not a regular file"),
    ] {
        let ((code, e), took) = check(name);
        assert_eq!(code, 400, "{name}: {e}");
        // Named by the field that gave the path.
        assert_eq!(e["field"], "exercise.name", "{name}: {e}");
        let text = e.to_string();
        assert!(text.contains(why), "{name}: {e}");
        assert!(
            !text.contains(&first_line) && !text.contains("PATH="),
            "{name}: {e}"
        );
        assert!(took < Duration::from_secs(1), "{name}: {took:?}");
    }
    // A patient file (inside a prescription) and a catalogue are confined alike.
    let (code, e) = server.post(
        "holes",
        r#"{"exercises": [{"name": "tr1"}], "catalogue": "/etc/os-release"}"#,
    );
    assert_eq!(code, 400, "{e}");
    assert!(e.to_string().contains("outside the server's root"), "{e}");
    // A session folder: inside the root it is read, outside refused as the field `dir`.
    std::fs::create_dir_all(root.join("sess")).unwrap();
    std::fs::write(
        root.join("sess/joint_position.txt"),
        "time_sec\ttime_nanosec\tjoint_position_0\tjoint_position_1\tjoint_position_2\t\
         joint_position_3\n1\t0\t0.706355\t0.696049\t0.673035\t0.658239\n\
         1\t10000000\t0.706355\t0.696049\t0.673035\t0.658239\n",
    )
    .unwrap();
    let (code, a) = server.post("session", r#"{"dir": "sess"}"#);
    assert_eq!(code, 200, "{a}");
    assert_eq!(a["fk"]["rows"], 2, "{a}");
    for dir in ["/etc", "sess/../..", "fifo.txt"] {
        let (code, e) = server.post("session", &serde_json::json!({"dir": dir}).to_string());
        assert_eq!(code, 400, "{dir}: {e}");
        assert_eq!(e["field"], "dir", "{dir}: {e}");
    }
    std::fs::remove_dir_all(&root).ok();
}

#[test]
fn work_is_bounded_before_it_is_allocated_and_stops_when_its_client_leaves() {
    let server = Server::start(&[]);
    // 2e8 s at 10 kHz: refused on its row count at once, and the server lives.
    let body = r#"{"model": {"geometry": "cf1"}, "rate_hz": 10000, "exercise": {"inline": {"analytic":
        {"start": {"x_m": 0.0, "z_m": 0.7}, "segment": [{"kind": "hold", "duration_s": 2e8}]}}}}"#;
    let t0 = Instant::now();
    let (code, e) = server.post("export", body);
    assert!(t0.elapsed() < Duration::from_secs(2), "{:?}", t0.elapsed());
    assert_eq!(code, 400, "{e}");
    assert!(
        e["reason"]
            .as_str()
            .unwrap()
            .contains("rows, more than the 300000"),
        "{e}"
    );
    let (code, _) = server.post("check", r#"{"exercise": {"name": "tr1"}}"#);
    assert_eq!(code, 200);
    // A check of 100,000 builds stops when its client leaves: the server's CPU time stops
    // growing (Linux: /proc/PID/stat, utime + stime in clock ticks).
    let cpu = || -> u64 {
        let stat = std::fs::read_to_string(format!("/proc/{}/stat", server.child.id())).unwrap();
        let after = stat.rsplit(')').next().unwrap();
        let f: Vec<&str> = after.split_whitespace().collect();
        f[11].parse::<u64>().unwrap() + f[12].parse::<u64>().unwrap()
    };
    let body =
        r#"{"exercise": {"name": "tr1"}, "builds": 100000, "limits": {"tolerance": [1, 0.5]}}"#;
    let r = server
        .api("POST", "/api/check?stream=1")
        .send_string(body)
        .unwrap();
    std::thread::sleep(Duration::from_millis(700));
    let busy = cpu();
    drop(r);
    std::thread::sleep(Duration::from_millis(1500));
    let (a, _) = (cpu(), std::thread::sleep(Duration::from_secs(1)));
    let b = cpu();
    assert!(busy > 0);
    // Less than a tenth of a core over that second (ticks are 10 ms).
    assert!(b - a <= 10, "still working: {} ticks in 1 s", b - a);
}

#[test]
fn a_job_is_a_resource_cancelled_alone_and_an_idle_connection_is_closed() {
    let server = Server::start(&["--timeout", "2"]);
    let body = request_of(&["optimize", "tr7", "--starts", "20000"]);
    let (code, job) = answer_of(
        server.api("POST", "/api/jobs/optimize").send_string(&body),
        "job",
    );
    assert_eq!(code, 202, "{job}");
    let id = job["id"].as_str().unwrap().to_string();
    let events_at = job["events"].as_str().unwrap().to_string();
    assert_eq!(events_at, format!("/api/jobs/{id}/events"));
    let reader = server.api("GET", &events_at).call().unwrap();
    assert_eq!(reader.header("content-type"), Some("text/event-stream"));
    let mut reader = reader.into_reader();
    // A second reader is refused; a check meanwhile is answered; a cancel of nothing long
    // leaves nothing behind.
    let (code, _) = answer_of(server.api("GET", &events_at).call(), "events");
    assert_eq!(code, 409);
    std::thread::sleep(Duration::from_millis(500));
    // A check of 256 builds beside the optimize runs on threads of its own: it does not wait
    // for the optimize's (it took 52 s when both shared one pool; about 0.1 s here).
    let t0 = Instant::now();
    let (code, e) = server.post(
        "check",
        r#"{"exercise": {"name": "tr1"}, "limits": {"tolerance": [1, 0.5]}}"#,
    );
    assert_eq!(code, 200, "{e}");
    assert!(
        e["tolerance"]["builds_checked"].as_u64().unwrap() > 256,
        "{e}"
    );
    assert!(t0.elapsed() < Duration::from_secs(10), "{:?}", t0.elapsed());
    let (code, gone) = answer_of(
        server.api("DELETE", &format!("/api/jobs/{id}")).call(),
        "delete",
    );
    assert_eq!(
        (code, gone["cancelled"].as_bool()),
        (200, Some(true)),
        "{gone}"
    );
    let ev = events(&mut reader, &["cancelled", "answer", "error"]);
    assert_eq!(ev.last().unwrap().0, "cancelled", "{ev:?}");
    assert!(t0.elapsed() < Duration::from_secs(10));
    let (code, _) = answer_of(
        server.api("DELETE", &format!("/api/jobs/{id}")).call(),
        "delete",
    );
    assert_eq!(code, 404);
    let (_, c) = server.post("cancel", "");
    assert_eq!(c["cancelled"], false, "{c}");
    let (code, e) = server.post("check", r#"{"exercise": {"name": "tr1"}}"#);
    assert_eq!(code, 200, "a cancel left behind: {e}");
    // An idle keep-alive connection is closed once the timeout (2 s here) passes.
    use std::io::Write;
    let addr = server.url.trim_start_matches("http://");
    let mut tcp = std::net::TcpStream::connect(addr).unwrap();
    tcp.set_read_timeout(Some(Duration::from_secs(20))).unwrap();
    let t0 = Instant::now();
    let mut buf = [0u8; 64];
    let n = tcp.read(&mut buf).unwrap_or(0);
    assert_eq!(n, 0, "the idle connection got data");
    let idle = t0.elapsed();
    assert!(idle < Duration::from_secs(10), "closed after {idle:?}");
    let _ = tcp.write_all(b"GET");
}
