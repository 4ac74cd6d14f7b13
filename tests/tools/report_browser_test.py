#!/usr/bin/python3
"""CALIB.report.html in a real browser (issue 32): headless Chromium driven by Selenium (Debian's
chromium, chromium-driver and python3-selenium, installed by scripts/setup.sh --tests).

A simulated capture is calibrated by the rigcal program; the page it writes must load from the file
with no console error and no request for anything outside it, have its three sections (verdict,
plots, report), a verdict that says what the calibration file says, and every plot drawn: an element
at least 300 px wide whose screenshot is not uniform.

usage: report_browser_test.py RIGCAL_BINARY SOURCE_DIR
"""
import html.parser
import os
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


def main():
    rigcal, source = sys.argv[1], sys.argv[2]
    work = tempfile.mkdtemp(prefix="rigcal_report_")
    scenario = os.path.join(source, "datasets/scenarios/default.yaml")
    run = lambda *a: subprocess.run([rigcal, *a], capture_output=True, text=True)
    r = run("simulate", "--scenario", scenario, "--level", "observations", "--seed", "4", "--out", work + "/ds")
    if r.returncode != 0:
        fail("simulate: " + r.stdout + r.stderr)
    calib = work + "/c.yaml"
    r = run("calibrate", work + "/ds", "--out", calib, "--depth_step_px", "4")
    if r.returncode != 0:
        fail("calibrate: " + r.stdout + r.stderr)
    page = calib + ".report.html"
    text = open(page, encoding="utf-8").read()

    # The page's structure, from its HTML.
    p = Sections()
    p.feed(text)
    for s in ("verdict", "plots", "report"):
        if s not in p.sections:
            fail("no section " + s + " (have " + str(p.sections) + ")")
    if p.sections.index("verdict") != 0:
        fail("the verdict is not the first section")
    if p.external:
        fail("the page is not self-contained: " + str(p.external[:5]))
    for prefix in ("frames-", "depth-vs-distance", "d-map", "projection-ir-", "residuals-left"):
        if not any(f and f.startswith(prefix) for f in p.figures):
            fail("no figure " + prefix + "* (have " + str(p.figures) + ")")
    fs = cv2.FileStorage(calib, cv2.FILE_STORAGE_READ)
    verdict = fs.getNode("provenance").getNode("verdict").string()
    fs.release()
    if not verdict or verdict.split(" (")[0] not in text.split('id="plots"')[0]:
        fail("the verdict section does not say the file's verdict: " + repr(verdict))

    # The page in Chromium.
    o = webdriver.ChromeOptions()
    o.binary_location = "/usr/bin/chromium"
    for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--window-size=1200,900", "--user-data-dir=" + work + "/chromium"):
        o.add_argument(flag)
    o.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    d = webdriver.Chrome(service=Service("/usr/bin/chromedriver"), options=o)
    try:
        d.get("file://" + page)
        if d.execute_script("return document.readyState") != "complete":
            fail("the page did not finish loading")
        errors = [e for e in d.get_log("browser") if e.get("level") in ("SEVERE", "ERROR")]
        if errors:
            fail("console errors: " + str(errors[:5]))
        figures = d.find_elements(By.CSS_SELECTOR, "figure.plot")
        if len(figures) != len(p.figures):
            fail("%d figures in the DOM, %d in the HTML" % (len(figures), len(p.figures)))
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
            # Something besides white: the plot's ink covers a share of the area, neither none nor all.
            ink = float((img < 200).mean())
            if not 0.003 < ink < 0.9:
                fail(fid + ": ink %.4f of the area" % ink)
        print("report: %d sections, %d figures drawn, no console error" % (len(p.sections), len(figures)))
    finally:
        d.quit()


if __name__ == "__main__":
    main()
