"""Renders a rigged hand posed per grasp type: what the landmark model reads from a known pose.

Run inside Blender (Debian 12's blender 3.4; Cycles on the CPU):

    blender -b -P tools/render_grasp_hands.py -- --hand DIR/right.glb --out OUT \
        [--per-type 25] [--plan large_diameter=250,parallel_extension=250,...] \
        [--size 224] [--samples 12] [--seed 1] [--objects 0.8] [--threads 2]

The hand is the WebXR generic hand (`npm pack @webxr-input-profiles/assets`, then
`dist/profiles/generic-hand/right.glb`; MIT licence, rigged and skinned on the 25 WebXR joints).
Each image's pose is drawn by tools/train_grasp_head.py's own sampler (`sample_true_pose` over
its SPECS, the thumb placed by its `place_thumb` where a type opposes it), on a skeleton measured
from the rig itself, so that the thumb meets the fingers on the mesh that is rendered. The
landmarks that pose gives are retargeted onto the rig bone by bone: each bone is turned so that
it points from its joint to the next as the posed skeleton does (the importer leaves the bones
unparented, so each bone's pose is set on its own, in armature space).

Where the type grasps an object, a primitive of a random plain colour is put where the posed
hand holds it, so that it hides fingers as real objects do: a cylinder along the palm's width
for the diameters, wraps and hooks (its radius from the circle through the middle finger's
joints), a box between the thumb and finger pads for parallel extension and the other flat
grips, a sphere through the fingertips for the spheres and disks. `--objects` is the share of
images that get one.

The camera is orthographic (a hand seen from a few metres has no perspective to speak of),
mostly facing the palm or the back of the hand, up to 70 degrees off it, some from the side, the
hand turned in the image plane; one sun and an even grey world of random strengths light it;
the skin is a random tone. Images are RGBA PNGs with a transparent background:
tools/read_render_features.py puts them on a plain or noisy background, whole or pasted small
into a 640x480 frame, as the landmark model is to read them. Writes OUT/NNNNN.png and
OUT/labels.csv (file,grasp), and OUT/poses.npz (the true joint angles of each image).
"""

import numpy as np

np.bool = bool  # Blender 3.4's glTF importer still uses np.bool, which Debian's numpy removed.

import argparse  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import bpy  # noqa: E402
from mathutils import Matrix, Quaternion, Vector  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train_grasp_head as head  # noqa: E402

FINGER_BONES = ["metacarpal", "phalanx-proximal", "phalanx-intermediate", "phalanx-distal", "tip"]
THUMB_BONES = ["metacarpal", "phalanx-proximal", "phalanx-distal", "tip"]
# MediaPipe landmark of each bone's head (the joint it turns about).
JOINT_OF_BONE = {"wrist": 0, "thumb-metacarpal": 1, "thumb-phalanx-proximal": 2,
                 "thumb-phalanx-distal": 3, "thumb-tip": 4}
for _f, (_m, _p, _d, _t) in zip(head.FINGERS, head.FINGER_JOINTS):
    JOINT_OF_BONE.update({f"{_f}-finger-phalanx-proximal": _m,
                          f"{_f}-finger-phalanx-intermediate": _p,
                          f"{_f}-finger-phalanx-distal": _d, f"{_f}-finger-tip": _t})
# The bone each posed bone points at: metacarpal -> proximal -> (intermediate) -> distal -> tip.
CHILD = {"thumb-metacarpal": "thumb-phalanx-proximal",
         "thumb-phalanx-proximal": "thumb-phalanx-distal", "thumb-phalanx-distal": "thumb-tip"}
for _f in head.FINGERS:
    _chain = [f"{_f}-finger-{b}" for b in FINGER_BONES]
    CHILD.update({a: b for a, b in zip(_chain[1:-1], _chain[2:])})

# Radius ranges (m): a bottle, a mug's body, a handle, a pen-sized tool.
CYLINDER_TYPES = {"large_diameter": (0.030, 0.050), "medium_wrap": (0.017, 0.026),
                  "adducted_thumb": (0.017, 0.026), "small_diameter": (0.009, 0.015),
                  "light_tool": (0.008, 0.013), "fixed_hook": (0.008, 0.018),
                  "index_finger_extension": (0.012, 0.018), "distal_type": (0.010, 0.016)}
