"""A run's weather, built once and kept: every later build of the same weather is a file read.

Building a run's weather (:func:`pvcosim.weather.sources.load_weather`) imports pvlib and
pandas (about 1.9 s of CPU on the 2-core machines here) and computes the clear sky and the
sun's position for every minute. A run does it in the launcher (its check before minute 0),
the orchestrator and every building pool, and a study does it again for every run. The
result is a pure function of the ``[weather]`` table, the seed, the number of minutes, the
files the table names and the code that builds it, so it is kept in a folder, keyed by a hash
of all of them, and read back instead of built again (a few milliseconds; the arrays are the
same bytes).

The folder is ``$PVCOSIM_CACHE`` if set (``off``: keep nothing), else
``$XDG_CACHE_HOME/pvcosim`` or ``~/.cache/pvcosim``. A folder that cannot be written, or an
entry that cannot be read, only means the weather is built as without a cache.
"""

from __future__ import annotations

import datetime as _dt
import functools
import hashlib
import json
import logging
import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from pvcosim.weather.series import _ARRAYS, _GROUND, _SUN, Weather

log = logging.getLogger(__name__)

#: Bump to drop every entry kept (a change of the entry's layout).
LAYOUT = 1
_HERE = Path(__file__).resolve().parent


def folder() -> Path | None:
    """Where entries are kept; None when keeping is off (``PVCOSIM_CACHE=off``)."""
    env = os.environ.get("PVCOSIM_CACHE")
    if env is not None:
        return None if env.strip().lower() in ("", "off", "0", "no") else Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "pvcosim"


#: The modules outside this package that the weather code imports (tests/test_weather_cache.py
#: checks that none is missing).
OTHER_MODULES = ("rand.py", "resources.py", "scenario_keys.py", "timebase.py", "userfiles.py")


def code_files() -> list[Path]:
    """The files of the code that builds a weather: this package's and :data:`OTHER_MODULES`."""
    return sorted(_HERE.glob("*.py")) + [_HERE.parent / name for name in OTHER_MODULES]


@functools.cache  # the code and the libraries do not change while a process runs
def _code_hash() -> str:
    """The weather code's own hash: an entry is of the code that built it."""
    h = hashlib.sha256()
    for path in code_files():
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


@functools.cache
def _versions() -> tuple[tuple[str, str], ...]:
    # here: importlib.metadata is slow to import and needed once, for a key
    from importlib.metadata import PackageNotFoundError, version

    out = {"numpy": np.__version__}
    for name in ("pvlib", "pandas"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "-"
    return tuple(sorted(out.items()))


def key(spec: dict[str, Any], seed: int, minutes: int, files: list[Path]) -> str:
    """The entry's name: a hash of everything the weather is built from.

    Parameters
    ----------
    spec : dict
        The ``[weather]`` table as given (with ``base_dir``).
    seed, minutes : int
        As for :func:`pvcosim.weather.sources.load_weather`.
    files : list of pathlib.Path
        The files the table has read (their contents count, not their names alone).
    """
    h = hashlib.sha256()
    head = {"layout": LAYOUT, "spec": spec, "seed": int(seed), "minutes": int(minutes),
            "code": _code_hash(), "versions": dict(_versions())}  # fmt: skip
    h.update(json.dumps(head, sort_keys=True, default=str).encode())
    for path in files:
        h.update(str(path).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:32]


def _tz_text(tz: Any) -> str | None:
    """The time zone as text: a zone name, or ``offset:<seconds east of UTC>`` of a fixed
    offset; None if neither (the entry is then not kept)."""
    if isinstance(tz, str):
        return tz
    if isinstance(tz, _dt.timezone):
        off = tz.utcoffset(None)
        return f"offset:{off.total_seconds():.0f}"
    return None


def _tz_of(text: str) -> Any:
    if text.startswith("offset:"):
        return _dt.timezone(_dt.timedelta(seconds=float(text[7:])))
    return text


def save(path: Path, weather: Weather) -> None:
    """Keep ``weather`` (a :class:`pvcosim.weather.series.Weather`) as ``path``, written whole
    or not at all."""
    tz = _tz_text(weather.tz)
    if tz is None:
        return
    meta = {"source": weather.source, "latitude": weather.latitude,
            "longitude": weather.longitude, "date": weather.date,
            "n_filled": int(weather.n_filled), "tz": tz}  # fmt: skip
    arrays = {name: getattr(weather, name) for name in _ARRAYS + _SUN + _GROUND}
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".weather-", suffix=".npz")
    try:
        with os.fdopen(fd, "wb") as f:
            np.savez(f, meta=np.array(json.dumps(meta)), **arrays)
        os.replace(tmp, path)  # another process may keep the same entry: either one wins
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def load(path: Path) -> Weather:
    """The :class:`pvcosim.weather.series.Weather` kept as ``path``."""
    with np.load(path, allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        arrays = {name: z[name] for name in _ARRAYS + _SUN + _GROUND}
    meta["tz"] = _tz_of(meta["tz"])
    return Weather(**arrays, **meta)


def cached(build: Callable[[], Any], spec: dict[str, Any], seed: int, minutes: int,
           files: list[Path]) -> Any:  # fmt: skip
    """``build()``, or what an earlier ``build()`` of the same inputs kept."""
    where = folder()
    if where is None:
        return build()
    try:
        path = where / "weather" / f"{key(spec, seed, minutes, files)}.npz"
    except OSError:  # a file that cannot be read: the build names it
        return build()
    if path.exists():
        try:
            weather = load(path)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            log.warning("weather cache %s unreadable (%s): built again", path, exc)
        else:
            if weather.n_filled:
                log.warning("%s: %d values filled by linear interpolation (kept from an "
                            "earlier read)", weather.source, weather.n_filled)  # fmt: skip
            return weather
    weather = build()
    try:
        save(path, weather)
    except OSError as exc:
        log.debug("weather cache %s not written: %s", path, exc)
    return weather
