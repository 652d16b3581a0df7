"""The ``Examples`` sections of the package's docstrings run as written (doctest).

Every module of the package whose source holds an example (``>>>``) is imported and its
examples run; an example whose output drifts from the code fails here.
"""

from __future__ import annotations

import doctest
import importlib
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]


def _modules_with_examples() -> list[str]:
    out = []
    for path in sorted((ROOT / "pvcosim").rglob("*.py")):
        if ">>> " in path.read_text():
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out.append(".".join(parts))
    return out


EXAMPLES = _modules_with_examples()


def test_examples_are_found():
    assert "pvcosim.resources" in EXAMPLES


@pytest.mark.parametrize("name", EXAMPLES)
def test_examples_run(name):
    module = importlib.import_module(name)
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    tests = [t for t in finder.find(module, name, extraglobs={"np": np}) if t.examples]
    assert tests, f"{name} has '>>> ' but no example doctest can find"
    with np.printoptions(legacy="1.25"):
        for t in tests:
            runner.run(t)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} example(s) of {name} failed (output above)"
