"""Make docs/dashboard_case3.png: the dashboard of a full-day, 100-house Case 3 run.

Starts the dashboard on the run's monitor credentials (``python -m pvcosim.web --credentials
OUT/monitor.json --wait``, as ``pvcosim monitor --web`` does), runs ``pvcosim run
deploy/scenarios/case3.toml --out OUT``, and once the run has ended and the page shows its
metrics takes a screenshot of it in a headless Chromium (the system's, Debian's ``chromium``
package, driven by playwright; nothing is downloaded). With ``--results`` it serves a finished
run's folder instead (no step times there)::

    python docs/examples/dashboard_screenshot.py                  # run, serve, screenshot
    python docs/examples/dashboard_screenshot.py --results out/dashboard-case3

Needs the test extra (``pip install -e '.[test]'``, for playwright) and ``chromium``.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASE3 = ROOT / "deploy" / "scenarios" / "case3.toml"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--results", default=None, help="a finished run's folder (default: run one)")
    p.add_argument(
        "--out",
        default=str(ROOT / "out" / "dashboard-case3"),
        help="where the run goes (default out/dashboard-case3)",
    )
    p.add_argument("--router", default="tcp/127.0.0.1:7447", help="as for pvcosim run")
    p.add_argument("--png", default=str(ROOT / "docs" / "dashboard_case3.png"))
    p.add_argument("--width", type=int, default=1500, help="page width [px]")
    p.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    args = p.parse_args(argv)

    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "web.out"
        if args.results:  # a finished run's folder
            source = ["--results", str(args.results)]
        else:  # attached to the run from its start, as `pvcosim monitor --web` is
            results = Path(args.out)
            results.mkdir(parents=True, exist_ok=True)
            source = ["--credentials", str(results / "monitor.json"), "--wait"]
        with open(out, "wb") as o:
            web = subprocess.Popen(
                [sys.executable, "-P", "-m", "pvcosim.web", *source, "--web", "127.0.0.1:0"],
                stdout=o,
                start_new_session=True,
            )
        try:
            url = _ready(out, web)
            if not args.results:
                cmd = [
                    sys.executable,
                    "-P",
                    "-m",
                    "pvcosim",
                    "run",
                    str(CASE3),
                    "--out",
                    str(results),
                    "--quiet",
                    "--router",
                    args.router,
                ]
                print("running:", " ".join(cmd[2:]), flush=True)
                subprocess.run(cmd, check=True)
            _screenshot(url, Path(args.png), args.chromium, args.width)
        finally:
            os.killpg(web.pid, signal.SIGTERM)
            web.wait(10)
    print(f"wrote {args.png}")
    return 0


def _ready(out: Path, proc: subprocess.Popen, timeout_s: float = 60) -> str:
    """The page's URL, once the dashboard says it serves."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if m := re.search(r"dashboard: (http://\S+)", out.read_text()):
            return m.group(1)
        if proc.poll() is not None:
            raise SystemExit(f"the dashboard stopped ({proc.returncode})")
        time.sleep(0.1)
    raise SystemExit("the dashboard did not start")


def _screenshot(url: str, png: Path, chromium: str, width: int) -> None:
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=chromium, headless=True)
        try:
            page = browser.new_page(viewport={"width": width, "height": 1000})
            page.goto(url)
            page.wait_for_function(
                "() => { const d = window.Bokeh && Bokeh.documents[0];"
                " const m = d && d.get_model_by_name('metrics');"
                " return m && m.text.includes('(metrics.json)'); }",
                timeout=60_000,
            )
            page.wait_for_timeout(1500)  # the plots draw after their data arrived
            png.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(png), full_page=True)
        finally:
            browser.close()


if __name__ == "__main__":
    sys.exit(main())
