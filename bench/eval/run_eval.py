#!/usr/bin/env python3
"""The paper's Table I on a folder of labelled photos, measured through the built server's HTTP API.

    run_eval.py --data DIR [--server build/grasp-server] [--models build/models/default]
                [--out build/eval] [--folds 3] [--threads CORES] [--varied CSV] [--bins 10]

What it does (README, "Right on real photos", says why):
1. Reads DIR (labels.csv, or DIR/<grasp>/<image> with an optional objects.csv; see
   labelled_photos.py) and splits it into K folds that keep near-duplicate frames and takes on
   one side and each subject in one fold (grasp_split.py).
2. For each fold, starts the built server itself (127.0.0.1, a port it picks, a fresh database in
   a temporary folder, --threads CORES) and, only through its endpoints:
   a. replaces the whole affordance table by the training part's grasp counts per object
      (PUT /v1/affordances.csv?replace=true; no seeded object stays) and checks it with
      GET /v1/objects; recognizes the fold's photos with the default model (POST /v1/recognize,
      the object when the photo names one);
   b. loads the reference varied table instead (its names matched to the dataset's) and
      recognizes the fold's photos whose object it holds;
   c. annotates every training photo (POST /v1/annotations: object, grasp, subject, purpose
      "training", so no affordance count moves), one after
      another so the annotations' order, and with it the training's held-out quarter, is the
      same in every run; trains (POST /v1/models/train, polling GET) and records whether the
      learned head was accepted;
   d. repeats a and b with whatever model the server now serves.
   Then stops the server (SIGTERM; it must exit 0) and removes its folder.
3. Pools the predictions (each photo is predicted once per model and source, by a fold that did
   not train on it) and prints the report; writes it as report.md and every number in
   report.json, and the reliability plot as reliability.png, in --out. Beside the default model
   as served it reports it recalibrated out of fold (recalibration.py): a temperature and prior
   mix fitted on the other folds' photos, applied after the server answered.

Metrics are over the dataset's own types (grasp_metrics.py). Only the timings differ between two
runs on the same folder.
"""

import argparse
import concurrent.futures
import datetime
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(ROOT, "clients", "python"))

import affordance_tables  # noqa: E402
import grasp_metrics as gm  # noqa: E402
import grasp_split  # noqa: E402
import labelled_photos  # noqa: E402
import recalibration  # noqa: E402
from grasp_client import GraspClient, GraspError  # noqa: E402
from report_format import Report, number  # noqa: E402
from reliability_plot import write_reliability_png  # noqa: E402

SOURCES = ("training_part", "varied")
SOURCE_TITLES = {"training_part": "the training part's labels",
                 "varied": "the reference varied table"}
MODEL_TITLES = {"default": "the default model (as `make run` serves it; nothing learned here)",
                "learned": "learned through the endpoints (annotations + /v1/models/train)"}
METHODS = (("classifier", "image only"), ("affordance", "affordance only"), ("fused", "fused"))
# The targets, printed beside what was measured; nothing here is tuned to them.
TARGETS = [
    ("learned", "image-only accuracy, all photos", ">=", 0.85),
    ("learned", "fused accuracy, known-object photos", ">=", 0.90),
    ("learned", "fused > image-only and > affordance-only, known-object photos", ">", None),
    ("default", "image-only accuracy, all photos", ">=", 0.60),
    ("default", "fused >= affordance-only, known-object photos", ">=", None),
    ("default", "ECE of p(g|i), all photos", "<=", 0.10),
    ("default", "hand found, all photos", ">=", 0.97),
]


class Phases:
    """Wall time per phase, summed over folds; each phase's start is noted on stderr."""

    def __init__(self):
        self.seconds = {}
        self.order = []
        self.started = time.monotonic()
        self.fold = ""

    def time(self, phase):
        phases = self

        class Span:
            def __enter__(self):
                self.start = time.monotonic()
                sys.stderr.write("run_eval: %6.1f s %s%s\n" % (
                    self.start - phases.started, phases.fold, phase))

            def __exit__(self, *exc):
                if phase not in phases.seconds:
                    phases.order.append(phase)
                    phases.seconds[phase] = 0.0
                phases.seconds[phase] += time.monotonic() - self.start

        return Span()


