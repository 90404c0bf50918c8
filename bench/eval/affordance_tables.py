"""Affordance tables for the benchmark: the training part's counts, and a reference table with its
object names matched to the dataset's. Pure functions; tables are {object: {grasp id: value}}.

The CSV layout is the reference implementation's, as PUT /v1/affordances.csv reads it: a first
row of an empty cell and the object names, then one row per grasp type with one value per object.
"""

import csv
import io
import re

from labelled_photos import name_key


def training_counts(photos, indices):
    """{object: {grasp: count}} over the photos at `indices` that name an object. Names equal
    under name_key are one object, spelled as first seen in name order."""
    spelling = {}
    counts = {}
    for i in sorted(indices, key=lambda i: photos[i].name):
        photo = photos[i]
        if not photo.object:
            continue
        name = spelling.setdefault(name_key(photo.object), photo.object)
        row = counts.setdefault(name, {})
        row[photo.grasp] = row.get(photo.grasp, 0) + 1
    return counts


def normalized(table):
    """Each object's values divided by their sum (objects summing to zero are left out)."""
    out = {}
    for name, row in table.items():
        total = sum(row.values())
        if total > 0:
            out[name] = {g: v / total for g, v in row.items() if v > 0}
    return out


def format_csv(table, grasp_order):
    """The table in the reference layout: objects in sorted order, grasp rows in `grasp_order`
    (rows of zeros left out), values written exactly (repr)."""
    objects = sorted(table, key=name_key)
    used = [g for g in grasp_order if any(table[o].get(g, 0) > 0 for o in objects)]
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([""] + objects)
    for g in used:
        writer.writerow([g] + [repr(float(table[o].get(g, 0.0))) for o in objects])
    return out.getvalue()


def parse_reference_csv(text, resolve_grasp):
    """{object: {grasp id: value}} from a reference-layout CSV; `resolve_grasp` maps its row
    names (MediumWrap, Prismatic_2-finger) to ids, or to None for an unknown one (then
    ValueError)."""
    rows = [row for row in csv.reader(io.StringIO(text.lstrip("\ufeff")))
            if any(c.strip() for c in row)]
    if len(rows) < 2:
        raise ValueError("a reference table needs a header and grasp rows")
    objects = [c.strip() for c in rows[0][1:]]
    table = {o: {} for o in objects}
    for row in rows[1:]:
        grasp = resolve_grasp(row[0].strip())
        if grasp is None:
            raise ValueError("unknown grasp type '%s' in the reference table" % row[0])
        if len(row) != len(objects) + 1:
            raise ValueError("row %s has %d cells, the header %d"
                             % (row[0], len(row), len(objects) + 1))
        for o, cell in zip(objects, row[1:]):
            value = float(cell)
            if value > 0:
                table[o][grasp] = table[o].get(grasp, 0.0) + value
    return table


def words(name):
    """A name's lower-case words: CamelCase, spaces, "_" and "-" split them."""
    spaced = re.sub(r"([a-z0-9])([A-Z])", r"\1 \2", name)
    return [w.lower() for w in re.split(r"[^A-Za-z0-9]+", spaced) if w]


def _contains(longer, shorter):
    n = len(shorter)
    return n > 0 and any(longer[i:i + n] == shorter for i in range(len(longer) - n + 1))


def match_objects(dataset_objects, reference_objects):
    """{dataset object: reference object} for the names that match forgivingly: the same words
    (pitcher base, PitcherBase), else one name's words found in order inside the other's
    (pitcher_base -> Pitcher). The best match has the most words in common; ties go to the
    reference's column order. Unmatched names are left out."""
    matches = {}
    for d in dataset_objects:
        dw = words(d)
        best = None
        for order, r in enumerate(reference_objects):
            rw = words(r)
            if dw == rw:
                score = (2, len(rw))
            elif _contains(dw, rw) or _contains(rw, dw):
                score = (1, min(len(rw), len(dw)))
            else:
                continue
            if best is None or score > best[0]:
                best = (score, order, r)
        if best is not None:
            matches[d] = best[2]
    return matches


def renamed(reference, matches):
    """The reference table with each matched dataset object given its reference column."""
    return {d: dict(reference[r]) for d, r in matches.items()}
