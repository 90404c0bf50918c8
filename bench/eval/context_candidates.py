#!/usr/bin/env python3
"""Does the image region around the hand (the grasped object) help the learned head? Offline.

    context_candidates.py --features FEATURES.npz --boxes BOXES.json --data DIR --cache DIR
                          [--scales 2,3] [--only NAME|NAME] [--mobilenet FILE.onnx]

FEATURES.npz comes from dump_features.py (the server's stored vector per photo, labels, make
eval's folds); BOXES.json maps each photo's name to the hand box the built server answers in
POST /v1/recognize ("hand": {"box": {x, y, width, height}}), or null where it found no hand.
For each photo with a hand, a square context crop centred on the box, side s x max(w, h)
(s in --scales), is cut from the photo: where it leaves the image, HOG sees the border pixels
repeated and the colour histogram counts only the pixels inside the image. Blocks:

- hog: cv2.HOGDescriptor of the grey crop resized to 64x64 (64x64 window, 16x16 blocks,
  8x8 stride and cells, 9 bins: 1764 values), computable the same way by OpenCV in C++;
- hsv: a normalized 8x4x4 HSV histogram of the crop (128 values), the object's colours;
- mnv2 (an upper bound only, the weights are not the project's to ship): MobileNetV2's pooled
  penultimate layer (1280 values) of the crop resized to 224x224, RGB, (x - 127.5) / 127.5.

Each candidate is head_candidates.logistic on a view (every column standardized inside the fit,
penalty chosen by grouped inner 4-fold CV log-loss, temperature fitted on the inner out-of-fold
probabilities), under head_candidates.py's protocol (its outer_folds), printed with each outer
fold's accuracy too: fit on the training part's photos with a hand, image-only accuracy
over every photo (no hand: the training part's prior), fused accuracy on Table I's photos
(log p(g|i) - log prior + log counts of the object in the training part). A photo whose hand
features exist but whose box is missing (or the reverse) is counted as having no hand for every
candidate, baseline included, so all candidates see the same photos.

Derived features are cached in --cache (keep it outside the repository: the photos have no
licence).
"""

import argparse
import collections
import json
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import head_candidates as hc  # noqa: E402
import labelled_photos  # noqa: E402

import cv2  # noqa: E402

cv2.setNumThreads(1)


# -- context crops and their features --------------------------------------------------------


def crop_window(box, scale, width, height):
    """(x0, y0, side) of the square crop centred on the box, in image pixels (may overhang)."""
    cx, cy = box["x"] + box["width"] / 2.0, box["y"] + box["height"] / 2.0
    side = max(8, int(round(scale * max(box["width"], box["height"]))))
    return int(round(cx - side / 2.0)), int(round(cy - side / 2.0)), side


def padded_crop(image, x0, y0, side):
    """The square crop, border pixels repeated where it leaves the image."""
    h, w = image.shape[:2]
    left, top = max(0, -x0), max(0, -y0)
    right, bottom = max(0, x0 + side - w), max(0, y0 + side - h)
    inside = image[max(0, y0):min(h, y0 + side), max(0, x0):min(w, x0 + side)]
    if left or top or right or bottom:
        inside = cv2.copyMakeBorder(inside, top, bottom, left, right, cv2.BORDER_REPLICATE)
    return inside


def clipped_crop(image, x0, y0, side):
    h, w = image.shape[:2]
    return image[max(0, y0):min(h, y0 + side), max(0, x0):min(w, x0 + side)]


HOG = cv2.HOGDescriptor((64, 64), (16, 16), (8, 8), (8, 8), 9)


def hog_block(bgr_square):
    grey = cv2.cvtColor(bgr_square, cv2.COLOR_BGR2GRAY)
    grey = cv2.resize(grey, (64, 64), interpolation=cv2.INTER_AREA)
    return HOG.compute(grey).ravel()


def hsv_block(bgr_clipped):
    hsv = cv2.cvtColor(bgr_clipped, cv2.COLOR_BGR2HSV)
    hist = cv2.calcHist([hsv], [0, 1, 2], None, [8, 4, 4], [0, 180, 0, 256, 0, 256]).ravel()
    return hist / max(hist.sum(), 1.0)


def mnv2_block(net, bgr_square):
    blob = cv2.dnn.blobFromImage(bgr_square, 1 / 127.5, (224, 224), (127.5, 127.5, 127.5),
                                 swapRB=True, crop=False)
    net.setInput(blob)
    return net.forward("features").ravel()


def context_features(photos, boxes, scale, mobilenet, cache):
    """{block: (n, d) array, NaN rows without a box}, cached per scale; and ms per photo."""
    path = os.path.join(cache, "context_s%g.npz" % scale)
    if os.path.exists(path):
        data = np.load(path)
        return {k: data[k] for k in data.files if not k.startswith("ms_")}, \
            {k[3:]: float(data[k]) for k in data.files if k.startswith("ms_")}
    net = cv2.dnn.readNetFromONNX(mobilenet) if mobilenet else None
    blocks = collections.defaultdict(list)
    spent = collections.Counter()
    counted = 0
    dims = {"hog": 1764, "hsv": 128, "mnv2": 1280}
    for photo in photos:
        box = boxes.get(photo.name)
        if not box:
            for b in dims:
                if b != "mnv2" or net is not None:
                    blocks[b].append(np.full(dims[b], np.nan, np.float32))
            continue
        image = cv2.imread(photo.path, cv2.IMREAD_COLOR)
        x0, y0, side = crop_window(box, scale, image.shape[1], image.shape[0])
        t0 = time.perf_counter()
        square = padded_crop(image, x0, y0, side)
        blocks["hog"].append(hog_block(square))
        t1 = time.perf_counter()
        blocks["hsv"].append(hsv_block(clipped_crop(image, x0, y0, side)))
        t2 = time.perf_counter()
        spent["hog"] += t1 - t0
        spent["hsv"] += t2 - t1
        if net is not None:
            blocks["mnv2"].append(mnv2_block(net, square))
            spent["mnv2"] += time.perf_counter() - t2
        counted += 1
    out = {b: np.array(v, np.float32) for b, v in blocks.items()}
    ms = {b: 1000.0 * spent[b] / max(counted, 1) for b in out}
    np.savez_compressed(path, **out, **{"ms_" + b: v for b, v in ms.items()})
    return out, ms


