"""Deterministic K-fold splits of labelled photos that keep near-duplicates on one side.

Neighbouring frames of one recording are near-duplicates, so photos are split in groups, never
one by one, and never at random:

- A photo whose name ends in a number after something other than "-" (`large_diameter__206.jpg`,
  `frames/0012.png`) is a numbered frame. Frames of one folder, one name prefix and one grasp
  type form runs: sorted by number, a run goes on while each number is at most MAX_STEP above the
  last (so up to MAX_STEP - 1 missing numbers), and each run is one group.
- Any other photo groups by its path without the extension and without trailing `-N` parts
  (`Coffee-can-left-subj1-2.jpg` and `Tuna-can-left-sub2-3-2.jpg` join `Coffee-can-left-subj1`
  and `Tuna-can-left-sub2`: the takes of one shot).

Folds, K of them:

- A photo with a known subject goes to its subject's fold: subjects in natural order ("2" before
  "10") are dealt to folds 0, 1, ..., K-1, 0, ... . A group is moved whole: a group naming
  several subjects goes with the first of them in that order.
- Groups without a subject are dealt round-robin, one counter over all of them, in a fixed order:
  by grasp type (the order given), then by their first photo's name in natural order. Each fold
  thus gets about a K-th of each type's groups.

Every photo is in exactly one fold; the test part of fold f is its photos, the training part all
the others.
"""

import collections
import os
import re

MAX_STEP = 4

_NUMBERED = re.compile(r"^(.*[^-0-9]|)([0-9]+)$")
_TAKE_SUFFIX = re.compile(r"(-[0-9]+)+$")

Group = collections.namedtuple("Group", "key grasp members subjects")
Group.__doc__ = """Photos that must share a fold: `key` names it, `members` are photo indices in
input order, `subjects` the known subjects among them in natural order."""


def natural_key(text):
    """Sorts "a2" before "a10": digit runs compare as numbers."""
    return [(0, int(part), "") if part.isdigit() else (1, 0, part)
            for part in re.split(r"([0-9]+)", text) if part != ""]


def _stem(name):
    return os.path.splitext(name)[0]


def take_key(name):
    """The group of a photo that is not a numbered frame: its path without the extension and
    trailing -N parts."""
    stem = _stem(name)
    stripped = _TAKE_SUFFIX.sub("", stem)
    return stripped if stripped else stem


def frame_number(name):
    """(prefix, number) when the photo is a numbered frame, else None. The prefix includes the
    folder; a number after "-" is a take's suffix, not a frame number."""
    match = _NUMBERED.match(_stem(name))
    if match is None:
        return None
    return match.group(1), int(match.group(2))


def make_groups(photos, max_step=MAX_STEP):
    """The groups of `photos` (records with name, grasp, subject), in a stable order: numbered
    runs and takes, each sorted by its first member's natural name order."""
    frames = collections.defaultdict(list)
    takes = collections.defaultdict(list)
    for index, photo in enumerate(photos):
        numbered = frame_number(photo.name)
        if numbered is None:
            takes[(photo.grasp, take_key(photo.name))].append(index)
        else:
            prefix, number = numbered
            frames[(photo.grasp, prefix)].append((number, index))
    raw = []
    for (grasp, prefix), numbered in frames.items():
        numbered.sort()
        run = [numbered[0]]
        for item in numbered[1:]:
            if item[0] - run[-1][0] > max_step:
                raw.append((grasp, "%s[%d-%d]" % (prefix, run[0][0], run[-1][0]), run))
                run = []
            run.append(item)
        raw.append((grasp, "%s[%d-%d]" % (prefix, run[0][0], run[-1][0]), run))
    groups = [(grasp, key, [index for _, index in run]) for grasp, key, run in raw]
    groups += [(grasp, key, members) for (grasp, key), members in takes.items()]
    out = []
    for grasp, key, members in groups:
        members = sorted(members, key=lambda i: natural_key(photos[i].name))
        subjects = sorted({photos[i].subject for i in members if photos[i].subject},
                          key=natural_key)
        out.append(Group(key, grasp, members, subjects))
    out.sort(key=lambda g: natural_key(photos[g.members[0]].name))
    return out


def assign_folds(photos, folds=3, grasp_order=None, max_step=MAX_STEP):
    """(fold of each photo, the groups): see the module's comment for the rule. `grasp_order`
    is the order in which subject-less groups are dealt by type (default: sorted)."""
    if folds < 2:
        raise ValueError("a split needs at least 2 folds, not %d" % folds)
    groups = make_groups(photos, max_step)
    subjects = sorted({p.subject for p in photos if p.subject}, key=natural_key)
    subject_fold = {s: i % folds for i, s in enumerate(subjects)}
    order = list(grasp_order) if grasp_order else sorted({p.grasp for p in photos})
    rank = {g: i for i, g in enumerate(order)}
    fold_of = [None] * len(photos)
    unknown = []
    for group in groups:
        if group.subjects:
            for i in group.members:
                fold_of[i] = subject_fold[group.subjects[0]]
        else:
            unknown.append(group)
    unknown.sort(key=lambda g: (rank.get(g.grasp, len(rank)), g.grasp,
                                natural_key(photos[g.members[0]].name)))
    for turn, group in enumerate(unknown):
        for i in group.members:
            fold_of[i] = turn % folds
    return fold_of, groups


def fold_parts(fold_of, fold):
    """(training indices, test indices) of one fold."""
    test = [i for i, f in enumerate(fold_of) if f == fold]
    train = [i for i, f in enumerate(fold_of) if f != fold]
    return train, test
