#!/usr/bin/python3
"""CALIB.report.html in a real browser (issue 32): headless Chromium driven by Selenium (Debian's
chromium, chromium-driver and python3-selenium, installed by scripts/setup.sh --tests).

A simulated capture is calibrated by the rigcal program twice, as it is (with --compare_staged: the
section "Staged against joint" and its table) and with D held at zero (its model check fails), and a
small study is run; each page must load from the file with no console
error and no reference to anything outside it, have its sections (a calibration: verdict first, then
plots and report; a study: summary and plots), a verdict that says what the calibration file says
(a failed model check at the top, in red), and every plot drawn: an element at least 300 x 200 px
whose screenshot is not uniform.

usage: report_browser_test.py RIGCAL_BINARY SOURCE_DIR
"""
import html.parser
import os
import shutil
import subprocess
import sys
import tempfile

import cv2  # python3-opencv: decodes the screenshots and reads the calibration file
import numpy as np
from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.by import By


def fail(msg):
    print("FAIL: " + msg)
    sys.exit(1)


class Sections(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.sections, self.figures, self.external = [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "section":
            self.sections.append(a.get("id"))
        if tag == "figure":
            self.figures.append(a.get("id"))
        for key in ("src", "href"):
            v = a.get(key) or ""
            if v and not v.startswith("#"):
                self.external.append(tag + " " + key + "=" + v)
        if tag == "script":
            self.external.append("script")


def parse(path):
    p = Sections()
    text = open(path, encoding="utf-8").read()
    p.feed(text)
    if p.external:
        fail(path + ": not self-contained: " + str(p.external[:5]))
    return p, text


def check_in_browser(d, path, n_figures):
    """The page loads with no console error, and every figure is drawn."""
    d.get("file://" + path)
    if d.execute_script("return document.readyState") != "complete":
        fail(path + ": did not finish loading")
    errors = [e for e in d.get_log("browser") if e.get("level") in ("SEVERE", "ERROR")]
    if errors:
        fail(path + ": console errors: " + str(errors[:5]))
    figures = d.find_elements(By.CSS_SELECTOR, "figure.plot")
    if len(figures) != n_figures:
        fail("%s: %d figures in the DOM, %d in the HTML" % (path, len(figures), n_figures))
    for f in figures:
        fid = f.get_attribute("id")
        svg = f.find_element(By.TAG_NAME, "svg")
        if svg.size["width"] < 300 or svg.size["height"] < 200:
            fail(fid + ": drawn " + str(svg.size) + " px, too small")
        d.execute_script("arguments[0].scrollIntoView()", svg)
        img = cv2.imdecode(np.frombuffer(svg.screenshot_as_png, np.uint8), cv2.IMREAD_GRAYSCALE)
        if img is None or img.size == 0:
            fail(fid + ": empty screenshot")
        if float(img.std()) < 5.0:
            fail(fid + ": uniform (std %.2f)" % img.std())
        # The plot's ink covers a share of its area, neither none nor all of it.
        ink = float((img < 200).mean())
        if not 0.003 < ink < 0.9:
            fail(fid + ": ink %.4f of the area" % ink)
    return len(figures)


def verdict_of(calib):
    fs = cv2.FileStorage(calib, cv2.FILE_STORAGE_READ)
    v = fs.getNode("provenance").getNode("verdict").string()
    fs.release()
    return v


def main():
    rigcal, source = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    work = tempfile.mkdtemp(prefix="rigcal_report_")
    try:
        run_pages(rigcal, source, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def run_pages(rigcal, source, work):
    scenario = os.path.join(source, "datasets/scenarios/default.yaml")
    run = lambda *a: subprocess.run([rigcal, *a], capture_output=True, text=True)
    r = run("simulate", "--scenario", scenario, "--level", "observations", "--seed", "4", "--out", work + "/ds")
    if r.returncode != 0:
        fail("simulate: " + r.stdout + r.stderr)
    # The default scenario's calibration (passes) with the staged procedure beside it, and one whose
    # model check fails: D held at zero on a sensor that has one.
    pages = []
    for name, extra in (("c", ["--compare_staged"]), ("held", ["--hold", "D"])):
        calib = work + "/" + name + ".yaml"
        r = run("calibrate", work + "/ds", "--out", calib, "--depth_step_px", "4", *extra)
        if r.returncode != 0:
            fail("calibrate " + name + ": " + r.stdout + r.stderr)
        page = calib + ".report.html"
        p, text = parse(page)
        for s in ("verdict", "plots", "report"):
            if s not in p.sections:
                fail(page + ": no section " + s + " (have " + str(p.sections) + ")")
        if p.sections.index("verdict") != 0:
            fail(page + ": the verdict is not the first section")
        for prefix in ("frames-", "distribution-left", "depth-vs-distance", "d-map", "projection-ir-", "residuals-left"):
            if not any(f and f.startswith(prefix) for f in p.figures):
                fail(page + ": no figure " + prefix + "* (have " + str(p.figures) + ")")
        if ("staged-against-joint" in p.sections) != (name == "c"):
            fail(page + ": a section staged-against-joint only with --compare_staged (have " + str(p.sections) + ")")
        if name == "c":
            for prefix in ("versus-depth", "versus-corners-"):
                if not any(f and f.startswith(prefix) for f in p.figures):
                    fail(page + ": no figure " + prefix + "* (have " + str(p.figures) + ")")
            if "The judge's verdicts" not in text or "staged: ratio" not in text:
                fail(page + ": no table of the judge's verdicts for staged and joint")
        verdict = verdict_of(calib)
        top = text.split('id="plots"')[0]
        if not verdict or verdict.split(" (")[0] not in top:
            fail(page + ": the verdict section does not say the file's verdict: " + repr(verdict))
        passed = verdict.startswith("passed")
        if passed != (name == "c"):
            fail(name + ": verdict " + repr(verdict))
        if ('class="passed"' in top) != passed or ('class="failed"' in top) == passed:
            fail(page + ": the verdict's colour does not match " + repr(verdict))
        if not passed and "model check failed" not in top:
            fail(page + ": a failed model check is not at the top")
        pages.append((page, len(p.figures)))

    # A study's summary page.
    spec = work + "/small.yaml"
    with open(spec, "w") as f:
        f.write("%YAML:1.0\n---\nname: small\nscenario: " + os.path.join(source, "datasets/scenarios/pinhole-stereo.yaml") +
                "\nrealizations: 2\nseed: 4\nset: { method: joint }\nsweep:\n   pixel_noise_px: [ 0.3, 1.0 ]\n")
    r = run("study", "--spec", spec, "--out", work + "/study")
    if r.returncode != 0:
        fail("study: " + r.stdout + r.stderr)
    page = work + "/study/summary.html"
    p, text = parse(page)
    if p.sections != ["summary", "plots"] or not p.figures:
        fail(page + ": sections " + str(p.sections) + ", figures " + str(p.figures))
    pages.append((page, len(p.figures)))

    o = webdriver.ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--window-size=1200,900", "--user-data-dir=" + work + "/chromium"):
        o.add_argument(flag)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    try:
        for page, n in pages:
            drawn = check_in_browser(d, page, n)
            print("%s: %d figures drawn, no console error" % (os.path.basename(page), drawn))
    finally:
        d.quit()


if __name__ == "__main__":
    main()
