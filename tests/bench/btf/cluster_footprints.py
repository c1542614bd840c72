#!/usr/bin/env python3
"""Distinct LPCA clusters per 2 x 2 bilinear footprint of an "lpca" BTF file.

The exact texel filter decodes every cluster among a lookup's 4 bilinear
texels (9 blocks each), so this count sets the decode's memory traffic
(btf/README.md, "Decode in the renderer"). Prints the mean over all
footprints of the atlas and the share of footprints with 1, 2, 3 and 4
clusters. Standard library only (reads lpca_cluster.npy itself).

  tests/bench/btf/cluster_footprints.py dome-demo/btf/lpca.btf
  # the benchmark's models, as files:
  build/btf/dome-btf synth s.btf --size 128 --rings 10
  build/btf/dome-btf compress s.btf l.btf --codec lpca -k 16 -c 8 --max-iterations 5
  tests/bench/btf/cluster_footprints.py l.btf
"""
import array
import ast
import json
import struct
import sys
from pathlib import Path


def read_npy_ints(path):
    data = Path(path).read_bytes()
    if data[:6] != b"\x93NUMPY":
        sys.exit(f"{path}: not a .npy file")
    major = data[6]
    size_format, start = ("<H", 8) if major == 1 else ("<I", 8)
    (header_len,) = struct.unpack_from(size_format, data, start)
    offset = start + struct.calcsize(size_format)
    header = ast.literal_eval(data[offset:offset + header_len].decode("latin1"))
    codes = {"<i4": "i", "<i8": "q", "<u4": "I"}
    if header["descr"] not in codes or header.get("fortran_order"):
        sys.exit(f"{path}: expected a C-ordered integer array, got {header['descr']}")
    values = array.array(codes[header["descr"]])
    values.frombytes(data[offset + header_len:])
    return values


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    folder = Path(sys.argv[1])
    meta = json.loads((folder / "header.json").read_text())
    if meta.get("codec") != "lpca":
        sys.exit(f"{folder}: not an lpca compressed BTF (codec {meta.get('codec')!r})")
    w, h = meta["width"], meta["height"]
    cluster = read_npy_ints(folder / "lpca_cluster.npy")
    if len(cluster) != w * h:
        sys.exit(f"{folder / 'lpca_cluster.npy'}: {len(cluster)} entries for {w} x {h} texels")
    counts = [len({cluster[y * w + x], cluster[y * w + x + 1], cluster[(y + 1) * w + x], cluster[(y + 1) * w + x + 1]})
              for y in range(h - 1) for x in range(w - 1)]
    n = len(counts)
    print(f"{folder}: {w} x {h} texels, {n} footprints, {sum(counts) / n:.2f} clusters per footprint")
    for k in (1, 2, 3, 4):
        print(f"  {k} cluster{'s' if k > 1 else ' '}: {100 * counts.count(k) / n:5.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
