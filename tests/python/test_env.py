"""The batched environment: shapes and dtypes, views without copies, auto-reset, bad actions,
and the same episodes as the CLI from the same seed."""

import numpy as np
import pytest

import prefmarl

NUM_ENVS = 8


@pytest.fixture
def env():
    env = prefmarl.make_env("usv_pursuit", num_envs=NUM_ENVS, seed=3, params={"max_steps": 40})
    env.reset()
    return env


def random_actions(env, rng):
    return rng.integers(0, env.num_actions, size=(env.num_envs, env.num_learning), dtype=np.int32)


def test_shapes_and_dtypes(env):
    n, p = env.num_envs, env.num_learning
    observations, rewards, terminations, truncations, alive = env.step(np.zeros((n, p), np.int32))
    assert observations.shape == (n, p, env.obs_size) and observations.dtype == np.float32
    assert rewards.shape == (n, p) and rewards.dtype == np.float32
    for mask in (terminations, truncations, alive, env.agent_done):
        assert mask.shape == (n, p) and mask.dtype == np.bool_
    assert env.episode_done.shape == (n,) and env.episode_truncated.shape == (n,)
    assert env.final_observations.shape == (n, p, env.obs_size)
    assert env.states.shape == (n, env.num_agents, 6) and env.states.dtype == np.float32
    assert env.max_steps == 40 and env.params["max_steps"] == 40


def test_arrays_view_the_environments_buffers_across_steps(env):
    rng = np.random.default_rng(0)
    first = env.observations
    pointers = [a.__array_interface__["data"][0] for a in env.step(random_actions(env, rng))]
    for _ in range(60):  # past the time limit, through auto-resets
        arrays = env.step(random_actions(env, rng))
        assert [a.__array_interface__["data"][0] for a in arrays] == pointers
        assert np.shares_memory(arrays[0], first)
        assert not arrays[0].flags.owndata and not arrays[0].flags.writeable
    # A view taken before a step sees that step's values: it is the environment's memory.
    before = env.rewards
    env.step(random_actions(env, rng))
    assert np.array_equal(before, env.rewards)


def test_views_keep_the_environment_alive():
    env = prefmarl.make_env("usv_pursuit", num_envs=2, seed=1)
    observations = env.reset()
    expected = observations.copy()
    del env
    assert np.array_equal(observations, expected)


def test_auto_reset_keeps_the_final_observation_and_splits_the_cause(env):
    rng = np.random.default_rng(1)
    truncated_seen = False
    for _ in range(45):
        _, _, terminations, truncations, _ = env.step(random_actions(env, rng))
        assert not np.any(terminations & truncations)
        for g in np.flatnonzero(env.episode_done):
            # The finished game already plays its next episode from state 0.
            assert env.episode_steps()[g] == 0
            if env.episode_truncated[g]:
                truncated_seen = True
                assert env.last_episode(g)["length"] == 40
                assert np.array_equal(truncations[g], env.agent_done[g])
            assert env.last_episode(g)["outcome"] in ("win", "loss", "timeout")
    assert truncated_seen
    assert np.all(np.isfinite(env.final_observations))


def test_integer_actions_of_another_dtype_are_converted(env):
    other = prefmarl.make_env("usv_pursuit", num_envs=NUM_ENVS, seed=3, params={"max_steps": 40})
    other.reset()
    rng = np.random.default_rng(2)
    for _ in range(5):
        actions = random_actions(env, rng)
        env.step(actions)
        other.step(actions.astype(np.int64))
        assert np.array_equal(env.observations, other.observations)
        # a non-contiguous int32 view too
        wide = np.repeat(actions, 2, axis=1)[:, ::2]
        env.step(wide)
        other.step(actions)
        assert np.array_equal(env.observations, other.observations)


def test_bad_actions_raise_naming_the_problem_and_leave_the_env_usable(env):
    n, p = env.num_envs, env.num_learning
    observations = env.observations.copy()
    with pytest.raises(prefmarl.ConfigError, match=rf"must have shape \({n}, {p}\) \(games, learning agents\), got \({n},\)"):
        env.step(np.zeros(n, np.int32))
    with pytest.raises(ValueError, match=rf"got \({n}, {p + 1}\)"):
        env.step(np.zeros((n, p + 1), np.int32))
    with pytest.raises(ValueError, match="must be an integer array \\(int32\\), got dtype float64"):
        env.step(np.zeros((n, p)))
    bad = np.zeros((n, p), np.int32)
    bad[2, 1] = env.num_actions
    with pytest.raises(ValueError, match=rf"action {env.num_actions} of game 2, agent 1 is outside \[0, {env.num_actions}\)"):
        env.step(bad)
    bad[2, 1] = -5
    with pytest.raises(ValueError, match="action -5 of game 2"):
        env.step(bad.astype(np.int64))
    huge = np.zeros((n, p), np.int64)
    huge[0, 0] = 2**40
    with pytest.raises(ValueError, match="game 0, agent 0 is outside"):
        env.step(huge)
    assert np.array_equal(env.observations, observations)
    env.step(np.zeros((n, p), np.int32))
    assert env.episode_steps()[0] == 1


