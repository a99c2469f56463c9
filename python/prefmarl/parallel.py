"""A PettingZoo-style parallel environment over one game of a batched prefmarl environment.

Agents are the learning agents, named by the environment's word for them and their index
("pursuer_0", "pursuer_1", ... in usv_pursuit); the other agents (its evaders) are part of the game. An agent whose final transition was the last step (it died, or
the episode ended) is in that step's returned dicts with terminations or truncations set, and is
no longer in ``agents`` afterwards; when ``agents`` is empty the episode is over and reset()
starts the next one.
"""

import operator
import warnings

import numpy as np

from . import _prefmarl, spaces


class ParallelEnv:
    """PettingZoo's ParallelEnv API over ``make_env(name, num_envs=1, ...)``."""

    metadata = {"render_modes": ["svg"], "is_parallelizable": True}

    def __init__(self, name="usv_pursuit", seed=0, params=None, render_mode=None):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise _prefmarl.ConfigError(
                f"render_mode {render_mode!r} is not one of {self.metadata['render_modes']} (or None)"
            )
        self.render_mode = render_mode
        self.env = _prefmarl.make_env(name, num_envs=1, seed=seed, params=params, num_threads=1)
        self.metadata = dict(self.metadata, name=name)
        noun = self.env.learning_agent.replace(" ", "_")
        self.possible_agents = [f"{noun}_{i}" for i in range(self.env.num_learning)]
        self.agents = []
        self._index = {agent: i for i, agent in enumerate(self.possible_agents)}
        self._observation_space = spaces.box(-np.inf, np.inf, (self.env.obs_size,), np.float32)
        self._action_space = spaces.discrete(self.env.num_actions)
        self.observation_spaces = {agent: self._observation_space for agent in self.possible_agents}
        self.action_spaces = {agent: self._action_space for agent in self.possible_agents}
        self.state_space = spaces.box(-np.inf, np.inf, (self.env.num_agents * len(self.env.state_columns),), np.float32)
        self._seed = seed
        self._next_episode = 0
        self._actions = np.zeros((1, self.env.num_learning), np.int32)

    @property
    def unwrapped(self):
        return self

    @property
    def num_agents(self):
        return len(self.agents)

    @property
    def max_num_agents(self):
        return len(self.possible_agents)

    def observation_space(self, agent):
        return self.observation_spaces[agent]

    def action_space(self, agent):
        return self.action_spaces[agent]

    def reset(self, seed=None, options=None):
        """Starts an episode: with `seed`, episode 0 of that seed; without, the next episode of the
        last seed (so reset(seed=s) then reset() ... plays the episodes 0, 1, ... that
        `prefmarl rollout --seed s` plays). Returns (observations, infos)."""
        if seed is not None:
            self._seed = seed
            self._next_episode = 0
        observations = self.env.reset(seed=self._seed, first_episode=self._next_episode)[0].copy()
        self._episode = self._next_episode
        self._next_episode += 1
        alive = self.env.alive[0]
        self.agents = [agent for agent in self.possible_agents if alive[self._index[agent]]]
        return (
            {agent: observations[self._index[agent]] for agent in self.agents},
            {agent: {} for agent in self.agents},
        )

    def step(self, actions):
        """Applies one action per agent in ``agents``; returns (observations, rewards,
        terminations, truncations, infos), dicts keyed by the agents that acted."""
        if not self.agents:
            raise _prefmarl.Error("the episode is over (no agent is left): call reset()")
        missing = [agent for agent in self.agents if agent not in actions]
        if missing:
            raise _prefmarl.ConfigError(f"no action for {', '.join(missing)}: every agent in agents acts")
        for agent, action in actions.items():
            if agent not in self._index:
                raise _prefmarl.ConfigError(f"unknown agent {agent!r}; the agents are {', '.join(self.possible_agents)}")
            try:
                self._actions[0, self._index[agent]] = operator.index(action)
            except (TypeError, OverflowError):
                raise _prefmarl.ConfigError(f"the action of {agent} is {action!r}, not an integer") from None
        acting = self.agents
        for agent in self.possible_agents:
            if agent not in acting:
                self._actions[0, self._index[agent]] = 0
        env = self.env
        observations, rewards, terminations, truncations, alive = env.step(self._actions)
        episode_over = bool(env.episode_done[0])
        # After the last step of an episode the game has already started its next one: the
        # agents' observations of this step are its final observations.
        seen = (env.final_observations if episode_over else observations)[0].copy()
        rewards, terminations, truncations = rewards[0], terminations[0], truncations[0]
        infos = {}
        if episode_over:
            summary = env.last_episode(0)
            info = {"episode": summary["id"], "outcome": summary["outcome"], "length": summary["length"]}
            infos = {agent: dict(info) for agent in acting}
        index = self._index
        result = (
            {agent: seen[index[agent]] for agent in acting},
            {agent: float(rewards[index[agent]]) for agent in acting},
            {agent: bool(terminations[index[agent]]) for agent in acting},
            {agent: bool(truncations[index[agent]]) for agent in acting},
            infos or {agent: {} for agent in acting},
        )
        if episode_over:
            self.agents = []
        else:
            self.agents = [agent for agent in acting if alive[0, index[agent]]]
        return result

    def state(self):
        """Every agent's x, y, declared state fields and alive (env.state_columns), flattened (state_space)."""
        if self.agents or not self.env.episode_done[0]:
            return self.env.states[0].reshape(-1).copy()
        return self.env.final_states[0].reshape(-1).copy()

    def render(self):
        """The game now (after the episode's end: its final state) as an SVG picture (render_mode
        "svg"); None, with a warning, without a render_mode."""
        if self.render_mode is None:
            warnings.warn("render() was called without a render_mode: create the environment with render_mode='svg'")
            return None
        # After the last step the game has started its next episode: draw the state it ended in.
        return self.env.render(game=0, final=not self.agents and bool(self.env.episode_done[0]))

    def close(self):
        self.agents = []


def parallel_env(name="usv_pursuit", seed=0, params=None, render_mode=None):
    """A ParallelEnv of environment `name` (PettingZoo's constructor convention)."""
    return ParallelEnv(name=name, seed=seed, params=params, render_mode=render_mode)
