"""Build the house FMU (FMI 2.0 Co-Simulation, modelIdentifier ``house``) from its C source.

``build_house_fmu()`` compiles ``fmus/house/house.c`` with the system C compiler into
``binaries/linux64/house.so``, zips it with ``modelDescription.xml`` and ``sources/`` and keeps the
result in the cache ``$PVCOSIM_CACHE/fmus/house-<hash>.fmu`` (default cache ``~/.cache/pvcosim``),
where ``<hash>`` is the first 12 hex digits of the SHA-256 of the sources. A cached FMU is reused;
concurrent builders each build in their own temporary directory and publish with ``os.replace``,
so a reader never sees a half-written file.

``build_stepper()`` compiles ``fmus/stepper/step_all.c`` (one C loop calling the FMI entry
points of many instances, see that file) into ``$PVCOSIM_CACHE/fmus/step_all-<hash>.so`` the
same way.

The sources are data of the checkout's (or the installed package's) ``fmus/`` folder
(:func:`pvcosim.resources.data_dir`). Run ``python -m pvcosim.houses.build [--force]`` to
build both and print the paths.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import pathlib
import subprocess
import sys
import tempfile
import zipfile

from pvcosim.resources import data_dir

SOURCE_DIR = data_dir("fmus") / "house"
MODEL_IDENTIFIER = "house"
SOURCE_FILES = ("house.c",)
STEPPER_SOURCE = data_dir("fmus") / "stepper" / "step_all.c"
CFLAGS = ("-std=c99", "-O2", "-fPIC", "-shared", "-fvisibility=hidden")


class FmuBuildError(RuntimeError):
    """The C compiler failed; the message names the command and its stderr."""


def cache_dir() -> pathlib.Path:
    """``$PVCOSIM_CACHE/fmus`` (default ``~/.cache/pvcosim/fmus``)."""
    root = os.environ.get("PVCOSIM_CACHE") or str(pathlib.Path.home() / ".cache" / "pvcosim")
    return pathlib.Path(root).expanduser() / "fmus"


def fmpy_include_dir() -> pathlib.Path:
    """fmpy's folder with the FMI 2.0 headers (``fmpy/c-code``), found without importing fmpy."""
    import importlib.util

    spec = importlib.util.find_spec("fmpy")
    if spec is None or spec.origin is None:
        raise FmuBuildError("fmpy is not installed: it provides the FMI 2.0 headers (c-code/)")
    inc = pathlib.Path(spec.origin).parent / "c-code"
    if not (inc / "fmi2Functions.h").is_file():
        raise FmuBuildError(f"FMI 2.0 headers not found in {inc}")
    return inc


def _hash(paths: list[pathlib.Path]) -> str:
    """First 12 hex digits of the SHA-256 over the files' names and bytes and the flags."""
    h = hashlib.sha256()
    for path in paths:
        h.update(path.name.encode() + b"\0")
        h.update(path.read_bytes())
        h.update(b"\0")
    h.update(" ".join(CFLAGS).encode())
    return h.hexdigest()[:12]


def source_hash() -> str:
    """Hash of the house FMU's sources, model description and flags (names the cached FMU)."""
    return _hash([SOURCE_DIR / name for name in (*SOURCE_FILES, "modelDescription.xml")])


def _compile(sources: list[pathlib.Path], out: pathlib.Path, what: str) -> pathlib.Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    cc = os.environ.get("CC", "cc")
    cmd = [
        cc,
        *CFLAGS,
        "-I",
        str(fmpy_include_dir()),
        "-o",
        str(out),
        *(str(f) for f in sources),
        "-lm",
    ]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    except FileNotFoundError:
        where = "the CC environment variable" if "CC" in os.environ else "the default"
        raise FmuBuildError(
            f"no C compiler {cc!r} ({where}): pvcosim compiles the house FMU from fmus/ at "
            "first use; install one (Debian/Ubuntu: apt-get install gcc) or set CC to a C "
            "compiler"
        ) from None
    if proc.returncode != 0:
        raise FmuBuildError(
            f"compiling {what} failed (exit {proc.returncode})\n"
            f"command: {' '.join(cmd)}\nstderr:\n{proc.stderr}"
        )
    return out


def _cached(name: str, force: bool, make) -> pathlib.Path:
    """``cache_dir() / name``, made by ``make(tmp_dir) -> path`` in a temporary folder of the
    cache and published with an atomic rename unless it exists (or ``force``)."""
    dest_dir = cache_dir()
    dest = dest_dir / name
    if dest.is_file() and not force:
        return dest
    dest_dir.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=f".build-{name}-", dir=dest_dir) as tmpname:
        os.replace(make(pathlib.Path(tmpname)), dest)  # atomic within the cache directory
    return dest


def build_house_fmu(force: bool = False) -> pathlib.Path:
    """Build (or reuse from the cache) the house FMU and return the path of the ``.fmu``.

    Parameters
    ----------
    force : bool
        Rebuild even if the cached FMU for the current sources exists.
    """

    def make(tmp: pathlib.Path) -> pathlib.Path:
        so = _compile(
            [SOURCE_DIR / f for f in SOURCE_FILES],
            tmp / "binaries" / "linux64" / f"{MODEL_IDENTIFIER}.so",
            "the house FMU",
        )
        part = tmp / "house.fmu.part"
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.write(SOURCE_DIR / "modelDescription.xml", "modelDescription.xml")
            z.write(so, f"binaries/linux64/{so.name}")
            for name in SOURCE_FILES:
                z.write(SOURCE_DIR / name, f"sources/{name}")
        return part

    return _cached(f"{MODEL_IDENTIFIER}-{source_hash()}.fmu", force, make)


def build_stepper(force: bool = False) -> pathlib.Path:
    """Build (or reuse from the cache) the C stepping loop and return the ``.so`` path."""

    def make(tmp: pathlib.Path) -> pathlib.Path:
        return _compile([STEPPER_SOURCE], tmp / "step_all.so", "the stepper")

    return _cached(f"step_all-{_hash([STEPPER_SOURCE])}.so", force, make)


def main(argv: list[str] | None = None) -> int:
    """``python -m pvcosim.houses.build``: build the house FMU and the stepper, print the paths."""
    ap = argparse.ArgumentParser(prog="python -m pvcosim.houses.build", description=__doc__)
    ap.add_argument("--force", action="store_true", help="rebuild even if cached")
    args = ap.parse_args(argv)
    try:
        paths = [build_house_fmu(force=args.force), build_stepper(force=args.force)]
    except FmuBuildError as exc:
        print(exc, file=sys.stderr)
        return 1
    print("\n".join(str(p) for p in paths))
    return 0


if __name__ == "__main__":
    sys.exit(main())
