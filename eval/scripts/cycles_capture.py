# A dome capture rendered by Blender Cycles, not by Dome: data to test every
# stage on images another renderer made.
#
#   blender -b --factory-startup --python eval/scripts/cycles_capture.py -- \
#       --out CAPTURE [--mesh bunny.obj | --primitive sphere|torus] [options]
#
# Writes CAPTURE/ in the capture format (shared/spec/capture-format.md):
# rig.json, images/cCCC/lLLL.png (8-bit sRGB, Blender's dither) or .exr
# (linear half), and groundtruth/: surface.ply (the object in world metres),
# novel.json (novel views: camera, HDR map) and, per novel view, the Cycles
# reference render (novel_<name>.exr, linear float) and the object's pixels
# (novel_<name>_mask.png: alpha > 0.5 of a transparent-film render).
#
# Rigs: `bonn` (the spec's table, --rings N first rings, --every K keeps every
# K-th camera) or `fibonacci` (--cameras N on a golden-angle spiral over
# theta <= --max-theta), cameras at --radius metres looking at the object,
# each with its own flash --flash-offset metres above the lens. Flash
# intensities in rig.json are radiant intensities (W/sr), calibrated against
# Cycles' Watts by a render of a white Lambert plane (so a measured BTF comes
# out in the units Cycles shades with).
#
# Objects: --mesh (OBJ or PLY; --mesh-up y for y-up files such as the
# glmark2 bunny), scaled so the largest extent is --size metres, centred on
# the z axis and resting on z = 0; or a primitive. Materials: --material
# lambert (Diffuse BSDF) or glossy (Principled: --roughness, specular 0.5),
# with --texture checker (object-space 3D checker, --checker-size metres,
# two colours), noise (procedural colour noise) or none (--albedo).
# Backdrop: --backdrop black (the world emits nothing) or holder (a matte grey
# holder plate under the object, lit by the flashes as a real dome's is).
import argparse
import json
import math
import os
import struct
import sys
import time

import bpy
from mathutils import Matrix, Vector

HDR_DIR = "/usr/share/blender/datafiles/studiolights/world"


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    p = argparse.ArgumentParser(prog="cycles_capture.py")
    p.add_argument("--out", required=True)
    p.add_argument("--mesh", help="object mesh (OBJ or PLY)")
    p.add_argument("--mesh-up", default="z", choices=["y", "z"], help="the file's up axis")
    p.add_argument("--primitive", choices=["sphere", "torus", "box"], help="instead of --mesh")
    p.add_argument("--size", type=float, default=0.12, help="largest extent of the object (m)")
    p.add_argument("--float-height", type=float, default=0.0, help="lift the object above z = 0 (m)")
    p.add_argument("--rotate-z", type=float, default=0.0, help="turn the object about z (degrees)")
    p.add_argument("--material", default="lambert", choices=["lambert", "glossy"])
    p.add_argument("--roughness", type=float, default=0.35)
    p.add_argument("--texture", default="checker", choices=["checker", "noise", "none"])
    p.add_argument("--checker-size", type=float, default=0.01, help="checker cell (m)")
    p.add_argument("--albedo", type=float, nargs=3, default=[0.8, 0.8, 0.8])
    p.add_argument("--albedo2", type=float, nargs=3, default=[0.1, 0.25, 0.6], help="second checker colour")
    p.add_argument("--rig", default="bonn", choices=["bonn", "fibonacci"])
    p.add_argument("--rings", type=int, default=10, help="bonn: first N rings")
    p.add_argument("--every", type=int, default=1, help="bonn: keep every K-th camera")
    p.add_argument("--cameras", type=int, default=40, help="fibonacci: number of cameras")
    p.add_argument("--max-theta", type=float, default=75.0, help="fibonacci: lowest camera (degrees from +z)")
    p.add_argument("--radius", type=float, default=0.65)
    p.add_argument("--flash-offset", type=float, default=0.0, help="flash above the lens (m)")
    p.add_argument("--intensity", type=float, default=0.6, help="flash radiant intensity (W/sr)")
    p.add_argument("--width", type=int, default=320)
    p.add_argument("--height", type=int, default=240)
    p.add_argument("--fill", type=float, default=0.8, help="object's bounding sphere over the shorter side")
    p.add_argument("--encoding", default="srgb", choices=["srgb", "linear"])
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--bounces", type=int, default=2)
    p.add_argument("--backdrop", default="black", choices=["black", "holder"])
    p.add_argument("--pairs", default="all", choices=["all", "diagonal"])
    p.add_argument("--novel-spp", type=int, default=256)
    p.add_argument("--novel-width", type=int, default=0, help="0: the capture's width")
    p.add_argument("--novel-height", type=int, default=0, help="0: the capture's height")
    p.add_argument("--novel-distance", type=float, default=0, help="novel cameras' distance (m); 0: --radius")
    p.add_argument("--novel-maps", default="forest.exr,interior.exr", help="blender-data world maps (comma list)")
    p.add_argument("--novel-only", action="store_true", help="only the novel views (into an existing capture)")
    p.add_argument("--threads", type=int, default=0, help="0: all cores")
    p.add_argument("--seed", type=int, default=1)
    return p.parse_args(argv)