class Server:
    """The built grasp-server on 127.0.0.1 with a fresh database, started and stopped here."""

    def __init__(self, binary, models, threads):
        self.work = tempfile.mkdtemp(prefix="grasp-eval-")
        self.log_path = os.path.join(self.work, "server.log")
        self.log = open(self.log_path, "wb")
        self.process = subprocess.Popen(
            [binary, "--host", "127.0.0.1", "--port", "0", "--db",
             os.path.join(self.work, "affordances.db"), "--models", models, "--threads",
             str(threads), "--static", os.path.join(self.work, "no-static")],
            stdout=self.log, stderr=subprocess.STDOUT)
        self.url = self._wait_for_url(30)
        with GraspClient(self.url, timeout=5, retries=0) as client:
            if not client.wait_until_ready(timeout=120):
                self.stop()
                raise RuntimeError("the server did not become ready:\n" + self.log_tail())

    def _wait_for_url(self, seconds):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            with open(self.log_path, errors="replace") as f:
                match = re.search(r"listening on (http://127\.0\.0\.1:\d+)", f.read())
            if match:
                return match.group(1)
            if self.process.poll() is not None:
                break
            time.sleep(0.05)
        self.stop()
        raise RuntimeError("the server did not start:\n" + self.log_tail())

    def log_tail(self, lines=20):
        with open(self.log_path, errors="replace") as f:
            return "".join(f.readlines()[-lines:])

    def stop(self):
        """SIGTERM, then the status (SIGKILL after 30 s); removes the folder. Returns the status."""
        if self.process.poll() is None:
            self.process.terminate()
        try:
            status = self.process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            self.process.kill()
            status = self.process.wait()
        self.log.close()
        tail = self.log_tail()
        shutil.rmtree(self.work, ignore_errors=True)
        if status != 0:
            raise RuntimeError("the server exited %s:\n%s" % (status, tail))
        return status


def recognize_all(url, jobs, threads):
    """{index: answer} for [(index, path, object or None)], `threads` clients side by side."""
    local = threading.local()
    clients = []

    def one(job):
        index, path, obj = job
        if not hasattr(local, "client"):
            local.client = GraspClient(url, timeout=120, retries=5)
            clients.append(local.client)
        return index, local.client.recognize(path, object=obj or None)

    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=threads) as pool:
            return dict(pool.map(one, jobs))
    finally:
        for client in clients:
            client.close()


def set_affordances(client, table, grasp_order):
    """Replaces the server's whole affordance table by `table` (normalized), then checks that
    GET /v1/objects holds exactly it."""
    expected = affordance_tables.normalized(table)
    if expected:
        client.request("PUT", "/v1/affordances.csv", query={"replace": "true"},
                       body=affordance_tables.format_csv(expected, grasp_order).encode(),
                       content_type="text/csv")
    else:
        for obj in client.list_objects()["objects"]:
            client.delete_object(obj["name"])
    held = {o["name"]: o["affordance"] for o in client.list_objects()["objects"]}
    if sorted(held) != sorted(expected):
        raise RuntimeError("the server holds objects %s, not %s" % (sorted(held), sorted(expected)))
    for name, row in expected.items():
        for g in set(row) | set(held[name]):
            if abs(row.get(g, 0.0) - held[name].get(g, 0.0)) > 1e-9:
                raise RuntimeError("the server's affordance of %s differs at %s" % (name, g))


def train(client, timeout=900):
    """Starts training and waits for it: GET /v1/models/train's last answer."""
    try:
        client._json("POST", "/v1/models/train", {})
    except GraspError as e:
        return {"state": "refused", "error": e.message, "result": None}
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        status = client._json("GET", "/v1/models/train")
        if status["state"] in ("done", "failed"):
            return status
        time.sleep(0.2)
    raise RuntimeError("training did not finish in %d s" % timeout)


def record(answer, types):
    """What the report needs from one /v1/recognize answer."""
    return {"classifier": gm.restrict(answer["classifier"], types),
            "affordance": gm.restrict(answer["affordance"], types),
            "fused": gm.restrict(answer["fused"], types),
            "prior": gm.restrict(answer["prior"], types),
            "hand": answer.get("hand") is not None,
            "affordance_used": bool(answer.get("affordance_used")),
            "object_known": bool(answer.get("object", {}).get("known")),
            "object_method": answer.get("object", {}).get("method"),
            "object_name": answer.get("object", {}).get("name"),
            "grasp": answer.get("grasp"),
            "hands": (answer.get("hand") or {}).get("hands_found", 0),
            "network_runs": dict(answer.get("network_runs") or {}),
            "total_ms": (answer.get("timings_ms") or {}).get("total")}


