#!/usr/bin/env python3
"""Table III of fine-tuning runs: per criterion and delivery, greedy and sampled satisfaction and
success over seeds (mean ± sample std), from each run's evaluation.json.

usage: table.py LABEL=DIR [LABEL=DIR ...] > table3.csv   (DIR holds <criterion>*seed<s>/evaluation.json)
"""
import csv, glob, json, os, re, statistics, sys

rows, base = [], None
for arg in sys.argv[1:]:
    label, folder = arg.split("=", 1)
    for path in sorted(glob.glob(os.path.join(folder, "*seed*", "evaluation.json"))):
        run = os.path.basename(os.path.dirname(path))
        criterion = re.match(r"[a-z_]+", run).group(0)
        seed = int(re.search(r"seed(\d+)", run).group(1))
        data = json.load(open(path))
        values = {}
        for kind, evaluation in zip(("greedy", "sampled"), data["evaluations"]):
            values[f"success_{kind}"] = 100 * evaluation["success_rate"]
            values[f"satisfaction_{kind}"] = next(100 * c["satisfaction"] for c in evaluation["criteria"] if c["evaluator"] == criterion)
        if base is None:
            base = data["baseline_evaluations"]
        rows.append(dict(delivery=label, criterion=criterion, seed=seed, env_steps_per_s=round(data["env_steps"] / data["train_seconds"]),
                         reward_hook_s=round(data["phase_seconds"].get("reward_hook", 0.0), 1),
                         **{k: round(v, 1) for k, v in values.items()}))
writer = csv.DictWriter(sys.stdout, fieldnames=list(rows[0].keys()))
writer.writeheader()
writer.writerows(rows)
# The summary, on stderr: mean ± std over the seeds, and the base policy on the same episodes.
for kind, evaluation in zip(("greedy", "sampled"), base):
    print(f"base {kind}: success {100 * evaluation['success_rate']:.1f} " +
          " ".join(f"{c['evaluator']} {100 * c['satisfaction']:.1f}" for c in evaluation["criteria"]), file=sys.stderr)
for key in sorted({(r["criterion"], r["delivery"]) for r in rows}):
    group = [r for r in rows if (r["criterion"], r["delivery"]) == key]
    def summary(field):
        values = [r[field] for r in group]
        return f"{statistics.mean(values):.1f}" + (f" ± {statistics.stdev(values):.1f}" if len(values) > 1 else "")
    print(f"{key[0]:<11} {key[1]:<9} seeds {len(group)}: satisfaction {summary('satisfaction_greedy')} ({summary('satisfaction_sampled')}), "
          f"success {summary('success_greedy')} ({summary('success_sampled')})", file=sys.stderr)
