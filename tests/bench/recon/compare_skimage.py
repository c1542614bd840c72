#!/usr/bin/env python3
"""Marching cubes: dome-recon (with vertex refinement) against scikit-image's
marching_cubes on the same occupancy volume, in one run.

Usage: compare_skimage.py <build-dir> [resolution=512] [repeats=3]
Needs python3-skimage (scripts/setup-debian.sh with DOME_SETUP_BENCH=1).
"""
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


def main():
    build = sys.argv[1] if len(sys.argv) > 1 else "build"
    resolution = int(sys.argv[2]) if len(sys.argv) > 2 else 512
    repeats = int(sys.argv[3]) if len(sys.argv) > 3 else 3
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
