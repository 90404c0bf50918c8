"""bench/eval's inputs: the labelled folder's layouts, affordance tables and name matching, and
the report's two renderings (pure, or on a temporary folder)."""

import collections
import os
import shutil
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "bench", "eval"))

import affordance_tables as at  # noqa: E402
import labelled_photos as lp  # noqa: E402
from report_format import Report, number  # noqa: E402

GRASP_TYPES = [
    {"id": "large_diameter", "name": "Large Diameter", "aliases": ["LargeDiameter"]},
    {"id": "parallel_extension", "name": "Parallel Extension", "aliases": []},
    {"id": "prismatic_2_finger", "name": "Prismatic 2 Finger", "aliases": ["Prismatic_2-finger"]},
]


class Folder(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="eval-inputs-")

    def tearDown(self):
        shutil.rmtree(self.dir)

    def touch(self, *parts):
        path = os.path.join(self.dir, *parts)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        open(path, "wb").close()

    def write(self, name, text):
        with open(os.path.join(self.dir, name), "w") as f:
            f.write(text)

    def test_labels_csv_with_subjects_and_images_in_images(self):
        self.touch("images", "b.jpg")
        self.touch("a.jpg")
        self.write("labels.csv", "file,grasp,object,subject,source\n"
                                 "b.jpg,Large Diameter,mug,2,x/b.jpg\n"
                                 "a.jpg,parallel_extension,,,\n")
        photos = lp.read_labelled_folder(self.dir)
        self.assertEqual([(p.name, p.grasp, p.object, p.subject) for p in photos],
                         [("a.jpg", "parallel_extension", "", ""),
                          ("b.jpg", "Large Diameter", "mug", "2")])
        self.assertEqual(photos[1].path, os.path.join(self.dir, "images", "b.jpg"))
        resolved = lp.resolve_grasps(photos, GRASP_TYPES)
        self.assertEqual(resolved[1].grasp, "large_diameter")

    def test_the_evaluate_commands_labels_csv(self):
        self.touch("x.png")
        self.write("labels.csv", "image,object,grasp\nx.png,cup,Prismatic_2-finger\n")
        photos = lp.resolve_grasps(lp.read_labelled_folder(self.dir), GRASP_TYPES)
        self.assertEqual([(p.grasp, p.object, p.subject) for p in photos],
                         [("prismatic_2_finger", "cup", "")])

    def test_folder_per_type_with_objects_csv(self):
        self.touch("LargeDiameter", "1.jpg")
        self.touch("LargeDiameter", "notes.txt")
        self.touch("parallel_extension", "2.JPG")
        self.write("objects.csv", "image,object\nLargeDiameter/1.jpg,mug\n")
        photos = lp.resolve_grasps(lp.read_labelled_folder(self.dir), GRASP_TYPES)
        self.assertEqual([(p.name, p.grasp, p.object) for p in photos],
                         [(os.path.join("LargeDiameter", "1.jpg"), "large_diameter", "mug"),
                          (os.path.join("parallel_extension", "2.JPG"), "parallel_extension", "")])

    def test_mistakes_are_named(self):
        self.write("labels.csv", "image,object,grasp\nmissing.jpg,cup,large_diameter\n")
        with self.assertRaisesRegex(lp.LayoutError, "line 2: no image missing.jpg"):
            lp.read_labelled_folder(self.dir)
        self.touch("y.jpg")
        self.write("labels.csv", "image,grasp\ny.jpg,no_such_grasp\n")
        with self.assertRaisesRegex(lp.LayoutError, "'no_such_grasp' is not a grasp type"):
            lp.resolve_grasps(lp.read_labelled_folder(self.dir), GRASP_TYPES)
        self.write("labels.csv", "name,type\n")
        with self.assertRaisesRegex(lp.LayoutError, "header must name"):
            lp.read_labelled_folder(self.dir)
        os.remove(os.path.join(self.dir, "labels.csv"))
        os.remove(os.path.join(self.dir, "y.jpg"))
        with self.assertRaisesRegex(lp.LayoutError, "holds no labelled photos"):
            lp.read_labelled_folder(self.dir)


