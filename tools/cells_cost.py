#!/usr/bin/env python3
"""Compute time and outcomes of the finished cells of runs on record (docs/runs/<folder>).

    tools/cells_cost.py docs/runs/ch2-passive-rich-f32 docs/runs/ch2-literal-f32
    tools/cells_cost.py --against docs/runs/ch2-passive-rich docs/runs/ch2-passive-rich-f32

Without --against: one row per run folder, experiment and part (crank / door for Figure 2.6):
the cells finished, their seconds summed (each cell's `seconds`: its compute over every leg
it ran in) in core-hours, and the seconds per cell. With --against REF: the cells of the
folder that REF has too, side by side: iterations (- = failed at the cap) and seconds in each
(Figure 2.6 only). It reads the cells' JSON only.
"""
import glob
import json
import os
import sys


def cells(folder):
    """(experiment, cell id, record) of every finished cell of `folder`."""
    for path in sorted(glob.glob(os.path.join(folder, "*", "cells", "*.json"))):
        experiment = os.path.basename(os.path.dirname(os.path.dirname(path)))
        with open(path) as f:
            record = json.load(f)
        yield experiment, record["cell"]["id"], record


def part(experiment, cell):
    return f"{experiment} {cell.split('/')[0]}" if experiment == "fig2.6" else experiment


def costs(folders):
    print("| run | experiment | cells | core-hours | seconds a cell |")
    print("| --- | --- | --- | --- | --- |")
    total = 0.0
    for folder in folders:
        sums = {}
        for experiment, cell, record in cells(folder):
            n, s = sums.get(part(experiment, cell), (0, 0.0))
            sums[part(experiment, cell)] = (n + 1, s + record["seconds"])
        for key, (n, s) in sorted(sums.items()):
            total += s
            print(f"| {os.path.basename(folder)} | {key} | {n} | {s / 3600:.2f} | {s / n:.0f} |")
    print(f"| all | | | {total / 3600:.2f} | |")


def against(ref, folder):
    theirs = {(e, c): r for e, c, r in cells(ref)}
    show = lambda r: str(r["result"]["iterations"]) if r["result"]["success"] else "-"
    print(f"| cell | {os.path.basename(ref)} | s | {os.path.basename(folder)} | s |")
    print("| --- | --- | --- | --- | --- |")
    same = agree = n = 0
    for experiment, cell, record in cells(folder):
        other = theirs.get((experiment, cell))
        if experiment != "fig2.6" or other is None:
            continue
        n += 1
        same += show(other) == show(record)
        agree += other["result"]["success"] == record["result"]["success"]
        print(f"| {cell} | {show(other)} | {other['seconds']:.0f} | {show(record)} | {record['seconds']:.0f} |")
    print(f"\n{agree} of {n} cells succeed in both or fail in both; {same} of {n} the same to the iteration")


def main(args):
    if len(args) == 3 and args[0] == "--against":
        against(args[1], args[2])
    elif args and not args[0].startswith("-"):
        costs(args)
    else:
        sys.exit(__doc__)


if __name__ == "__main__":
    main(sys.argv[1:])
