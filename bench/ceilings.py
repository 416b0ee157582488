"""Measured ceilings of a device: float64 FMA rate and device-memory copy bandwidth (Warp kernels).

Usage: python bench/ceilings.py --device cuda:0
"""

from __future__ import annotations

import argparse
import json
import time

import warp as wp

wp.set_module_options({"enable_backward": False})


@wp.kernel
def fma_chain(out: wp.array(dtype=wp.float64), iters: int):
    """8 independent float64 FMA chains per thread: 16 flops per iteration per chain."""
    i = wp.tid()
    a0 = wp.float64(i) * wp.float64(1e-9)
    a1 = a0 + wp.float64(1.0)
    a2 = a0 + wp.float64(2.0)
    a3 = a0 + wp.float64(3.0)
    a4 = a0 + wp.float64(4.0)
    a5 = a0 + wp.float64(5.0)
    a6 = a0 + wp.float64(6.0)
    a7 = a0 + wp.float64(7.0)
    m = wp.float64(0.999999)
    c = wp.float64(1e-7)
    for _k in range(iters):
        a0 = a0 * m + c
        a1 = a1 * m + c
        a2 = a2 * m + c
        a3 = a3 * m + c
        a4 = a4 * m + c
        a5 = a5 * m + c
        a6 = a6 * m + c
        a7 = a7 * m + c
    out[i] = a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7


@wp.kernel
def copy(src: wp.array(dtype=wp.float64), dst: wp.array(dtype=wp.float64)):
    i = wp.tid()
    dst[i] = src[i]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--device", default="cuda:0")
    args = ap.parse_args()
    d = args.device
    n_thr, iters = 1 << 21, 2048
    out = wp.zeros(n_thr, dtype=wp.float64, device=d)
    wp.launch(fma_chain, dim=n_thr, inputs=[out, 16], device=d)
    wp.synchronize_device(d)
    t0 = time.perf_counter()
    wp.launch(fma_chain, dim=n_thr, inputs=[out, iters], device=d)
    wp.synchronize_device(d)
    flops = n_thr * iters * 8 * 2 / (time.perf_counter() - t0)
    n = 1 << 27  # 1 GiB of float64
    src = wp.zeros(n, dtype=wp.float64, device=d)
    dst = wp.zeros(n, dtype=wp.float64, device=d)
    wp.launch(copy, dim=n, inputs=[src, dst], device=d)
    wp.synchronize_device(d)
    reps = 10
    t0 = time.perf_counter()
    for _ in range(reps):
        wp.launch(copy, dim=n, inputs=[src, dst], device=d)
    wp.synchronize_device(d)
    bw = reps * 2 * 8 * n / (time.perf_counter() - t0)
    print(json.dumps({"device": wp.get_device(d).name, "fp64_flops_per_s": flops, "copy_bytes_per_s": bw}))


if __name__ == "__main__":
    main()
