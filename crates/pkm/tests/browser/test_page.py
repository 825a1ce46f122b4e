"""The designer page of `pkm serve` in a real browser: Debian's headless Chromium driven by
Selenium through Debian's chromium-driver. Load the page, move an anchor, scrub time, and read back
what the page shows: det Φx and the margins table must equal the CLI's check of that layout."""

import json
import os
import pathlib
import subprocess
import time
import urllib.error
import urllib.request

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

ROOT = pathlib.Path(__file__).resolve().parents[4]
PKM = os.environ.get("PKM_BIN") or str(ROOT / "target" / "release" / "pkm")


@pytest.fixture(scope="module")
def server():
    """The launch link `http://127.0.0.1:PORT/?token=…` that `pkm serve` prints: opening it
    gives the browser the page's cookie."""
    proc = subprocess.Popen([PKM, "serve", "--port", "0"], stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    url = next(w for w in line.split() if w.startswith("http://"))
    yield url
    proc.terminate()
    proc.wait(timeout=10)


def api(link, path, data=None, method=None):
    """A request to the server as a script sends it: the token as a bearer, a JSON body."""
    base, token = link.split("/?token=")
    return urllib.request.Request(base + path, data=data, method=method or ("POST" if data is not None else "GET"),
                                  headers={"Authorization": f"Bearer {token}", "Content-Type": "application/json"})


@pytest.fixture(scope="module")
def browser():
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1150"):
        opts.add_argument(a)
    # The page's console, read back: a script error is a failed test.
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    driver = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    yield driver
    driver.quit()


def checks_done(driver):
    return int(driver.find_element(By.ID, "verdict").get_attribute("data-n") or 0)


def wait_for_check(driver, after):
    WebDriverWait(driver, 30).until(lambda d: checks_done(d) > after and d.execute_script("return !window.pkmBusy()"))


def cli(*args, code=None):
    out = subprocess.run([PKM, *args], capture_output=True, text=True)
    if code is not None:
        assert out.returncode == code, out.stderr
    return json.loads(out.stdout)


def test_moving_an_anchor_and_scrubbing_shows_the_clis_numbers(server, browser):
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    # Every id once (a button and a panel sharing one wired the button to the panel).
    assert d.execute_script("const ids = [...document.querySelectorAll('[id]')].map((e) => e.id); return ids.length - new Set(ids).size") == 0
    # CF0 on Tr1: the paper's Type-II crossing at 2.4 s.
    n = checks_done(d)
    Select(d.find_element(By.ID, "preset")).select_by_value("cf0")
    wait_for_check(d, n)
    assert d.find_element(By.ID, "verdict").text == "INFEASIBLE"
    assert "2.40" in d.find_element(By.ID, "violations").text
    # Move an anchor: R4 (limb 4's base offset) to 100 mm, typed.
    n = checks_done(d)
    box = d.find_element(By.CSS_SELECTOR, '#vars input[type=number][data-k="3"]')
    d.execute_script("arguments[0].value = '100'; arguments[0].dispatchEvent(new Event('input'));", box)
    wait_for_check(d, n)
    values = d.execute_script("return window.pkmValues()")
    assert abs(values[3] - 0.1) < 1e-12
    # Scrub to sample 300 of the series.
    slider = d.find_element(By.ID, "t")
    d.execute_script("arguments[0].value = '300'; arguments[0].dispatchEvent(new Event('input'));", slider)
    shown_det = d.find_element(By.ID, "det-now").text
    shown_t = d.find_element(By.ID, "now").text
    rows = [[c.text for c in r.find_elements(By.TAG_NAME, "td")] for r in d.find_elements(By.CSS_SELECTOR, "#margins tr")[1:]]
    geometry = ",".join(repr(v) for v in values)
    c = cli("--geometry-values", geometry, "check", "tr1", "--json", "--series", "800")
    assert shown_det == f"{c['series']['det'][300]:.6f}"
    assert shown_t == f"t = {c['series']['t'][300]:.2f} s"
    m = c["margins"]
    for i, row in enumerate(rows):
        assert row[1] == f"{m['stroke_mm'][i]:.1f}"
        assert row[2] == f"{m['max_joint_angle_deg'][i]:.1f}"
        assert row[4] == f"{m['limb_max_abs_force_N'][i]:.1f}"
    # The badge is the core's verdict, as the CLI's JSON states it.
    assert d.find_element(By.ID, "verdict").text == c["verdict"]
    out = ROOT / "target" / "serve_page.png"
    d.save_screenshot(str(out))
    assert out.stat().st_size > 10_000


def test_snapping_anchors_to_the_bored_holes_checks_the_hole_layout(server, browser):
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    n = checks_done(d)
    d.find_element(By.ID, "snap").click()
    wait_for_check(d, n)
    selects = d.find_elements(By.CSS_SELECTOR, "#hole-choices select")
    assert len(selects) == 7
    # CF1 is a catalogue layout: snapping keeps it.
    values = d.execute_script("return window.pkmValues()")
    cf1 = [0.4, 0.4, 0.4, 0.15, 90, 45, 0.3, 0.3, 0.3, 50, 90]
    for k, want in enumerate(cf1):
        got = values[k] if k not in (4, 5, 9, 10) else values[k] * 180 / 3.141592653589793
        assert abs(got - want) < 1e-9, (k, got, want)
    # Move base anchor 1 to another bored hole: the page checks that layout.
    n = checks_done(d)
    sel = Select(selects[0])
    choice = next(o for o in sel.options if o.get_attribute("value") != sel.first_selected_option.get_attribute("value"))
    sel.select_by_value(choice.get_attribute("value"))
    wait_for_check(d, n)
    values = d.execute_script("return window.pkmValues()")
    assert abs(values[0] * 1000 - float(choice.text.split()[0])) < 0.5
    c = cli("--geometry-values", ",".join(repr(v) for v in values), "check", "tr1", "--json")
    assert d.find_element(By.ID, "verdict").text in ("FEASIBLE", "NEAR SINGULAR") if c["feasible"] else "INFEASIBLE"
    assert all(e.get_attribute("disabled") for e in d.find_elements(By.CSS_SELECTOR, "#vars input"))


def test_the_walk_through_cf0_on_tr1_to_certified_controller_files(server, tmp_path):
    """The issue's "done when": CF0 on Tr1 crosses a singularity at 2.4 s; moving an anchor
    removes the crossing; the best layout on the bored holes loads; it is certified; its
    controller files download."""
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1150"):
        opts.add_argument(a)
    # The page's console, read back: a script error is a failed test.
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    opts.add_experimental_option("prefs", {
        "download.default_directory": str(tmp_path),
        "download.prompt_for_download": False,
        "profile.default_content_setting_values.automatic_downloads": 1,
    })
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        d.execute_cdp_cmd("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(tmp_path)})
        d.get(server)
        WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
        n = checks_done(d)
        Select(d.find_element(By.ID, "preset")).select_by_value("cf0")
        wait_for_check(d, n)
        assert "Type-II crossing at t = 2.40" in d.find_element(By.ID, "violations").text
        n = checks_done(d)
        box = d.find_element(By.CSS_SELECTOR, '#vars input[type=number][data-k="3"]')
        d.execute_script("arguments[0].value = '100'; arguments[0].dispatchEvent(new Event('input'));", box)
        wait_for_check(d, n)
        assert "crossing" not in d.find_element(By.ID, "violations").text
        # The best layout on the bored holes, then its certificate.
        n = checks_done(d)
        d.find_element(By.ID, "holes").click()
        WebDriverWait(d, 60).until(lambda d: "loaded" in d.find_element(By.ID, "job").text)
        wait_for_check(d, n)
        assert d.find_element(By.ID, "verdict").text in ("FEASIBLE", "NEAR SINGULAR")
        d.find_element(By.ID, "certify").click()
        WebDriverWait(d, 60).until(lambda d: "certified" in d.find_element(By.ID, "job").text)
        assert d.find_element(By.ID, "job").text.startswith("certified")
        d.find_element(By.ID, "dl-export").click()
        WebDriverWait(d, 30).until(lambda d: any(p.name.startswith("ref_qinde_") for p in tmp_path.iterdir()))
        WebDriverWait(d, 30).until(lambda d: not any(p.suffix == ".crdownload" for p in tmp_path.iterdir()))
        cart = next(p for p in tmp_path.iterdir() if p.name.startswith("ref_cart_"))
        rows = cart.read_text().splitlines()
        assert len(rows) == 1001 and len(rows[0].split()) == 4
    finally:
        d.quit()


CATALOGUE = """name = "lab, with two new holes"
[base]
limb1 = [0.40, 0.35, 0.30, 0.25]
limb2 = [[0.40, 50], [0.40, 90], [0.35, 35]]
limb3 = { radii_m = [0.35, 0.40], angles_deg = { from = 5, to = 45, step = 5 } }
limb4 = { ds_m = [0.0, 0.15] }
[mobile]
limb1 = [0.15, 0.20, 0.25, 0.30]
limb2 = [[0.15, 90], [0.20, 30], [0.30, 50]]
limb3 = [[0.15, 75], [0.30, 90]]
"""


def test_a_catalogue_file_snaps_the_anchors_and_plan_groups_a_session(server, browser, tmp_path):
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    cat = tmp_path / "two-new.toml"
    cat.write_text(CATALOGUE)
    d.find_element(By.ID, "cat-file").send_keys(str(cat))
    WebDriverWait(d, 30).until(lambda d: "10368 layouts" in d.find_element(By.ID, "job").text)
    n = checks_done(d)
    d.find_element(By.ID, "snap").click()
    wait_for_check(d, n)
    selects = d.find_elements(By.CSS_SELECTOR, "#hole-choices select")
    # Base limb 3 offers the file's 18 holes (2 radii × 9 angles), not the built catalogue's.
    assert len(Select(selects[2]).options) == 18
    values = d.execute_script("return window.pkmValues()")
    assert any(abs(values[5] * 180 / 3.141592653589793 - a) < 1e-9 for a in range(5, 50, 5))
    # Plan tr1 and tr2 on the file's holes: the page's groups are the CLI's.
    sess = Select(d.find_element(By.ID, "session"))
    sess.select_by_value("tr1")
    sess.select_by_value("tr2")
    d.find_element(By.ID, "plan").click()
    WebDriverWait(d, 120).until(lambda d: d.find_element(By.ID, "job").text.startswith("plan:"))
    groups = [b.text for b in d.find_elements(By.CSS_SELECTOR, "#plan-groups button")]
    p = cli("plan", "tr1,tr2", "--catalogue", str(cat), "--json")
    assert len(groups) == len(p["groups"]) >= 1
    for text, g in zip(groups, p["groups"]):
        assert text.endswith(", ".join(g["exercises"]))


def test_a_lab_folder_chosen_as_its_three_files_is_checked_with_its_force(server, browser):
    lab = ROOT.parent / "shared" / "data" / "upv-lab" / "bio" / "mus12"
    if not lab.exists():
        if os.environ.get("CI"):
            raise AssertionError(f"{lab} is missing in CI")
        pytest.skip("the lab's files are absent")
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    n = checks_done(d)
    Select(d.find_element(By.ID, "robot")).select_by_value("upv-5p")
    wait_for_check(d, n)
    n = checks_done(d)
    files = "\n".join(str(lab / f) for f in ("TrayCart.txt", "TrayPatas.txt", "TrayFuerza.txt"))
    d.find_element(By.ID, "ex-file").send_keys(files)
    wait_for_check(d, n)
    assert "1531 rows" in d.find_element(By.ID, "job").text
    assert "28.5 N" in d.find_element(By.ID, "job").text
    rows = [[c.text for c in r.find_elements(By.TAG_NAME, "td")] for r in d.find_elements(By.CSS_SELECTOR, "#margins tr")[1:]]
    c = cli("--robot", "upv-5p", "--geometry", "cf1", "check", "--lab-dir", str(lab), "--json")
    for i, row in enumerate(rows):
        assert row[4] == f"{c['margins']['limb_max_abs_force_N'][i]:.1f}"


def test_cancel_stops_an_optimize_started_from_the_page(server, browser):
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    Select(d.find_element(By.ID, "exercise")).select_by_value("tr7")
    starts = d.find_element(By.ID, "starts")
    starts.clear()
    starts.send_keys("20000")
    d.find_element(By.ID, "optimize").click()
    WebDriverWait(d, 30).until(lambda d: not d.find_element(By.ID, "cancel").get_attribute("disabled"))
    time.sleep(0.3)
    t0 = time.monotonic()
    d.find_element(By.ID, "cancel").click()
    WebDriverWait(d, 10).until(lambda d: "cancelled" in d.find_element(By.ID, "job").text)
    assert d.find_element(By.ID, "cancel").get_attribute("disabled")
    # The server is free again at once: another long job is accepted (not 409 busy).
    def free():
        req = api(server, "/api/optimize", b'{"exercise": {"name": "tr1"}, "starts": 1}')
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                return r.status == 200
        except urllib.error.HTTPError as e:
            assert e.code == 409, e.read()
            return False
    deadline = time.monotonic() + 5
    while not free():
        assert time.monotonic() < deadline, "the cancelled optimize still holds the server"
        time.sleep(0.1)
    assert time.monotonic() - t0 < 5


def test_a_page_of_another_origin_cannot_use_the_server(server, browser, tmp_path):
    """A page served from another port of this machine (same site, so the browser even sends the
    page's cookie) tries to read an answer and to cancel the user's long job: the server refuses
    both (its Origin is foreign), and the job runs on."""
    import sys
    d = browser
    d.get(server)  # the browser holds the page's cookie
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    (tmp_path / "index.html").write_text("<!doctype html><title>another page</title><p>hello</p>")
    other = subprocess.Popen([sys.executable, "-u", "-m", "http.server", "0", "--bind", "127.0.0.1",
                              "--directory", str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        line = other.stdout.readline()
        port = int(line.split(" port ")[1].split()[0])
        job = json.load(urllib.request.urlopen(api(server, "/api/jobs/optimize",
                                                   b'{"exercise": {"name": "tr7"}, "starts": 20000}')))
        d.get(f"http://127.0.0.1:{port}/")
        base = server.split("/?token=")[0]
        out = d.execute_async_script("""
            const [base, done] = [arguments[0], arguments[arguments.length - 1]];
            const out = {};
            (async () => {
              try { const r = await fetch(base + "/api/info", { credentials: "include" });
                    out.read = "read " + r.status + " " + (await r.text()).slice(0, 40); }
              catch (e) { out.read = "blocked"; }
              for (const type of ["text/plain", "application/json"]) {
                try { await fetch(base + "/api/cancel", { method: "POST", mode: "no-cors", credentials: "include",
                                                          headers: { "Content-Type": type }, body: "{}" });
                      out[type] = "sent"; }
                catch (e) { out[type] = "blocked"; }
              }
              done(out);
            })();
        """, base)
        assert out["read"] == "blocked", out
        time.sleep(0.5)
        # The optimize still holds the long slot: it was not cancelled.
        try:
            urllib.request.urlopen(api(server, "/api/holes", b'{"exercises": [{"name": "tr1"}]}'), timeout=30)
            raise AssertionError("the job was cancelled by the other page")
        except urllib.error.HTTPError as e:
            assert e.code == 409, e.read()
        gone = json.load(urllib.request.urlopen(api(server, f"/api/jobs/{job['id']}", method="DELETE")))
        assert gone["cancelled"] is True
    finally:
        other.terminate()
        other.wait(timeout=10)


def script_errors(d):
    return [e for e in d.get_log("browser") if e["level"] == "SEVERE"]


def set_number(d, id_, value):
    """Set an input's or a menu's value as a user's edit does (input and change events)."""
    box = d.find_element(By.ID, id_)
    d.execute_script("arguments[0].value = arguments[1]; arguments[0].dispatchEvent(new Event('input')); "
                     "arguments[0].dispatchEvent(new Event('change'));", box, value)


def test_every_kind_of_negative_verdict_is_the_cores_with_its_reason_and_no_script_error(server, browser):
    """INFEASIBLE with a stroke and a joint-angle violation (CF1 on Tr5 and Tr8 under lab), NOT
    USABLE for a build that fails (CF1 on Tr2 under lab within ±8 mm / ±4°: every nominal test
    passes), each with the core's reason; the page's console stays clean."""
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    script_errors(d)  # drop what came before
    preset = Select(d.find_element(By.ID, "preset"))
    if preset.first_selected_option.get_attribute("value") != "cf1":
        n = checks_done(d)
        preset.select_by_value("cf1")
        wait_for_check(d, n)
    for exercise, tol, verdict in [("tr5", ("", ""), "INFEASIBLE"), ("tr8", ("", ""), "INFEASIBLE"),
                                   ("tr2", ("8", "4"), "NOT USABLE")]:
        n = checks_done(d)
        set_number(d, "profile", "lab")
        set_number(d, "tol_mm", tol[0])
        set_number(d, "tol_deg", tol[1])
        set_number(d, "exercise", exercise)
        wait_for_check(d, n)
        args = ["--geometry", "cf1", "check", exercise, "--profile", "lab", "--json"]
        if tol[0]:
            args += ["--tolerance", f"{tol[0]},{tol[1]}"]
        c = cli(*args)
        assert c["verdict"] == verdict, c["verdict"]
        assert d.find_element(By.ID, "verdict").text == verdict
        assert d.find_element(By.ID, "why").text == c["reason"]["text"]
        violations = d.find_element(By.ID, "violations").text
        for v in c["stroke_violations"]:
            assert f"limb {v['limb']} leaves its stroke from {v['first_t']:.2f}" in violations, violations
        for v in c["angle_violations"]:
            assert f"limb {v['limb']} joint angle up to {v['worst_angle_deg']:.1f}°" in violations, violations
        assert script_errors(d) == [], exercise


def test_a_recorded_session_folder_chosen_on_the_page_shows_the_clis_figures(server, browser):
    """The controller's recorder folder chosen in the page's folder picker: the core's session
    answer, its figures as the CLI gives them, four plots; a folder outside the server's root
    is refused by name, with no script error."""
    folder = ROOT.parent / "shared" / "data" / "upv-lab" / "sessions" / "exp_24_03_2021-14_23_09"
    if not folder.exists():
        if os.environ.get("CI"):
            raise AssertionError(f"{folder} is missing in CI")
        pytest.skip("the lab's sessions are absent")
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    script_errors(d)
    preset = Select(d.find_element(By.ID, "preset"))
    if preset.first_selected_option.get_attribute("value") != "cf1":
        n = checks_done(d)
        preset.select_by_value("cf1")
        wait_for_check(d, n)
    assert d.find_element(By.ID, "session-plots").get_attribute("hidden") is not None
    d.find_element(By.ID, "session-files").send_keys(str(folder))
    WebDriverWait(d, 30).until(lambda d: "singularity:" in d.find_element(By.ID, "session-summary").text)
    text = d.find_element(By.ID, "session-summary").text
    c = cli("session", str(folder), "--geometry", "cf1", "--json")
    g = c["singularity"]
    assert f"min |det Φx| {g['min_abs_det']:.4f} at {g['t_min_abs_det']:.2f} s" in text, text
    assert f"min |det Φx| {g['at_mocap']['min_abs_det']:.4f}" in text, text
    rms = " / ".join(f"{v * 1000:.2f}" for v in c["mocap"]["ik_rms_m"])
    assert f"IK(mocap pose) − measured, rms per limb: {rms} mm" in text, text
    assert f"evader: the reference modified for {c['evader']['modified_s']:.2f} s" in text, text
    assert text.startswith("exp_24_03_2021-14_23_09: ")
    assert d.find_element(By.ID, "session-plots").get_attribute("hidden") is None
    # Each plot has drawn something: its canvas is not blank.
    for cid in ("s-det", "s-ots", "s-track", "s-force"):
        inked = d.execute_script(
            "const c = document.getElementById(arguments[0]), g = c.getContext('2d');"
            "const px = g.getImageData(0, 0, c.width, c.height).data; let n = 0;"
            "for (let i = 3; i < px.length; i += 4) if (px[i] > 0) n++; return n;", cid)
        assert inked > 2000, (cid, inked)
    assert script_errors(d) == []
    # A folder outside the root is refused, named by its field.
    set_number(d, "session-dir", "/etc")
    d.find_element(By.ID, "session-read").click()
    WebDriverWait(d, 30).until(lambda d: "session /etc: dir:" in d.find_element(By.ID, "session-summary").text)
    assert d.find_element(By.ID, "session-plots").get_attribute("hidden") is not None
    # The browser logs the 400 itself as a failed load; no script error beside it.
    assert [e for e in script_errors(d) if e["source"] != "network"] == []


def test_the_lab_robot_offers_its_own_exercises_and_each_runs_on_cf1(server, browser):
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    script_errors(d)
    label = lambda id_: d.find_element(By.ID, id_).get_attribute("aria-label")
    # The plots' floors are each robot's own near-singular criterion, as its check states it.
    floors = cli("--geometry", "cf1", "check", "tr1", "--json")["limits"]["lab_criterion"]
    assert f"the robot's floor {floors['min_ots_deg']}°" in label("p-ots"), label("p-ots")
    n = checks_done(d)
    Select(d.find_element(By.ID, "robot")).select_by_value("upv-5p")
    wait_for_check(d, n)
    five = cli("--robot", "upv-5p", "--geometry", "cf1", "check", "5p-knee-extension", "--json")["limits"]["lab_criterion"]
    assert five["min_ots_deg"] == 0 and "no OTS floor on this robot" in label("p-ots"), label("p-ots")
    assert f"±{five['min_abs_det']}" in label("p-det"), label("p-det")
    names = [o.get_attribute("value") for o in Select(d.find_element(By.ID, "exercise")).options]
    listed = [e["name"] for e in cli("--robot", "upv-5p", "traj", "list", "--json")["exercises"]]
    assert names == listed, names
    assert Select(d.find_element(By.ID, "preset")).first_selected_option.get_attribute("value") == "cf1"
    for name in listed[:3]:
        n = checks_done(d)
        set_number(d, "exercise", name)
        wait_for_check(d, n)
        assert d.find_element(By.ID, "verdict").text == "FEASIBLE", name
    assert script_errors(d) == []


def test_any_question_reaches_every_request_field_and_answers_as_the_cli(server, browser):
    """The page's "Any question" lists every question of `GET /api/schema` and, for each, every
    field of its request (from the schema, not restated); a bad field is named by its path, an
    infeasible layout answers the CLI's verdict and reason; the console stays clean."""
    d = browser
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    script_errors(d)
    schema = json.load(urllib.request.urlopen(api(server, "/api/schema")))
    menu = Select(d.find_element(By.ID, "ask-q"))
    info = json.load(urllib.request.urlopen(api(server, "/api/info")))
    assert [o.get_attribute("value") for o in menu.options] == info["questions"]
    assert sorted(info["questions"]) == sorted(schema)
    d.find_element(By.CSS_SELECTOR, "#ask-fields").find_element(By.XPATH, "..").find_element(By.TAG_NAME, "summary").click()
    for q, entry in schema.items():
        set_number(d, "ask-q", q)
        fields = list(entry["request"]["properties"])
        WebDriverWait(d, 10).until(
            lambda d: [t.split(":")[0] for t in d.find_element(By.ID, "ask-fields").text.split("\n")] == fields)
    # From the form: the check request the page's own form makes.
    set_number(d, "ask-q", "check")
    d.find_element(By.ID, "ask-fill").click()
    WebDriverWait(d, 10).until(lambda d: d.find_element(By.ID, "ask-body").get_attribute("value").startswith("{"))
    filled = json.loads(d.find_element(By.ID, "ask-body").get_attribute("value"))
    assert {"model", "exercise", "limits"} <= set(filled)

    def ask(body):
        box = d.find_element(By.ID, "ask-body")
        d.execute_script("arguments[0].value = arguments[1];", box, body)
        d.find_element(By.ID, "ask-run").click()
        WebDriverWait(d, 60).until(lambda d: "asking" not in d.find_element(By.ID, "ask-verdict").text
                                   and d.find_element(By.ID, "ask-verdict").text)
        return d.find_element(By.ID, "ask-verdict").text

    assert "limits.tolerance" in ask('{"exercise": {"name": "tr1"}, "limits": {"tolerance": "x"}}')
    assert "not JSON" in ask('{"exercise": ')
    c = cli("--geometry", "cf0", "check", "tr1", "--json", code=1)
    shown = ask('{"model": {"geometry": "cf0"}, "exercise": {"name": "tr1"}}')
    assert shown == f"check: {c['verdict']} — {c['reason']['text']}", shown
    assert json.loads(d.find_element(By.ID, "ask-out").text)["reason"] == c["reason"]
    errors = script_errors(d)
    # The one 400 asked for (the bad tolerance) is the browser's network log, not a script error.
    assert [e for e in errors if e["source"] != "network"] == []
    assert [e["message"].split(" - ")[0].rsplit("/", 1)[-1] for e in errors] == ["check"], errors


def test_a_link_opens_the_state_it_names_and_the_address_follows_the_page(server, browser):
    """`/?robot=upv-3ups-rpu&exercise=tr5&profile=lab&geometry=cf1` opens INFEASIBLE with the CLI's
    reason; with `exercise=tr2&tolerance=8,4` NOT USABLE; the launch link keeps the state and
    drops its token; a change on the page is in the address; what a link cannot set is named."""
    d = browser
    base = server.split("/?token=")[0]
    for query, args, verdict, code in [
        ("robot=upv-3ups-rpu&exercise=tr5&profile=lab&geometry=cf1", ["tr5"], "INFEASIBLE", 1),
        ("robot=upv-3ups-rpu&exercise=tr2&profile=lab&geometry=cf1&tolerance=8,4",
         ["tr2", "--tolerance", "8,4"], "NOT USABLE", 1),
    ]:
        # The launch link with the state: the token is traded for the cookie, the state kept.
        d.get(f"{server}&{query}")
        WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1 and d.execute_script("return !window.pkmBusy()"))
        assert "token" not in d.current_url, d.current_url
        c = cli("--geometry", "cf1", "check", *args, "--profile", "lab", "--json", code=code)
        assert d.find_element(By.ID, "verdict").text == verdict == c["verdict"]
        assert d.find_element(By.ID, "why").text == c["reason"]["text"]
        for part in query.split("&"):
            assert part.replace(",", "%2C") in d.current_url, (part, d.current_url)
        assert script_errors(d) == [], query
    # A change on the page is in the address; the link opens it again.
    n = checks_done(d)
    set_number(d, "exercise", "tr1")
    wait_for_check(d, n)
    assert "exercise=tr1" in d.current_url and "token" not in d.current_url
    shown = d.find_element(By.ID, "verdict").text
    d.get(d.current_url)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1 and d.execute_script("return !window.pkmBusy()"))
    assert d.find_element(By.ID, "verdict").text == shown
    assert Select(d.find_element(By.ID, "exercise")).first_selected_option.get_attribute("value") == "tr1"
    # What a link cannot set is named, not dropped in silence.
    d.get(f"{base}/?geometry=cf42&colour=red")
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    job = d.find_element(By.ID, "job").text
    assert "geometry: upv-3ups-rpu has no layout cf42" in job and "colour: not a setting" in job, job
    assert script_errors(d) == []


@pytest.mark.parametrize("size", [(1280, 720), (1024, 768)])
def test_the_verdict_stays_in_view_and_nothing_scrolls_sideways(server, browser, size):
    """At 1280×720 and 1024×768 the verdict stays in view while the search buttons and the plots
    are scrolled to, and the page never scrolls sideways; the console stays clean."""
    d = browser
    d.set_window_size(*size)
    try:
        d.get(server)
        WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1 and d.execute_script("return !window.pkmBusy()"))
        script_errors(d)
        for target in ["optimize", "ask-run", "progress"]:
            d.execute_script("document.getElementById(arguments[0]).scrollIntoView({block: 'center'});", target)
            top, bottom, height = d.execute_script(
                "const r = document.getElementById('verdict').getBoundingClientRect();"
                "return [r.top, r.bottom, window.innerHeight];")
            assert 0 <= top and bottom <= height, (size, target, top, bottom, height)
        wide, inner = d.execute_script("return [document.documentElement.scrollWidth, window.innerWidth];")
        assert wide <= inner, (size, wide, inner)
        assert script_errors(d) == []
    finally:
        d.set_window_size(1400, 1150)


def test_a_layout_equal_to_a_preset_is_named_so(server, browser):
    """The 11 numbers of CF2 given as numbers (a link's `values=`) are CF2: the menu, the address
    and the check's layout name say so; moved off them, the layout is custom again."""
    d = browser
    base = server.split("/?token=")[0]
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    info = json.load(urllib.request.urlopen(api(server, "/api/info")))
    cf2 = dict(info["robots"][0]["layouts"])["cf2"]
    d.get(f"{base}/?values={','.join(repr(x) for x in cf2)}&exercise=tr1")
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1 and d.execute_script("return !window.pkmBusy()"))
    assert Select(d.find_element(By.ID, "preset")).first_selected_option.get_attribute("value") == "cf2"
    assert "geometry=cf2" in d.current_url and "values=" not in d.current_url, d.current_url
    c = cli("--geometry", "cf2", "check", "tr1", "--json")
    assert d.find_element(By.ID, "verdict").text == c["verdict"]
    n = checks_done(d)
    set_number(d, "exercise", "tr2")
    wait_for_check(d, n)
    box = d.find_element(By.CSS_SELECTOR, '#vars input[type=number][data-k="0"]')
    n = checks_done(d)
    d.execute_script("arguments[0].value = +arguments[0].value + 5; arguments[0].dispatchEvent(new Event('input'));", box)
    wait_for_check(d, n)
    assert Select(d.find_element(By.ID, "preset")).first_selected_option.get_attribute("value") == ""
    assert "values=" in d.current_url and "geometry=" not in d.current_url, d.current_url
    assert script_errors(d) == []


