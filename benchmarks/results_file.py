"""The one way a benchmark writes its figures: ``benchmarks/results/<name>.json`` with the
machine and the date beside them."""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results"


def machine() -> dict[str, Any]:
    return {"python": platform.python_version(), "cpus": os.cpu_count()}


def write_result(name: str, body: dict[str, Any]) -> Path:
    """Write ``{"machine", "date", **body}`` to ``results/<name>.json``; returns the path."""
    path = RESULTS / f"{name}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    doc = {"machine": machine(), "date": time.strftime("%Y-%m-%d"), **body}
    path.write_text(json.dumps(doc, indent=2) + "\n")
    print(f"wrote {path}")
    return path
