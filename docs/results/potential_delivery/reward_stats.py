#!/usr/bin/python3
"""Statistics of a reward model's per-pursuer rewards against one criterion's verdicts, the rewards
standardised over the dataset as fine-tuning standardises them: their spread before that, the good and poor pursuers' means
and spreads (sd units), the share of the variance between episodes' means, the correlation with
the verdict over all pursuers and within episodes, and the AUC of good against poor (all episodes,
then the held-out ones). Needs Debian's python3-numpy.

usage: prefmarl score-reward --model M.h5 --episodes E.h5 --labels L.jsonl --rewards --json > scores.json
       /usr/bin/python3 reward_stats.py scores.json L.jsonl
"""
import collections
import json
import sys

import numpy as np

scores_path, labels_path = sys.argv[1], sys.argv[2]
verdicts = {}
for line in open(labels_path):
    record = json.loads(line)
    agents = sorted(record["agents"], key=lambda a: a["agent"])
    verdicts[record["episode"]] = [1 if a["verdict"] == "good" else 0 for a in agents]

rewards, good, episode, heldout = [], [], [], []
for row in json.load(open(scores_path))["rewards"]:
    for agent, reward in enumerate(row["rewards"]):
        rewards.append(reward)
        good.append(verdicts[row["episode"]][agent])
        episode.append(row["episode"])
        heldout.append(row["heldout"])
rewards, good, heldout = np.array(rewards), np.array(good), np.array(heldout)
z = (rewards - rewards.mean()) / rewards.std()

by_episode_z, by_episode_good = collections.defaultdict(list), collections.defaultdict(list)
for value, verdict, e in zip(z, good, episode):
    by_episode_z[e].append(value)
    by_episode_good[e].append(verdict)
episode_mean_z = np.array([np.mean(by_episode_z[e]) for e in episode])
episode_mean_good = np.array([np.mean(by_episode_good[e]) for e in episode])


def auc(values, labels):
    """Probability that a good pursuer's reward is above a poor one's (rank form)."""
    pos, neg = values[labels == 1], values[labels == 0]
    ranks = np.empty(len(values))
    ranks[np.argsort(np.concatenate([pos, neg]))] = np.arange(1, len(values) + 1)
    return (ranks[: len(pos)].sum() - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg))


print(f"raw reward sd: {rewards.std():.2f}")
print(f"mean good / poor (sd units): {z[good == 1].mean():+.2f} / {z[good == 0].mean():+.2f}")
print(f"spread good / poor: {z[good == 1].std():.2f} / {z[good == 0].std():.2f}")
print(f"share of the variance between episodes' means: {episode_mean_z.var() / z.var():.2f}")
print(f"correlation with the verdict, all / within episodes: {np.corrcoef(z, good)[0, 1]:.2f} / "
      f"{np.corrcoef(z - episode_mean_z, good - episode_mean_good)[0, 1]:.2f}")
print(f"AUC good against poor, all / held-out: {auc(z, good):.3f} / {auc(z[heldout], good[heldout]):.3f}")
