#!/usr/bin/python3
"""Trains the grasp head: one hand's 21 MediaPipe landmarks -> p(g|i) over the 33 Feix types.

Run with Debian's interpreter (numpy only):

    /usr/bin/python3 tools/train_grasp_head.py \
        [--out models/grasp_head/grasp_head.json] [--write-fixture tests/server/vision/grasp_head/fixture.json]
        [--renders FEATURES.npz [--render-use calibrate|train] [--render-weight 10]]

There are no labelled photos of all 33 types, so the head learns from synthetic hands: a kinematic
skeleton (adult bone lengths, per-finger MCP flexion/abduction, PIP, DIP; thumb CMC flexion,
palmar abduction, pronation, MCP, IP) posed per type from the taxonomy and hand anatomy, with the
thumb tip placed by inverse kinematics where a type opposes it to fingertips. Noise follows what
the project measured on rendered hands: 9-15 degrees of flexion jitter from the crop, a flat
hand read as 10-20 degrees of knuckle flexion, poor depth, hidden fingers guessed by the landmark
model, bone lengths varying between people, any orientation, either hand.

What the landmarks cannot tell apart is declared, not left to chance. The project found power vs
precision sphere, disk vs sphere, thumb abducted vs adducted and which fingers take part (when
the object hides them) NOT separable on rendered hands, so types that differ only in those ways
form one group (GROUPS below). The network is trained to recognise groups and each group's
probability is shared equally among its types: p(g|i) = p(group|i) / |group|, so within a group
the affordance p(g|o) alone decides. The exported last layer is expanded to all 33 labels with
tied rows, so the C++ side runs a plain 33-way softmax.

Model: a one-hidden-layer MLP (32 tanh units), not softmax regression. The groups are
conjunctions ("index straight AND the others curled" is index finger extension, "thumb tip on
the index tip AND the others curled" a pinch), which a linear model over joint angles cannot
express without hand-made product features. It is ~1.9k trained weights (a small file) and
trains in seconds. `--compare-linear` trains softmax regression beside it: when this was
written the MLP won by ~3 points of group accuracy on the held-out split and ~2 on the hardest
noise slice, so the extra capacity is not only fitting the simulator.

Calibration: a temperature fitted by NLL on a held-out calibration split, then a fixed floor that
mixes 10% of the prior in (`prior_mix`): real landmarks are further from the simulator than any
synthetic split, and a p(g|i) near 0 would veto a grasp the affordance supports. The floor also
caps any type's probability at ~0.9.

Rendered hands (optional, `--renders`): what the real landmark model reads from images of a
rigged hand posed by this sampler (tools/render_grasp_hands.py renders them,
tools/read_render_features.py reads them through the built server). Their rows are split, by
their own seed, into a training part (half), a calibration part and a test part (a quarter
each). `--render-use calibrate` fits the temperature and chooses the prior mix (from
RENDER_PRIOR_MIXES, by NLL) on the rendered calibration part instead of the synthetic one;
`train` also adds the training part to the synthetic training split, each row repeated
`--render-weight` times. Both report the test part beside the simulator-only head. Without
`--renders` nothing changes: the same file as before, byte for byte.

Everything is seeded; the same numpy gives the same file byte for byte.
"""

import os

# One BLAS thread: the machine is shared, and a fixed reduction order keeps the run deterministic.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

VERSION = "grasp-head-synthetic-1"
VERSION_RENDERED = "grasp-head-synthetic-rendered-1"  # with --renders
SEED = 20240611
DEG = math.pi / 180.0

# Feix order, the order of server/core/grasp_taxonomy.cpp: grasp_types.json beside this script,
# which tests/server/core/grasp_taxonomy_test.cpp holds to the C++ taxonomy.
with open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "grasp_types.json")) as f:
    TAXONOMY = json.load(f)["grasp_types"]

# Types the landmarks cannot split, with the reason. Singletons are the types they can.
GROUPS = [
    ("large_cylinder", ["large_diameter"]),
    ("medium_cylinder", ["medium_wrap", "adducted_thumb"]),  # thumb ab/adducted not separable
    ("small_cylinder", ["small_diameter"]),
    ("light_tool", ["light_tool"]),
    ("prismatic", ["prismatic_4_finger", "prismatic_3_finger", "prismatic_2_finger"]),  # fingers
    ("palmar_pinch", ["palmar_pinch"]),
    # Power vs precision and disk vs sphere not separable, nor which fingers take part.
    ("sphere_disk", ["power_disk", "power_sphere", "precision_disk", "precision_sphere",
                     "sphere_4_finger", "sphere_3_finger"]),
    ("tripod_quadpod", ["tripod", "quadpod"]),  # which fingers take part
    ("thumb_index_pinch", ["tip_pinch", "inferior_pincer", "ring"]),  # contact point, object
    ("fixed_hook", ["fixed_hook"]),
    # Thumb against the side of a curled index; which fingers support is hidden.
    ("lateral", ["lateral", "lateral_tripod", "stick", "ventral"]),
    ("index_extension", ["index_finger_extension"]),
    ("extension_type", ["extension_type"]),
    ("distal_type", ["distal_type"]),
    ("writing_tripod", ["writing_tripod", "tripod_variation"]),  # which finger supports
    ("parallel_extension", ["parallel_extension"]),
    ("flat_hand", ["palmar", "adduction_grip"]),  # a flat hand; only the object differs
]

# Coarser families, for the report only.
FAMILIES = [
    ("cylinders", ["large_cylinder", "medium_cylinder", "small_cylinder"]),
    ("spheres_disks", ["sphere_disk"]),
    ("precision_pinches", ["prismatic", "palmar_pinch", "tripod_quadpod", "thumb_index_pinch"]),
    ("side_opposition", ["lateral", "writing_tripod"]),
    ("open_shapes", ["parallel_extension", "flat_hand", "extension_type"]),
    ("tool_and_hook", ["light_tool", "index_extension", "fixed_hook", "distal_type"]),
]

FINGERS = ["index", "middle", "ring", "pinky"]
# MediaPipe indices: MCP, PIP, DIP, TIP per finger.
FINGER_JOINTS = [(5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20)]

# Right hand, metres, wrist at the origin; x radial (thumb side), y distal, z palmar.
MCP_POSITIONS = np.array([
    [0.025, 0.088, 0.004],
    [0.003, 0.092, 0.000],
    [-0.017, 0.086, 0.003],
    [-0.035, 0.076, 0.008],  # the transverse arch puts the outer knuckles palmar
])
FINGER_YAW = np.array([4.0, 0.0, -4.0, -9.0]) * DEG  # rest direction, from +y toward radial
SPREAD_SHARE = np.array([1.0, 0.0, -0.8, -1.4])  # how a "spread" angle abducts each finger
PHALANGES = np.array([  # proximal, middle, distal (to the tip)
    [0.040, 0.024, 0.019],
    [0.045, 0.028, 0.020],
    [0.042, 0.027, 0.020],
    [0.033, 0.019, 0.018],
])
THUMB_CMC = np.array([0.022, 0.030, 0.010])
THUMB_BONES = np.array([0.046, 0.033, 0.029])  # metacarpal, proximal, distal
THUMB_REST_YAW = 40.0 * DEG  # the adducted thumb's metacarpal, from +y toward radial

