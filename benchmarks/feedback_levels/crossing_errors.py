#!/usr/bin/env python3
"""Which Crossing pairs does a reward model get wrong?

Groups the agent-level pairs (good over poor, same episode) by the crossing that made the poor
pursuer poor: how many steps apart the two boats' segments were (|t - s| of the label's evidence),
or "several / crash" when it crossed more than once or crashed. Reads the labels and the rewards
of `prefmarl score-reward --json --rewards`:

    prefmarl score-reward --model RUN/reward_model.h5 --episodes EP.h5 --labels crossing.jsonl \\
        --json --rewards > scores.json
    python3 benchmarks/feedback_levels/crossing_errors.py crossing.jsonl scores.json [--all]

By default only the held-out episodes count; --all takes every episode (the training split too).
"""
import collections

import scored_labels


def group(agent):
    kinds = [e["kind"] for e in agent["evidence"]]
    gaps = [abs(e["step"] - e["other_step"]) for e in agent["evidence"] if e["kind"] == "crossing"]
    if len(gaps) != 1 or len(kinds) != 1:
        return "several / crash"
    gap = gaps[0]
    return "0 steps apart" if gap == 0 else "1-3 steps apart" if gap <= 3 else "4-7 steps apart" if gap <= 7 else "8-10 steps apart"


def main():
    args = scored_labels.parse_args(__doc__, "Crossing")
    pairs, wrong = collections.Counter(), collections.Counter()
    for record, rewards in scored_labels.scored_records(args):
        for good, poor in scored_labels.agent_pairs(record):
            key = group(poor)
            pairs[key] += 1
            wrong[key] += not rewards[good["agent"]] > rewards[poor["agent"]]
    total, total_wrong = sum(pairs.values()), sum(wrong.values())
    print(f"{total} pairs, {total_wrong} wrong ({100 * total_wrong / max(1, total):.2f} %)")
    print(f"{'poor pursuer':20s} {'pairs':>7s} {'wrong':>6s} {'wrong %':>8s} {'of errors %':>12s}")
    for key in sorted(pairs):
        print(f"{key:20s} {pairs[key]:7d} {wrong[key]:6d} {100 * wrong[key] / pairs[key]:8.2f} "
              f"{100 * wrong[key] / max(1, total_wrong):12.1f}")


if __name__ == "__main__":
    main()
