# Run inside Blender 3.4 (blender -b --factory-startup --python cycles_scene.py -- CONFIG.json):
# builds the comparison scene in Cycles exactly as cycles_compare.py describes
# it to dome-render, renders it at each sample count and prints one JSON line
# per render with the time of the render operator (Blender's start-up excluded).
import bpy
import json
import math
import sys
import time

from mathutils import Matrix

cfg = json.load(open(sys.argv[sys.argv.index("--") + 1]))
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.engine = "CYCLES"
cy = scene.cycles
cy.device = "CPU"
cy.use_adaptive_sampling = False
cy.use_denoising = False
cy.sample_clamp_direct = 0.0
cy.sample_clamp_indirect = 0.0
cy.blur_glossy = 0.0
cy.caustics_reflective = True
cy.caustics_refractive = True
bounces = cfg["maxDepth"] - 1  # dome's maxDepth counts path vertices; Cycles counts bounces after the first hit
cy.max_bounces = bounces
cy.diffuse_bounces = bounces
cy.glossy_bounces = bounces
cy.transmission_bounces = bounces
cy.transparent_max_bounces = bounces
cy.volume_bounces = 0
cy.min_light_bounces = 0
cy.pixel_filter_type = "BLACKMAN_HARRIS"
cy.filter_width = 2 * cfg["filterRadius"]
cy.seed = 1
scene.render.threads_mode = "FIXED"
scene.render.threads = cfg["threads"]
scene.render.resolution_x = cfg["width"]
scene.render.resolution_y = cfg["height"]
scene.render.resolution_percentage = 100
scene.render.film_transparent = False
scene.view_settings.view_transform = "Standard"
scene.view_settings.look = "None"
scene.view_settings.exposure = 0
scene.view_settings.gamma = 1
scene.render.image_settings.file_format = "OPEN_EXR"
scene.render.image_settings.color_depth = "32"
scene.render.image_settings.exr_codec = "ZIP"

# World: the lat-long map, rotated about z like dome's "rotation" (a feature
# at d moves to Rz(rotation) d, so the lookup direction is Rz(-rotation) d).
world = bpy.data.worlds.new("World")
scene.world = world
world.use_nodes = True
world.cycles.sampling_method = "AUTOMATIC"
nodes, links = world.node_tree.nodes, world.node_tree.links
nodes.clear()
coords = nodes.new("ShaderNodeTexCoord")
mapping = nodes.new("ShaderNodeMapping")
mapping.vector_type = "POINT"
mapping.inputs["Rotation"].default_value = (0, 0, -math.radians(cfg["envRotation"]))
tex = nodes.new("ShaderNodeTexEnvironment")
tex.image = bpy.data.images.load(cfg["env"])
tex.interpolation = "Linear"
tex.projection = "EQUIRECTANGULAR"
background = nodes.new("ShaderNodeBackground")
background.inputs["Strength"].default_value = 1.0
out = nodes.new("ShaderNodeOutputWorld")
links.new(coords.outputs["Generated"], mapping.inputs["Vector"])
links.new(mapping.outputs["Vector"], tex.inputs["Vector"])
links.new(tex.outputs["Color"], background.inputs["Color"])
links.new(background.outputs["Background"], out.inputs["Surface"])

# The mesh, with the very vertex normals dome-render shades with.
mesh = json.load(open(cfg["meshJson"]))
me = bpy.data.meshes.new("mesh")
me.from_pydata(mesh["positions"], [], mesh["triangles"])
me.update()
for p in me.polygons:
    p.use_smooth = True
me.use_auto_smooth = True
me.normals_split_custom_set_from_vertices(mesh["normals"])
obj = bpy.data.objects.new("mesh", me)
scene.collection.objects.link(obj)

mat = bpy.data.materials.new("material")
mat.use_nodes = True
mn, ml = mat.node_tree.nodes, mat.node_tree.links
mn.clear()
mout = mn.new("ShaderNodeOutputMaterial")
if cfg["material"] == "lambert":
    bsdf = mn.new("ShaderNodeBsdfDiffuse")
    bsdf.inputs["Color"].default_value = (*cfg["albedo"], 1)
    bsdf.inputs["Roughness"].default_value = 0.0
else:  # GGX conductor with F = 1 (dome: Schlick F0 = 1)
    bsdf = mn.new("ShaderNodeBsdfGlossy")
    bsdf.distribution = "GGX"
    bsdf.inputs["Color"].default_value = (1, 1, 1, 1)
    bsdf.inputs["Roughness"].default_value = cfg["roughness"]
ml.new(bsdf.outputs["BSDF"], mout.inputs["Surface"])
me.materials.append(mat)

# Camera: dome's world-to-camera R (OpenCV axes: x right, y down, z forward);
# Blender's camera looks down its -z with +y up.
cam = bpy.data.cameras.new("camera")
cam.sensor_fit = "VERTICAL"
cam.angle_y = math.radians(cfg["fovY"])
cam.clip_start = 1e-3
cam_obj = bpy.data.objects.new("camera", cam)
R = cfg["R"]  # rows
eye = cfg["eye"]
m = Matrix.Identity(4)
for i in range(3):
    m[i][0] = R[0][i]
    m[i][1] = -R[1][i]
    m[i][2] = -R[2][i]
    m[i][3] = eye[i]
cam_obj.matrix_world = m
scene.collection.objects.link(cam_obj)
scene.camera = cam_obj

for spp, path in cfg["renders"]:
    cy.samples = spp
    scene.render.filepath = path
    t0 = time.time()
    bpy.ops.render.render(write_still=True)
    print("CYCLES_RESULT " + json.dumps({"spp": spp, "seconds": time.time() - t0, "path": path}), flush=True)