def run_folds(args, photos_raw, phases):
    """Everything that talks to the server: the pooled predictions and what each fold did."""
    folds_info = []
    predictions = {m: {s: {} for s in SOURCES} for m in ("default", "learned")}
    with phases.time("server start and stop"):
        server = Server(args.server, args.models, args.threads)
    try:
        with GraspClient(server.url, timeout=60) as client:
            grasp_types = client.grasp_types()
            model_info = client.models()
        photos = labelled_photos.resolve_grasps(photos_raw, grasp_types)
        taxonomy = [t["id"] for t in grasp_types]
        types = [t for t in taxonomy if any(p.grasp == t for p in photos)]
        fold_of, groups = grasp_split.assign_folds(photos, args.folds, types)
        varied, matches, varied_note = load_varied(args.varied, photos, grasp_types)
    except Exception:
        server.stop()
        raise

    for fold in range(args.folds):
        train_idx, test_idx = grasp_split.fold_parts(fold_of, fold)
        phases.fold = "fold %d/%d (%d test, %d training photos): " % (
            fold + 1, args.folds, len(test_idx), len(train_idx))
        info = {"fold": fold, "test": len(test_idx), "train": len(train_idx)}
        folds_info.append(info)
        if not test_idx:
            continue
        if server is None:
            with phases.time("server start and stop"):
                server = Server(args.server, args.models, args.threads)
        try:
            table = affordance_tables.training_counts(photos, train_idx)
            info["training_objects"] = sorted(table)
            known_keys = {labelled_photos.name_key(o) for o in table}
            varied_keys = {labelled_photos.name_key(o) for o in varied}
            with GraspClient(server.url, timeout=120) as client:
                for model in ("default", "learned"):
                    if model == "learned":
                        info["learned"] = annotate_and_train(client, photos, train_idx, phases)
                        info["model_after_training"] = client.models().get("active")
                    with phases.time("affordance tables"):
                        set_affordances(client, table, taxonomy)
                    jobs = [(i, photos[i].path, photos[i].object) for i in test_idx]
                    with phases.time("%s: recognize, training-part table" % model):
                        answers = recognize_all(server.url, jobs, args.threads)
                    for i, answer in answers.items():
                        r = record(answer, types)
                        r["known"] = bool(photos[i].object) and \
                            labelled_photos.name_key(photos[i].object) in known_keys
                        check_known(photos[i], r)
                        predictions[model]["training_part"][i] = r
                    if varied:
                        with phases.time("affordance tables"):
                            set_affordances(client, varied, taxonomy)
                        jobs = [(i, photos[i].path, photos[i].object) for i in test_idx
                                if photos[i].object
                                and labelled_photos.name_key(photos[i].object) in varied_keys]
                        with phases.time("%s: recognize, varied table" % model):
                            answers = recognize_all(server.url, jobs, args.threads)
                        for i, answer in answers.items():
                            r = record(answer, types)
                            r["known"] = True
                            check_known(photos[i], r)
                            predictions[model]["varied"][i] = r
        finally:
            with phases.time("server start and stop"):
                server.stop()
            server = None
    phases.fold = ""
    if server is not None:
        server.stop()
    return {"photos": photos, "types": types, "taxonomy": taxonomy, "fold_of": fold_of,
            "groups": groups, "folds": folds_info, "predictions": predictions,
            "model_info": model_info, "varied_matches": matches, "varied_note": varied_note,
            "varied_table": varied}


def check_known(photo, r):
    if r["known"] and not (r["object_known"] and labelled_photos.name_key(
            r["object_name"] or "") == labelled_photos.name_key(photo.object)):
        raise RuntimeError("%s: the server did not find %s, which its table holds"
                           % (photo.name, photo.object))


def annotate_and_train(client, photos, train_idx, phases):
    out = {"annotated": 0, "annotated_without_hand": 0}
    with phases.time("annotate the training part"):
        for i in sorted(train_idx, key=lambda i: photos[i].name):
            photo = photos[i]
            # purpose "training": an example for the head that moves no count, so the affordance
            # stays the training part's table that step a loaded (and a photo need not name its
            # object).
            answer = client.annotate(photo.path, object=photo.object or None,
                                     grasp=photo.grasp, subject=photo.subject or None,
                                     source="eval", purpose="training")
            out["annotated"] += 1
            if answer["recognition"].get("hand") is None:
                out["annotated_without_hand"] += 1
    with phases.time("train"):
        status = train(client)
    result = status.get("result") or {}
    out.update({"state": status["state"], "error": status.get("error"),
                "accepted": bool(result.get("accepted")), "reason": result.get("reason"),
                "examples": result.get("examples"), "held_out": result.get("held_out"),
                "served_examples": result.get("served_examples"),
                "l2": result.get("l2"), "cv_accuracy": result.get("cv_accuracy"),
                "held_out_accuracy": result.get("held_out_accuracy"),
                "current_accuracy": result.get("current_accuracy"),
                "labels": result.get("labels")})
    return out


def load_varied(path, photos, grasp_types):
    """(table renamed to the dataset's objects, {dataset object: reference object}, note)."""
    if not path:
        return {}, {}, "not given (--varied)"
    if not os.path.isfile(path):
        return {}, {}, "%s is absent: skipped" % path
    lookup = {}
    for t in grasp_types:
        for name in [t["id"], t["name"]] + list(t.get("aliases", [])):
            lookup.setdefault(labelled_photos.name_key(name), t["id"])
    with open(path, encoding="utf-8") as f:
        reference = affordance_tables.parse_reference_csv(
            f.read(), lambda name: lookup.get(labelled_photos.name_key(name)))
    objects = sorted({p.object for p in photos if p.object}, key=labelled_photos.name_key)
    matches = affordance_tables.match_objects(objects, list(reference))
    return affordance_tables.renamed(reference, matches), matches, path


# -- metrics ---------------------------------------------------------------------------------


