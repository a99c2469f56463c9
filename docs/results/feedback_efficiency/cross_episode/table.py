"""The table of this folder's README from a run.sh output folder: one CSV row per model, its
held-out accuracy and NLL on seed 302's episodes and each member's, from the score-reward
reports and the runs' summary.json.
    /usr/bin/python3 docs/results/feedback_efficiency/cross_episode/table.py OUT > results.csv"""
import csv
import json
import pathlib
import re
import sys

out = pathlib.Path(sys.argv[1])
rows = []
for report in sorted(out.glob("*.score.txt")):
    run = report.name[: -len(".score.txt")]
    if not report.exists() or not (out / run / "summary.json").exists():
        print(f"{run}: not finished, left out", file=sys.stderr)
        continue
    text = report.read_text()
    overall = re.search(r"accuracy on unseen data ([\d.]+) % over (\d+) pairs \(NLL ([\d.]+)\)", text)
    members = re.findall(r"(\d+): ([\d.]+) % \(NLL [\d.]+\)", text.split("per member:")[1]) if "per member:" in text else []
    summary = json.loads((out / run / "summary.json").read_text())
    config = (out / run / "config.yaml").read_text()
    weight = re.search(r"cross_episode_weight: ([\d.]+)", config)
    final = summary.get("final", {})
    rows.append({
        "run": run,
        "criterion": summary.get("criterion"),
        # fit-reward (the whole pool): its labelled episodes, of which 72 % train.
        "queries": final["queries"] if final else sum(summary["episodes"].values()),
        "members": max(1, len(members)),
        "cross_episode_weight": f"{float(weight.group(1)):g}" if weight else "0",
        "accuracy": overall.group(1),
        "pairs": overall.group(2),
        "nll": overall.group(3),
        "member_accuracy": " / ".join(a for _, a in members),
        "fit_seconds": round(final["fit_seconds"] if final else summary["seconds"], 1),
    })
writer = csv.DictWriter(sys.stdout, fieldnames=list(rows[0].keys()), lineterminator="\n")
writer.writeheader()
writer.writerows(rows)
