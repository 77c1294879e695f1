"""The live page in headless Chromium (Debian's chromium and chromium-driver, driven by selenium):
``nfad run --live`` in a subprocess, the page loads, its plots grow while the run goes, a set
point and a sea state typed on the page change the ordered heading and the sea state in the
result CSV and are in the metadata, Stop ends the run with what it computed, and a screenshot
of it is a real picture of the page. Every wait is on a
condition with a generous timeout."""
from __future__ import annotations

import io
import json
import math
import os
import queue
import re
import shutil
import subprocess
import sys
import threading
from pathlib import Path

import pytest

from tests.support import REPO
from tests.support.live import SETPOINT, live_loop
from tests.support.scenarios import read_columns, write_toml

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
WIDTH, HEIGHT = 1280, 900
PLOTLY_BLUE = (31, 119, 180)  # plotly.js's first trace colour (#1f77b4): the heading line


def chromium():
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not shutil.which(p)]
    assert not missing, f"{', '.join(missing)} missing: tools/setup.sh installs Debian's chromium and chromium-driver"
    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM  # given, so that selenium looks for no browser of its own
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     f"--window-size={WIDTH},{HEIGHT}"):
        options.add_argument(argument)
    driver = webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)
    # selenium 4.51 answers each command within 120 s by default: a headless Chromium starved
    # by a load of 12 on 2 cores missed that once; a command may take up to 600 s here, the
    # conditions below bound the test's waits
    driver.command_executor._client_config.timeout = 600
    # a synchronous script (the tests' `return window.live.time`) is given 30 s by default: at a
    # load of 9 on 2 cores, Chromium's main thread, redrawing three plots, missed that once
    # (2026-12-16, "script timeout" 30 s after a Resume); the conditions below bound the waits
    driver.set_script_timeout(300)
    return driver