# ---- rigs -------------------------------------------------------------------
BONN_RINGS = [(0, 1, 0), (11, 6, 15), (23.5, 12, 0), (30, 12, 15), (37.5, 12, 0), (45, 18, 0),
              (52.5, 18, 7.5), (60, 24, 0), (67.5, 24, 7.5), (75, 24, 0)]


def bonn_directions(rings):
    dirs = []
    for theta, count, offset in BONN_RINGS[:rings]:
        for k in range(count):
            t, ph = math.radians(theta), math.radians(offset + 360.0 * k / count)
            dirs.append((math.sin(t) * math.cos(ph), math.sin(t) * math.sin(ph), math.cos(t)))
    return dirs


def fibonacci_directions(n, max_theta):
    # Equal-area spiral over the cap theta <= max_theta.
    zmin = math.cos(math.radians(max_theta))
    golden = math.pi * (3 - math.sqrt(5))
    dirs = []
    for i in range(n):
        z = 1 - (1 - zmin) * (i + 0.5) / n
        r = math.sqrt(max(0.0, 1 - z * z))
        dirs.append((r * math.cos(golden * i), r * math.sin(golden * i), z))
    return dirs


def look_at_rotation(eye, target, up_hint):
    # World-to-camera rotation of the OpenCV convention: rows x (right), y (down), z (forward).
    f = (Vector(target) - Vector(eye)).normalized()
    up = Vector(up_hint)
    if abs(f.dot(up)) > 0.999:
        up = Vector((0, 1, 0))
    x = f.cross(up).normalized()  # right = forward x up
    y = f.cross(x)                # down
    return [list(x), list(y), list(f)]


# ---- scene ------------------------------------------------------------------
def setup_render(a, spp, width, height):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    cy = scene.cycles
    cy.device = "CPU"
    cy.samples = spp
    cy.use_adaptive_sampling = False
    cy.use_denoising = False
    cy.max_bounces = a.bounces
    cy.diffuse_bounces = a.bounces
    cy.glossy_bounces = a.bounces
    cy.transmission_bounces = 0
    cy.transparent_max_bounces = 0
    cy.volume_bounces = 0
    cy.caustics_reflective = False
    cy.caustics_refractive = False
    cy.sample_clamp_direct = 0.0
    cy.sample_clamp_indirect = 0.0
    cy.seed = a.seed
    scene.render.use_persistent_data = True
    if a.threads > 0:
        scene.render.threads_mode = "FIXED"
        scene.render.threads = a.threads
    scene.render.resolution_x = width
    scene.render.resolution_y = height
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0
    scene.view_settings.gamma = 1
    scene.display_settings.display_device = "sRGB"
    return scene


def set_world(scene, hdr=None):
    world = scene.world or bpy.data.worlds.new("World")
    scene.world = world
    world.use_nodes = True
    nodes, links = world.node_tree.nodes, world.node_tree.links
    nodes.clear()
    bg = nodes.new("ShaderNodeBackground")
    out = nodes.new("ShaderNodeOutputWorld")
    links.new(bg.outputs["Background"], out.inputs["Surface"])
    if hdr is None:
        bg.inputs["Strength"].default_value = 0.0
        bg.inputs["Color"].default_value = (0, 0, 0, 1)
    else:
        tex = nodes.new("ShaderNodeTexEnvironment")
        tex.image = bpy.data.images.load(hdr, check_existing=True)
        tex.interpolation = "Linear"
        links.new(tex.outputs["Color"], bg.inputs["Color"])
        bg.inputs["Strength"].default_value = 1.0


