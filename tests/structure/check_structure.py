#!/usr/bin/env python3
"""The source tree's shape rules (docs/extending.md, "Layers and sizes"), checked on every test run:

- no file under src/ over 500 lines;
- no function over 80 lines in src/train, src/sweep and src/report (a definition that opens at column 0,
  clang-format style, counted to its closing brace at column 0);
- no include that runs upward: a module includes only modules below it in LAYERS (a file includes its own
  module freely). KNOWN lists the upward includes still to remove, each with its file: a new one fails, and
  so does a listed one that is gone (shrink the list).

Usage: check_structure.py SOURCE_DIR. Exit 0 when every rule holds, else 1 with one line per breach.
"""
import os
import re
import sys

MAX_FILE_LINES = 500
MAX_FUNCTION_LINES = 80
FUNCTION_DIRS = ["src/train", "src/sweep", "src/report"]
# Bottom first: each module may include the ones before it.
LAYERS = ["core", "geometry", "config", "data", "eval", "store", "report", "sweep", "model", "loss", "train", "cli", "python"]
# Upward includes still to remove, each with its file (none left).
KNOWN = set()

DEFINITION = re.compile(r"^[A-Za-z_].*\)\s*(const)?\s*(noexcept)?\s*(->\s*[\w:<>]+\s*)?\{\s*$")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/')


def sources(root):
    for d, _, files in os.walk(os.path.join(root, "src")):
        for f in sorted(files):
            if f.endswith((".cpp", ".hpp")):
                yield os.path.relpath(os.path.join(d, f), root)


def long_functions(rel, lines):
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        if DEFINITION.match(line) and not line.startswith(("namespace", "struct", "class", "enum", "extern")):
            j = i + 1
            while j < len(lines) and not lines[j].startswith("}"):
                j += 1
            if j - i + 1 > MAX_FUNCTION_LINES:
                out.append(f"{rel}:{i + 1}: a function of {j - i + 1} lines (at most {MAX_FUNCTION_LINES}): {line.strip()[:80]}")
            i = j
        i += 1
    return out


def main(root):
    breaches, seen_known = [], set()
    for rel in sources(root):
        with open(os.path.join(root, rel), encoding="utf-8") as fh:
            lines = fh.read().split("\n")
        if len(lines) - 1 > MAX_FILE_LINES:
            breaches.append(f"{rel}: {len(lines) - 1} lines (at most {MAX_FILE_LINES}): split it by concern")
        if any(rel.startswith(d + "/") for d in FUNCTION_DIRS) and rel.endswith(".cpp"):
            breaches.extend(long_functions(rel, lines))
        module = rel.split("/")[1]
        if module not in LAYERS:
            breaches.append(f"{rel}: module '{module}' has no place in the layer order (tests/structure/check_structure.py)")
            continue
        for n, line in enumerate(lines, 1):
            m = INCLUDE.match(line)
            if not m or m.group(1) == module or m.group(1) not in LAYERS:
                continue
            if LAYERS.index(m.group(1)) > LAYERS.index(module):
                if (rel, m.group(1)) in KNOWN:
                    seen_known.add((rel, m.group(1)))
                else:
                    breaches.append(f"{rel}:{n}: includes {m.group(1)}/, above {module}/ in the layer order {' < '.join(LAYERS)}")
    for rel, target in sorted(KNOWN - seen_known):
        breaches.append(f"{rel}: no longer includes {target}/: remove it from KNOWN in tests/structure/check_structure.py")
    for b in breaches:
        print(b)
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else "."))