class LiveRun:
    """``nfad run SCENARIO --live --port 0`` in a subprocess; ``url`` once it is announced."""

    def __init__(self, scenario, fmus, out, *extra):
        self.process = subprocess.Popen(
            [sys.executable, "-m", "cosim.cli", "run", str(scenario), "--fmus", str(fmus), "--out", str(out),
             "--live", "--port", "0", "--no-plots", "-q", *map(str, extra)],
            cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.lines: queue.Queue = queue.Queue()
        threading.Thread(target=lambda: [self.lines.put(l) for l in self.process.stdout], daemon=True).start()
        line = ""
        while "live page:" not in line:
            try:
                line = self.lines.get(timeout=180)
            except queue.Empty:
                self.process.kill()
                raise AssertionError("nfad run --live never printed its URL") from None
        self.url = re.search(r"http://127\.0\.0\.1:\d+/", line).group(0)

    def wait(self, timeout=300):
        code = self.process.wait(timeout)
        return code, self.process.stderr.read()

    def kill(self):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait(30)


def until(driver, script, timeout=300.0, what=""):
    """Wait until ``script`` (a JS expression) is truthy in the page; its value."""
    from selenium.webdriver.support.ui import WebDriverWait
    return WebDriverWait(driver, timeout, poll_frequency=0.1).until(
        lambda d: d.execute_script(f"return {script}"), message=f"waited for {what or script}")


def picture_checks(png: bytes, driver):
    """A real picture of the page: the viewport's size, many colours, the heading line drawn."""
    import numpy as np
    from PIL import Image
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
    width, height, ratio = driver.execute_script("return [window.innerWidth, window.innerHeight, window.devicePixelRatio]")
    assert image.shape[:2] == (round(height * ratio), round(width * ratio))
    assert width == WIDTH
    colours = len(np.unique(image.reshape(-1, 3), axis=0))
    assert colours > 50, f"only {colours} colours: a blank page"
    background = np.mean(np.all(image == 255, axis=2))
    assert 0.3 < background < 0.99, f"{background:.0%} white"
    blue = np.sum(np.all(np.abs(image.astype(int) - PLOTLY_BLUE) < 30, axis=2))
    assert blue > 200, f"{blue} pixels of the heading line's colour"


SEA_STATE = "disturbances.sea_state"


def set_on_page(driver, key, value):
    box = driver.find_element("id", f"value-{key}")
    box.clear()
    box.send_keys(str(value))
    driver.find_element("id", f"set-{key}").click()


def test_the_live_page_plots_the_run_as_it_goes_and_its_set_point_and_sea_state_reach_the_result_csv(fmus_dir, tmp_path):
    # 600 s at twice real time: the run would last 5 min, so that a page slowed down by a loaded
    # machine still pauses it mid-run; the test ends it with Stop once it has what it checks
    data = live_loop(stop_time=600.0)
    data["components"]["disturbances"]["parameters"] = {"wave_filter_tuning": "sea_state"}  # waves follow it
    scenario = write_toml(tmp_path / "live_loop.toml", data)
    out = tmp_path / "out"
    run = LiveRun(scenario, fmus_dir, out, "--real-time", "2")
    driver = None
    try:
        driver = chromium()
        driver.get(run.url)
        until(driver, "window.live.state === 'paused' && window.live.points >= 1", what="the page, paused at t0")
        assert driver.execute_script("return document.getElementById('heading').data.length") == 2

        driver.find_element("id", "resume").click()
        until(driver, "window.live.time >= 10", what="t >= 10 s")
        driver.find_element("id", "pause").click()
        until(driver, "window.live.state === 'paused'", what="paused")
        paused_at = driver.execute_script("return window.live.time")
        assert 10.0 <= paused_at < 600.0  # mid-run: what is plotted was plotted during the run
        plotted = driver.execute_script("return document.getElementById('heading').data[0].x.length")
        assert plotted >= 100 and plotted == driver.execute_script("return window.live.points")
        assert driver.execute_script("return document.getElementById('track').data[0].x.length") == plotted

        set_on_page(driver, "setpoint", 80)
        until(driver, "window.live.changes === 1", what="the change recorded")
        assert driver.execute_script("return window.live.error") is None
        set_on_page(driver, SEA_STATE, 12)  # outside Table 2.1: refused by the page, in words
        until(driver, "window.live.error !== null", what="the refusal")
        assert "outside its declared range 0..9" in driver.execute_script("return window.live.error")
        set_on_page(driver, SEA_STATE, 7)
        until(driver, "window.live.changes === 2", what="the sea-state change recorded")
        assert driver.execute_script("return window.live.error") is None

        driver.find_element("id", "resume").click()
        until(driver, f"document.getElementById('heading').data[0].x.length > {plotted} + 50",
              what="the plots growing again after Resume")
        until(driver, f"window.live.time >= {paused_at} + 30", what="30 s more after the change")
        png = driver.get_screenshot_as_png()
        (tmp_path / "live.png").write_bytes(png)
        if os.environ.get("NFAD_LIVE_SCREENSHOT"):  # how docs/images/live.png is made
            Path(os.environ["NFAD_LIVE_SCREENSHOT"]).write_bytes(png)
        picture_checks(png, driver)
        driver.find_element("id", "stop").click()
        code, err = run.wait()
    finally:
        if driver is not None:
            driver.quit()
        run.kill()
    assert code == 0, err

    meta = json.loads((out / "live_loop.metadata.json").read_text())
    assert meta["status"] == "stopped" and meta["live"]["stopped_from_page"]
    assert meta["time_reached"] >= paused_at + 30
    change, sea = meta["live"]["changes"]
    assert change["variable"] == SETPOINT and change["page_value"] == 80.0
    assert change["time"] == pytest.approx(paused_at, abs=0.11)
    assert sea["variable"] == SEA_STATE and sea["value"] == 7 and sea["tick"] == change["tick"]
    assert meta["live"]["controls"][SEA_STATE] == SEA_STATE
    columns = read_columns(out / "live_loop.csv")
    for variable, old, new in ((SETPOINT, math.radians(50.0), math.radians(80.0)), (SEA_STATE, 4, 7)):
        rows = list(zip(columns["time"], columns[variable]))
        before = [value for t, value in rows if t <= change["time"]]
        after = [value for t, value in rows if t > change["time"]]
        assert before == pytest.approx([old] * len(before))
        assert len(after) > 0 and after == pytest.approx([new] * len(after))
