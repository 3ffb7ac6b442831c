#!/usr/bin/env python3
"""The closed-loop tables of the docs, regenerated from the flights they describe.

    scripts/closed_loop_tables.py [--check | --write] [--jobs N] [--updraft PATH] [--out DIR]

Flies every `updraft mpc` run the tables of docs/receding_horizon.md and docs/sensitivity.md cite
and `updraft sensitivity` (about 540 flights of 60 s, some 5 minutes on two cores; each flight's
output is kept under DIR, default out/closed-loop-tables, and reused by a rerun with the same
binary), then prints each table in Markdown. Each table of a page sits between
`<!-- generated: NAME -->` and `<!-- end generated -->`:

  --check  compares them with the pages and prints the rows that differ (exit 1 if any);
  --write  replaces them in the pages.

The real-time factors are timings: they are measured one flight at a time, three runs each,
median of `cpu_real_time_factor`, and left out of --check. "Five starts" fly the scenario with
the start's x moved by k x 1e-12 m, k = 0..4 (docs/receding_horizon.md, "Starts moved in the
last bits"); k = 0 is the scenario itself. Uses build/apps/updraft unless --updraft is given.
"""

import argparse
import concurrent.futures
import csv
import hashlib
import json
import os
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STARTS = range(5)
GRAVITY_MPS2 = 9.81  # MODELS.md section 1

# The plants of the estimation tables: (label, short label, --plant setting, told the truth).
PLANTS = [
    ("nominal", "nominal", None, False),
    ("centre 15 m off (x)", "centre 15 m off", "thermal.x_center_m=15", True),
    ("centre 30 m off (x)", "centre 30 m off", "thermal.x_center_m=30", True),
    ("strength x0.5", "strength x0.5", "thermal.strength_mps=1", True),
    ("strength x1.25", "strength x1.25", "thermal.strength_mps=2.5", True),
    ("radius x0.5", "radius x0.5", "thermal.radius_m=15", True),
    ("drifting at 1 m/s (+y)", "drifting at 1 m/s", "thermal.drift_y_mps=1", False),
    ("leaning 0.1 m/m toward -x (`thermal.lean_x=-0.1`)", "leaning 0.1 m/m", "thermal.lean_x=-0.1",
     False),
    ("leaning 0.2 m/m toward -x (`thermal.lean_x=-0.2`)", "leaning 0.2 m/m", "thermal.lean_x=-0.2",
     False),
]

# The filter variants of "What each part contributes": (label, --estimator settings).
FILTERS = [
    ("the defaults (table above)", []),
    ("`measurement=plain` (w = Wz, the gradient's term as noise)", ["measurement=plain"]),
    ("`prior_velocity_sigma_mps=0 velocity_walk_mps_per_sqrt_s=0` (still centre)",
     ["prior_velocity_sigma_mps=0", "velocity_walk_mps_per_sqrt_s=0"]),
    ("`lead_s=0` (the current centre, not predicted)", ["lead_s=0"]),
    ("`initial_likelihood_sigma_mps=0.11` (no annealing)", ["initial_likelihood_sigma_mps=0.11"]),
]
FILTER_PLANTS = ["nominal", "centre 30 m off", "radius x0.5", "drifting at 1 m/s"]


