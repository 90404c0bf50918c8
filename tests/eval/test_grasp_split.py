"""bench/eval/grasp_split.py: groups of near-duplicates and the folds they go to (pure)."""

import collections
import csv
import os
import random
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench", "eval"))

import grasp_split  # noqa: E402

P = collections.namedtuple("P", "name grasp subject object")


def photo(name, grasp="large_diameter", subject="", obj=""):
    return P(name, grasp, subject, obj)


def folds_by_name(photos, folds=3, order=None):
    fold_of, _ = grasp_split.assign_folds(photos, folds, order)
    return {p.name: f for p, f in zip(photos, fold_of)}


class Groups(unittest.TestCase):
    def test_numbered_frames_form_runs_split_by_gaps(self):
        names = ["g__%d.jpg" % n for n in [206, 207, 209, 213, 229 - 12, 240, 241, 260]]
        groups = grasp_split.make_groups([photo(n) for n in names])
        runs = sorted(sorted(n for n in (names[i] for i in g.members)) for g in groups)
        # 206..217 steps of at most 4; 240, 241 after a gap of 23; 260 alone after 19.
        self.assertEqual(runs, sorted([["g__206.jpg", "g__207.jpg", "g__209.jpg", "g__213.jpg",
                                        "g__217.jpg"], ["g__240.jpg", "g__241.jpg"],
                                       ["g__260.jpg"]]))

    def test_a_step_of_max_step_joins_and_one_more_splits(self):
        step = grasp_split.MAX_STEP
        joined = grasp_split.make_groups([photo("a%d.png" % n) for n in (10, 10 + step)])
        split = grasp_split.make_groups([photo("a%d.png" % n) for n in (10, 11 + step)])
        self.assertEqual(len(joined), 1)
        self.assertEqual(len(split), 2)

    def test_runs_do_not_cross_grasp_types_folders_or_prefixes(self):
        photos = [photo("x/1.jpg"), photo("x/2.jpg", "parallel_extension"), photo("y/3.jpg"),
                  photo("z_4.jpg"), photo("w_5.jpg")]
        self.assertEqual(len(grasp_split.make_groups(photos)), 5)

    def test_takes_group_by_name_without_trailing_numbers(self):
        self.assertEqual(grasp_split.take_key("d/Coffee-can-left-subj1-2.jpg"),
                         "d/Coffee-can-left-subj1")
        self.assertEqual(grasp_split.take_key("Tuna-can-left-sub2-3-2.jpg"), "Tuna-can-left-sub2")
        self.assertEqual(grasp_split.take_key("spam-subj3-1-2-left.jpg"), "spam-subj3-1-2-left")
        self.assertIsNone(grasp_split.frame_number("Coffee-can-left-subj1-2.jpg"))
        self.assertEqual(grasp_split.frame_number("large_diameter__206.jpg"),
                         ("large_diameter__", 206))
        self.assertEqual(grasp_split.frame_number("frames/0012.png"), ("frames/", 12))
        names = ["Mug-subj1-1.jpg", "Mug-subj1-2.jpg", "Mug-subj1-3.jpg", "Mug-subj2-1.jpg"]
        groups = grasp_split.make_groups([photo(n) for n in names])
        self.assertEqual(sorted(len(g.members) for g in groups), [1, 3])

    def test_natural_order(self):
        self.assertEqual(sorted(["a10", "a2", "b1", "a1"], key=grasp_split.natural_key),
                         ["a1", "a2", "a10", "b1"])


