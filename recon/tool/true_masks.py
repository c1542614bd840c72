#!/usr/bin/python3
# True silhouettes of a capture with a ground-truth mesh: every rig camera's
# pixels whose centre the mesh covers (the union of its projected triangles;
# the mesh is closed, so this is the object's silhouette). Written as
# OUT/c<id:03>.png (8-bit, 255 inside), the layout `dome-recon --masks` reads.
# With --compare MASKS it prints, per camera and over all, the IoU of MASKS
# against the truth and the worst distance (px) of a wrong pixel from the true
# boundary, as JSON.
#
#   /usr/bin/python3 recon/tool/true_masks.py CAPTURE OUT [--mesh PLY] [--compare MASKS]
#
# --mesh defaults to CAPTURE/groundtruth/surface.ply (binary little-endian
# PLY of float x y z and triangle lists, as eval/scripts/cycles_capture.py
# writes it). Needs numpy and PIL (Debian's python3-numpy, python3-pil).
import argparse
import json
import os
import sys

import numpy as np
from PIL import Image


def read_ply(path):
    with open(path, "rb") as f:
        data = f.read()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().split("\n")
    if "format binary_little_endian 1.0" not in header:
        raise SystemExit(path + ": only binary little-endian PLY is read")
    nv = nf = 0
    props = []
    for line in header:
        w = line.split()
        if w[:2] == ["element", "vertex"]:
            nv, current = int(w[2]), "vertex"
        elif w[:2] == ["element", "face"]:
            nf, current = int(w[2]), "face"
        elif w[:1] == ["property"] and current == "vertex":
            props.append(w[1])
    sizes = {"float": 4, "double": 8, "uchar": 1, "int": 4, "uint": 4}
    stride = sum(sizes[p] for p in props)
    vbytes = np.frombuffer(data, np.uint8, nv * stride, end).reshape(nv, stride)
    if props[:3] != ["float"] * 3:
        raise SystemExit(path + ": vertices must start with float x y z")
    verts = vbytes[:, :12].copy().view("<f4").reshape(nv, 3).astype(np.float64)
    faces = np.frombuffer(data, np.uint8, nf * 13, end + nv * stride).reshape(nf, 13)
    if not (faces[:, 0] == 3).all():
        raise SystemExit(path + ": faces must be triangles (uchar count, int indices)")
    tris = faces[:, 1:].copy().view("<i4").reshape(nf, 3)
    return verts, tris


def project(cam, X):
    R, t, K = np.array(cam["R"]), np.array(cam["t"]), np.array(cam["K"])
    c = X @ R.T + t
    z = c[:, 2]
    x, y = c[:, 0] / z, c[:, 1] / z
    k1, k2, p1, p2, k3 = cam.get("distortion", [0] * 5)
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    u = K[0, 0] * xd + K[0, 1] * yd + K[0, 2]
    v = K[1, 1] * yd + K[1, 2]
    return np.stack([u, v], 1), z