class Flights:
    """Runs `updraft mpc` flights (in parallel, cached by their arguments) and reads them."""

    def __init__(self, updraft, out, jobs):
        self.updraft = updraft
        self.out = out
        self.jobs = jobs
        self.binary_tag = self._binary_tag()
        os.makedirs(os.path.join(out, "starts"), exist_ok=True)

    def _binary_tag(self):
        h = hashlib.sha1()
        with open(self.updraft, "rb") as f:
            h.update(f.read())
        return h.hexdigest()[:12]

    def start_file(self, scenario, k, exact_wind=False, airspeed_min=None):
        """The scenario (M1, M2, M3) from start k; exact_wind: the controller's wind unblended;
        airspeed_min: the [bounds] airspeed bound (m/s) of the sensitivity study."""
        if k == 0 and not exact_wind and airspeed_min is None:
            return scenario
        tag = ("_exact" if exact_wind else "") + ("" if airspeed_min is None else f"_v{airspeed_min:g}")
        path = os.path.join(self.out, "starts", f"{scenario.lower()}{tag}_p{k}.toml")
        text = f'base = "{scenario}"\nid = "{scenario}"\n'
        if exact_wind:
            text += "[receding_horizon]\nmodel_wind_smoothing_m = 0.0\n"
        if airspeed_min is not None:
            text += f"[bounds]\nairspeed_min_mps = {airspeed_min:.1f}\n"
        if k > 0:
            text += f"[receding_horizon.start]\nx_m = -50.00000000000{k}\n"
        with open(path, "w") as f:
            f.write(text)
        return path

    def _dir(self, args):
        key = hashlib.sha1(("\0".join([self.binary_tag] + args)).encode()).hexdigest()[:16]
        return os.path.join(self.out, "runs", key)

    def _run(self, args, cached=True):
        d = self._dir(args)
        summary = os.path.join(d, "summary.json")
        if cached and os.path.exists(summary):
            return
        if os.path.exists(d):
            subprocess.run(["rm", "-rf", d], check=True)
        os.makedirs(os.path.dirname(d), exist_ok=True)
        cmd = [self.updraft, "mpc"] + args + ["--out", d]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0 or not os.path.exists(summary):
            raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")

    def fly(self, runs):
        """Flies every argument list of runs not yet in the cache, `jobs` at a time."""
        todo = [a for a in {tuple(r) for r in runs} if not os.path.exists(
            os.path.join(self._dir(list(a)), "summary.json"))]
        with concurrent.futures.ThreadPoolExecutor(self.jobs) as pool:
            for n, _ in enumerate(pool.map(lambda a: self._run(list(a)), todo), 1):
                if n % 20 == 0 or n == len(todo):
                    print(f"  {n} / {len(todo)} flights", file=sys.stderr)

    def summary(self, args):
        with open(os.path.join(self._dir(args), "summary.json")) as f:
            return json.load(f)

    def energy_gain(self, args):
        """(h + V^2 / (2 g)) at the end less at the start, from trajectory.csv (m)."""
        with open(os.path.join(self._dir(args), "trajectory.csv")) as f:
            rows = list(csv.DictReader(f))
        e = [float(r["h"]) + float(r["V"]) ** 2 / (2.0 * GRAVITY_MPS2) for r in (rows[0], rows[-1])]
        return e[1] - e[0]

    def median_cpu_rtf(self, args, repeats=3):
        """Median cpu_real_time_factor of `repeats` uncached runs, one at a time."""
        values = []
        for _ in range(repeats):
            self._run(args, cached=False)
            values.append(self.summary(args)["cpu_real_time_factor"])
        return statistics.median(values)


def mpc_args(start, duration=60, extra=()):
    return [start, "--duration", str(duration)] + list(extra)


def f2(v):
    return f"{v:.2f}"


def spread(values, fmt=f2):
    """min / median / max."""
    return " / ".join(fmt(v) for v in (min(values), statistics.median(values), max(values)))


def span(values, fmt):
    lo, hi = min(values), max(values)
    return fmt(lo) if fmt(lo) == fmt(hi) else f"{fmt(lo)}-{fmt(hi)}"


def percent(value, reference):
    p = 100.0 * (value / reference - 1.0)
    return f"{p:+.2f} %" if abs(p) < 0.1 else f"{p:+.1f} %"


# --- the tables -----------------------------------------------------------------------------