FINGER_LIMITS = np.array([[-20.0, 100.0], [-5.0, 115.0], [-10.0, 90.0]]) * DEG
SPREAD_LIMIT = 30.0 * DEG
# Thumb parameters: CMC flexion across the palm, palmar abduction, pronation, MCP, IP.
THUMB_LIMITS = np.array([[-20.0, 60.0], [0.0, 80.0], [0.0, 90.0], [-10.0, 70.0],
                         [-20.0, 90.0]]) * DEG


def spec(fingers, thumb, spread=0.0, target=None, sd=6.0):
    """One type's pose distribution.

    fingers: (mcp, pip, dip) degrees for index, middle, ring, pinky (one tuple = all four).
    thumb: (cmc_flexion, palmar_abduction, pronation, mcp, ip) degrees, the nominal thumb.
    target: (points, aperture_min_m, aperture_max_m): the thumb tip is placed by IK at the
        aperture (object size) from a weighted mix of finger points; points are
        (finger, where, weight) with where in {"tip", "pad", "dip", "pip", "middle"}.
    sd: natural variation of each finger angle across grasps of the type, degrees.
    """
    if isinstance(fingers[0], (int, float)):
        fingers = [fingers] * 4
    return {"fingers": np.array(fingers, float), "thumb": np.array(thumb, float),
            "spread": float(spread), "target": target, "sd": float(sd)}


OPPOSED = (25, 50, 55, 15, 15)  # an abducted, pronated thumb facing the fingers
ADDUCTED = (5, 15, 15, 10, 10)  # the thumb lying beside the index
CURLED = (60, 80, 45)  # a finger that takes no part, tucked
RELAXED = (50, 60, 35)


def index_middle(weight_index=0.5, where="tip"):
    return [("index", where, weight_index), ("middle", where, 1.0 - weight_index)]


# Angles from the taxonomy's pictures and hand anatomy (cylinder wraps: flexion grows as the
# diameter shrinks; spheres: spread and evenly curved; pinches: the thumb tip meets the pads).
SPECS = {
    "large_diameter": spec((30, 30, 20), (20, 55, 50, 15, 15), spread=2),
    "small_diameter": spec([(62, 92, 50), (66, 96, 55), (70, 96, 55), (74, 96, 55)],
                           (45, 35, 60, 35, 35)),
    "medium_wrap": spec([(45, 62, 38), (50, 66, 40), (53, 68, 42), (56, 68, 42)],
                        (35, 45, 55, 25, 25), spread=1),
    "adducted_thumb": spec([(45, 62, 38), (50, 66, 40), (53, 68, 42), (56, 68, 42)],
                           (10, 15, 20, 10, 5), spread=1),
    "light_tool": spec([(38, 55, 30), (55, 80, 45), (60, 90, 50), (65, 90, 50)],
                       (12, 22, 30, 5, 0)),
    "prismatic_4_finger": spec((45, 20, 10), (25, 50, 60, 15, 15),
                               target=(index_middle(0.6, "pad"), 0.008, 0.035)),
    "prismatic_3_finger": spec([(45, 20, 10), (45, 20, 10), (45, 20, 10), RELAXED],
                               (25, 50, 60, 15, 15),
                               target=(index_middle(0.6, "pad"), 0.008, 0.035)),
    "prismatic_2_finger": spec([(45, 20, 10), (45, 20, 10), CURLED, CURLED],
                               (25, 50, 60, 15, 15),
                               target=(index_middle(0.6, "pad"), 0.005, 0.030)),
    "palmar_pinch": spec([(60, 10, 5), (30, 10, 5), (28, 10, 5), (25, 10, 5)],
                         (25, 50, 60, 10, 10),
                         target=([("index", "pad", 1.0)], 0.0, 0.010)),
    "power_disk": spec((22, 45, 30), (5, 35, 40, 10, 10), spread=15),
    "power_sphere": spec((40, 45, 30), OPPOSED, spread=12),
    "precision_disk": spec((30, 35, 20), (10, 45, 50, 10, 10), spread=18),
    "precision_sphere": spec((35, 40, 25), (20, 50, 55, 15, 15), spread=12),
    "sphere_4_finger": spec([(40, 45, 30), (40, 45, 30), (40, 45, 30), CURLED], OPPOSED,
                            spread=10),
    "sphere_3_finger": spec([(40, 45, 30), (40, 45, 30), CURLED, CURLED], OPPOSED, spread=10),
    "tripod": spec([(45, 40, 25), (45, 40, 25), RELAXED, RELAXED], (30, 50, 60, 15, 20),
                   target=(index_middle(0.5, "tip"), 0.010, 0.030)),
    "quadpod": spec([(45, 40, 25), (45, 40, 25), (45, 40, 25), (55, 65, 40)],
                    (30, 50, 60, 15, 20),
                    target=([("index", "tip", 0.34), ("middle", "tip", 0.33),
                             ("ring", "tip", 0.33)], 0.015, 0.035)),
    "fixed_hook": spec((12, 85, 55), (0, 15, 10, 10, 10)),
    "lateral": spec([(45, 75, 35), (60, 90, 50), (65, 95, 55), (70, 95, 55)], ADDUCTED,
                    target=([("index", "middle", 1.0)], 0.004, 0.015)),
    "index_finger_extension": spec([(15, 10, 5), (55, 80, 45), (58, 85, 45), (62, 85, 45)],
                                   (15, 30, 30, 15, 10)),
    "extension_type": spec((25, 10, 5), (5, 45, 50, 5, 5), spread=3,
                           target=(index_middle(0.5, "pad"), 0.040, 0.080)),
    "distal_type": spec([(20, 20, 10), (45, 55, 30), (50, 70, 40), (55, 75, 45)],
                        (25, 45, 50, 20, 25)),
    "writing_tripod": spec([(35, 40, 15), (45, 55, 35), (55, 75, 45), (60, 80, 50)],
                           (25, 40, 50, 15, 20),
                           target=([("index", "dip", 0.6), ("index", "tip", 0.4)], 0.006, 0.012)),
    "tripod_variation": spec([(40, 50, 30), (40, 45, 30), (60, 80, 45), (60, 80, 45)],
                             (25, 40, 50, 15, 20),
                             target=(index_middle(0.5, "dip"), 0.006, 0.015)),
    "parallel_extension": spec((55, 5, 5), (5, 20, 40, 5, 5)),
    "adduction_grip": spec([(15, 15, 10), (18, 15, 10), (25, 20, 10), (28, 20, 10)],
                           (5, 20, 15, 10, 10), spread=-2),
    "tip_pinch": spec([(50, 60, 40), (55, 65, 40), (55, 65, 40), (55, 65, 40)],
                      (30, 50, 60, 15, 30), sd=9,
                      target=([("index", "tip", 1.0)], 0.0, 0.008)),
    "lateral_tripod": spec([(45, 70, 35), (45, 60, 35), (60, 90, 50), (65, 90, 50)], ADDUCTED,
                           target=([("index", "middle", 1.0)], 0.005, 0.015)),
    "stick": spec([(30, 40, 20), (35, 45, 25), (40, 55, 30), (45, 60, 35)], ADDUCTED,
                  target=([("index", "pip", 1.0)], 0.005, 0.015)),
    "palmar": spec([(18, 12, 8), (18, 12, 8), (20, 12, 8), (22, 12, 8)], (0, 10, 10, 5, 5),
                   spread=5),
    "ring": spec([(40, 60, 35), (45, 55, 35), (45, 55, 35), (45, 55, 35)], (30, 55, 60, 20, 20),
                 target=([("index", "tip", 0.7), ("index", "dip", 0.3)], 0.0, 0.015)),
    "ventral": spec([(20, 20, 10), (20, 20, 10), (30, 30, 15), (30, 30, 15)], ADDUCTED,
                    target=([("index", "pip", 1.0)], 0.010, 0.030)),
    "inferior_pincer": spec([(35, 25, 15), RELAXED, RELAXED, RELAXED], (25, 50, 60, 15, 15),
                            target=([("index", "pad", 1.0)], 0.005, 0.020)),
}

