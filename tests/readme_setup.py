"""Check that the README's set-up alone (``pip install .``, no extra) gives working ``pvcosim
run`` (EnergyPlus houses too), ``report``, ``cases`` and the dashboard (issue 15, item 1:
``report`` and ``cases`` crashed with ModuleNotFoundError: matplotlib unless the test extra
was installed).

``.ci/run`` runs this with the venv's Python right after that install and before it adds the
test extra, so the environment is a newcomer's; it refuses to run where pytest is importable
(that environment has more than the README gives). Exit status 0: every command worked.
"""

from __future__ import annotations

import importlib.util
import shutil
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE1 = ROOT / "deploy" / "scenarios" / "case1.toml"


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main() -> int:
    if importlib.util.find_spec("pytest") is not None:
        print("readme_setup: pytest is installed here: not a README-only environment")
        return 2
    exe = str(Path(sys.executable).with_name("pvcosim"))
    router = f"tcp/127.0.0.1:{free_port()}"
    short = ["--houses", "3", "--minutes", "30", "--warmup", "0", "--set",
             "houses.prewarm_days=0", "--router", router, "--quiet"]  # fmt: skip
    work = Path(tempfile.mkdtemp(prefix="pvcosim-readme-"))
    try:
        out = work / "out" / "case1"
        steps = [
            ("run", [exe, "run", str(CASE1), "--out", str(out), *short]),
            ("report", [exe, "report", str(out)]),
            # EnergyPlus houses from the installed package (its dwelling's source file too)
            ("energyplus", [exe, "run", str(CASE1.with_name("case3.toml")), "--set",
                            "houses.model=energyplus", "--out", str(work / "out" / "ep"),
                            *short]),
            # the OpenDSS engine and the shipped IEEE 123-node feeder, from the installed package
            ("opendss", [exe, "run", str(CASE1.with_name("ieee123.toml")), "--out",
                         str(work / "out" / "ieee123"), *short]),
            ("cases", [exe, "cases", "--cases", "case1,case2", "--out", str(work / "cases"),
                       "--jobs", "1", *short]),
            # the README's Python example, in a Python started in the checkout
            ("python api", [sys.executable, "-c", "import pvcosim; r = pvcosim.run("
                            f"{str(CASE1)!r}, houses=3, minutes=20, warmup=0, router="
                            f"{router!r}, overrides={{'houses.prewarm_days': 0}}); "
                            "assert len(r.system) == 20, r.system"]),
            ("dashboard", [exe, "monitor", "--web", "127.0.0.1:0", "--results", str(out),
                           "--seconds", "3"]),
        ]  # fmt: skip
        for what, cmd in steps:
            # from the checkout, as the README's user: its source folder pvcosim/ must not
            # shadow the installed package (a `python -m` child of `cases` once imported it)
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=600)
            if proc.returncode != 0:
                print(f"readme_setup: {what} failed (exit {proc.returncode}):\n{proc.stderr}"
                      f"{proc.stdout[-3000:]}")  # fmt: skip
                return 1
            if what == "dashboard" and "dashboard of" not in proc.stderr:
                print(f"readme_setup: the dashboard did not serve:\n{proc.stderr}")
                return 1
        made = [out / "figures" / "fig08_voltage.png", work / "cases" / "comparison.md"]
        missing = [str(p) for p in made if not p.exists()]
        if missing or not any((work / "cases" / "figures").glob("*.png")):
            print(f"readme_setup: missing {missing or 'the cases figures'}")
            return 1
        print("readme_setup: run, report, cases and the dashboard work after `pip install .`")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
