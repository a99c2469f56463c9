"""The examples of examples/python run, the policy-gradient loop learns on a short budget, and
finetune_torch.py says that it needs PyTorch where PyTorch is missing."""

import os
import sys

import pytest


@pytest.fixture(scope="module", autouse=True)
def examples_on_path(source_dir):
    sys.path.insert(0, os.path.join(source_dir, "examples", "python"))
    yield
    sys.path.remove(os.path.join(source_dir, "examples", "python"))


def test_random_agents_play_whole_episodes(tmp_path):
    import random_agents

    svg = tmp_path / "final.svg"
    summaries = random_agents.play(episodes=2, seed=1, svg=str(svg))
    assert [episode for episode, _, _, _ in summaries] == [0, 1]
    assert all(outcome in ("win", "loss", "timeout") and length > 0 for _, outcome, length, _ in summaries)
    assert svg.read_text().startswith("<svg")


def test_policy_gradient_raises_success_and_return():
    import policy_gradient

    _, history = policy_gradient.train(updates=15, log=lambda *_: None)
    uniform, last = history[0], history[-3:].mean(axis=0)
    # The uniform policy loses every episode (a mean return near -8); 15 updates (about 120,000
    # env-steps) win or hold out in a fifth of them.
    assert uniform[1] < 0.05
    assert last[1] > uniform[1] + 0.1
    assert last[0] > uniform[0] + 2.0


def test_policy_gradient_trains_on_a_learned_reward(cli, source_dir, tmp_path):
    import numpy as np

    import policy_gradient
    import prefmarl

    episodes, labels = tmp_path / "episodes.h5", tmp_path / "in_circle.jsonl"
    base = os.path.join(source_dir, "models", "base", "policy.h5")
    cli("rollout", "--policy", base, "--episodes", 120, "--seed", 5, "--num-envs", 40, "--out", episodes)
    cli("label", "--episodes", episodes, "--evaluator", "in_circle", "--out", labels)
    summary = prefmarl.fit_reward(str(episodes), str(labels), "lstm", str(tmp_path / "fit"), seed=1,
                                  params={"max_epochs": 2, "hidden": 8, "head_hidden": 8, "threads": 1})
    model = prefmarl.load_reward_model(summary["model_path"])
    quiet = dict(updates=3, num_envs=16, log=lambda *_: None)
    _, plain = policy_gradient.train(**quiet)
    # Read online but weighted 0, the learned reward changes nothing; weighted 5, the training.
    _, unweighted = policy_gradient.train(reward_model=model, reward_lambda=0.0, **quiet)
    _, shaped = policy_gradient.train(reward_model=model, reward_lambda=5.0, **quiet)
    np.testing.assert_array_equal(plain, unweighted)
    assert not np.array_equal(plain, shaped)


def test_finetune_torch_without_torch_says_so_and_exits_0(source_dir, tmp_path):
    import subprocess

    # A torch package that fails to import stands for a machine without python3-torch.
    (tmp_path / "torch").mkdir()
    (tmp_path / "torch" / "__init__.py").write_text("raise ImportError(\"No module named 'torch'\")\n")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(tmp_path), os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run([sys.executable, os.path.join(source_dir, "examples", "python", "finetune_torch.py")],
                          capture_output=True, text=True, env=env)
    assert (done.returncode, done.stdout, done.stderr) == (
        0, "finetune_torch.py needs PyTorch (Debian: apt-get install python3-torch); skipped\n", "")
