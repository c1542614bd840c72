#!/usr/bin/env python3
"""End-to-end fidelity on a capture Dome did not make.

    tests/bench/eval/cycles_fidelity.py CAPTURE WORK [--dome build/cli/dome/dome]
        [--spp 64] [--hull-args "..."] [--fit-args "..."] [--complete-args "..."]
        [--compress-args "..."] [--no-compress]

CAPTURE is a folder written by eval/scripts/cycles_capture.py (rig.json,
images, groundtruth/ with surface.ply, novel.json and Cycles' reference
renders of the true object from novel views under HDR maps). Every stage runs
on its defaults, as a new user would run it (extra arguments only where
given): dome recon hull, dome btf fit, dome btf complete, dome btf compress,
then dome render of the reconstruction (hull + BTF) from each novel view
under its map, and dome eval image against Cycles' render over the true
object's pixels. Prints one JSON object: per step the wall time, CPU time and
peak resident memory (wait4), the hull's geometric error, the BTF figures,
and per novel view PSNR (sRGB, as dome demo reports it), linear PSNR and
SSIM. WORK keeps every output (renders/*.png to look at).
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import time


def run_measured(name, argv, steps):
    """Run a step and record wall time, CPU time and peak memory from wait4."""
    start = time.time()
    p = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    # Read stdout/stderr to the end before reaping, so a chatty step cannot block.
    out, err = p.stdout.read(), p.stderr.read()
    _, status, usage = os.wait4(p.pid, 0)
    code = os.waitstatus_to_exitcode(status)
    steps.append({"name": name, "seconds": round(time.time() - start, 2),
                  "cpu_seconds": round(usage.ru_utime + usage.ru_stime, 2),
                  "peak_memory_mb": round(usage.ru_maxrss / 1024, 1), "argv": argv})
    if code != 0:
        sys.stderr.write(err.decode(errors="replace"))
        raise SystemExit("cycles_fidelity: step %s failed (exit %d): %s" % (name, code, " ".join(argv)))
    return out.decode()


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("capture")
    ap.add_argument("work")
    ap.add_argument("--dome", default=os.path.join(os.path.dirname(__file__), "../../../build/cli/dome/dome"))
    ap.add_argument("--spp", type=int, default=64, help="samples per pixel of Dome's renders")
    ap.add_argument("--hull-args", default="")
    ap.add_argument("--fit-args", default="")
    ap.add_argument("--complete-args", default="")
    ap.add_argument("--compress-args", default="")
    ap.add_argument("--no-compress", action="store_true", help="render the completed raw BTF")
    ap.add_argument("--reuse", action="store_true", help="skip steps whose output exists")
    a = ap.parse_args()
    dome = os.path.abspath(a.dome)
    cap, work = os.path.abspath(a.capture), os.path.abspath(a.work)
    os.makedirs(os.path.join(work, "renders"), exist_ok=True)
    steps, result = [], {"capture": cap}
    hull, uv = os.path.join(work, "hull.ply"), os.path.join(work, "hull_uv.ply")
    measured, completed = os.path.join(work, "measured.btf"), os.path.join(work, "completed.btf")
    compressed = os.path.join(work, "lpca.btf")

    def step(name, out_path, argv):
        if a.reuse and os.path.exists(out_path):
            return None
        return json.loads(run_measured(name, argv, steps))

    result["hull"] = step("hull", hull, [dome, "recon", "hull", cap, "--out", hull, "--json", "-q"] + shlex.split(a.hull_args))
    geom = json.loads(run_measured("geometry", [dome, "eval", "geom", hull, os.path.join(cap, "groundtruth", "surface.ply"),
                                                "--rig", cap, "--json", "-q"], steps))
    result["geometry"] = {k: geom[k] for k in ("chamfer_l1", "f_score")}
    result["geometry"]["accuracy_mean"] = geom["accuracy"]["mean"]
    result["geometry"]["completeness_mean"] = geom["completeness"]["mean"]
    result["geometry"]["volume_iou"] = geom["volume_iou"]["iou"]
    fit = step("btf-fit", measured, [dome, "btf", "fit", cap, hull, "-o", measured, "--uv-mesh", uv, "--json", "-q"] +
               shlex.split(a.fit_args))
    if fit:
        m = fit["measurement"]
        p = fit["parameterisation"]
        result["fit"] = {"texels": m["texels"], "covered_texels": m["covered_texels"],
                         "complete_texels": m["complete_texels"], "missing_fraction": m["missing_fraction"],
                         "missing_by_reason": m["missing_by_reason"], "atlas": [p.get("width"), p.get("height")],
                         "charts": p.get("charts")}
        for k in ("texel_size_mm", "directions"):
            if k in fit:
                result["fit"][k] = fit[k]
    result["complete"] = step("btf-complete", completed, [dome, "btf", "complete", measured, completed, "--json", "-q"] +
                              shlex.split(a.complete_args))
    material_file = completed
    if not a.no_compress:
        result["compress"] = step("btf-compress", compressed, [dome, "btf", "compress", completed, compressed, "--json", "-q"] +
                                  shlex.split(a.compress_args))
        material_file = compressed
    novel = json.load(open(os.path.join(cap, "groundtruth", "novel.json")))
    result["views"] = []
    for v in novel["views"]:
        scene = {"meshes": [{"file": uv, "material": {"type": "btf", "file": material_file}, "horizon": "shading"}],
                 "camera": v["camera"], "environment": v["environment"],
                 "render": {"spp": a.spp, "maxDepth": 4, "seed": 1}}
        scene_path = os.path.join(work, "renders", v["name"] + ".json")
        with open(scene_path, "w") as f:
            json.dump(scene, f, indent=1)
        image = os.path.join(work, "renders", v["name"] + ".exr")
        run_measured("render-" + v["name"], [dome, "render", scene_path, "-o", image, "--png",
                                             os.path.join(work, "renders", v["name"] + ".png"), "-q"], steps)
        ref = os.path.join(cap, "groundtruth", v["image"])
        err = json.loads(run_measured("image-" + v["name"], [dome, "eval", "image", image, ref, "--mask",
                                                             os.path.join(cap, "groundtruth", v["mask"]), "--json",
                                                             "--error-map",
                                                             os.path.join(work, "renders", v["name"] + "_error.png")],
                                      steps))
        result["views"].append({"name": v["name"], "psnr_srgb": err["psnr_srgb"], "psnr_linear": err["psnr_linear"],
                                "ssim": err["ssim"], "rel_mse": err["rel_mse"]})
    result["steps"] = steps
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
