"""docs/JOBS.md, the reference of every job key, written from the dataclasses' field documentation.

python -m warp_sph.job.docs            # rewrite docs/JOBS.md
python -m warp_sph.job.docs --check    # exit 1 if docs/JOBS.md is not up to date
"""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

from warp_sph.job.schema import Job

PATH = Path(__file__).resolve().parents[2] / "docs" / "JOBS.md"

INTRO = """# Job files

A forging job is a TOML file: the billet, its material, the dies, symmetry planes, solver settings, monitors and
outputs. `warp-sph run JOB.toml` runs it (history.csv, ParaView frames, checkpoints, summary.json, as the scene
scripts do); `warp-sph check JOB.toml` validates it and estimates the run without running it: particle count,
device memory, first time step, estimated steps and run time on the chosen device (from a timed probe of a few
steps). Every key below is checked before any work: an unknown key is refused with its path and the closest valid
key, a value of the wrong type or out of range with what is allowed. The output folder is created only when the run
starts.

    warp-sph check scenes/box_upsetting.toml --dx 5e-3
    warp-sph run scenes/box_upsetting.toml --dx 5e-3 --out results/box_upsetting
    warp-sph run scenes/plate_forging.toml --dx 8e-3 --time-scale 100 --set 'dies.*.contact=kinematic'

Command-line options replace the file's values: `--dx`, `--device`, `--time-scale`, `--mass-scaling`,
`--cfl-floor`, `--reference-interval`, `--reorder-every`, `--neighbour-lanes` (the `[solver]` keys), `--frames`,
`--frame-every`, `--history-every`, `--checkpoint-minutes`, `--checkpoint-steps` (the `[output]` keys), and
`--set KEY=VALUE` any key (a dotted path; an array of tables by an entry's `name`, its index or `*` for every
entry; the value in TOML syntax, a bare word taken as a string), e.g. `--set dies.top.mu=0.2`,
`--set 'dies.*.friction=tresca'`, `--set 'prescribed=[{name = "face", region_max = [inf, inf, 0.0]}]'`. Then
`--out DIR` (default `results/NAME`), `--end-time T` (the process time to stop at, at most the job's end when a
stroke sets it), `--resume [DIR]` (continue from the last checkpoint: the same history as an uninterrupted run;
a changed solution-deciding key is refused), `--overwrite` (replace an earlier run), `--quiet`.

The Python API is the same dataclasses (`warp_sph.Job`, `warp_sph.job.Billet`, `Die`, `Motion`, ...):

```python
import warp_sph as ws
from warp_sph.job import Billet, Die, Job, Motion, Solver

job = Job(
    name="upset",
    symmetry=["x", "y"],
    billet=Billet(shape="cylinder", radius=0.02, height=0.03),
    dies=[
        Die(name="bottom", point=(0, 0, 0), normal=(0, 0, 1), friction="tresca", m=0.3),
        Die(name="top", point=(0, 0, 0.03), normal=(0, 0, -1), friction="tresca", m=0.3,
            motion=Motion(speed=0.05, direction=(0, 0, -1), stroke=0.01, smooth_start=0.05)),
    ],
    solver=Solver(dx=4e-3, time_scale=200),
)
history = job.run(out="results/upset")                 # history.csv, frames, checkpoints, summary.json
history = job.run(out="results/upset", resume=True)    # continue it after an interruption
job = Job.from_toml("scenes/box_upsetting.toml")       # or read a file; job.check() estimates the run
```

A script can add its own history columns with `warp_sph.job.run(job, out, extra=f, extra_columns=[...])`, where
`f(sim)` returns a dict of values: the scene scripts in `scenes/` do this for their case-specific measures.

## Conventions

* Units are SI: m, s, kg, Pa, m/s, J; ratios are `-`. Speeds and times are those of the real process:
  `solver.time_scale` multiplies every speed and divides every time (the same stroke).
* Symmetry planes are x = 0, y = 0, z = 0: the model is the part on their positive side. A cylinder or ring lies on
  the z axis (symmetry x and y: a quarter; y alone: a half); a box or STL billet must start on each plane. Every die
  must be symmetric about each plane (a flat die's normal and a die's motion parallel to the plane; an STL die its
  own mirror image, checked at its face centres), else the job is refused, naming the die and the plane.
* Forces, volumes and energies in history.csv are of the full part (the model's times its mirror images):
  `force_DIE_N` is the force of the part on the die along the die's force axis (positive pressing),
  `reaction_SET_N` the force on a prescribed set along its motion, `stroke_m` the first moving die's travel (or
  the first moving set's), `fill_CAVITY` and `flash_CAVITY_m3` the cavity monitors, then the energy ledger
  (`kinetic_energy_J`, `internal_energy_J` the stored elastic energy, `plastic_work_J`, `external_work_J`,
  `contact_dissipation_J`, `numerical_dissipation_J`, `energy_balance_error` a fraction of the work put in,
  `ke_over_ie` kinetic over internal energy: keep it small in a quasi-static forging).
* Contact: a `ghost` die puts mirror images of the particles across its face (full kernel support, bonded); the
  billet lattice then lies dx/2 inside the faces (a cell-centred lattice). A `kinematic` die keeps particle centres
  dx/2 from its face: the billet gets a particle layer on its end faces (`billet.face_layers = "auto"`) and a flat
  kinematic die given at the billet's face is put dx/2 beyond it; an STL kinematic die must clear the particles by
  dx/2 (checked), except the one the billet rests on (`billet.rest_on`), which is placed for it.

## The scenes as jobs

{scenes}

What these cases need beyond an ordinary forging job is in small keys of the format: the necking bar's radius
imperfection (`billet.taper_ratio`, `taper_length`), its graded lattice near the mid-plane (`billet.grading_*`),
its grip (`billet.grip_layers` and a `[[prescribed]]` set over the grip region); the Taylor bar's impact
(`billet.velocity`, `billet.section`, `end_time`); the hub billet on the bottom die's floor (`billet.rest_on`).
The scripts' options (e.g. `--face fixed` of the Taylor bar, `--midplane-refinement` of the necking bar) are
`--set`s of these keys, and `tests/regression/cases.py` builds every regression history from the job files with
such overrides, to the bit of the scene scripts they replace.

## Keys
"""


