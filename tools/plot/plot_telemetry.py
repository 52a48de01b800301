#!/usr/bin/python3
"""Plot a CSV written by `retarget record`: controls, states and |pointing error| (log scale)
against simulation time, with the commanded switching times marked (as the paper's Figs. 5,
6 and 10) and how the closed loop converged marked on every panel:

- re-plan (red dashed line): the simulation time a re-plan's command took effect, i.e. the
  start of the first torque segment of the command an executor status "executing re-plan N"
  names (its "from sim time" if the CSV lacks that command's segments). Re-plans that were
  asked for but not flown (a failed solve, a late plan, a refinement kept out) have no line; the
  time the executor decided each re-plan ("re-planning (N/M)") is a red triangle at the top of
  the pointing-error panel, placed at the status's seen_sim_time (the sim time of the newest
  telemetry the recorder had when it took the status: off by up to one telemetry period plus
  the recorder's 20 ms poll), so only in CSVs with that column.
- identification update (green dash-dot line): an executor status whose identified vehicle
  (columns identified, id_I1 ... id_T2) is new, or has a parameter that differs by more than
  IDENTIFICATION_CHANGE (relative) from the one last marked, at its seen_sim_time. (The
  estimate is refined with every telemetry window, so nearly every status carries a slightly
  different one; changes below that do not show at the plot's scale.)
CSVs recorded before those columns existed still plot: they get no triangles and no
identification lines (re-plan lines come from the status and segment rows they have).

|pointing error| values below POINTING_FLOOR rad (zero included) are drawn at the floor so the
log axis can show them; the axis label says so.

--summary-json FILE writes what was drawn, read back from the figure: each panel's name,
y label, scale and legend, and the x positions of its re-plan and identification lines and
re-plan triangles (tools/plot/plot_telemetry_test.py, ctest tools.plot_loop, checks them).

Run with Debian's python3 (python3-matplotlib): /usr/bin/python3 plot_telemetry.py rec.csv --out rec.png
"""
import argparse
import csv
import json
import math
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


POINTING_FLOOR = 1e-12  # rad: |pointing error| below it is drawn at it (log axis)
IDENTIFIED_COLUMNS = ("id_I1", "id_I2", "id_I3", "id_I4", "id_T1", "id_T2")
IDENTIFICATION_CHANGE = 1e-3  # relative: an identified vehicle that changed by less is not marked again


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
        # The one in flight at `first` is cut there (as the plant does).
        profile = [(s[0], min(s[1], first), s[2], s[3]) for s in profile if s[0] < first] + segments
    return profile


def switch_times(profile, index):
    times = []
    for previous, current in zip(profile, profile[1:]):
        if current[index] != previous[index] and math.isclose(current[0], previous[1], abs_tol=1e-9):
            times.append(current[0])
    return times


def replan_marks(statuses, commands):
    """Sim times the flown re-plans took effect, as [(time, label)], in CSV order."""
    marks, seen = [], set()
    for r in statuses:
        if r.get("source") not in (None, "", "executor"):
            continue
        m = re.search(r"executing re-plan (\d+)", r["detail"])
        if not m:
            continue
        command_id = int(r["command_id"] or 0)
        if command_id in seen:
            continue
        seen.add(command_id)
        starts = [number(c["sim_time"]) for c in commands.get(command_id, []) if c["detail"] != "hold"]
        starts = [t for t in starts if not math.isnan(t)]
        if starts:
            t = min(starts)
        else:
            f = re.search(r"from sim time ([-+0-9.eE]+)", r["detail"])
            if not f:
                continue
            t = float(f.group(1))
        marks.append((t, f"re-plan {m.group(1)}"))
    return marks


def replan_requests(statuses):
    """The executor's "re-planning (N/M)" statuses, as [(seen sim time or nan, N)]."""
    requests = []
    for r in statuses:
        if r.get("source") not in (None, "", "executor"):
            continue
        m = re.search(r"re-planning \((\d+)/", r["detail"])
        if m:
            requests.append((number(r.get("seen_sim_time")), int(m.group(1))))
    return requests


def identification_marks(statuses):
    """Seen sim times of the executor statuses whose identified vehicle is new or changed by more
    than IDENTIFICATION_CHANGE since the last marked, as [(time, parameters)]; none when the CSV
    has no identified column."""
    marks, previous = [], None
    for r in statuses:
        if r.get("identified") in (None, "") or r.get("source") != "executor":
            continue
        if r["identified"] != "1":
            previous = None  # a new request starts from the fleet file's vehicle
            continue
        current = tuple(number(r[c]) for c in IDENTIFIED_COLUMNS)
        t = number(r.get("seen_sim_time"))
        if math.isnan(t):
            continue
        if previous is None or any(not math.isclose(a, b, rel_tol=IDENTIFICATION_CHANGE)
                                   for a, b in zip(current, previous)):
            previous = current
            marks.append((t, current))
    return marks


