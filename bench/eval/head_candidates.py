#!/usr/bin/env python3
"""Learned-head candidates compared on make eval's folds, offline, on the server's own features.

    head_candidates.py FEATURES.npz [--only NAME,...]

FEATURES.npz comes from dump_features.py: per photo the vector the server stores with an
annotation (39 landmark features, 21 world landmarks, the landmark network's embedding: its 1152
pooled features, then its last block's map pooled whole and by quadrant), the label and
run_eval's fold. For each outer fold, every candidate is fitted on the training part
only; whatever it chooses (penalty, width, k) it chooses by inner cross-validation over the
training part's neighbour groups (grasp_split.make_groups: a run of frames or a take never
straddles inner folds either). Each candidate's outer-fold accuracy is reported once, over all
photos as make eval counts it (a photo without a hand gets the training part's commonest type).
"""

import argparse
import collections
import os
import sys
import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.linear_model import LogisticRegression
from sklearn.model_selection import GroupKFold
from sklearn.neighbors import KNeighborsClassifier
from sklearn.neural_network import MLPClassifier
from sklearn.preprocessing import StandardScaler
from sklearn.decomposition import PCA

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import grasp_split  # noqa: E402

warnings.filterwarnings("ignore", category=ConvergenceWarning)
LANDMARK_FEATURES = 39
WORLD = slice(39, 39 + 63)
POOLED_END = 39 + 63 + 1152  # where the last block's pooled map starts (full landmark model)
INNER_FOLDS = 4


# -- features --------------------------------------------------------------------------------

FINGERS = [(1, 2, 3, 4), (5, 6, 7, 8), (9, 10, 11, 12), (13, 14, 15, 16), (17, 18, 19, 20)]


def engineered(x):
    """Scale-, rotation- and mirror-invariant shape features from the world landmarks."""
    w = x[:, WORLD].reshape(-1, 21, 3)
    palm = np.linalg.norm(w[:, 9] - w[:, 0], axis=1)[:, None] + 1e-9
    i, j = np.triu_indices(21, 1)
    distances = np.linalg.norm(w[:, i] - w[:, j], axis=2) / palm
    angles = []
    for finger in FINGERS:
        chain = (0,) + finger
        for a, b, c in zip(chain, chain[1:], chain[2:]):
            u, v = w[:, b] - w[:, a], w[:, c] - w[:, b]
            cos = (u * v).sum(1) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1) + 1e-9)
            angles.append(np.arccos(np.clip(cos, -1, 1)))
    curl = [np.linalg.norm(w[:, f[3]] - w[:, f[0]], axis=1) /
            (sum(np.linalg.norm(w[:, f[k + 1]] - w[:, f[k]], axis=1) for k in range(3)) + 1e-9)
            for f in FINGERS]
    # The palm frame: x to the middle knuckle, y across the knuckles, z out of the palm, its
    # sign set so that the fingertips lie at z >= 0 on average (a mirror-free frame).
    ex = w[:, 9] - w[:, 0]
    ex /= np.linalg.norm(ex, axis=1, keepdims=True) + 1e-9
    across = w[:, 5] - w[:, 17]
    ey = across - (across * ex).sum(1, keepdims=True) * ex
    ey /= np.linalg.norm(ey, axis=1, keepdims=True) + 1e-9
    ez = np.cross(ex, ey)
    rel = (w - w[:, :1]) / palm[:, :, None]
    local = np.stack([(rel * e[:, None]).sum(2) for e in (ex, ey, ez)], axis=2)
    side = np.sign(local[:, [4, 8, 12, 16, 20], 2].mean(1) + 1e-12)
    local[:, :, 2] *= side[:, None]
    return np.hstack([distances, np.stack(angles, 1), np.stack(curl, 1),
                      local.reshape(len(x), -1)])


def views(x):
    return {"39": x[:, :LANDMARK_FEATURES],
            "39+world": x[:, :39 + 63],
            "all": x,
            "eng": engineered(x),
            "eng+39": np.hstack([engineered(x), x[:, :LANDMARK_FEATURES]]),
            "eng+all": np.hstack([engineered(x), x]),
            "embedding": x[:, 39 + 63:],
            "all but the block": x[:, :POOLED_END],
            "block": x[:, POOLED_END:]}


# -- the current C++ head, replicated -------------------------------------------------------


