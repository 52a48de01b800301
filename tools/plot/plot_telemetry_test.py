#!/usr/bin/python3
"""tools.plot_loop: plot_telemetry.py on a recording made for the purpose (issue 13).

A closed loop of one vehicle with two flown re-plans, three re-plan decisions and two
identification updates (plus a status repeating an estimate, one from the plant, and a second
vehicle's rows that must not be drawn). Read back from the figure through --summary-json:
a log-scale pointing-error panel, and the re-plan and identification marks on every panel at
the expected simulation times. The same recording without the columns `retarget record` added
for issue 13 still plots, with re-plan marks and no identification marks.

Run with Debian's python3: /usr/bin/python3 plot_telemetry_test.py; with RETARGET_BIN set, the
closed-loop case also runs through `retarget plot --summary-json`.
"""
import csv
import json
import math
import os
import shutil
import subprocess
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPT = os.path.join(HERE, "plot_telemetry.py")
PYTHON = "/usr/bin/python3"

OLD_COLUMNS = ["kind", "vehicle", "sim_time", "x1", "x2", "x3", "x4", "u1", "u2", "pointing_error_rad",
               "request_id", "command_id", "detail"]
NEW_COLUMNS = ["source", "replan_count", "seen_sim_time", "identified", "id_I1", "id_I2", "id_I3", "id_I4",
               "id_T1", "id_T2", "id_relative_std", "id_windows"]
PANELS = ["control", "angle", "rate", "pointing_error"]
P1 = [1.1, 0.9, 1.08, 0.92, 1.0, 1.11]
P1_REFINED = [1.1001, 0.89995, 1.08, 0.92, 1.0, 1.1101]  # within 0.1 % of P1: no new mark
P2 = [1.1, 0.9, 1.08, 0.92, 1.0, 1.122]  # T2 1 % above P1's: a new mark

# Where the marks must be: re-plan 1's command's first segment starts at 0.95; re-plan 2's
# command has no segment rows, so its "from sim time" 1.3 applies. Identification: new at
# 0.62, refined by under 0.1 % at 0.7 (no mark), changed by 1 % at 1.1, then repeated.
# Decisions: 0.62, 1.1, 1.5.
REPLANS = [0.95, 1.3]
IDENTIFICATIONS = [0.62, 1.1]
DECISIONS = [0.62, 1.1, 1.5]


def status(vehicle, command, detail, source, replans, seen, params=None, request=7):
    row = {"kind": "status", "vehicle": vehicle, "pointing_error_rad": "0.01", "request_id": request,
           "command_id": command, "detail": detail, "source": source, "replan_count": replans,
           "seen_sim_time": seen, "identified": "1" if params else "0"}
    if params:
        row.update(zip(NEW_COLUMNS[4:10], params))
        row.update({"id_relative_std": 0.004, "id_windows": 12})
    return row


def segment(vehicle, command, start, end, u1, u2, request=7):
    return {"kind": "segment", "vehicle": vehicle, "sim_time": start, "u1": u1, "u2": u2, "request_id": request,
            "command_id": command, "detail": end}


