"""The PettingZoo-style parallel adapter, rule by rule as PettingZoo's parallel_api_test checks
them, and its spaces."""

import warnings

import numpy as np
import pytest

import prefmarl
from prefmarl import spaces

PARAMS = {"max_steps": 60}


@pytest.fixture
def env():
    env = prefmarl.parallel_env("usv_pursuit", params=PARAMS)
    yield env
    env.close()


def sampled_actions(env):
    return {agent: env.action_space(agent).sample() for agent in env.agents}


def play(env, seed, steps=1000):
    """Plays one episode with seeded sampled actions, checking every rule after every step."""
    observations, infos = env.reset(seed=seed)
    for agent in env.possible_agents:
        env.action_space(agent).seed(seed)
    live = set(env.agents)
    assert set(observations) == live and set(infos) == live
    finished, trajectory = set(), []
    for _ in range(steps):
        actions = sampled_actions(env)
        returned = env.step(actions)
        observations, rewards, terminations, truncations, infos = returned
        for d in returned:
            assert isinstance(d, dict)
            # Every live agent, and only those, is given each of the five.
            assert set(d) == live
        for agent in live:
            assert env.observation_space(agent).contains(observations[agent])
            assert isinstance(rewards[agent], float)
            assert isinstance(terminations[agent], bool) and isinstance(truncations[agent], bool)
            assert isinstance(infos[agent], dict)
        assert set(env.agents) <= set(env.possible_agents)
        for agent in env.agents:
            assert agent not in finished, "an agent cannot be revived once done"
        for agent in live:
            if terminations[agent] or truncations[agent]:
                finished.add(agent)
        live -= finished
        assert set(env.agents) == live
        assert env.num_agents == len(env.agents)
        trajectory.append((actions, observations, rewards))
        if not live:
            break
    assert not env.agents
    return trajectory, infos


def test_agents_and_spaces(env):
    assert env.possible_agents == [f"pursuer_{i}" for i in range(env.max_num_agents)]
    assert len(set(env.possible_agents)) == len(env.possible_agents) > 0
    observations, infos = env.reset(seed=1)
    assert env.agents == env.possible_agents and env.num_agents == env.max_num_agents
    for agent in env.possible_agents:
        # The same space object on every call, as the API test requires.
        assert env.observation_space(agent) is env.observation_space(agent)
        assert env.action_space(agent) is env.action_space(agent)
        assert env.observation_space(agent) is env.observation_spaces[agent]
        space = env.observation_space(agent)
        assert observations[agent].shape == space.shape and observations[agent].dtype == space.dtype
        assert space.contains(observations[agent])
        assert env.action_space(agent).n == env.env.num_actions
        assert infos[agent] == {}
    assert env.unwrapped is env


def test_an_episode_follows_every_rule_and_ends_with_no_agents(env):
    trajectory, infos = play(env, seed=3)
    assert 0 < len(trajectory) <= PARAMS["max_steps"]
    assert all(info["outcome"] in ("win", "loss", "timeout") for info in infos.values())
    with pytest.raises(prefmarl.Error, match="the episode is over"):
        env.step({})
    play(env, seed=4)  # reset after the end starts a playable episode


def test_agents_that_die_leave_agents_while_the_others_play_on():
    # A tiny life: pursuers die one by one while the game goes on.
    env = prefmarl.parallel_env("usv_pursuit", params={"max_steps": 200, "pursuer_life": 1})
    for seed in range(30):
        trajectory, _ = play(env, seed=seed)
        counts = [len(observations) for _, observations, _ in trajectory]
        if len(set(counts)) > 1:
            assert counts == sorted(counts, reverse=True)
            return
    pytest.fail("no episode of 30 had an agent leave before the end")


def test_same_seed_same_episode_other_seed_another():
    first, second = prefmarl.parallel_env(params=PARAMS), prefmarl.parallel_env(params=PARAMS)
    a, _ = play(first, seed=7)
    b, _ = play(second, seed=7)
    c, _ = play(second, seed=8)
    assert len(a) == len(b)
    for (actions_a, obs_a, rew_a), (actions_b, obs_b, rew_b) in zip(a, b):
        assert actions_a == actions_b and rew_a == rew_b
        assert all(np.array_equal(obs_a[k], obs_b[k]) for k in obs_a)
    assert len(a) != len(c) or any(
        not np.array_equal(x[1][k], y[1][k]) for x, y in zip(a, c) for k in x[1] if k in y[1]
    )


