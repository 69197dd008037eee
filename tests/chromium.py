"""Headless Chromium through Selenium and Debian's chromedriver: open a page, read its errors, evaluate, screenshot.

The browser (``chromium`` or ``chromium-browser``) and the driver (``chromedriver``,
Debian's ``chromium-driver``) are looked up on PATH, then at Debian's paths; both
are given to Selenium explicitly, so Selenium Manager never downloads anything.
"""
from __future__ import annotations

import base64
import os
import shutil
import tempfile
from pathlib import Path

BROWSERS = ("chromium", "chromium-browser")
DRIVERS = ("chromedriver",)
DEBIAN = Path("/usr/bin")
MISSING = ("no chromium/chromedriver found; install Debian's chromium and chromium-driver "
           "(apt-get install chromium chromium-driver) to run them")
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-dev-shm-usage")


def find(names: tuple[str, ...]) -> str | None:
    """The first of *names* on PATH, else the first at Debian's path; None when there is none."""
    found = [shutil.which(name) for name in names] + [shutil.which(name, path=str(DEBIAN)) for name in names]
    return next(filter(None, found), None)


def find_browser() -> tuple[str, str] | None:
    """``(browser, driver)`` executables, or None when either is missing."""
    browser, driver = find(BROWSERS), find(DRIVERS)
    return (browser, driver) if browser and driver else None


def require_browser() -> tuple[str, str]:
    """``(browser, driver)``; called at a test module's top, without them the module skips with one line
    saying how to get them, or fails under ``CI=true`` (CI must run the browser tests)."""
    import pytest
    found = find_browser()
    if found is None:
        if os.environ.get("CI", "").lower() in ("true", "1"):
            pytest.fail(f"browser tests are required under CI=true: {MISSING}")
        pytest.skip(f"browser tests skipped: {MISSING}", allow_module_level=True)
    return found


class Chromium:
    """One headless browser with one page; use as a context manager."""

    def __init__(self, browser: str, driver: str, width: int = 1200, height: int = 900, timeout_s: float = 60.0):
        self.browser, self.driver = browser, driver
        self.width, self.height, self.timeout_s = width, height, timeout_s

    def __enter__(self) -> "Chromium":
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        self._profile = tempfile.mkdtemp(prefix="chromium-")
        options = webdriver.ChromeOptions()
        options.binary_location = self.browser
        for flag in (*FLAGS, f"--user-data-dir={self._profile}", f"--window-size={self.width},{self.height}"):
            options.add_argument(flag)
        options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        try:
            self._web = webdriver.Chrome(service=Service(executable_path=self.driver), options=options)
        except BaseException:
            shutil.rmtree(self._profile, ignore_errors=True)
            raise
        self._web.set_page_load_timeout(self.timeout_s)
        self._web.set_script_timeout(self.timeout_s)
        return self

    def __exit__(self, *exc) -> None:
        self._web.quit()
        shutil.rmtree(self._profile, ignore_errors=True)

    def open(self, path: Path) -> None:
        """Navigate to a local file and wait for its load event; the errors of earlier pages are dropped."""
        self._web.get_log("browser")
        self._web.get(Path(path).resolve().as_uri())

    def errors(self) -> list[str]:
        """Every JavaScript exception, console.error and error-level log entry since the page was opened."""
        return [entry["message"] for entry in self._web.get_log("browser") if entry["level"] == "SEVERE"]

    def evaluate(self, expression: str):
        """The value of a JavaScript expression (promises awaited)."""
        return self._web.execute_script(f"return ({expression});")

    def wait_for(self, expression: str, timeout_s: float = 30.0):
        """Poll *expression* until it is truthy; its last value (falsy on time-out)."""
        from selenium.common.exceptions import TimeoutException
        from selenium.webdriver.support.ui import WebDriverWait
        try:
            return WebDriverWait(self._web, timeout_s, poll_frequency=0.2).until(lambda _: self.evaluate(expression))
        except TimeoutException:
            return self.evaluate(expression)

    def screenshot(self, path: Path, height: int | None = None, top: float = 0.0) -> Path:
        """A PNG of the whole page from *top* (CSS pixels) down, or of the *height* pixels there."""
        full = self.evaluate("document.documentElement.scrollHeight") - top
        clip = {"x": 0, "y": top, "width": self.width, "height": min(full, height or full), "scale": 1}
        data = self._web.execute_cdp_cmd("Page.captureScreenshot",
                                         {"format": "png", "clip": clip, "captureBeyondViewport": True})
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(base64.b64decode(data["data"]))
        return path