def closed_loop_table(fl):
    runs = {m: mpc_args(m) for m in ("M1", "M2", "M3")}
    fl.fly(runs.values())
    s = {m: fl.summary(a) for m, a in runs.items()}
    g = {m: s[m]["altitude_gain_m"] for m in s}
    seed = {
        "gain": 'M2 "nearly the same" as M1; M3 74.00 (V >= 4 m/s)',
        "climb": "M1 about 1",
        "last": 'M3 "nearly 2"',
        "core": 'M1 "perfectly centered"',
        "speed": "M1 3-15",
        "bank": "M1 38",
        "rollouts": 'Newton step "used in nearly every case"',
    }

    def row(label, cells, note=""):
        return (f"| {label} | " + " | ".join(cells) + f" | {note} |").replace("|  |", "| |")

    per = lambda key, fmt: [fmt(s[m][key]) for m in ("M1", "M2", "M3")]
    iterations = s["M1"]["sqp_iterations"]
    return [
        "| | M1 round thermal | M2 oval thermal | M3 thermal + gradient | seed |",
        "|---|---:|---:|---:|---|",
        row("altitude gain in 60 s (m)",
            [f2(g["M1"]), f"{f2(g['M2'])} ({percent(g['M2'], g['M1'])} vs M1)", f2(g["M3"])],
            seed["gain"]),
        row("thermal entry (s)", per("thermal_entry_time_s", f2)),
        row("mean climb after entry (m/s)", per("mean_climb_after_entry_mps", f2), seed["climb"]),
        row("mean climb over the last 20 s (m/s)", per("mean_climb_last_20s_mps", f2),
            seed["last"]),
        row("mean position's distance from the core, last 20 s (m)",
            per("cycle_center_offset_last_20s_m", f2), seed["core"]),
        row("airspeed (m/s)",
            [f"{s[m]['min_airspeed_mps']:.2f}-{s[m]['max_airspeed_mps']:.2f}"
             for m in ("M1", "M2", "M3")], seed["speed"]),
        row("max bank rate (deg/s), bound 45", per("max_bank_rate_dps", lambda v: f"{v:.1f}"),
            seed["bank"]),
        row("max CL rate (1/s), bound 0.5", per("max_cl_rate_per_s", lambda v: f"{v:.3f}")),
        row(f"line-search trial rollouts ({iterations} iterations)",
            per("line_search_rollouts", str), seed["rollouts"]),
    ]


def wind_blending_table(fl):
    blended = [mpc_args(fl.start_file("M3", k)) for k in STARTS]
    exact = [mpc_args(fl.start_file("M3", k, exact_wind=True)) for k in STARTS]
    fl.fly(blended + exact)
    b = [fl.summary(a) for a in blended]
    e = [fl.summary(a) for a in exact]

    def one(label, s):
        return (f"| {label} | {f2(s['altitude_gain_m'])} | {s['line_search_rollouts']} | "
                f"{s['no_descent_updates']} | {s['bound_shifts']} |")

    def five(label, ss):
        return (f"| {label} | {spread([s['altitude_gain_m'] for s in ss])} | "
                f"{span([s['line_search_rollouts'] for s in ss], str)} | "
                f"{span([s['no_descent_updates'] for s in ss], str)} | "
                f"{span([s['bound_shifts'] for s in ss], str)} |")

    return [
        "| controller's wind | gain (m) | trial rollouts | updates with no descent | bound shifts |",
        "|---|---:|---:|---:|---:|",
        one("blended over 0.5 m (M3)", b[0]),
        one("exact", e[0]),
        five("blended, five starts (min / median / max; ranges)", b),
        five("exact, five starts (`model_wind_smoothing_m = 0.0` under `[receding_horizon]`)", e),
    ]


# (key, flags, label in the real-time-factor rows)
RTI_MODES = [("two", [], "two iterations"), ("rti", ["--rti"], "`--rti`"),
             ("rti1", ["--rti", "--rti-shifted-iterations", "1"], "`--rti-shifted-iterations 1`")]


