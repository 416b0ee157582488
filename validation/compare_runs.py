"""Compare two runs of one job: their histories column by column and their last checkpoints field by field.

Usage:
    python validation/compare_runs.py results/plate_1rank results/plate_2ranks
    python validation/compare_runs.py A B --json compare.json --columns force_top_N stroke_m

Two runs that should agree (one rank against several, graph capture on and off, float64 against compact neighbour
records, one version of the code against another) are compared where both wrote: the history rows of the steps
they share, and the checkpoints' arrays of the same name. For each history column it reports the largest
difference relative to the column's largest magnitude over both runs; for each numeric checkpoint array whether it
is bitwise equal and, if not, the same relative difference (text arrays, the run's metadata, are only named where
they differ). A run folder is the ``--out`` of ``warp-sph run`` (``history.csv``, ``checkpoint.npz``).
"""

from __future__ import annotations

import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np


def read_history(path: Path) -> dict[str, np.ndarray]:
    """The columns of a history CSV by name (float arrays)."""
    with path.open(newline="") as f:
        rows = list(csv.reader(f))
    if len(rows) < 2:
        raise SystemExit(f"{path}: no history rows")
    header, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(header)}


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| over max(|a|, |b|) (0 for two zero arrays)."""
    scale = max(float(np.max(np.abs(a), initial=0.0)), float(np.max(np.abs(b), initial=0.0)))
    diff = float(np.max(np.abs(a - b), initial=0.0))
    return 0.0 if diff == 0.0 else diff / scale


def compare_histories(a: Path, b: Path, columns: list[str] | None = None) -> dict[str, object]:
    """Per column of both histories, over the steps both recorded: the largest relative difference."""
    ha, hb = read_history(a), read_history(b)
    steps = np.intersect1d(ha["step"], hb["step"])
    ia, ib = np.searchsorted(ha["step"], steps), np.searchsorted(hb["step"], steps)
    names = [c for c in ha if c in hb and c != "step"] if columns is None else columns
    missing = [c for c in names if c not in ha or c not in hb]
    if missing:
        raise SystemExit(f"columns {missing} are not in both histories; they share {sorted(set(ha) & set(hb))}")
    per = {c: relative_difference(ha[c][ia], hb[c][ib]) for c in names}
    return {"rows": int(len(steps)), "last_step": int(steps[-1]) if len(steps) else None,
            "bitwise": all(v == 0.0 for v in per.values()), "largest": max(per.values(), default=0.0),
            "columns": per}  # fmt: skip


def compare_checkpoints(a: Path, b: Path) -> dict[str, object]:
    """Per array of both checkpoints: bitwise equal, else the largest relative difference."""
    with np.load(a, allow_pickle=False) as za, np.load(b, allow_pickle=False) as zb:
        names = sorted(set(za.files) & set(zb.files))
        per: dict[str, float] = {}
        text: list[str] = []  # metadata (the run's options, wall time): reported, not counted
        for name in names:
            x, y = za[name], zb[name]
            if x.dtype.kind not in "fiub" or y.dtype.kind not in "fiub":
                if not np.array_equal(x, y):
                    text.append(name)
            elif x.shape != y.shape:
                per[name] = float("inf")
            elif not np.array_equal(x, y):
                per[name] = relative_difference(x.astype(float), y.astype(float))
            else:
                per[name] = 0.0
        only = sorted(set(za.files) ^ set(zb.files))
    return {"arrays": len(per), "bitwise": all(v == 0.0 for v in per.values()), "only_in_one": only,
            "largest": max(per.values(), default=0.0), "differing": {k: v for k, v in per.items() if v},
            "metadata_differing": text}  # fmt: skip


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_a", type=Path, help="a run folder (history.csv, checkpoint.npz)")
    ap.add_argument("run_b", type=Path, help="the run folder to compare with")
    ap.add_argument("--columns", nargs="+", default=None, help="only these history columns (default: all shared)")
    ap.add_argument("--json", type=Path, default=None, help="also write the comparison to this JSON file")
    args = ap.parse_args(argv)
    out: dict[str, object] = {"a": str(args.run_a), "b": str(args.run_b)}
    for name, fn, compare in (("history", "history.csv", compare_histories),
                              ("checkpoint", "checkpoint.npz", compare_checkpoints)):  # fmt: skip
        pa, pb = args.run_a / fn, args.run_b / fn
        if pa.is_file() and pb.is_file():
            out[name] = compare(pa, pb, args.columns) if name == "history" else compare(pa, pb)
        else:
            print(f"{name}: not in both runs ({pa}, {pb})", file=sys.stderr)
    if "history" in out:
        h = out["history"]
        worst = max(h["columns"].items(), key=lambda kv: kv[1], default=("-", 0.0))
        text = "bitwise equal" if h["bitwise"] else f"largest relative difference {worst[1]:.3e} ({worst[0]})"
        print(f"history: {h['rows']} shared rows to step {h['last_step']}; {text}")
    if "checkpoint" in out:
        c = out["checkpoint"]
        text = "bitwise equal" if c["bitwise"] else f"largest relative difference {c['largest']:.3e}"
        only = f"; only in one: {c['only_in_one']}" if c["only_in_one"] else ""
        meta = f"; metadata differing: {c['metadata_differing']}" if c["metadata_differing"] else ""
        print(f"checkpoint: {c['arrays']} shared numeric arrays, {text}{only}{meta}")
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
