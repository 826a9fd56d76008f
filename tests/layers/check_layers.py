#!/usr/bin/env python3
"""Checks that engine/src is ordered by layer as docs/ARCHITECTURE.md says.

The layer list is read from ARCHITECTURE.md ("Layers, bottom to top: a, b, ..."). Every folder of
engine/src must be in it and every listed layer must exist; a file may include only files of its own
layer and the layers below. A public header (engine/include/tilecast/NAME.hpp) belongs to the layer
of the NAME.cpp that defines it, and every public header but the umbrella and the generated version
has one, so declarations sit beside their definitions. Exit 0 when all holds; otherwise every
offending include is printed and the exit code is 1.
"""
import pathlib
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)
NO_OWNER = {"tilecast.hpp", "version.hpp"}


def layer_order(architecture):
    m = re.search(r"Layers, bottom to top: ([a-z, ]+)\.", architecture.read_text())
    if not m:
        sys.exit(f"{architecture}: no line 'Layers, bottom to top: ...'")
    return [name.strip() for name in m.group(1).split(",")]


def main(root):
    root = pathlib.Path(root)
    src, include = root / "engine/src", root / "engine/include/tilecast"
    order = layer_order(root / "docs/ARCHITECTURE.md")
    rank = {name: i for i, name in enumerate(order)}
    problems = []
    folders = {p.name for p in src.iterdir() if p.is_dir()}
    for missing in sorted(folders - set(rank)):
        problems.append(f"engine/src/{missing}/ is not in ARCHITECTURE.md's layer list")
    for absent in sorted(set(rank) - folders):
        problems.append(f"ARCHITECTURE.md lists layer '{absent}', which engine/src lacks")

    owner = {}  # public header stem -> layer of its .cpp
    for cpp in src.glob("*/*.cpp"):
        if (include / (cpp.stem + ".hpp")).exists():
            owner.setdefault(cpp.stem, set()).add(cpp.parent.name)
    for header in sorted(include.glob("*.hpp")):
        if header.name in NO_OWNER:
            continue
        layers = owner.get(header.stem, set())
        if len(layers) != 1:
            problems.append(f"tilecast/{header.name}: expected one engine/src/*/{header.stem}.cpp, found {len(layers)}")

    def layer_of(target):
        first, _, rest = target.partition("/")
        if first in rank and rest:
            return first
        if first == "tilecast" and rest.endswith(".hpp"):
            layers = owner.get(rest[:-4])
            return next(iter(layers)) if layers and len(layers) == 1 else None
        return None

    files = [(f, f.parent.name) for f in src.glob("*/*") if f.suffix in (".hpp", ".cpp")]
    files += [(h, layer_of("tilecast/" + h.name)) for h in include.glob("*.hpp")]
    for path, layer in files:
        if layer is None:
            continue
        for target in INCLUDE.findall(path.read_text()):
            to = layer_of(target)
            if to is not None and rank[to] > rank[layer]:
                problems.append(f"{path.relative_to(root)} ({layer}) includes {target} ({to}), a layer above")
    for p in problems:
        print(p)
    print(f"layers: {len(order)} layers, {len(files)} files, {len(problems)} problems")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[2]))
