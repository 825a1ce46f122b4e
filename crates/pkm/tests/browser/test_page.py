"""The designer page of `pkm serve` in a real browser: Debian's headless Chromium driven by
Selenium through Debian's chromium-driver. Load the page, move an anchor, scrub time, and read back
what the page shows: det Φx and the margins table must equal the CLI's check of that layout."""

import json
import os
import pathlib
import subprocess
import time

import pytest
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By
from selenium.webdriver.support.ui import Select, WebDriverWait

ROOT = pathlib.Path(__file__).resolve().parents[4]
PKM = os.environ.get("PKM_BIN") or str(ROOT / "target" / "release" / "pkm")


@pytest.fixture(scope="module")
def server():
    proc = subprocess.Popen([PKM, "serve", "--port", "0"], stdout=subprocess.PIPE, text=True)
    line = proc.stdout.readline()
    url = next(w for w in line.split() if w.startswith("http://"))
    yield url
    proc.terminate()
    proc.wait(timeout=10)


@pytest.fixture(scope="module")
def browser():
    opts = webdriver.ChromeOptions()
    opts.binary_location = "/usr/bin/chromium"
    for a in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1400,1150"):
        opts.add_argument(a)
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
    verdict = "FEASIBLE" if c["feasible"] else "INFEASIBLE"
    if c["feasible"] and c["near_singular"]:
        verdict = "NEAR SINGULAR"
    assert d.find_element(By.ID, "verdict").text == verdict
    out = ROOT / "target" / "serve_page.png"
    d.save_screenshot(str(out))
    assert out.stat().st_size > 10_000