BOX_TYPES = {"parallel_extension", "extension_type", "palmar_pinch", "prismatic_4_finger",
             "prismatic_3_finger", "prismatic_2_finger", "lateral", "lateral_tripod",
             "adduction_grip", "ventral", "stick", "palmar"}
SPHERE_TYPES = {"power_disk", "power_sphere", "precision_disk", "precision_sphere",
                "sphere_4_finger", "sphere_3_finger", "tripod", "quadpod"}
SKIN = np.array([[0.93, 0.78, 0.69], [0.87, 0.68, 0.57], [0.76, 0.57, 0.45],
                 [0.62, 0.44, 0.33], [0.45, 0.30, 0.21], [0.30, 0.19, 0.13]])


def parse_args():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    parser = argparse.ArgumentParser(prog="render_grasp_hands.py",
                                     description=__doc__.split("\n")[0])
    parser.add_argument("--hand", required=True, help="the WebXR generic hand, right.glb")
    parser.add_argument("--out", required=True)
    parser.add_argument("--per-type", type=int, default=25,
                        help="images of each type not in --plan")
    parser.add_argument("--plan", default="", help="type=count,... overriding --per-type")
    parser.add_argument("--size", type=int, default=224)
    parser.add_argument("--samples", type=int, default=12)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--objects", type=float, default=0.8, help="share of images with an object")
    parser.add_argument("--threads", type=int, default=2)
    return parser.parse_args(argv)


def plan_counts(args):
    counts = {t: args.per_type for t in head.TAXONOMY}
    for item in filter(None, args.plan.split(",")):
        name, count = item.split("=")
        if name not in counts:
            raise SystemExit(f"--plan: unknown grasp type {name!r}")
        counts[name] = int(count)
    return counts


# ---------------------------------------------------------------------------------------------
# The rig and the simulator's hand frame


def palm_frame(rest):
    """Origin and axes (x radial, y distal, z palmar: the simulator's frame) of the rig's palm."""
    wrist = rest["wrist"]
    distal = (rest["middle-finger-phalanx-proximal"] - wrist).normalized()
    across = rest["index-finger-phalanx-proximal"] - rest["pinky-finger-phalanx-proximal"]
    radial = (across - across.dot(distal) * distal).normalized()
    palmar = radial.cross(distal)  # a right hand: radial x distal points out of the palm
    return wrist, Matrix((radial, distal, palmar)).transposed()


def rig_geometry(rest, origin, axes):
    """The simulator's geometry dict (one hand) measured from the rig, in the palm frame."""
    to_palm = axes.transposed()

    def at(name):
        return np.array(to_palm @ (rest[name] - origin))

    mcp, phalanges = [], []
    for f in head.FINGERS:
        chain = [at(f"{f}-finger-{b}") for b in FINGER_BONES[1:]]
        mcp.append(chain[0])
        phalanges.append([np.linalg.norm(b - a) for a, b in zip(chain, chain[1:])])
    thumb = [at(f"thumb-{b}") for b in THUMB_BONES]
    return {"scale": np.ones(1), "mcp": np.array([mcp]), "phalanges": np.array([phalanges]),
            "cmc": thumb[0][None], "thumb_bones": np.array([[np.linalg.norm(b - a)
                                                             for a, b in zip(thumb, thumb[1:])]])}


def repeat_geometry(geometry, n):
    return {k: np.repeat(v, n, axis=0) for k, v in geometry.items()}


def sample_poses(type_id, n, geometry, rng):
    """n true poses of a type and their 21 landmarks, as train_grasp_head.sample_type draws them."""
    type_spec = head.SPECS[type_id]
    g = repeat_geometry(geometry, n)
    pose = head.sample_true_pose(type_spec, n, rng)
    if type_spec["target"] is not None:
        points, lo, hi = type_spec["target"]
        true_points = head.hand_points(g, pose)
        target = sum(w * head.finger_point(true_points, f, where) for f, where, w in points)
        pose["thumb"] = head.place_thumb(g, pose, target, rng.uniform(lo, hi, n))
    return pose, head.hand_points(g, pose)