def make_material(a):
    m = bpy.data.materials.new("object")
    m.use_nodes = True
    nodes, links = m.node_tree.nodes, m.node_tree.links
    nodes.clear()
    out = nodes.new("ShaderNodeOutputMaterial")
    if a.material == "lambert":
        bsdf = nodes.new("ShaderNodeBsdfDiffuse")
        bsdf.inputs["Roughness"].default_value = 0.0
        colour_input = bsdf.inputs["Color"]
        links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    else:
        bsdf = nodes.new("ShaderNodeBsdfPrincipled")
        bsdf.inputs["Roughness"].default_value = a.roughness
        bsdf.inputs["Specular"].default_value = 0.5
        colour_input = bsdf.inputs["Base Color"]
        links.new(bsdf.outputs["BSDF"], out.inputs["Surface"])
    c1, c2 = tuple(a.albedo) + (1,), tuple(a.albedo2) + (1,)
    if a.texture == "none":
        colour_input.default_value = c1
        return m
    coords = nodes.new("ShaderNodeTexCoord")
    if a.texture == "checker":
        tex = nodes.new("ShaderNodeTexChecker")
        # Blender's checker alternates at every integer of (coordinate x scale);
        # object coordinates are metres.
        tex.inputs["Scale"].default_value = 1.0 / a.checker_size
        tex.inputs["Color1"].default_value = c1
        tex.inputs["Color2"].default_value = c2
        links.new(coords.outputs["Object"], tex.inputs["Vector"])
        links.new(tex.outputs["Color"], colour_input)
    else:
        tex = nodes.new("ShaderNodeTexNoise")
        tex.inputs["Scale"].default_value = 1.0 / a.checker_size
        tex.inputs["Detail"].default_value = 4.0
        ramp = nodes.new("ShaderNodeValToRGB")
        ramp.color_ramp.elements[0].color = c2
        ramp.color_ramp.elements[1].color = c1
        links.new(coords.outputs["Object"], tex.inputs["Vector"])
        links.new(tex.outputs["Fac"], ramp.inputs["Fac"])
        links.new(ramp.outputs["Color"], colour_input)
    return m


def load_object(a):
    if a.mesh:
        ext = os.path.splitext(a.mesh)[1].lower()
        before = set(bpy.data.objects)
        if ext == ".obj":
            bpy.ops.wm.obj_import(filepath=a.mesh, forward_axis="NEGATIVE_Z" if a.mesh_up == "y" else "Y",
                                  up_axis="Y" if a.mesh_up == "y" else "Z")
        elif ext == ".ply":
            bpy.ops.import_mesh.ply(filepath=a.mesh)
        else:
            raise SystemExit("cycles_capture: " + a.mesh + ": only OBJ and PLY are read")
        objs = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
        if not objs:
            raise SystemExit("cycles_capture: " + a.mesh + ": no mesh in the file")
        obj = objs[0]
        if ext == ".ply" and a.mesh_up == "y":
            obj.rotation_euler = (math.pi / 2, 0, 0)
    elif a.primitive == "sphere":
        bpy.ops.mesh.primitive_uv_sphere_add(segments=128, ring_count=64, radius=0.5)
        obj = bpy.context.active_object
    elif a.primitive == "torus":
        bpy.ops.mesh.primitive_torus_add(major_radius=0.35, minor_radius=0.15, major_segments=128, minor_segments=48)
        obj = bpy.context.active_object
        obj.rotation_euler = (math.pi / 2, 0, 0)  # upright: its hole seen edge-on from the low rings
    elif a.primitive == "box":
        bpy.ops.mesh.primitive_cube_add(size=1.0)
        obj = bpy.context.active_object
    else:
        raise SystemExit("cycles_capture: give --mesh or --primitive")
    bpy.context.view_layer.objects.active = obj
    obj.select_set(True)
    bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)
    # Scale to --size, centre on the z axis, rest on z = 0 (or float above it).
    vs = [v.co for v in obj.data.vertices]
    lo = Vector([min(v[i] for v in vs) for i in range(3)])
    hi = Vector([max(v[i] for v in vs) for i in range(3)])
    s = a.size / max(hi - lo)
    obj.data.transform(Matrix.Translation(Vector((-(lo.x + hi.x) / 2, -(lo.y + hi.y) / 2, -lo.z))))
    obj.data.transform(Matrix.Scale(s, 4))
    obj.data.transform(Matrix.Rotation(math.radians(a.rotate_z), 4, "Z"))
    obj.data.transform(Matrix.Translation(Vector((0, 0, a.float_height))))
    for p in obj.data.polygons:
        p.use_smooth = True
    obj.data.update()
    obj.data.materials.clear()
    obj.data.materials.append(make_material(a))
    return obj


