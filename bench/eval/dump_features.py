#!/usr/bin/env python3
"""The features the built server stores for each labelled photo, with make eval's folds.

    dump_features.py --data DIR --out FILE.npz [--server build/grasp-server]
                     [--models build/models/default] [--folds 3]

Starts the server once on a fresh database, annotates every photo (purpose "training", so no
count moves) and reads each annotation's stored features back from the database: the same
vectors POST /v1/models/train learns from, for offline comparisons of learned heads
(head_candidates.py). A photo's features do not depend on the fold, so one pass serves every
fold. Writes features (NaN rows where no hand was found), labels, names, subjects and
run_eval's fold of each photo. The output holds features of photos without a licence: keep it
out of the repository (build/ is ignored).
"""

import argparse
import os
import shutil
import sqlite3
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import grasp_split  # noqa: E402
import labelled_photos  # noqa: E402
import run_eval  # noqa: E402
from grasp_client import GraspClient  # noqa: E402


def stored_features(server, scratch, count):
    """The features the server stored with each annotation whose source is "KIND:N" (N < count),
    as a count x width float32 matrix in N's order (NaN rows where it stored none, or a vector of
    another width). Reads a copy of the server's SQLite file (with its log: the server may not
    have checkpointed), written at `scratch` and removed after; call before server.stop()."""
    for suffix in ("", "-wal", "-shm"):
        held = os.path.join(server.work, "affordances.db" + suffix)
        if os.path.exists(held):
            shutil.copy(held, scratch + suffix)
    rows = {}
    with sqlite3.connect(scratch) as db:
        for source, blob in db.execute("SELECT source, features FROM annotations"):
            rows[int(source.split(":")[1])] = np.frombuffer(blob or b"", dtype="<f4")
    for suffix in ("", "-wal", "-shm"):
        if os.path.exists(scratch + suffix):
            os.remove(scratch + suffix)
    width = max((len(v) for v in rows.values()), default=0)
    features = np.full((count, width), np.nan, dtype=np.float32)
    for n, v in rows.items():
        if len(v) == width:
            features[n] = v
    return features


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--server", default=os.path.join(run_eval.ROOT, "build", "grasp-server"))
    parser.add_argument("--models",
                        default=os.path.join(run_eval.ROOT, "build", "models", "default"))
    parser.add_argument("--folds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)))
    args = parser.parse_args(argv)

    photos = labelled_photos.read_labelled_folder(args.data)
    server = run_eval.Server(args.server, args.models, args.threads)
    try:
        with GraspClient(server.url, timeout=120) as client:
            grasp_types = client.grasp_types()
            photos = labelled_photos.resolve_grasps(photos, grasp_types)
            taxonomy = [t["id"] for t in grasp_types]
            types = [t for t in taxonomy if any(p.grasp == t for p in photos)]
            fold_of, _ = grasp_split.assign_folds(photos, args.folds, types)
            for n, photo in enumerate(photos):
                client.annotate(photo.path, object=photo.object or None, grasp=photo.grasp,
                                subject=photo.subject or None, source="photo:%d" % n,
                                purpose="training")
                if n % 100 == 0:
                    sys.stderr.write("dump_features: %d/%d\n" % (n, len(photos)))
        features = stored_features(server, args.out + ".db", len(photos))
    finally:
        server.stop()
    width = features.shape[1]
    np.savez_compressed(
        args.out, features=features, labels=np.array([types.index(p.grasp) for p in photos]),
        types=np.array(types), names=np.array([p.name for p in photos]),
        subjects=np.array([p.subject or "" for p in photos]),
        objects=np.array([p.object or "" for p in photos]), fold=np.array(fold_of))
    print("%s: %d photos, %d with features of %d dimensions" % (
        args.out, len(photos), int(np.isfinite(features[:, 0]).sum()), width))
    return 0


if __name__ == "__main__":
    sys.exit(main())
