"""bench/eval/run_eval.py end to end: the driver against the built binary and the default model,
on 12 of the shared aist-hand photos (linked into a temporary folder, never copied), in both
layouts. Skips, saying why, without the binary, the models or ../shared.

GRASP_SERVER (the binary), GRASP_EVAL_MODELS (the default model's directory) and
GRASP_SHARED_DIR come from ctest's environment.
"""

import csv
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
DRIVER = os.path.join(HERE, "..", "..", "bench", "eval", "run_eval.py")
SERVER = os.environ.get("GRASP_SERVER", "")
MODELS = os.environ.get("GRASP_EVAL_MODELS", "")
SHARED = os.environ.get("GRASP_SHARED_DIR", "")
AIST = os.path.join(SHARED, "data", "grasps", "aist-hand")
VARIED = os.path.join(SHARED, "data", "affordance", "arr_gtr_varied_affordance.csv")

# Two runs of numbered frames, one take of subject 1 and single takes of subjects 2 and 3.
PHOTOS = [
    "large_diameter__206.jpg", "large_diameter__207.jpg", "large_diameter__240.jpg",
    "parallel_extension__160.jpg", "parallel_extension__200.jpg",
    "precision_sphere__80.jpg", "precision_sphere__120.jpg",
    "large_diameter__Coffee-can-left-subj1-1.jpg", "large_diameter__Coffee-can-left-subj1-2.jpg",
    "large_diameter__Coffee-can-right-subj2-1.jpg",
    "large_diameter__Scrub-Cleanser-bottle-left-subj2-1.jpg",
    "parallel_extension__Scrub-Cleanser-bottle-left-subj3-1.jpg",
]
TYPES = ["large_diameter", "precision_sphere", "parallel_extension"]

missing = [what for what, ok in (
    ("GRASP_SERVER (the built binary)", os.path.isfile(SERVER)),
    ("GRASP_EVAL_MODELS (make models)", os.path.isfile(os.path.join(MODELS, "model.json"))),
    ("the shared aist-hand photos in GRASP_SHARED_DIR", os.path.isfile(
        os.path.join(AIST, "labels.csv")))) if not ok]


def run(data, out):
    command = [sys.executable, DRIVER, "--data", data, "--out", out, "--server", SERVER,
               "--models", MODELS, "--threads", "2", "--varied", VARIED]
    done = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                          timeout=600)
    if done.returncode != 0:
        raise AssertionError("run_eval.py exited %d:\n%s" % (done.returncode, done.stderr))
    with open(os.path.join(out, "report.json")) as f:
        return done.stdout, json.load(f)


def without_times(value):
    """`value` with every "total_ms" and "total_ms_median" (server times) left out."""
    if isinstance(value, dict):
        return {k: without_times(v) for k, v in value.items()
                if k not in ("total_ms", "total_ms_median")}
    if isinstance(value, list):
        return [without_times(v) for v in value]
    return value


def numbers(document):
    """Everything but the run's own facts (times, paths)."""
    kept = without_times({k: v for k, v in document.items() if k not in ("run", "data")})
    for row in kept["photos"]:
        row["name"] = os.path.basename(row["name"])
    kept["photos"] = sorted(kept["photos"], key=lambda r: r["name"])
    for model in kept["models"].values():
        hands = model["hand_found"]
        hands["not_found"] = sorted(os.path.basename(n) for n in hands["not_found"])
    return kept


