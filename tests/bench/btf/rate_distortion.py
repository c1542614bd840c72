#!/usr/bin/env python3
"""Rate-distortion benchmark: every codec over a sweep of its parameters
(LPCA over a K x C grid) on a synthetic BTF (or --input FILE): stored size
and ratio against half floats, RMSE and PSNR over the ABRDFs, encode and
decode time. Writes CSV and a plot (matplotlib).

  tests/bench/btf/rate_distortion.py --tool build/btf/dome-btf --out out/btf-rd
"""
import argparse
import csv
import io
import subprocess
from pathlib import Path


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--tool", default="build/btf/dome-btf")
    p.add_argument("--out", default="out/btf-rd")
    p.add_argument("--size", type=int, default=32)
    p.add_argument("--rings", type=int, default=5)
    p.add_argument("--codecs", default="lpca,pca,perview,fmf,analytic")
    p.add_argument("--input", default="")
    a = p.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    cmd = [a.tool, "bench", "--what", "rd", "--size", str(a.size), "--rings", str(a.rings), "--codecs", a.codecs, "--quiet"]
    if a.input:
        cmd += ["--input", a.input]
    text = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    (out / "rate_distortion.csv").write_text(text)
    rows = list(csv.DictReader(io.StringIO(text)))
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for codec in dict.fromkeys(r["codec"] for r in rows):
        r = sorted((x for x in rows if x["codec"] == codec), key=lambda x: int(x["bytes"]))
        size = [int(x["bytes"]) / 1e6 for x in r]
        axes[0].plot(size, [float(x["rmse"]) for x in r], "o-" if len(r) > 1 else "s", label=codec)
        axes[1].plot([float(x["ratio"]) for x in r], [float(x["psnr"]) for x in r], "o-" if len(r) > 1 else "s", label=codec)
    axes[0].set_xscale("log"); axes[0].set_yscale("log")
    axes[0].set_xlabel("stored size (MB)"); axes[0].set_ylabel("RMSE (f_r cos, 1/sr)")
    axes[1].set_xscale("log")
    axes[1].set_xlabel("compression ratio (to half floats)"); axes[1].set_ylabel("PSNR (dB)")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.tight_layout()
    fig.savefig(out / "rate_distortion.png", dpi=120)
    print(text, end="")
    print(f"wrote {out / 'rate_distortion.csv'} and {out / 'rate_distortion.png'}")


if __name__ == "__main__":
    main()
