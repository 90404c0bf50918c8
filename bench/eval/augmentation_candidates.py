#!/usr/bin/env python3
"""Train-time variants of each photo for the learned head, compared on make eval's folds, offline.

    augmentation_candidates.py --data DIR --features F.npz --cache DIR
                               [--sets flip,flip+s080,...] [--server build/grasp-server]

F.npz comes from dump_features.py on DIR: the features the server stores for each photo. Each
variant (a mirror image, a turn of 10 degrees either way, the frame at 0.8 or 1.25 of its size,
a gamma of 0.7) is written as a copy of DIR under --cache and read through the built server by
dump_features.py once (cached there: several minutes a variant). Each set of variants is then
scored as head_candidates.py scores a head: for each outer fold a logistic regression fitted on
the training part's photos and their variants, the penalty chosen by grouped inner
cross-validation (a photo's variants in its photo's group) on the photos' own out-of-fold log-loss,
the temperature fitted on those, and accuracy over all test photos (never a variant), with Table
I's fused answer. The variants hold pixels of photos without a licence: keep --cache out of the
repository.
"""

import argparse
import collections
import csv
import os
import shutil
import sys
import warnings

import cv2
import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold
from sklearn.preprocessing import StandardScaler

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import dump_features  # noqa: E402
import head_candidates  # noqa: E402

warnings.filterwarnings("ignore", category=ConvergenceWarning)
PENALTIES = (1e-3, 1e-2, 1e-1, 1.0)


def turned(image, degrees):
    h, w = image.shape[:2]
    m = cv2.getRotationMatrix2D((w / 2, h / 2), degrees, 1.0)
    return cv2.warpAffine(image, m, (w, h), borderMode=cv2.BORDER_REFLECT)


def gamma(image, g):
    table = np.array([((i / 255.0) ** g) * 255 for i in range(256)]).clip(0, 255)
    return cv2.LUT(image, table.astype(np.uint8))


VARIANTS = collections.OrderedDict([
    ("flip", lambda im: cv2.flip(im, 1)),
    ("rotp", lambda im: turned(im, 10)),
    ("rotm", lambda im: turned(im, -10)),
    ("s080", lambda im: cv2.resize(im, None, fx=0.8, fy=0.8, interpolation=cv2.INTER_AREA)),
    ("s125", lambda im: cv2.resize(im, None, fx=1.25, fy=1.25, interpolation=cv2.INTER_LINEAR)),
    ("gam", lambda im: gamma(im, 0.7)),
])


def variant_features(name, data, cache, server, models):
    """The features of every photo of `data` changed by VARIANTS[name], in dump_features' order."""
    out = os.path.join(cache, name + ".npz")
    if not os.path.exists(out):
        folder = os.path.join(cache, name)
        os.makedirs(os.path.join(folder, "images"), exist_ok=True)
        shutil.copy(os.path.join(data, "labels.csv"), os.path.join(folder, "labels.csv"))
        with open(os.path.join(data, "labels.csv")) as f:
            for row in csv.DictReader(f):
                image = cv2.imread(os.path.join(data, "images", row["file"]))
                cv2.imwrite(os.path.join(folder, "images", row["file"]), VARIANTS[name](image),
                            [cv2.IMWRITE_JPEG_QUALITY, 95])
        dump_features.main(["--data", folder, "--out", out, "--server", server,
                            "--models", models])
    return np.load(out)["features"].astype(np.float64)


def with_variants(variants, group_of, y_all):
    """A head_candidates fit over photo indices that also fits on the photos' variants."""
    def fit(idx, y, k, groups):
        rows, owner, is_photo = [], [], []
        for n, x in enumerate(variants):
            found = idx[np.isfinite(x[idx]).all(1)]
            rows.append(x[found])
            owner.append(found)
            is_photo.append(np.full(len(found), n == 0))
        x, owner, is_photo = np.vstack(rows), np.concatenate(owner), np.concatenate(is_photo)
        labels, groups = y_all[owner], group_of[owner]
        scaler = StandardScaler().fit(x)
        z = scaler.transform(x)
        best = None
        for l2 in PENALTIES:
            oof = np.zeros((len(labels), k))
            for tr, te in GroupKFold(n_splits=head_candidates.INNER_FOLDS).split(z, labels, groups):
                model = LogisticRegression(C=1.0 / (2 * len(tr) * l2), max_iter=3000)
                oof[te] = model.fit(z[tr], labels[tr]).predict_proba(z[te])
            loss = -np.log(np.maximum(oof[is_photo, labels[is_photo]], 1e-12)).mean()
            if best is None or loss < best[0]:
                best = (loss, l2, oof)
        t = head_candidates.fit_temperature(np.log(np.maximum(best[2][is_photo], 1e-12)),
                                            labels[is_photo])
        model = LogisticRegression(C=1.0 / (2 * len(labels) * best[1]), max_iter=3000)
        model.fit(z, labels)

        def predict(test_idx):
            p = model.predict_proba(scaler.transform(variants[0][test_idx]))
            return head_candidates.softmax(np.log(np.maximum(p, 1e-12)) / t)
        return predict, "l2=%g T=%.2f rows=%d" % (best[1], t, len(labels))
    return fit


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", required=True)
    parser.add_argument("--features", required=True)
    parser.add_argument("--cache", required=True)
    parser.add_argument("--sets", default="none,flip,s080,flip+s080,flip+rotp+rotm,"
                        "flip+s080+s125,flip+gam,flip+rotp+rotm+s080+s125+gam",
                        help="comma-separated sets of variants joined by +; none: photos only")
    parser.add_argument("--server", default=os.path.join(head_candidates.HERE, "..", "..",
                                                         "build", "grasp-server"))
    parser.add_argument("--models", default=os.path.join(head_candidates.HERE, "..", "..",
                                                         "build", "models", "default"))
    args = parser.parse_args(argv)
    data = np.load(args.features)
    x_all, y_all, fold = data["features"].astype(np.float64), data["labels"], data["fold"]
    k = len(data["types"])
    group_of, objects = head_candidates.groups_and_objects(data)
    has_hand = np.isfinite(x_all).all(1)
    os.makedirs(args.cache, exist_ok=True)
    for chosen in args.sets.split(","):
        names = [] if chosen == "none" else chosen.split("+")
        variants = [x_all] + [variant_features(n, args.data, args.cache, args.server, args.models)
                              for n in names]
        r = head_candidates.outer_folds(with_variants(variants, group_of, y_all), lambda i: i,
                                        y_all, fold, has_hand, group_of, objects, k)
        print("%-40s acc %.3f  nll %.3f  ece %.3f  fused %.3f of %d  %s" % (
            chosen, r["acc"], r["nll"], r["ece"], r["fused"], r["known"], r["notes"]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