# Observation noise: what MediaPipe adds on top of the true pose. `scale` multiplies all of it.
NOISE = {
    "crop_common_deg": 7.0,  # one offset for the whole hand (the crop moves every joint)
    "crop_joint_deg": 8.0,  # per joint; with the common part 9-15 degrees, as measured
    "flat_bias_deg": (5.0, 20.0),  # a flat knuckle is read as this much flexion
    "thumb_cmc_deg": 10.0,  # the thumb's CMC pose is where the lite model's 3D is worst
    "thumb_joint_deg": 8.0,
    "hidden_finger_p": 0.15,  # a finger behind the object, guessed by the landmark model
    "hidden_index_p": 0.05,
    "xy_noise": 0.02,  # per landmark, in palm sizes, in the camera plane
    "z_noise": 0.06,  # per landmark, in palm sizes, along the view axis
    "z_scale": (0.6, 1.3),  # relative depth is poorly scaled
}


# Some images are harder than others (blur, occlusion, an odd view): every split draws each
# hand's noise factor from this range, so the temperature is fitted to a spread of difficulty.
NOISE_RANGE = (1.0, 1.5)
PRIOR_MIX = 0.10  # share of the prior mixed into p(g|i); see the module docstring
RENDER_PRIOR_MIXES = (0.10, 0.20, 0.30, 0.50)  # on rendered hands; never under 0.10, the ~0.9 cap

# ---------------------------------------------------------------------------------------------
# Kinematics


def unit(v):
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-12)


def finger_chain(mcp, yaw, flex, bones):
    """Points (n, 4, 3) MCP, PIP, DIP, TIP of one finger.

    yaw (n,): direction in the palm plane from +y toward radial; flex (n, 3): MCP, PIP, DIP
    flexion toward the palm (+z); bones (n, 3). The finger bends in the plane of its direction
    and the palm normal.
    """
    d = np.stack([np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], -1)
    z = np.array([0.0, 0.0, 1.0])
    points = [mcp]
    total = np.zeros_like(yaw)
    p = mcp
    for j in range(3):
        total = total + flex[:, j]
        direction = np.cos(total)[:, None] * d + np.sin(total)[:, None] * z
        p = p + bones[:, j:j + 1] * direction
        points.append(p)
    return np.stack(points, 1)


def thumb_chain(cmc, params, bones):
    """Points (n, 4, 3) CMC, MCP, IP, TIP of the thumb from params (n, 5), see THUMB_LIMITS."""
    flexion, abduction, pronation, mcp_flex, ip_flex = (params[:, i] for i in range(5))
    yaw = THUMB_REST_YAW - flexion
    u = np.stack([np.sin(yaw), np.cos(yaw), np.zeros_like(yaw)], -1)
    z = np.array([0.0, 0.0, 1.0])
    t = np.cos(abduction)[:, None] * u + np.sin(abduction)[:, None] * z
    # Bending direction: across the palm for an unpronated thumb, toward the palm when pronated.
    w = np.stack([-np.cos(yaw), np.sin(yaw), np.zeros_like(yaw)], -1)
    z_perp = unit(z - np.sin(abduction)[:, None] * t)
    b = np.cos(pronation)[:, None] * w + np.sin(pronation)[:, None] * z_perp
    p1 = cmc + bones[:, 0:1] * t
    a1 = mcp_flex
    p2 = p1 + bones[:, 1:2] * (np.cos(a1)[:, None] * t + np.sin(a1)[:, None] * b)
    a2 = mcp_flex + ip_flex
    p3 = p2 + bones[:, 2:3] * (np.cos(a2)[:, None] * t + np.sin(a2)[:, None] * b)
    return np.stack([cmc, p1, p2, p3], 1)


def hand_points(geometry, pose):
    """21 MediaPipe landmarks (n, 21, 3) of a right hand in its own frame."""
    n = pose["thumb"].shape[0]
    points = np.zeros((n, 21, 3))
    points[:, 1:5] = thumb_chain(geometry["cmc"], pose["thumb"], geometry["thumb_bones"])
    for f, joints in enumerate(FINGER_JOINTS):
        yaw = FINGER_YAW[f] + SPREAD_SHARE[f] * pose["spread"]
        chain = finger_chain(geometry["mcp"][:, f], yaw, pose["fingers"][:, f],
                             geometry["phalanges"][:, f])
        points[:, joints[0]:joints[3] + 1] = chain
    return points


def finger_point(points, finger, where):
    m, p, d, t = FINGER_JOINTS[FINGERS.index(finger)]
    if where == "tip":
        return points[:, t]
    if where == "pad":
        return 0.75 * points[:, t] + 0.25 * points[:, d]
    if where == "dip":
        return points[:, d]
    if where == "pip":
        return points[:, p]
    if where == "middle":  # the middle phalanx, where a lateral pinch presses
        return 0.5 * (points[:, p] + points[:, d])
    raise ValueError(where)