def softmax(z):
    z = z - z.max(1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(1, keepdims=True)


def cpp_fit(x, y, k, l2, iterations=400):
    """fit_softmax of server/core/softmax_regression.cpp: standardize, Nesterov, fixed step."""
    mean, scale = x.mean(0), x.std(0)
    scale[scale <= 1e-6] = 1.0
    xs = np.hstack([(x - mean) / scale, np.ones((len(x), 1))])
    d1 = xs.shape[1]
    step = 1.0 / (0.5 * d1 + 2.0 * l2)
    w = np.zeros((k, d1))
    previous = w.copy()
    onehot = np.eye(k)[y]
    mask = np.ones_like(w)
    mask[:, -1] = 0
    for t in range(1, iterations + 1):
        look = w + (t - 1.0) / (t + 2.0) * (w - previous)
        p = softmax(xs @ look.T)
        g = (p - onehot).T @ xs / len(x) + 2 * l2 * look * mask
        previous = w
        w = look - step * g
    return lambda z: np.hstack([(z - mean) / scale, np.ones((len(z), 1))]) @ w.T


def fit_temperature(logits, y):
    best = (np.inf, 1.0)
    for t in np.exp(np.linspace(np.log(1 / 20), np.log(20), 400)):
        p = softmax(logits / t)
        loss = -np.log(np.maximum(p[np.arange(len(y)), y], 1e-300)).mean()
        best = min(best, (loss, t))
    return best[1]


def stratified_folds(y, folds, rng):
    fold = np.zeros(len(y), int)
    for label in np.unique(y):
        idx = np.flatnonzero(y == label)
        rng.shuffle(idx)
        fold[idx] = np.arange(len(idx)) % folds
    return fold


def run_folds(y, folds, rng):
    """runs_by_label of softmax_regression.cpp: each label's rows, in their order turned by a
    random offset, cut into `folds` consecutive runs, so neighbours share a fold."""
    fold = np.zeros(len(y), int)
    for label in np.unique(y):
        idx = np.roll(np.flatnonzero(y == label), -int(rng.integers(np.sum(y == label))))
        fold[idx] = np.arange(len(idx)) * folds // len(idx)
    return fold


def cpp_current(x, y, k, groups, held_out=0.25, refit_all=False, shuffled=False):
    """training_service.cpp: 25% held out, penalty by 5-fold CV log-loss, T fitted on the best
    penalty's out-of-fold logits; folds and held-out part are runs of neighbouring rows (rows in
    the order annotated), or shuffled as the server did before. refit_all: the head fitted on
    everything."""
    rng = np.random.default_rng(1)
    folds_of = stratified_folds if shuffled else run_folds
    fold = folds_of(y, 4, rng)
    train = np.flatnonzero(fold != 0) if not refit_all else np.arange(len(y))
    xt, yt = x[train], y[train]
    cv = folds_of(yt, 5, rng)
    best = None
    for l2 in (1e-3, 1e-2, 1e-1, 1.0):
        oof = np.zeros((len(yt), k))
        for f in range(5):
            model = cpp_fit(xt[cv != f], yt[cv != f], k, l2)
            oof[cv == f] = model(xt[cv == f])
        loss = -np.log(softmax(oof)[np.arange(len(yt)), yt] + 1e-12).mean()
        if best is None or loss < best[0]:
            best = (loss, l2, oof)
    t = fit_temperature(best[2], yt)
    model = cpp_fit(xt, yt, k, best[1])
    return lambda z: softmax(model(z) / t), "l2=%g T=%.2f" % (best[1], t)


# -- sklearn candidates with grouped inner CV -----------------------------------------------


def inner_choose(make, grid, x, y, groups, k):
    """The grid value with the least grouped inner-CV log-loss, and its out-of-fold p."""
    splitter = GroupKFold(n_splits=INNER_FOLDS)
    best = None
    for value in grid:
        oof = np.zeros((len(y), k))
        for tr, te in splitter.split(x, y, groups):
            model = make(value).fit(x[tr], y[tr])
            p = np.full((len(te), k), 1e-6)
            p[:, model.classes_] = model.predict_proba(x[te])
            oof[te] = p / p.sum(1, keepdims=True)
        loss = -np.log(np.maximum(oof[np.arange(len(y)), y], 1e-12)).mean()
        acc = (oof.argmax(1) == y).mean()
        if best is None or loss < best[0]:
            best = (loss, value, oof, acc)
    return best


def calibrated(make, grid, x, y, groups, k):
    loss, value, oof, acc = inner_choose(make, grid, x, y, groups, k)
    t = fit_temperature(np.log(np.maximum(oof, 1e-12)), y)
    model = make(value).fit(x, y)

    def predict(z):
        return softmax(np.log(np.maximum(model.predict_proba(z), 1e-12)) / t)
    return predict, "%s T=%.2f innerCV acc %.3f" % (value, t, acc)


class Scaled:
    def __init__(self, model, pca=None):
        self.model, self.pca = model, pca

    def fit(self, x, y):
        self.scaler = StandardScaler().fit(x)
        z = self.scaler.transform(x)
        if self.pca:
            self.reducer = PCA(self.pca, random_state=0).fit(z)
            z = self.reducer.transform(z)
        self.model.fit(z, y)
        self.classes_ = self.model.classes_
        return self

    def predict_proba(self, x):
        z = self.scaler.transform(x)
        if self.pca:
            z = self.reducer.transform(z)
        return self.model.predict_proba(z)


def logistic(view, weight=None, pca=None):
    def fit(x, y, k, groups):
        n = len(y)
        return calibrated(lambda l2: Scaled(LogisticRegression(
            C=1.0 / (2 * n * l2), max_iter=2000, class_weight=weight), pca),
            (1e-3, 1e-2, 1e-1, 1.0), x, y, groups, k)
    return view, fit


def mlp(view, hidden=64, alphas=(1e-1, 1.0, 10.0)):
    def fit(x, y, k, groups):
        return calibrated(lambda alpha: Scaled(MLPClassifier(
            hidden_layer_sizes=(hidden,), alpha=alpha, max_iter=600, early_stopping=False,
            random_state=0)), alphas, x, y, groups, k)
    return view, fit


def knn(view, pca=None):
    def fit(x, y, k, groups):
        return calibrated(lambda n: Scaled(KNeighborsClassifier(n, weights="distance"), pca),
                          (5, 15, 31), x, y, groups, k)
    return view, fit


def ensemble(*members):
    def fit(xs, y, k, groups):
        fitted = [m[1](xs[m[0]], y, k, groups) for m in members]

        def predict(zs):
            return np.mean([f[0](zs[m[0]]) for f, m in zip(fitted, members)], axis=0)
        return predict, " + ".join(f[1] for f in fitted)
    return "*", fit


CANDIDATES = collections.OrderedDict([
    ("current head (C++ replica: 75% of training, GD 400 it)",
     ("all", lambda x, y, k, g: cpp_current(x, y, k, g))),
    ("current head refitted on 100% of training",
     ("all", lambda x, y, k, g: cpp_current(x, y, k, g, refit_all=True))),
    ("current head refitted on 100%, shuffled folds (the server before runs of neighbours)",
     ("all", lambda x, y, k, g: cpp_current(x, y, k, g, refit_all=True, shuffled=True))),
    ("logistic, converged, 39 features", logistic("39")),
    ("logistic, converged, 39+world", logistic("39+world")),
    ("logistic, converged, all", logistic("all")),
    ("logistic, converged, all but the last block's pooled map", logistic("all but the block")),
    ("logistic, converged, the last block's pooled map alone", logistic("block")),
    ("logistic, converged, all, balanced", logistic("all", "balanced")),
    ("logistic, engineered invariant", logistic("eng")),
    ("logistic, engineered + 39", logistic("eng+39")),
    ("logistic, engineered + all", logistic("eng+all")),
    ("logistic, PCA64 of all", logistic("all", pca=64)),
    ("MLP 64, all", mlp("all")),
    ("MLP 64, engineered + all", mlp("eng+all")),
    ("MLP 64, engineered + 39", mlp("eng+39")),
    # Added after the first run: inner CV chose the grid's strongest penalty, 10, every time.
    ("MLP 64, engineered + 39, penalties 10-100", mlp("eng+39", alphas=(10.0, 30.0, 100.0))),
    ("kNN, engineered + 39", knn("eng+39")),
    ("kNN, PCA32 of all", knn("all", pca=32)),
    ("current head (C++ replica) on engineered + all",
     ("eng+all", lambda x, y, k, g: cpp_current(x, y, k, g))),
    ("ensemble: logistic all + logistic engineered", ensemble(logistic("all"), logistic("eng"))),
    ("ensemble: logistic all + MLP all", ensemble(logistic("all"), mlp("all"))),
    ("ensemble: logistic eng+all + MLP eng+all",
     ensemble(logistic("eng+all"), mlp("eng+all"))),
])


def groups_and_objects(data):
    """From a dump_features file: each photo's neighbour group (grasp_split.make_groups: a run
    of frames or a take) and its object's name as Table I compares it ('' for none)."""
    Photo = collections.namedtuple("Photo", "name grasp subject")
    photos = [Photo(str(n), int(g), str(s))
              for n, g, s in zip(data["names"], data["labels"], data["subjects"])]
    group_of = np.zeros(len(photos), int)
    for gi, group in enumerate(grasp_split.make_groups(photos)):
        group_of[group.members] = gi
    return group_of, [str(o).strip().lower() for o in data["objects"]]


def outer_folds(fit, rows, y_all, fold, has_hand, group_of, objects, k):
    """One candidate under the protocol: for each outer fold, `fit` on the training part's
    photos with a hand (`rows(indices)` is what fit and its predict take for those photos), then
    p(g|i) for every test photo (no hand: the training part's prior). Returns image-only accuracy,
    NLL and ECE over all photos, each fold's accuracy, and the fused accuracy on Table I's photos:
    argmax of log p(g|i) - log prior + log (the object's counts in the training part)."""
    correct, nll, notes, per_fold = 0, 0.0, [], []
    confidences, rights = [], []
    fused_right, known = 0, 0
    for f in range(fold.max() + 1):
        train = np.flatnonzero((fold != f) & has_hand)
        test = np.flatnonzero(fold == f)
        prior = np.bincount(y_all[fold != f], minlength=k) + 1.0
        prior /= prior.sum()
        predict, note = fit(rows(train), y_all[train], k, group_of[train])
        notes.append(note)
        p = np.tile(prior, (len(test), 1))
        tested = test[has_hand[test]]
        if len(tested):
            p[has_hand[test]] = predict(rows(tested))
        right = p.argmax(1) == y_all[test]
        correct += right.sum()
        per_fold.append(right.mean())
        nll -= np.log(np.maximum(p[np.arange(len(test)), y_all[test]], 1e-12)).sum()
        counts = collections.defaultdict(lambda: np.zeros(k))
        for i in np.flatnonzero(fold != f):
            if objects[i]:
                counts[objects[i]][y_all[i]] += 1
        for row, i in zip(p, test):
            if objects[i] and objects[i] in counts:
                with np.errstate(divide="ignore"):
                    fused = np.log(row) - np.log(prior) + np.log(counts[objects[i]])
                known += 1
                fused_right += int(fused.argmax() == y_all[i])
        confidences += list(p.max(1))
        rights += list(right)
    confidences, rights = np.array(confidences), np.array(rights)
    bins = np.minimum((confidences * 10).astype(int), 9)
    ece = sum(abs(confidences[bins == b].mean() - rights[bins == b].mean()) *
              (bins == b).mean() for b in range(10) if (bins == b).any())
    return {"acc": correct / len(y_all), "nll": nll / len(y_all), "ece": ece,
            "fused": fused_right / max(known, 1), "known": known, "per_fold": per_fold,
            "notes": " | ".join(notes)}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("features")
    parser.add_argument("--only", default="", help="substrings of names, separated by |")
    args = parser.parse_args(argv)
    data = np.load(args.features)
    x_all, y_all, fold = data["features"].astype(np.float64), data["labels"], data["fold"]
    k = len(data["types"])
    group_of, objects = groups_and_objects(data)
    has_hand = np.isfinite(x_all).all(1)
    x_views = views(np.nan_to_num(x_all))
    chosen = [c for c in CANDIDATES if not args.only or
              any(s in c for s in args.only.split("|"))]
    print("%d photos, %d with a hand, %d features; %d outer folds" % (
        len(y_all), has_hand.sum(), x_all.shape[1], fold.max() + 1))
    for name in chosen:
        view, fit = CANDIDATES[name]
        if view != "*" and x_views[view].shape[1] == 0:
            print("%-58s skipped: these features have no such columns" % name)
            continue
        started = time.time()
        if view == "*":
            def rows(idx):
                return {v: a[idx] for v, a in x_views.items()}
        else:
            def rows(idx, xs=x_views[view]):
                return xs[idx]
        r = outer_folds(fit, rows, y_all, fold, has_hand, group_of, objects, k)
        print("%-58s acc %.3f  nll %.3f  ece %.3f  fused %.3f of %d  (%.0f s)  %s" % (
            name, r["acc"], r["nll"], r["ece"], r["fused"], r["known"], time.time() - started,
            r["notes"]), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
