#!/usr/bin/env bash
# Regenerates the reference section of docs/cases.md from the schemas (build first).
set -euo pipefail
cd "$(dirname "$0")/.."
reference=$(build/bin/grainflow schema --markdown)
/usr/bin/python3 - "$reference" <<'PY'
import sys
path = "docs/cases.md"
begin, end = "<!-- BEGIN GENERATED REFERENCE -->\n", "<!-- END GENERATED REFERENCE -->"
text = open(path).read()
b, e = text.index(begin), text.index(end)
open(path, "w").write(text[: b + len(begin)] + sys.argv[1] + "\n" + text[e:])
PY
