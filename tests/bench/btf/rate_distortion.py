#!/usr/bin/env python3
"""Rate-distortion benchmark: every codec over a sweep of its parameters
(LPCA over a K x C grid) on a synthetic BTF (or --input FILE): stored size
and ratio against half floats, RMSE and PSNR over the ABRDFs, encode and
decode time; and, unless --no-renders, the distortion seen in renders:
a UV sphere with the BTF material (dome-render; LPCA evaluated compressed,
the other codecs decoded at load) under each of two HDR maps, each codec's
render against the uncompressed BTF's render (dome-eval image: linear PSNR
with peak 1, sRGB PSNR and SSIM of the tone-mapped images). Renders use
cosine BTF sampling with one seed, so every render traces the same paths
and the difference is the codec's, not Monte Carlo noise. Writes CSV
(rate_distortion.csv, and rate_distortion_renders.csv) and plots
(matplotlib, if present) under --out.

  tests/bench/btf/rate_distortion.py --bin build --out out/btf-rd --size 24 --rings 4
"""
import argparse
import csv
import io
import json
import subprocess
from pathlib import Path

from sampling_variance import uv_sphere

HDR = "/usr/share/blender/datafiles/studiolights/world"


def run(cmd):
    return subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True).stdout


def scene(btf, env, a):
    return {
        "materials": {"btf": {"type": "btf", "file": str(btf), "sampling": "cosine"}},
        "meshes": [{"file": "sphere.obj", "material": "btf", "normals": "mesh"}],
        "environment": {"file": env},
        "camera": {"eye": [0, -3.2, 1.0], "target": [0, 0, 0], "up": [0, 0, 1], "fovY": 40,
                   "width": a.width, "height": a.height},
        "render": {"maxDepth": 2, "filter": "box", "seed": 1, "spp": a.spp},
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default="build", help="build folder with btf/dome-btf, render/dome-render, eval/dome-eval")
    p.add_argument("--tool", default="", help="dome-btf (default: BIN/btf/dome-btf)")
    p.add_argument("--out", default="out/btf-rd")
    p.add_argument("--size", type=int, default=32)
    p.add_argument("--rings", type=int, default=5)
    p.add_argument("--codecs", default="lpca,pca,perview,fmf,analytic")
    p.add_argument("--input", default="")
    p.add_argument("--no-renders", action="store_true")
    p.add_argument("--envs", default=f"{HDR}/sunset.exr,{HDR}/courtyard.exr", help="two (or more) HDR maps")
    p.add_argument("--width", type=int, default=96)
    p.add_argument("--height", type=int, default=96)
    p.add_argument("--spp", type=int, default=32)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    b = Path(a.bin)
    tool = Path(a.tool) if a.tool else b / "btf/dome-btf"
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    files = out / "btfs"
    cmd = [tool, "bench", "--what", "rd", "--size", a.size, "--rings", a.rings, "--codecs", a.codecs, "--quiet",
           "-j", a.threads]
    if a.input:
        cmd += ["--input", a.input]
    if not a.no_renders:
        cmd += ["--save", files.resolve()]
    text = run(cmd)
    (out / "rate_distortion.csv").write_text(text)
    rows = list(csv.DictReader(io.StringIO(text)))
    renders = []
    if not a.no_renders:
        uv_sphere(files / "sphere.obj")
        envs = a.envs.split(",")
        for e, env in enumerate(envs):
            def render(btf, name):
                path = files / f"scene-{name}.json"
                path.write_text(json.dumps(scene(btf, env, a)))
                exr = files / f"{name}.exr"
                run([b / "render/dome-render", path, "-o", exr, "--no-aovs", "--quiet", "-j", a.threads])
                return exr
            ref = render("reference.btf", f"reference-env{e}")
            for r in rows:
                exr = render(r["file"], f"{Path(r['file']).stem}-env{e}")
                m = json.loads(run([b / "eval/dome-eval", "image", exr, ref, "--json", "-j", a.threads]))
                renders.append({"codec": r["codec"], "params": r["params"], "bytes": r["bytes"], "ratio": r["ratio"],
                                "env": Path(env).stem, "render_mse": m["mse"], "render_rmse": m["rmse"],
                                "render_psnr": m["psnr_linear"] if m["psnr_linear"] is not None else float("inf"), "render_psnr_srgb": m["psnr_srgb"] if m["psnr_srgb"] is not None else float("inf"), "ssim": m["ssim"],
                                "delta_e2000_mean": m["delta_e2000_mean"]})
        with open(out / "rate_distortion_renders.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(renders[0].keys()))
            w.writeheader()
            w.writerows(renders)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        plt = None
    if plt:
        panels = 4 if renders else 2
        fig, axes = plt.subplots(1, panels, figsize=(5.5 * panels, 4))
        for codec in dict.fromkeys(r["codec"] for r in rows):
            r = sorted((x for x in rows if x["codec"] == codec), key=lambda x: int(x["bytes"]))
            style = "o-" if len(r) > 1 else "s"
            axes[0].plot([int(x["bytes"]) / 1e6 for x in r], [float(x["rmse"]) for x in r], style, label=codec)
            axes[1].plot([float(x["ratio"]) for x in r], [float(x["psnr"]) for x in r], style, label=codec)
            if renders:
                for e in dict.fromkeys(x["env"] for x in renders):
                    q = sorted((x for x in renders if x["codec"] == codec and x["env"] == e), key=lambda x: float(x["ratio"]))
                    axes[2].plot([float(x["ratio"]) for x in q], [x["render_psnr"] for x in q], style, label=f"{codec} {e}")
                    axes[3].plot([float(x["ratio"]) for x in q], [x["ssim"] for x in q], style, label=f"{codec} {e}")
        axes[0].set_xscale("log"); axes[0].set_yscale("log")
        axes[0].set_xlabel("stored size (MB)"); axes[0].set_ylabel("RMSE (f_r cos, 1/sr)")
        axes[1].set_xscale("log"); axes[1].set_xlabel("compression ratio (to half floats)"); axes[1].set_ylabel("ABRDF PSNR (dB)")
        if renders:
            axes[2].set_xscale("log"); axes[2].set_xlabel("compression ratio"); axes[2].set_ylabel("render PSNR (dB, peak 1)")
            axes[3].set_xscale("log"); axes[3].set_xlabel("compression ratio"); axes[3].set_ylabel("render SSIM")
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=6)
        fig.tight_layout()
        fig.savefig(out / "rate_distortion.png", dpi=120)
    print(text, end="")
    for r in renders:
        print(f"{r['codec']:9s} {r['params'][:48]:48s} ratio {float(r['ratio']):8.2f} {r['env']:10s} "
              f"render PSNR {r['render_psnr']:6.2f} dB SSIM {r['ssim']:.4f}")
    print(f"wrote {out / 'rate_distortion.csv'}" + (f", {out / 'rate_distortion_renders.csv'}" if renders else ""))


if __name__ == "__main__":
    main()