@unittest.skipIf(missing, "skipped: needs %s" % ", ".join(missing))
class DriverOnTwelvePhotos(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="grasp-eval-test-")
        with open(os.path.join(AIST, "labels.csv"), newline="") as f:
            rows = {r["file"]: r for r in csv.DictReader(f)}
        cls.labels = [rows[name] for name in PHOTOS]
        flat = os.path.join(cls.work, "flat")
        os.makedirs(os.path.join(flat, "images"))
        with open(os.path.join(flat, "labels.csv"), "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["file", "grasp", "object", "subject", "source"])
            for r in cls.labels:
                writer.writerow([r["file"], r["grasp"], r["object"], r["subject"], r["source"]])
                os.symlink(os.path.join(AIST, "images", r["file"]),
                           os.path.join(flat, "images", r["file"]))
        tree = os.path.join(cls.work, "tree")
        os.makedirs(tree)
        with open(os.path.join(tree, "objects.csv"), "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["image", "object", "subject"])
            for r in cls.labels:
                os.makedirs(os.path.join(tree, r["grasp"]), exist_ok=True)
                os.symlink(os.path.join(AIST, "images", r["file"]),
                           os.path.join(tree, r["grasp"], r["file"]))
                writer.writerow([r["grasp"] + "/" + r["file"], r["object"], r["subject"]])
        cls.stdout, cls.report = run(flat, os.path.join(cls.work, "out-flat"))
        cls.tree_stdout, cls.tree_report = run(tree, os.path.join(cls.work, "out-tree"))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def test_each_photo_is_predicted_once_by_a_fold_that_did_not_train_on_it(self):
        photos = self.report["photos"]
        self.assertEqual(sorted(p["name"] for p in photos), sorted(PHOTOS))
        for p in photos:
            self.assertIn(p["fold"], (0, 1, 2))
            for model in ("default", "learned"):
                self.assertIn("%s/training_part" % model, p)
        folds = {p["name"]: p["fold"] for p in photos}
        # one take, one fold; subjects 1, 2, 3 in folds 0, 1, 2
        self.assertEqual(folds["large_diameter__Coffee-can-left-subj1-1.jpg"],
                         folds["large_diameter__Coffee-can-left-subj1-2.jpg"])
        for r in self.labels:
            if r["subject"]:
                self.assertEqual(folds[r["file"]], int(r["subject"]) - 1, r["file"])
        self.assertEqual(folds["large_diameter__206.jpg"], folds["large_diameter__207.jpg"])
        self.assertEqual(sum(f["test"] for f in self.report["training"]), len(PHOTOS))

    def test_an_object_is_known_only_from_other_folds_labels(self):
        photos = self.report["photos"]
        for p in photos:
            if not p["object"]:
                continue
            trained_on = {q["object"] for q in photos if q["fold"] != p["fold"] and q["object"]}
            row = p["default/training_part"]
            self.assertEqual(row["known"], p["object"] in trained_on, p["name"])
        source = self.report["models"]["default"]["sources"]["training_part"]
        known = sum(1 for p in photos if p["object"] and p["default/training_part"]["known"])
        self.assertEqual(source["known"], known)
        self.assertEqual(source["named"], sum(1 for p in photos if p["object"]))
        for method in ("classifier", "affordance", "fused"):
            matrix = source["methods"][method]["confusion"]
            self.assertEqual(sum(map(sum, matrix)), known)

    def test_restricted_distributions_sum_to_one(self):
        checked = 0
        for p in self.report["photos"]:
            for key in ("default/training_part", "learned/training_part", "default/varied"):
                for method in ("classifier", "affordance", "fused"):
                    values = (p.get(key) or {}).get(method)
                    if values is None:
                        continue
                    self.assertEqual(len(values), len(TYPES))
                    self.assertAlmostEqual(math.fsum(values), 1.0, places=9)
                    checked += 1
        self.assertGreater(checked, 3 * len(PHOTOS))

    def test_the_varied_table_matches_names_and_says_what_it_lacks(self):
        varied = self.report["varied"]
        self.assertEqual(varied["matches"], {"bleach_cleanser": "BleachCleanser"})
        self.assertEqual(varied["unmatched"], ["coffee_can"])
        source = self.report["models"]["default"]["sources"]["varied"]
        self.assertEqual(source["known"], 2)
        # BleachCleanser's row holds medium wrap and sphere 4 finger only: no mass here, but
        # some on the default model's labels, so the server uses it and fused has none either
        self.assertEqual(source["methods"]["affordance"]["none"], 2)
        self.assertEqual(source["methods"]["fused"]["none"], 2)
        self.assertEqual(source["affordance_not_used"], 0)
        self.assertIn("parallel_extension", self.stdout)

    def test_calibration_hands_and_targets_are_reported(self):
        default = self.report["models"]["default"]
        cal = default["calibration"]
        self.assertEqual(cal["photos"], len(PHOTOS))
        self.assertEqual(sum(b["count"] for b in cal["reliability"]), len(PHOTOS))
        self.assertEqual(len(cal["reliability"]), 10)
        self.assertTrue(0.0 <= cal["ece"] <= 1.0)
        hands = default["hand_found"]
        self.assertEqual(hands["found"] + len(hands["not_found"]), len(PHOTOS))
        self.assertEqual(len(self.report["targets"]), 7)
        for fold in self.report["training"]:
            # 7 to 9 training photos: fewer than the 10 training needs, refused and said so
            self.assertFalse(fold["learned"]["accepted"])
            self.assertIn("at least 10", fold["learned"]["error"])
        for needle in ("Table I", "image only", "affordance only", "fused", "MET",
                       "Wall time per phase", "reliability of p(g|i)"):
            self.assertIn(needle, self.stdout)
        with open(os.path.join(self.work, "out-flat", "report.md")) as f:
            self.assertIn("| accuracy |", f.read())
        png = os.path.join(self.work, "out-flat", "reliability.png")
        if os.path.exists(png):
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_the_default_model_is_also_reported_recalibrated_out_of_fold(self):
        again = self.report["default_recalibrated"]
        self.assertEqual(len(again["params"]), 3)
        for fitted in again["params"]:
            self.assertGreater(fitted["temperature"], 0.0)
            self.assertTrue(0.0 <= fitted["prior_mix"] < 1.0)
        cal = again["metrics"]["calibration"]
        self.assertEqual(cal["photos"], len(PHOTOS))
        self.assertTrue(0.0 <= cal["ece"] <= 1.0)
        self.assertIn("recalibrated out of fold", self.stdout)

    def test_the_cost_of_each_photo_is_counted_in_network_runs(self):
        for name, model in self.report["models"].items():
            cost = model["cost"]
            self.assertEqual(cost["photos"], len(PHOTOS), name)
            # every photo runs the landmark model at least once (the crop look, or a palm's)
            self.assertGreaterEqual(cost["runs_mean"]["landmark_model"], 1.0, name)
            for network, mean in cost["runs_mean"].items():
                self.assertGreaterEqual(cost["runs_max"][network], mean, name)
            self.assertGreater(cost["total_ms_median"], 0.0, name)
            self.assertLessEqual(cost["two_or_more_hands"], len(PHOTOS), name)
        self.assertIn("Cost per photo: landmark_model", self.stdout)

    def test_both_layouts_give_the_same_numbers(self):
        self.assertEqual(numbers(self.report), numbers(self.tree_report))


if __name__ == "__main__":
    unittest.main()