def place_thumb(geometry, pose, target, aperture, steps=150):
    """Moves the thumb so its tip is `aperture` from `target`, staying near the nominal pose."""
    nominal = pose["thumb"].copy()
    theta = nominal.copy()
    n = theta.shape[0]
    reg_sd = 25.0 * DEG
    reg_weight = 0.002
    unit_length = 0.09 * geometry["scale"]
    # Central differences for all five parameters in one batched call: 11 copies of each hand.
    eps = 1e-4
    deltas = np.concatenate([np.zeros((1, 5)), eps * np.eye(5), -eps * np.eye(5)])
    cmc = np.tile(geometry["cmc"], (11, 1))
    bones = np.tile(geometry["thumb_bones"], (11, 1))
    targets = np.tile(target, (11, 1))
    apertures = np.tile(aperture, 11)
    units = np.tile(unit_length, 11)
    nominals = np.tile(nominal, (11, 1))
    m = np.zeros_like(theta)
    v = np.zeros_like(theta)
    lr = 0.04
    for step in range(1, steps + 1):
        th = (theta[None] + deltas[:, None]).reshape(-1, 5)
        tip = thumb_chain(cmc, th, bones)[:, 3]
        gap = (np.linalg.norm(tip - targets, axis=1) - apertures) / units
        loss = (gap ** 2 + reg_weight * np.sum(((th - nominals) / reg_sd) ** 2, axis=1))
        loss = loss.reshape(11, n)
        grad = ((loss[1:6] - loss[6:11]) / (2 * eps)).T
        m = 0.9 * m + 0.1 * grad
        v = 0.999 * v + 0.001 * grad ** 2
        theta = theta - lr * (m / (1 - 0.9 ** step)) / (np.sqrt(v / (1 - 0.999 ** step)) + 1e-8)
        theta = np.clip(theta, THUMB_LIMITS[:, 0], THUMB_LIMITS[:, 1])
    return theta


def sample_geometry(n, rng):
    scale = np.clip(rng.normal(1.0, 0.08, n), 0.8, 1.2)
    s = scale[:, None]
    return {
        "scale": scale,
        "mcp": (MCP_POSITIONS[None] + rng.normal(0.0, 0.003, (n, 4, 3))) * s[:, :, None],
        "phalanges": PHALANGES[None] * rng.normal(1.0, 0.05, (n, 4, 3)) * s[:, :, None],
        "cmc": (THUMB_CMC[None] + rng.normal(0.0, 0.003, (n, 3))) * s,
        "thumb_bones": THUMB_BONES[None] * rng.normal(1.0, 0.05, (n, 3)) * s,
    }


def sample_true_pose(type_spec, n, rng):
    fingers = type_spec["fingers"][None] * DEG + rng.normal(0.0, type_spec["sd"] * DEG, (n, 4, 3))
    fingers = np.clip(fingers, FINGER_LIMITS[:, 0], FINGER_LIMITS[:, 1])
    spread = np.clip(type_spec["spread"] * DEG + rng.normal(0.0, 4.0 * DEG, n),
                     -SPREAD_LIMIT, SPREAD_LIMIT)
    thumb = type_spec["thumb"][None] * DEG + rng.normal(0.0, 8.0 * DEG, (n, 5))
    thumb = np.clip(thumb, THUMB_LIMITS[:, 0], THUMB_LIMITS[:, 1])
    return {"fingers": fingers, "spread": spread, "thumb": thumb}


def observe_pose(pose, rng, scale):
    """The pose as the landmark model reads it (crop jitter, flat-knuckle bias, hidden fingers).

    scale (n,): how hard each hand is to read, multiplying every noise term.
    """
    n = scale.shape[0]
    k = scale[:, None, None]
    fingers = pose["fingers"].copy()
    fingers += rng.normal(0.0, 1.0, (n, 1, 1)) * NOISE["crop_common_deg"] * DEG * k
    fingers += rng.normal(0.0, 1.0, (n, 4, 3)) * NOISE["crop_joint_deg"] * DEG * k
    lo, hi = NOISE["flat_bias_deg"]
    bias = rng.uniform(lo, hi, (n, 1)) * DEG
    fingers[:, :, 0] += bias * np.clip(1.0 - fingers[:, :, 0] / (60.0 * DEG), 0.0, 1.0)
    p_hidden = np.array([NOISE["hidden_index_p"]] + [NOISE["hidden_finger_p"]] * 3)
    hidden = rng.uniform(size=(n, 4)) < p_hidden[None] * scale[:, None]
    guess = rng.uniform([0.0, 0.0, 0.0], [80.0, 100.0, 70.0], (n, 4, 3)) * DEG
    blend = rng.uniform(0.5, 1.0, (n, 4, 1))
    fingers = np.where(hidden[:, :, None], (1 - blend) * fingers + blend * guess, fingers)
    fingers = np.clip(fingers, FINGER_LIMITS[:, 0], FINGER_LIMITS[:, 1])
    thumb = pose["thumb"].copy()
    thumb[:, :3] += rng.normal(0.0, 1.0, (n, 3)) * NOISE["thumb_cmc_deg"] * DEG * k[:, 0]
    thumb[:, 3:] += rng.normal(0.0, 1.0, (n, 2)) * NOISE["thumb_joint_deg"] * DEG * k[:, 0]
    thumb = np.clip(thumb, THUMB_LIMITS[:, 0], THUMB_LIMITS[:, 1])
    spread = pose["spread"] + rng.normal(0.0, 1.0, n) * 3.0 * DEG * scale
    return {"fingers": fingers, "spread": spread, "thumb": thumb}


def random_rotations(n, rng):
    q = unit(rng.normal(size=(n, 4)))
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def to_camera(points, rng, scale):
    """Any orientation, either hand, and MediaPipe-like landmark noise in the camera frame."""
    n = points.shape[0]
    mirror = rng.uniform(size=n) < 0.5
    points = points.copy()
    points[mirror, :, 0] *= -1.0  # a left hand
    points = np.einsum("nij,nkj->nki", random_rotations(n, rng), points)
    noise = (scale * palm_size(points))[:, None]  # (n, 1): landmark error grows with the hand
    points[:, :, :2] += rng.normal(0.0, 1.0, (n, 21, 2)) * NOISE["xy_noise"] * noise[:, :, None]
    lo, hi = NOISE["z_scale"]
    z_scale = 1.0 + (rng.uniform(lo, hi, (n, 1)) - 1.0) * scale[:, None]
    points[:, :, 2] = (points[:, :, 2] - points[:, :1, 2]) * z_scale
    points[:, :, 2] += rng.normal(0.0, 1.0, (n, 21)) * NOISE["z_noise"] * noise
    return points, mirror


