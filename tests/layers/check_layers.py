#!/usr/bin/env python3
"""The layers of README.md's "Layers" table, checked against every #include "folder/..." of
src/, solvers/ and validation/: a file may include its own folder and the folders of lower
layers only. Every folder of those three must have a layer. Exit 0 when all arrows point down,
1 with one line per wrong arrow (file, include, both layers), 2 for a table that cannot be read.

usage: check_layers.py SOURCE_DIR | --self-test
"""
import os
import re
import sys

ROOTS = ("src", "solvers", "validation")
SOURCE_SUFFIXES = (".cpp", ".hpp", ".h")


def read_layers(readme):
    """{folder: layer} from the rows `| N | `a`, `b` |` under the heading "### Layers"."""
    layers, in_section = {}, False
    for line in open(readme, encoding="utf-8"):
        if line.startswith("#"):
            in_section = line.strip() == "### Layers"
            continue
        match = re.match(r"\|\s*(\d+)\s*\|(.*)\|\s*$", line) if in_section else None
        if match:
            for folder in re.findall(r"`([^`]+)`", match.group(2)):
                layers[folder] = int(match.group(1))
    return layers


def folders(source_dir):
    """Each code folder (ROOT/NAME), and the include prefix that names it ("eks", "claims")."""
    found = {}
    for root in ROOTS:
        if not os.path.isdir(os.path.join(source_dir, root)):
            continue
        for name in sorted(os.listdir(os.path.join(source_dir, root))):
            path = os.path.join(source_dir, root, name)
            if os.path.isdir(path) and any(f.endswith(SOURCE_SUFFIXES) for _, _, files in os.walk(path) for f in files):
                found[f"{root}/{name}"] = name
    return found


def wrong_arrows(source_dir, layers, prefixes):
    by_prefix = {prefix: folder for folder, prefix in prefixes.items()}
    for folder in prefixes:
        for directory, _, files in os.walk(os.path.join(source_dir, folder)):
            for name in sorted(files):
                if not name.endswith(SOURCE_SUFFIXES):
                    continue
                path = os.path.join(directory, name)
                for number, line in enumerate(open(path, encoding="utf-8", errors="replace"), 1):
                    match = re.match(r'\s*#\s*include\s+"([^/"]+)/', line)
                    target = by_prefix.get(match.group(1)) if match else None
                    if target and target != folder and layers[target] >= layers[folder]:
                        yield (f"{os.path.relpath(path, source_dir)}:{number}: includes {match.group(1)}/ "
                               f"({target}, layer {layers[target]}) from layer {layers[folder]} ({folder})")


def self_test():
    """The check on a made-up tree: an arrow up and one within a layer are found, one down is not."""
    import tempfile
    with tempfile.TemporaryDirectory() as tree:
        files = {"README.md": "### Layers\n| layer | folders |\n|---|---|\n| 1 | `src/low`, `solvers/side` |\n| 2 | `src/high` |\n",
                 "src/low/a.hpp": '#include "high/b.hpp"\n#include "low/c.hpp"\n', "src/low/c.hpp": "",
                 "solvers/side/d.cpp": '#include "low/c.hpp"\n', "src/high/b.hpp": '#include "low/c.hpp"\n'}
        for name, text in files.items():
            os.makedirs(os.path.dirname(os.path.join(tree, name)) or tree, exist_ok=True)
            with open(os.path.join(tree, name), "w", encoding="utf-8") as out:
                out.write(text)
        arrows = list(wrong_arrows(tree, read_layers(os.path.join(tree, "README.md")), folders(tree)))
    expected = ["src/low/a.hpp:1: includes high/ (src/high, layer 2) from layer 1 (src/low)",
                "solvers/side/d.cpp:1: includes low/ (src/low, layer 1) from layer 1 (solvers/side)"]
    if sorted(arrows) != sorted(expected):
        print("self-test: found", arrows, "expected", expected, file=sys.stderr)
        return 1
    print("self-test: the two wrong arrows found, the two right ones passed")
    return 0


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    if sys.argv[1] == "--self-test":
        return self_test()
    source_dir = sys.argv[1]
    layers = read_layers(os.path.join(source_dir, "README.md"))
    if not layers:
        print("README.md: no rows under '### Layers' (| N | `folder`, ... |)", file=sys.stderr)
        return 2
    prefixes = folders(source_dir)
    missing = sorted(set(prefixes) - set(layers))
    unknown = sorted(set(layers) - set(prefixes))
    for folder in missing:
        print(f"{folder}: not in README.md's Layers table", file=sys.stderr)
    for folder in unknown:
        print(f"README.md's Layers table names {folder}, which holds no code", file=sys.stderr)
    if missing or unknown:
        return 2
    arrows = list(wrong_arrows(source_dir, layers, prefixes))
    for arrow in arrows:
        print(arrow)
    print(f"{len(prefixes)} folders in {len(set(layers.values()))} layers: {len(arrows)} include(s) against them")
    return 1 if arrows else 0


if __name__ == "__main__":
    sys.exit(main())