def recording():
    rows = []
    for i in range(41):
        t = 0.05 * i
        error = 0.0 if i == 40 else 0.5 * math.exp(-6.0 * t)  # the last one exactly zero: the floor
        for vehicle in ("sc-c", "sc-b"):
            rows.append({"kind": "telemetry", "vehicle": vehicle, "sim_time": t, "x1": 0.1 * t, "x2": 0.1,
                         "x3": -0.2 * t, "x4": -0.2, "u1": 1, "u2": -1, "pointing_error_rad": error,
                         "request_id": 7, "command_id": 1})
    rows += [
        segment("sc-c", 1, 0.3, 0.8, 1, -1),
        segment("sc-c", 1, 0.8, 1.5, -1, 1),
        status("sc-c", 1, "executing: executing plan: t_f = 1.2, 2 segments from sim time 0.3", "executor", 0, 0.25),
        status("sc-c", 1, "executing: re-planning (1/8): identified the vehicle at sim time 0.6", "executor", 1,
               0.62, P1),
        status("sc-c", 1, "command_accepted: command 1 accepted", "plant_sim", 0, 0.63),
        segment("sc-c", 2, 0.95, 1.2, -1, 1),
        segment("sc-c", 2, 1.2, 1.6, 1, -1),
        status("sc-c", 2, "executing: executing re-plan 1: t_f = 0.65 from sim time 0.95", "executor", 1, 0.7,
               P1_REFINED),
        status("sc-c", 2, "executing: re-planning (2/8): drift", "executor", 2, 1.1, P2),
        status("sc-c", 3, "executing: executing re-plan 2: t_f = 0.3 from sim time 1.3", "executor", 2, 1.2, P2),
        status("sc-c", 3, "executing: re-planning (3/8): predicted miss", "executor", 3, 1.5, P2),
        status("sc-c", 3, "executing: kept the plan in flight: re-plan 3 would end at sim time 2.4", "executor", 3,
               1.55, P2),
        status("sc-c", 3, "completed: aligned at rest, pointing error 3e-7 rad", "executor", 3, 1.9, P2),
        # Another vehicle's loop: none of it may be drawn for sc-c.
        segment("sc-b", 5, 0.4, 0.9, 1, 1, request=9),
        status("sc-b", 5, "executing: executing re-plan 1: t_f = 0.5 from sim time 0.4", "executor", 1, 0.4, P1,
               request=9),
    ]
    return rows


def write(path, rows, columns):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


class PlotLoop(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="plot-loop-")
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)

    def plot(self, columns, command=None):
        csv_path = os.path.join(self.dir, "rec.csv")
        write(csv_path, recording(), columns)
        png, summary = os.path.join(self.dir, "rec.png"), os.path.join(self.dir, "summary.json")
        command = command or [PYTHON, SCRIPT]
        run = subprocess.run(command + [csv_path, "--out", png, "--vehicle", "sc-c", "--summary-json", summary],
                             capture_output=True, text=True, timeout=120)
        self.assertEqual(run.returncode, 0, run.stdout + run.stderr)
        self.assertGreater(os.path.getsize(png), 10000)
        with open(summary) as f:
            return {p["name"]: p for p in json.load(f)["panels"]}

    def assertTimes(self, actual, expected, what):
        self.assertEqual(len(actual), len(expected), f"{what}: {actual}, expected {expected}")
        for a, e in zip(actual, expected):
            self.assertAlmostEqual(a, e, places=9, msg=f"{what}: {actual}, expected {expected}")

    def check_closed_loop(self, panels):
        self.assertEqual(list(panels), PANELS)
        pointing = panels["pointing_error"]
        self.assertEqual(pointing["yscale"], "log")
        self.assertIn("1e-12", pointing["ylabel"])  # the floor zeros are drawn at, said on the axis
        for name in PANELS:
            self.assertTimes(panels[name]["replan_marks"], REPLANS, f"{name} panel, re-plan marks")
            self.assertTimes(panels[name]["identification_marks"], IDENTIFICATIONS, f"{name} panel, identification")
        self.assertTimes(pointing["replan_request_marks"], DECISIONS, "re-plan decisions")
        legend = " | ".join(pointing["legend"])
        for entry in ("pointing error", "re-plan took effect", "identified vehicle", "re-plan decided"):
            self.assertIn(entry, legend)

    def test_closed_loop_marks_and_pointing_panel(self):
        self.check_closed_loop(self.plot(OLD_COLUMNS + NEW_COLUMNS))

    def test_older_csv_plots_with_replans_and_no_identification(self):
        panels = self.plot(OLD_COLUMNS)
        self.assertEqual(list(panels), PANELS)
        self.assertEqual(panels["pointing_error"]["yscale"], "log")
        for name in PANELS:
            self.assertTimes(panels[name]["replan_marks"], REPLANS, f"{name} panel, re-plan marks")
            self.assertEqual(panels[name]["identification_marks"], [])
        self.assertEqual(panels["pointing_error"]["replan_request_marks"], [])

    @unittest.skipUnless(os.environ.get("RETARGET_BIN"), "RETARGET_BIN not set")
    def test_through_retarget_plot(self):
        self.check_closed_loop(self.plot(OLD_COLUMNS + NEW_COLUMNS, [os.environ["RETARGET_BIN"], "plot"]))


if __name__ == "__main__":
    unittest.main(verbosity=2)