def test_reset_without_a_seed_plays_the_clis_next_episodes(cli, tmp_path):
    out = tmp_path / "cli.h5"
    cli("rollout", "--policy", "random", "--episodes", 2, "--seed", 5, "--num-envs", 1, "--set", "max_steps=60",
        "--out", out)
    env = prefmarl.parallel_env(params=PARAMS)
    for k, episode in enumerate(prefmarl.read_episodes(str(out))):
        observations, _ = env.reset(seed=5) if k == 0 else env.reset()
        for t in range(episode.length):
            assert env.agents == [a for i, a in enumerate(env.possible_agents) if episode.action[t][i] >= 0]
            for agent in env.agents:
                np.testing.assert_array_equal(observations[agent], episode.observation[t][env._index[agent]])
            actions = {agent: int(episode.action[t][env._index[agent]]) for agent in env.agents}
            observations, rewards, _, _, _ = env.step(actions)
            for agent, reward in rewards.items():
                assert reward == episode.reward[t][env._index[agent]]
        assert not env.agents


def test_returned_observations_are_not_overwritten_by_the_next_step(env):
    observations, _ = env.reset(seed=2)
    kept = {k: v.copy() for k, v in observations.items()}
    env.step(sampled_actions(env))
    assert all(np.array_equal(observations[k], kept[k]) for k in kept)


def test_state_is_in_the_state_space(env):
    env.reset(seed=1)
    state = env.state()
    assert env.state_space.contains(state)
    assert state.shape == (env.env.num_agents * 6,)
    play(env, seed=1)
    assert env.state_space.contains(env.state())


def test_render_gives_svg_with_svg_mode_and_none_without():
    env = prefmarl.parallel_env(params=PARAMS, render_mode="svg")
    env.reset(seed=1)
    svg = env.render()
    assert svg.startswith("<svg") and "</svg>" in svg
    play(env, seed=1)
    # After the end the game has started its next episode; the picture is of the state it ended in.
    assert env.render() == env.env.render(final=True) != env.env.render()
    plain = prefmarl.parallel_env(params=PARAMS)
    plain.reset(seed=1)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert plain.render() is None
    assert any("render_mode" in str(w.message) for w in caught)
    with pytest.raises(prefmarl.ConfigError, match="render_mode 'human' is not one of"):
        prefmarl.parallel_env(render_mode="human")


def test_bad_actions_raise_and_leave_the_episode_playable(env):
    env.reset(seed=1)
    actions = sampled_actions(env)
    with pytest.raises(prefmarl.ConfigError, match="no action for pursuer_0"):
        env.step({k: v for k, v in actions.items() if k != "pursuer_0"})
    with pytest.raises(prefmarl.ConfigError, match="unknown agent 'evader_0'"):
        env.step(dict(actions, evader_0=0))
    with pytest.raises(prefmarl.ConfigError, match="the action of pursuer_1 is 1.5, not an integer"):
        env.step(dict(actions, pursuer_1=1.5))
    with pytest.raises(ValueError, match="action 99 of game 0, agent 2 is outside"):
        env.step(dict(actions, pursuer_2=99))
    assert env.agents == env.possible_agents
    env.step(actions)


def test_close_then_reset(env):
    env.reset(seed=1)
    env.close()
    env.reset(seed=1)
    env.step(sampled_actions(env))


@pytest.mark.parametrize("make", [spaces.box, spaces.Box])
def test_box_space(make):
    box = make(-1.0, 2.0, (3,), np.float32)
    assert box.shape == (3,) and box.dtype == np.float32
    assert np.all(box.low == -1) and np.all(box.high == 2)
    box.seed(4)
    first = [box.sample() for _ in range(5)]
    box.seed(4)
    assert all(np.array_equal(a, b) for a, b in zip(first, [box.sample() for _ in range(5)]))
    assert all(box.contains(s) for s in first)
    assert not box.contains(np.zeros(4, np.float32))
    assert not box.contains(np.full(3, 3.0, np.float32))
    assert not box.contains(np.zeros(3, np.float64))
    unbounded = spaces.Box(-np.inf, np.inf, (2,), np.float32)
    assert unbounded.contains(unbounded.sample())


@pytest.mark.parametrize("make", [spaces.discrete, spaces.Discrete])
def test_discrete_space(make):
    discrete = make(3)
    assert discrete.n == 3 and discrete.shape == ()
    discrete.seed(1)
    samples = [discrete.sample() for _ in range(50)]
    assert set(int(s) for s in samples) == {0, 1, 2}
    assert all(discrete.contains(s) for s in samples)
    assert discrete.contains(2) and not discrete.contains(3) and not discrete.contains(-1)
    assert not discrete.contains(1.0)
