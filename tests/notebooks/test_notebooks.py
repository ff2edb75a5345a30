#!/usr/bin/python3
"""ctest: the notebooks of notebooks_export/ are committed without outputs, and every one of them runs
(scripts/export_notebooks.sh) on small outputs this test produces: a 3 s candy run in both modes,
validate eks-ipopt on one short horizon problem, validate stiffness on the small grid.

    test_notebooks.py RHOMP_EXECUTABLE SOURCE_DIR
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FIGURES = ["candy_timeline.png", "joint_trajectories.png", "min_distance.png", "eks_ipopt.png", "eks_ipopt_streams.png",
           "stiffness_neuron.png", "stiffness_network.png", "stiffness_hierarchy.png"]


def fail(message):
    print("FAIL:", message)
    sys.exit(1)


def check_committed_without_outputs(notebooks):
    for path in notebooks:
        nb = json.loads(path.read_text())
        for i, cell in enumerate(nb["cells"]):
            if cell["cell_type"] != "code":
                continue
            if cell.get("outputs"):
                fail(f"{path.name}: cell {i} has outputs (strip them before committing)")
            if cell.get("execution_count") is not None:
                fail(f"{path.name}: cell {i} has an execution count (strip it before committing)")
    print(f"ok: {len(notebooks)} notebooks without outputs or execution counts")


def main():
    if len(sys.argv) != 3:
        fail(__doc__)
    rhomp, source = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
    notebooks = sorted((source / "notebooks_export").glob("*.ipynb"))
    if len(notebooks) < 5:
        fail(f"expected the 5 notebooks in {source / 'notebooks_export'}, found {len(notebooks)}")
    check_committed_without_outputs(notebooks)

    tmp = Path(tempfile.mkdtemp(prefix="rhomp-notebooks-"))
    try:
        # The candy scenario, shortened; the notebooks read robot.urdf and scene from the file they
        # are given (not from its include), so both are given here, absolutely.
        scenarios = source / "models" / "scenarios"
        scenario = tmp / "candy-short.yaml"
        scenario.write_text(
            f"name: candy_short\n"
            f"include: {scenarios / 'candy.yaml'}\n"
            f"robot:\n  urdf: {(scenarios / '../robots/humanoid/humanoid.urdf').resolve()}\n"
            f"scene: {(scenarios / '../scenes/candy_table.yaml').resolve()}\n"
            f"parameters:\n  duration: 3.0\n")
        results = tmp / "results"
        env = dict(os.environ, RHOMP_BIN=str(rhomp), RHOMP_SCENARIO=str(scenario),
                   RHOMP_EKS_ARGS="--cases 1 --horizon-steps 10 --ipopt-max-iterations 5 --hard-max-iterations 0",
                   RHOMP_STIFFNESS_GRID="small")
        for key in ("RHOMP_STIFFNESS_ARGS", "RHOMP_RUN", "RHOMP_PYTHON", "RHOMP_EKS_IPOPT", "RHOMP_STIFFNESS",
                    "RHOMP_URDF", "RHOMP_FIGURES", "RHOMP_RESULTS"):
            env.pop(key, None)
        start = time.time()
        proc = subprocess.run([str(source / "scripts" / "export_notebooks.sh"), str(results)], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        print(proc.stdout)
        if proc.returncode != 0:
            fail(f"scripts/export_notebooks.sh exited with {proc.returncode}")
        print(f"export: {time.time() - start:.1f} s")

        out = results / "notebooks"
        for nb in notebooks:
            html = out / (nb.stem + ".html")
            if not html.is_file():
                fail(f"{html} missing")
            text = html.read_text()
            if "Traceback (most recent call last)" in text:
                fail(f"{html}: an exception in the executed notebook")
            # The first cell prints the interpreter and numpy: the kernel must be Debian's python3.
            if "python: /usr/bin/python3 numpy" not in text:
                fail(f"{html}: the kernel was not /usr/bin/python3 with numpy")
        for name in FIGURES:
            png = out / name
            if not png.is_file() or png.stat().st_size < 5000:
                fail(f"{png} missing or empty")
            if png.read_bytes()[:8] != b"\x89PNG\r\n\x1a\n":
                fail(f"{png} is not a PNG")
        print(f"ok: {len(notebooks)} notebooks executed, {len(FIGURES)} figures in {out}")
    finally:
        if os.environ.get("RHOMP_KEEP_TEST_OUTPUT"):
            print("kept", tmp)
        else:
            shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