def rx_ready(d):
    """The link's prescription is made and the page's check of it is in."""
    return (d.execute_script("return document.getElementById('exercise').value") == "__rx"
            and checks_done(d) >= 1 and d.execute_script("return !window.pkmBusy()")
            and d.find_element(By.ID, "rx-status").text not in ("", "making the exercise…"))


RX_LINK = "robot=upv-5p&prescription=knee-extension&from=90&to=60&speed=10&height=1.75&side=right&seat=auto&holes=built"


@pytest.mark.parametrize("size", [(1400, 1000), (1280, 720), (1024, 768)])
def test_the_clinicians_walk_from_a_patient_to_controller_files(server, tmp_path, size):
    """The clinician's task at three screen sizes: a 1.75 m patient, knee extension 90° → 60° on
    the 5p, seat auto on the bored holes, from a link. The page makes the patient and the exercise
    through the core and lands on the CLI's layout, seat and verdict; "how far" answers the CLI's
    reach; its reach made the prescription's end runs; the controller files download with one
    row per sample. The verdict stays in view, nothing scrolls sideways, the console stays
    clean."""
    patient = tmp_path / "p175.toml"
    subprocess.run([PKM, "--robot", "upv-5p", "exercise", "patient", "--height", "1.75", "--out", str(patient)], check=True)
    sweep = ["--from", "90", "--speed", "10", "--patient", str(patient)]
    made = cli("--robot", "upv-5p", "exercise", "knee-extension", "--to", "60", *sweep,
               "--seat", "auto", "--catalogue", "built", "--json", code=0)
    reach = cli("--robot", "upv-5p", "exercise", "reach", "knee-extension", *sweep,
                "--seat", "auto", "--catalogue", "built", "--json", code=0)
    downloads = tmp_path / "downloads"
    downloads.mkdir()
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", f"--window-size={size[0]},{size[1]}"):
        opts.add_argument(a)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=opts)
    try:
        d.set_window_size(*size)
        d.execute_cdp_cmd("Browser.setDownloadBehavior", {"behavior": "allow", "downloadPath": str(downloads)})
        d.get(f"{server}&{RX_LINK}")
        WebDriverWait(d, 60).until(rx_ready)
        assert "token" not in d.current_url
        status = d.find_element(By.ID, "rx-status").text
        hip = made["seat"]["hip_m"]
        assert f"hip at {hip[1]:.3f} m" in status, status
        assert f"thigh held at {made['seat']['hip_deg']:.1f}°" in status, status
        assert d.find_element(By.ID, "verdict").text == made["check"]["verdict"] == "FEASIBLE"
        values = d.execute_script("return window.pkmValues()")
        assert all(abs(a - b) < 1e-6 for a, b in zip(values, made["check"]["geometry"])), (values, made["check"]["geometry"])
        assert not d.find_element(By.ID, "p-leg").get_attribute("hidden")
        assert d.find_element(By.ID, "p-leg").get_attribute("data-legend") == "knee, hip"
        # How far: the CLI's reach, what stops it, and the reach made the prescription's end.
        d.find_element(By.ID, "rx-reach").click()
        WebDriverWait(d, 90).until(lambda d: "how far: reaches" in d.find_element(By.ID, "rx-status").text)
        status = d.find_element(By.ID, "rx-status").text
        assert f"reaches {reach['reach_deg']:.2f}° from 90°" in status, status
        assert reach["reason"].split(";")[0] in status, status
        n = checks_done(d)
        d.find_element(By.ID, "rx-use").click()
        WebDriverWait(d, 60).until(lambda d: checks_done(d) > n and rx_ready(d))
        to = float(d.find_element(By.ID, "rx-to").get_attribute("value"))
        assert 0 <= to - reach["reach_deg"] < 0.01, (to, reach["reach_deg"])
        assert d.find_element(By.ID, "verdict").text in ("FEASIBLE", "NEAR SINGULAR"), d.find_element(By.ID, "why").text
        assert "to=" + str(to).rstrip("0").rstrip(".") in d.current_url, d.current_url
        # The verdict in view beside the prescription and the downloads; no sideways scroll.
        for target in ["rx-make", "rx-status", "dl-export"]:
            d.execute_script("document.getElementById(arguments[0]).scrollIntoView({block: 'center'});", target)
            top, bottom, height = d.execute_script(
                "const r = document.getElementById('verdict').getBoundingClientRect(); return [r.top, r.bottom, window.innerHeight];")
            assert 0 <= top and bottom <= height, (size, target, top, bottom, height)
        wide, inner = d.execute_script("return [document.documentElement.scrollWidth, window.innerWidth];")
        assert wide <= inner, (size, wide, inner)
        # The controller files of this layout and this exercise.
        d.find_element(By.ID, "dl-export").click()
        WebDriverWait(d, 30).until(lambda d: any(p.name.startswith("ref_qinde_") for p in downloads.iterdir()))
        WebDriverWait(d, 30).until(lambda d: not any(p.suffix == ".crdownload" for p in downloads.iterdir()))
        cart = next(p for p in downloads.iterdir() if p.name.startswith("ref_cart_"))
        samples = d.execute_script("return rxSamples.t.length")
        assert len(cart.read_text().splitlines()) == samples
        assert [e for e in d.get_log("browser") if e["level"] == "SEVERE" and "favicon" not in e["message"]] == []
    finally:
        d.quit()


