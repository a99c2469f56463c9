"""One CSV row per fine-tuning run of run.sh's OUT folder (ft/ and ftpaper/), then the base policy's
rows, with the model's label smoothing, its accuracy on seed 302's episodes and its good and poor
pursuers' reward spreads. Usage: table.py OUT > finetune.csv"""
import csv
import importlib.util
import json
import pathlib
import re
import sys

# The evaluation columns of docs/results/feedback_efficiency/queries2000/table.py.
_spec = importlib.util.spec_from_file_location(
    "queries2000_table", pathlib.Path(__file__).resolve().parent.parent / "feedback_efficiency/queries2000/table.py")
queries2000 = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(queries2000)
CRITERIA = queries2000.CRITERIA


def model_figures(folder, stem):
    """Accuracy (unseen pairs of seed 302) and spreads of good / poor pursuers of a model's score files."""
    score, stats = folder / (stem + ".score.json"), folder / (stem + ".stats.txt")
    if not score.exists():
        return ["", "", ""]
    accuracy = f"{100 * json.loads(score.read_text())['unseen']['accuracy']:.2f}"
    spread = re.search(r"spread good / poor: ([0-9.]+) / ([0-9.]+)", stats.read_text()) if stats.exists() else None
    return [accuracy] + (list(spread.groups()) if spread else ["", ""])


def row(budget, run, pool, eps, seed, evaluations, figures):
    return [budget, run, pool, eps, seed] + figures + queries2000.evaluation_columns(evaluations)


def main(folder):
    folder = pathlib.Path(folder)
    writer = csv.writer(sys.stdout, lineterminator="\n")
    writer.writerow(["budget", "run", "pool", "label_smoothing", "seed", "model_accuracy_seed302", "spread_good",
                     "spread_poor", "success_greedy", "success_sampled"]
                    + [f"{c}_greedy" for c in CRITERIA] + [f"{c}_sampled" for c in CRITERIA])
    base = {}
    for budget in ("ft", "ftpaper"):
        for run in sorted((folder / budget).glob("*/evaluation.json")):
            stem, seed = run.parent.name.rsplit("_s", 1)   # pool<seed>_ls<eps>_s<seed> or continued_s<seed>
            data = json.loads(run.read_text())
            base.setdefault(budget, data["baseline_evaluations"])
            match = re.fullmatch(r"(pool\d+)_ls([0-9.]+)", stem)
            pool, eps = match.groups() if match else ("", "")
            model = stem + ("_student" if budget == "ftpaper" else "")
            figures = model_figures(folder, model) if match else ["", "", ""]
            writer.writerow(row(budget, stem, pool, eps, seed, data["evaluations"], figures))
    for budget, evaluations in base.items():
        writer.writerow(row(budget, "base", "", "", "", evaluations, ["", "", ""]))


if __name__ == "__main__":
    main(sys.argv[1])
