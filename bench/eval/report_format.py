"""A report as blocks (headings, paragraphs, tables, preformatted text), written out as plain text
for a terminal or as Markdown. Pure: no I/O."""

import math


def number(value, digits=3):
    """A metric as printed: "-" for NaN or None (undefined), else `digits` decimals."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if isinstance(value, int):
        return str(value)
    return "%.*f" % (digits, value)


class Report:
    def __init__(self):
        self.blocks = []

    def heading(self, text, level=1):
        self.blocks.append(("heading", level, text))

    def para(self, text):
        self.blocks.append(("para", text))

    def bullets(self, items):
        self.blocks.append(("bullets", list(items)))

    def table(self, header, rows, title=None, left=1):
        """`rows` of cells (strings); the first `left` columns are left-aligned, the others
        right."""
        self.blocks.append(("table", title, list(header), [list(map(str, r)) for r in rows], left))

    def pre(self, text):
        self.blocks.append(("pre", text))

    def text(self):
        out = []
        for block in self.blocks:
            kind = block[0]
            if kind == "heading":
                _, level, text = block
                rule = "=" if level == 1 else "-"
                out.append(text if level > 2 else text + "\n" + rule * len(text))
            elif kind == "para":
                out.append(block[1])
            elif kind == "bullets":
                out.append("\n".join("  - " + item for item in block[1]))
            elif kind == "table":
                _, title, header, rows, left = block
                out.append(((title + "\n") if title else "") + _text_table(header, rows, left))
            elif kind == "pre":
                out.append(block[1])
        return "\n\n".join(out) + "\n"

    def markdown(self):
        out = []
        for block in self.blocks:
            kind = block[0]
            if kind == "heading":
                _, level, text = block
                out.append("#" * level + " " + text)
            elif kind == "para":
                out.append(block[1])
            elif kind == "bullets":
                out.append("\n".join("- " + item for item in block[1]))
            elif kind == "table":
                _, title, header, rows, left = block
                table = _markdown_table(header, rows, left)
                out.append(("**%s**\n\n" % title if title else "") + table)
            elif kind == "pre":
                out.append("```\n" + block[1] + "\n```")
        return "\n\n".join(out) + "\n"


def _text_table(header, rows, left):
    widths = [max(len(str(r[c])) for r in [header] + rows) for c in range(len(header))]

    def line(cells):
        parts = [str(cell).ljust(w) if c < left else str(cell).rjust(w)
                 for c, (cell, w) in enumerate(zip(cells, widths))]
        return "  ".join(parts).rstrip()

    return "\n".join([line(header), "  ".join("-" * w for w in widths)] + [line(r) for r in rows])


def _markdown_table(header, rows, left):
    def escape(cell):
        return str(cell).replace("|", "\\|")

    lines = ["| " + " | ".join(escape(h) for h in header) + " |",
             "|" + "|".join(["---"] * left + ["---:"] * (len(header) - left)) + "|"]
    lines += ["| " + " | ".join(escape(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)
