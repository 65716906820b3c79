#!/usr/bin/python3
"""Plots for `aofield report`: error against bake time and against apply time, each point a
swept configuration, the Pareto front (no other point both faster and more accurate) marked.
Usage: plot_report.py REPORT_DIR   (reads REPORT_DIR/results.csv, writes two PNGs there)."""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def pareto(points):
    """Indices of points not dominated in (time, error): sorted by time, keep strict error drops."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plot(rows, time_key, label, path):
    fig, ax = plt.subplots(figsize=(7, 4.5), dpi=110)
    groups = {}
    for r in rows:
        key = "%s %s %s" % (r["engine"], r["model"], r["format"])
        groups.setdefault(key, []).append(r)
    points = []
    for key, group in sorted(groups.items()):
        xs = [float(r[time_key]) for r in group]
        ys = [float(r["mae"]) for r in group]
        ax.scatter(xs, ys, label=key, s=22)
        points += list(zip(xs, ys))
    front = pareto(points)
    fx = [points[i][0] for i in front]
    fy = [points[i][1] for i in front]
    ax.plot(fx, fy, "k--", lw=1, label="Pareto front")
    ax.scatter(fx, fy, facecolors="none", edgecolors="k", s=70)
    ax.set_xlabel(label)
    ax.set_ylabel("MAE against ray-traced truth")
    ax.set_xscale("log")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main():
    out = sys.argv[1]
    with open(os.path.join(out, "results.csv")) as f:
        rows = [r for r in csv.DictReader(f) if r["section"] == "sweep" and r["mae"] not in ("", "-")]
    if not rows:
        sys.exit("plot_report: no sweep rows with an error in results.csv")
    plot(rows, "bake_s", "bake time (s)", os.path.join(out, "error_vs_bake_time.png"))
    plot(rows, "apply_ms", "apply time (ms)", os.path.join(out, "error_vs_apply_time.png"))


if __name__ == "__main__":
    main()
