"""The live viewer in a real browser: a Jupyter server (Voilà: it runs a notebook in a kernel and
serves its outputs, widgets included) opened in headless Chromium driven by Selenium.

The test drags in the image and checks that the image the page shows is the offscreen render of
the camera the same drag gives the window's ViewCamera; then picks the mid band's view, drags
the mid band's reach slider, and checks that the page shows the mid map ``render_scene`` draws
with the value the slider set. The page's image is read back through a canvas (the PNG as the
browser decoded it). Tolerance: mean |page − offscreen| below ``MEAN_TOL`` 8-bit levels (the
display pass encodes sRGB on the GPU, the PNG writer in NumPy), while each change itself moves
the image by more than ``CHANGE_MIN`` levels. The measured means are printed and recorded.

With ``OBSCURANCES_NOTEBOOK_SCREENSHOT=path.png`` the widget's screenshot after the drag is
written there too (README's picture: docs/img/notebook_widget.png). Skips where Chromium, its
driver, Selenium or Voilà is missing; ``.ci/run`` installs them.
"""

from __future__ import annotations

import base64
import io
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from obscurances import SSOSettings, frame_camera, render_scene
from obscurances.loaders import load_scene
from obscurances.maps import images, map8
from obscurances.viewer.controls import ViewCamera

SIZE = (240, 180)
MEAN_TOL = 0.5
CHANGE_MIN = 2.0
DRAG = [(10, 0)] * 8  # eight moves of 10 pixels right, left button held: an orbit of 80 px
WAIT_S = 120

NOTEBOOK = f"""{{
 "cells": [{{"cell_type": "code", "execution_count": null, "id": "live", "metadata": {{}},
   "outputs": [], "source": ["from obscurances.notebook import Viewer\\n",
     "Viewer('default', size={SIZE!r})"]}}],
 "metadata": {{"kernelspec": {{"display_name": "Python 3", "language": "python",
   "name": "python3"}}}},
 "nbformat": 4, "nbformat_minor": 5
}}"""

READ_IMAGE = """
const img = document.querySelector('img.sso-image');
const c = document.createElement('canvas');
c.width = img.naturalWidth; c.height = img.naturalHeight;
c.getContext('2d').drawImage(img, 0, 0);
return c.toDataURL('image/png');
"""
EYE = re.compile(r"--eye (\S+) --target (\S+)")


def _need():
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    if not chromium or not driver:
        pytest.skip("no browser: apt-get install chromium chromium-driver (.ci/run does)")
    pytest.importorskip("selenium", reason="pip install selenium (the test extra)")
    pytest.importorskip("voila", reason="pip install voila (the test extra)")
    pytest.importorskip("anywidget", reason="pip install 'obscurances[notebook]'")
    return chromium, driver


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture
def page(tmp_path):
    """The notebook served by Voilà (no display in its environment) in headless Chromium."""
    chromium, driver = _need()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    (tmp_path / "live.ipynb").write_text(NOTEBOOK)
    port = _free_port()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    log = open(tmp_path / "voila.log", "w")  # closed below, after the server
    server = subprocess.Popen(
        [sys.executable, "-m", "voila", "live.ipynb", "--no-browser", f"--port={port}",
         "--Voila.ip=127.0.0.1", "--show_tracebacks=True"],
        cwd=tmp_path, env=env, stdout=log, stderr=subprocess.STDOUT,
    )  # fmt: skip
    browser = None
    try:
        _wait_port(port, server)
        options = webdriver.ChromeOptions()
        options.binary_location = chromium
        for arg in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                    "--window-size=1200,900", "--force-color-profile=srgb"):  # fmt: skip
            options.add_argument(arg)
        browser = webdriver.Chrome(service=Service(driver), options=options)
        browser.set_script_timeout(30)
        browser.get(f"http://127.0.0.1:{port}/")
        yield browser
    finally:
        if browser is not None:
            browser.quit()
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
            server.wait()
        log.close()


def _wait_port(port: int, server: subprocess.Popen) -> None:
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if server.poll() is not None:
            pytest.fail(f"voila exited with {server.returncode} before serving")
        try:
            socket.create_connection(("127.0.0.1", port), 0.5).close()
            return
        except OSError:
            time.sleep(0.25)
    pytest.fail("voila did not serve within 60 s")


def _until(browser, what: str, test):
    from selenium.webdriver.support.ui import WebDriverWait

    try:
        return WebDriverWait(browser, WAIT_S, poll_frequency=0.2).until(lambda b: test(b))
    except Exception:
        root = browser.find_elements("css selector", ".sso-viewer")
        if root:
            state = root[0].get_attribute("outerHTML")[:600]
        else:  # a cell's error (a traceback) shows in the page's text
            page_text = browser.find_element("tag name", "body").text
            state = "no widget on the page: " + page_text[-1200:]
        pytest.fail(f"waiting for {what}: {state}")


def _settled(browser) -> bool:
    """The newest frame the kernel sent is the one on screen."""
    root = browser.find_elements("css selector", ".sso-viewer")
    img = browser.find_elements("css selector", "img.sso-image")
    if not root or not img:
        return False
    shown, received = img[0].get_attribute("data-shown"), root[0].get_attribute("data-received")
    return bool(shown) and shown == received


