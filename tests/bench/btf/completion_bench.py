#!/usr/bin/env python3
"""Completion benchmark: hide known entries of a BTF (a synthetic one, or with
--input a measured one: then its present entries are hidden), randomly and
in light/view cones, 10% to 80%, in half of the texels (with --masks also by
the masks a measurement left), complete them with every method and report
the error on the hidden entries against the values hidden. Writes CSV and a
plot (matplotlib), one curve per method the CSV names.

  tests/bench/btf/completion_bench.py --tool build/btf/dome-btf --out out/btf-completion
"""
import argparse
import csv
import io
import subprocess
from pathlib import Path


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tool", default="build/btf/dome-btf")
    p.add_argument("--out", default="out/btf-completion")
    p.add_argument("--size", type=int, default=32, help="atlas width = height")
    p.add_argument("--rings", type=int, default=5, help="Bonn dome rings (5: 37 directions)")
    p.add_argument("--clusters", type=int, default=8)
    p.add_argument("--components", type=int, default=8)
    p.add_argument("--input", default="", help="a BTF file instead of the synthetic one")
    p.add_argument("--masks", default="", help="a measured BTF: also hide its incomplete texels' masks (pattern 'measured')")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cmd = [a.tool, "bench", "--what", "completion", "--size", str(a.size), "--rings", str(a.rings),
           "-k", str(a.clusters), "-c", str(a.components), "--quiet"]
    if a.input:
        cmd += ["--input", a.input]
    if a.masks:
        cmd += ["--masks", a.masks]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    (out / "completion.csv").write_text(text)
    rows = list(csv.DictReader(io.StringIO(text)))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    patterns = [p for p in ["random", "cones", "measured"] if any(x["pattern"] == p for x in rows)]
    fig, axes = plt.subplots(1, len(patterns), figsize=(5 * len(patterns), 4), sharey=True, squeeze=False)
    axes = axes[0]
    for ax, pattern in zip(axes, patterns):
        for method in dict.fromkeys(x["method"] for x in rows):
            # Skipped rows (a method that cannot run on this BTF) have no error.
            r = [x for x in rows if x["pattern"] == pattern and x["method"] == method and x["relative_rmse_hidden"]]
            ax.plot([float(x["fraction"]) for x in r], [float(x["relative_rmse_hidden"]) for x in r], "o-", label=method)
        ax.set_title(f"hidden {pattern}")
        ax.set_xlabel("fraction of entries hidden (in half of the texels)")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("relative RMSE on hidden entries")
    axes[0].legend()
    fig.tight_layout()
    fig.savefig(out / "completion.png", dpi=120)
    print(text, end="")
    print(f"wrote {out / 'completion.csv'} and {out / 'completion.png'}")


if __name__ == "__main__":
    main()