def sample_type(type_id, n, rng, noise_scale):
    """n observed hands (n, 21, 3) of one type, and whether each was mirrored.

    noise_scale (lo, hi): each hand's noise is NOISE times a factor drawn uniformly from it.
    """
    type_spec = SPECS[type_id]
    geometry = sample_geometry(n, rng)
    pose = sample_true_pose(type_spec, n, rng)
    if type_spec["target"] is not None:
        points, lo, hi = type_spec["target"]
        true_points = hand_points(geometry, pose)
        target = sum(w * finger_point(true_points, f, where) for f, where, w in points)
        aperture = rng.uniform(lo, hi, n) * geometry["scale"]
        pose["thumb"] = place_thumb(geometry, pose, target, aperture)
    scale = rng.uniform(noise_scale[0], noise_scale[1], n)
    points = hand_points(geometry, observe_pose(pose, rng, scale))
    return to_camera(points, rng, scale)


# ---------------------------------------------------------------------------------------------
# Features: server/vision/grasp_head/grasp_head.cpp computes exactly these, in this order.


def angle_between(a, b):
    """Unsigned angle; atan2 of |a x b| and a.b is accurate near 0 and pi, unlike acos."""
    return np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1))


def in_plane(v, normal):
    """v without its component along the unit normal."""
    return v - np.sum(v * normal, axis=-1, keepdims=True) * normal


def palm_size(p):
    """Mean wrist-to-knuckle distance: the unit that makes every distance scale-free."""
    return np.mean([np.linalg.norm(p[:, m] - p[:, 0], axis=-1) for m in (5, 9, 13, 17)], axis=0)


FEATURE_NAMES = (
    [f"{f}_{j}_angle" for f in FINGERS for j in ("mcp", "pip", "dip")]
    + ["thumb_cmc_angle", "thumb_mcp_angle", "thumb_ip_angle"]
    + [f"thumb_tip_to_{f}_tip" for f in FINGERS]
    + [f"{f}_tip_to_wrist" for f in FINGERS]
    + [f"{f}_tip_palm_height" for f in FINGERS]
    + ["spread_index_middle", "spread_middle_ring", "spread_ring_pinky"]
    + ["tip_gap_index_middle", "tip_gap_middle_ring", "tip_gap_ring_pinky"]
    + ["thumb_tip_to_index_mcp", "thumb_tip_to_index_pip", "thumb_tip_to_index_dip"]
    + ["thumb_tip_palm_height", "thumb_metacarpal_palmar", "thumb_index_metacarpal_angle"]
)


def features(p):
    """(n, 39) features of landmarks (n, 21, 3): invariant to rotation, scale and mirroring.

    Only angles, distance ratios and |dot| with the palm normal: a mirror flips the normal's
    sign and nothing else, so the handedness label is never needed (MediaPipe's flips with
    whether the image was mirrored).
    """
    s = palm_size(p)
    normal = unit(np.cross(p[:, 5] - p[:, 0], p[:, 17] - p[:, 0]))
    out = []
    for m, q, d, t in FINGER_JOINTS:
        out.append(angle_between(p[:, m] - p[:, 0], p[:, q] - p[:, m]))
        out.append(angle_between(p[:, q] - p[:, m], p[:, d] - p[:, q]))
        out.append(angle_between(p[:, d] - p[:, q], p[:, t] - p[:, d]))
    out.append(angle_between(p[:, 1] - p[:, 0], p[:, 2] - p[:, 1]))
    out.append(angle_between(p[:, 2] - p[:, 1], p[:, 3] - p[:, 2]))
    out.append(angle_between(p[:, 3] - p[:, 2], p[:, 4] - p[:, 3]))
    tips = [8, 12, 16, 20]
    for t in tips:
        out.append(np.linalg.norm(p[:, 4] - p[:, t], axis=-1) / s)
    for t in tips:
        out.append(np.linalg.norm(p[:, t] - p[:, 0], axis=-1) / s)
    for t in tips:
        out.append(np.abs(np.sum((p[:, t] - p[:, 0]) * normal, axis=-1)) / s)
    # Spread in the palm plane, so that one finger flexing more than its neighbour is not
    # read as abduction.
    for a, b in ((5, 9), (9, 13), (13, 17)):
        out.append(angle_between(in_plane(p[:, a + 1] - p[:, a], normal),
                                 in_plane(p[:, b + 1] - p[:, b], normal)))
    for a, b in ((8, 12), (12, 16), (16, 20)):
        out.append(np.linalg.norm(p[:, a] - p[:, b], axis=-1) / s)
    for j in (5, 6, 7):
        out.append(np.linalg.norm(p[:, 4] - p[:, j], axis=-1) / s)
    out.append(np.abs(np.sum((p[:, 4] - p[:, 0]) * normal, axis=-1)) / s)
    out.append(np.abs(np.sum(unit(p[:, 2] - p[:, 1]) * normal, axis=-1)))
    out.append(angle_between(p[:, 2] - p[:, 1], p[:, 5] - p[:, 0]))
    return np.stack(out, -1)


assert len(FEATURE_NAMES) == 39


# ---------------------------------------------------------------------------------------------
# Data


def type_group_index():
    group_of = {}
    for g, (_, members) in enumerate(GROUPS):
        for member in members:
            group_of[member] = g
    assert sorted(group_of) == sorted(TAXONOMY), "GROUPS must partition the taxonomy"
    assert sorted(SPECS) == sorted(TAXONOMY), "every type needs a pose spec"
    return np.array([group_of[t] for t in TAXONOMY])


def make_split(per_type, rng, noise_scale=None):
    noise_scale = noise_scale or NOISE_RANGE
    xs, ys = [], []
    for label, type_id in enumerate(TAXONOMY):
        points, _ = sample_type(type_id, per_type, rng, noise_scale)
        xs.append(features(points))
        ys.append(np.full(per_type, label))
    return np.concatenate(xs), np.concatenate(ys)


# ---------------------------------------------------------------------------------------------
# Model


def forward_hidden(params, x):
    return np.tanh(x @ params["w1"].T + params["b1"])


def group_logits(params, x):
    if "w1" in params:
        return forward_hidden(params, x) @ params["w2"].T + params["b2"]
    return x @ params["w2"].T + params["b2"]


def softmax(z):
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