def _shown(browser) -> np.ndarray:
    url = browser.execute_script(READ_IMAGE)
    data = base64.b64decode(url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(data)).convert("RGB"))


def _readout(browser) -> str:
    return browser.find_element("css selector", ".sso-readout").text


def _eye(text: str) -> np.ndarray | None:
    m = EYE.search(text)
    return np.array([float(x) for x in m.group(1).split(",")]) if m else None


def mean_diff(a: np.ndarray, b: np.ndarray) -> float:
    assert a.shape == b.shape, f"shape {a.shape} != {b.shape}"
    return float(np.abs(a.astype(np.int16) - b.astype(np.int16)).mean())


def test_drag_and_slider_in_the_browser_match_offscreen_renders(page, tmp_path, record_property):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.support.ui import Select

    browser = page
    scene = load_scene("default")
    start = frame_camera(scene, SIZE)
    _until(browser, "the first frame", _settled)
    first = _shown(browser)
    expected = images(render_scene(scene, size=SIZE, camera=start))["final"]
    measured = {"first frame": mean_diff(first, expected)}

    # 1. Drag in the image: the window's orbit by the same pixels, rendered offscreen.
    img = browser.find_element("css selector", "img.sso-image")
    chain = ActionChains(browser).move_to_element(img).click_and_hold()
    for dx, dy in DRAG:
        chain = chain.move_by_offset(dx, dy)
    chain.release().perform()
    cam = ViewCamera(start)
    cam.orbit(sum(d[0] for d in DRAG), sum(d[1] for d in DRAG))
    moved = cam.camera(scene.bounds)
    tol = 1e-4 * scene.diagonal

    def orbited(b):
        eye = _eye(_readout(b))
        return _settled(b) and eye is not None and np.abs(eye - moved.eye).max() < tol

    _until(browser, "the frame of the orbited camera", orbited)
    after_drag = _shown(browser)
    expected = images(render_scene(scene, size=SIZE, camera=moved))["final"]
    measured["after the drag"] = mean_diff(after_drag, expected)
    measured["drag's own change"] = mean_diff(after_drag, first)
    shot = tmp_path / "notebook_widget.png"  # the final image, after the drag
    browser.find_element("css selector", ".sso-viewer").screenshot(str(shot))
    if os.environ.get("OBSCURANCES_NOTEBOOK_SCREENSHOT"):
        shutil.copy(shot, Path(os.environ["OBSCURANCES_NOTEBOOK_SCREENSHOT"]))

    # 2. The mid band's view, then its reach slider dragged: render_scene with that value.
    Select(browser.find_element("css selector", "select.sso-modes")).select_by_value("mid")
    _until(browser, "the mid view", lambda b: _settled(b) and "view mid" in _readout(b))
    before = _shown(browser)
    row = browser.find_element("css selector", '[data-key="mid.dmax"]')
    slider = row.find_element("css selector", "input[type=range]")
    ActionChains(browser).click_and_hold(slider).move_by_offset(25, 0).release().perform()

    def applied(b):
        sent, took = row.get_attribute("data-sent"), row.get_attribute("data-value")
        root = b.find_element("css selector", ".sso-viewer")
        version = int(root.get_attribute("data-settings-version") or 0)
        shown = int(b.find_element("css selector", "img.sso-image").get_attribute("data-shown"))
        return sent is not None and sent == took and _settled(b) and shown >= version

    _until(browser, "the frame of the slider's value", applied)
    value = float(row.get_attribute("data-value"))
    assert browser.find_element("css selector", ".sso-error").text == ""
    after_slider = _shown(browser)
    settings = SSOSettings().replace_band("mid", dmax=value)
    maps = render_scene(scene, size=SIZE, camera=moved, settings=settings)
    measured[f"mid view, mid.dmax {value:.4g}"] = mean_diff(after_slider, map8(maps.mid, maps.mask))
    measured["slider's own change"] = mean_diff(after_slider, before)

    # 3. A count on a logarithmic slider (low.samples, [1, 256]) takes whole numbers only.
    count = browser.find_element("css selector", '[data-key="low.samples"]')
    knob = count.find_element("css selector", "input[type=range]")
    ActionChains(browser).click_and_hold(knob).move_by_offset(17, 0).release().perform()
    _until(browser, "low.samples taken", lambda b: count.get_attribute("data-sent") is not None
           and count.get_attribute("data-sent") == count.get_attribute("data-value"))  # fmt: skip
    samples = json.loads(count.get_attribute("data-value"))
    assert isinstance(samples, int) and samples != SSOSettings().low.samples
    assert browser.find_element("css selector", ".sso-error").text == ""

    report = ", ".join(f"{k}: {v:.3f}" for k, v in measured.items())
    print(f"mean |page - offscreen| in 8-bit levels: {report}")
    for k, v in measured.items():
        record_property(k, round(v, 4))
    assert value != SSOSettings().mid.dmax
    assert measured["first frame"] < MEAN_TOL, report
    assert measured["after the drag"] < MEAN_TOL, report
    assert measured[f"mid view, mid.dmax {value:.4g}"] < MEAN_TOL, report
    assert measured["drag's own change"] > CHANGE_MIN, report
    assert measured["slider's own change"] > CHANGE_MIN, report
