"""pvcosim.weather.cache: the weather a run builds is kept and read back, the same bytes."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pvcosim.weather.series import _ARRAYS, _GROUND, _SUN
from pvcosim.weather.sources import load_weather

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "data"


def same(a, b) -> None:
    for name in _ARRAYS + _SUN + _GROUND:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes(), name  # the same bytes
    for name in ("source", "latitude", "longitude", "date", "n_filled", "tz"):
        assert getattr(a, name) == getattr(b, name), name


@pytest.fixture
def kept(tmp_path, monkeypatch):
    monkeypatch.setenv("PVCOSIM_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache" / "weather"


def built(spec, seed, minutes, monkeypatch):
    monkeypatch.setenv("PVCOSIM_CACHE", "off")
    try:
        return load_weather(dict(spec), seed, minutes)
    finally:
        monkeypatch.undo()


SPECS = {
    "synthetic": {"source": "synthetic", "date": "2019-07-15"},
    "epw": {"source": "epw", "date": "01-10"},  # the shipped Tucson typical year
}


@pytest.mark.parametrize("name", sorted(SPECS))
def test_a_kept_weather_is_the_built_one(name, kept, monkeypatch):
    spec = SPECS[name]
    first = load_weather(dict(spec), 2019, 1500)
    assert len(list(kept.glob("*.npz"))) == 1
    again = load_weather(dict(spec), 2019, 1500)
    same(first, again)
    monkeypatch.setenv("PVCOSIM_CACHE", "off")
    same(load_weather(dict(spec), 2019, 1500), again)


def test_every_input_has_its_own_entry(kept):
    spec = SPECS["synthetic"]
    load_weather(dict(spec), 2019, 1440)
    load_weather(dict(spec), 7, 1440)  # another seed: other clouds
    load_weather(dict(spec), 2019, 1450)
    load_weather({**spec, "date": "2019-07-16"}, 2019, 1440)
    load_weather({**spec, "cloud": {"enabled": False}}, 2019, 1440)
    assert len(list(kept.glob("*.npz"))) == 5
    a, b = load_weather(dict(spec), 2019, 1440), load_weather(dict(spec), 7, 1440)
    assert not np.array_equal(a.ghi_w_m2, b.ghi_w_m2)


def test_a_changed_file_is_read_again(kept, tmp_path):
    src = DATA / "UAT_Tucson_MIDC_1min_20181018.txt"  # a measured day (tests/data/README.md)
    path = tmp_path / "day.txt"
    path.write_bytes(src.read_bytes())
    spec = {"source": "midc", "path": str(path)}
    first = load_weather(dict(spec), 1, 60)
    path.write_bytes(src.read_bytes() + b"\n")  # the same values, other bytes: a new entry
    load_weather(dict(spec), 1, 60)
    assert len(list(kept.glob("*.npz"))) == 2
    same(first, load_weather(dict(spec), 1, 60))


def test_an_unreadable_entry_is_built_again(kept, monkeypatch):
    spec = SPECS["synthetic"]
    first = load_weather(dict(spec), 2019, 1440)
    (entry,) = kept.glob("*.npz")
    entry.write_bytes(b"not an npz")
    same(first, load_weather(dict(spec), 2019, 1440))
    same(first, load_weather(dict(spec), 2019, 1440))  # and kept whole again


def test_an_unwritable_folder_only_means_no_cache(tmp_path, monkeypatch):
    blocked = tmp_path / "file"
    blocked.write_text("a file where the folder would be")
    monkeypatch.setenv("PVCOSIM_CACHE", str(blocked))
    w = load_weather(dict(SPECS["synthetic"]), 2019, 1440)
    same(w, built(SPECS["synthetic"], 2019, 1440, monkeypatch))


def test_a_kept_weather_is_read_without_pvlib(kept):
    """What the cache saves: the second process imports neither pvlib nor pandas."""
    code = ("import sys; from pvcosim.weather.sources import load_weather; "
            "load_weather({'source': 'synthetic', 'date': '2019-07-15'}, 2019, 1440); "
            "print(sorted(m for m in ('pvlib', 'pandas') if m in sys.modules))")  # fmt: skip
    env = {**os.environ}
    runs = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env, timeout=120) for _ in range(2)]  # fmt: skip
    assert [r.returncode for r in runs] == [0, 0], runs[0].stderr + runs[1].stderr
    assert runs[0].stdout.strip() == "['pandas', 'pvlib']"
    assert runs[1].stdout.strip() == "[]"


def test_the_key_covers_every_pvcosim_module_the_weather_code_imports():
    """An entry is of the code that built it: every pvcosim module imported anywhere in
    pvcosim/weather/ (and, in turn, by those) is hashed into the key."""
    import ast

    from pvcosim.weather import cache

    covered = {p.resolve() for p in cache.code_files()}
    todo, seen = [p for p in covered], set()
    while todo:
        path = todo.pop()
        if path in seen:
            continue
        seen.add(path)
        for node in ast.walk(ast.parse(path.read_text())):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            for name in names:
                if not name.startswith("pvcosim."):
                    continue
                rel = Path(*name.split(".")[1:])
                for cand in (ROOT / "pvcosim" / rel.with_suffix(".py"),
                             ROOT / "pvcosim" / rel / "__init__.py"):  # fmt: skip
                    if cand.exists() and cand.name != "__init__.py":
                        assert cand.resolve() in covered, f"{path.name} imports {name}"
                        todo.append(cand.resolve())
