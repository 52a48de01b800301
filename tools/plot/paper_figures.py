#!/usr/bin/python3
"""Redraw the figures of minimum-time-pointing-two-link.md from `retarget sweep --plot DIR`.

Reads DIR/sweep.csv (t_f and switching times per model and target angle) and the sampled
trajectories DIR/trajectory_C_45.csv, trajectory_C_180.csv, trajectory_D_180.csv and
trajectory_C_57.3.csv, and writes:

  fig3.png   minimum time t_f against Psi for the models in the sweep (paper Fig. 3)
  fig4.png   switching times as a percentage of t_f against Psi, model C (Fig. 4)
  fig9.png   the same for model D (Fig. 9)
  fig5.png   controls and states of model C at Psi = 45 deg (Fig. 5)
  fig6.png   the same at Psi = 180 deg (Fig. 6)
  fig10.png  model D at Psi = 180 deg (Fig. 10)
  fig7.png   switching function H_u1 of model C at Psi = 57.3 deg (Fig. 7)
  fig8.png   H_u1 and its time derivative there (Fig. 8)

H_u1 is drawn in the paper's normalisation, Eq. (16) (the planner's lambda^T g_1 times
det M / T_max). Run with Debian's python3 (python3-matplotlib):

  /usr/bin/python3 paper_figures.py --dir DIR
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

MODEL_STYLE = {"A": ("tab:gray", "Model A (elbow locked)"),
               "B": ("tab:orange", "Model B (shoulder locked)"),
               "C": ("tab:blue", "Model C (joint torques)"),
               "D": ("tab:green", "Model D (direct torque on link 2)")}


def times(text):
    return [float(t) for t in text.split(";") if t != ""]


def load_sweep(path):
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows.append({
                "model": r["model"],
                "psi": float(r["psi_deg"]),
                "status": r["status"],
                "tf": float(r["tf"]),
                "u1": times(r["u1_switch_times"]),
                "u2": times(r["u2_switch_times"]),
            })
    return rows


def load_trajectory(path):
    if not os.path.exists(path):
        return None
    cols = {}
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        for name in reader.fieldnames:
            cols[name] = []
        for r in reader:
            for k, v in r.items():
                cols[k].append(float(v))
    return cols if cols.get("t") else None


def fig3(rows, out):
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for model in "ABCD":
        pts = [(r["psi"], r["tf"]) for r in rows if r["model"] == model and r["status"] == "optimal"]
        if not pts:
            continue
        color, label = MODEL_STYLE[model]
        ax.plot([p[0] for p in pts], [p[1] for p in pts], color=color, label=label)
    ax.set_xlabel("target angle $\\Psi$ (deg)")
    ax.set_ylabel("minimum time $t_f$ (nondimensional)")
    ax.set_title("Fig. 3  Minimum times for four models (R = 100)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def switching_figure(rows, model, out, title):
    sel = [r for r in rows if r["model"] == model and r["status"] == "optimal" and r["tf"] > 0]
    if not sel:
        return False
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    for key, marker, color, name in (("u1", "o", "tab:blue", "$u_1$ (shoulder)"),
                                     ("u2", "x", "tab:red", "$u_2$ (elbow / link 2)")):
        xs, ys = [], []
        for r in sel:
            for t in r[key]:
                xs.append(r["psi"])
                ys.append(100.0 * t / r["tf"])
        ax.scatter(xs, ys, s=9, marker=marker, color=color, label=name + " switches")
    ax.set_xlabel("target angle $\\Psi$ (deg)")
    ax.set_ylabel("switching time (% of $t_f$)")
    ax.set_ylim(0, 100)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def history_figure(traj, out, title):
    if traj is None:
        return False
    t = traj["t"]
    fig, (ax_u, ax_x) = plt.subplots(2, 1, figsize=(6.4, 7.2), sharex=True)
    ax_u.step(t, traj["u1"], where="post", color="tab:blue", label="$u_1$")
    ax_u.step(t, [u * 0.97 for u in traj["u2"]], where="post", color="tab:red",
              label="$u_2$ (drawn at 0.97 to separate)")
    ax_u.set_ylim(-1.3, 1.3)
    ax_u.set_ylabel("control $u_i = T_i / T_{max}$")
    ax_u.grid(True, alpha=0.3)
    ax_u.legend(loc="center right", fontsize=8)
    labels = ["$x_1 = \\theta_1$ (rad)", "$x_2 = \\dot\\theta_1$", "$x_3 = \\theta_2$ (rad)",
              "$x_4 = \\dot\\theta_2$"]
    for i, style in zip(range(4), ["-", "--", "-", "--"]):
        ax_x.plot(t, traj["x%d" % (i + 1)], style, label=labels[i])
    ax_x.set_xlabel("time (nondimensional)")
    ax_x.set_ylabel("state")
    ax_x.grid(True, alpha=0.3)
    ax_x.legend(loc="best", fontsize=8)
    ax_u.set_title(title)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def switch_times_of(traj, key):
    """Times where the control `key` changes sign in the sampled trajectory."""
    t, u = traj["t"], traj[key]
    return [t[i] for i in range(1, len(t)) if u[i] != u[i - 1]]


def fig7(traj, out):
    if traj is None:
        return False
    t, h = traj["t"], traj["paper_H_u1"]
    tf = t[-1]
    fig, (ax, zoom) = plt.subplots(2, 1, figsize=(6.4, 7.2))
    ax.plot(t, h, color="tab:blue")
    ax.axhline(0.0, color="k", lw=0.6)
    for ts in switch_times_of(traj, "u1"):
        ax.axvline(ts, color="tab:red", lw=0.6, ls=":")
    ax.set_ylabel("$H_{u_1}$, Eq. (16)")
    ax.set_title("Fig. 7  Switching function $H_{u_1}$ (model C, $\\Psi$ = 57.3 deg)")
    ax.grid(True, alpha=0.3)
    # Zoom on the stretch between the second and third switches of u1, where H_u1 stays close to 0.
    sw = switch_times_of(traj, "u1")
    if len(sw) >= 3:
        a, b = sw[1], sw[2]
        pad = 0.6 * (b - a)
        idx = [i for i in range(len(t)) if a - pad <= t[i] <= b + pad]
        zoom.plot([t[i] for i in idx], [h[i] for i in idx], color="tab:blue")
        for ts in sw:
            if a - pad <= ts <= b + pad:
                zoom.axvline(ts, color="tab:red", lw=0.6, ls=":")
        zoom.set_title("between the 2nd and 3rd switches of $u_1$ (red: switching times)")
    else:
        idx = [i for i in range(len(t)) if t[i] >= 0.8 * tf]
        zoom.plot([t[i] for i in idx], [h[i] for i in idx], color="tab:blue")
        zoom.set_title("last 20 % of the manoeuvre")
    zoom.axhline(0.0, color="k", lw=0.6)
    zoom.set_xlabel("time (nondimensional)")
    zoom.set_ylabel("$H_{u_1}$")
    zoom.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def fig8(traj, out):
    if traj is None:
        return False
    t = traj["t"]
    fig, ax = plt.subplots(figsize=(6.4, 4.8))
    ax.plot(t, traj["paper_H_u1"], color="tab:blue", label="$H_{u_1}$")
    ax.set_ylabel("$H_{u_1}$", color="tab:blue")
    ax.axhline(0.0, color="k", lw=0.6)
    ax2 = ax.twinx()
    ax2.plot(t, traj["paper_dH_u1"], color="tab:green", label="$\\dot H_{u_1}$")
    ax2.set_ylabel("$\\dot H_{u_1}$ (derived, replaces Eq. (19))", color="tab:green")
    for ts in switch_times_of(traj, "u1"):
        ax.axvline(ts, color="tab:red", lw=0.6, ls=":")
    ax.set_xlabel("time (nondimensional)")
    ax.set_title("Fig. 8  $H_{u_1}$ and its derivative (model C, $\\Psi$ = 57.3 deg)")
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return True


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--dir", required=True, help="directory written by retarget sweep --plot")
    args = parser.parse_args()
    sweep_path = os.path.join(args.dir, "sweep.csv")
    if not os.path.exists(sweep_path):
        print("paper_figures.py: %s not found (run retarget sweep --plot DIR)" % sweep_path,
              file=sys.stderr)
        return 1
    rows = load_sweep(sweep_path)
    written = []
    fig3(rows, os.path.join(args.dir, "fig3.png"))
    written.append("fig3.png")
    if switching_figure(rows, "C", os.path.join(args.dir, "fig4.png"),
                        "Fig. 4  Switching times for model C"):
        written.append("fig4.png")
    if switching_figure(rows, "D", os.path.join(args.dir, "fig9.png"),
                        "Fig. 9  Switching times for model D"):
        written.append("fig9.png")
    cases = [("trajectory_C_45.csv", "fig5.png", "Fig. 5  Solutions for model C ($\\Psi$ = 45 deg)"),
             ("trajectory_C_180.csv", "fig6.png", "Fig. 6  Solutions for model C ($\\Psi$ = 180 deg)"),
             ("trajectory_D_180.csv", "fig10.png",
              "Fig. 10  Trajectories for model D ($\\Psi$ = 180 deg)")]
    for data, png, title in cases:
        if history_figure(load_trajectory(os.path.join(args.dir, data)),
                          os.path.join(args.dir, png), title):
            written.append(png)
    t573 = load_trajectory(os.path.join(args.dir, "trajectory_C_57.3.csv"))
    if fig7(t573, os.path.join(args.dir, "fig7.png")):
        written.append("fig7.png")
    if fig8(t573, os.path.join(args.dir, "fig8.png")):
        written.append("fig8.png")
    print("paper_figures.py: wrote " + ", ".join(written) + " in " + args.dir)
    return 0


if __name__ == "__main__":
    sys.exit(main())
