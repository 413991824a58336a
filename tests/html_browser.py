"""Headless Chromium for the HTML player's tests (Debian's ``chromium`` and ``chromium-driver``,
which ``.ci/run`` installs), driven with selenium, and the page's state read back."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path
from typing import Any

from selenium import webdriver
from selenium.webdriver.chrome.service import Service
from selenium.webdriver.common.action_chains import ActionChains

#: The window the tests use: the frame is then about 1380 x 776 CSS pixels.
WINDOW = (1400, 900)


def start_browser() -> webdriver.Chrome:
    """A headless Chromium that logs its network requests (the ``performance`` log)."""
    browser, driver = shutil.which("chromium"), shutil.which("chromedriver")
    assert browser and driver, "the HTML tests need Debian's chromium and chromium-driver (see .ci/run)"
    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for argument in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     f"--window-size={WINDOW[0]},{WINDOW[1]}", "--hide-scrollbars", "--force-device-scale-factor=1"):
        options.add_argument(argument)
    options.set_capability("goog:loggingPrefs", {"performance": "ALL", "browser": "ALL"})
    return webdriver.Chrome(options=options, service=Service(driver))


def open_page(browser: webdriver.Chrome, path: Path, fragment: str = "") -> None:
    """Open ``path`` (``file://``, with ``#fragment``) and wait until the player has unpacked its data."""
    browser.get("about:blank")
    browser.get(path.resolve().as_uri() + (f"#{fragment}" if fragment else ""))
    wait_ready(browser)


def wait_ready(browser: webdriver.Chrome, timeout: float = 20.0) -> None:
    """Wait for ``window.rayviz.ready`` (an unpacking error fails the test with its message)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        state = browser.execute_script("return window.rayviz ? [!!window.rayviz.ready, window.rayviz.error || ''] : null")
        if state and state[1]:
            raise AssertionError(f"the player failed: {state[1]}")
        if state and state[0]:
            return
        time.sleep(0.05)
    raise AssertionError("the player did not get ready")


def press(browser: webdriver.Chrome, key: str, times: int = 1) -> None:
    """Press ``key`` (a selenium ``Keys`` value or a letter) ``times`` times on the page."""
    for _ in range(times):
        ActionChains(browser).send_keys(key).perform()


def shown(browser: webdriver.Chrome) -> dict[str, Any]:
    """What the page shows: the narration (the HTML element for screen readers and the SVG's own
    narration text), the SVG's current pseudocode line, every ``data-state``, the step counter, the address."""
    return browser.execute_script("""
        const svg = document.querySelector('#rv-frame svg');
        const states = {};
        if (svg) svg.querySelectorAll('[data-state]').forEach((e) => { states[e.id] = e.getAttribute('data-state'); });
        const current = svg ? [...svg.querySelectorAll('[data-current="true"]')].map((e) => e.id) : [];
        const words = svg && svg.querySelector('[id="narration"]');
        const textLine = document.querySelector('#rv-code li[aria-current]');
        return {narration: document.getElementById('rv-narration').textContent,
                live: document.getElementById('rv-live').textContent,
                svgNarration: words ? words.textContent.trim() : null,
                current: current, states: states,
                textLine: textLine ? textLine.id : null,
                image: !!document.querySelector('#rv-frame img'),
                stepno: document.getElementById('rv-stepno').textContent,
                hash: location.hash};""")


def requests(browser: webdriver.Chrome) -> list[str]:
    """Every URL the page asked for since the log was last read (Chromium's ``Network`` events)."""
    urls = []
    for entry in browser.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message.get("method") == "Network.requestWillBeSent":
            urls.append(message["params"]["request"]["url"])
    return urls
