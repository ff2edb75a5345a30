"""The Python module against the C++ it wraps: forward kinematics against `rhomp fk`, a
Controller loop against `rhomp run`'s run.csv, an EKS solve against the same solve in C++, and
errors raised with the command line's messages. Run by ctest (tests/CMakeLists.txt) with
PYTHONPATH at the built module and RHOMP_EXECUTABLE, RHOMP_EKS_REFERENCE, RHOMP_SOURCE_DIR set."""
import csv
import json
import math
import os
import subprocess
import tempfile

import numpy as np
import pytest

import rhomp

SOURCE = os.environ["RHOMP_SOURCE_DIR"]
CANDY = os.path.join(SOURCE, "models/scenarios/candy.yaml")
HUMANOID = os.path.join(SOURCE, "models/robots/humanoid/humanoid.urdf")


@pytest.fixture(scope="module")
def candy():
    return rhomp.load_scenario(CANDY)


def test_forward_kinematics_equals_the_command_line():
    robot = rhomp.RobotModel.from_urdf(HUMANOID)
    q = np.linspace(-0.3, 0.3, robot.dof)
    fk = robot.fk(q, "r_hand_link", point=[0.0, 0.0, -0.1])
    out = subprocess.run([os.environ["RHOMP_EXECUTABLE"], "fk", HUMANOID, "--q", ",".join(repr(v) for v in q),
                          "--link", "r_hand_link", "--point", "0,0,-0.1"], check=True, capture_output=True, text=True)
    cli = json.loads(out.stdout)
    assert cli["joints"] == robot.joint_names
    np.testing.assert_allclose(fk["position"], cli["position"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fk["quaternion"], cli["quaternion"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fk["jacobian"][:3], cli["jacobian_linear"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(fk["jacobian"][3:], cli["jacobian_angular"], rtol=0, atol=1e-12)


def test_a_controller_loop_reproduces_the_reactive_run(candy):
    with tempfile.TemporaryDirectory() as out:
        summary, columns = rhomp.run(candy, mode="reactive", plant="kinematic", out=out)
        with open(os.path.join(out, "run.csv")) as f:
            rows = list(csv.DictReader(f))
    assert summary["mode"] == "reactive" and len(rows) == summary["steps"]
    np.testing.assert_array_equal(columns["t"], [float(r["t"]) for r in rows])
    controller = rhomp.Controller(candy, "reactive")
    hand = rhomp.HandSensor(candy)
    hand_object = rhomp.hand_object(candy)
    q = candy.initial_q
    names = candy.robot.joint_names
    for k, row in enumerate(rows):
        world, tracked = hand.observe(k * candy.dt)
        if world is not None:
            controller.set_object_position(hand_object, world)
        q, qd = controller.step(k * candy.dt, q, tracked)  # the kinematic plant executes q exactly
        # run.csv keeps 6 significant digits: the same digits.
        assert [float(f"{v:.6g}") for v in q] == [float(row["q_" + n]) for n in names], f"row {k}"
        assert float(f"{controller.risk:.6g}") == float(row["risk"]), f"row {k}"
    assert controller.steps == len(rows)
    assert summary["optimized_fraction"] == 0.0


def test_an_eks_solve_equals_the_one_in_cpp(candy):
    problem = rhomp.HorizonProblem(candy, steps=40)
    result = rhomp.eks.solve(problem, threads=1)
    out = subprocess.run([os.environ["RHOMP_EKS_REFERENCE"], CANDY], check=True, capture_output=True, text=True)
    reference = json.loads(out.stdout)
    assert result["sweeps"] == reference["sweeps"]
    assert result["objective"] == pytest.approx(reference["objective"], rel=1e-12)
    states = np.asarray(reference["states"]).reshape(result["states"].shape, order="F")
    np.testing.assert_allclose(result["states"], states, rtol=0, atol=1e-12)
    assert result["objective"] < problem.objective(problem.prior_states())
    assert problem.objective(result["states"]) == pytest.approx(result["objective"], rel=1e-12)


def test_ipopt_and_the_integrators_run():
    problem = rhomp.HorizonProblem(rhomp.load_scenario(CANDY), steps=10)
    result = rhomp.ipopt.solve(problem, max_iterations=200)
    assert result["success"], result["status"]
    assert result["objective"] <= problem.objective(problem.prior_states())
    for method in ["euler", "rk4", "cvode_bdf", "cvode_adams"]:
        integrator = rhomp.Integrator(method, 2, step=1e-3)
        y = integrator.advance(lambda t, y: np.array([y[1], -y[0]]), 0.0, 1.0, np.array([1.0, 0.0]))
        assert y == pytest.approx([math.cos(1.0), -math.sin(1.0)], abs=1e-3), method


def test_errors_raise_with_the_command_lines_messages(candy):
    with pytest.raises(rhomp.InputError, match="file not found"):
        rhomp.load_scenario("/no/such/scenario.yaml")
    with pytest.raises(rhomp.InputError, match="link"):
        candy.robot.fk(candy.initial_q, "no_such_link")
    with pytest.raises(rhomp.InputError, match="expected 22 values"):
        candy.robot.fk(np.zeros(3), "r_hand_link")
    with pytest.raises(rhomp.InputError, match="--mode"):
        rhomp.Controller(candy, "fastest")
    with pytest.raises(rhomp.InputError):
        rhomp.Integrator("leapfrog", 2)
    with pytest.raises(ZeroDivisionError):  # an exception in f reaches the caller
        rhomp.Integrator("cvode_bdf", 1).advance(lambda t, y: 1 / 0, 0.0, 0.1, np.array([1.0]))


def test_the_readmes_python_block_runs(tmp_path, monkeypatch):
    """README.md's "Use it from Python" block, run in the source tree with its outputs in tmp_path."""
    with open(os.path.join(SOURCE, "README.md")) as f:
        readme = f.read()
    start = readme.index("```python", readme.index("## Use it from Python")) + len("```python")
    block = readme[start:readme.index("```", start)]
    monkeypatch.chdir(SOURCE)
    block = block.replace('out="results/candy-py"', f'out="{tmp_path}/candy-py"')
    scope = {}
    exec(compile(block, "README.md", "exec"), scope)
    assert scope["summary"]["steps"] == len(scope["columns"]["t"])
    assert scope["eks"]["objective"] <= scope["problem"].objective(scope["problem"].prior_states())