def test_step_before_reset_is_refused():
    env = prefmarl.make_env("usv_pursuit", num_envs=1)
    with pytest.raises(prefmarl.Error, match="call reset\\(\\) before step\\(\\)"):
        env.step(np.zeros((1, env.num_learning), np.int32))


def test_render_is_svg(env):
    svg = env.render(game=1)
    assert svg.startswith("<svg") and svg.rstrip().endswith("</svg>")
    with pytest.raises(prefmarl.ConfigError, match=f"game {NUM_ENVS} is outside"):
        env.render(game=NUM_ENVS)


def cli_episodes(cli, tmp_path, seed, episodes):
    out = tmp_path / "cli.h5"
    cli("rollout", "--policy", "random", "--episodes", episodes, "--seed", seed, "--num-envs", 1,
        "--set", "max_steps=60", "--out", out)
    return prefmarl.read_episodes(str(out))


def test_replayed_actions_give_the_clis_observations_and_rewards(cli, tmp_path):
    recorded = cli_episodes(cli, tmp_path, seed=5, episodes=2)
    env = prefmarl.make_env("usv_pursuit", num_envs=1, seed=5, params={"max_steps": 60})
    observations = env.reset()
    for episode in recorded:
        assert env.episode_ids()[0] == episode.id
        for t in range(episode.length):
            np.testing.assert_array_equal(observations[0], episode.observation[t])
            np.testing.assert_array_equal(env.alive[0], episode.action[t] >= 0)
            actions = np.maximum(episode.action[t], 0).astype(np.int32)[None, :]
            _, rewards, _, _, _ = env.step(actions)
            np.testing.assert_array_equal(rewards[0], episode.reward[t])
        assert env.episode_done[0]
        assert env.last_episode(0)["outcome"] == episode.outcome


def test_policy_driven_batch_records_the_clis_episodes(cli, tmp_path):
    recorded = {e.id: e for e in cli_episodes(cli, tmp_path, seed=9, episodes=3)}
    # Another batch size than the CLI's: an episode depends only on the seed and its number.
    env = prefmarl.make_env("usv_pursuit", num_envs=4, seed=9, params={"max_steps": 60})
    policy = prefmarl.load_policy("random")
    env.record()
    env.reset()
    ours = {}
    while not all(k in ours for k in recorded):
        env.step(policy.act(env))
        ours.update({e.id: e for e in env.take_episodes()})
    for k, theirs in recorded.items():
        mine = ours[k]
        assert (mine.seed, mine.length, mine.outcome) == (theirs.seed, theirs.length, theirs.outcome)
        for field in ("x", "y", "theta", "v", "life", "alive", "observation", "action", "reward", "combat"):
            np.testing.assert_array_equal(getattr(mine, field), getattr(theirs, field), err_msg=field)
        assert mine.events == theirs.events


def test_other_python_threads_run_while_the_games_step():
    import sys
    import threading
    import time

    env = prefmarl.make_env("usv_pursuit", num_envs=20000, seed=1, num_threads=1)
    env.reset()
    actions = np.ones((env.num_envs, env.num_learning), np.int32)
    counter, stop = [0], threading.Event()

    def spin():
        while not stop.is_set():
            counter[0] += 1
            time.sleep(0)  # gives the GIL up, so the main thread gets it back at once

    # No forced switches: the main thread then holds the GIL from one line to the next, and the
    # spinner can count between them only while step() has let the GIL go.
    interval = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    spinner = threading.Thread(target=spin)
    spinner.start()
    advanced = []
    try:
        # A few steps: on a busy machine the spinner may not be scheduled during one.
        for _ in range(5):
            before = counter[0]
            env.step(actions)
            advanced.append(counter[0] > before)
    finally:
        stop.set()
        spinner.join()
        sys.setswitchinterval(interval)
    assert any(advanced)
