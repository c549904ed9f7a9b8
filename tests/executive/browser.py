"""A real browser for the tests of pages: Debian's headless Chromium driven
by Selenium through chromium-driver (both installed by .ci/run). Where
neither can be found, a test skips saying so; under CI (CI=true) it fails
instead, since there .ci/run must have installed them."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

CHROMIUM = ("chromium", "chromium-browser")
DRIVER = ("chromedriver",)


def _find(names: tuple[str, ...]) -> str | None:
    for name in names:
        found = shutil.which(name)
        if found:
            return found
        if Path("/usr/bin", name).exists():  # a PATH without /usr/bin
            return f"/usr/bin/{name}"
    return None


def browser_or_skip() -> tuple[str, str]:
    """The paths of chromium and chromedriver, or a skip (a failure in CI)."""
    chromium, driver = _find(CHROMIUM), _find(DRIVER)
    found = {"chromium": chromium, "chromedriver": driver}
    missing = [name for name, path in found.items() if not path]
    if missing:
        reason = (
            f"no {' or '.join(missing)} on this machine: "
            "`apt-get install -y chromium chromium-driver` (what .ci/run does) brings them"
        )
        if os.environ.get("CI"):
            pytest.fail(reason)
        pytest.skip(reason)
    assert chromium and driver
    return chromium, driver


@contextmanager
def headless_chromium(width: int = 1400, height: int = 1500) -> Iterator[object]:
    """A Selenium WebDriver of headless Chromium; quit on leaving."""
    chromium, driver_path = browser_or_skip()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for argument in (
        "--headless=new",
        "--no-sandbox",  # CI runs as root, where Chromium's sandbox will not start
        "--disable-dev-shm-usage",
        "--disable-gpu",
        f"--window-size={width},{height}",
    ):
        options.add_argument(argument)
    # the driver's path given: Selenium's manager must not look for one to download
    driver = webdriver.Chrome(service=Service(driver_path), options=options)
    try:
        yield driver
    finally:
        driver.quit()
