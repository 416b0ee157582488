"""The ``warp-sph`` command: ``info``, ``run JOB.toml|SCENE.py [options]``, ``check JOB.toml``, ``render OUT ...``."""

from __future__ import annotations

import argparse
import runpy
import sys
from pathlib import Path


def _info() -> int:
    import numpy
    import warp as wp

    wp.config.quiet = True
    wp.init()
    import warp_sph

    print(f"warp-sph {warp_sph.__version__}")
    print(f"warp {wp.__version__}, numpy {numpy.__version__}, python {sys.version.split()[0]}")
    for d in wp.get_devices():
        mem = f", {d.total_memory / 2**30:.1f} GiB" if d.is_cuda else ""
        print(f"device {d.alias}: {d.name}{mem}")
    return 0


def _run(script: str, rest: list[str]) -> int:
    if script.endswith(".toml"):  # a job file (docs/JOBS.md)
        from warp_sph.job import run_main

        return run_main([script, *rest])
    path = Path(script)
    if not path.is_file():
        sys.stderr.write(f"error: scene script '{script}' not found: give the path of a file in scenes/.\n")
        return 2
    sys.argv = [str(path), *rest]
    try:
        runpy.run_path(str(path), run_name="__main__")
    except SystemExit as exc:
        return int(exc.code or 0)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``warp-sph`` command."""
    p = argparse.ArgumentParser(prog="warp-sph", description="Updated Lagrangian upwind SPH for metal forming.")
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("info", help="Warp version and the devices found")
    r = sub.add_parser(
        "run", add_help=False, help="run a job file (JOB.toml, docs/JOBS.md) or a scene script; options follow it"
    )
    r.add_argument("script", help="a job file, e.g. scenes/plate_forging.toml, or a scene script")
    c = sub.add_parser(
        "check", add_help=False, help="validate a job file and estimate its run (particles, memory, steps, time)"
    )
    c.add_argument("job", help="a job file, e.g. scenes/plate_forging.toml")
    rd = sub.add_parser("render", help="offscreen PNG snapshot of a run's frame")
    rd.add_argument("run_dir", help="the --out folder of a scene run")
    rd.add_argument("--field", default="peeq", help="pressure, von_mises, peeq, J, displacement, velocity, neighbours")
    rd.add_argument("--time", type=float, default=None, help="process time [s]; the nearest frame (default: last)")
    rd.add_argument("--mirror", default="", help="axes to mirror across, e.g. xy for a quarter model")
    rd.add_argument("--section", default="", choices=["", "x", "y", "z"],
                    help="draw only the particle layer next to the plane normal to this axis (the inside)")  # fmt: skip
    rd.add_argument("--view", default="iso", choices=["iso", "xy", "xz", "yz"], help="camera direction")
    rd.add_argument("--cmap", default="viridis", help="matplotlib colour map, e.g. viridis, coolwarm, turbo")
    rd.add_argument("--window", type=int, nargs=2, default=(900, 700), metavar=("W", "H"), help="image size [px]")
    rd.add_argument("--no-dies", action="store_true", help="do not draw the dies")
    rd.add_argument("--png", default=None, help="output PNG path")
    args, rest = p.parse_known_args(argv)
    if args.command == "info":
        return _info()
    if args.command == "check":
        from warp_sph.job import check_main

        return check_main([args.job, *rest])
    if args.command == "render":
        from warp_sph.errors import InputError
        from warp_sph.render import render

        try:
            out = render(args.run_dir, args.field, args.time, args.png, args.mirror, cmap=args.cmap,
                         window=tuple(args.window), view=args.view, dies=not args.no_dies,
                         section=args.section)  # fmt: skip
        except InputError as exc:
            sys.stderr.write(f"error: {exc}\n")
            return 2
        print(out)
        return 0
    return _run(args.script, rest)


if __name__ == "__main__":
    sys.exit(main())
