"""dsrl.train, dsrl.load_policy, dsrl.evaluate and dsrl.optimal against the command line, and a
numpy-written policy scored by dsrl.evaluate against the same network read from ONNX."""

import json
import os

import numpy as np
import pytest

import dsrl
from conftest import cli_error

QUICK = {"task": "pendulum", "reward": "native", "obs": "plain", "hidden": [16, 16], "batch": 32,
         "eval_every": 150, "eval_points": 2, "seed": 3, "steps": 300}
SCORE = ("ds_rate", "ci95", "points", "reach_rate", "collision_rate", "miss_rate",
         "failure_rate", "mean_reach_step", "mean_return")


def same_scores(a, b):
    for key in SCORE:
        assert a[key] == pytest.approx(b[key], rel=1e-12, abs=1e-12), key


def test_train_and_evaluate_a_run_as_the_command_line_does(cli_json, scratch):
    out = os.path.join(scratch, "run")
    run = dsrl.train(QUICK, out, progress=False)
    assert run.summary["steps"] == 300
    assert run.config["task"] == "pendulum"
    progress = run.progress()
    assert progress["step"].tolist() == [150.0, 300.0]

    cli = cli_json("eval", "--run", out, "--points", 40, "--seed", 4)
    mine = run.evaluate(points=40, seed=4, write=False)
    same_scores(mine, cli)

    policy = dsrl.load_policy(out)
    assert policy.observation_dim == 3 and policy.action_dim == 1
    direct = dsrl.evaluate(policy, points=40, seed=4)
    same_scores(direct, cli)
    # The same policy as a Python callable goes through the callback path.
    wrapped = dsrl.evaluate(lambda obs: policy(obs), "pendulum", points=40, seed=4,
                            obs="plain", reward="native")
    same_scores(wrapped, cli)


def test_train_errors_are_the_command_lines(cli, scratch):
    out = os.path.join(scratch, "x")
    code, _, err = cli("train", "--task", "pendulum", "--reward", "native", "--obs", "plain",
                       "--out", out, "--agent", "ppo")
    assert code != 0
    with pytest.raises(ValueError) as raised:
        dsrl.train(dict(QUICK, agent="ppo"), out)
    assert str(raised.value) == cli_error(err)
    with pytest.raises(ValueError, match="batch"):
        dsrl.train(dict(QUICK, batch=0), out)


def write_onnx(path, w1, b1, w2, b2):
    """A tanh network, 10 tanh(W2 tanh(W1 o + b1) + b2), as ONNX (Gemm, Tanh, Mul)."""
    onnx = pytest.importorskip("onnx")
    from onnx import TensorProto, helper, numpy_helper
    inits = [numpy_helper.from_array(a.astype(np.float32), name) for a, name in
             ((w1, "w1"), (b1, "b1"), (w2, "w2"), (b2, "b2"), (np.array([10.0]), "scale"))]
    nodes = [helper.make_node("Gemm", ["obs", "w1", "b1"], ["h"], transB=1),
             helper.make_node("Tanh", ["h"], ["ht"]),
             helper.make_node("Gemm", ["ht", "w2", "b2"], ["z"], transB=1),
             helper.make_node("Tanh", ["z"], ["zt"]),
             helper.make_node("Mul", ["zt", "scale"], ["action"])]
    graph = helper.make_graph(
        nodes, "numpy_policy",
        [helper.make_tensor_value_info("obs", TensorProto.FLOAT, [1, w1.shape[1]])],
        [helper.make_tensor_value_info("action", TensorProto.FLOAT, [1, 1])], inits)
    onnx.save(helper.make_model(graph), path)


