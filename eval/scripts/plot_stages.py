#!/usr/bin/env python3
"""Bar charts of a run's stage times and peak memory (from metrics.json), for the report."""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main(metrics_path, out_path):
    steps = json.load(open(metrics_path))["steps"]
    names = [s["name"] for s in steps]
    fig, axes = plt.subplots(1, 2, figsize=(10, 0.35 * len(names) + 1.2))
    axes[0].barh(names, [s["seconds"] for s in steps], color="#3b6ea5")
    axes[0].set_xlabel("wall time (s)")
    axes[1].barh(names, [s["peak_memory_mb"] for s in steps], color="#a5553b")
    axes[1].set_xlabel("peak memory (MB)")
    axes[1].set_yticklabels([])
    for ax in axes:
        ax.invert_yaxis()
        ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