def pose_rig(armature, rest, landmarks, origin, axes):
    """Turns each bone so it points to its child's posed joint; the palm stays as it rests."""
    posed = {name: origin + axes @ Vector(landmarks[j]) for name, j in JOINT_OF_BONE.items()}
    delta = {}
    for f in head.FINGERS:  # chains in order, so each bone knows where its parent took it
        chain = [f"{f}-finger-{b}" for b in FINGER_BONES]
        delta[chain[0]] = Matrix.Identity(4)
        parents = [chain[0]] + chain[1:-1]
        for name, parent in zip(chain[1:], parents):
            delta[name] = turn(rest, posed, name, delta[parent])
    delta["wrist"] = Matrix.Identity(4)
    parent = "wrist"
    for b in THUMB_BONES:
        name = f"thumb-{b}"
        delta[name] = turn(rest, posed, name, delta[parent])
        parent = name
    for pose_bone in armature.pose.bones:
        rest_matrix = pose_bone.bone.matrix_local
        pose_bone.matrix_basis = rest_matrix.inverted() @ delta[pose_bone.name] @ rest_matrix


def turn(rest, posed, name, parent_delta):
    """The armature-space transform of one bone: its head to its posed joint, aimed at its child."""
    head_rest = rest[name]
    rotation = parent_delta.to_quaternion()
    if name in CHILD:
        inherited = rotation @ (rest[CHILD[name]] - head_rest)
        wanted = posed[CHILD[name]] - posed.get(name, parent_delta @ head_rest)
        rotation = inherited.rotation_difference(wanted) @ rotation
    head_posed = posed.get(name, parent_delta @ head_rest)
    return (Matrix.Translation(head_posed) @ rotation.to_matrix().to_4x4()
            @ Matrix.Translation(-head_rest))


# ---------------------------------------------------------------------------------------------
# Objects


def object_for(type_id, p, rng):
    """(kind, centre, size, rotation) of the held object in the palm frame, or None."""
    tips = p[[8, 12, 16, 20]]
    if type_id in CYLINDER_TYPES:
        # Against the middle finger's proximal phalanx, on its palmar side, across the palm.
        lo, hi = CYLINDER_TYPES[type_id]
        radius = rng.uniform(lo, hi)
        base, knuckle = p[9], p[10]
        direction = (knuckle - base)[1:] / np.linalg.norm((knuckle - base)[1:])
        normal = np.array([-direction[1], direction[0]])
        centre = 0.5 * (base + knuckle)[1:] + (radius + 0.01) * normal
        x = 0.5 * (p[5, 0] + p[17, 0])
        return "cylinder", np.array([x, centre[0], centre[1]]), \
            (radius, 0.12 + 0.1 * rng.uniform()), Matrix.Rotation(math.pi / 2, 4, "Y")
    if type_id in BOX_TYPES:
        pads = 0.75 * p[[8, 12]] + 0.25 * p[[7, 11]]
        thumb = p[4]
        centre = 0.5 * (pads.mean(0) + thumb)
        thickness = max(float(np.linalg.norm(pads.mean(0) - thumb)) - 0.015, 0.004)
        axis = Vector(pads.mean(0) - thumb).normalized()
        rotation = Vector((0, 0, 1)).rotation_difference(axis).to_matrix().to_4x4()
        return "box", centre, (0.05 + 0.06 * rng.uniform(), 0.05 + 0.06 * rng.uniform(),
                               thickness), rotation
    if type_id in SPHERE_TYPES:
        contact = np.r_[tips, p[[4]]]
        centre = contact.mean(0) + np.array([0.0, -0.01, 0.02])
        radius = float(np.clip(np.mean(np.linalg.norm(contact - centre, axis=1)) - 0.008,
                               0.01, 0.07))
        return "sphere", centre, (radius,), Matrix.Identity(4)
    return None


def place_forearm(forearm, origin, axes, skin, rng):
    """A forearm from the wrist (as in photos, the hand is not cut off), bare or in a sleeve."""
    forearm.hide_render = rng.uniform() < 0.1
    radius, length = rng.uniform(0.022, 0.030), 0.35
    frame = axes.to_4x4()
    frame.translation = origin - axes.col[1] * (0.5 * length - 0.01)
    forearm.matrix_world = (frame @ Matrix.Rotation(math.pi / 2, 4, "X")
                            @ Matrix.Diagonal((radius * 1.15, radius, length, 1.0)))
    forearm.data.materials[0] = skin if rng.uniform() < 0.6 else forearm.data.materials[1]
    if forearm.data.materials[0] is not skin:
        set_colour(forearm.data.materials[0], rng.uniform(0.05, 0.9, 3), 0.8)