def rti_table(fl, timings):
    scen = ("M1", "M2", "M3")
    runs = {(m, mode, k): mpc_args(fl.start_file(m, k), extra=flags)
            for m in scen for mode, flags, _ in RTI_MODES for k in STARTS}
    fl.fly(runs.values())
    s = {key: fl.summary(a) for key, a in runs.items()}
    gain = lambda m, mode, k=0: s[(m, mode, k)]["altitude_gain_m"]

    def cells(f):
        return " | ".join(f(m) for m in scen)

    def rti_gain(m):
        return f"{f2(gain(m, 'rti'))} ({percent(gain(m, 'rti'), gain(m, 'two'))})"

    def rti1_gain(m):
        g1 = gain(m, "rti1")
        if f2(g1) == f2(gain(m, "rti")):
            return f2(g1)
        return f"{f2(g1)} ({percent(g1, gain(m, 'two'))})"

    def five(mode):
        return lambda m: spread([gain(m, mode, k) for k in STARTS])

    def iterations(m):
        v = [s[(m, "rti", k)]["mean_sqp_iterations_per_update"] for k in STARTS]
        if all(x == 1.0 for x in v):
            return "1"
        return f"{min(v):.3f}-{max(v):.3f} ({v[0]:.3f})"

    def three(key, fmt):
        return lambda m: " / ".join(fmt(s[(m, mode, 0)][key]) for mode, _, _ in RTI_MODES)

    rows = [
        "| | M1 | M2 | M3 |",
        "|---|---:|---:|---:|",
        f"| gain, two iterations (m) | {cells(lambda m: f2(gain(m, 'two')))} |",
        f"| gain, `--rti` (m) | {cells(rti_gain)} |",
        f"| gain, `--rti --rti-shifted-iterations 1` (m) | {cells(rti1_gain)} |",
        f"| gain, two iterations, five starts (m) | {cells(five('two'))} |",
        f"| gain, `--rti`, five starts (m) | {cells(five('rti'))} |",
        f"| gain, `--rti-shifted-iterations 1`, five starts (m) | {cells(five('rti1'))} |",
        f"| SQP iterations per update, `--rti` (five starts) | {cells(iterations)} |",
        "| updates with shifted bounds, two / `--rti` / `--rti-shifted-iterations 1` | "
        f"{cells(three('bound_shifts', str))} |",
        "| mean position's distance from the core, last 20 s (m), same three | "
        f"{cells(three('cycle_center_offset_last_20s_m', f2))} |",
    ]
    for _, flags, label in RTI_MODES:
        if timings:
            rtf = lambda m: f"{fl.median_cpu_rtf(mpc_args(m, extra=flags)):.0f}"
            rows.append(f"| real-time factor (CPU), {label} | {cells(rtf)} |")
        else:
            rows.append(f"| real-time factor (CPU), {label} | (timing) |")
    rows.append("| trial rollouts, two iterations / `--rti` / `--rti-shifted-iterations 1` | "
                f"{cells(three('line_search_rollouts', str))} |")
    return rows


def estimation_runs(fl, plant_setting, told, estimate, estimator=()):
    """The five starts of M3 with a plant; told: the controller's model carries it (--set)."""
    runs = []
    for k in STARTS:
        extra = []
        if plant_setting:
            extra += ["--set" if told else "--plant", plant_setting]
        if estimate:
            extra.append("--estimate")
            for e in estimator:
                extra += ["--estimator", e]
        runs.append(mpc_args(fl.start_file("M3", k), extra=extra))
    return runs


def estimation_tables(fl):
    plan = {}
    for label, short, setting, can_tell in PLANTS:
        plan[(short, "without")] = estimation_runs(fl, setting, False, False)
        if can_tell:
            plan[(short, "told")] = estimation_runs(fl, setting, True, False)
        plan[(short, "with")] = estimation_runs(fl, setting, False, True)
    fl.fly([a for runs in plan.values() for a in runs])
    gains = {key: [fl.summary(a)["altitude_gain_m"] for a in runs] for key, runs in plan.items()}
    energy = {key: [fl.energy_gain(a) for a in runs] for key, runs in plan.items()}
    nominal = statistics.median(gains[("nominal", "without")])

    gain_rows = [
        "| plant | without estimation (m) | told the truth (m) | with estimation (m) | "
        "centre error at 60 s / mean (m) | median with estimation / told the truth |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    energy_rows = [
        "| plant | without estimation | told the truth | with estimation |",
        "|---|---:|---:|---:|",
    ]
    for label, short, setting, can_tell in PLANTS:
        with_est = [fl.summary(a)["estimation"] for a in plan[(short, "with")]]
        errors = (span([e["final_centre_error_m"] for e in with_est], lambda v: f"{v:.1f}") +
                  " / " + span([e["mean_centre_error_m"] for e in with_est],
                                lambda v: f"{v:.1f}"))
        median_with = statistics.median(gains[(short, "with")])
        if can_tell:
            told = spread(gains[(short, "told")])
            ratio = f"{100.0 * median_with / statistics.median(gains[(short, 'told')]):.1f} %"
            told_energy = spread(energy[(short, "told")])
        elif setting is None:
            told, told_energy = "(= without)", ""
            ratio = f"{100.0 * median_with / nominal:.1f} %"
        else:
            told, told_energy = "-", ""
            ratio = f"{100.0 * median_with / nominal:.1f} % of nominal"
        gain_rows.append(f"| {label} | {spread(gains[(short, 'without')])} | {told} | "
                         f"{spread(gains[(short, 'with')])} | {errors} | {ratio} |")
        energy_rows.append(f"| {short} | {spread(energy[(short, 'without')])} | {told_energy} | "
                           f"{spread(energy[(short, 'with')])} |".replace("|  |", "| |"))
    return gain_rows, energy_rows


