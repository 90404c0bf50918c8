"""bench/eval/recalibration.py on distributions made here (pure)."""

import math
import os
import random
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench", "eval"))

import recalibration as rc  # noqa: E402

PRIOR = [0.5, 0.25, 0.25]


class Calibrate(unittest.TestCase):
    def test_temperature_one_and_no_mix_change_nothing(self):
        p = [0.7, 0.2, 0.1]
        self.assertEqual([round(v, 12) for v in rc.calibrate(p, 1.0, 0.0, PRIOR)], p)

    def test_a_high_temperature_flattens_and_a_full_mix_is_the_prior(self):
        flat = rc.calibrate([0.9, 0.05, 0.05], 1e6, 0.0, PRIOR)
        self.assertTrue(all(abs(v - 1 / 3) < 1e-4 for v in flat))
        self.assertEqual([round(v, 12) for v in rc.calibrate([0.9, 0.05, 0.05], 2.0, 1.0, PRIOR)],
                         PRIOR)
        self.assertIsNone(rc.calibrate(None, 2.0, 0.5, PRIOR))

    def test_fusion_divides_by_the_prior(self):
        fused = rc.fuse([0.5, 0.25, 0.25], [0.2, 0.4, 0.4], PRIOR)
        self.assertEqual([round(v, 12) for v in fused], [0.2, 0.4, 0.4])
        self.assertIsNone(rc.fuse([0.5, 0.25, 0.25], None, PRIOR))


class Fit(unittest.TestCase):
    def test_an_overconfident_model_is_brought_down_to_its_accuracy(self):
        # Right 60% of the time, and always 95% sure of its answer.
        rng = random.Random(3)
        rows, truths = [], []
        for _ in range(300):
            truth = rng.randrange(3)
            said = truth if rng.random() < 0.6 else (truth + 1 + rng.randrange(2)) % 3
            p = [0.025] * 3
            p[said] = 0.95
            rows.append({"classifier": p, "prior": [1 / 3] * 3})
            truths.append(truth)
        temperature, mix = rc.fit(rows, truths)
        self.assertTrue(temperature > 1.0 or mix > 0.0)
        confidence = max(rc.calibrate(rows[0]["classifier"], temperature, mix, [1 / 3] * 3))
        self.assertLess(abs(confidence - 0.6), 0.08)

    def test_each_fold_is_fitted_on_the_other_folds_only(self):
        # Fold 0's photos are confidently right, fold 1's confidently wrong: what fold 1 gets is
        # fitted on fold 0 alone (sharpened or kept), and the reverse for fold 0.
        rows, truths, fold_of = {}, {}, {}
        for i in range(40):
            fold = i % 2
            truth = 0
            p = [0.8, 0.1, 0.1] if fold == 0 else [0.1, 0.8, 0.1]
            rows[i] = {"classifier": p, "prior": [1 / 3] * 3, "affordance": [1 / 3] * 3,
                       "fused": p}
            truths[i], fold_of[i] = truth, fold
        params = rc.fit_folds(rows, truths, fold_of, 2)
        out = rc.recalibrated(rows, params, fold_of)
        self.assertEqual(len(params), 2)
        # Fitted on fold 1 (always wrong), fold 0 is flattened towards the prior ...
        self.assertLess(max(out[0]["classifier"]), 0.8)
        # ... and fitted on fold 0 (always right), fold 1 is not flattened.
        self.assertGreaterEqual(max(out[1]["classifier"]), 0.8 - 1e-9)
        self.assertTrue(math.isclose(math.fsum(out[1]["fused"]), 1.0))


if __name__ == "__main__":
    unittest.main()
