"""Reads a folder of labelled grasp photos into Photo records, in one of three layouts.

1. DIR/labels.csv with a header naming its columns: the image (`file` or `image`), `grasp`, and
   optionally `object` and `subject` (other columns are ignored). This reads both the aist-hand
   layout (`file,grasp,object,subject,source`) and the one `grasp-server evaluate` reads
   (`image,object,grasp`). An image path is relative to DIR, or else to DIR/images/.
2. DIR/<grasp>/<image> (the reference implementation's ImageFolder), with an optional
   DIR/objects.csv of `image,object` rows (and an optional third `subject` column), the image
   given relative to DIR (`medium_wrap/cup1.jpg`), as `grasp-server evaluate` reads it.

Grasp names are kept as written: the driver resolves them with the server's GET /v1/grasp-types.
Photos come back sorted by their name (the path relative to DIR), so every run sees one order.
"""

import collections
import csv
import os

IMAGE_EXTENSIONS = (".jpg", ".jpeg", ".png", ".bmp", ".webp")

Photo = collections.namedtuple("Photo", "name path grasp object subject")
Photo.__doc__ = """One labelled photo: `name` relative to DIR (how reports name it), `path` to
read, `grasp` as labelled, `object` and `subject` ("" when not given)."""


class LayoutError(ValueError):
    """The folder is in none of the layouts, or a file in it is malformed (the message says
    where)."""


def _is_image(name):
    return name.lower().endswith(IMAGE_EXTENSIONS)


def _read_csv(path):
    with open(path, newline="", encoding="utf-8-sig") as f:
        return [[cell.strip() for cell in row] for row in csv.reader(f)
                if any(c.strip() for c in row)]


def _from_labels_csv(directory):
    path = os.path.join(directory, "labels.csv")
    rows = _read_csv(path)
    if not rows:
        raise LayoutError("%s is empty" % path)
    header = [cell.lower() for cell in rows[0]]
    image_column = next((header.index(c) for c in ("file", "image") if c in header), None)
    if image_column is None or "grasp" not in header:
        raise LayoutError("%s: the header must name an image column (file or image) and grasp; "
                          "it is %s" % (path, ",".join(rows[0])))
    columns = {name: header.index(name) for name in ("grasp", "object", "subject")
               if name in header}
    photos = []
    for line, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise LayoutError("%s line %d: %d cells, the header has %d"
                              % (path, line, len(row), len(header)))
        name = row[image_column]
        candidates = [os.path.join(directory, name), os.path.join(directory, "images", name)]
        found = next((c for c in candidates if os.path.isfile(c)), None)
        if found is None:
            raise LayoutError("%s line %d: no image %s (looked in %s and %s/images)"
                              % (path, line, name, directory, directory))
        if not row[columns["grasp"]]:
            raise LayoutError("%s line %d: no grasp" % (path, line))
        photos.append(Photo(name, found, row[columns["grasp"]],
                            row[columns["object"]] if "object" in columns else "",
                            row[columns["subject"]] if "subject" in columns else ""))
    return photos


def _from_image_folder(directory):
    extra = {}
    objects_csv = os.path.join(directory, "objects.csv")
    if os.path.isfile(objects_csv):
        for line, row in enumerate(_read_csv(objects_csv), start=1):
            if line == 1 and row and row[0].lower() == "image":
                continue  # a header
            if len(row) not in (2, 3):
                raise LayoutError("%s line %d: rows are image,object[,subject]"
                                  % (objects_csv, line))
            extra[os.path.normpath(row[0])] = (row[1], row[2] if len(row) == 3 else "")
    photos = []
    for folder in sorted(os.listdir(directory)):
        folder_path = os.path.join(directory, folder)
        if not os.path.isdir(folder_path):
            continue
        for file in sorted(os.listdir(folder_path)):
            path = os.path.join(folder_path, file)
            if not (os.path.isfile(path) and _is_image(file)):
                continue
            name = os.path.join(folder, file)
            obj, subject = extra.get(os.path.normpath(name), ("", ""))
            photos.append(Photo(name, path, folder, obj, subject))
    return photos


def read_labelled_folder(directory):
    """The photos of DIR (labels.csv when present, else <grasp>/<image> folders), sorted by name.
    Raises LayoutError when DIR holds none."""
    if not os.path.isdir(directory):
        raise LayoutError("%s is not a folder" % directory)
    if os.path.isfile(os.path.join(directory, "labels.csv")):
        photos = _from_labels_csv(directory)
    else:
        photos = _from_image_folder(directory)
    if not photos:
        raise LayoutError("%s holds no labelled photos (labels.csv, or <grasp>/<image> folders)"
                          % directory)
    names = collections.Counter(p.name for p in photos)
    twice = [n for n, c in names.items() if c > 1]
    if twice:
        raise LayoutError("%s names %s more than once" % (directory, twice[0]))
    return sorted(photos, key=lambda p: p.name)


def name_key(text):
    """Names compared as the server compares them: letters and digits only, lower case."""
    return "".join(c for c in text.lower() if c.isalnum())


def resolve_grasps(photos, grasp_types):
    """Each photo's grasp as a taxonomy id, given GET /v1/grasp-types' list (ids, display names
    and aliases compared by name_key). Raises LayoutError naming the first unknown name."""
    lookup = {}
    for t in grasp_types:
        for name in [t["id"], t.get("name", "")] + list(t.get("aliases", [])):
            lookup.setdefault(name_key(name), t["id"])
    resolved = []
    for p in photos:
        grasp = lookup.get(name_key(p.grasp))
        if grasp is None:
            raise LayoutError("%s: '%s' is not a grasp type (GET /v1/grasp-types lists them)"
                              % (p.name, p.grasp))
        resolved.append(p._replace(grasp=grasp))
    return resolved