def method_metrics(truths, rows, types, method):
    predicted = [gm.predict(r[method], types) for r in rows]
    labels = [p for p, _ in predicted]
    return {"accuracy": gm.accuracy(truths, labels),
            "correct": sum(1 for t, p in zip(truths, labels) if t == p),
            "per_type": gm.per_type(truths, labels, types),
            "confusion": gm.confusion(truths, labels, types),
            "ties": sum(1 for _, tied in predicted if tied),
            "none": sum(1 for p in labels if p == gm.NONE)}


def source_metrics(photos, types, preds, source):
    named = [i for i in range(len(photos)) if photos[i].object]
    rows = preds[source]
    known = sorted(i for i in named if i in rows and rows[i]["known"])
    unknown = sorted(i for i in named if i not in known)
    truths = [photos[i].grasp for i in known]
    out = {"named": len(named), "known": len(known), "unknown": len(unknown),
           "unknown_objects": {}, "methods": {},
           "affordance_not_used": sum(1 for i in known if not rows[i]["affordance_used"])}
    for i in unknown:
        o = photos[i].object
        out["unknown_objects"][o] = out["unknown_objects"].get(o, 0) + 1
    if source == "training_part":
        resolved = [i for i in unknown if rows.get(i, {}).get("object_known")]
        out["unknown_resolved_by_server"] = {
            photos[i].object: rows[i]["object_name"] for i in resolved}
    for method, _ in METHODS:
        out["methods"][method] = method_metrics(truths, [rows[i] for i in known], types, method)
    return out


def model_metrics(photos, types, preds, bins):
    rows = preds["training_part"]
    everyone = sorted(rows)
    truths = [photos[i].grasp for i in everyone]
    classifier = [rows[i]["classifier"] for i in everyone]
    image_only = method_metrics(truths, [rows[i] for i in everyone], types, "classifier")
    with_hand = [i for i in everyone if rows[i]["hand"]]
    image_only_hand = method_metrics([photos[i].grasp for i in with_hand],
                                     [rows[i] for i in with_hand], types, "classifier")
    true_p = [c[types.index(t)] for c, t in zip(classifier, truths)]
    confidences = [max(c) for c in classifier]
    correct = [types[c.index(max(c))] == t for c, t in zip(classifier, truths)]
    calibration = {
        "photos": len(everyone), "bins": bins, "binning": "equal-width, top label",
        "nll": gm.negative_log_likelihood(true_p),
        "nll_floored": sum(1 for p in true_p if p < gm.NLL_FLOOR),
        "brier": gm.brier_score(classifier, truths, types),
        "ece": gm.expected_calibration_error(confidences, correct, bins),
        "reliability": gm.calibration_bins(confidences, correct, bins)}
    no_hand = [photos[i].name for i in everyone if not rows[i]["hand"]]
    out = {"cost": request_cost([rows[i] for i in everyone]),
           "image_only_all": image_only, "image_only_hand_found": image_only_hand,
           "calibration": calibration,
           "hand_found": {"found": len(everyone) - len(no_hand), "photos": len(everyone),
                          "rate": (len(everyone) - len(no_hand)) / len(everyone) if everyone else
                          gm.NAN, "not_found": no_hand},
           "sources": {s: source_metrics(photos, types, preds, s) for s in SOURCES}}
    return out


