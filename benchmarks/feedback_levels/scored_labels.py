"""What the error scripts share: the command line (label records, the output of
`prefmarl score-reward --json --rewards`, --all) and the walk over the labelled episodes with
their predicted rewards."""
import argparse
import json


def parse_args(doc, criterion):
    parser = argparse.ArgumentParser(description=doc.splitlines()[0])
    parser.add_argument("labels", help=f"{criterion} label records (JSON Lines)")
    parser.add_argument("scores", help="output of score-reward --json --rewards")
    parser.add_argument("--all", action="store_true", help="every episode, not only the held-out ones")
    return parser.parse_args()


def scored_records(args):
    """Yields (label record, its episode's per-agent rewards) for the held-out episodes, or for
    every episode with --all."""
    with open(args.scores) as f:
        rewards = {row["episode"]: row for row in json.load(f)["rewards"]}
    with open(args.labels) as f:
        for line in f:
            record = json.loads(line)
            row = rewards[record["episode"]]
            if args.all or row["heldout"]:
                yield record, row["rewards"]


def agent_pairs(record):
    """The episode's agent-level pairs: (good agent, poor agent) label entries."""
    agents = record["agents"]
    for good in (a for a in agents if a["verdict"] == "good"):
        for poor in (a for a in agents if a["verdict"] == "poor"):
            yield good, poor
