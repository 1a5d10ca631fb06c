"""dsrl.evaluate(shield=True): the deadline-safe shield around a dsrl.Policy or a Python callable,
against the command line's dsrl eval --shield."""

import os

import numpy as np
import pytest

import dsrl

QUICK = {"task": "dcmotor", "deadline": 15, "hidden": [16, 16], "batch": 32, "eval_every": 500,
         "eval_points": 2, "seed": 3, "steps": 500}
SHIELD = ("shielded_rate", "shielded_ci", "guaranteed_rate", "guaranteed_safe_rate",
          "intervention_rate", "search_rate", "deadline_safe", "points", "dt")


def test_a_shielded_evaluation_is_the_command_lines(cli_json, scratch):
    out = os.path.join(scratch, "run")
    dsrl.train(QUICK, out, progress=False)
    cli = cli_json("eval", "--run", out, "--points", 15, "--seed", 2, "--shield")
    mine = dsrl.evaluate(dsrl.load_policy(out), points=15, seed=2, shield=True)
    for key in SHIELD:
        assert mine["shield"][key] == pytest.approx(cli["shield"][key], rel=1e-12, abs=1e-12), key
    # The guarantee: every state with a first plan is deadline-safe under the model.
    assert mine["shield"]["guaranteed_safe_rate"] == 1.0


def test_a_random_python_controller_behind_the_shield_keeps_the_deadline():
    rng = np.random.default_rng(0)
    task = "dcmotor"

    def random_policy(obs):
        return rng.uniform(-1.0, 1.0, size=(obs.shape[0], 1))

    r = dsrl.evaluate(random_policy, task, points=8, seed=5, deadline=20, shield=True)
    s = r["shield"]
    assert s["guaranteed_rate"] > 0.0
    assert s["guaranteed_safe_rate"] == 1.0
    assert s["shielded_rate"] >= s["guaranteed_rate"]
    assert s["intervention_rate"] > 0.0
    assert r["ds_rate"] < s["shielded_rate"]


def test_shield_errors_are_one_line():
    task = "dcmotor"
    zero = lambda obs: np.zeros((obs.shape[0], 1))
    with pytest.raises(ValueError, match="--shield-budget"):
        dsrl.evaluate(zero, task, points=2, shield=True, shield_budget="-1")
    with pytest.raises(ValueError, match="empties the target"):
        dsrl.evaluate(zero, task, points=2, shield=True, margin=1.0)
    with pytest.raises(ValueError, match="shield=True"):
        dsrl.evaluate(zero, task, points=2, margin=0.1)
