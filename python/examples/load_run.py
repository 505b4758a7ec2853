"""Load a piezogait run and a sweep into pandas, and draw one figure.

    python python/examples/load_run.py RUN_DIR SWEEP_DIR [--png FIGURE.png]

RUN_DIR is what `piezogait run SCENARIO --out RUN_DIR` wrote, SWEEP_DIR what `piezogait sweep
SCENARIO --seeds N --out SWEEP_DIR` wrote. Every CSV is one `pandas.read_csv` (one value per
cell, units in the column names: README, "CSV files"); the figure shows each leg's joint error
per iteration (iterations.csv) beside the sweep's CDF of first_within (sweep.csv). It prints
one line per frame read: `<file> <rows> rows`, then the figure's path.
"""

import argparse
import glob
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def load_run(run_dir):
    """Every CSV of a run directory as a DataFrame (by file stem), and summary.json."""
    frames = {
        os.path.splitext(os.path.basename(path))[0]: pd.read_csv(path)
        for path in sorted(glob.glob(os.path.join(run_dir, "*.csv")))
    }
    with open(os.path.join(run_dir, "summary.json")) as f:
        summary = json.load(f)
    return frames, summary


def load_sweep(sweep_dir):
    """sweep.csv (one row per seed and leg) and sweep.json."""
    runs = pd.read_csv(os.path.join(sweep_dir, "sweep.csv"))
    with open(os.path.join(sweep_dir, "sweep.json")) as f:
        report = json.load(f)
    return runs, report


def error_column(iterations):
    """`error_rad` (an angle) or `error_1` (a normalised output)."""
    return next(c for c in iterations.columns if c.startswith("error_"))


def figure(frames, summary, runs, report, png):
    it = frames["iterations"]
    err = error_column(it)
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for (leg, joint), rows in it.groupby(["leg", "joint"]):
        left.semilogy(rows["iteration"], rows[err].abs(), label=f"leg {leg} {joint}", lw=1)
    left.set_xlabel("iteration")
    left.set_ylabel(f"|{err}|")
    left.set_title(f"{summary.get('scenario', 'run')}: controller error")
    if it.groupby(["leg", "joint"]).ngroups <= 12:
        left.legend(fontsize=7)
    reached = runs["first_within"].dropna().sort_values()
    share = [0.0] + [(i + 1) / len(runs) for i in range(len(reached))]
    right.step([0] + list(reached), share, where="post")
    right.set_ylim(0, 1)
    right.set_xlabel("first iteration within tolerance")
    right.set_ylabel("share of seeds and legs")
    unit = report.get("output_unit", "")  # rad or 1; absent before issue 17's second pass
    right.set_title(
        f"sweep of {report['scenario']}: {len(runs)} runs, tol {report['tolerance']} {unit}"
    )
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    plt.close(fig)


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("sweep_dir")
    ap.add_argument("--png", default="load_run.png", help="figure path (default load_run.png)")
    a = ap.parse_args(argv)
    frames, summary = load_run(a.run_dir)
    runs, report = load_sweep(a.sweep_dir)
    for name, df in frames.items():
        print(f"{name}.csv {len(df)} rows")
    print(f"sweep.csv {len(runs)} rows")
    figure(frames, summary, runs, report, a.png)
    print(a.png)


if __name__ == "__main__":
    main(sys.argv[1:])
