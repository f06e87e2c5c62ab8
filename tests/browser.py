"""Headless Chromium from Debian's packages, driven by Selenium, for the dashboard's tests.

``chromium()`` gives a WebDriver on ``/usr/bin/chromium`` with ``/usr/bin/chromedriver`` (Selenium's
own driver download does not work offline), a fresh profile in ``profile_dir`` and the flags
that keep a headless browser from reaching out (no first-run, background networking, component
updates or sync). ``need_chromium()`` skips (fails on CI) where the packages are missing.
"""
from __future__ import annotations

import shutil
import time
from pathlib import Path

from tests.needs import need

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync",
         "--disable-dev-shm-usage", "--window-size=1400,2400")


def need_chromium() -> None:
    found = Path(CHROMIUM).exists() and Path(CHROMEDRIVER).exists()
    try:
        import selenium  # noqa: F401
    except ImportError:
        found = False
    need(found, "no headless browser: apt-get install chromium chromium-driver, pip install selenium")


def chromium(profile_dir: Path):
    """A Selenium WebDriver of headless Chromium with a fresh profile; the caller quits it."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = CHROMIUM
    for flag in FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={profile_dir}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=options)


def wait_for(condition, timeout_s: float = 60.0, every_s: float = 0.2, what: str = "condition"):
    """Poll ``condition()`` until it returns something true; AssertionError after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    last_error = None
    while time.monotonic() < deadline:
        try:
            result = condition()
        except Exception as exc:  # a page still loading raises; try again
            last_error = exc
            result = None
        if result:
            return result
        time.sleep(every_s)
    raise AssertionError(f"{what} not reached in {timeout_s:.0f} s" + (f" (last error: {last_error})" if last_error else ""))


def severe_console_lines(driver) -> list:
    """The browser console's SEVERE entries since the last call."""
    return [e for e in driver.get_log("browser") if e.get("level") == "SEVERE"]


def have_chromium() -> bool:
    return shutil.which(CHROMIUM) is not None