class Folds(unittest.TestCase):
    def test_a_subject_goes_to_its_fold_in_natural_order(self):
        photos = [photo("s%s-%d.jpg" % (s, k), subject=s) for s in ("10", "2", "1", "3")
                  for k in range(2)]
        folds = folds_by_name(photos)
        # subjects 1, 2, 3, 10 -> folds 0, 1, 2, 0
        self.assertEqual({n: f for n, f in folds.items() if n.endswith("-0.jpg")},
                         {"s1-0.jpg": 0, "s2-0.jpg": 1, "s3-0.jpg": 2, "s10-0.jpg": 0})

    def test_subject_less_groups_are_dealt_round_robin_by_type(self):
        photos = []
        for grasp in ("b_type", "a_type"):
            for run in range(4):
                photos += [photo("%s__%d.jpg" % (grasp, 100 * run + k), grasp) for k in range(3)]
        fold_of, groups = grasp_split.assign_folds(photos, 3, ["b_type", "a_type"])
        by_group = [(photos[g.members[0]].name, fold_of[g.members[0]]) for g in groups]
        order = sorted(by_group, key=lambda x: (x[0].split("__")[0] != "b_type",
                                                grasp_split.natural_key(x[0])))
        self.assertEqual([f for _, f in order], [0, 1, 2, 0, 1, 2, 0, 1])
        for t in ("a_type", "b_type"):
            self.assertEqual({f for p, f in zip(photos, fold_of) if p.grasp == t}, {0, 1, 2})

    def test_every_photo_in_one_fold_and_groups_whole(self):
        rng = random.Random(7)
        photos = [photo("g%d__%d.jpg" % (g, n), "t%d" % g) for g in range(3)
                  for n in range(0, 300, rng.choice([1, 2, 7]))]
        photos += [photo("T-%d-%d.jpg" % (t, k), subject=str(t % 4)) for t in range(9)
                   for k in range(1, 4)]
        fold_of, groups = grasp_split.assign_folds(photos, 3)
        self.assertTrue(all(f in (0, 1, 2) for f in fold_of))
        for g in groups:
            self.assertEqual(len({fold_of[i] for i in g.members}), 1, g.key)
        self.assertEqual(sorted(i for g in groups for i in g.members), list(range(len(photos))))
        train, test = grasp_split.fold_parts(fold_of, 1)
        self.assertEqual(sorted(train + test), list(range(len(photos))))
        self.assertFalse(set(train) & set(test))

    def test_the_input_order_does_not_matter(self):
        photos = [photo("g__%d.jpg" % n) for n in range(0, 200, 3)]
        photos += [photo("T%d-%d.jpg" % (t, k), "p", str(t % 2)) for t in range(5)
                   for k in range(3)]
        shuffled = list(photos)
        random.Random(3).shuffle(shuffled)
        self.assertEqual(folds_by_name(photos), folds_by_name(shuffled))

    def test_fewer_than_two_folds_is_refused(self):
        with self.assertRaises(ValueError):
            grasp_split.assign_folds([photo("a.jpg")], 1)


SHARED = os.environ.get("GRASP_SHARED_DIR", os.path.join(HERE, "..", "..", "..", "shared"))
LABELS = os.path.join(SHARED, "data", "grasps", "aist-hand", "labels.csv")


@unittest.skipUnless(os.path.isfile(LABELS), "skipped: needs %s" % LABELS)
class TheRealFolder(unittest.TestCase):
    """The aist-hand labels (names only): no two files of one run or take in different folds."""

    @classmethod
    def setUpClass(cls):
        with open(LABELS, newline="") as f:
            cls.photos = [photo(r["file"], r["grasp"], r["subject"], r["object"])
                          for r in csv.DictReader(f)]
        cls.fold_of, cls.groups = grasp_split.assign_folds(cls.photos, 3)

    def test_neighbouring_frames_share_a_fold(self):
        frames = {}
        for p, f in zip(self.photos, self.fold_of):
            numbered = grasp_split.frame_number(p.name)
            if numbered:
                frames[(p.grasp, numbered[0], numbered[1])] = f
        pairs = 0
        for (grasp, prefix, n), f in frames.items():
            for step in range(1, grasp_split.MAX_STEP + 1):
                other = frames.get((grasp, prefix, n + step))
                if other is not None:
                    pairs += 1
                    self.assertEqual(other, f, "%s%d and +%d" % (prefix, n, step))
        self.assertGreater(pairs, 500)

    def test_takes_share_a_fold_and_subjects_their_own(self):
        takes = collections.defaultdict(set)
        subjects = collections.defaultdict(set)
        for p, f in zip(self.photos, self.fold_of):
            if grasp_split.frame_number(p.name) is None:
                takes[grasp_split.take_key(p.name)].add(f)
            if p.subject:
                subjects[p.subject].add(f)
        self.assertTrue(all(len(folds) == 1 for folds in takes.values()))
        self.assertEqual({s: min(f) for s, f in subjects.items()}, {"1": 0, "2": 1, "3": 2})
        self.assertTrue(all(len(f) == 1 for f in subjects.values()))

    def test_each_fold_holds_a_share_of_each_type(self):
        for grasp in {p.grasp for p in self.photos}:
            sizes = [sum(1 for p, f in zip(self.photos, self.fold_of) if p.grasp == grasp and
                         f == fold) for fold in range(3)]
            self.assertGreater(min(sizes), sum(sizes) / 6, (grasp, sizes))


if __name__ == "__main__":
    unittest.main()
