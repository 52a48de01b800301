#!/usr/bin/python3
"""Plot a CSV written by `retarget record`: controls and states against simulation time,
with the commanded switching times marked (as the paper's Figs. 5, 6 and 10).

Run with Debian's python3 (python3-matplotlib): /usr/bin/python3 plot_telemetry.py rec.csv --out rec.png
"""
import argparse
import csv
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def number(text):
    return float(text) if text not in ("", None) else math.nan


def load(path, vehicle):
    telemetry, commands, statuses, schedules = [], {}, [], []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            if vehicle is None:
                vehicle = row["vehicle"]
            if row["vehicle"] != vehicle:
                continue
            kind = row["kind"]
            if kind == "telemetry":
                telemetry.append(row)
            elif kind == "segment":
                commands.setdefault(int(row["command_id"] or 0), []).append(row)
            elif kind == "status":
                statuses.append(row)
            elif kind == "schedule":
                schedules.append(row)
    return vehicle, telemetry, commands, statuses, schedules


def commanded_profile(commands):
    """Each command replaces every pending segment from its first start on: the profile the
    plant applied, as a list of (start, end, u1, u2)."""
    profile = []
    for command_id in sorted(commands):
        rows = commands[command_id]
        if rows and rows[0]["detail"] == "hold":
            continue
        segments = [(number(r["sim_time"]), number(r["detail"]), number(r["u1"]), number(r["u2"])) for r in rows]
        if not segments:
            continue
        first = segments[0][0]
        profile = [s for s in profile if s[1] <= first] + segments
    return profile


def switch_times(profile, index):
    times = []
    for previous, current in zip(profile, profile[1:]):
        if current[index] != previous[index] and math.isclose(current[0], previous[1], abs_tol=1e-9):
            times.append(current[0])
    return times


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("csv")
    parser.add_argument("--out", required=True)
    parser.add_argument("--vehicle")
    args = parser.parse_args()
    vehicle, telemetry, commands, statuses, _ = load(args.csv, args.vehicle)
    if not telemetry:
        print(f"plot: no telemetry for {vehicle or 'any vehicle'} in {args.csv}", file=sys.stderr)
        return 1
    t = [number(r["sim_time"]) for r in telemetry]
    x = [[number(r[f"x{i}"]) for r in telemetry] for i in (1, 2, 3, 4)]
    profile = commanded_profile(commands)
    s1, s2 = switch_times(profile, 2), switch_times(profile, 3)

    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    ax = axes[0]
    if profile:
        times, u1, u2 = [], [], []
        for start, end, a, b in profile:
            times += [start, end]
            u1 += [a, a]
            u2 += [b, b]
        ax.plot(times, u1, label="u1 commanded (shoulder)", color="tab:blue")
        ax.plot(times, u2, label="u2 commanded (elbow / link 2)", color="tab:orange", linestyle="--")
    ax.step(t, [number(r["u1"]) for r in telemetry], where="post", color="tab:blue", alpha=0.3, label="u1 applied")
    ax.step(t, [number(r["u2"]) for r in telemetry], where="post", color="tab:orange", alpha=0.3, label="u2 applied")
    ax.set_ylabel("control u = T / T_max")
    ax.set_ylim(-1.25, 1.25)
    ax.legend(loc="upper right", fontsize=8)
    axes[1].plot(t, x[0], label="x1 = theta1 (shoulder)")
    axes[1].plot(t, x[2], label="x3 = theta2 (elbow)")
    axes[1].set_ylabel("angle, rad")
    axes[1].legend(loc="best", fontsize=8)
    axes[2].plot(t, x[1], label="x2 = theta1'")
    axes[2].plot(t, x[3], label="x4 = theta2'")
    axes[2].set_ylabel("rate, rad / time")
    axes[2].set_xlabel("simulation time")
    axes[2].legend(loc="best", fontsize=8)
    for ax in axes:
        for s in s1:
            ax.axvline(s, color="tab:blue", linestyle=":", linewidth=0.8)
        for s in s2:
            ax.axvline(s, color="tab:orange", linestyle=":", linewidth=0.8)
        ax.grid(True, alpha=0.3)
    final = [r for r in statuses if r["detail"].startswith(("completed", "aborted"))]
    title = f"{vehicle}: switches u1 {['%.4f' % s for s in s1]}, u2 {['%.4f' % s for s in s2]}"
    if final:
        title += "\n" + final[-1]["detail"][:110]
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"plot: wrote {args.out} ({len(telemetry)} samples, {len(s1)} u1 and {len(s2)} u2 switches)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
