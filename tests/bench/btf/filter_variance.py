#!/usr/bin/env python3
"""Stochastic against blended BTF filtering in the renderer, at equal time.

The LPCA BTF material can blend its 4 bilinear texels and 3 x 3 (view,
light) samples per lookup (texel_filter "exact", direction_filter
"interpolate": the default) or draw one texel and / or one sample by its
filter weight from the shading point's filterSample ("stochastic":
unbiased, fewer blocks read, more variance per sample). This renders the
glossy synthetic BTF on a UV sphere under an HDR map with each filter at
equal sample counts, measures each render's MSE against a high-sample
blended reference (dome-eval image) and its time, and reports the
efficiency against the blended filter at equal time,

    (MSE_exact x seconds_exact) / (MSE_filter x seconds_filter)

(> 1: the filter wins at equal time), since the MSE of an unbiased render
falls as 1 / time. It also renders the fully stochastic filter at half the
reference's samples and reports its error against the reference (it must
converge to the same image). Writes filter_variance.csv and .json under --out.

  tests/bench/btf/filter_variance.py --bin build [--size 16] [--spp 16,64] [--ref-spp 1024]
"""
import csv
import json
import time
from pathlib import Path

from sampling_variance import glossy_lpca, run, scene_arguments

FILTERS = {  # name: (texel_filter, direction_filter)
    "exact": ("exact", "interpolate"),
    "stochastic_texel": ("stochastic", "interpolate"),
    "stochastic": ("stochastic", "stochastic"),
}


def scene(btf, env, texels, directions, a):
    return {
        "materials": {"btf": {"type": "btf", "file": str(btf), "sampling": "data", "texel_filter": texels,
                              "direction_filter": directions}},
        "meshes": [{"file": "sphere.obj", "material": "btf", "normals": "mesh"}],
        "environment": {"file": a.env, "rotation": a.env_rotation},
        "camera": {"eye": [0, -3.2, 1.0], "target": [0, 0, 0], "up": [0, 0, 1], "fovY": 40,
                   "width": a.width, "height": a.height},
        "render": {"maxDepth": a.max_depth, "filter": "box", "seed": 1},
    }


def main():
    a = scene_arguments(__doc__, "out/btf-filter", 8, 8).parse_args()
    (_, render_tool, eval_tool), out, lpca = glossy_lpca(a)
    for name, (texels, directions) in FILTERS.items():
        (out / ("scene-%s.json" % name)).write_text(json.dumps(scene(lpca.name, a.env, texels, directions, a), indent=1))

    def render(name, spp, image):
        t = time.monotonic()
        r = json.loads(run([render_tool, out / ("scene-%s.json" % name), "--spp", spp, "-o", out / image, "--no-aovs",
                            "--json", "--quiet", "-j", a.threads]))
        return r, time.monotonic() - t

    def error(image):
        return json.loads(run([eval_tool, "image", out / image, out / "reference.exr", "--json", "-j", a.threads]))

    ref, _ = render("exact", a.ref_spp, "reference.exr")
    rows = []
    for spp in [int(s) for s in a.spp.split(",")]:
        for name in FILTERS:
            image = "%s-%d.exr" % (name, spp)
            r, wall = render(name, spp, image)
            m = error(image)
            rows.append({"filter": name, "spp": spp, "render_seconds": r["seconds"], "wall_seconds": wall,
                         "mse": m["mse"], "rel_mse": m["rel_mse"]})
    summary = []
    for spp in sorted({r["spp"] for r in rows}):
        e = next(r for r in rows if r["spp"] == spp and r["filter"] == "exact")
        for r in rows:
            if r["spp"] != spp or r["filter"] == "exact":
                continue
            summary.append({"spp": spp, "filter": r["filter"], "mse_ratio": r["mse"] / e["mse"],
                            "time_ratio": r["render_seconds"] / e["render_seconds"],
                            "equal_time_efficiency": (e["mse"] * e["render_seconds"]) / (r["mse"] * r["render_seconds"])})
    check, _ = render("stochastic", a.ref_spp // 2, "stochastic-check.exr")
    agree = error("stochastic-check.exr")
    with open(out / "filter_variance.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
        w.writeheader()
        w.writerows(rows)
    result = {"rows": rows, "summary": summary, "reference": {"spp": a.ref_spp, "seconds": ref["seconds"]},
              "env": a.env, "size": a.size, "clusters": a.clusters, "components": a.components,
              "stochastic_at_half_reference_spp": {"mse": agree["mse"], "rel_mse": agree["rel_mse"]}}
    (out / "filter_variance.json").write_text(json.dumps(result, indent=2))
    for s in summary:
        print("spp %4d %-17s MSE / exact's %.3f, time / exact's %.3f, efficiency at equal time %.2fx"
              % (s["spp"], s["filter"], s["mse_ratio"], s["time_ratio"], s["equal_time_efficiency"]))
    print("stochastic at %d spp vs the blended reference: relMSE %.2e" % (a.ref_spp // 2, agree["rel_mse"]))


if __name__ == "__main__":
    main()