def evaluate(name, fit, x, y_all, fold, has_hand, group_of, objects, k):
    started = time.time()
    r = hc.outer_folds(fit, lambda idx: x[idx], y_all, fold, has_hand, group_of, objects, k)
    print("%-34s acc %.3f  nll %.3f  ece %.3f  fused %.3f of %d  folds %s  (%.0f s)  %s" % (
        name, r["acc"], r["nll"], r["ece"], r["fused"], r["known"],
        "/".join("%.3f" % a for a in r["per_fold"]), time.time() - started, r["notes"]),
        flush=True)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--features", required=True)
    parser.add_argument("--boxes", required=True)
    parser.add_argument("--data", required=True)
    parser.add_argument("--cache", required=True)
    parser.add_argument("--scales", default="2,3")
    parser.add_argument("--mobilenet", default="")
    parser.add_argument("--only", default="", help="view names, exactly, separated by |")
    parser.add_argument("--after", action="store_true",
                        help="the candidates added after the first run's outer-fold results "
                             "(see AFTER_FIRST_RUN) instead of the planned ones")
    args = parser.parse_args(argv)

    data = np.load(args.features)
    x_all, y_all, fold = data["features"].astype(np.float64), data["labels"], data["fold"]
    names = [str(n) for n in data["names"]]
    photos = labelled_photos.read_labelled_folder(args.data)
    if [p.name for p in photos] != names:
        raise SystemExit("the photos' order differs from FEATURES.npz")
    with open(args.boxes) as f:
        boxes = json.load(f)
    k = len(data["types"])
    group_of, objects = hc.groups_and_objects(data)
    features_ok = np.isfinite(x_all).all(1)
    box_ok = np.array([bool(boxes.get(n)) for n in names])
    has_hand = features_ok & box_ok
    print("%d photos: %d with hand features, %d with a box, %d with both; %d outer folds" % (
        len(names), features_ok.sum(), box_ok.sum(), has_hand.sum(), fold.max() + 1))
    server = np.nan_to_num(x_all)
    views = {"all": server, "eng+all": np.hstack([hc.engineered(server), server])}
    for scale in [float(s) for s in args.scales.split(",")]:
        blocks, ms = context_features(photos, boxes, scale, args.mobilenet, args.cache)
        print("scale %g: %s" % (scale, ", ".join("%s %d values %.2f ms/photo" % (
            b, v.shape[1], ms[b]) for b, v in blocks.items())), flush=True)
        blocks = {b: np.nan_to_num(v.astype(np.float64)) for b, v in blocks.items()}
        blocks["hog+hsv"] = np.hstack([blocks["hog"], blocks["hsv"]])
        for b, v in blocks.items():
            views["s%g %s" % (scale, b)] = v
            views["all + s%g %s" % (scale, b)] = np.hstack([server, v])
    order = ["all", "eng+all"] + sorted((v for v in views if v.startswith("all + ")),
                                        key=lambda v: (v.split()[2], v)) + \
        sorted(v for v in views if v.startswith("s"))
    if args.after:
        for view in order:
            if not view.startswith("all + "):
                continue
            for label, fit in after_first_run(server.shape[1]):
                name = "%s, %s" % (view, label)
                if args.only and not any(s == name for s in args.only.split("|")):
                    continue
                evaluate(name, fit, views[view], y_all, fold, has_hand, group_of, objects, k)
        return 0
    for view in order:
        if args.only and not any(s == view for s in args.only.split("|")):
            continue
        _, fit = hc.logistic(view)
        evaluate("logistic " + view, fit, views[view], y_all, fold, has_hand, group_of,
                 objects, k)
    return 0


# -- added after the first run -----------------------------------------------------------------
# The first run's inner CV chose the grid's strongest penalty (1.0) for most HOG candidates and
# every context block lowered outer accuracy. Two variants were then added, both choosing by inner
# CV only, but chosen as ideas after the outer-fold results had been seen:
# - "wide grid": the same logistic, penalties 1e-3 ... 100;
# - "late": two logistic heads, one on the server's features and one on the context block, each
#   with its own inner-CV penalty and temperature, their probabilities averaged.


def after_first_run(split):
    def wide(x, y, k, groups):
        n = len(y)
        return hc.calibrated(lambda l2: hc.Scaled(hc.LogisticRegression(
            C=1.0 / (2 * n * l2), max_iter=2000)), (1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0),
            x, y, groups, k)

    def late(x, y, k, groups):
        _, fit = hc.logistic("")
        hand, hand_note = fit(x[:, :split], y, k, groups)
        context, context_note = fit(x[:, split:], y, k, groups)

        def predict(z):
            return 0.5 * (hand(z[:, :split]) + context(z[:, split:]))
        return predict, hand_note + " + " + context_note
    return [("wide grid", wide), ("late", late)]


if __name__ == "__main__":
    sys.exit(main())
