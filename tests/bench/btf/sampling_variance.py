#!/usr/bin/env python3
"""Variance of BTF sampling in the renderer: a UV sphere with a glossy
synthetic BTF (LPCA-compressed, evaluated compressed) under an HDR map,
rendered by dome-render with the BTF material's cosine sampling and with its
data-driven sampling (light_sampling.h), at equal sample counts; each
render's MSE against a high-sample reference (dome-eval image), its time,
and the variance reduction at equal time,

    (MSE_cosine x seconds_cosine) / (MSE_data x seconds_data),

since the MSE of an unbiased Monte Carlo render falls as 1 / time. Writes
sampling_variance.csv and .json under --out.

  tests/bench/btf/sampling_variance.py --bin build
"""
import argparse
import csv
import json
import math
import subprocess
import time
from pathlib import Path


def uv_sphere(path, rings=48, segments=96):
    """A UV sphere (radius 1) with texture coordinates u = phi / 2pi, v = 1 - theta / pi."""
    lines = []
    for i in range(rings + 1):
        theta = math.pi * i / rings
        for j in range(segments + 1):
            phi = 2 * math.pi * j / segments
            lines.append("v %.6f %.6f %.6f" % (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)))
            lines.append("vt %.6f %.6f" % (j / segments, 1 - i / rings))
            lines.append("vn %.6f %.6f %.6f" % (math.sin(theta) * math.cos(phi), math.sin(theta) * math.sin(phi), math.cos(theta)))
    w = segments + 1
    for i in range(rings):
        for j in range(segments):
            a, b, c, d = i * w + j + 1, i * w + j + 2, (i + 1) * w + j + 2, (i + 1) * w + j + 1
            if i > 0:
                lines.append("f %d/%d/%d %d/%d/%d %d/%d/%d" % (a, a, a, d, d, d, b, b, b))
            if i < rings - 1:
                lines.append("f %d/%d/%d %d/%d/%d %d/%d/%d" % (b, b, b, d, d, d, c, c, c))
    Path(path).write_text("\n".join(lines) + "\n")


def scene(btf, env, sampling, args):
    return {
        "materials": {"btf": {"type": "btf", "file": str(btf), "sampling": sampling}},
        "meshes": [{"file": "sphere.obj", "material": "btf", "normals": "mesh"}],
        "environment": {"file": env, "rotation": args.env_rotation},
        "camera": {"eye": [0, -3.2, 1.0], "target": [0, 0, 0], "up": [0, 0, 1], "fovY": 40,
                   "width": args.width, "height": args.height},
        "render": {"maxDepth": args.max_depth, "filter": "box", "seed": 1},
    }


def run(cmd):
    return subprocess.run([str(c) for c in cmd], check=True, capture_output=True, text=True).stdout


