#!/usr/bin/env python3
"""Do the landmark network's inner maps, pooled, help the learned head? Offline.

    block_candidates.py --features FEATURES.npz --data DIR --cache DIR
                        [--layers NAME,...] [--pools grid3,cells,max-quadrants] [--only NAME|NAME]
                        [--server build/grasp-server] [--models build/models/default]

FEATURES.npz comes from dump_features.py on DIR (the server's stored vector per photo, labels,
make eval's folds), made by a server whose features end with the 1152 pooled features: its first
39 + 63 + 1152 columns are the baseline. For each photo the built server's POST /v1/recognize
gives the hand's 21 landmarks (cached in --cache/landmarks.json); the crop they frame
(hand_crop_from_landmarks in server/vision/hands/hand_crop.cpp, replicated here) is shown to the
landmark network (hand_landmark_full.onnx beside --models' model.json) with OpenCV's DNN, and each
layer of --layers (OpenCV's layer names; the defaults are the residual blocks' sums at 28x28,
14x14 and 7x7, and the 1152-channel map the pooled features average) is averaged over the whole
map and over each quadrant (as pool_whole_and_quadrants in landmark_model.cpp: 5 x C values).

Candidates, each head_candidates.logistic under head_candidates.py's protocol (penalty by grouped
inner CV, temperature on its out-of-fold probabilities, image-only accuracy over every photo,
fused on Table I's photos): the baseline; baseline + a layer pooled whole; baseline + whole and
quadrants; the layer's whole and quadrants alone; and for each of --pools, baseline + whole and
quadrants + that pooling too (grid3: a 3x3 grid of 3, 2 and 2 rows and columns; cells: every
cell of the map; max-quadrants: each quadrant's maximum). Photos without landmarks count as
having no hand for every candidate. The maps are cached in --cache (keep it outside the
repository: the photos have no licence).
"""

import argparse
import json
import math
import os
import sys

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import head_candidates  # noqa: E402
import labelled_photos  # noqa: E402
import run_eval  # noqa: E402
from grasp_client import GraspClient  # noqa: E402

BASELINE_COLUMNS = head_candidates.POOLED_END  # the features before the block was added
DEFAULT_LAYERS = ",".join("onnx_node!model_1/model/%s" % name for name in (
    "add_1/add", "add_5/add", "add_8/add", "re_lu_30/Relu6"))
# hand_crop_from_landmarks frames on the wrist, the thumb base and the MCP and PIP joints.
STABLE = [0, 1, 2, 3, 5, 6, 9, 10, 13, 14, 17, 18]
CROP = 224


def recognized_landmarks(data, cache, server_binary, models):
    """{photo name: 21 [x, y, z] image-pixel landmarks of the answer's hand, or None}."""
    path = os.path.join(cache, "landmarks.json")
    if os.path.exists(path):
        with open(path) as f:
            return json.load(f)
    photos = labelled_photos.read_labelled_folder(data)
    server = run_eval.Server(server_binary, models, len(os.sched_getaffinity(0)))
    out = {}
    try:
        with GraspClient(server.url, timeout=120) as client:
            for n, photo in enumerate(photos):
                hand = client.recognize(photo.path).get("hand")
                out[photo.name] = hand["landmarks"] if hand else None
                if n % 100 == 0:
                    sys.stderr.write("block_candidates: recognized %d/%d\n" % (n, len(photos)))
    finally:
        server.stop()
    with open(path, "w") as f:
        json.dump(out, f)
    return out


def upright_rotation(a, b):
    angle = math.pi / 2 - math.atan2(-(b[1] - a[1]), b[0] - a[0])
    return angle - 2 * math.pi * math.floor((angle + math.pi) / (2 * math.pi))


def crop_from_landmarks(points):
    """(centre, side, rotation) as hand_crop_from_landmarks computes them."""
    rotation = upright_rotation(points[0], points[9])
    c, s = math.cos(rotation), math.sin(rotation)
    us = [c * points[i][0] + s * points[i][1] for i in STABLE]
    vs = [-s * points[i][0] + c * points[i][1] for i in STABLE]
    mu, mv = (min(us) + max(us)) / 2, (min(vs) + max(vs)) / 2
    height = max(vs) - min(vs)
    centre = (c * mu - s * mv + s * 0.1 * height, s * mu + c * mv - c * 0.1 * height)
    return centre, 2.0 * max(max(us) - min(us), height), rotation


def warp_crop(image, crop):
    (cx, cy), side, rotation = crop
    scale = side / CROP
    c, s, half = math.cos(rotation) * scale, math.sin(rotation) * scale, CROP / 2
    to_image = np.array([[c, -s, cx - (c * half - s * half)], [s, c, cy - (s * half + c * half)]])
    return cv2.warpAffine(image, cv2.invertAffineTransform(to_image), (CROP, CROP),
                          flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)


def quadrants(nchw):
    mid_y, mid_x = nchw.shape[2] // 2, nchw.shape[3] // 2
    return [nchw[:, :, :mid_y, :mid_x], nchw[:, :, :mid_y, mid_x:], nchw[:, :, mid_y:, :mid_x],
            nchw[:, :, mid_y:, mid_x:]]


