#!/usr/bin/env python3
"""The scenario format's reference (models/scenarios/README.md) and the reader cannot drift:

- the README's key reference, between its two markers, is `rhomp keys` verbatim: the tables the
  reader itself takes its key lists and number ranges from (src/scenario/scenario_keys.cpp);
- every `key:` the YAML examples of the format references (models/scenarios/README.md,
  models/scenes/README.md) use is a key of those tables (or a name the example defines, listed
  below).

Exit 1 naming each difference. --write puts `rhomp keys` between the markers.

check_key_reference.py SOURCE_DIR RHOMP [--write]
check_key_reference.py --self-test
"""
import pathlib
import re
import subprocess
import sys

BEGIN = "<!-- key reference: `rhomp keys` (src/scenario/scenario_keys.cpp); tests/scenario/check_key_reference.py --write rewrites it -->\n"
END = "<!-- end of the key reference -->\n"

# Keys of the reference's YAML blocks that are names chosen by the file, not keys of the format.
NAMES = {"right_hand", "left_hand", "head", "right_grip", "left_grip", "right_fingers", "left_fingers", "home",
         "ready", "r_shoulder_pitch", "r_elbow", "torso_yaw", "l_shoulder_pitch", "head_pan", "r_finger_a", "r_finger_b",
         "r_grasp", "r_lift", "right_fingers_open"}


def table_keys(reference):
    """The keys of the generated tables: their rows' first cells."""
    return set(re.findall(r'^\| `([a-z_][a-z_0-9]*)` \|', reference, re.M))


def yaml_keys(text):
    """The keys the YAML blocks use (comments left out)."""
    keys = set()
    for block in re.findall(r'```yaml\n(.*?)```', text, re.S):
        for line in block.split('\n'):
            code = line.split('#', 1)[0]
            keys.update(re.findall(r'(?:^|[\s{,\-])([a-z_][a-z_0-9]*):(?=\s|$)', code))
    return keys


def generated_block(readme):
    if BEGIN not in readme or END not in readme:
        return None
    return readme.split(BEGIN, 1)[1].split(END, 1)[0]


def check(readme, other_references, generated):
    block = generated_block(readme)
    if block is None:
        return ["models/scenarios/README.md has no key reference between its markers"]
    problems = []
    if block != generated:
        a, b = block.splitlines(), generated.splitlines()
        line = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
        problems.append(f"the key reference differs from `rhomp keys` at its line {line + 1}: "
                        f"{(a[line] if line < len(a) else '(end)')!r} against {(b[line] if line < len(b) else '(end)')!r} "
                        "(tests/scenario/check_key_reference.py SOURCE_DIR RHOMP --write rewrites it)")
    accepted = table_keys(generated)
    used = yaml_keys(readme) | yaml_keys(other_references)
    problems += [f"an example uses the key '{k}', the reader does not accept it" for k in sorted(used - accepted - NAMES)]
    return problems


def self_test():
    generated = ("### `(top level)`\n\n| key | type |\n|---|---|\n| `parameters` | map |\n\n"
                 "### `parameters`\n\n| key | type |\n|---|---|\n| `risk` | map |\n\n"
                 "### `parameters.risk`\n\n| key | type |\n|---|---|\n| `alpha` | number |\n| `beta` | number |\n")
    good = f"text\n{BEGIN}{generated}{END}\n```yaml\nparameters:\n  risk: {{alpha: 1, beta: 2}}  # gamma: not a key\n```\n"
    assert check(good, "", generated) == [], check(good, "", generated)
    stale = good.replace("| `beta` | number |", "| `beta` | integer |")
    assert any("differs from `rhomp keys` at its line 18" in p for p in check(stale, "", generated)), check(stale, "", generated)
    unknown = good + "```yaml\ndelta: 4\n```\n"
    assert any("'delta'" in p for p in check(unknown, "", generated)), check(unknown, "", generated)
    assert any("no key reference" in p for p in check("no markers", "", generated))
    print("check_key_reference self-test: finds a stale reference and unknown keys")


def main():
    if "--self-test" in sys.argv:
        self_test()
        return 0
    root, rhomp = pathlib.Path(sys.argv[1]), sys.argv[2]
    generated = subprocess.run([rhomp, "keys"], check=True, capture_output=True, text=True).stdout
    readme_path = root / "models/scenarios/README.md"
    readme = readme_path.read_text()
    if "--write" in sys.argv:
        block = generated_block(readme)
        if block is None:
            sys.exit(f"{readme_path}: add the two markers first:\n{BEGIN}{END}")
        readme_path.write_text(readme.replace(BEGIN + block + END, BEGIN + generated + END))
        readme = readme_path.read_text()
    problems = check(readme, (root / "models/scenes/README.md").read_text(), generated)
    for p in problems:
        print(f"models/scenarios/README.md: {p}")
    print(f"{len(table_keys(generated))} keys in the reader's tables, {len(problems)} differences")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