def train(x, y_group, n_groups, hidden, l2, rng, steps=3000, batch=1024, lr=0.02):
    """Mini-batch Adam on cross-entropy over groups plus L2 on the weights (not the biases).

    The learning rate decays on a cosine to 5% so the last steps settle instead of jittering.
    """
    n, d = x.shape
    params = {}
    if hidden:
        params["w1"] = rng.normal(0.0, 1.0 / math.sqrt(d), (hidden, d))
        params["b1"] = np.zeros(hidden)
        params["w2"] = rng.normal(0.0, 1.0 / math.sqrt(hidden), (n_groups, hidden))
    else:
        params["w2"] = rng.normal(0.0, 0.01, (n_groups, d))
    params["b2"] = np.zeros(n_groups)
    eye = np.eye(n_groups)
    moments = {k: (np.zeros_like(v), np.zeros_like(v)) for k, v in params.items()}
    order = rng.permutation(n)
    cursor = 0
    for step in range(1, steps + 1):
        if cursor + batch > n:
            order = rng.permutation(n)
            cursor = 0
        rows = order[cursor:cursor + batch]
        cursor += batch
        xb = x[rows]
        if hidden:
            h = forward_hidden(params, xb)
        else:
            h = xb
        z = h @ params["w2"].T + params["b2"]
        dz = (softmax(z) - eye[y_group[rows]]) / batch
        grads = {"w2": dz.T @ h + l2 * params["w2"], "b2": dz.sum(0)}
        if hidden:
            dh = (dz @ params["w2"]) * (1.0 - h * h)
            grads["w1"] = dh.T @ xb + l2 * params["w1"]
            grads["b1"] = dh.sum(0)
        rate = lr * (0.05 + 0.95 * 0.5 * (1.0 + math.cos(math.pi * step / steps)))
        for k, g in grads.items():
            m, v = moments[k]
            m[:] = 0.9 * m + 0.1 * g
            v[:] = 0.999 * v + 0.001 * g * g
            params[k] -= rate * (m / (1 - 0.9 ** step)) / (np.sqrt(v / (1 - 0.999 ** step)) + 1e-8)
    return params


def fit_temperature(z, y_group):
    """The temperature minimising NLL, by golden-section search on log T."""
    def nll(log_t):
        p = softmax(z / math.exp(log_t))
        return -np.mean(np.log(p[np.arange(len(y_group)), y_group] + 1e-300))
    a, b = math.log(0.2), math.log(5.0)
    ratio = (math.sqrt(5) - 1) / 2
    for _ in range(60):
        c, d = b - ratio * (b - a), a + ratio * (b - a)
        if nll(c) < nll(d):
            b = d
        else:
            a = c
    return math.exp((a + b) / 2)


def expand_to_labels(z_group, group_index, temperature):
    """Group logits -> 33 logits whose tempered softmax is p(group)/|group| per member."""
    sizes = np.bincount(group_index)
    return z_group[:, group_index] - temperature * np.log(sizes[group_index])[None]


def predict_labels(params, mean, scale, x_raw, group_index, temperature, prior_mix):
    z = group_logits(params, (x_raw - mean) / scale)
    p = softmax(expand_to_labels(z, group_index, temperature) / temperature)
    prior = np.full(len(TAXONOMY), 1.0 / len(TAXONOMY))
    return (1.0 - prior_mix) * p + prior_mix * prior[None]


# ---------------------------------------------------------------------------------------------
# Evaluation


def ece(confidence, correct, bins=15):
    edges = np.linspace(0.0, 1.0, bins + 1)
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (confidence > lo) & (confidence <= hi)
        if inside.any():
            total += inside.mean() * abs(confidence[inside].mean() - correct[inside].mean())
    return float(total)


def evaluate(p, y, group_index):
    n_groups = group_index.max() + 1
    pg = np.zeros((len(p), n_groups))
    for label, g in enumerate(group_index):
        pg[:, g] += p[:, label]
    yg = group_index[y]
    top = np.argsort(-p, axis=1, kind="stable")
    pred_g = pg.argmax(1)
    result = {
        "top1": float(np.mean(top[:, 0] == y)),
        "top5": float(np.mean(np.any(top[:, :5] == y[:, None], axis=1))),
        "ece": ece(p.max(1), top[:, 0] == y),
        "nll": float(-np.mean(np.log(p[np.arange(len(y)), y]))),
        "group_top1": float(np.mean(pred_g == yg)),
        "group_ece": ece(pg.max(1), pred_g == yg),
        "max_probability": float(p.max()),
        "groups": {},
        "families": {},
    }
    for g, (name, _) in enumerate(GROUPS):
        rows = yg == g
        result["groups"][name] = {"accuracy": float(np.mean(pred_g[rows] == g)),
                                  "mean_p_group": float(np.mean(pg[rows, g]))}
    family_of_group = np.zeros(n_groups, int)
    for f, (_, names) in enumerate(FAMILIES):
        for name in names:
            family_of_group[[gname for gname, _ in GROUPS].index(name)] = f
    for f, (name, _) in enumerate(FAMILIES):
        rows = family_of_group[yg] == f
        result["families"][name] = {
            "group_accuracy": float(np.mean(pred_g[rows] == yg[rows])),
            "family_accuracy": float(np.mean(family_of_group[pred_g[rows]] == f)),
        }
    confusion = np.zeros((n_groups, n_groups))
    np.add.at(confusion, (yg, pred_g), 1)
    result["confusion"] = confusion
    return result


def report(title, r):
    print(f"{title}: top1 {r['top1']:.3f}  top5 {r['top5']:.3f}  ECE {r['ece']:.3f}  "
          f"NLL {r['nll']:.3f}  group top1 {r['group_top1']:.3f}  group ECE {r['group_ece']:.3f}"
          f"  max p {r['max_probability']:.3f}")


def report_groups(r):
    names = [name for name, _ in GROUPS]
    print("  per group (accuracy of the group, mean p of the true group, most confused with):")
    for g, name in enumerate(names):
        row = r["confusion"][g].copy()
        row[g] = 0
        worst = names[int(row.argmax())] if row.sum() else "-"
        share = row.max() / max(r["confusion"][g].sum(), 1)
        gr = r["groups"][name]
        print(f"    {name:20s} {gr['accuracy']:.3f}  p {gr['mean_p_group']:.3f}  "
              f"-> {worst} ({share:.2f})")
    print("  per family (group accuracy, family accuracy):")
    for name, fr in r["families"].items():
        print(f"    {name:20s} {fr['group_accuracy']:.3f}  {fr['family_accuracy']:.3f}")


# ---------------------------------------------------------------------------------------------
# Output


