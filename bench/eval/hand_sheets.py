#!/usr/bin/env python3
"""Contact sheets of the hands the built server finds, to check by eye which hand it chose.

    hand_sheets.py --data DIR --out OUTDIR [--pick random|lowest-quality] [--count 48]
                   [--seed 7] [--server build/grasp-server] [--models build/models/default]

Starts the server on a fresh database, recognizes the photos of a labelled folder (the layouts
make eval reads) and draws, on each photo, the hand the top-level answer uses (green box, its
landmarks in red) and every other hand it returned (orange boxes), numbered, 12 photos to a PNG
sheet. `--pick random` draws `count` photos with `seed` (recognizing only those);
`--pick lowest-quality` recognizes every photo and shows the `count` whose chosen hand has the
lowest tracker quality, where a wrong hand is likeliest. OUTDIR gets sheet-N.png and index.csv
(tile, photo, grasp, chosen box, score, quality, how many other hands), and the script prints
how many photos had no hand and how many had more than one. Which hand grasps is not in the
labels: the sheets are for a person to judge. Photos without a licence stay out of the
repository: write OUTDIR outside it (build/ is ignored).
"""

import argparse
import csv
import os
import random
import sys

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import labelled_photos  # noqa: E402
import run_eval  # noqa: E402
from grasp_client import GraspClient  # noqa: E402

PER_SHEET = 12
COLUMNS = 3
TILE = (426, 320)  # width, height of one photo on a sheet
CHOSEN = (0, 255, 0)
OTHER = (0, 165, 255)
LANDMARK = (0, 0, 255)


def hands_of(answer):
    """(chosen hand or None, other hands) of a POST /v1/recognize answer."""
    return answer.get("hand"), answer.get("other_hands") or []


def draw_box(image, box, colour):
    x, y = int(box["x"]), int(box["y"])
    cv2.rectangle(image, (x - 3, y - 3), (x + int(box["width"]) + 3, y + int(box["height"]) + 3),
                  colour, 2)


def tile(path, answer, number):
    """The photo with its hands drawn, shrunk to TILE and numbered."""
    image = cv2.imread(path)
    if image is None:
        raise RuntimeError("cannot read %s" % path)
    chosen, others = hands_of(answer)
    for hand in others:
        draw_box(image, hand["box"], OTHER)
    if chosen:
        draw_box(image, chosen["box"], CHOSEN)
        for x, y, _ in chosen.get("landmarks") or []:
            cv2.circle(image, (int(x), int(y)), 2, LANDMARK, -1)
    small = cv2.resize(image, TILE, interpolation=cv2.INTER_AREA)
    label = str(number) if chosen else "%d: no hand" % number
    cv2.putText(small, label, (6, 26), cv2.FONT_HERSHEY_SIMPLEX, 0.8, (255, 255, 0), 2)
    return small


def sheets(tiles):
    """Tiles laid out PER_SHEET to an image, COLUMNS wide, the last sheet padded with black."""
    blank = np.zeros((TILE[1], TILE[0], 3), np.uint8)
    for start in range(0, len(tiles), PER_SHEET):
        group = tiles[start:start + PER_SHEET]
        group += [blank] * (-len(group) % COLUMNS)
        rows = [np.hstack(group[r:r + COLUMNS]) for r in range(0, len(group), COLUMNS)]
        yield np.vstack(rows)


def picked(answers, pick, count):
    """The indices of the answers to show, in the order shown: all of them for "random" (the
    sample was drawn before recognizing), else the `count` lowest-quality chosen hands."""
    if pick == "random":
        return list(range(len(answers)))
    with_hand = [n for n in range(len(answers)) if answers[n].get("hand")]
    with_hand.sort(key=lambda n: answers[n]["hand"]["quality"])
    return with_hand[:count]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--pick", choices=("random", "lowest-quality"), default="random")
    parser.add_argument("--count", type=int, default=48)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--server", default=os.path.join(run_eval.ROOT, "build", "grasp-server"))
    parser.add_argument("--models",
                        default=os.path.join(run_eval.ROOT, "build", "models", "default"))
    parser.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)))
    args = parser.parse_args(argv)
    if args.count < 1:
        parser.error("--count must be at least 1")

    photos = labelled_photos.read_labelled_folder(args.data)
    if args.pick == "random":
        photos = random.Random(args.seed).sample(photos, min(args.count, len(photos)))
    server = run_eval.Server(args.server, args.models, args.threads)
    try:
        with GraspClient(server.url, timeout=120) as client:
            answers = [client.recognize(photo.path) for photo in photos]
    finally:
        server.stop()

    shown = picked(answers, args.pick, args.count)
    os.makedirs(args.out, exist_ok=True)
    with open(os.path.join(args.out, "index.csv"), "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["tile", "photo", "grasp", "x", "y", "width", "height", "score", "quality",
                      "other_hands"])
        for number, n in enumerate(shown):
            chosen, others = hands_of(answers[n])
            hand = ([("%.1f" % chosen["box"][k]) for k in ("x", "y", "width", "height")]
                    + [("%.3f" % chosen[k]) for k in ("score", "quality")]) if chosen else [""] * 6
            out.writerow([number, photos[n].name, photos[n].grasp] + hand + [len(others)])
    tiles = [tile(photos[n].path, answers[n], number) for number, n in enumerate(shown)]
    for number, sheet in enumerate(sheets(tiles)):
        cv2.imwrite(os.path.join(args.out, "sheet-%d.png" % number), sheet)

    no_hand = sum(1 for a in answers if not a.get("hand"))
    several = sum(1 for a in answers if a.get("other_hands"))
    print("%d photos recognized: %d without a hand, %d with more than one; %d shown on %d sheets "
          "in %s (index.csv says which tile is which photo)"
          % (len(answers), no_hand, several, len(shown), -(-len(shown) // PER_SHEET), args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