def add_holder(scene):
    bpy.ops.mesh.primitive_plane_add(size=0.5, location=(0, 0, -0.0005))
    plate = bpy.context.active_object
    m = bpy.data.materials.new("holder")
    m.use_nodes = True
    bsdf = m.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (0.18, 0.18, 0.18, 1)
    bsdf.inputs["Roughness"].default_value = 0.9
    plate.data.materials.append(m)
    return plate


def write_ply(path, obj):
    mesh = obj.data
    mesh.calc_loop_triangles()
    with open(path, "wb") as f:
        header = ("ply\nformat binary_little_endian 1.0\nelement vertex %d\nproperty float x\nproperty float y\n"
                  "property float z\nelement face %d\nproperty list uchar int vertex_indices\nend_header\n"
                  % (len(mesh.vertices), len(mesh.loop_triangles)))
        f.write(header.encode())
        for v in mesh.vertices:
            f.write(struct.pack("<3f", *v.co))
        for t in mesh.loop_triangles:
            f.write(struct.pack("<B3i", 3, *t.vertices))


def camera_object(scene):
    cam_data = bpy.data.cameras.new("cam")
    cam = bpy.data.objects.new("cam", cam_data)
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam_data.clip_start = 0.01
    cam_data.clip_end = 100
    return cam


def place_camera(cam, K, R, t, width, height):
    # OpenCV world-to-camera (R, t) to Blender's camera-to-world, whose camera
    # looks down -z with +y up: flip the y and z axes.
    Rm = Matrix(R)
    centre = -(Rm.transposed() @ Vector(t))
    cam_to_world = Rm.transposed() @ Matrix(((1, 0, 0), (0, -1, 0), (0, 0, -1)))
    m = cam_to_world.to_4x4()
    m.translation = centre
    cam.matrix_world = m
    d = cam.data
    d.sensor_fit = "HORIZONTAL" if width >= height else "VERTICAL"
    d.sensor_width = 36.0
    d.sensor_height = 36.0
    big = max(width, height)
    d.lens = K[0][0] * 36.0 / big
    # Principal point: Blender's optical axis meets the image centre, which is
    # ((W-1)/2, (H-1)/2) in the spec's pixel-centre coordinates.
    d.shift_x = -(K[0][2] - (width - 1) / 2) / big
    d.shift_y = (K[1][2] - (height - 1) / 2) / big


def calibrate_watts_per_intensity(a):
    """Radiant intensity (W/sr) of a Cycles point light of 1 W, read off a
    render of a white Lambert plane 1 m below it (L = I / (pi d^2))."""
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_plane_add(size=20, location=(0, 0, -10))
    plane = bpy.context.active_object
    m = bpy.data.materials.new("white")
    m.use_nodes = True
    nodes = m.node_tree.nodes
    nodes.clear()
    d = nodes.new("ShaderNodeBsdfDiffuse")
    d.inputs["Color"].default_value = (1, 1, 1, 1)
    o = nodes.new("ShaderNodeOutputMaterial")
    m.node_tree.links.new(d.outputs["BSDF"], o.inputs["Surface"])
    plane.data.materials.append(m)
    light = bpy.data.lights.new("calib", "POINT")
    light.energy = 1.0
    light.shadow_soft_size = 0.0
    lo = bpy.data.objects.new("calib", light)
    scene.collection.objects.link(lo)
    lo.location = (0, 0, -9)
    cam = camera_object(scene)
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 0.01
    cam.location = (0, 0, -8.5)
    saved = (scene.render.resolution_x, scene.render.resolution_y, scene.cycles.samples, scene.cycles.max_bounces)
    scene.render.resolution_x = scene.render.resolution_y = 4
    scene.cycles.samples = 16
    scene.cycles.max_bounces = 0
    path = os.path.join(a.out, ".calibration.exr")
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_depth = "32"
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(path)
    px = list(img.pixels)
    value = sum(px[i] for i in range(0, len(px), 4)) / (len(px) / 4)
    bpy.data.images.remove(img)
    os.remove(path)
    for obj in (plane, lo, cam):
        bpy.data.objects.remove(obj, do_unlink=True)
    scene.render.resolution_x, scene.render.resolution_y, scene.cycles.samples, scene.cycles.max_bounces = saved
    return value * math.pi  # W/sr per W, at d = 1 m


