"""The documentation site renders in a browser.

The site is built with ``mkdocs build --strict`` (the tutorials not executed: that is the
documentation job's work), or taken from ``SYMID_DOCS_SITE`` when a build already made it,
served over HTTP on localhost from a thread, and opened in headless Chromium: the landing
page and the API page of the top-level package must have the Material header and navigation
after the page's scripts ran, the API page its objects' headings and a cross-reference, and
screenshots of both must show a rendered page (the header's colour, many colours in all).

Without Chromium or MkDocs the tests are skipped, unless ``SYMID_REQUIRE_DOCS=1`` (CI), which
makes them fail.  ``SYMID_CHROMIUM`` names another browser binary;
``SYMID_DOCS_SCREENSHOTS=DIR`` keeps the screenshots there.

Run alone: ``python -m pytest tests/test_docs_site.py`` (or ``-k docs_site``).
"""

from __future__ import annotations

import functools
import importlib.util
import os
import resource
import shutil
import subprocess
import sys
import threading
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
REQUIRED = os.environ.get("SYMID_REQUIRE_DOCS") == "1"
WINDOW = (1280, 900)
HEADER_RGB = (63, 81, 181)          # Material's indigo, the site's primary colour
CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--disable-default-apps",
    "--disable-extensions", "--no-first-run", "--hide-scrollbars",
)


def _unavailable(reason: str):
    """Skip, or fail when the documentation checks are required."""
    if REQUIRED:
        pytest.fail(f"{reason} (SYMID_REQUIRE_DOCS=1 requires the documentation checks)")
    pytest.skip(reason)


def _no_address_cap() -> None:
    # the suite's conftest caps the address space; Chromium reserves far more than it uses
    _, hard = resource.getrlimit(resource.RLIMIT_AS)
    resource.setrlimit(resource.RLIMIT_AS, (hard, hard))


@pytest.fixture(scope="module")
def site_dir(tmp_path_factory) -> Path:
    given = os.environ.get("SYMID_DOCS_SITE")
    if given:
        path = Path(given)
        if not (path / "index.html").is_file():
            pytest.fail(f"SYMID_DOCS_SITE={given} holds no built site (no index.html)")
        return path
    for module in ("mkdocs", "material", "mkdocstrings_handlers.python", "mkdocs_jupyter"):
        if importlib.util.find_spec(module) is None:
            _unavailable(f"{module} is not installed (pip install -e '.[docs]')")
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "SYMID_DOCS_EXECUTE": "false", "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600, check=False)
    assert proc.returncode == 0, f"mkdocs build failed:\n{proc.stderr[-6000:]}"
    return out


class _QuietHandler(SimpleHTTPRequestHandler):
    def log_message(self, format, *args):  # noqa: A002 -- the base class's signature
        pass


@pytest.fixture(scope="module")
def base_url(site_dir):
    handler = functools.partial(_QuietHandler, directory=str(site_dir))
    server = ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"http://127.0.0.1:{server.server_port}"
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=10)


@pytest.fixture(scope="module")
def chromium(tmp_path_factory):
    exe = next(filter(None, map(shutil.which, (os.environ.get("SYMID_CHROMIUM", ""),
                                                "chromium", "chromium-browser"))), None)
    if exe is None:
        _unavailable("chromium is not installed (apt-get install chromium)")
    profile = tmp_path_factory.mktemp("chromium-profile")

    def run(*args: str) -> str:
        proc = subprocess.run([exe, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", *args],
                              capture_output=True, text=True, timeout=180, check=False,
                              preexec_fn=_no_address_cap)
        assert proc.returncode == 0, f"chromium failed:\n{proc.stderr[-4000:]}"
        return proc.stdout

    return run


@pytest.fixture(scope="module")
def screenshot_dir(tmp_path_factory) -> Path:
    keep = os.environ.get("SYMID_DOCS_SCREENSHOTS")
    if keep:
        Path(keep).mkdir(parents=True, exist_ok=True)
        return Path(keep)
    return tmp_path_factory.mktemp("screenshots")


def _dom(chromium, url: str) -> str:
    """The page's DOM once its scripts ran (virtual time lets them finish)."""
    return chromium("--virtual-time-budget=10000", "--dump-dom", url)


def _check_screenshot(path: Path) -> None:
    try:
        from PIL import Image  # matplotlib's dependency: there with the docs extra
    except ImportError:
        _unavailable("Pillow is not installed (pip install -e '.[docs]')")
    with Image.open(path) as image:
        rgb = image.convert("RGB")
    assert rgb.size == WINDOW
    colours = rgb.getcolors(maxcolors=WINDOW[0] * WINDOW[1])
    assert len(colours) > 100, f"{path.name}: {len(colours)} colours, a blank page?"
    header = rgb.getpixel((WINDOW[0] // 2, 5))
    assert all(abs(a - b) <= 40 for a, b in zip(header, HEADER_RGB, strict=True)), \
        f"{path.name}: header pixel {header}, not the theme's colour: no stylesheet?"


def _check_chrome(dom: str) -> None:
    """Material's header, navigation and search, and a mark of its scripts having run."""
    assert 'class="md-header' in dom
    assert 'class="md-nav' in dom and "User guide" in dom and "API reference" in dom
    assert 'data-md-component="search"' in dom
    # the static pages say class="no-js" and have no code buttons: the bundle adds them
    assert 'class="no-js"' not in dom and "md-code__button" in dom, "the scripts did not run"


def _shoot(chromium, url: str, path: Path) -> None:
    chromium(f"--screenshot={path}", f"--window-size={WINDOW[0]},{WINDOW[1]}",
             "--virtual-time-budget=10000", url)
    assert path.is_file() and path.stat().st_size > 10_000


def test_docs_site_landing_page_renders(chromium, base_url, screenshot_dir):
    dom = _dom(chromium, f"{base_url}/")
    _check_chrome(dom)
    assert "Analytic models of robot dynamics from small data sets" in dom
    assert "SNGPRegressor" in dom
    path = screenshot_dir / "landing.png"
    _shoot(chromium, f"{base_url}/", path)
    _check_screenshot(path)


def test_docs_site_api_page_renders(chromium, base_url, screenshot_dir):
    url = f"{base_url}/api/symid/"
    dom = _dom(chromium, url)
    _check_chrome(dom)
    for name in ("SNGPRegressor", "StateSpaceModel", "load"):
        assert f'id="symid.{name}"' in dom, f"no heading of symid.{name}"
    assert 'id="symid.SNGPRegressor.fit"' in dom, "the inherited methods are missing"
    assert "Parameters" in dom and "n_restarts" in dom   # the shared entries are expanded
    assert ".. shared::" not in dom and ":class:`" not in dom
    assert 'class="autorefs autorefs-internal"' in dom, "no cross-reference resolved"
    path = screenshot_dir / "api-symid.png"
    _shoot(chromium, url, path)
    _check_screenshot(path)