def make_primitives():
    made = {}
    for kind in ("cylinder", "box", "sphere"):
        if kind == "cylinder":
            bpy.ops.mesh.primitive_cylinder_add(vertices=48, radius=1.0, depth=1.0)
        elif kind == "box":
            bpy.ops.mesh.primitive_cube_add(size=1.0)
        else:
            bpy.ops.mesh.primitive_uv_sphere_add(segments=48, ring_count=24, radius=1.0)
        obj = bpy.context.active_object
        if kind != "box":
            bpy.ops.object.shade_smooth()
        material = bpy.data.materials.new(kind)
        material.use_nodes = True
        obj.data.materials.append(material)
        obj.hide_render = True
        made[kind] = obj
    return made


def place_object(primitives, found, origin, axes):
    for obj in primitives.values():
        obj.hide_render = True
    if found is None:
        return
    kind, centre, size, rotation = found
    obj = primitives[kind]
    frame = axes.to_4x4()
    frame.translation = origin + axes @ Vector(centre)
    if kind == "cylinder":
        scale = Matrix.Diagonal((size[0], size[0], size[1], 1.0))
    elif kind == "box":
        scale = Matrix.Diagonal((size[0], size[1], size[2], 1.0))
    else:
        scale = Matrix.Diagonal((size[0], size[0], size[0], 1.0))
    obj.matrix_world = frame @ rotation @ scale
    obj.hide_render = False


# ---------------------------------------------------------------------------------------------
# Scene


def set_colour(material, rgb, roughness):
    bsdf = material.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
    bsdf.inputs["Roughness"].default_value = roughness


def random_direction_near(axis, max_angle, rng):
    """A unit vector within max_angle of axis, uniform over the cap."""
    cos_t = rng.uniform(math.cos(max_angle), 1.0)
    phi = rng.uniform(0, 2 * math.pi)
    ortho = axis.orthogonal().normalized()
    other = axis.cross(ortho)
    sin_t = math.sqrt(1 - cos_t * cos_t)
    return (cos_t * axis + sin_t * (math.cos(phi) * ortho + math.sin(phi) * other)).normalized()


def place_camera(camera, origin, axes, centre, rng):
    palmar, distal = axes.col[2], axes.col[1]
    r = rng.uniform()
    if r < 0.45:
        view = random_direction_near(palmar, 70 * head.DEG, rng)  # the palm seen
    elif r < 0.85:
        view = random_direction_near(-palmar, 70 * head.DEG, rng)  # the back seen
    else:
        view = random_direction_near(axes.col[0] * (1 if rng.uniform() < 0.5 else -1),
                                     50 * head.DEG, rng)  # from the side
    # The image's up is the hand's distal direction turned in the image plane, mostly upright.
    up = (distal - distal.dot(view) * view)
    if up.length < 1e-3:
        up = view.orthogonal()
    up.normalize()
    roll = rng.normal(0.0, 50.0) * head.DEG
    up = Quaternion(view, roll) @ up
    z = view  # the camera looks along -z
    x = up.cross(z).normalized()
    y = z.cross(x)
    rotation = Matrix((x, y, z)).transposed().to_4x4()
    target = origin + axes @ Vector(centre)
    rotation.translation = target + 1.0 * view
    camera.matrix_world = rotation
    camera.data.ortho_scale = rng.uniform(0.22, 0.34)


