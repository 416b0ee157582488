"""What the command line prints: an argument parser that takes negative numbers as values, and quiet Warp and VTK.

Warp prints a banner when it starts, one "Module ... load" line per kernel module and, on a machine without an
NVIDIA driver, a CUDA warning; VTK's offscreen window prints "bad X server connection" on a machine without a
display. None of it is something a user of the command line can act on: :func:`init_warp` and :func:`quiet_vtk`
keep it off stderr and stdout unless ``verbose`` is asked for (``--verbose``).
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import tempfile

# a negative number in any form float() reads: -1, -0.5, -.5, -1e-3, -1.5E+06, -inf, -nan
_NEGATIVE_NUMBER = re.compile(r"^-(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$|^-(inf|infinity|nan)$", re.IGNORECASE)

# what Warp's native library writes to stderr at start-up on a machine without the NVIDIA driver
_CUDA_DRIVER_WARNING = re.compile(r"^Warp CUDA warning: Could not find or load the NVIDIA CUDA driver")


class ArgumentParser(argparse.ArgumentParser):
    """An ``argparse.ArgumentParser`` that reads ``-1e-3`` as a value, not as an option.

    argparse takes an argument that starts with ``-`` for an option unless it looks like a negative number, and
    its test (before Python 3.14) knows ``-1`` and ``-0.5`` but not ``-1e-3`` or ``-inf``: ``--dx -1e-3`` then
    fails with "expected one argument" instead of reaching the option's own check. Sub-parsers made with
    ``add_subparsers`` are of this class too.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER


def init_warp(verbose: bool = False) -> None:
    """Start Warp, quietly unless ``verbose``: no banner, no "Module ... load" lines, no CUDA-driver warning.

    Call it before anything else touches Warp (a later ``wp.init()`` does nothing). Without ``verbose``, Warp's
    log level is set to warnings for the whole process (``wp.config.log_level = wp.LOG_WARNING``; its
    information lines, the banner and the module loads, are not printed) and the native library's start-up
    output to stderr is captured: the CUDA-driver warning of a CPU-only machine is dropped, anything else is
    written on.

    Args:
        verbose: Let Warp print what it prints by default.
    """
    import warp as wp

    if not verbose:
        if hasattr(wp, "LOG_WARNING"):
            wp.config.log_level = wp.LOG_WARNING
        wp.config.quiet = True  # (its name in older Warp releases)
    if verbose or _warp_initialised(wp):
        wp.init()
        return
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:  # no file descriptor 2 (a detached process): nothing to keep quiet
        wp.init()
        return
    with tempfile.TemporaryFile() as capture:
        os.dup2(capture.fileno(), 2)
        try:
            wp.init()
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            text = capture.read().decode(errors="replace")
    rest = [ln for ln in text.splitlines() if ln.strip() and not _CUDA_DRIVER_WARNING.match(ln)]
    if rest:
        sys.stderr.write("\n".join(rest) + "\n")


def _warp_initialised(wp) -> bool:
    """True once Warp has started (its runtime exists)."""
    try:
        from warp._src import context
    except ImportError:  # pragma: no cover (another layout of Warp: start it anyway)
        return False
    return getattr(context, "runtime", None) is not None


def quiet_vtk(verbose: bool = False) -> None:
    """Keep VTK's warnings and its logger ("bad X server connection" of an offscreen window) off stderr unless
    ``verbose``. Errors that stop a render still raise in Python.

    Args:
        verbose: Let VTK print its warnings and log lines.
    """
    if verbose:  # VTK's own defaults
        return
    try:
        from vtkmodules.vtkCommonCore import vtkLogger, vtkObject
    except ImportError:  # pragma: no cover (pyvista brings vtk)
        return
    vtkObject.GlobalWarningDisplayOff()
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_OFF)
