"""Episode files, evaluators and label files from Python, against the CLI's."""

import json

import numpy as np
import pytest

import prefmarl


@pytest.fixture(scope="module")
def dataset(cli, tmp_path_factory):
    folder = tmp_path_factory.mktemp("episodes")
    episodes, labels = folder / "episodes.h5", folder / "crossing.jsonl"
    cli("rollout", "--policy", "heuristic", "--episodes", 12, "--seed", 4, "--num-envs", 6, "--out", episodes)
    cli("label", "--episodes", episodes, "--evaluator", "crossing", "--out", labels)
    return str(episodes), str(labels)


def test_episode_arrays_have_the_documented_shapes(dataset):
    file = prefmarl.EpisodeFile(dataset[0])
    assert len(file) == 12 and list(file.lengths) == [file[k].length for k in range(12)]
    episode = file[0]
    t, p, a = episode.length, episode.num_learning, episode.num_agents
    assert episode.x.shape == (t + 1, a) and episode.x.dtype == np.float32
    assert episode.alive.shape == (t + 1, a) and episode.alive.dtype == np.bool_
    assert episode.life.dtype == np.int32
    assert episode.observation.shape == (t, p, episode.obs_size)
    assert episode.action.shape == (t, p) and episode.action.dtype == np.int8
    assert episode.reward.shape == (t, p)
    assert episode.combat.shape == (t, p, a - p)
    assert episode.outcome in ("win", "loss", "timeout") and episode.environment == "usv_pursuit"
    assert episode.dataset == file.fingerprint
    assert file[-1].id == file[11].id
    with pytest.raises(prefmarl.ConfigError, match="12"):
        file[12]


def test_written_episodes_are_the_same_dataset(dataset, tmp_path):
    episodes = prefmarl.read_episodes(dataset[0])
    copy = tmp_path / "copy.h5"
    prefmarl.write_episodes(str(copy), episodes)
    assert prefmarl.EpisodeFile(str(copy)).fingerprint == prefmarl.EpisodeFile(dataset[0]).fingerprint
    with pytest.raises(prefmarl.ConfigError, match="no episodes to write"):
        prefmarl.write_episodes(str(tmp_path / "none.h5"), [])


def test_evaluator_verdicts_equal_the_clis_labels(dataset):
    evaluator = prefmarl.make_evaluator("crossing")
    assert evaluator.name == "crossing"
    ours = [evaluator.label(episode) for episode in prefmarl.read_episodes(dataset[0])]
    with open(dataset[1]) as f:
        theirs = [json.loads(line) for line in f if line.strip()]
    assert ours == theirs
    assert prefmarl.read_labels(dataset[1]) == theirs


def test_label_files_round_trip_and_bad_records_are_refused(dataset, tmp_path):
    records = prefmarl.read_labels(dataset[1])
    out = tmp_path / "copy.jsonl"
    prefmarl.write_labels(str(out), records)
    assert prefmarl.read_labels(str(out)) == records
    bad = [dict(records[0], agents=[dict(records[0]["agents"][0], verdict="fine")] + records[0]["agents"][1:])]
    with pytest.raises(prefmarl.ConfigError, match="write_labels: record 0.*verdict 'fine'"):
        prefmarl.write_labels(str(tmp_path / "bad.jsonl"), bad)
    assert not (tmp_path / "bad.jsonl").exists()


def test_render_episode_draws_the_evaluators_regions(dataset):
    episode = prefmarl.EpisodeFile(dataset[0])[0]
    plain = prefmarl.render_episode(episode)
    judged = prefmarl.render_episode(episode, evaluators=["in_circle"], animate=True)
    assert plain.startswith("<svg") and judged.startswith("<svg")
    assert len(judged) > len(plain) and "animate" in judged


def test_evaluator_parameters_are_validated():
    assert prefmarl.make_evaluator("in_circle").params
    with pytest.raises(ValueError, match="unknown parameter 'circle_radiuss'"):
        prefmarl.make_evaluator("in_circle", {"circle_radiuss": 3})


@pytest.fixture(scope="module")
def in_circle_labels(cli, tmp_path_factory):
    folder = tmp_path_factory.mktemp("in_circle")
    episodes, labels = folder / "episodes.h5", folder / "in_circle.jsonl"
    cli("rollout", "--policy", "random", "--episodes", 30, "--seed", 2, "--num-envs", 10, "--out", episodes)
    summary = json.loads(cli("label", "--episodes", episodes, "--evaluator", "in_circle", "--out", labels, "--json"))
    return prefmarl.read_labels(str(labels)), summary["criteria"][0]["clean"]


def test_satisfaction_and_pairs_equal_the_clis(in_circle_labels):
    records, clean = in_circle_labels
    assert prefmarl.satisfaction(records) == clean
    agent_pairs = prefmarl.preference_pairs(records)
    assert len(agent_pairs) == clean["agent_pairs"] > 0
    for pair in agent_pairs:
        assert pair["level"] == "agent" and pair["better_episode"] == pair["worse_episode"]
        verdicts = next(r for r in records if r["episode"] == pair["better_episode"])["agents"]
        assert verdicts[pair["better_agent"]]["verdict"] == "good" and verdicts[pair["worse_agent"]]["verdict"] == "poor"
    team_pairs = prefmarl.preference_pairs(records, level="team", seed=4)
    assert len(team_pairs) == len(agent_pairs)
    assert team_pairs == prefmarl.preference_pairs(records, level="team", seed=4)
    share = {r["episode"]: r["team_share"] for r in records}
    assert all(share[p["better_episode"]] > share[p["worse_episode"]] for p in team_pairs)
    with pytest.raises(ValueError, match="agent, team|feedback level"):
        prefmarl.preference_pairs(records, level="crowd")


def test_team_level_records_round_trip(in_circle_labels, tmp_path):
    records, _ = in_circle_labels
    team = [{"schema": 1, "criterion": "in_circle", "source": "human:ana", "better": 4, "worse": 5}]
    out = tmp_path / "team.jsonl"
    prefmarl.write_labels(str(out), team)
    assert prefmarl.read_labels(str(out)) == team
    with pytest.raises(prefmarl.ConfigError, match="mix agent-level and team-level"):
        prefmarl.write_labels(str(tmp_path / "mixed.jsonl"), records[:1] + team)
    with pytest.raises(prefmarl.ConfigError, match="write_labels: record 0"):
        prefmarl.write_labels(str(tmp_path / "same.jsonl"), [dict(team[0], worse=4)])
