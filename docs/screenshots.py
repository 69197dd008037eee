"""The docs' report screenshots: the top of ``make demo``'s compare report and of a sweep report, as PNGs.

Re-runnable as the reports change: it renders what is on disk, in Debian's headless Chromium
(``tests/chromium.py``: Selenium with the system driver, nothing downloaded).

    .venv/bin/python docs/screenshots.py                 # reports/demo/report.html (run make demo first)
    .venv/bin/python docs/screenshots.py --sweep DIR     # a sweep folder already run, instead of a fresh one

Without ``--sweep`` it runs ``scenarios/sweeps/quick_robots.yaml`` into a temporary folder (about a
minute on 2 cores). Writes ``docs/compare-report.png``, ``docs/compare-replay.png`` (the compare report's
replay section, at its first frame) and ``docs/sweep-report.png``.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from chromium import Chromium, find_browser  # noqa: E402

WIDTH, TOP = 1400, 1300
"""the window width and the height of the page top shot, in CSS pixels"""
REPLAY_HEIGHT = 760
"""the height of the replay shot, in CSS pixels"""
QUICK_SWEEP = ROOT / "scenarios" / "sweeps" / "quick_robots.yaml"


def shoot(browser: Chromium, page: Path, png: Path) -> Path:
    """Open *page*, wait for its plotly figures to draw, and save the top :data:`TOP` pixels to *png*."""
    if not page.is_file():
        raise SystemExit(f"{page}: no such report (run make demo, or pass --sweep DIR)")
    browser.open(page)
    browser.wait_for("[...document.querySelectorAll('.js-plotly-plot')].every(p => p._fullLayout) "
                     "&& document.readyState === 'complete'")
    print(png.relative_to(ROOT))
    return browser.screenshot(png, height=TOP)


def shoot_replay(browser: Chromium, png: Path) -> Path:
    """Save the open compare report's replay section, from its heading down :data:`REPLAY_HEIGHT` pixels, to *png*."""
    top = browser.evaluate("[...document.querySelectorAll('h2')].find(h => h.textContent === 'Replay')"
                           "?.getBoundingClientRect().top + window.scrollY - 16")
    if top is None:
        raise SystemExit("the compare report has no replay section")
    print(png.relative_to(ROOT))
    return browser.screenshot(png, height=REPLAY_HEIGHT, top=top)


def run_sweep(folder: Path) -> Path:
    """Run the bundled quick sweep into *folder*; its report.html."""
    command = [str(Path(sys.executable).with_name("warehouse-ops")), "sweep", str(QUICK_SWEEP), "--out", str(folder)]
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return folder / "report.html"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--compare", type=Path, default=ROOT / "reports" / "demo", help="compare folder (make demo's)")
    ap.add_argument("--sweep", type=Path, help="sweep folder (default: run the quick sweep into a temporary one)")
    args = ap.parse_args(argv)
    found = find_browser()
    if found is None:
        raise SystemExit("no chromium/chromedriver found: apt-get install chromium chromium-driver")
    with tempfile.TemporaryDirectory() as tmp, Chromium(*found, width=WIDTH, height=TOP) as browser:
        shoot(browser, args.compare / "report.html", ROOT / "docs" / "compare-report.png")
        shoot_replay(browser, ROOT / "docs" / "compare-replay.png")
        sweep = args.sweep / "report.html" if args.sweep else run_sweep(Path(tmp) / "sweep")
        shoot(browser, sweep, ROOT / "docs" / "sweep-report.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