def scene_arguments(description, out, clusters, components):
    """The options shared with filter_variance.py: tools, the BTF, the scene, sample counts."""
    p = argparse.ArgumentParser(description=description, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--bin", default="build", help="build folder holding btf/dome-btf, render/dome-render, eval/dome-eval")
    p.add_argument("--out", default=out)
    p.add_argument("--env", default="/usr/share/blender/datafiles/studiolights/world/sunset.exr")
    p.add_argument("--env-rotation", type=float, default=0)
    p.add_argument("--size", type=int, default=16, help="atlas width = height of the synthetic BTF")
    p.add_argument("--clusters", type=int, default=clusters, help="LPCA clusters")
    p.add_argument("--components", type=int, default=components, help="LPCA components per cluster")
    p.add_argument("--roughness-scale", type=float, default=0.4)
    p.add_argument("--specular-scale", type=float, default=2.0)
    p.add_argument("--width", type=int, default=128)
    p.add_argument("--height", type=int, default=128)
    p.add_argument("--max-depth", type=int, default=3)
    p.add_argument("--spp", default="16,64", help="sample counts compared")
    p.add_argument("--ref-spp", type=int, default=1024)
    p.add_argument("--threads", type=int, default=2)
    return p


def glossy_lpca(a):
    """The tools, the output folder, the sphere and the glossy LPCA BTF of the arguments."""
    b = Path(a.bin)
    tools = b / "btf/dome-btf", b / "render/dome-render", b / "eval/dome-eval"
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    uv_sphere(out / "sphere.obj")
    raw, lpca = out / "glossy.btf", out / "glossy-lpca.btf"
    run([tools[0], "synth", raw, "--size", a.size, "--rings", 10, "--materials", 3, "--roughness-scale",
         a.roughness_scale, "--specular-scale", a.specular_scale, "--seed", 3])
    run([tools[0], "compress", raw, lpca, "--codec", "lpca", "-k", a.clusters, "-c", a.components, "--quiet", "-j",
         a.threads])
    return tools, out, lpca


def main():
    a = scene_arguments(__doc__, "out/btf-sampling", 3, 4).parse_args()
    (_, render_tool, eval_tool), out, lpca = glossy_lpca(a)
    for sampling in ("cosine", "data"):
        (out / ("scene-%s.json" % sampling)).write_text(json.dumps(scene(lpca.name, a.env, sampling, a), indent=1))

    def render(sampling, spp, name):
        t = time.monotonic()
        r = json.loads(run([render_tool, out / ("scene-%s.json" % sampling), "--spp", spp, "-o", out / name, "--no-aovs",
                            "--json", "--quiet", "-j", a.threads]))
        return r, time.monotonic() - t

    ref, ref_seconds = render("data", a.ref_spp, "reference.exr")
    rows = []
    for spp in [int(s) for s in a.spp.split(",")]:
        for sampling in ("cosine", "data"):
            r, wall = render(sampling, spp, "%s-%d.exr" % (sampling, spp))
            m = json.loads(run([eval_tool, "image", out / ("%s-%d.exr" % (sampling, spp)), out / "reference.exr", "--json", "-j", a.threads]))
            rows.append({"sampling": sampling, "spp": spp, "render_seconds": r["seconds"], "wall_seconds": wall,
                         "mse": m["mse"], "rel_mse": m["rel_mse"]})
    summary = []
    for spp in sorted({r["spp"] for r in rows}):
        c = next(r for r in rows if r["spp"] == spp and r["sampling"] == "cosine")
        d = next(r for r in rows if r["spp"] == spp and r["sampling"] == "data")
        summary.append({"spp": spp, "mse_ratio": c["mse"] / d["mse"], "time_ratio": d["render_seconds"] / c["render_seconds"],
                        "equal_time_variance_reduction": (c["mse"] * c["render_seconds"]) / (d["mse"] * d["render_seconds"])})
    # The reference is data-sampled: check that a cosine-sampled render converges to it too.
    check, _ = render("cosine", a.ref_spp // 2, "cosine-check.exr")
    agree = json.loads(run([eval_tool, "image", out / "cosine-check.exr", out / "reference.exr", "--json", "-j", a.threads]))
    with open(out / "sampling_variance.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    result = {"rows": rows, "summary": summary, "reference": {"spp": a.ref_spp, "seconds": ref["seconds"]},
              "cosine_vs_reference_rel_mse": agree["rel_mse"], "env": a.env,
              "cosine_at_half_reference_spp_mse": agree["mse"]}
    (out / "sampling_variance.json").write_text(json.dumps(result, indent=2))
    for s in summary:
        print("spp %4d: MSE cosine / data %.2f, time data / cosine %.2f, variance reduction at equal time %.2fx"
              % (s["spp"], s["mse_ratio"], s["time_ratio"], s["equal_time_variance_reduction"]))
    print("cosine at %d spp vs the data-sampled reference: relMSE %.2e" % (a.ref_spp // 2, agree["rel_mse"]))


if __name__ == "__main__":
    main()