def description(metrics, prior_mix=PRIOR_MIX):
    singles = [members[0] for _, members in GROUPS if len(members) == 1]
    shared = [f"{{{', '.join(members)}}}" for _, members in GROUPS if len(members) > 1]
    by_accuracy = sorted(metrics["groups"].items(), key=lambda kv: -kv[1]["accuracy"])
    best = ", ".join(f"{name} {g['accuracy']:.2f}" for name, g in by_accuracy[:4])
    worst = ", ".join(f"{name} {g['accuracy']:.2f}" for name, g in by_accuracy[-3:])
    return (
        "Grasp head over MediaPipe Hands landmarks, trained on synthetic kinematic hands "
        f"({VERSION}). Scores these types each on its own: {', '.join(singles)}. Shares one "
        "probability equally within each of these groups, leaving the choice to the affordance: "
        f"{'; '.join(shared)} (power vs precision, disk vs sphere, thumb abducted vs adducted and "
        "which fingers take part are not visible in landmarks). Held-out synthetic: group top-1 "
        f"{metrics['group_top1']:.2f} (best {best}; worst {worst}), type top-5 "
        f"{metrics['top5']:.2f}, ECE {metrics['ece']:.3f}. Real images are harder; a "
        f"{prior_mix:.0%} prior mix keeps every type possible."
    )


def rounded(a, digits=9):
    return [float(f"{v:.{digits}g}") for v in np.asarray(a).ravel()]


def export(params, mean, scale, group_index, temperature, prior_mix, metrics, rendered=None):
    sizes = np.bincount(group_index)
    layers = []
    if "w1" in params:
        w1 = np.array(rounded(params["w1"])).reshape(params["w1"].shape)
        layers.append({"activation": "tanh", "weights": w1.tolist(), "bias": rounded(params["b1"])})
    w2 = params["w2"][group_index]
    b2 = params["b2"][group_index] - temperature * np.log(sizes[group_index])
    w2 = np.array(rounded(w2)).reshape(w2.shape)
    layers.append({"activation": "linear", "weights": w2.tolist(), "bias": rounded(b2)})
    text = description(metrics, prior_mix)
    if rendered is not None:
        text = text.replace("trained on synthetic kinematic hands", "trained on synthetic "
                            "kinematic hands and rendered hands read by the landmark model"
                            if rendered["use"] == "train" else "trained on synthetic kinematic "
                            "hands, calibrated on rendered hands read by the landmark model")
        text = text.replace(VERSION, VERSION_RENDERED)
    model = {
        "format": "grasp_head",
        "version": VERSION if rendered is None else VERSION_RENDERED,
        "description": text,
        "labels": TAXONOMY,
        "prior": [1.0 / len(TAXONOMY)] * len(TAXONOMY),
        "feature_names": FEATURE_NAMES,
        "feature_mean": rounded(mean),
        "feature_scale": rounded(scale),
        "layers": layers,
        "temperature": float(f"{temperature:.9g}"),
        "prior_mix": prior_mix,
        "groups": [{"name": name, "labels": members} for name, members in GROUPS],
        "training": {
            "seed": SEED,
            "held_out": {k: round(v, 4) for k, v in metrics.items()
                         if isinstance(v, float)},
            "held_out_groups": {k: round(v["accuracy"], 4) for k, v in metrics["groups"].items()},
        },
    }
    if rendered is not None:
        model["training"]["rendered"] = rendered
    return model


def model_from_json(model):
    """The exported model as arrays, so the fixture is computed from what C++ will read."""
    layers = [(np.array(l["weights"]), np.array(l["bias"]), l["activation"])
              for l in model["layers"]]
    return (np.array(model["feature_mean"]), np.array(model["feature_scale"]), layers,
            model["temperature"], model["prior_mix"], np.array(model["prior"]))


def predict_from_json(model, x_raw):
    mean, scale, layers, temperature, prior_mix, prior = model_from_json(model)
    h = (x_raw - mean) / scale
    for w, b, activation in layers:
        h = h @ w.T + b
        if activation == "tanh":
            h = np.tanh(h)
    return (1.0 - prior_mix) * softmax(h / temperature) + prior_mix * prior[None]


def canonical_hands():
    """Noise-free named poses for the C++ behaviour tests: a flat hand, a fist, a pinch."""
    rng = np.random.default_rng(SEED + 7)
    geometry = sample_geometry(1, rng)
    for key in ("mcp", "phalanges", "cmc", "thumb_bones"):
        base = {"mcp": MCP_POSITIONS, "phalanges": PHALANGES, "cmc": THUMB_CMC,
                "thumb_bones": THUMB_BONES}[key]
        geometry[key] = base[None].copy()
    geometry["scale"] = np.ones(1)

    def pose(fingers, thumb, spread=0.0):
        return {"fingers": np.array(fingers, float)[None] * DEG, "spread": np.array([spread]) * DEG,
                "thumb": np.array(thumb, float)[None] * DEG}

    flat = pose([(0, 0, 0)] * 4, (0, 10, 10, 5, 5), spread=4)
    fist = pose([(75, 100, 60)] * 4, (45, 35, 60, 35, 35))
    pinch = pose([(50, 60, 40), (60, 80, 45), (65, 85, 50), (70, 85, 50)], (30, 50, 60, 15, 30))
    target = finger_point(hand_points(geometry, pinch), "index", "tip")
    pinch["thumb"] = place_thumb(geometry, pinch, target, np.zeros(1))
    return [(name, hand_points(geometry, p)[0]) for name, p in
            (("flat_hand", flat), ("fist", fist), ("pinch", pinch))]


def write_fixture(path, model, rng):
    hands = list(canonical_hands())
    for type_id in ("medium_wrap", "small_diameter", "power_sphere", "tripod", "lateral",
                    "parallel_extension", "index_finger_extension", "tip_pinch"):
        points, mirrored = sample_type(type_id, 1, rng, NOISE_RANGE)
        hands.append((f"{type_id}_noisy{'_left' if mirrored[0] else ''}", points[0]))
    rotations = random_rotations(len(hands), rng)
    entries = []
    for (name, world), rotation in zip(hands, rotations):
        world = world @ rotation.T  # metres, hand-centred, as MediaPipe's world output
        # The image landmarks: the same hand at ~900 px per metre, z on the same scale.
        image = world * 900.0 + np.array([320.0, 240.0, 0.0])
        f = features(world[None])
        p = predict_from_json(model, f)
        entries.append({
            "name": name,
            "handedness": "left" if "left" in name else "right",
            "world_landmarks": [[float(v) for v in row] for row in world],
            "landmarks": [[float(v) for v in row] for row in image],
            "features": [float(v) for v in f[0]],
            "probabilities": [float(v) for v in p[0]],
        })
    with open(path, "w") as out:
        json.dump({"model_version": model["version"], "hands": entries}, out, indent=1)
        out.write("\n")


def load_renders(path, rng):
    """Rendered hands' features split into (train, calibration, test) parts of (x, y)."""
    data = np.load(path)
    x = data["features"][:, :len(FEATURE_NAMES)].astype(float)
    y = np.asarray(data["labels"])
    found = np.isfinite(x).all(axis=1)
    x, y = x[found], y[found]
    order = rng.permutation(len(y))
    a, b = len(y) // 2, len(y) // 2 + len(y) // 4
    return [(x[rows], y[rows]) for rows in (order[:a], order[a:b], order[b:])]


