#!/usr/bin/python3
"""The core's folders and which include which (issue 33, item 5: no cycles).

    tools/include_cycles.py [CORE_SRC]     (default: core/src beside this script)

A folder A includes B where a file in A includes, by its bare name, a header that lives in B
(the core's folders share one include path, so the name says which). Prints the graph and
each cycle found; exits 1 if there is one, so that ctest fails on a new cycle.
"""

import collections
import pathlib
import re
import sys

root = pathlib.Path(sys.argv[1]) if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parent.parent / "core" / "src"
folder_of = {f.name: f.parent.name for f in root.glob("*/*") if f.is_file()}
includes = collections.defaultdict(set)
for f in root.glob("*/*"):
    if not f.is_file():
        continue
    for name in re.findall(r'#include "([^"]+)"', f.read_text()):
        if name in folder_of and folder_of[name] != f.parent.name:
            includes[f.parent.name].add(folder_of[name])
for folder in sorted(includes):
    print(f"{folder} -> {', '.join(sorted(includes[folder]))}")

cycles = set()


def visit(folder, path):
    if folder in path:
        cycle = path[path.index(folder):]
        start = cycle.index(min(cycle))
        cycles.add(tuple(cycle[start:] + cycle[:start]))
        return
    for other in includes.get(folder, ()):
        visit(other, path + [folder])


for folder in list(includes):
    visit(folder, [])
for cycle in sorted(cycles):
    print("cycle: " + " -> ".join(cycle + (cycle[0],)))
sys.exit(1 if cycles else 0)
