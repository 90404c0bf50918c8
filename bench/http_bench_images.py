"""The HTTP benchmark's input images, written as JPEG files.

    http_bench_images.py frames PHOTO OUTDIR N [STEM]   # frame_0.jpg .. : 640x480 whole frames
    http_bench_images.py crops FRAME ANSWER OUTDIR N    # crop_0.jpg ..  : the hand, cut out

A frame is the photo fitted into 640x480 on grey, as a camera frame would hold it (the same frame
bench/hand_pipeline_bench.cpp times). A crop is a square around the hand box the server reported
in ANSWER (its /v1/recognize JSON for FRAME), the paper's setting of images that are already hand
crops. The N variants of each differ in one border pixel, so that their bytes differ while the
work they take does not: no cache, here or on the way, can answer a repeated image.
"""

import json
import sys

import cv2
import numpy as np


def variants(image, directory, stem, count):
    for i in range(count):
        copy = image.copy()
        copy[0, 0] = (i * 37 % 256, i * 91 % 256, i * 53 % 256)
        ok, data = cv2.imencode(".jpg", copy, [cv2.IMWRITE_JPEG_QUALITY, 90])
        assert ok
        with open(f"{directory}/{stem}_{i}.jpg", "wb") as f:
            f.write(data.tobytes())


def frames(photo, directory, count, stem="frame"):
    original = cv2.imread(photo)
    if original is None:
        sys.exit(f"cannot read {photo}")
    scale = min(640 / original.shape[1], 480 / original.shape[0])
    resized = cv2.resize(original, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
    frame = np.full((480, 640, 3), 128, np.uint8)
    top, left = (480 - resized.shape[0]) // 2, (640 - resized.shape[1]) // 2
    frame[top:top + resized.shape[0], left:left + resized.shape[1]] = resized
    variants(frame, directory, stem, count)


def crops(frame_path, answer_path, directory, count):
    frame = cv2.imread(frame_path)
    with open(answer_path) as f:
        hand = json.load(f).get("hand")
    if not hand:
        sys.exit(f"the server found no hand in {frame_path}: no hand crop to benchmark")
    box = hand["box"]
    # A margin of an eighth of the hand on each side, as a hand detector's box would be drawn.
    side = min(1.25 * max(box["width"], box["height"]), frame.shape[0], frame.shape[1])
    cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
    x = int(round(min(max(cx - side / 2, 0), frame.shape[1] - side)))
    y = int(round(min(max(cy - side / 2, 0), frame.shape[0] - side)))
    side = int(side)
    variants(frame[y:y + side, x:x + side], directory, "crop", count)
    print(f"{side}x{side} at ({x}, {y})")


if __name__ == "__main__":
    if len(sys.argv) in (5, 6) and sys.argv[1] == "frames":
        frames(sys.argv[2], sys.argv[3], int(sys.argv[4]), *sys.argv[5:])
    elif len(sys.argv) == 6 and sys.argv[1] == "crops":
        crops(sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5]))
    else:
        sys.exit(__doc__)
