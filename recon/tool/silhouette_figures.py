#!/usr/bin/python3
# The figures of recon/README.md's silhouette table for one capture with a
# ground-truth mesh (eval/scripts/cycles_capture.py makes such captures):
# `dome-recon hull` on its defaults, its masks against the true masks
# (true_masks.py), and the hull against the ground truth (`dome-eval geom
# --rig`), beside the hull carved from the true masks. One JSON line on
# stdout; the work files go to OUT.
#
#   /usr/bin/python3 recon/tool/silhouette_figures.py CAPTURE OUT [--build build] [-- extra dome-recon options]
import argparse
import json
import os
import subprocess
import sys

here = os.path.dirname(os.path.abspath(__file__))


def run(args):
    return subprocess.run(args, check=True, capture_output=True, text=True).stdout


def geom(build, mesh, capture):
    out = json.loads(run([os.path.join(build, "eval", "dome-eval"), "geom", mesh,
                          os.path.join(capture, "groundtruth", "surface.ply"), "--rig", capture, "--json", "-q"]))
    return {"chamferMm": 1000 * out["chamfer_l1"], "hausdorff95Mm": 1000 * out["hausdorff_95"],
            "fScore": out["f_score"], "precision": out["precision"], "recall": out["recall"],
            "volumeRatio": out["exact_volume_reconstruction"] / out["exact_volume_ground_truth"]}


def main():
    argv = sys.argv[1:]
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[:argv.index("--")] if "--" in argv else argv
    p = argparse.ArgumentParser(prog="silhouette_figures.py")
    p.add_argument("capture")
    p.add_argument("out")
    p.add_argument("--build", default="build")
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    recon = os.path.join(a.build, "recon", "dome-recon")
    true_dir, masks = os.path.join(a.out, "true"), os.path.join(a.out, "masks")
    truth_script = os.path.join(here, "true_masks.py")
    run([sys.executable, truth_script, a.capture, true_dir])
    hull = json.loads(run([recon, "hull", a.capture, "--out", os.path.join(a.out, "hull.ply"), "--masks-out", masks,
                           "--json", "-q"] + extra))
    compare = json.loads(run([sys.executable, truth_script, a.capture, true_dir, "--compare", masks]))
    run([recon, "hull", a.capture, "--masks", true_dir, "--out", os.path.join(a.out, "hull_true.ply"), "-q"])
    with open(os.path.join(a.capture, "rig.json")) as f:
        rig = json.load(f)
    t = hull["thresholds"]
    lights = sorted({c["lights"] for c in t["cameras"]})
    row = {"capture": os.path.basename(os.path.normpath(a.capture)), "cameras": len(rig["cameras"]),
           "kept": hull["cameras"], "lights": lights,
           "threshold": {"min": t["min"], "median": t["median"], "max": t["max"]},
           "pooledNoise": [c["camera"] for c in t["cameras"] if c.get("pooledNoise")],
           "holder": {"present": t["holder"]["present"], "share": round(t["holder"]["share"], 3),
                      "ratio": t["holder"]["ratio"]},
           "masks": {"iou": compare["iou"], "minCameraIou": compare["minCameraIou"],
                     "worstDistancePx": compare["worstDistancePx"], "surfaceInside": compare["surfaceInside"]},
           "hull": geom(a.build, os.path.join(a.out, "hull.ply"), a.capture),
           "hullTrueMasks": geom(a.build, os.path.join(a.out, "hull_true.ply"), a.capture)}
    print(json.dumps(row))


main()