SCENES = [
    ("necking_bar", "necking of a tapered bar pulled by a grip (paper §3.1)",
     "neck radius (layer and stretch estimates), force against displacement, r/r0 against the FE reference"),
    ("plate_forging", "upsetting of a disc between flat ghost dies (paper §3.2)",
     "force against stroke with the slab-method references, checkerboard index, bulge radii"),
    ("complex_die_forging", "a copper hub in closed STL dies, fill and flash of the cavity `hub` (paper §3.3)",
     "contact monitors (penetration, contacts, neighbours), section snapshots at 25-100% of the stroke"),
    ("taylor_bar", "Taylor impact on a ghost wall",
     "length and foot radius against the published values, PEEQ snapshots"),
    ("box_upsetting", "a box billet upset between two STL dies (mm files, Tresca friction)",
     "(no script: a plain job)"),
]  # fmt: skip


def _scenes() -> str:
    rows = ["| job file | case | what its script `scenes/NAME.py` adds in Python |", "|---|---|---|"]
    return "\n".join(rows + [f"| `scenes/{n}.toml` | {case} | {adds} |" for n, case, adds in SCENES])


def _fmt(v: object) -> str:
    if v is None:
        return "none"
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return "inf" if v == math.inf else ("-inf" if v == -math.inf else f"{v:g}")
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_fmt(x) for x in v) + "]"
    return str(v)


def _allowed(md: dict) -> str:
    if md.get("choices"):
        return ", ".join(f"`{c}`" for c in md["choices"])
    lo, hi = md.get("lo"), md.get("hi")
    if lo is None and hi is None:
        return ""
    left = "" if lo is None else ("(" if md.get("lo_open") else "[") + _fmt(lo)
    right = "" if hi is None else _fmt(hi) + (")" if md.get("hi_open") else "]")
    return f"{left or '(-inf'}, {right or 'inf)'}"


def _default(f: dataclasses.Field) -> str:
    if f.default is not dataclasses.MISSING:
        return _fmt(f.default)
    if f.default_factory is not dataclasses.MISSING:
        v = f.default_factory()
        return "" if dataclasses.is_dataclass(v) else _fmt(v)
    return ""


def _table(cls: type, title: str) -> list[str]:
    doc = (cls.__doc__ or "").strip().replace("\n    ", " ")
    lines = [f"### `{title}`", "", doc, "", "| key | unit | default | allowed | meaning |", "|---|---|---|---|---|"]
    subs = []
    for f in dataclasses.fields(cls):
        md = f.metadata
        if md["kind"] in ("table", "tables"):
            sub = f"{title}.{f.name}" if title != "top level" else f.name
            bracket = f"[[{sub}]]" if md["kind"] == "tables" else f"[{sub}]"
            lines.append(f"| `{f.name}` | | | table `{bracket}` | {md['doc']} |")
            subs.append((md["item"], bracket.strip("[]")))
            continue
        lines.append(f"| `{f.name}` | {md['unit'] or ''} | `{_default(f)}` | {_allowed(md)} | {md['doc']} |")
    lines.append("")
    for item, name in subs:
        lines += _table(item, name)
    return lines


def reference() -> str:
    """The text of docs/JOBS.md."""
    return INTRO.replace("{scenes}", _scenes()) + "\n" + "\n".join(_table(Job, "top level"))


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = reference()
    if "--check" in argv:
        ok = PATH.is_file() and PATH.read_text() == text
        if not ok:
            sys.stderr.write(f"{PATH} is not up to date: run python -m warp_sph.job.docs\n")
        return 0 if ok else 1
    PATH.write_text(text)
    print(PATH)
    return 0


if __name__ == "__main__":
    sys.exit(main())
