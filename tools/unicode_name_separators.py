#!/usr/bin/env python3
"""Prints the code point ranges name_key() drops, for server/core/name_key.cpp.

They are Unicode's punctuation (P*), separators (Z*), control (Cc) and format (Cf) characters,
from the Unicode database of the Python that runs this (Debian 12's 3.11: Unicode 14.0). Run it
and paste its output over kDropped when moving to a newer Unicode.
"""
import sys
import unicodedata

DROPPED = {"Pc", "Pd", "Ps", "Pe", "Pi", "Pf", "Po", "Zs", "Zl", "Zp", "Cc", "Cf"}


def ranges():
    start = None
    for c in range(sys.maxunicode + 2):
        dropped = c <= sys.maxunicode and unicodedata.category(chr(c)) in DROPPED
        if dropped and start is None:
            start = c
        elif not dropped and start is not None:
            yield start, c - 1
            start = None


def main():
    items = ["{0x%X, 0x%X}" % r for r in ranges()]
    print("// Unicode %s: %d ranges, from tools/unicode_name_separators.py."
          % (unicodedata.unidata_version, len(items)))
    line = ""
    for item in items:
        if len(line) + len(item) + 2 > 96:
            print("    " + line.rstrip())
            line = ""
        line += item + ", "
    if line:
        print("    " + line.rstrip())


if __name__ == "__main__":
    main()
