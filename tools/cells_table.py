#!/usr/bin/env python3
"""Markdown table of the finished Figure 2.6 cells of a run on record (docs/runs/<folder>).

    tools/cells_table.py docs/runs/ch2-passive-rich [crank|door]

One row per condition: iterations to success by seed (- = failed at the cap, . = not run yet),
successes, and the pre-training's iterations and last MSE. It reads the cells' JSON only (no
statistics: `babble reduce` scores the finished run)."""
import glob
import json
import os
import sys

CONDITIONS = ["none", "active150", "ap1", "ap2", "ap150"]


def main(folder, task="crank"):
    cells = {}
    for path in glob.glob(os.path.join(folder, "fig2.6", "cells", f"{task}__*.json")):
        with open(path) as f:
            record = json.load(f)
        r = record["result"]
        cells[(r["condition"], r["seed"])] = (r, record["seconds"])
    seeds = max([s for _, s in cells] + [-1]) + 1
    print(f"| condition | iterations, seeds 0-{seeds - 1} | success | babbling iterations | babbling MSE |")
    print("| --- | --- | --- | --- | --- |")
    for c in CONDITIONS:
        row, wins, runs, mse, pre = [], 0, 0, [], set()
        for s in range(seeds):
            if (c, s) not in cells:
                row.append(".")
                continue
            r, _ = cells[(c, s)]
            runs += 1
            wins += r["success"]
            row.append(f"{r['iterations']:,}" if r["success"] else "-")
            pre.add(r.get("babbling_iterations", 0))
            if r.get("babbling_mse") is not None:
                mse.append(r["babbling_mse"])
        mse_text = ", ".join(f"{m:.2e}" for m in mse) if mse else "-"
        pre_text = ", ".join(f"{p:,}" for p in sorted(pre)) if pre else "."
        print(f"| {c} | {' '.join(row)} | {wins}/{runs} | {pre_text} | {mse_text} |")


if __name__ == "__main__":
    main(*sys.argv[1:])
