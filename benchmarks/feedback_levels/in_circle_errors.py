#!/usr/bin/env python3
"""Which InCircle pairs does a reward model get wrong, and how sharp is its reward at the circle?

Prints every wrong agent-level pair (good over poor, same episode) with the farthest distance from
the centre that each of the two pursuers reached (the label's `max_distance` evidence), then the
predicted reward of the pursuers binned by that distance (10 m bins from 640 to 760 m): mean,
spread, and how many of the bin are poor. Reads the labels and the rewards of
`prefmarl score-reward --json --rewards`:

    prefmarl score-reward --model RUN/reward_model.h5 --episodes EP.h5 --labels in_circle.jsonl \\
        --json --rewards > scores.json
    python3 benchmarks/feedback_levels/in_circle_errors.py in_circle.jsonl scores.json [--all]

By default only the held-out episodes count; --all takes every episode (the training split too).
"""
import statistics

import scored_labels


def farthest(agent):
    for evidence in agent["evidence"]:
        if evidence["kind"] == "max_distance":
            return evidence["value"]
    return None


def main():
    args = scored_labels.parse_args(__doc__, "InCircle")
    pairs, wrong, bins = 0, [], {}
    for record, rewards in scored_labels.scored_records(args):
        for agent in record["agents"]:
            distance = farthest(agent)
            if distance is not None and 640 <= distance < 760:
                bins.setdefault(int((distance - 640) // 10), []).append(
                    (rewards[agent["agent"]], agent["verdict"] == "poor"))
        for good, poor in scored_labels.agent_pairs(record):
            pairs += 1
            r_good, r_poor = rewards[good["agent"]], rewards[poor["agent"]]
            if not r_good > r_poor:
                wrong.append((record["episode"], good["agent"], farthest(good), r_good,
                              poor["agent"], farthest(poor), r_poor))
    print(f"{pairs} pairs, {len(wrong)} wrong ({100 * len(wrong) / max(1, pairs):.2f} %)")
    print(f"{'episode':>8s} {'good':>5s} {'farthest m':>10s} {'reward':>7s} {'poor':>5s} {'farthest m':>10s} {'reward':>7s}")
    for episode, g, dg, rg, p, dp, rp in wrong:
        fmt = lambda d: f"{d:10.1f}" if d is not None else f"{'-':>10s}"
        print(f"{episode:8d} {g:5d} {fmt(dg)} {rg:7.2f} {p:5d} {fmt(dp)} {rp:7.2f}")
    print(f"\n{'farthest m':>10s} {'pursuers':>8s} {'poor':>5s} {'mean R':>7s} {'sd':>5s}")
    for b in sorted(bins):
        values = [r for r, _ in bins[b]]
        print(f"{640 + 10 * b:4d}-{650 + 10 * b:<5d} {len(values):8d} {sum(p for _, p in bins[b]):5d} "
              f"{statistics.mean(values):7.2f} {statistics.pstdev(values):5.2f}")


if __name__ == "__main__":
    main()
