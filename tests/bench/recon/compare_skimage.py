#!/usr/bin/env python3
"""Marching cubes: dome-recon (with vertex refinement) against scikit-image's
marching_cubes on the same occupancy volume, in one run.

Usage: compare_skimage.py <build-dir> [resolution=512] [repeats=3] [--allocator both|warm|default]
Needs python3-skimage (scripts/setup-debian.sh with DOME_SETUP_BENCH=1).

Both programs report their best of `repeats` runs in one process. With
glibc's default settings a freed block of more than a few MiB goes back to
the kernel, so every repeat faults its arrays in afresh; on a VM whose host
backs memory lazily that page provisioning is slow and erratic (tens of ms
per run). `warm` runs both programs with glibc told to keep freed memory
(MALLOC_MMAP_THRESHOLD_, MALLOC_TRIM_THRESHOLD_, MALLOC_TOP_PAD_): repeats
then measure the algorithms, as a steady-state benchmark would. `both` (the
default) runs the pair once each way and reports both; the speedups are
always ours against scikit-image under the same allocator settings.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
from skimage import measure


def read_occupancy(path):
    with open(path, "rb") as f:
        data = f.read()
    magic = b"dome-occupancy 1\n"
    assert data.startswith(magic), path
    eol = data.index(b"\n", len(magic))
    header = json.loads(data[len(magic):eol])
    nx, ny, nz = header["dims"]
    bits = np.unpackbits(np.frombuffer(data, dtype=np.uint8, offset=eol + 1), bitorder="little")
    return bits[: nx * ny * nz].reshape(nz, ny, nx)


WARM_ALLOCATOR = {
    "MALLOC_MMAP_THRESHOLD_": str(1 << 32),
    "MALLOC_TRIM_THRESHOLD_": str(1 << 36),
    "MALLOC_TOP_PAD_": str(1 << 30),
}


def main():
    parser = argparse.ArgumentParser(description="dome-recon's refined marching cubes against scikit-image's.")
    parser.add_argument("build", nargs="?", default="build", help="the build folder (default: build)")
    parser.add_argument("resolution", nargs="?", type=int, default=512, help="grid side (default: 512)")
    parser.add_argument("repeats", nargs="?", type=int, default=3, help="best of this many runs (default: 3)")
    # "child": one setting, in this interpreter (the parent sets the environment).
    parser.add_argument("--allocator", choices=["both", "warm", "default", "child"], default="both",
                        help="glibc's default allocator, freed memory kept (warm), or both (default)")
    a = parser.parse_args()
    if a.allocator != "child":
        # Each setting in its own interpreter: glibc reads them at start-up.
        modes = ["warm", "default"] if a.allocator == "both" else [a.allocator]
        results = {}
        for mode in modes:
            env = dict(os.environ)
            for key in WARM_ALLOCATOR:
                env.pop(key, None)
            if mode == "warm":
                env.update(WARM_ALLOCATOR)
            out = subprocess.check_output([sys.executable, os.path.abspath(__file__), a.build, str(a.resolution),
                                           str(a.repeats), "--allocator", "child"], env=env)
            results[mode] = json.loads(out)
        print(json.dumps(results if len(modes) > 1 else results[modes[0]], indent=2))
        return
    build, resolution, repeats = a.build, a.resolution, a.repeats
    timing = os.path.join(build, "tests", "bench", "recon", "dome_recon_mc_timing")
    with tempfile.TemporaryDirectory() as tmp:
        occ_path = os.path.join(tmp, "hull.occ")
        ours = json.loads(subprocess.check_output([timing, str(resolution), occ_path, str(repeats)]))
        volume = read_occupancy(occ_path)
    # The same padding dome-recon applies, as float32 (what skimage works on).
    padded = np.pad(volume, 1).astype(np.float32)
    best = best_cpu = float("inf")
    for _ in range(repeats):
        t0, c0 = time.perf_counter(), time.process_time()
        verts, faces, _, _ = measure.marching_cubes(padded, level=0.5)
        wall = time.perf_counter() - t0
        if wall < best:
            best, best_cpu = wall, time.process_time() - c0
    result = {
        "allocator": "warm" if os.environ.get("MALLOC_TRIM_THRESHOLD_") else "default",
        "dims": ours["dims"],
        "domeRefinedSeconds": ours["refinedSeconds"],
        "domeMidpointSeconds": ours["midpointSeconds"],
        "domeTriangles": ours["triangles"],
        "domeRefinedCpuSeconds": ours["refinedCpuSeconds"],
        "domeMidpointCpuSeconds": ours["midpointCpuSeconds"],
        "skimageSeconds": round(best, 4),
        "skimageCpuSeconds": round(best_cpu, 4),
        "skimageTriangles": int(len(faces)),
        "speedupRefined": round(best / ours["refinedSeconds"], 2),
        "speedupMidpoint": round(best / ours["midpointSeconds"], 2),
        "speedupRefinedCpu": round(best_cpu / ours["refinedCpuSeconds"], 2),
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