def choose_prior_mix(params, mean, scale, x, y, group_index, temperature):
    """The mix of RENDER_PRIOR_MIXES with the lowest NLL on x, y (rendered hands)."""
    def nll(mix):
        p = predict_labels(params, mean, scale, x, group_index, temperature, mix)
        return -np.mean(np.log(p[np.arange(len(y)), y]))
    return min(RENDER_PRIOR_MIXES, key=nll)


def report_render_groups(title, r):
    shown = ("large_cylinder", "parallel_extension", "sphere_disk", "medium_cylinder",
             "small_cylinder")
    print(f"  {title} per group: " + ", ".join(
        f"{name} {r['groups'][name]['accuracy']:.2f}" for name in shown))


def compare_on_renders(baseline_path, use, renders, chosen, group_index):
    """The rendered test part's figures under the baseline file (today's head) and the new one."""
    x_test, y_test = renders[2]
    with open(baseline_path) as f:
        before = evaluate(predict_from_json(json.load(f), x_test), y_test, group_index)
    params, mean, scale, temperature, prior_mix = chosen
    after = evaluate(predict_labels(params, mean, scale, x_test, group_index, temperature,
                                    prior_mix), y_test, group_index)
    report(f"rendered test ({len(y_test)}), {os.path.basename(baseline_path)}", before)
    report_render_groups("baseline", before)
    report(f"rendered test ({len(y_test)}), {use} on renders", after)
    report_render_groups(f"{use} on renders", after)
    return after


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", default="models/grasp_head/grasp_head.json")
    parser.add_argument("--write-fixture", metavar="PATH",
                        help="also write hands with their features and probabilities for the "
                             "C++ parity test")
    parser.add_argument("--compare-linear", action="store_true",
                        help="also train softmax regression and report it (the model choice)")
    parser.add_argument("--per-type", type=int, default=900, help="training hands per type")
    parser.add_argument("--renders", metavar="FEATURES.npz",
                        help="rendered hands read by the landmark model "
                             "(tools/read_render_features.py); see the module docstring")
    parser.add_argument("--render-use", choices=("calibrate", "train"), default="train",
                        help="calibrate on rendered hands only, or also train on them")
    parser.add_argument("--render-weight", type=int, default=10,
                        help="times each rendered training row is repeated")
    parser.add_argument("--baseline", default=os.path.join(
        os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "models", "grasp_head",
        "grasp_head.json"), help="the head the rendered test part is compared with")
    args = parser.parse_args()

    start = time.time()
    rng = np.random.default_rng(SEED)
    group_index = type_group_index()
    n_groups = len(GROUPS)

    x_train, y_train = make_split(args.per_type, rng)
    x_calib, y_calib = make_split(250, rng)
    x_test, y_test = make_split(400, rng)
    x_easy, y_easy = make_split(200, rng, (1.0, 1.0))
    x_hard, y_hard = make_split(200, rng, (1.5, 1.5))
    print(f"synthetic hands: train {len(y_train)}, calibration {len(y_calib)}, "
          f"test {len(y_test)}, slices {len(y_easy)} + {len(y_hard)} ({time.time() - start:.1f}s)")

    renders = None
    if args.renders:
        renders = load_renders(args.renders, np.random.default_rng(SEED + 101))
        (xr_train, yr_train), (xr_calib, yr_calib), (xr_test, yr_test) = renders
        print(f"rendered hands: train {len(yr_train)}, calibration {len(yr_calib)}, "
              f"test {len(yr_test)} ({args.render_use})")
        if args.render_use == "train":
            x_train = np.concatenate([x_train] + [xr_train] * args.render_weight)
            y_train = np.concatenate([y_train] + [yr_train] * args.render_weight)
        x_calib, y_calib = xr_calib, yr_calib

    mean = x_train.mean(0)
    scale = x_train.std(0) + 1e-6
    norm = lambda x: (x - mean) / scale  # noqa: E731
    prior_mix = PRIOR_MIX

    candidates = [("mlp", 32, 1e-3)]
    if args.compare_linear:
        candidates.append(("softmax_regression", 0, 1e-3))
    chosen = None
    for name, hidden, l2 in candidates:
        params = train(norm(x_train), group_index[y_train], n_groups, hidden, l2, rng)
        temperature = fit_temperature(group_logits(params, norm(x_calib)), group_index[y_calib])
        # The NLL is flat at its minimum, so ulp-level differences in numpy's sums (which vary
        # with memory alignment) move the search's last digits; 4 digits keep the file stable.
        temperature = float(f"{temperature:.4g}")
        print(f"{name}: trained ({time.time() - start:.1f}s), temperature {temperature:.3f}")
        if renders is not None:
            prior_mix = choose_prior_mix(params, mean, scale, x_calib, y_calib, group_index,
                                         temperature)
            print(f"  prior mix {prior_mix:.2f}, chosen on rendered hands")

        def run(x, mix):
            return predict_labels(params, mean, scale, x, group_index, temperature, mix)
        report("  held-out, temperature only", evaluate(run(x_test, 0.0), y_test, group_index))
        metrics = evaluate(run(x_test, prior_mix), y_test, group_index)
        report(f"  held-out, {prior_mix:.0%} prior mix", metrics)
        report("  slice: noise x1.0", evaluate(run(x_easy, prior_mix), y_easy, group_index))
        report("  slice: noise x1.5", evaluate(run(x_hard, prior_mix), y_hard, group_index))
        if chosen is None:
            chosen = (params, temperature, metrics)
            report_groups(metrics)

    params, temperature, metrics = chosen
    rendered = None
    if renders is not None:
        test = compare_on_renders(args.baseline, args.render_use, renders,
                                  (params, mean, scale, temperature, prior_mix), group_index)
        rendered = {"use": args.render_use, "weight": args.render_weight,
                    "rows": [len(part[1]) for part in renders],
                    "test": {k: round(v, 4) for k, v in test.items() if isinstance(v, float)}}
    model = export(params, mean, scale, group_index, temperature, prior_mix, metrics, rendered)
    check = predict_from_json(model, x_test)
    p_direct = predict_labels(params, mean, scale, x_test, group_index, temperature, prior_mix)
    assert np.max(np.abs(check - p_direct)) < 1e-6, "exported model disagrees with the trained one"
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as out:
        json.dump(model, out, separators=(",", ":"))
        out.write("\n")
    print(f"wrote {args.out} ({os.path.getsize(args.out) / 1024:.0f} KiB)")
    if args.write_fixture:
        write_fixture(args.write_fixture, model, rng)
        print(f"wrote {args.write_fixture}")
    print(f"done in {time.time() - start:.1f}s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