def test_numpy_policy_matches_its_onnx_export(scratch):
    rng = np.random.default_rng(8)
    # float32-representable weights, so both sides compute with the same numbers.
    w1 = rng.normal(size=(8, 6)).astype(np.float32).astype(np.float64)
    b1 = rng.normal(size=8).astype(np.float32).astype(np.float64)
    w2 = rng.normal(size=(1, 8)).astype(np.float32).astype(np.float64)
    b2 = np.zeros(1)

    def numpy_policy(obs):
        return 10.0 * np.tanh(np.tanh(obs @ w1.T + b1) @ w2.T + b2)

    path = os.path.join(scratch, "policy.onnx")
    write_onnx(path, w1, b1, w2, b2)
    onnx_policy = dsrl.load_onnx(path, inputs="observation", precision="float64")
    obs = rng.normal(size=(5, 6))
    np.testing.assert_allclose(onnx_policy(obs), numpy_policy(obs), rtol=1e-12, atol=1e-12)
    a = dsrl.evaluate(numpy_policy, "dcmotor", points=64, seed=2, episodes=True)
    b = dsrl.evaluate(onnx_policy, "dcmotor", points=64, seed=2, episodes=True)
    same_scores(a, b)
    assert [e["outcome"] for e in a["episodes"]] == [e["outcome"] for e in b["episodes"]]


def test_evaluate_errors():
    with pytest.raises(ValueError, match="policy must be a dsrl.Policy or a callable"):
        dsrl.evaluate(3, "dcmotor")
    with pytest.raises(ValueError, match=r"the policy returned shape \(4, 2\)"):
        dsrl.evaluate(lambda o: np.zeros((len(o), 2)), "dcmotor", points=4)
    with pytest.raises(ValueError, match="points must be >= 1"):
        dsrl.evaluate(lambda o: np.zeros(len(o)), "dcmotor", points=0)
    with pytest.raises(ValueError, match="returned 1.5 for a discrete action"):
        dsrl.evaluate(lambda o: np.full(len(o), 1.5), "dcmotor-discrete", points=3)

    def failing(obs):
        raise RuntimeError("the policy's own error")

    with pytest.raises(RuntimeError, match="the policy's own error"):
        dsrl.evaluate(failing, "dcmotor", points=3)


def test_optimal_is_the_command_lines(cli_json):
    cli = cli_json("optimal", "--task", "dcmotor", "--points", 4, "--seed", 1)
    mine = dsrl.optimal("dcmotor", points=4, seed=1)
    for key in ("p_star_lo", "p_star_hi", "points", "witnesses", "certified_unreachable"):
        assert mine[key] == cli[key], key


def test_presets_apply_as_dsrl_train_applies_them(cli, scratch):
    # The quick budget on the DC motor (experiment/presets.cpp): 150k steps, 64x64, batch 64.
    config = dsrl._run.resolved_config({"task": "dcmotor", "preset": "quick"})
    assert (config["steps"], config["hidden"], config["batch"]) == (150000, [64, 64], 64)
    assert dsrl._run.resolved_config({"task": "dcmotor"}, preset="quick", steps=10)["steps"] == 10
    code, _, err = cli("train", "--task", "dcmotor", "--preset", "fast",
                       "--out", os.path.join(scratch, "x"))
    assert code != 0
    with pytest.raises(ValueError) as raised:
        dsrl.train({"task": "dcmotor", "preset": "fast"}, os.path.join(scratch, "x"))
    assert str(raised.value) == cli_error(err)


def test_a_run_is_refused_unless_resumed_or_overwritten(scratch):
    out = os.path.join(scratch, "again")
    dsrl.train(dict(QUICK, steps=150), out, progress=False)
    with open(os.path.join(out, "policy.dsrl"), "rb") as f:
        policy = f.read()
    with pytest.raises(dsrl.Error, match="--overwrite"):
        dsrl.train(dict(QUICK, steps=150, seed=4), out, progress=False)
    with open(os.path.join(out, "policy.dsrl"), "rb") as f:
        assert f.read() == policy
    run = dsrl.train(dict(QUICK, steps=150, seed=4), out, overwrite=True, progress=False)
    assert run.config["seed"] == 4


