#!/usr/bin/env python3
"""The format references (models/scenarios/README.md, models/scenes/README.md) and the reader
cannot drift: every key the reader accepts (the literal key lists of YamlReader::expectMap in
src/scenario/*.cpp) must be named in a reference (as a key of its YAML, or in its comments), and
every `key:` the references' YAML uses must be one the reader accepts (or a name the example
defines, listed below). Exit 1 naming each difference.

check_key_reference.py SOURCE_DIR [--self-test]
"""
import pathlib
import re
import sys

# Keys of the reference's YAML blocks that are names chosen by the file, not keys of the format.
NAMES = {"right_hand", "left_hand", "head", "right_grip", "left_grip", "right_fingers", "left_fingers", "home",
         "ready", "r_shoulder_pitch", "r_elbow", "torso_yaw", "l_shoulder_pitch", "head_pan", "r_finger_a", "r_finger_b",
         "r_grasp", "r_lift", "right_fingers_open"}


def reader_keys(source_files):
    keys = set()
    for text in source_files:
        for match in re.finditer(r'expectMap\([^{;]*\{([^}]*)\}', text, re.S):
            keys.update(re.findall(r'"([a-z_0-9]+)"', match.group(1)))
    return keys


def yaml_keys(reference):
    """The keys the references' YAML blocks use (comments left out)."""
    keys = set()
    for block in re.findall(r'```yaml\n(.*?)```', reference, re.S):
        for line in block.split('\n'):
            code = line.split('#', 1)[0]
            keys.update(re.findall(r'(?:^|[\s{,\-])([a-z_][a-z_0-9]*):(?=\s|$)', code))
    return keys


def check(source_files, reference):
    accepted, used = reader_keys(source_files), yaml_keys(reference)
    named = set(re.findall(r'[a-z_][a-z_0-9]*', reference))
    problems = [f"the reader accepts '{k}', no reference names it" for k in sorted(accepted - named)]
    problems += [f"a reference uses the key '{k}', the reader does not accept it" for k in sorted(used - accepted - NAMES)]
    return problems


def self_test():
    source = ['r_.expectMap(n, k, {"risk", "alpha", "beta"});', 'r_.expectMap(n, k, {"gamma"});']
    good = "```yaml\nrisk: {alpha: 1, beta: 2}\n# a comment: not a key\n# gamma (in a comment) is named\n```\n"
    bad = "```yaml\nrisk: {alpha: 1}\ndelta: 4\n```\n"
    assert check(source, good) == [], check(source, good)
    found = check(source, bad)
    assert any("'beta'" in p for p in found) and any("'gamma'" in p for p in found) and any("'delta'" in p for p in found), found
    print("check_key_reference self-test: finds undocumented and unknown keys")


def main():
    if "--self-test" in sys.argv:
        self_test()
        return 0
    root = pathlib.Path(sys.argv[1])
    sources = [p.read_text() for p in sorted((root / "src/scenario").glob("*.cpp"))]
    reference = (root / "models/scenarios/README.md").read_text() + (root / "models/scenes/README.md").read_text()
    problems = check(sources, reference)
    for p in problems:
        print(f"models/scenarios/README.md, models/scenes/README.md: {p}")
    print(f"{len(reader_keys(sources))} keys accepted by the reader, {len(problems)} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
