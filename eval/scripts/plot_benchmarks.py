#!/usr/bin/env python3
"""Plots for the report from the BTF benchmarks' CSVs, and the colour bar of
an error-coloured render.

  plot_benchmarks.py rd CSV OUT.png           rate_distortion.csv of tests/bench/btf/rate_distortion.py
                                              (a rate_distortion_renders.csv beside it adds a render panel)
  plot_benchmarks.py completion CSV OUT.png   completion.csv of tests/bench/btf/completion_bench.py
  plot_benchmarks.py colorbar LO HI LABEL OUT.png
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows_of(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def by(rows, key):
    groups = {}
    for r in rows:
        groups.setdefault(r[key], []).append(r)
    return groups


def front(points):
    """The Pareto front of (ratio, psnr) points: none has both a higher ratio and a higher PSNR."""
    best, kept = float("-inf"), []
    for ratio, psnr in sorted(points, key=lambda p: -p[0]):
        if psnr > best:
            kept.append((ratio, psnr))
            best = psnr
    return sorted(kept)


def plot_codecs(ax, rows, y_key):
    for codec, rs in by(rows, "codec").items():
        points = [(float(r["ratio"]), float(r[y_key])) for r in rs]
        line = ax.plot(*zip(*front(points)), "-", label=codec)[0]
        ax.plot(*zip(*points), "o", color=line.get_color(), markersize=4, alpha=0.6)


def rate_distortion(csv_path, out):
    rows = rows_of(csv_path)
    renders_path = os.path.join(os.path.dirname(csv_path), "rate_distortion_renders.csv")
    renders = rows_of(renders_path) if os.path.exists(renders_path) else []
    envs = sorted({r["env"] for r in renders})
    fig, axes = plt.subplots(1, 1 + len(envs), figsize=(5.2 * (1 + len(envs)), 4), squeeze=False)
    ax = axes[0][0]
    plot_codecs(ax, rows, "psnr")
    ax.set_xscale("log")
    ax.set_xlabel("compression ratio (raw half floats / stored bytes)")
    ax.set_ylabel("PSNR of the decoded BTF (dB)")
    ax.set_title("BTF rate-distortion (lines: each codec's best settings)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    for ax, env in zip(axes[0][1:], envs):
        plot_codecs(ax, [r for r in renders if r["env"] == env], "render_psnr_srgb")
        ax.set_xscale("log")
        ax.set_xlabel("compression ratio")
        ax.set_ylabel("render PSNR, sRGB (dB)")
        ax.set_title(f"renders under {env}")
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def completion(csv_path, out):
    rows = rows_of(csv_path)
    patterns = sorted({r["pattern"] for r in rows})
    fig, axes = plt.subplots(1, len(patterns), figsize=(5.2 * len(patterns), 4), squeeze=False, sharey=True)
    for ax, pattern in zip(axes[0], patterns):
        for method, rs in by([r for r in rows if r["pattern"] == pattern], "method").items():
            rs = sorted(rs, key=lambda r: float(r["fraction"]))
            ax.plot([float(r["fraction"]) for r in rs], [float(r["relative_rmse_hidden"]) for r in rs], "o-",
                    label=method, markersize=4)
        ax.set_title(f"entries hidden: {pattern}")
        ax.set_xlabel("fraction hidden")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("relative RMSE on the hidden entries")
    axes[0][0].legend()
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def colorbar(lo, hi, label, out):
    fig = plt.figure(figsize=(4.5, 1.0))
    ax = fig.add_axes([0.05, 0.55, 0.9, 0.3])  # room below for the ticks and the label
    norm = matplotlib.colors.Normalize(vmin=lo, vmax=hi)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap="viridis"), cax=ax, orientation="horizontal", label=label)
    fig.savefig(out, dpi=110)


if __name__ == "__main__":
    kind = sys.argv[1]
    if kind == "rd":
        rate_distortion(sys.argv[2], sys.argv[3])
    elif kind == "completion":
        completion(sys.argv[2], sys.argv[3])
    elif kind == "colorbar":
        colorbar(float(sys.argv[2]), float(sys.argv[3]), sys.argv[4], sys.argv[5])
    else:
        sys.exit(f"unknown plot '{kind}'")