def request_cost(rows):
    """What recognizing a photo cost: forward passes per network (mean and most), the server's
    own total time (median; noisy, the machine is shared), and how many photos showed 2+ hands."""
    networks = sorted({n for r in rows for n in r.get("network_runs", {})})
    runs = {n: [r.get("network_runs", {}).get(n, 0) for r in rows] for n in networks}
    totals = sorted(r["total_ms"] for r in rows if r.get("total_ms") is not None)
    return {"photos": len(rows),
            "runs_mean": {n: sum(v) / len(v) for n, v in runs.items() if v},
            "runs_max": {n: max(v) for n, v in runs.items() if v},
            "total_ms_median": totals[len(totals) // 2] if totals else gm.NAN,
            "two_or_more_hands": sum(1 for r in rows if r.get("hands", 0) >= 2)}


def majority_baseline(photos, types, fold_of, folds, known_sets):
    """Each fold's test photos predicted as its training part's most frequent type."""
    per_fold = {}
    predicted = {}
    for fold in range(folds):
        train_idx, test_idx = grasp_split.fold_parts(fold_of, fold)
        if not test_idx:
            continue
        label = gm.majority([photos[i].grasp for i in train_idx], types)
        per_fold[fold] = label
        for i in test_idx:
            predicted[i] = label
    everyone = sorted(predicted)
    truths = [photos[i].grasp for i in everyone]
    labels = [predicted[i] for i in everyone]
    out = {"per_fold": per_fold, "all": gm.accuracy(truths, labels),
           "all_correct": sum(1 for t, p in zip(truths, labels) if t == p),
           "all_per_type": gm.per_type(truths, labels, types)}
    for source, known in known_sets.items():
        out[source] = gm.accuracy([photos[i].grasp for i in known], [predicted[i] for i in known])
    return out


def recalibrated_default(result, args, preds):
    """The default model's p(g|i) with a temperature and prior mix fitted out of fold
    (recalibration.py): its calibration and Table I beside the model as served."""
    photos, types, fold_of = result["photos"], result["types"], result["fold_of"]
    served = preds["default"]
    truths = {i: types.index(photos[i].grasp) for i in served["training_part"]}
    params = recalibration.fit_folds(served["training_part"], truths, fold_of, args.folds)
    rows = {s: recalibration.recalibrated(served[s], params, fold_of) for s in SOURCES}
    return {"params": [{"temperature": p[0], "prior_mix": p[1]} if p else None for p in params],
            "metrics": model_metrics(photos, types, rows, args.bins)}


def evaluate_targets(models):
    d, l = models["default"], models["learned"]
    tp = "training_part"

    def acc(m, method):
        return m["sources"][tp]["methods"][method]["accuracy"]

    values = [
        l["image_only_all"]["accuracy"],
        acc(l, "fused"),
        (acc(l, "fused"), acc(l, "classifier"), acc(l, "affordance")),
        d["image_only_all"]["accuracy"],
        (acc(d, "fused"), acc(d, "affordance")),
        d["calibration"]["ece"],
        d["hand_found"]["rate"],
    ]
    out = []
    for (model, what, op, target), value in zip(TARGETS, values):
        if isinstance(value, tuple):
            if op == ">":
                met = value[0] > value[1] and value[0] > value[2]
                measured = "%s vs %s and %s" % tuple(number(v) for v in value)
            else:
                met = value[0] >= value[1]
                measured = "%s vs %s" % tuple(number(v) for v in value)
        else:
            met = not math.isnan(value) and (value >= target if op == ">=" else value <= target)
            measured = number(value)
        out.append({"model": model, "what": what, "target": "%s %s" % (op, target) if target
                    is not None else "", "measured": measured, "met": bool(met)})
    return out


# -- the report ------------------------------------------------------------------------------


def table_one(report, types, source_result, title):
    methods = source_result["methods"]
    header = [""] + [name for _, name in METHODS]
    rows = [["accuracy"] + [number(methods[m]["accuracy"]) for m, _ in METHODS],
            ["correct"] + ["%d/%d" % (methods[m]["correct"], source_result["known"])
                           for m, _ in METHODS]]
    for t in types:
        support = methods["fused"]["per_type"][t]["support"]
        rows.append(["%s precision" % t] +
                    [number(methods[m]["per_type"][t]["precision"]) for m, _ in METHODS])
        rows.append(["%s recall (%d)" % (t, support)] +
                    [number(methods[m]["per_type"][t]["recall"]) for m, _ in METHODS])
    rows.append(["ties broken (first type wins)"] + [str(methods[m]["ties"]) for m, _ in METHODS])
    rows.append(["no mass on the dataset's types"] + [str(methods[m]["none"]) for m, _ in METHODS])
    report.table(header, rows, title)
    if source_result["affordance_not_used"]:
        report.para("On %d of these photos the server took the prior for the affordance (the "
                    "object's row has no mass on the model's labels), so there fused = image "
                    "only and affordance only is the prior's argmax."
                    % source_result["affordance_not_used"])


def confusions(report, types, source_result):
    header = ["true \\ predicted"] + types + [gm.NONE]
    for method, name in METHODS:
        matrix = source_result["methods"][method]["confusion"]
        report.table(header, [[t] + [str(v) for v in row] for t, row in zip(types, matrix)],
                     "confusion, %s" % name)


def build_report(result, args, phases, plot_note):
    photos, types = result["photos"], result["types"]
    models, split = result["models"], result["split"]
    report = Report()
    report.heading("grasp-server on real photos: %s" % args.data)
    counts = {t: sum(1 for p in photos if p.grasp == t) for t in types}
    named = [p for p in photos if p.object]
    report.para("%d photos of %d grasp types (%s); an object named on %d (%d objects), a subject "
                "on %d (%d subjects). Metrics are over these types only: each distribution is "
                "restricted to them and renormalized, its argmax there is the prediction (ties: "
                "the type listed first)." % (
                    len(photos), len(types), ", ".join("%s %d" % kv for kv in counts.items()),
                    len(named), len({labelled_photos.name_key(p.object) for p in named}),
                    sum(1 for p in photos if p.subject),
                    len({p.subject for p in photos if p.subject}), ))
    report.para("Server: %s, model %s (%s), --threads %d, a fresh database per fold. Split: %s."
                % (args.server, result["model_name"], args.models, args.threads, split["rule"]))
    report.table(["fold", "photos"] + types + ["named object", "subjects"],
                 [[str(f["fold"]), str(f["photos"])] + [str(f["types"][t]) for t in types] +
                  [str(f["named"]), ",".join(f["subjects"]) or "-"] for f in split["folds"]],
                 "folds (test parts)")
    report.para("Groups: %(runs)d runs of numbered frames, %(takes)d takes; largest group "
                "%(largest)d photos. No group is split across folds (checked)." % split["groups"])

    for model in ("default", "learned"):
        m = models[model]
        report.heading("Model: %s" % MODEL_TITLES[model], 2)
        if model == "learned":
            rows = []
            for f in result["folds"]:
                learned = f.get("learned")
                if not learned:
                    continue
                rows.append([str(f["fold"]), str(learned["annotated"]),
                             str(learned["annotated_without_hand"]), learned["state"],
                             "yes" if learned["accepted"] else "NO",
                             number(learned["held_out_accuracy"]),
                             number(learned["current_accuracy"]),
                             str(learned["l2"]) if learned["l2"] is not None else "-",
                             str(learned.get("served_examples") or "-"),
                             f.get("model_after_training") or "-"])
            report.table(["fold", "annotated", "no hand", "training", "accepted",
                          "held-out: new", "serving", "l2", "served head's labels",
                          "serving after"],
                         rows, "training per fold (accuracy on the server's own held-out "
                               "quarter, one run of each type's annotations in the order made, so "
                               "neighbours stay on one side but at its ends, of the head fitted "
                               "without it; the head served is then fitted on every label)")
            report.para("The training photos were annotated with purpose \"training\": "
                        "examples for the head that move no affordance count, so every fold's "
                        "affordance is exactly the training part's table.")
            for f in result["folds"]:
                learned = f.get("learned") or {}
                if learned and not learned["accepted"]:
                    report.para("Fold %d: not swapped in (%s): its predictions below are the "
                                "serving model's." % (f["fold"], learned.get("reason") or
                                                      learned.get("error") or learned["state"]))
        hand = m["hand_found"]
        report.para("Hand found on %d of %d photos (%s)." % (hand["found"], hand["photos"],
                                                             number(hand["rate"])) +
                    (" No hand in, e.g.: %s. Without a hand, p(g|i) is the model's prior, so "
                     "any tie among the types goes to the first listed (%s)." % (
                         ", ".join(hand["not_found"][:8]), types[0])
                     if hand["not_found"] else ""))
        cost = m.get("cost")
        if cost and cost["runs_mean"]:
            report.para("Cost per photo: %s; median total %s ms on this machine. %d of %d photos "
                        "showed two or more hands (an answer lists those beyond the first in other_hands)."
                        % (", ".join("%s %.2f runs on average (at most %d)" % (
                            n, cost["runs_mean"][n], cost["runs_max"][n])
                            for n in sorted(cost["runs_mean"])),
                           number(cost["total_ms_median"]), cost["two_or_more_hands"],
                           cost["photos"]))
        image_only = m["image_only_all"]
        base = result["majority"]
        rows = [["accuracy", number(image_only["accuracy"]), number(base["all"])],
                ["correct", "%d/%d" % (image_only["correct"], hand["photos"]),
                 "%d/%d" % (base["all_correct"], hand["photos"])]]
        for t in types:
            stats, baseline = image_only["per_type"][t], base["all_per_type"][t]
            rows.append(["%s precision" % t, number(stats["precision"]),
                         number(baseline["precision"])])
            rows.append(["%s recall (%d)" % (t, stats["support"]), number(stats["recall"]),
                         number(baseline["recall"])])
        rows.append(["ties broken (first type wins)", str(image_only["ties"]), ""])
        with_hand = m["image_only_hand_found"]
        rows.append(["accuracy where a hand was found (%d)" % hand["found"],
                     number(with_hand["accuracy"]), ""])
        report.table(["", "image only (argmax p(g|i))", "majority class of the training part"],
                     rows, "image only, all %d photos" % hand["photos"])
        confusion_rows = [[t] + [str(v) for v in row]
                          for t, row in zip(types, image_only["confusion"])]
        report.table(["true \\ predicted"] + types + [gm.NONE], confusion_rows,
                     "confusion, image only, all photos")
        cal = m["calibration"]
        report.para("Calibration of p(g|i) restricted to the dataset's types, all %d photos: "
                    "NLL %s (nats; %d photos gave the truth p < %g, counted as that), Brier %s, "
                    "ECE %s (top label, %d equal-width bins)." % (
                        cal["photos"], number(cal["nll"]), cal["nll_floored"], gm.NLL_FLOOR,
                        number(cal["brier"]), number(cal["ece"]), cal["bins"]))
        report.table(["confidence bin", "photos", "mean confidence", "accuracy"],
                     [["(%.2f, %.2f]" % (b["low"], b["high"]), str(b["count"]),
                       number(b["confidence"]), number(b["accuracy"])]
                      for b in cal["reliability"] if b["count"]],
                     "reliability of p(g|i)")
        for source in SOURCES:
            s = m["sources"][source]
            report.heading("%s, affordance from %s" % (model, SOURCE_TITLES[source]), 3)
            if source == "varied":
                report.para(result["varied_text"])
            if source == "varied" and not result["varied_matches"]:
                continue
            unknown = ", ".join("%s %d" % kv for kv in sorted(s["unknown_objects"].items()))
            report.para("Photos naming an object: %d; known (%s): %d; unknown, counted apart "
                        "(their affordance is the prior): %d%s. Majority-class baseline on the "
                        "known ones: %s." % (
                            s["named"], "named in the fold's training part" if source ==
                            "training_part" else "in the table", s["known"], s["unknown"],
                            " (%s)" % unknown if unknown else "",
                            number(result["majority"][source])))
            resolved = s.get("unknown_resolved_by_server")
            if resolved:
                report.para("The server still resolved some unknown names (WordNet): %s." %
                            ", ".join("%s -> %s" % kv for kv in sorted(resolved.items())))
            table_one(report, types, s, "Table I, %d photos with a known object" % s["known"])
            confusions(report, types, s)

    recalibrated_section(report, result)
    report.heading("Targets (the issue's; printed, not tuned to)", 2)
    report.para("Image-only targets are on all photos; comparisons of the three methods on the "
                "photos whose object the training part knows (the first source); ECE and hands "
                "on all photos.")
    report.table(["model", "what", "target", "measured", ""],
                 [[t["model"], t["what"], t["target"], t["measured"],
                   "MET" if t["met"] else "NOT MET"] for t in result["targets"]], left=5)
    report.heading("Wall time per phase", 2)
    report.table(["phase", "seconds"],
                 [[p, "%.1f" % phases.seconds[p]] for p in phases.order] +
                 [["total", "%.1f" % sum(phases.seconds.values())]])
    report.para("Reliability plot: %s." % plot_note)
    return report


def recalibrated_section(report, result):
    served, again = result["models"]["default"], result["recalibrated"]["metrics"]
    report.heading("The default model recalibrated out of fold (a measurement, not in the server)", 2)
    report.para("For each fold a temperature T and a prior mix m, p'(g|i) = (1 - m) p(g|i)^(1/T) "
                "/ Z + m p(g) over the dataset's types, are fitted by log-likelihood on the other "
                "folds' photos and applied to the fold's; fused is then p'(g|i) p(g|o) / p(g), "
                "as the server fuses. Fitted: %s. Nothing fitted here is kept." % "; ".join(
                    "fold %d T %.2f m %.2f" % (f, p["temperature"], p["prior_mix"]) if p
                    else "fold %d none" % f
                    for f, p in enumerate(result["recalibrated"]["params"])))

    def table_i(m, method):
        return number(m["sources"]["training_part"]["methods"][method]["accuracy"])
    rows = []
    for name, m in (("as served", served), ("recalibrated", again)):
        cal = m["calibration"]
        rows.append([name, number(cal["ece"]), number(cal["nll"]),
                     number(m["image_only_all"]["accuracy"]), table_i(m, "classifier"),
                     table_i(m, "affordance"), table_i(m, "fused")])
    report.table(["default model", "ECE", "NLL", "image only, all", "Table I: image",
                  "affordance", "fused"], rows,
                 "calibration and Table I (%d photos with a known object)"
                 % served["sources"]["training_part"]["known"])


def split_summary(photos, types, fold_of, groups, folds):
    for g in groups:
        if len({fold_of[i] for i in g.members}) != 1:
            raise RuntimeError("group %s is split across folds" % g.key)
    summary = []
    for fold in range(folds):
        members = [i for i, f in enumerate(fold_of) if f == fold]
        summary.append({"fold": fold, "photos": len(members),
                        "types": {t: sum(1 for i in members if photos[i].grasp == t)
                                  for t in types},
                        "named": sum(1 for i in members if photos[i].object),
                        "subjects": sorted({photos[i].subject for i in members
                                            if photos[i].subject}, key=grasp_split.natural_key)})
    runs = sum(1 for g in groups if re.search(r"\[\d+-\d+\]$", g.key))
    return {"folds": summary, "rule": (
        "%d folds; a photo with a subject in its subject's fold (subjects in natural order, "
        "round-robin); numbered frames in runs (same folder, prefix and type, steps of at most "
        "%d), takes by name without trailing -N; groups without a subject dealt round-robin by "
        "type, then name" % (folds, grasp_split.MAX_STEP)),
            "groups": {"runs": runs, "takes": len(groups) - runs,
                       "largest": max(len(g.members) for g in groups)}}


def to_json(value):
    """NaN is not JSON: null."""
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, dict):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    return value


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--data", required=True, help="the labelled folder")
    parser.add_argument("--server", default=os.path.join(ROOT, "build", "grasp-server"))
    parser.add_argument("--models", default=os.path.join(ROOT, "build", "models", "default"))
    parser.add_argument("--out", default=os.path.join(ROOT, "build", "eval"))
    parser.add_argument("--folds", type=int, default=3)
    parser.add_argument("--threads", type=int, default=len(os.sched_getaffinity(0)))
    parser.add_argument("--bins", type=int, default=10, help="calibration bins (equal-width)")
    parser.add_argument("--varied", default=os.path.join(
        ROOT, "..", "shared", "data", "affordance", "arr_gtr_varied_affordance.csv"),
        help="a reference-layout affordance table ('' to skip)")
    args = parser.parse_args(argv)
    for what, path in (("server binary", args.server),
                       ("model", os.path.join(args.models, "model.json"))):
        if not os.path.isfile(path):
            parser.error("no %s at %s (make build models)" % (what, path))
    started = datetime.datetime.now(datetime.timezone.utc)
    phases = Phases()
    with phases.time("read the folder"):
        photos = labelled_photos.read_labelled_folder(args.data)
    result = run_folds(args, photos, phases)
    with phases.time("metrics and report"):
        photos, types = result["photos"], result["types"]
        fold_of = result["fold_of"]
        preds = result["predictions"]
        models = {m: model_metrics(photos, types, preds[m], args.bins)
                  for m in ("default", "learned")}
        result["recalibrated"] = recalibrated_default(result, args, preds)
        known_sets = {s: sorted(i for i, r in preds["default"][s].items() if r["known"])
                      for s in SOURCES}
        result["majority"] = majority_baseline(photos, types, fold_of, args.folds, known_sets)
        result["models"] = models
        result["targets"] = evaluate_targets(models)
        result["split"] = split_summary(photos, types, fold_of, result["groups"], args.folds)
        result["model_name"] = result["model_info"].get("active")
        matches = result["varied_matches"]
        unmatched = sorted({p.object for p in photos if p.object and p.object not in matches},
                           key=labelled_photos.name_key)
        result["varied_text"] = varied_text(result, types, unmatched)
        os.makedirs(args.out, exist_ok=True)
        plot_path = os.path.join(args.out, "reliability.png")
        why = write_reliability_png(plot_path, [
            ("%s model" % m, models[m]["calibration"]["reliability"],
             models[m]["calibration"]["ece"]) for m in ("default", "learned")])
        plot_note = plot_path if why is None else "not written: " + why
    report = build_report(result, args, phases, plot_note)
    text = report.text()
    sys.stdout.write(text)
    with open(os.path.join(args.out, "report.txt"), "w") as f:
        f.write(text)
    with open(os.path.join(args.out, "report.md"), "w") as f:
        f.write(report.markdown())
    photo_rows = []
    for i, p in enumerate(photos):
        row = {"name": p.name, "grasp": p.grasp, "object": p.object, "subject": p.subject,
               "fold": fold_of[i]}
        for m in ("default", "learned"):
            for s in SOURCES:
                if i in preds[m][s]:
                    row["%s/%s" % (m, s)] = preds[m][s][i]
        photo_rows.append(row)
    document = {
        "data": os.path.abspath(args.data), "types": types, "folds": args.folds,
        "split": result["split"], "model": result["model_name"],
        "varied": {"table": result["varied_note"], "matches": matches, "unmatched": unmatched},
        "majority": result["majority"], "models": models, "training": result["folds"],
        "default_recalibrated": result["recalibrated"],
        "targets": result["targets"], "photos": photo_rows,
        "run": {"started": started.isoformat(timespec="seconds"),
                "timings_s": {p: round(phases.seconds[p], 3) for p in phases.order},
                "threads": args.threads, "server": args.server, "models": args.models}}
    with open(os.path.join(args.out, "report.json"), "w") as f:
        json.dump(to_json(document), f, indent=1, sort_keys=True)
        f.write("\n")
    print("Written: %s, %s, %s, %s" % (os.path.join(args.out, "report.txt"),
                                       os.path.join(args.out, "report.md"),
                                       os.path.join(args.out, "report.json"), plot_note))
    return 0


