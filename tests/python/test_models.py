"""Policies and reward models from Python: the CLI's episodes from a seed, score-reward's rewards
bit for bit, the online reward equal to the offline one, and fit_reward."""

import json
import os

import numpy as np
import pytest

import prefmarl


@pytest.fixture(scope="module")
def base_policy(source_dir):
    return os.path.join(source_dir, "models", "base", "policy.h5")


@pytest.fixture(scope="module")
def fitted(cli, base_policy, tmp_path_factory):
    """A small labelled dataset of the base policy and an lstm reward model fitted on it from Python."""
    folder = tmp_path_factory.mktemp("reward")
    episodes, labels = folder / "episodes.h5", folder / "in_circle.jsonl"
    cli("rollout", "--policy", base_policy, "--episodes", 120, "--seed", 5, "--num-envs", 40, "--out", episodes)
    cli("label", "--episodes", episodes, "--evaluator", "in_circle", "--out", labels)
    summary = prefmarl.fit_reward(
        str(episodes), str(labels), "lstm", str(folder / "fit"), seed=3,
        params={"max_epochs": 4, "batch_episodes": 8, "hidden": 8, "head_hidden": 8, "threads": 1},
    )
    return str(episodes), str(labels), summary


def test_a_trained_policy_plays_the_clis_episodes(cli, base_policy, tmp_path):
    out = tmp_path / "cli.h5"
    cli("rollout", "--policy", base_policy, "--episodes", 4, "--seed", 2, "--num-envs", 2, "--out", out)
    theirs = {e.id: e for e in prefmarl.read_episodes(str(out))}
    policy = prefmarl.load_policy(base_policy)
    assert policy.name == "ippo"
    env = prefmarl.make_env("usv_pursuit", num_envs=3, seed=2)
    env.record()
    env.reset()
    ours = {}
    while not all(k in ours for k in theirs):
        actions = policy.act(env)
        assert actions.shape == (3, env.num_learning) and actions.dtype == np.int32
        assert np.all((actions >= 0) == env.alive)
        env.step(actions)
        ours.update({e.id: e for e in env.take_episodes()})
    for k, episode in theirs.items():
        np.testing.assert_array_equal(ours[k].action, episode.action)
        np.testing.assert_array_equal(ours[k].x, episode.x)


def test_greedy_actions_do_not_depend_on_the_action_streams(base_policy):
    policy = prefmarl.load_policy(base_policy)
    env = prefmarl.make_env("usv_pursuit", num_envs=4, seed=8)
    env.reset()
    assert np.array_equal(policy.act(env, greedy=True), policy.act(env, greedy=True))


def test_unknown_policy_and_missing_checkpoint(tmp_path):
    with pytest.raises(prefmarl.Error, match="nope"):
        prefmarl.load_policy("nope")
    with pytest.raises(prefmarl.Error, match="missing.h5"):
        prefmarl.load_policy(str(tmp_path / "missing.h5"))


def test_fit_reward_returns_the_clis_summary(fitted):
    _, _, summary = fitted
    assert os.path.exists(summary["model_path"])
    assert summary["criterion"] == "in_circle" and summary["feedback_level"] == "agent"
    assert 0.0 <= summary["heldout_accuracy"] <= 1.0


def test_scores_equal_score_reward_bit_for_bit(cli, fitted):
    episodes, labels, summary = fitted
    theirs = json.loads(cli("score-reward", "--model", summary["model_path"], "--episodes", episodes,
                            "--labels", labels, "--json", "--rewards"))
    model = prefmarl.load_reward_model(summary["model_path"])
    scored = model.score_dataset(episodes, labels)
    assert scored["rewards"] == theirs["rewards"]
    assert scored["heldout"] == theirs["heldout"] and scored["all"] == theirs["all"]
    rewards = model.score(prefmarl.read_episodes(episodes))
    assert [r.tolist() for r in rewards] == [row["rewards"] for row in theirs["rewards"]]
    assert all(r.dtype == np.float32 for r in rewards)


def test_online_rewards_equal_offline_scores(fitted, base_policy):
    _, _, summary = fitted
    model = prefmarl.load_reward_model(summary["model_path"])
    policy = prefmarl.load_policy(base_policy)
    env = prefmarl.make_env("usv_pursuit", num_envs=3, seed=11)
    env.record()
    env.reset()
    model.begin(env)
    online = {}
    while len(online) < 3 or not all(k in online for k in range(3)):
        env.step(policy.act(env))
        model.observe(env)
        terminal = model.terminal_rewards()
        for g in range(env.num_envs):
            episode = env.last_episode(g)["id"] if env.episode_done[g] else env.episode_ids()[g]
            for i in np.flatnonzero(env.agent_done[g]):
                online.setdefault(int(episode), {})[int(i)] = float(terminal[g, i])
    recorded = {e.id: e for e in env.take_episodes()}
    for k in range(3):
        offline = model.score([recorded[k]])[0]
        assert sorted(online[k]) == list(range(env.num_learning))
        np.testing.assert_allclose([online[k][i] for i in range(env.num_learning)], offline, atol=1e-5)


