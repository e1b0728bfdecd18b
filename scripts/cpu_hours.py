#!/usr/bin/env python3
"""CPU hours a sweep's runs took to train, from their run folders (docs/findings.md cites it per table).

    python3 scripts/cpu_hours.py SWEEP [SWEEP ...] [--db results/motionlab.sqlite] [--runs results/runs]

For each done run of the sweep: the seconds of every epoch in train.jsonl that this run trained (epochs
copied from another run's PreSegNet, `reused_from`, are not counted; a resumed run's epochs are each counted
once), times the run's thread count (config.json full.runtime.threads). Evaluation is not in train.jsonl and
is not counted. A run whose folder is missing is named and left out. Standard library only.
"""
import argparse
import json
import os
import sqlite3
import sys


def run_cpu_seconds(folder):
    threads = 1
    try:
        with open(os.path.join(folder, "config.json")) as f:
            threads = int(json.load(f).get("full", {}).get("runtime", {}).get("threads", 1)) or 1
    except (OSError, ValueError):
        pass
    epochs = {}
    with open(os.path.join(folder, "train.jsonl")) as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            e = json.loads(line)
            if e.get("reused_from"):
                continue
            epochs[(e.get("stage", ""), e.get("epoch", 0))] = float(e.get("seconds", 0.0))  # a resumed epoch: the last
    return sum(epochs.values()) * threads


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("sweeps", nargs="+")
    ap.add_argument("--db", default="results/motionlab.sqlite")
    ap.add_argument("--runs", default="results/runs")
    a = ap.parse_args()
    if not os.path.exists(a.db):
        sys.exit(f"error: {a.db}: no results database")
    db = sqlite3.connect(f"file:{a.db}?mode=ro", uri=True)
    total = 0.0
    for sweep in a.sweeps:
        ids = [r[0] for r in db.execute(
            "SELECT w.run_id FROM sweep_runs w JOIN runs r ON r.run_id = w.run_id WHERE w.sweep = ? AND r.state = 'done'", (sweep,))]
        if not ids and not db.execute("SELECT 1 FROM sweeps WHERE name = ?", (sweep,)).fetchone():
            sys.exit(f"error: {a.db}: no sweep named {sweep}")
        seconds, missing = 0.0, []
        for i in ids:
            folder = os.path.join(a.runs, i)
            try:
                seconds += run_cpu_seconds(folder)
            except OSError:
                missing.append(i[:12])
        total += seconds
        line = f"{sweep}: {seconds / 3600:.2f} CPU h training over {len(ids) - len(missing)} done runs"
        if missing:
            line += f" ({len(missing)} without a folder: {', '.join(missing)})"
        print(line)
    if len(a.sweeps) > 1:
        print(f"total: {total / 3600:.2f} CPU h (runs shared by two sweeps count in each)")


if __name__ == "__main__":
    main()
