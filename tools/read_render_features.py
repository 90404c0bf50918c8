#!/usr/bin/python3
"""Reads rendered hands through the built server: the 39 features the landmark model gives for each.

    /usr/bin/python3 tools/read_render_features.py --renders OUT [OUT ...] --out FEATURES.npz \
        [--server build/grasp-server] [--models build/models/default] [--paste 0.5] [--seed 1]

OUT is a folder tools/render_grasp_hands.py wrote (RGBA PNGs and labels.csv). Each render is
put on a background (a plain colour, a smooth noise, or a gradient with a few blocks of clutter),
mirrored for half of them (a left hand), then either kept whole with a margin around it (the
crop look's setting: the hand fills the image) or, for a `--paste` share, shrunk so the hand is
40-100 px and pasted into a 640x480 frame (aist-hand's setting: people seen from a few metres),
blurred a little, given sensor noise and JPEG-compressed. Every image is annotated through
`POST /v1/annotations` with purpose "training" on a fresh database (the server started by
bench/eval/run_eval.py's Server), and the stored feature vectors are read back from SQLite as
bench/eval/dump_features.py does. Writes features (the first 39 are the grasp head's; NaN rows
where no hand was found), labels (indices into the taxonomy), grasp names, the source folder and
file, and whether each was pasted. Prints the hand-found rate, whole and pasted.
"""

import argparse
import csv
import os
import sys
import time

import cv2
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "bench", "eval"))
sys.path.insert(0, os.path.join(ROOT, "clients", "python"))

import dump_features  # noqa: E402
import run_eval  # noqa: E402
from grasp_client import GraspClient  # noqa: E402
import train_grasp_head as head  # noqa: E402  (beside this script)


def colour(rng):
    """A muted colour (BGR): rooms and labs are greyer than uniform RGB."""
    grey = rng.uniform(30, 220)
    return grey + rng.uniform(0.2, 0.7) * (rng.uniform(20, 235, 3) - grey)


