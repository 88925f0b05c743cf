#!/usr/bin/env python3
"""Markdown table of the finished chapter-2 cells of a run on record (docs/runs/<folder>).

    tools/cells_table.py docs/runs/ch2-passive-rich [crank|door|fig2.8|door-sizes|pd-compare]
    tools/cells_table.py docs/runs/fig2.12-explore-v3 fig2.12-crank   (or fig2.12-door)

crank, door (Figure 2.6): one row per condition: iterations to success by seed (- = failed at
the cap, . = not run yet), successes, and the pre-training's iterations and last MSE.
fig2.8: one row per condition: the seeds run, offline success on the trained 0.30 m crank and
online success on the 0.30, 0.18 and 0.14 m cranks. door-sizes: one row per condition: the
seeds run, offline success on the trained door, and online successes (mean cycles) on the
doors of handle radius 0.55, 0.45 and 0.40 m. pd-compare: one row per method: the seeds
run and successes per disturbance. fig2.12-crank, fig2.12-door (Figure 2.12): one row per
condition: iterations to success by seed, successes, the median over the successful seeds,
the transfer (task error at iteration 0, relative weight change) and the exploratory motions
changed. It reads the cells' JSON only (no statistics: `babble
reduce` scores the finished run)."""
import glob
import json
import os
import statistics
import sys

CONDITIONS = ["none", "active150", "ap1", "ap2", "ap150"]


def records(folder, experiment):
    for path in sorted(glob.glob(os.path.join(folder, experiment, "cells", "*.json"))):
        with open(path) as f:
            yield json.load(f)["result"]


def figure_2_8(folder):
    rows = {}
    for r in records(folder, "fig2.8"):
        rows.setdefault(r["condition"], []).append(r)
    diameters = ["0.30", "0.18", "0.14"]
    print("| condition | seeds | offline (0.30 m) | " + " | ".join(f"online {d} m" for d in diameters) + " |")
    print("| --- | --- | --- | " + " | ".join("---" for _ in diameters) + " |")
    for c in ["none", "active1", "active150", "ap1", "ap150"]:
        rs = sorted(rows.get(c, []), key=lambda r: r["seed"])
        n = len(rs)
        seeds = ",".join(str(r["seed"]) for r in rs)
        offline = sum(r["offline_success"] for r in rs)
        online = [sum(r["online"][d]["success"] for r in rs) for d in diameters]
        print(f"| {c} | {seeds} | {offline}/{n} | " + " | ".join(f"{o}/{n}" for o in online) + " |")


def door_sizes(folder):
    rows = {}
    for r in records(folder, "door-sizes"):
        rows.setdefault(r["condition"], []).append(r)
    radii = ["0.55", "0.45", "0.40"]
    print("| condition | seeds | offline (0.55 m) | " + " | ".join(f"online {d} m" for d in radii) + " |")
    print("| --- | --- | --- | " + " | ".join("---" for _ in radii) + " |")
    for c in CONDITIONS:
        rs = sorted(rows.get(c, []), key=lambda r: r["seed"])
        n = len(rs)
        seeds = ",".join(str(r["seed"]) for r in rs)
        offline = sum(r["offline_success"] for r in rs)
        cols = []
        for d in radii:
            wins = sum(r["online"][d]["success"] for r in rs)
            cycles = sum(r["online"][d]["cycles"] for r in rs) / n if n else float("nan")
            cols.append(f"{wins}/{n} ({cycles:.1f})")
        print(f"| {c} | {seeds} | {offline}/{n} | " + " | ".join(cols) + " |")


def pd_compare(folder):
    rows = {}
    for r in records(folder, "pd-compare"):
        rows.setdefault(r["method"], []).append(r)
    disturbances = ["nominal", "noise5", "friction2", "torque2"]
    print("| method | seeds | " + " | ".join(disturbances) + " |")
    print("| --- | --- | " + " | ".join("---" for _ in disturbances) + " |")
    for m in ["mtrnn", "pd"]:
        rs = sorted(rows.get(m, []), key=lambda r: r["seed"])
        n = len(rs)
        seeds = ",".join(str(r["seed"]) for r in rs)
        wins = [sum(r[d]["success"] for r in rs) for d in disturbances]
        print(f"| {m} | {seeds} | " + " | ".join(f"{w}/{n}" for w in wins) + " |")


FIG2_12_CONDITIONS = ["none", "random", "exploratory", "duplicates", "uniform"]


def figure_2_12(folder, task):
    cells = {}
    for r in records(folder, "fig2.12"):
        if r["task"] == task:
            cells[(r["condition"], r["seed"])] = r
    seeds = max([s for _, s in cells] + [-1]) + 1
    print(f"| condition | iterations, seeds 0-{seeds - 1} | success | median of successes "
          "| task error at 0 (mean) | weight change (mean) | motions changed |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for c in FIG2_12_CONDITIONS:
        rs = [cells[(c, s)] for s in range(seeds) if (c, s) in cells]
        row = [(f"{cells[(c, s)]['iterations']:,}" if cells[(c, s)]["success"] else "-")
               if (c, s) in cells else "." for s in range(seeds)]
        wins = sorted(r["iterations"] for r in rs if r["success"])
        median = f"{statistics.median(wins):,.0f}" if wins else "-"
        err = [r["initial_joint_mse"] for r in rs if r.get("initial_joint_mse") is not None]
        change = [r["weight_change"] for r in rs if r.get("weight_change") is not None]
        moved = sorted({r["exploratory_motions_changed"] for r in rs
                        if r.get("exploratory_motions_changed") is not None})
        mean = lambda v, f: f.format(sum(v) / len(v)) if v else "-"
        print(f"| {c} | {' '.join(row)} | {len(wins)}/{len(rs)} | {median} | "
              f"{mean(err, '{:.4f}')} | {mean(change, '{:.3f}')} | "
              f"{', '.join(map(str, moved)) or '-'} |")


def main(folder, task="crank"):
    if task.startswith("fig2.12-"):
        return figure_2_12(folder, task.removeprefix("fig2.12-"))
    if task == "fig2.8":
        return figure_2_8(folder)
    if task == "door-sizes":
        return door_sizes(folder)
    if task == "pd-compare":
        return pd_compare(folder)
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