def filter_table(fl):
    settings = {short: setting for _, short, setting, _ in PLANTS}
    plan = {(f, p): estimation_runs(fl, settings[p], False, True, flags)
            for f, flags in FILTERS for p in FILTER_PLANTS}
    fl.fly([a for runs in plan.values() for a in runs])
    f1 = lambda v: f"{v:.1f}"
    rows = ["| filter | " + " | ".join(FILTER_PLANTS) + " |",
            "|---|" + "---:|" * len(FILTER_PLANTS)]
    for label, _ in FILTERS:
        cells = [spread([fl.summary(a)["altitude_gain_m"] for a in plan[(label, p)]], f1)
                 for p in FILTER_PLANTS]
        rows.append(f"| {label} | " + " | ".join(cells) + " |")
    return rows


# The cases of docs/sensitivity.md's five-start table: (table, label, the parameter and seed
# setting of sensitivity.csv).
SENSITIVITY_CASES = [
    ("nominal", "none", "none", 0.0),
    ("3-9", "thermal location error 7.5 m", "thermal location error (m)", 7.5),
    ("3-9", "thermal location error 15 m", "thermal location error (m)", 15.0),
    ("3-9", "thermal location error 30 m", "thermal location error (m)", 30.0),
    ("3-9", "thermal radius ratio 0.75", "thermal radius ratio", 0.75),
    ("3-9", "thermal radius ratio 0.5", "thermal radius ratio", 0.5),
    ("3-10", "gradient shape a ratio 0", "gradient shape a ratio", 0.0),
    ("3-10", "gradient shape a ratio 2", "gradient shape a ratio", 2.0),
    ("3-10", "gradient w_min delta +10 m/s", "gradient w_min delta (m/s)", 10.0),
    ("3-10", "gradient w_max delta -10 m/s", "gradient w_max delta (m/s)", -10.0),
    ("3-11", "CD0 ratio 5", "CD0 ratio", 5.0),
    ("3-11", "CD0 ratio 2", "CD0 ratio", 2.0),
    ("3-11", "CD0 ratio 0.5", "CD0 ratio", 0.5),
    ("3-11", "k ratio 2", "k ratio", 2.0),
    ("3-11", "k ratio 1.5", "k ratio", 1.5),
    ("3-11", "k ratio 0.5", "k ratio", 0.5),
    ("3-11", "k ratio 0.25", "k ratio", 0.25),
    ("3-12", "normalized g ratio 1.25", "normalized g ratio", 1.25),
    ("3-12", "normalized g ratio 0.75", "normalized g ratio", 0.75),
    ("3-12", "normalized g ratio 0.5", "normalized g ratio", 0.5),
    ("3-12", "D_pc ratio 1.5", "Dpc~ / Dpc ratio (plant / model)", 1.5),
]
SENSITIVITY_AIRSPEED_MIN = 4.0  # the study's bound (docs/sensitivity.md)


def sensitivity_study(fl):
    """`updraft sensitivity` into DIR/sensitivity-<binary>: its Markdown table and CSV rows."""
    d = os.path.join(fl.out, f"sensitivity-{fl.binary_tag}")
    if not os.path.exists(os.path.join(d, "sensitivity.csv")):
        subprocess.run(["rm", "-rf", d], check=True)
        cmd = [fl.updraft, "sensitivity", "--threads", str(fl.jobs), "--out", d]
        print(f"  {' '.join(cmd[1:])}", file=sys.stderr)
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    with open(os.path.join(d, "sensitivity.md")) as f:
        table = [line for line in f.read().split("\n") if line.startswith("|")]
    with open(os.path.join(d, "sensitivity.csv")) as f:
        cases = list(csv.DictReader(f))
    return table, cases