def rasterise(cam, verts, tris):
    w, h = cam["width"], cam["height"]
    uv, z = project(cam, verts)
    keep = (z[tris] > 0).all(1)
    if not keep.all():
        raise SystemExit("camera %d: the mesh crosses the camera plane" % cam["id"])
    mask = np.zeros((h, w), bool)
    a, b, c = uv[tris[:, 0]], uv[tris[:, 1]], uv[tris[:, 2]]
    lo = np.floor(np.minimum(np.minimum(a, b), c)).astype(int)
    hi = np.ceil(np.maximum(np.maximum(a, b), c)).astype(int)
    lo = np.maximum(lo, 0)
    hi = np.minimum(hi, [w - 1, h - 1])
    span = (hi - lo).max(1) + 1
    area = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    ok = (span > 0) & (area != 0)
    # Triangles in groups by the size of their pixel box: each group tests a
    # k x k grid of candidate pixel centres per triangle at once.
    for k in (2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 4096):
        sel = np.nonzero(ok & (span <= k) & (span > k // 2 if k > 2 else True))[0]
        for s0 in range(0, len(sel), max(1, 2_000_000 // (k * k))):
            idx = sel[s0:s0 + max(1, 2_000_000 // (k * k))]
            gx, gy = np.meshgrid(np.arange(k), np.arange(k))
            px = lo[idx, 0, None] + gx.ravel()[None, :]
            py = lo[idx, 1, None] + gy.ravel()[None, :]
            A, B, C = a[idx, None, :], b[idx, None, :], c[idx, None, :]
            sgn = np.sign(area[idx])[:, None]

            def edge(P, Q):
                return ((Q[..., 0] - P[..., 0]) * (py - P[..., 1]) - (Q[..., 1] - P[..., 1]) * (px - P[..., 0])) * sgn

            inside = (edge(A, B) >= 0) & (edge(B, C) >= 0) & (edge(C, A) >= 0)
            inside &= (px <= hi[idx, 0, None]) & (py <= hi[idx, 1, None])
            mask[py[inside], px[inside]] = True
    return mask


def surface_samples(verts, tris, count, seed=5):
    # Area-weighted points on the mesh (numpy's generator with a fixed seed).
    rng = np.random.default_rng(seed)
    a, b, c = verts[tris[:, 0]], verts[tris[:, 1]], verts[tris[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    f = rng.choice(len(tris), count, p=area / area.sum())
    u, v = rng.random(count), rng.random(count)
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    return a[f] + u[:, None] * (b[f] - a[f]) + v[:, None] * (c[f] - a[f])


def contained(cams, masks, points):
    # A point is in the visual hull of the masks when every camera sees it
    # inside its mask (the carver's definition: pixel floor(u + 0.5), in
    # front of the camera, inside the frame).
    inside = np.ones(len(points), bool)
    for cam, mask in zip(cams, masks):
        uv, z = project(cam, points)
        x, y = np.floor(uv[:, 0] + 0.5).astype(int), np.floor(uv[:, 1] + 0.5).astype(int)
        ok = (z > 0) & (x >= 0) & (y >= 0) & (x < cam["width"]) & (y < cam["height"])
        hit = np.zeros(len(points), bool)
        hit[ok] = mask[y[ok], x[ok]]
        inside &= hit
    return inside


def write_png(path, mask):
    tmp = path + ".tmp.png"
    Image.fromarray(mask.astype(np.uint8) * 255, "L").save(tmp)
    os.replace(tmp, path)


def read_mask(path):
    # Inside where the first channel is above half its maximum, as dome-recon reads masks.
    v = np.asarray(Image.open(path).convert("RGB"))[:, :, 0].astype(np.int32)
    return v > v.max() / 2 if v.max() > 0 else v > 0


def distance_to_other_class(truth, cap=64):
    # Chessboard distance (px) of every pixel from the nearest pixel of the
    # other true class: 1 on either side of the true boundary (cap: farther).
    dist = np.full(truth.shape, cap, np.int32)
    for cls in (False, True):
        reached = truth != cls
        for d in range(1, cap):
            grown = reached.copy()
            grown[1:] |= reached[:-1]
            grown[:-1] |= reached[1:]
            wide = grown.copy()
            wide[:, 1:] |= grown[:, :-1]
            wide[:, :-1] |= grown[:, 1:]
            dist[wide & ~reached] = d
            reached = wide
            if reached.all():
                break
    return dist


def main():
    p = argparse.ArgumentParser(prog="true_masks.py")
    p.add_argument("capture")
    p.add_argument("out")
    p.add_argument("--mesh")
    p.add_argument("--compare", help="masks folder to measure against the truth")
    a = p.parse_args()
    with open(os.path.join(a.capture, "rig.json")) as f:
        rig = json.load(f)
    verts, tris = read_ply(a.mesh or os.path.join(a.capture, "groundtruth", "surface.ply"))
    os.makedirs(a.out, exist_ok=True)
    report = {"cameras": []}
    inter = union = 0
    worst = 0
    tested = []
    for cam in rig["cameras"]:
        truth = rasterise(cam, verts, tris)
        write_png(os.path.join(a.out, "c%03d.png" % cam["id"]), truth)
        if a.compare:
            path = os.path.join(a.compare, "c%03d.png" % cam["id"])
            if not os.path.exists(path):
                report["cameras"].append({"id": cam["id"], "missing": True})
                continue
            test = read_mask(path)
            tested.append((cam, test))
            i, u = int((test & truth).sum()), int((test | truth).sum())
            wrong = test != truth
            far = int(distance_to_other_class(truth)[wrong].max()) if wrong.any() else 0
            inter, union, worst = inter + i, union + u, max(worst, far)
            report["cameras"].append({"id": cam["id"], "iou": i / u if u else 1.0, "wrongPixels": int(wrong.sum()),
                                      "worstDistancePx": far})
    if a.compare:
        # Points of the object above the holder plane z = 0 (below it the
        # grid box, not a silhouette, bounds the hull).
        points = surface_samples(verts, tris, 20000)
        points = points[points[:, 2] > 1e-4]
        inside = contained([c for c, _ in tested], [m for _, m in tested], points)
        report["surfaceInside"] = float(inside.mean())
        ious = [c["iou"] for c in report["cameras"] if "iou" in c]
        report.update({"iou": inter / union if union else 1.0, "minCameraIou": min(ious) if ious else None,
                       "worstDistancePx": worst,
                       "missing": [c["id"] for c in report["cameras"] if c.get("missing")]})
        print(json.dumps({k: v for k, v in report.items() if k != "cameras"}))
        worst_cams = sorted((c for c in report["cameras"] if "iou" in c), key=lambda c: c["iou"])[:3]
        print("worst cameras: " + ", ".join("%d (IoU %.4f, %d px wrong, %d px out)" %
                                            (c["id"], c["iou"], c["wrongPixels"], c["worstDistancePx"])
                                            for c in worst_cams), file=sys.stderr)


main()
