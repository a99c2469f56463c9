"""One CSV row per fine-tuning run of run.sh's OUT folder (ft/ and ftpaper/), then the base policy's
rows, with the held-out accuracy of the reward model each run used. Usage: table.py OUT > finetune.csv"""
import csv
import json
import pathlib
import sys

CRITERIA = ("in_circle", "crossing", "assignment")


def satisfaction(evaluation, criterion):
    return next(c["satisfaction"] for c in evaluation["criteria"] if c["evaluator"] == criterion)


def evaluation_columns(evaluations):
    """Success greedy and sampled, then every criterion's satisfaction greedy, then sampled, in %."""
    by_actions = {e["actions"]: e for e in evaluations}
    greedy, sampled = by_actions["greedy"], by_actions["sampled"]
    out = [f"{100 * greedy['success_rate']:.1f}", f"{100 * sampled['success_rate']:.1f}"]
    out += [f"{100 * satisfaction(greedy, c):.1f}" for c in CRITERIA]
    out += [f"{100 * satisfaction(sampled, c):.1f}" for c in CRITERIA]
    return out


def row(budget, run, model, seed, evaluations, accuracy):
    return [budget, run, model, seed, accuracy] + evaluation_columns(evaluations)


def main(folder):
    folder = pathlib.Path(folder)
    writer = csv.writer(sys.stdout, lineterminator="\n")
    writer.writerow(["budget", "run", "model", "seed", "model_heldout_accuracy", "success_greedy", "success_sampled"]
                    + [f"{c}_greedy" for c in CRITERIA] + [f"{c}_sampled" for c in CRITERIA])
    base = {}
    for budget in ("ft", "ftpaper"):
        for run in sorted((folder / budget).glob("*/evaluation.json")):
            name = run.parent.name                      # <criterion>_<model>_s<seed> or continued_s<seed>
            stem, seed = name.rsplit("_s", 1)
            data = json.loads(run.read_text())
            base.setdefault(budget, data["baseline_evaluations"])
            accuracy = ""
            score = folder / (stem + ("_student" if budget == "ftpaper" else "") + ".score.json")
            if score.exists():
                accuracy = f"{100 * json.loads(score.read_text())['unseen']['accuracy']:.2f}"
            model = next((stem[len(c) + 1:] for c in CRITERIA if stem.startswith(c + "_")), "none")
            writer.writerow(row(budget, stem, model, seed, data["evaluations"], accuracy))
    for budget, evaluations in base.items():
        writer.writerow(row(budget, "base", "base policy", "", evaluations, ""))


if __name__ == "__main__":
    main(sys.argv[1])