def test_a_prescription_no_layout_runs_says_why_and_bad_ones_are_named(server, browser):
    """A prescription the 5p's CF1 cannot run (90° → 20° for the 1.75 m patient) opens INFEASIBLE
    with the CLI's reason, no script error; a bad height is named by its field, and a kind the
    page cannot make is named by the link."""
    d = browser
    base = server.split("/?token=")[0]
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    script_errors(d)
    d.get(f"{base}/?robot=upv-5p&geometry=cf1&prescription=knee-extension&from=90&to=20&speed=10&height=1.75")
    WebDriverWait(d, 60).until(rx_ready)
    p = pathlib.Path(os.environ.get("TMPDIR", "/tmp")) / f"pkm-page-rx-{os.getpid()}.toml"
    subprocess.run([PKM, "--robot", "upv-5p", "exercise", "patient", "--height", "1.75", "--out", str(p)], check=True)
    c = cli("--robot", "upv-5p", "--geometry", "cf1", "exercise", "knee-extension", "--from", "90", "--to", "20",
            "--speed", "10", "--patient", str(p), "--check", "--json", code=1)
    assert d.find_element(By.ID, "verdict").text == c["check"]["verdict"] == "INFEASIBLE"
    assert d.find_element(By.ID, "why").text == c["check"]["reason"]["text"]
    assert script_errors(d) == []
    d.get(f"{base}/?robot=upv-5p&prescription=knee-extension&from=90&to=60&speed=10&height=3")
    WebDriverWait(d, 30).until(lambda d: "prescription:" in d.find_element(By.ID, "rx-status").text)
    assert "height_m" in d.find_element(By.ID, "rx-status").text
    # The browser logs the answered 400 itself; no script error beside it.
    assert [e for e in script_errors(d) if "/api/patient" not in e["message"]] == []
    d.get(f"{base}/?robot=upv-5p&prescription=varus&from=0&to=10")
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    assert "prescription: varus is not a kind this page makes" in d.find_element(By.ID, "job").text
    assert script_errors(d) == []