def sensitivity_starts_table(fl, cases):
    def case(parameter, setting):
        for c in cases:
            if c["parameter"] == parameter and float(c["seed_perturbation"]) == setting:
                return c
        raise RuntimeError(f"sensitivity.csv has no case {parameter} = {setting}")

    plan = {}
    for table, label, parameter, setting in SENSITIVITY_CASES:
        c = case(parameter, setting)
        extra = ["--plant", f"{c['key']}={c['plant_value']}"] if c["key"] else []
        for estimate in (False, True):
            plan[(label, estimate)] = [
                mpc_args(fl.start_file("M3", k, airspeed_min=SENSITIVITY_AIRSPEED_MIN),
                         extra=extra + (["--estimate"] if estimate else []))
                for k in STARTS]
    fl.fly([a for runs in plan.values() for a in runs])
    rows = ["| table | case | seed (m) | ours | with estimation |", "|---|---|---:|---:|---:|"]
    for table, label, parameter, setting in SENSITIVITY_CASES:
        seed = float(case(parameter, setting)["seed_gain_m"])
        gains = [spread([fl.summary(a)["altitude_gain_m"] for a in plan[(label, e)]])
                 for e in (False, True)]
        rows.append(f"| {table} | {label} | {seed:.4f} | {gains[0]} | {gains[1]} |")
    return rows


# --- the page --------------------------------------------------------------------------------

BEGIN = "<!-- generated: {} -->"
END = "<!-- end generated -->"


def page_tables(text):
    """{name: (start, end, rows)} of the generated blocks of the page."""
    lines = text.split("\n")
    out = {}
    i = 0
    while i < len(lines):
        line = lines[i].strip()
        if line.startswith("<!-- generated: "):
            name = line[len("<!-- generated: "):-len(" -->")]
            j = i + 1
            while j < len(lines) and lines[j].strip() != END:
                j += 1
            out[name] = (i, j, lines[i + 1:j])
            i = j
        i += 1
    return out


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    mode = p.add_mutually_exclusive_group()
    mode.add_argument("--check", action="store_true")
    mode.add_argument("--write", action="store_true")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    p.add_argument("--updraft", default=os.path.join(ROOT, "build", "apps", "updraft"))
    p.add_argument("--out", default=os.path.join(ROOT, "out", "closed-loop-tables"))
    a = p.parse_args()
    if not os.access(a.updraft, os.X_OK):
        sys.exit(f"closed_loop_tables.py: no updraft binary at {a.updraft} (--updraft)")
    fl = Flights(a.updraft, a.out, max(1, a.jobs))

    gain_rows, energy_rows = estimation_tables(fl)
    sensitivity_rows, sensitivity_cases = sensitivity_study(fl)
    pages = {
        os.path.join(ROOT, "docs", "receding_horizon.md"): {
            "closed-loop": closed_loop_table(fl),
            "wind-blending": wind_blending_table(fl),
            "rti": rti_table(fl, timings=a.write),
            "estimation": gain_rows,
            "estimation-energy": energy_rows,
            "filter-parts": filter_table(fl),
        },
        os.path.join(ROOT, "docs", "sensitivity.md"): {
            "sensitivity": sensitivity_rows,
            "sensitivity-starts": sensitivity_starts_table(fl, sensitivity_cases),
        },
    }
    if not (a.check or a.write):
        for page, tables in pages.items():
            print(f"{os.path.relpath(page, ROOT)}:\n")
            for name, rows in tables.items():
                print(f"{BEGIN.format(name)}\n" + "\n".join(rows) + f"\n{END}\n")
        return 0
    differ = 0
    for page, tables in pages.items():
        with open(page) as f:
            text = f.read()
        blocks = page_tables(text)
        missing = [n for n in tables if n not in blocks]
        if missing:
            sys.exit(f"closed_loop_tables.py: {page} has no generated block {', '.join(missing)}")
        if a.check:
            for name, rows in tables.items():
                have = blocks[name][2]
                for k in range(max(len(have), len(rows))):
                    h = have[k] if k < len(have) else "(none)"
                    r = rows[k] if k < len(rows) else "(none)"
                    if h != r and "(timing)" not in r:
                        differ += 1
                        print(f"{os.path.relpath(page, ROOT)}, {name}, row {k + 1}:\n"
                              f"  page: {h}\n  runs: {r}")
            continue
        lines = text.split("\n")
        for name in sorted(tables, key=lambda n: -blocks[n][0]):
            start, end, _ = blocks[name]
            lines[start + 1:end] = tables[name]
        with open(page, "w") as f:
            f.write("\n".join(lines))
        print(f"wrote {len(tables)} tables into {os.path.relpath(page, ROOT)}")
    if a.check:
        print(f"{differ} row(s) differ" if differ else "every generated table matches the runs")
        return 1 if differ else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
