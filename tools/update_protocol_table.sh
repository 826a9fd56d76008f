#!/usr/bin/env bash
# Rewrites the parameter table of docs/PROTOCOL.md from the one parameter description
# (`tilecast params --markdown`). Usage: tools/update_protocol_table.sh [TILECAST_BINARY]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
tc=${1:-build/tools/tilecast/tilecast}
table=$("$tc" params --markdown)
TABLE="$table" python3 - docs/PROTOCOL.md <<'PY'
import os, re, sys
path = sys.argv[1]
text = open(path, encoding="utf-8").read()
begin, end = "<!-- parameters: tilecast params --markdown -->\n", "<!-- end of parameters -->\n"
a, b = text.index(begin) + len(begin), text.index(end)
open(path, "w", encoding="utf-8").write(text[:a] + os.environ["TABLE"] + "\n" + text[b:])
PY
echo "docs/PROTOCOL.md: parameter table updated"