P = collections.namedtuple("P", "name grasp object")


class Tables(unittest.TestCase):
    photos = [P("1", "large_diameter", "mug"), P("2", "large_diameter", "Mug"),
              P("3", "parallel_extension", "mug"), P("4", "parallel_extension", "box"),
              P("5", "large_diameter", "")]

    def test_training_counts_use_only_the_training_part(self):
        self.assertEqual(at.training_counts(self.photos, [0, 1, 2, 4]),
                         {"mug": {"large_diameter": 2, "parallel_extension": 1}})
        self.assertEqual(at.training_counts(self.photos, [3]), {"box": {"parallel_extension": 1}})

    def test_the_csv_reads_back_as_written(self):
        table = at.normalized(at.training_counts(self.photos, range(5)))
        text = at.format_csv(table, ["large_diameter", "parallel_extension", "tripod"])
        self.assertEqual(text.splitlines()[0], ",box,mug")
        self.assertNotIn("tripod", text)  # a row of zeros is left out
        back = at.parse_reference_csv(text, lambda name: name)
        self.assertEqual(back["box"], {"parallel_extension": 1.0})
        self.assertAlmostEqual(back["mug"]["large_diameter"], 2 / 3, places=15)

    def test_a_reference_table_resolves_its_grasp_names(self):
        lookup = {lp.name_key(n): t["id"] for t in GRASP_TYPES
                  for n in [t["id"], t["name"]] + t["aliases"]}
        table = at.parse_reference_csv(
            ",Mug,Knife\nLargeDiameter,0.37,0.0\nPrismatic_2-finger,0.07,0.36\n",
            lambda n: lookup.get(lp.name_key(n)))
        self.assertEqual(table, {"Mug": {"large_diameter": 0.37, "prismatic_2_finger": 0.07},
                                 "Knife": {"prismatic_2_finger": 0.36}})
        with self.assertRaisesRegex(ValueError, "unknown grasp type 'Nope'"):
            at.parse_reference_csv(",Mug\nNope,1\n", lambda n: lookup.get(lp.name_key(n)))

    def test_names_match_forgivingly(self):
        reference = ["BleachCleanser", "GelatinBox", "PottedMeatCan", "Mug", "CrackerBox",
                     "Pitcher", "ChipsCan", "MetalBowl"]
        dataset = ["bleach_cleanser", "coffee_can", "gelatin_box", "mug", "pitcher_base",
                   "potted_meat_can", "tuna_fish_can", "wood_block", "cracker box"]
        self.assertEqual(at.match_objects(dataset, reference), {
            "bleach_cleanser": "BleachCleanser", "gelatin_box": "GelatinBox", "mug": "Mug",
            "pitcher_base": "Pitcher", "potted_meat_can": "PottedMeatCan",
            "cracker box": "CrackerBox"})
        self.assertEqual(at.words("PottedMeatCan"), ["potted", "meat", "can"])
        # the most words in common wins over a shorter partial match
        self.assertEqual(at.match_objects(["coffee_mug"], ["Mug", "CoffeeMug"]),
                         {"coffee_mug": "CoffeeMug"})


class Rendering(unittest.TestCase):
    def test_text_and_markdown(self):
        report = Report()
        report.heading("Title")
        report.table(["", "a", "b|c"], [["row one", number(0.5), number(float("nan"))],
                                        ["r2", number(3), number(None)]], "caption")
        text = report.text()
        self.assertIn("Title\n=====", text)
        self.assertIn("row one  0.500    -", text)
        self.assertIn("r2           3    -", text)
        markdown = report.markdown()
        self.assertIn("# Title", markdown)
        self.assertIn("**caption**", markdown)
        self.assertIn("|  | a | b\\|c |\n|---|---:|---:|", markdown)


if __name__ == "__main__":
    unittest.main()
