"""bench/eval/grasp_metrics.py against numbers worked out by hand (pure)."""

import math
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench", "eval"))

import grasp_metrics as gm  # noqa: E402

TYPES = ["large_diameter", "precision_sphere", "parallel_extension"]


class Restriction(unittest.TestCase):
    def test_restricted_to_the_types_and_renormalized(self):
        full = {"large_diameter": 0.2, "precision_sphere": 0.1, "parallel_extension": 0.1,
                "medium_wrap": 0.6}
        restricted = gm.restrict(full, TYPES)
        self.assertAlmostEqual(math.fsum(restricted), 1.0, places=12)
        self.assertEqual([round(p, 12) for p in restricted], [0.5, 0.25, 0.25])

    def test_no_mass_on_the_types_is_none_and_predicts_none(self):
        restricted = gm.restrict({"medium_wrap": 0.57, "sphere_4_finger": 0.43}, TYPES)
        self.assertIsNone(restricted)
        self.assertEqual(gm.predict(restricted, TYPES), (gm.NONE, False))

    def test_ties_go_to_the_first_type_and_are_flagged(self):
        self.assertEqual(gm.predict([0.4, 0.2, 0.4], TYPES), ("large_diameter", True))
        self.assertEqual(gm.predict([0.3, 0.2, 0.5], TYPES), ("parallel_extension", False))


class TableOne(unittest.TestCase):
    truths = ["large_diameter"] * 3 + ["parallel_extension"] * 2
    predictions = ["large_diameter", "large_diameter", "parallel_extension",
                   "parallel_extension", gm.NONE]

    def test_accuracy_precision_recall(self):
        self.assertAlmostEqual(gm.accuracy(self.truths, self.predictions), 3 / 5)
        stats = gm.per_type(self.truths, self.predictions, TYPES)
        self.assertAlmostEqual(stats["large_diameter"]["precision"], 1.0)
        self.assertAlmostEqual(stats["large_diameter"]["recall"], 2 / 3)
        self.assertAlmostEqual(stats["parallel_extension"]["precision"], 1 / 2)
        self.assertAlmostEqual(stats["parallel_extension"]["recall"], 1 / 2)
        # never predicted and never true: both undefined
        self.assertTrue(math.isnan(stats["precision_sphere"]["precision"]))
        self.assertTrue(math.isnan(stats["precision_sphere"]["recall"]))
        self.assertEqual(stats["parallel_extension"]["support"], 2)
        self.assertTrue(math.isnan(gm.accuracy([], [])))

    def test_confusion_has_a_column_for_none(self):
        self.assertEqual(gm.confusion(self.truths, self.predictions, TYPES),
                         [[2, 0, 1, 0], [0, 0, 0, 0], [0, 0, 1, 1]])

    def test_majority_and_its_ties(self):
        self.assertEqual(gm.majority(self.truths, TYPES), "large_diameter")
        self.assertEqual(gm.majority(["parallel_extension", "precision_sphere"], TYPES),
                         "precision_sphere")


class Calibration(unittest.TestCase):
    def test_ece_of_a_toy_input(self):
        # Two photos at 0.95 (one right): |0.5 - 0.95|; two at 0.55 (both right): |1 - 0.55|.
        ece = gm.expected_calibration_error([0.95, 0.95, 0.55, 0.55], [True, False, True, True])
        self.assertAlmostEqual(ece, 0.5 * 0.45 + 0.5 * 0.45)
        bins = gm.calibration_bins([0.95, 0.95, 0.55, 0.55], [True, False, True, True], 10)
        self.assertEqual([b["count"] for b in bins], [0, 0, 0, 0, 0, 2, 0, 0, 0, 2])
        self.assertAlmostEqual(bins[9]["accuracy"], 0.5)
        self.assertTrue(math.isnan(bins[0]["confidence"]))

    def test_a_calibrated_input_has_ece_zero_and_bin_edges_are_closed_above(self):
        confidences = [0.75] * 4 + [0.35] * 20
        correct = [True, True, True, False] + [True] * 7 + [False] * 13
        self.assertAlmostEqual(gm.expected_calibration_error(confidences, correct), 0.0)
        bins = gm.calibration_bins([1.0, 0.0, 0.25], [True, False, True], 4)
        self.assertEqual([b["count"] for b in bins], [2, 0, 0, 1])  # 0 and 0.25 in (0, 0.25]

    def test_fifteen_bins(self):
        self.assertAlmostEqual(gm.expected_calibration_error([0.5], [False], 15), 0.5)
        self.assertEqual(len(gm.calibration_bins([0.5], [False], 15)), 15)

    def test_negative_log_likelihood_and_its_floor(self):
        self.assertAlmostEqual(gm.negative_log_likelihood([1.0, math.exp(-1.0)]), 0.5)
        self.assertAlmostEqual(gm.negative_log_likelihood([0.0]), -math.log(gm.NLL_FLOOR))

    def test_brier(self):
        rows = [[1.0, 0.0, 0.0], [0.5, 0.5, 0.0]]
        self.assertAlmostEqual(gm.brier_score(rows, ["large_diameter", "precision_sphere"], TYPES),
                               (0.0 + 0.5) / 2)


if __name__ == "__main__":
    unittest.main()
