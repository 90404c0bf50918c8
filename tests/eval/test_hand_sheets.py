"""bench/eval/hand_sheets.py: the sheets' layout always; end to end against the built binary and
the default model on 8 of the shared aist-hand photos (linked into a temporary folder, never
copied), skipping, saying why, without the binary, the models or ../shared.

GRASP_SERVER, GRASP_EVAL_MODELS and GRASP_SHARED_DIR come from ctest's environment.
"""

import csv
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import cv2
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench", "eval"))

import hand_sheets  # noqa: E402

SCRIPT = os.path.join(HERE, "..", "..", "bench", "eval", "hand_sheets.py")
SERVER = os.environ.get("GRASP_SERVER", "")
MODELS = os.environ.get("GRASP_EVAL_MODELS", "")
AIST = os.path.join(os.environ.get("GRASP_SHARED_DIR", ""), "data", "grasps", "aist-hand")

PHOTOS = [
    "large_diameter__206.jpg", "large_diameter__240.jpg", "parallel_extension__160.jpg",
    "parallel_extension__200.jpg", "precision_sphere__80.jpg", "precision_sphere__120.jpg",
    "large_diameter__Coffee-can-left-subj1-1.jpg",
    "parallel_extension__Scrub-Cleanser-bottle-left-subj3-1.jpg",
]

missing = [what for what, ok in (
    ("GRASP_SERVER (the built binary)", os.path.isfile(SERVER)),
    ("GRASP_EVAL_MODELS (make models)", os.path.isfile(os.path.join(MODELS, "model.json"))),
    ("the shared aist-hand photos in GRASP_SHARED_DIR", os.path.isfile(
        os.path.join(AIST, "labels.csv")))) if not ok]


class Layout(unittest.TestCase):
    def test_twelve_tiles_a_sheet_three_wide_the_last_row_padded(self):
        tiles = [np.full((hand_sheets.TILE[1], hand_sheets.TILE[0], 3), n, np.uint8)
                 for n in range(14)]
        sheets = list(hand_sheets.sheets(tiles))
        width, height = hand_sheets.TILE
        self.assertEqual([s.shape for s in sheets], [(4 * height, 3 * width, 3),
                                                     (height, 3 * width, 3)])
        self.assertEqual(sheets[1][0, 0, 0], 12)
        self.assertEqual(sheets[1][0, width, 0], 13)
        self.assertEqual(sheets[1][0, 2 * width, 0], 0)  # padding

    def test_lowest_quality_keeps_found_hands_only_worst_first(self):
        answers = [{"hand": {"quality": 0.9}}, {"hand": None}, {"hand": {"quality": 0.2}},
                   {"hand": {"quality": 0.5}}]
        self.assertEqual(hand_sheets.picked(answers, "lowest-quality", 2), [2, 3])
        self.assertEqual(hand_sheets.picked(answers, "random", 2), [0, 1, 2, 3])


@unittest.skipIf(missing, "skipped: needs %s" % ", ".join(missing))
class OnEightPhotos(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="grasp-hand-sheets-test-")
        with open(os.path.join(AIST, "labels.csv"), newline="") as f:
            rows = {r["file"]: r for r in csv.DictReader(f)}
        cls.data = os.path.join(cls.work, "data")
        os.makedirs(os.path.join(cls.data, "images"))
        with open(os.path.join(cls.data, "labels.csv"), "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["file", "grasp", "object", "subject"])
            for name in PHOTOS:
                r = rows[name]
                writer.writerow([name, r["grasp"], r["object"], r["subject"]])
                os.symlink(os.path.join(AIST, "images", name),
                           os.path.join(cls.data, "images", name))

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def run_script(self, out, *extra):
        return subprocess.run(
            [sys.executable, SCRIPT, "--data", self.data, "--out", out, "--server", SERVER,
             "--models", MODELS, "--threads", "2"] + list(extra),
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=300)

    def index(self, out):
        with open(os.path.join(out, "index.csv"), newline="") as f:
            return list(csv.DictReader(f))

    def test_lowest_quality_lists_found_hands_worst_first_and_draws_them(self):
        out = os.path.join(self.work, "low")
        done = self.run_script(out, "--pick", "lowest-quality", "--count", "5")
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("8 photos recognized", done.stdout)
        rows = self.index(out)
        self.assertEqual(len(rows), 5)
        qualities = [float(r["quality"]) for r in rows]
        self.assertEqual(qualities, sorted(qualities))
        for r in rows:
            self.assertIn(r["photo"], PHOTOS)
            self.assertGreater(float(r["width"]), 0)
        sheet = cv2.imread(os.path.join(out, "sheet-0.png"))
        width, height = hand_sheets.TILE
        self.assertEqual(sheet.shape, (2 * height, 3 * width, 3))
        # the first tile has its chosen hand's green box drawn
        first = sheet[:height, :width]
        green = (first[:, :, 1] == 255) & (first[:, :, 0] == 0) & (first[:, :, 2] == 0)
        self.assertGreater(int(green.sum()), 20)

    def test_random_draws_count_distinct_photos_by_seed(self):
        out_a = os.path.join(self.work, "a")
        out_b = os.path.join(self.work, "b")
        for out in (out_a, out_b):
            done = self.run_script(out, "--count", "3", "--seed", "2")
            self.assertEqual(done.returncode, 0, done.stderr)
        names = [r["photo"] for r in self.index(out_a)]
        self.assertEqual(len(set(names)), 3)
        self.assertEqual(names, [r["photo"] for r in self.index(out_b)])

    def test_a_count_below_one_is_refused(self):
        done = self.run_script(os.path.join(self.work, "none"), "--count", "0")
        self.assertEqual(done.returncode, 2)
        self.assertIn("--count must be at least 1", done.stderr)


if __name__ == "__main__":
    unittest.main()