def pool_whole_and_quadrants(nchw):
    """(n, 5C): as pool_whole_and_quadrants in landmark_model.cpp, for each of n maps."""
    return np.concatenate([p.mean(axis=(2, 3)) for p in [nchw] + quadrants(nchw)], axis=1)


def pool_grid3(nchw):
    rows = np.array_split(np.arange(nchw.shape[2]), 3)
    cols = np.array_split(np.arange(nchw.shape[3]), 3)
    return np.concatenate([nchw[:, :, r[0]:r[-1] + 1, c[0]:c[-1] + 1].mean(axis=(2, 3))
                           for r in rows for c in cols], axis=1)


POOLS = {"grid3": pool_grid3,
         "cells": lambda nchw: nchw.reshape(len(nchw), -1),
         "max-quadrants": lambda nchw: np.concatenate([p.max(axis=(2, 3))
                                                       for p in quadrants(nchw)], axis=1)}


def inner_maps(names, data, landmarks, layers, network, cache):
    """{layer: (n, C, H, W) float32 array, NaN for photos without landmarks}, cached."""
    out, missing = {}, []
    for layer in layers:
        path = os.path.join(cache, "map_%s.npy" % layer.replace("/", "_").replace("!", "_"))
        if os.path.exists(path):
            out[layer] = np.load(path)
        else:
            missing.append((layer, path))
    if not missing:
        return out
    net = cv2.dnn.readNetFromONNX(network)
    rows = {layer: [] for layer, _ in missing}
    for n, name in enumerate(names):
        points = landmarks.get(name)
        if not points:
            for layer, _ in missing:
                rows[layer].append(None)
            continue
        image = cv2.imread(os.path.join(data, "images", name))
        crop = warp_crop(image, crop_from_landmarks(points))
        net.setInput(cv2.dnn.blobFromImage(crop, 1 / 255.0, swapRB=True))
        for (layer, _), value in zip(missing, net.forward([layer for layer, _ in missing])):
            rows[layer].append(value[0].astype(np.float32))
        if n % 200 == 0:
            sys.stderr.write("block_candidates: read %d/%d\n" % (n, len(names)))
    for layer, path in missing:
        shape = next(v.shape for v in rows[layer] if v is not None)
        out[layer] = np.stack([v if v is not None else np.full(shape, np.nan, np.float32)
                               for v in rows[layer]])
        np.save(path, out[layer])
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--features", required=True)
    parser.add_argument("--data", required=True)
    parser.add_argument("--cache", required=True)
    parser.add_argument("--layers", default=DEFAULT_LAYERS)
    parser.add_argument("--pools", default="", help="of %s, commas between" % ",".join(POOLS))
    parser.add_argument("--only", default="", help="substrings of candidate names, | between")
    parser.add_argument("--server", default=os.path.join(run_eval.ROOT, "build", "grasp-server"))
    parser.add_argument("--models",
                        default=os.path.join(run_eval.ROOT, "build", "models", "default"))
    args = parser.parse_args(argv)
    os.makedirs(args.cache, exist_ok=True)
    data = np.load(args.features)
    names = [str(n) for n in data["names"]]
    x_all = data["features"].astype(np.float64)[:, :BASELINE_COLUMNS]
    y_all, fold, k = data["labels"], data["fold"], len(data["types"])
    group_of, objects = head_candidates.groups_and_objects(data)
    landmarks = recognized_landmarks(args.data, args.cache, args.server, args.models)
    layers = args.layers.split(",")
    pools = [p for p in args.pools.split(",") if p]
    unknown = [p for p in pools if p not in POOLS]
    if unknown:
        parser.error("unknown pooling %s (known: %s)" % (", ".join(unknown), ", ".join(POOLS)))
    maps = inner_maps(names, args.data, landmarks, layers,
                      os.path.join(args.models, "hand_landmark_full.onnx"), args.cache)
    has_hand = np.isfinite(x_all).all(1)
    for value in maps.values():
        has_hand &= np.isfinite(value.reshape(len(value), -1)).all(1)
    print("%d photos, %d with the server's features and landmarks; %d outer folds" % (
        len(names), has_hand.sum(), fold.max() + 1))
    base = np.nan_to_num(x_all)
    candidates = [("baseline (39 + world + 1152 pooled)", base)]
    for layer, value in maps.items():
        value = np.nan_to_num(value)
        block = pool_whole_and_quadrants(value)
        whole = block[:, :value.shape[1]]
        short = layer.split("model/")[-1]
        candidates += [("baseline + %s whole" % short, np.hstack([base, whole])),
                       ("baseline + %s whole and quadrants" % short, np.hstack([base, block])),
                       ("%s whole and quadrants alone" % short, block)]
        candidates += [("baseline + %s whole and quadrants + %s" % (short, pool),
                        np.hstack([base, block, POOLS[pool](value)])) for pool in pools]
    for name, x in candidates:
        if args.only and not any(s in name for s in args.only.split("|")):
            continue
        _, fit = head_candidates.logistic("all")
        r = head_candidates.outer_folds(fit, lambda idx, x=x: x[idx], y_all, fold, has_hand,
                                        group_of, objects, k)
        print("%-52s %5d columns  acc %.3f  nll %.3f  ece %.3f  fused %.3f of %d" % (
            name, x.shape[1], r["acc"], r["nll"], r["ece"], r["fused"], r["known"]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
