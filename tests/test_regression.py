"""Every scene's short coarse CPU history equals the stored one to the bit (tests/regression/cases.py).

A change that alters a stored history must say why in its commit and rewrite the files with
``python tests/regression/cases.py [CASE ...]``.
"""

from __future__ import annotations

import csv
import io
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "regression"))

import cases  # noqa: E402


def _first_difference(expected: str, got: str) -> str:
    """The first row and column where two histories differ, with both values in decimal."""
    a = list(csv.DictReader(io.StringIO(expected)))
    b = list(csv.DictReader(io.StringIO(got)))
    if list(a[0]) != list(b[0]):
        return f"columns differ: stored {list(a[0])}, now {list(b[0])}"
    for ra, rb in zip(a, b, strict=False):
        for k in ra:
            if ra[k] != rb[k]:
                if k == "state_sha256":
                    return f"step {ra['step']}: the committed state's digest differs"
                va, vb = float.fromhex(ra[k]), float.fromhex(rb[k])
                rel = abs(va - vb) / max(abs(va), 1e-300)
                return f"step {ra['step']}, {k}: stored {va!r}, now {vb!r} (relative {rel:.2e})"
    return f"{len(a)} stored rows, {len(b)} now"


@pytest.mark.parametrize("name", list(cases.CASES))
def test_history_is_bitwise_the_stored_one(name, tmp_path):
    expected = cases.stored(name).read_text()
    got = cases.history(name, tmp_path)
    assert got == expected, f"{name}: {_first_difference(expected, got)}"
