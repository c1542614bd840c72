#!/usr/bin/env python3
"""Read a dome BTF file with numpy alone and check it: every array's CRC-32
and size against header.json, then (for the test's file) the values and mask
against the formula the C++ test wrote them with."""
import json
import sys
import zlib
from pathlib import Path

import numpy as np


def load(folder):
    folder = Path(folder)
    header = json.loads((folder / "header.json").read_text())
    assert header["format"] == "dome-btf", "not a dome BTF"
    assert header["format_version"] == 1, "unsupported version"
    arrays = {}
    for name, entry in header["arrays"].items():
        path = folder / entry["file"]
        crc = 0
        with open(path, "rb") as f:
            while chunk := f.read(1 << 22):
                crc = zlib.crc32(chunk, crc)
        assert crc == entry["crc32"], f"{path}: checksum mismatch"
        a = np.load(path, mmap_mode="r")
        assert list(a.shape) == entry["shape"] and a.dtype.str == entry["dtype"], f"{path}: shape/dtype"
        arrays[name] = a
    return header, arrays


def main():
    header, arrays = load(sys.argv[1])
    values, missing = arrays["values"], arrays["missing"]
    n, v, l, c = values.shape
    assert n == header["width"] * header["height"]
    t, vi, li, ci = np.meshgrid(np.arange(n), np.arange(v), np.arange(l), np.arange(c), indexing="ij")
    expected = ((t + 2 * vi + 3 * li + 5 * ci) % 17) / 16.0
    assert np.array_equal(values.astype(np.float64), expected), "values differ"
    t, vi, li = np.meshgrid(np.arange(n), np.arange(v), np.arange(l), indexing="ij")
    assert np.array_equal(missing, ((t + vi + li) % 5 == 0).astype(np.uint8)), "missing mask differs"
    lights = arrays["lights"]
    assert np.allclose(np.linalg.norm(lights, axis=1), 1.0, atol=1e-6)
    print("ok", n, v, l)


if __name__ == "__main__":
    main()