def test_plain_words_a_glossary_legends_and_play(server, browser):
    """The layout's numbers are labelled in plain words with the paper's symbol beside them; the
    page's glossary is the reports' (served with the info); the limb plots carry a legend and sit
    two abreast at 1024×768; ▶ play moves the instant along the exercise."""
    d = browser
    d.set_window_size(1024, 768)
    try:
        d.get(server)
        WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1 and d.execute_script("return !window.pkmBusy()"))
        labels = [e.get_attribute("textContent") for e in d.find_elements(By.CSS_SELECTOR, "#vars .var span")]
        assert labels[0] == "limb 1's base radius R1 (mm)" and labels[4] == "limb 2's base angle, βFD β2 (°)", labels
        info = json.load(urllib.request.urlopen(api(server, "/api/info")))
        terms = [e.get_attribute("textContent") for e in d.find_elements(By.CSS_SELECTOR, "#glossary dt")]
        assert terms == [t for t, _ in info["glossary"]] and "det_ref" in terms and "OTS angle" in terms
        for id_ in ["p-q", "p-ang", "p-f"]:
            assert d.find_element(By.ID, id_).get_attribute("data-legend") == "limb 1, limb 2, limb 3, limb 4"
        tops = d.execute_script("return ['p-det', 'p-ots'].map((id) => document.getElementById(id).getBoundingClientRect().top)")
        assert abs(tops[0] - tops[1]) < 1, tops
        d.find_element(By.ID, "play").click()
        WebDriverWait(d, 10).until(lambda d: int(d.find_element(By.ID, "t").get_attribute("value")) > 20)
        d.find_element(By.ID, "play").click()
        assert d.find_element(By.ID, "play").text == "▶ play"
        assert script_errors(d) == []
    finally:
        d.set_window_size(1400, 1150)


