"""Every Warp kernel of the solver compiles for a CUDA GPU (Hopper, sm_90) on a machine without one.

The suite runs on the CPU device, so a kernel change that breaks only the CUDA code path (a struct field the
device code cannot take, a float32 literal in a float64 expression that only NVRTC rejects) would otherwise go
unseen until a GPU run. Warp compiles modules ahead of time through NVRTC, which needs no driver: each kernel
module is compiled to PTX here and must hold an entry point for each of its kernels (generic kernels, such as the
chunked sums over any dtype, compile only the overloads a run has launched, and are left out).
"""

from __future__ import annotations

import importlib
import pkgutil

import pytest
import warp as wp

import warp_sph.kernels


def _kernel_modules() -> list[str]:
    return [f"warp_sph.kernels.{m.name}" for m in pkgutil.iter_modules(warp_sph.kernels.__path__)]


def _kernels(module) -> list[wp.Kernel]:
    return [v for v in vars(module).values() if isinstance(v, wp.Kernel) and v.module.name == module.__name__]


@pytest.mark.parametrize("name", [n for n in _kernel_modules() if _kernels(importlib.import_module(n))])
def test_kernel_module_compiles_for_sm90(name, tmp_path):
    module = importlib.import_module(name)
    try:
        files = wp.compile_aot_module(module, arch=90, module_dir=tmp_path, use_ptx=True)
    except RuntimeError as exc:  # a Warp build without NVRTC cannot compile for CUDA here
        if "nvrtc" in str(exc).lower():
            pytest.skip(f"no CUDA compiler in this Warp build: {exc}")
        raise
    ptx = [f for f in files if f.suffix == ".ptx"]
    assert len(ptx) == 1, files
    entries = [line for line in ptx[0].read_text().splitlines() if ".entry " in line]
    for kernel in _kernels(module):
        if not kernel.is_generic:
            assert any(f" {kernel.key}_" in e for e in entries), f"no PTX entry point for {kernel.key}"