def summary(fig, path):
    panels = []
    for ax in fig.axes:
        if not ax.get_gid():
            continue
        lines = {"replan": [], "identification": [], "replan_request": []}
        for artist in list(ax.get_lines()) + list(ax.collections):
            gid = artist.get_gid()
            if gid in ("replan", "identification"):
                lines[gid].append(float(artist.get_xdata()[0]))
            elif gid == "replan_request":
                lines[gid] += [float(p[0]) for p in artist.get_offsets()]
        panels.append({"name": ax.get_gid(), "ylabel": ax.get_ylabel(), "yscale": ax.get_yscale(),
                       "replan_marks": sorted(lines["replan"]),
                       "identification_marks": sorted(lines["identification"]),
                       "replan_request_marks": sorted(lines["replan_request"]),
                       "legend": [t.get_text() for t in ax.get_legend().get_texts()] if ax.get_legend() else []})
    with open(path, "w") as f:
        json.dump({"panels": panels, "pointing_floor_rad": POINTING_FLOOR}, f, indent=1)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("csv")
    parser.add_argument("--out", required=True)
    parser.add_argument("--vehicle")
    parser.add_argument("--summary-json", help="write the panels and marks drawn to this JSON file")
    args = parser.parse_args()
    vehicle, telemetry, commands, statuses, _ = load(args.csv, args.vehicle)
    if not telemetry:
        print(f"plot: no telemetry for {vehicle or 'any vehicle'} in {args.csv}", file=sys.stderr)
        return 1
    t = [number(r["sim_time"]) for r in telemetry]
    x = [[number(r[f"x{i}"]) for r in telemetry] for i in (1, 2, 3, 4)]
    profile = commanded_profile(commands)
    s1, s2 = switch_times(profile, 2), switch_times(profile, 3)

    replans = replan_marks(statuses, commands)
    requests = replan_requests(statuses)
    identifications = identification_marks(statuses)

    fig, axes = plt.subplots(4, 1, figsize=(9, 11.5), sharex=True,
                             gridspec_kw={"height_ratios": [1, 1, 1, 1.2]})
    for ax, name in zip(axes, ("control", "angle", "rate", "pointing_error")):
        ax.set_gid(name)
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
    axes[2].legend(loc="best", fontsize=8)
    ax = axes[3]
    error = [abs(number(r["pointing_error_rad"])) for r in telemetry]
    ax.plot(t, [max(e, POINTING_FLOOR) if not math.isnan(e) else math.nan for e in error], color="black",
            linewidth=1.0, label="|pointing error| of the telemetry")
    ax.set_yscale("log")
    ax.set_ylabel(f"|pointing error|, rad\n(log; < {POINTING_FLOOR:g} drawn at {POINTING_FLOOR:g})", fontsize=9)
    ax.set_xlabel("simulation time")
    placed = [(when, n) for when, n in requests if not math.isnan(when)]
    if placed:
        ax.scatter([when for when, _ in placed], [0.97] * len(placed), marker="v", color="tab:red", s=30,
                   transform=ax.get_xaxis_transform(), clip_on=False, zorder=5, gid="replan_request",
                   label="re-plan decided (executor's status, as recorded)")
    for ax in axes:
        for s in s1:
            ax.axvline(s, color="tab:blue", linestyle=":", linewidth=0.8)
        for s in s2:
            ax.axvline(s, color="tab:orange", linestyle=":", linewidth=0.8)
        for i, (when, _) in enumerate(replans):
            ax.axvline(when, color="tab:red", linestyle="--", linewidth=1.1, gid="replan",
                       label="re-plan took effect" if i == 0 else None)
        for i, (when, _) in enumerate(identifications):
            ax.axvline(when, color="tab:green", linestyle="-.", linewidth=1.1, gid="identification",
                       label="identified vehicle new or changed" if i == 0 else None)
        ax.grid(True, alpha=0.3)
    axes[3].legend(loc="lower left", fontsize=8)
    final = [r for r in statuses if r["detail"].startswith(("completed", "aborted"))]
    title = f"{vehicle}: switches u1 {['%.4f' % s for s in s1]}, u2 {['%.4f' % s for s in s2]}"
    title += (f"\n{len(replans)} re-plans flown ({len(requests)} decided), "
              f"{len(identifications)} identification updates")
    if final:
        title += "\n" + final[-1]["detail"][:110]
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    if args.summary_json:
        summary(fig, args.summary_json)
    print(f"plot: wrote {args.out} ({len(telemetry)} samples, {len(s1)} u1 and {len(s2)} u2 switches, "
          f"{len(replans)} re-plans, {len(identifications)} identification updates)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
