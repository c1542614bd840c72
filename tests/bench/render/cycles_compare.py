#!/usr/bin/env python3
"""Render the same scene with dome-render and Blender Cycles, and compare.

The glmark2 bunny (made z-up, smooth area-weighted vertex normals) with a
Lambert or a GGX conductor material under a blender-data HDR (rotated about z),
at 512x384, same camera, Blackman-Harris filter (width 1.5), same bounces;
Cycles with denoising, adaptive sampling, clamping and glossy blur off.

Reports, per material:
  (a) relMSE between the two high-sample references (and with the references'
      own noise, estimated from the fits below, taken out);
  (b) for each renderer, relMSE against its own reference and wall time at a
      ladder of sample counts; the time to reach a target relMSE (by default
      Cycles' at the largest count) is interpolated (or extrapolated from the
      last two points) on the measured log-log curve of relMSE against time:
      with stratified samples relMSE falls faster than 1/spp, so no 1/spp model.
      The references' own noise is estimated from a / spp_ref, a fitted as
      relMSE(s) = a / s + b over the ladder.
Timings: dome-render's whole process (mesh and map loading, BVH build, EXR
writing included); Cycles' render operator (scene sync, BVH build and EXR
writing included, Blender's start-up excluded). Both with the same thread count
in the same run. Needs only the standard library.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def look_at(eye, target, up):
    def sub(a, b): return [a[i] - b[i] for i in range(3)]
    def cross(a, b): return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    def norm(a):
        length = math.sqrt(sum(x * x for x in a))
        return [x / length for x in a]
    z = norm(sub(target, eye))
    x = norm(cross(z, up))
    y = cross(z, x)
    return [x, y, z]  # rows: world-to-camera rotation, OpenCV axes


def load_obj_as_dome_does(path, rotate_x_deg):
    """Positions merged where they coincide, rotated about x, area-weighted normals."""
    index, positions, triangles = {}, [], []
    remap = []
    with open(path) as f:
        for line in f:
            if line.startswith("v "):
                key = tuple(line.split()[1:4])
                if key not in index:
                    index[key] = len(positions)
                    positions.append([float(v) for v in key])
                remap.append(index[key])
            elif line.startswith("f "):
                ids = [remap[int(tok.split("/")[0]) - 1] for tok in line.split()[1:]]
                for k in range(1, len(ids) - 1):
                    triangles.append([ids[0], ids[k], ids[k + 1]])
    c, s = math.cos(math.radians(rotate_x_deg)), math.sin(math.radians(rotate_x_deg))
    positions = [[p[0], c * p[1] - s * p[2], s * p[1] + c * p[2]] for p in positions]
    normals = [[0.0, 0.0, 0.0] for _ in positions]
    for t in triangles:
        a, b, d = (positions[i] for i in t)
        e1 = [b[i] - a[i] for i in range(3)]
        e2 = [d[i] - a[i] for i in range(3)]
        n = [e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2], e1[0] * e2[1] - e1[1] * e2[0]]
        for i in t:
            for k in range(3):
                normals[i][k] += n[k]
    for n in normals:
        length = math.sqrt(sum(x * x for x in n)) or 1.0
        n[:] = [x / length for x in n]
    return positions, triangles, normals


def fit(points):
    """Least squares relMSE = a / s + b and time = t0 + tp * s over (spp, seconds, relMSE)."""
    def linfit(xs, ys):
        n = len(xs)
        mx, my = sum(xs) / n, sum(ys) / n
        sxx = sum((x - mx) ** 2 for x in xs)
        slope = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
        return slope, my - slope * mx
    a, b = linfit([1.0 / p[0] for p in points], [p[2] for p in points])
    tp, t0 = linfit([float(p[0]) for p in points], [p[1] for p in points])
    return a, max(b, 0.0), tp, max(t0, 0.0)


def seconds_to_reach(times, errors, target):
    """Log-log interpolation of time against relMSE along the ladder."""
    pts = sorted(zip(errors, times), reverse=True)  # falling error
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e1 <= target <= e0 or (e1, t1) == pts[-1]:
            slope = math.log(t1 / t0) / math.log(e1 / e0)
            return t0 * (target / e0) ** slope
    return pts[0][1]


def relmse(compare, ref, images):
    out = subprocess.run([compare, ref] + images, check=True, capture_output=True, text=True).stdout
    return [json.loads(line)["relMSE"] for line in out.splitlines()]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--build", default=os.path.join(HERE, "../../../build"), help="build folder with dome-render")
    ap.add_argument("--out", default="/tmp/dome-cycles", help="folder for renders and results")
    ap.add_argument("--mesh", default="/usr/share/glmark2/models/bunny.obj")
    ap.add_argument("--env", default="/usr/share/blender/datafiles/studiolights/world/forest.exr")
    ap.add_argument("--env-rotation", type=float, default=30.0, help="degrees about +z")
    ap.add_argument("--materials", default="lambert,conductor")
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--height", type=int, default=384)
    ap.add_argument("--max-depth", type=int, default=8)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--ref-spp", type=int, default=1024, help="reference samples per pixel (both renderers)")
    ap.add_argument("--ladder", default="4,8,16,32", help="sample counts timed against the reference")
    ap.add_argument("--target", type=float, default=0.0, help="relMSE to reach (default: the largest ladder count's, Cycles)")
    ap.add_argument("--blender", default="blender")
    ap.add_argument("--reuse-references", action="store_true", help="keep reference renders already in --out")
    ap.add_argument("--reuse-cycles-reference", action="store_true",
                    help="keep Cycles' reference already in --out (same Blender, same scene), render dome-render's anew")
    args = ap.parse_args()

    os.makedirs(args.out, exist_ok=True)
    dome_render = os.path.join(args.build, "render", "dome-render")
    compare = os.path.join(args.build, "tests", "bench", "render", "dome_render_compare")
    ladder = [int(s) for s in args.ladder.split(",")]
    eye, target, up, fov = [0.0, -3.4, 1.2], [0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 40.0

    positions, triangles, normals = load_obj_as_dome_does(args.mesh, 90.0)
    mesh_json = os.path.join(args.out, "mesh.json")
    with open(mesh_json, "w") as f:
        json.dump({"positions": positions, "triangles": triangles, "normals": normals}, f)

    results = {"width": args.width, "height": args.height, "refSpp": args.ref_spp, "ladder": ladder,
               "threads": args.threads, "env": args.env, "envRotation": args.env_rotation, "materials": {}}
    for material in args.materials.split(","):
        mat = {"type": "lambert", "albedo": [0.8, 0.8, 0.8]} if material == "lambert" else \
              {"type": "conductor", "f0": [1, 1, 1], "roughness": 0.3}
        scene = {
            "meshes": [{"file": args.mesh, "rotate": [90, 0, 0], "normals": "smooth", "material": mat}],
            "environment": {"file": args.env, "rotation": args.env_rotation},
            "camera": {"eye": eye, "target": target, "up": up, "fovY": fov, "width": args.width, "height": args.height},
            "render": {"maxDepth": args.max_depth, "filter": "blackman-harris", "filterRadius": 0.75},
        }
        scene_path = os.path.join(args.out, f"{material}.json")
        with open(scene_path, "w") as f:
            json.dump(scene, f, indent=1)

        def dome(spp, path):
            t0 = time.time()
            subprocess.run([dome_render, scene_path, "--spp", str(spp), "-o", path, "--quiet", "--no-aovs",
                            "--threads", str(args.threads)], check=True, stdout=subprocess.DEVNULL)
            return time.time() - t0

        def cycles(renders):
            cfg = {"maxDepth": args.max_depth, "filterRadius": 0.75, "threads": args.threads, "width": args.width,
                   "height": args.height, "env": args.env, "envRotation": args.env_rotation, "meshJson": mesh_json,
                   "material": material, "albedo": [0.8, 0.8, 0.8], "roughness": math.sqrt(0.09), "fovY": fov,
                   "R": look_at(eye, target, up), "eye": eye, "renders": renders}
            cfg_path = os.path.join(args.out, f"{material}-cycles.json")
            with open(cfg_path, "w") as f:
                json.dump(cfg, f)
            out = subprocess.run([args.blender, "-b", "--factory-startup", "--python", os.path.join(HERE, "cycles_scene.py"),
                                  "--", cfg_path], check=True, capture_output=True, text=True).stdout
            times = [json.loads(l.split(" ", 1)[1]) for l in out.splitlines() if l.startswith("CYCLES_RESULT ")]
            if len(times) != len(renders):
                sys.exit("blender did not render everything:\n" + out[-3000:])
            return [t["seconds"] for t in times]

        # Interleave the two renderers' ladders so background load hits both alike.
        d_ref = os.path.join(args.out, f"{material}-dome-ref.exr")
        c_ref = os.path.join(args.out, f"{material}-cycles-ref.exr")
        d_times, c_times = [], []
        for spp in ladder:
            d_times.append(dome(spp, os.path.join(args.out, f"{material}-dome-{spp}.exr")))
            c_times += cycles([[spp, os.path.join(args.out, f"{material}-cycles-{spp}.exr")]])
        if args.reuse_references and os.path.exists(d_ref) and os.path.exists(c_ref):
            d_ref_time = c_ref_time = None
        elif args.reuse_cycles_reference and os.path.exists(c_ref):
            d_ref_time = dome(args.ref_spp, d_ref)
            c_ref_time = None
        else:
            d_ref_time = dome(args.ref_spp, d_ref)
            c_ref_time = cycles([[args.ref_spp, c_ref]])[0]
        d_err = relmse(compare, d_ref, [os.path.join(args.out, f"{material}-dome-{s}.exr") for s in ladder])
        c_err = relmse(compare, c_ref, [os.path.join(args.out, f"{material}-cycles-{s}.exr") for s in ladder])
        da, db, dtp, dt0 = fit(list(zip(ladder, d_times, d_err)))
        ca, cb, ctp, ct0 = fit(list(zip(ladder, c_times, c_err)))
        agreement = relmse(compare, c_ref, [d_ref])[0]
        tgt = args.target or c_err[-1]
        d_to = seconds_to_reach(d_times, d_err, tgt)
        c_to = seconds_to_reach(c_times, c_err, tgt)
        r = {"agreementRelMSE": agreement,
             "agreementRelMSEWithoutReferenceNoise": max(0.0, agreement - da / args.ref_spp - ca / args.ref_spp),
             "dome": {"times": d_times, "relMSE": d_err, "refSeconds": d_ref_time, "a": da, "b": db, "secondsPerSpp": dtp,
                      "overhead": dt0},
             "cycles": {"times": c_times, "relMSE": c_err, "refSeconds": c_ref_time, "a": ca, "b": cb, "secondsPerSpp": ctp,
                        "overhead": ct0},
             "targetRelMSE": tgt, "domeSecondsToTarget": d_to, "cyclesSecondsToTarget": c_to,
             "speedup": c_to / d_to}
        results["materials"][material] = r
        print(json.dumps({material: r}), flush=True)
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(results, f, indent=1)
    for material, r in results["materials"].items():
        print(f"{material}: converged relMSE dome vs Cycles {r['agreementRelMSE']:.2e} "
              f"(references' own noise removed: {r['agreementRelMSEWithoutReferenceNoise']:.2e}); "
              f"to relMSE {r['targetRelMSE']:.2e}: dome {r['domeSecondsToTarget']:.1f} s, "
              f"Cycles {r['cyclesSecondsToTarget']:.1f} s, speed-up {r['speedup']:.2f}x")


if __name__ == "__main__":
    main()
