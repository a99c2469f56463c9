"""prefmarl from Python: the batched environment as numpy views, a PettingZoo-style parallel
adapter, episode files, evaluators and labels, policies and reward models (docs/python.md).

The compiled part is the module ``prefmarl._prefmarl``; this package re-exports it and adds the
pure-Python adapters. Plugins are found as the CLI finds them: the folders of
``PREFMARL_PLUGIN_PATH``, then the build tree's and the install prefix's plugin folders.
"""

from ._prefmarl import (
    ConfigError,
    Environment,
    Episode,
    EpisodeFile,
    Error,
    Evaluator,
    FileError,
    MissingFileError,
    PluginError,
    Policy,
    RewardModel,
    __version__,
    describe,
    fit_reward,
    interfaces,
    load_policy,
    load_reward_model,
    make_env,
    make_evaluator,
    plugin_failures,
    plugin_folders,
    plugins,
    preference_pairs,
    read_labels,
    render_episode,
    resolve_params,
    rollout,
    satisfaction,
    set_log_level,
    write_episodes,
    write_labels,
)

from . import spaces
from .parallel import ParallelEnv, parallel_env


def read_episodes(path):
    """Every episode of the episode file ``path``, as a list of Episode records."""
    episodes = EpisodeFile(path)
    return [episodes[i] for i in range(len(episodes))]