def varied_text(result, types, unmatched):
    matches, table = result["varied_matches"], result["varied_table"]
    if not matches:
        return "Reference varied table: %s; no dataset object matched." % result["varied_note"]
    rows = []
    for d in sorted(matches, key=labelled_photos.name_key):
        restricted = gm.restrict(table[d], types)
        rows.append("%s -> %s (%s)" % (d, matches[d], "no mass on the dataset's types"
                                        if restricted is None else ", ".join(
                                            "%s %.2f" % (t, p) for t, p in zip(types, restricted)
                                            if p > 0)))
    never = [t for t in types if not any(table[d].get(t, 0) > 0 for d in matches)]
    return ("Reference varied table %s (other people's grasps of YCB objects), its names "
            "matched to the dataset's: %s. Not in it: %s. %s An object whose row has no mass on "
            "the dataset's types predicts '%s' (counted wrong) by affordance only and by fused "
            "when the model has other labels its row weighs (the default model's 33); a model "
            "whose labels are the dataset's types (a learned head) gets the prior for it from "
            "the server instead." % (
                result["varied_note"], "; ".join(rows), ", ".join(unmatched) or "none",
                ("It gives no matched object any mass on %s: affordance only and fused cannot "
                 "predict %s for them." % (" or ".join(never), "it" if len(never) == 1 else
                                           "those")) if never else "", gm.NONE))


if __name__ == "__main__":
    sys.exit(main())