def main():
    a = parse_args()
    os.makedirs(os.path.join(a.out, "groundtruth"), exist_ok=True)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = setup_render(a, a.spp, a.width, a.height)
    set_world(scene, None)
    intensity_per_watt = calibrate_watts_per_intensity(a)
    obj = load_object(a)
    write_ply(os.path.join(a.out, "groundtruth", "surface.ply"), obj)
    if a.backdrop == "holder":
        add_holder(scene)

    vs = [obj.matrix_world @ v.co for v in obj.data.vertices]
    centre = sum(vs, Vector()) / len(vs)
    bound = max((v - centre).length for v in vs)
    dirs = bonn_directions(a.rings)[::a.every] if a.rig == "bonn" else fibonacci_directions(a.cameras, a.max_theta)
    focal = 0.5 * a.fill * min(a.width, a.height) / math.tan(math.asin(min(0.99, bound / a.radius)))
    cameras, lights = [], []
    for i, d in enumerate(dirs):
        eye = centre + a.radius * Vector(d)
        R = look_at_rotation(eye, centre, (0, 0, 1))
        t = list(-(Matrix(R) @ eye))
        K = [[focal, 0, (a.width - 1) / 2], [0, focal, (a.height - 1) / 2], [0, 0, 1]]
        cameras.append({"id": i, "width": a.width, "height": a.height, "K": K, "distortion": [0, 0, 0, 0, 0],
                        "R": R, "t": t, "flash": i})
        up_image = -Vector(R[1])  # the image's up direction in the world
        pos = eye + a.flash_offset * up_image
        lights.append({"id": i, "type": "point", "position": list(pos), "intensity": [a.intensity] * 3})
    ext = "png" if a.encoding == "srgb" else "exr"
    rig = {"format": "dome-capture", "version": 1, "name": "cycles-" + (os.path.basename(a.mesh or a.primitive)),
           "cameras": cameras, "lights": lights,
           "images": {"pattern": "images/c{camera:03}/l{light:03}." + ext, "encoding": a.encoding, "scale": 1.0},
           "generator": {"renderer": "Blender " + bpy.app.version_string + " Cycles", "arguments": vars(a)}}

    cam = camera_object(scene)
    light_data = bpy.data.lights.new("flash", "POINT")
    light_data.shadow_soft_size = 0.0
    light_data.energy = a.intensity / intensity_per_watt
    flash = bpy.data.objects.new("flash", light_data)
    scene.collection.objects.link(flash)
    settings = scene.render.image_settings
    if a.encoding == "srgb":
        settings.file_format, settings.color_mode, settings.color_depth = "PNG", "RGB", "8"
        scene.view_settings.view_transform = "Standard"
    else:
        settings.file_format, settings.color_mode, settings.color_depth = "OPEN_EXR", "RGB", "16"
        settings.exr_codec = "ZIP"
        scene.view_settings.view_transform = "Standard"  # EXR output stays linear scene values
    start, done = time.time(), 0
    total = 0 if a.novel_only else len(cameras) * (len(lights) if a.pairs == "all" else 1)
    for c in [] if a.novel_only else cameras:
        place_camera(cam, c["K"], c["R"], c["t"], a.width, a.height)
        for l in lights if a.pairs == "all" else [lights[c["flash"]]]:
            flash.location = l["position"]
            scene.render.filepath = os.path.join(a.out, "images", "c%03d" % c["id"], "l%03d.%s" % (l["id"], ext))
            bpy.ops.render.render(write_still=True)
            done += 1
            if done % 20 == 0 or done == total:
                el = time.time() - start
                print("cycles_capture: %d / %d images, %.0f s, about %.0f s left" % (done, total, el, el / done * (total - done)),
                      file=sys.stderr, flush=True)
    if not a.novel_only:
        with open(os.path.join(a.out, "rig.json"), "w") as f:
            json.dump(rig, f, indent=1)

    # Novel views under HDR maps: cameras between the rig's, at the rig's
    # distance and resolution (the capture's pixel footprint on the object).
    a.novel_width = a.novel_width or a.width
    a.novel_height = a.novel_height or a.height
    distance = a.novel_distance or a.radius
    flash.hide_render = True
    novel = {"views": []}
    scene.cycles.samples = a.novel_spp
    scene.cycles.max_bounces = max(a.bounces, 4)
    scene.cycles.diffuse_bounces = scene.cycles.glossy_bounces = max(a.bounces, 4)
    scene.render.resolution_x, scene.render.resolution_y = a.novel_width, a.novel_height
    settings.file_format, settings.color_mode, settings.color_depth = "OPEN_EXR", "RGBA", "32"
    # The capture's focal length scaled to the novel size and distance.
    fov_y = 2 * math.degrees(math.atan(0.5 * a.novel_height / (focal * a.novel_height / a.height * distance / a.radius)))
    for k, (theta, phi) in enumerate([(40.0, 22.0), (62.0, 200.0)]):
        eye = centre + distance * Vector((math.sin(math.radians(theta)) * math.cos(math.radians(phi)),
                                                math.sin(math.radians(theta)) * math.sin(math.radians(phi)),
                                                math.cos(math.radians(theta))))
        f = 0.5 * a.novel_height / math.tan(math.radians(fov_y) / 2)
        R = look_at_rotation(eye, centre, (0, 0, 1))
        K = [[f, 0, (a.novel_width - 1) / 2], [0, f, (a.novel_height - 1) / 2], [0, 0, 1]]
        place_camera(cam, K, R, list(-(Matrix(R) @ eye)), a.novel_width, a.novel_height)
        for hdr in a.novel_maps.split(","):
            name = "v%d_%s" % (k, os.path.splitext(hdr)[0])
            set_world(scene, os.path.join(HDR_DIR, hdr))
            scene.render.film_transparent = False
            scene.render.filepath = os.path.join(a.out, "groundtruth", "novel_%s.exr" % name)
            bpy.ops.render.render(write_still=True)
            novel["views"].append({"name": name, "image": "novel_%s.exr" % name, "mask": "novel_v%d_mask.png" % k,
                                   "camera": {"eye": list(eye), "target": list(centre), "up": [0, 0, 1], "fovY": fov_y,
                                              "width": a.novel_width, "height": a.novel_height},
                                   "environment": {"file": os.path.join(HDR_DIR, hdr)}})
        # The object's pixels: alpha of a transparent-film render, above one half.
        scene.render.film_transparent = True
        scene.cycles.samples = 16
        scene.render.filepath = os.path.join(a.out, "groundtruth", ".alpha.exr")
        bpy.ops.render.render(write_still=True)
        img = bpy.data.images.load(scene.render.filepath)
        px = list(img.pixels)
        mask = bpy.data.images.new("mask", a.novel_width, a.novel_height)
        vals = []
        for i in range(0, len(px), 4):
            v = 1.0 if px[i + 3] > 0.5 else 0.0
            vals += [v, v, v, 1.0]
        mask.pixels = vals
        mask.filepath_raw = os.path.join(a.out, "groundtruth", "novel_v%d_mask.png" % k)
        mask.file_format = "PNG"
        mask.save()
        bpy.data.images.remove(img)
        os.remove(scene.render.filepath)
        scene.cycles.samples = a.novel_spp
    with open(os.path.join(a.out, "groundtruth", "novel.json"), "w") as f:
        json.dump(novel, f, indent=1)
    print(json.dumps({"images": total, "seconds": time.time() - start, "cameras": len(cameras),
                      "watts_per_w_sr": 1 / intensity_per_watt}))


main()