def test_a_hip_height_and_a_sweep_duration_set_by_hand_are_the_clis(server, browser, tmp_path):
    """The seat set by hand (a hip height) and a sweep given by its duration, from a link: the
    page's exercise carries them and its verdict and reason are the CLI's for the same patient
    file with that hip and `--duration`."""
    d = browser
    base = server.split("/?token=")[0]
    d.get(server)
    WebDriverWait(d, 30).until(lambda d: checks_done(d) >= 1)
    script_errors(d)
    d.get(f"{base}/?robot=upv-5p&geometry=cf1&prescription=knee-extension&from=90&to=75&duration=4&height=1.75&hip=1.40")
    WebDriverWait(d, 60).until(rx_ready)
    rx = d.execute_script("return rxPrescription")
    assert rx["duration_s"] == 4 and "speed_deg_s" not in rx, rx
    assert rx["patient"]["hip_m"][1] == 1.40
    assert "duration=4" in d.current_url and "hip=1.4" in d.current_url and "speed=" not in d.current_url
    p = tmp_path / "p.toml"
    subprocess.run([PKM, "--robot", "upv-5p", "exercise", "patient", "--height", "1.75", "--out", str(p)], check=True)
    text = p.read_text()
    hip = next(l for l in text.splitlines() if l.startswith("hip_m"))
    p.write_text(text.replace(hip, f"hip_m = [{rx['patient']['hip_m'][0]}, 1.4]"))
    out = subprocess.run([PKM, "--robot", "upv-5p", "--geometry", "cf1", "exercise", "knee-extension", "--from", "90", "--to", "75",
                          "--duration", "4", "--patient", str(p), "--check", "--json"], capture_output=True, text=True)
    c = json.loads(out.stdout)["check"]
    assert d.find_element(By.ID, "verdict").text == c["verdict"]
    if c.get("reason"):
        assert d.find_element(By.ID, "why").text == c["reason"]["text"]
    assert script_errors(d) == []