def test_reward_model_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="none.h5"):
        prefmarl.load_reward_model(str(tmp_path / "none.h5"))
    with pytest.raises(prefmarl.ConfigError, match="'max_epoch'"):
        prefmarl.fit_reward("e.h5", "l.jsonl", "lstm", str(tmp_path / "fit"), params={"max_epoch": 3})


def test_rollout_writes_the_clis_dataset(cli, tmp_path):
    theirs = tmp_path / "cli.h5"
    cli("rollout", "--policy", "heuristic", "--episodes", 6, "--seed", 12, "--num-envs", 3, "--out", theirs)
    env = prefmarl.make_env("usv_pursuit", num_envs=2, seed=0)
    summary = prefmarl.rollout(prefmarl.load_policy("heuristic"), env, episodes=6, seed=12, out=str(tmp_path / "py.h5"))
    assert summary["episodes"] == 6 and 0.0 <= summary["success_rate"] <= 1.0
    assert prefmarl.EpisodeFile(str(tmp_path / "py.h5")).fingerprint == prefmarl.EpisodeFile(str(theirs)).fingerprint
    with pytest.raises(prefmarl.ConfigError, match="episodes must be >= 1"):
        prefmarl.rollout(prefmarl.load_policy("heuristic"), env, episodes=0, seed=1, out=str(tmp_path / "none.h5"))


def test_policy_weights_rebuild_the_policy_in_numpy(base_policy):
    policy = prefmarl.load_policy(base_policy)
    weights = policy.weights()
    assert weights["actor.layers.0.weight"].shape == (64, 54) and weights["actor.layers.0.bias"].shape == (64,)
    assert weights["critic.layers.2.weight"].shape == (1, 64)
    assert all(w.dtype == np.float32 for w in weights.values())
    assert prefmarl.load_policy("heuristic").weights() == {}
    env = prefmarl.make_env("usv_pursuit", num_envs=16, seed=3)
    env.reset()
    for _ in range(20):
        env.step(policy.act(env))
    # The documented actor, as torch.nn.Sequential(Linear, Tanh, Linear, Tanh, Linear) would run it.
    hidden = env.observations
    for i in range(3):
        hidden = hidden @ weights[f"actor.layers.{i}.weight"].T + weights[f"actor.layers.{i}.bias"]
        hidden = np.tanh(hidden) if i < 2 else hidden
    greedy = np.where(env.alive, hidden.argmax(axis=-1), -1)
    np.testing.assert_array_equal(greedy, policy.act(env, greedy=True))


def test_a_policy_acts_on_observations_without_a_game(base_policy):
    policy = prefmarl.load_policy(base_policy)
    env = prefmarl.make_env("usv_pursuit", num_envs=8, seed=3)
    env.reset()
    for _ in range(30):
        env.step(policy.act(env))
    greedy = policy.act(env.observations, env.alive, greedy=True)
    assert greedy.dtype == np.int32 and greedy.shape == (8, env.num_learning)
    np.testing.assert_array_equal(greedy, policy.act(env, greedy=True))
    # Sampled from streams of a seed, continued across calls.
    again = prefmarl.load_policy(base_policy)
    first = policy.act(env.observations, seed=4)
    np.testing.assert_array_equal(first, again.act(env.observations, seed=4))
    np.testing.assert_array_equal(policy.act(env.observations), again.act(env.observations))
    assert np.all(first >= 0)
    dead = np.ones((8, env.num_learning), bool)
    dead[1, 2] = False
    assert policy.act(env.observations, dead)[1, 2] == -1


def test_acting_on_observations_refuses_what_does_not_fit(base_policy):
    policy = prefmarl.load_policy(base_policy)
    observations = np.zeros((2, 5, 54), np.float32)
    with pytest.raises(prefmarl.ConfigError, match="shape \\(games, learning agents, obs_size\\)"):
        policy.act(observations[0])
    with pytest.raises(prefmarl.ConfigError, match="built for observations of 54 floats and 3 actions"):
        policy.act(np.zeros((2, 5, 50), np.float32))
    with pytest.raises(prefmarl.ConfigError, match="alive must be a bool array of shape \\(2, 5\\)"):
        policy.act(observations, np.ones((2, 4), bool))
    with pytest.raises(prefmarl.ConfigError, match="pass num_actions"):
        prefmarl.load_policy("random").act(observations)
    with pytest.raises(prefmarl.ConfigError, match="'usv_pursuit' only"):
        prefmarl.load_policy("heuristic").act(observations, num_actions=3)
    assert prefmarl.load_policy("random").act(observations, num_actions=3, seed=1).max() < 3
