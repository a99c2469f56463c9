"""examples/python/finetune_torch.py on a tiny budget: the torch actor acts as the C++ policy, its
evaluation reads the learned reward online as the model scores offline, and PPO on the learned
reward moves the policy deterministically. Skipped without PyTorch (Debian's python3-torch)."""

import math
import os
import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch")

import prefmarl  # noqa: E402


@pytest.fixture(scope="module")
def example(source_dir):
    sys.path.insert(0, os.path.join(source_dir, "examples", "python"))
    import finetune_torch

    yield finetune_torch
    sys.path.remove(os.path.join(source_dir, "examples", "python"))


@pytest.fixture(scope="module")
def base(example):
    policy = prefmarl.load_policy(example.base_policy_path())
    return policy, policy.weights()


@pytest.fixture(scope="module")
def reward_model(example, tmp_path_factory):
    return example.fit_crossing_reward(str(tmp_path_factory.mktemp("reward")), episodes=200, seed=3, epochs=1,
                                       log=lambda *_: None)


def test_the_torch_actor_picks_the_cpp_policys_greedy_actions(example, base):
    policy, weights = base
    actor = example.torch_mlp(weights, "actor")
    compared, mismatches = example.greedy_mismatches(policy, actor, games=16, steps=30)
    assert compared > 1000 and mismatches == 0
    # The comparison sees a wrong actor: one leaning towards action 0 differs.
    with torch.no_grad():
        actor[4].bias[0] += 1.0
    assert example.greedy_mismatches(policy, actor, games=16, steps=30)[1] > 0


def test_the_evaluation_is_the_cpp_policys_and_reads_the_learned_reward_online(example, base, reward_model, tmp_path):
    policy, weights = base
    result = example.evaluate(example.torch_mlp(weights, "actor"), reward_model, episodes=8, seed=40)
    assert result["episodes"] == 8
    assert result["online_offline_gap"] < 1e-5 and result["learned"] != 0.0
    # The unchanged torch actor plays the C++ policy's greedy episodes of the same seed.
    env = prefmarl.make_env("usv_pursuit", num_envs=3, seed=40)
    summary = prefmarl.rollout(policy, env, episodes=8, seed=40, out=str(tmp_path / "greedy.h5"), greedy=True)
    evaluator = prefmarl.make_evaluator("crossing")
    labels = [evaluator.label(e) for e in prefmarl.read_episodes(str(tmp_path / "greedy.h5"))]
    assert result["success"] == summary["success_rate"]
    assert result["satisfaction"] == prefmarl.satisfaction(labels)["satisfaction"]


def test_finetuning_on_the_learned_reward_moves_the_policy_deterministically(example, base, reward_model):
    _, weights = base

    def finetune(reward_lambda):
        torch.manual_seed(1)
        actor, critic = example.torch_mlp(weights, "actor"), example.torch_mlp(weights, "critic")
        history = example.finetune(actor, critic, reward_model, updates=2, num_envs=8, horizon=96,
                                   reward_lambda=reward_lambda, warmup_updates=1, seed=5, log=lambda *_: None)
        return torch.cat([w.flatten() for w in actor.state_dict().values()]), history

    shaped, history = finetune(5.0)
    again, repeated = finetune(5.0)
    plain, _ = finetune(0.0)
    initial = torch.cat([torch.from_numpy(weights[f"actor.layers.{i}.{part}"]).flatten()
                         for i in range(3) for part in ("weight", "bias")])
    assert torch.equal(shaped, again)
    np.testing.assert_array_equal(history, repeated)
    assert not torch.equal(shaped, initial) and not torch.equal(shaped, plain)
    # Both updates saw episodes end and pursuers get a learned reward; the first trained the critic only.
    assert all(math.isfinite(value) for value in history[0][:4] + history[1]) and history[0][0] > 0
    assert history[0][3] != 0.0 and math.isnan(history[0][4])


def test_the_example_runs_end_to_end(example, reward_model):
    lines = []
    args = example.parse_args(["--updates", "1", "--warmup-updates", "0", "--num-envs", "8", "--horizon", "32",
                               "--eval-episodes", "4", "--reward-model", reward_model.path])
    result = example.run(args, log=lines.append)
    assert result["mismatches"] == 0
    assert [line.split(":")[0] for line in lines] == [
        "torch actor against the C++ policy", "base policy, greedy, 4 episodes", "update 1 (actor and critic)",
        "fine-tuned, greedy, same episodes", "learned reward online against offline scores"]
    assert all(np.isfinite(list(result[when].values())).all() for when in ("before", "after"))