def setup_scene(args):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=args.hand)
    armature = next(o for o in bpy.data.objects if o.type == "ARMATURE")
    mesh = next(o for o in bpy.data.objects if o.type == "MESH")
    skin = bpy.data.materials.new("skin")
    skin.use_nodes = True
    mesh.data.materials.clear()
    mesh.data.materials.append(skin)
    for polygon in mesh.data.polygons:
        polygon.use_smooth = True
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = args.samples
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 3
    scene.render.use_persistent_data = True
    scene.render.threads_mode = "FIXED"
    scene.render.threads = args.threads
    scene.render.resolution_x = scene.render.resolution_y = args.size
    scene.render.film_transparent = True
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    scene.view_settings.view_transform = "Standard"
    camera = bpy.data.objects.new("camera", bpy.data.cameras.new("camera"))
    camera.data.type = "ORTHO"
    camera.data.clip_start, camera.data.clip_end = 0.01, 10.0
    scene.collection.objects.link(camera)
    scene.camera = camera
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    scene.collection.objects.link(sun)
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    scene.world = world
    return scene, armature, skin, camera, sun, world


def main():
    args = parse_args()
    rng = np.random.default_rng(args.seed)
    counts = plan_counts(args)
    scene, armature, skin, camera, sun, world = setup_scene(args)
    rest = {b.name: b.head_local.copy() for b in armature.data.bones}
    origin, axes = palm_frame(rest)
    # The rig sits in its own space; work in world space through the armature's transform.
    world_matrix = armature.matrix_world
    geometry = rig_geometry(rest, origin, axes)
    primitives = make_primitives()
    bpy.ops.mesh.primitive_cylinder_add(vertices=32, radius=1.0, depth=1.0)
    forearm = bpy.context.active_object
    bpy.ops.object.shade_smooth()
    sleeve = bpy.data.materials.new("sleeve")
    sleeve.use_nodes = True
    forearm.data.materials.append(skin)
    forearm.data.materials.append(sleeve)
    os.makedirs(args.out, exist_ok=True)
    labels = open(os.path.join(args.out, "labels.csv"), "w")
    labels.write("file,grasp\n")
    kept = {"grasp": [], "fingers": [], "thumb": [], "spread": [], "object": []}
    start = time.time()
    n = 0
    for type_id in head.TAXONOMY:
        if counts[type_id] <= 0:
            continue
        pose, points = sample_poses(type_id, counts[type_id], geometry, rng)
        for i in range(counts[type_id]):
            pose_rig(armature, rest, points[i], origin, axes)
            found = object_for(type_id, points[i], rng) if rng.uniform() < args.objects else None
            world_axes = world_matrix.to_3x3() @ axes
            world_origin = world_matrix @ origin
            place_object(primitives, found, world_origin, world_axes)
            if found is not None:
                set_colour(primitives[found[0]].active_material, rng.uniform(0.05, 0.95, 3),
                           rng.uniform(0.2, 0.9))
            tone = SKIN[rng.integers(len(SKIN))] * rng.uniform(0.85, 1.1, 3)
            set_colour(skin, np.clip(tone, 0, 1), rng.uniform(0.35, 0.7))
            place_forearm(forearm, world_origin, world_axes, skin, rng)
            centre = np.mean(points[i][[0, 5, 9, 13, 17, 4, 8, 12]], axis=0)
            place_camera(camera, world_origin, world_axes, centre, rng)
            sun.rotation_euler = (rng.uniform(0, 1.2), 0.0, rng.uniform(0, 2 * math.pi))
            sun.data.energy = rng.uniform(1.5, 5.0)
            background = world.node_tree.nodes["Background"]
            grey = rng.uniform(0.3, 1.0)
            background.inputs["Color"].default_value = (grey, grey, grey, 1.0)
            background.inputs["Strength"].default_value = rng.uniform(0.3, 1.2)
            name = f"{n:05d}.png"
            scene.render.filepath = os.path.join(args.out, name)
            bpy.ops.render.render(write_still=True)
            labels.write(f"{name},{type_id}\n")
            labels.flush()
            kept["grasp"].append(type_id)
            for key in ("fingers", "thumb", "spread"):
                kept[key].append(pose[key][i])
            kept["object"].append(found[0] if found else "")
            n += 1
        print(f"render_grasp_hands: {type_id} done, {n} images, "
              f"{(time.time() - start) / n:.2f} s each", flush=True)
    labels.close()
    np.savez_compressed(os.path.join(args.out, "poses.npz"),
                        **{k: np.array(v) for k, v in kept.items()})
    print(f"render_grasp_hands: {n} images in {time.time() - start:.0f} s", flush=True)


main()