def test_a_runs_policy_keeps_its_input_map_on_another_task(cli_json, scratch):
    out = os.path.join(scratch, "motor")
    dsrl.train({"task": "dcmotor", "obs": "time", "hidden": [8, 8], "batch": 32, "steps": 200,
                "learning_starts": 100, "eval_every": 200, "eval_points": 2}, out, progress=False)
    with open(os.path.join(out, "task.toml")) as f:
        text = f.read()
    start = text.index("[initial]\nlow = ")
    end = text.index("\n", text.index("\nhigh = ", start) + 1)
    narrowed = os.path.join(scratch, "narrow.toml")
    with open(narrowed, "w") as f:
        f.write(text[:start] + "[initial]\nlow = [1.0, -0.2, -2.0]\nhigh = [2.0, 0.2, 2.0]"
                + text[end:])
    own, moved = dsrl.load_policy(out), dsrl.load_policy(out, task=narrowed)
    low, high = own.observation_scale
    assert np.array_equal(moved.observation_scale[0], low)
    assert np.array_equal(moved.observation_scale[1], high)
    # The narrowed task's own box is another one; an Env given the policy observes as it was trained.
    state = {"state": [1.5, 0.1, -1.0]}
    plain = dsrl.Env(narrowed, obs="time")
    scaled = dsrl.Env(narrowed, obs="time", observation_scale=moved)
    trained = dsrl.Env("dcmotor", obs="time")
    o_plain, o_scaled, o_trained = (e.reset(options=state)[0] for e in (plain, scaled, trained))
    assert np.array_equal(o_scaled, o_trained)
    assert not np.array_equal(o_plain, o_trained)
    assert np.array_equal(own(o_trained), moved(o_scaled))
    # dsrl.evaluate on the narrowed task scores the run's controller, as dsrl eval --task does.
    mine = dsrl.evaluate(moved, narrowed, points=20, seed=1)
    cli = cli_json("eval", "--run", out, "--task", narrowed, "--points", 20, "--seed", 1)
    same_scores(mine, cli)


def test_a_vec_env_observes_with_a_given_input_map():
    low, high = np.array([0.0, -2.0, -20.0]), np.array([np.pi, 2.0, 20.0])
    scaled = dsrl.VecEnv("dcmotor", 2, obs="plain", observation_scale=(low, high))
    default = dsrl.VecEnv("dcmotor", 2, obs="plain")
    a, _ = scaled.reset(seed=5)
    b, _ = default.reset(seed=5)
    box = dsrl.Task("dcmotor").observation_box
    c0, h0 = (box.high + box.low) / 2, (box.high - box.low) / 2
    states = c0 + h0 * b
    assert np.allclose(a, (states - (high + low) / 2) / ((high - low) / 2))
    one = dsrl.Env("dcmotor", obs="plain", observation_scale=(low, high))
    first, _ = one.reset(options={"state": [np.pi / 2, 1.0, 10.0]})
    assert np.allclose(first, [0.0, 0.5, 0.5])
    with pytest.raises(ValueError, match="observation_scale"):
        dsrl.Env("dcmotor", observation_scale=([0.0], [1.0]))


def test_option_values_reach_the_config_as_typed():
    # Python values become the config's fields whatever their Python or numpy type; a float that
    # is a whole number stays a float, a task is written by its built-in name.
    config = dsrl._run.resolved_config({
        "task": "dcmotor",
        "hidden": np.array([32, 16]), "lr": 1.0, "tau": np.float32(0.5), "batch": np.int64(8),
        "fixed_ent_coef": np.bool_(True), "ent_coef": 2e-5, "reach_reward": 12.5})
    assert config["task"] == "dcmotor"
    assert config["hidden"] == [32, 16]
    assert config["lr"] == 1.0 and isinstance(config["lr"], float)
    assert config["tau"] == 0.5
    assert config["batch"] == 8
    assert config["fixed-ent-coef"] is True
    assert config["ent-coef"] == 2e-5
    assert config["reach-reward"] == 12.5
    with pytest.raises(ValueError, match="is not a number, string, bool or list"):
        dsrl._run.resolved_config({"task": "dcmotor", "lr": {"a": 1}})


def test_a_controller_without_metadata_observes_as_the_command_line_reads_it(scratch):
    # dcmotor has 3 states: 3 inputs are the state (plain), 4 the state and the time left.
    rng = np.random.default_rng(1)
    for inputs, obs in ((3, "plain"), (4, "time")):
        path = os.path.join(scratch, f"c{inputs}.onnx")
        write_onnx(path, rng.normal(size=(4, inputs)), np.zeros(4), rng.normal(size=(1, 4)),
                   np.zeros(1))
        policy = dsrl.load_onnx(path, task="dcmotor", inputs="exported")
        assert policy.obs == obs
        assert dsrl.evaluate(policy, points=8)["obs"] == obs