def background(height, width, rng):
    """A plain colour, smooth noise or a gradient with clutter: BGR float32 in 0..255."""
    kind = rng.integers(3)
    if kind == 0:
        return np.ones((height, width, 3), np.float32) * colour(rng).astype(np.float32)
    if kind == 1:
        cells = rng.integers(3, 24)
        small = rng.uniform(0, 1, (cells, max(2, cells * width // height), 1)).astype(np.float32)
        mix = cv2.resize(small, (width, height), interpolation=cv2.INTER_CUBIC)[:, :, None]
        a, b = colour(rng), colour(rng)
        return (np.clip(mix, 0, 1) * a + (1 - np.clip(mix, 0, 1)) * b).astype(np.float32)
    t = np.linspace(0, 1, height, dtype=np.float32)[:, None, None]
    a, b = colour(rng), colour(rng)
    image = np.broadcast_to(t * a + (1 - t) * b, (height, width, 3)).astype(np.float32).copy()
    for _ in range(rng.integers(0, 6)):
        x0, y0 = rng.integers(0, width), rng.integers(0, height)
        x1, y1 = x0 + rng.integers(10, width // 2), y0 + rng.integers(10, height // 2)
        cv2.rectangle(image, (int(x0), int(y0)), (int(x1), int(y1)),
                      tuple(float(v) for v in colour(rng)), -1)
    return image


def over(canvas, rgba, x, y):
    """Alpha-composites rgba (h, w, 4 uint8) onto canvas at (x, y), clipped to the canvas."""
    h, w = rgba.shape[:2]
    x0, y0, x1, y1 = max(x, 0), max(y, 0), min(x + w, canvas.shape[1]), min(y + h, canvas.shape[0])
    if x1 <= x0 or y1 <= y0:
        return canvas
    part = rgba[y0 - y:y1 - y, x0 - x:x1 - x].astype(np.float32)
    alpha = part[:, :, 3:4] / 255.0
    canvas[y0:y1, x0:x1] = part[:, :, :3] * alpha + canvas[y0:y1, x0:x1] * (1 - alpha)
    return canvas


def compose(rgba, pasted, rng):
    """The image the server reads (JPEG bytes)."""
    if rng.uniform() < 0.5:
        rgba = rgba[:, ::-1].copy()  # a left hand
    if pasted:
        # The drawn part's box (hand, object and forearm) 50-130 px: a hand of about 40-100.
        ys, xs = np.nonzero(rgba[:, :, 3] > 16)
        extent = max(xs.max() - xs.min(), ys.max() - ys.min(), 1) if len(xs) else rgba.shape[0]
        side = max(8, int(round(rgba.shape[0] * rng.uniform(50, 130) / extent)))
        small = cv2.resize(rgba, (side, side), interpolation=cv2.INTER_AREA)
        canvas = background(480, 640, rng)
        x = int(rng.integers(0, max(1, 640 - side)))
        y = int(rng.integers(0, max(1, 480 - side)))
        image = over(canvas, small, x, y)
        sigma = rng.uniform(0.0, 1.0)
    else:
        margin = int(rgba.shape[0] * rng.uniform(0.0, 0.3))
        side = rgba.shape[0] + 2 * margin
        image = over(background(side, side, rng), rgba, margin, margin)
        sigma = rng.uniform(0.0, 0.6)
    if sigma > 0.2:
        image = cv2.GaussianBlur(image, (0, 0), sigma)
    image = image + rng.normal(0, rng.uniform(1, 6), image.shape).astype(np.float32)
    image = np.clip(image, 0, 255).astype(np.uint8)
    ok, data = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, int(rng.integers(60, 96))])
    assert ok
    return data.tobytes()


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--renders", nargs="+", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--server", default=os.path.join(ROOT, "build", "grasp-server"))
    parser.add_argument("--models", default=os.path.join(ROOT, "build", "models", "default"))
    parser.add_argument("--paste", type=float, default=0.5, help="share pasted into 640x480")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)))
    parser.add_argument("--keep-images", metavar="DIR", help="also write the composed JPEGs here")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    items = []
    for folder in args.renders:
        with open(os.path.join(folder, "labels.csv")) as f:
            items += [(folder, row["file"], row["grasp"]) for row in csv.DictReader(f)]
    pasted = rng.uniform(size=len(items)) < args.paste
    if args.keep_images:
        os.makedirs(args.keep_images, exist_ok=True)
    start = time.time()
    server = run_eval.Server(args.server, args.models, args.threads)
    try:
        with GraspClient(server.url, timeout=120) as client:
            for n, (folder, name, grasp) in enumerate(items):
                rgba = cv2.imread(os.path.join(folder, name), cv2.IMREAD_UNCHANGED)
                data = compose(rgba, pasted[n], rng)
                if args.keep_images:
                    with open(os.path.join(args.keep_images, "%05d.jpg" % n), "wb") as f:
                        f.write(data)
                client.annotate(data, object=None, grasp=grasp, source="render:%d" % n,
                                purpose="training")
                if n % 200 == 0:
                    sys.stderr.write("read_render_features: %d/%d (%.1f s)\n" % (
                        n, len(items), time.time() - start))
        features = dump_features.stored_features(server, args.out + ".db", len(items))
    finally:
        server.stop()
    found = np.isfinite(features[:, 0])
    np.savez_compressed(
        args.out, features=features,
        labels=np.array([head.TAXONOMY.index(g) for _, _, g in items]),
        grasps=np.array([g for _, _, g in items]), folders=np.array([f for f, _, _ in items]),
        files=np.array([n for _, n, _ in items]), pasted=pasted)
    print("%s: %d renders in %.0f s; hand found %d/%d whole (%.3f), %d/%d pasted (%.3f)" % (
        args.out, len(items), time.time() - start, found[~pasted].sum(), (~pasted).sum(),
        found[~pasted].mean(), found[pasted].sum(), pasted.sum(), found[pasted].mean()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
