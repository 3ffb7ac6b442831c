#!/usr/bin/env python3
"""The two-thread table of docs/receding_horizon.md: `updraft mpc` with one thread, with the
worker always on (--threads 2 --worker always) and adaptive (--threads 2, the default), M1 and M3,
two iterations per update and --rti, wall-time real-time factors.

The three modes are flown in turn, round after round (interleaved, so that a change of the
machine's state weighs alike on all three), one flight at a time; the table gives each mode's
median over the rounds and the median over the rounds of adaptive / one thread.

    scripts/threads_table.py [--updraft build/apps/updraft] [--rounds 7] [--duration 60]
                             [--busy-core N]

--busy-core N runs a busy loop pinned to core N (taskset) for the whole measurement (another job
holding the second core) and measures two iterations per update only.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile

MODES = [("one thread", ["--threads", "1"]),
         ("two threads, always on", ["--threads", "2", "--worker", "always"]),
         ("two threads, adaptive", ["--threads", "2"])]


def flight(updraft, scenario, flags, duration, workdir):
    out = tempfile.mkdtemp(dir=workdir)
    subprocess.run([updraft, "mpc", scenario, "--duration", str(duration), "--out", out, "--quiet"]
                   + flags, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, check=True)
    with open(os.path.join(out, "summary.json")) as f:
        rtf = json.load(f)["real_time_factor"]
    shutil.rmtree(out)
    return rtf


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--updraft", default="build/apps/updraft")
    p.add_argument("--rounds", type=int, default=7)
    p.add_argument("--duration", type=float, default=60.0)
    p.add_argument("--busy-core", type=int)
    a = p.parse_args()
    if a.rounds < 1:
        sys.exit("threads_table.py: --rounds must be >= 1")
    cases = [("M1", []), ("M3", [])]
    if a.busy_core is None:
        cases += [("M1", ["--rti"]), ("M3", ["--rti"])]
    busy = None
    if a.busy_core is not None:
        busy = subprocess.Popen(["taskset", "-c", str(a.busy_core), "sh", "-c", "while :; do :; done"])
    try:
        with tempfile.TemporaryDirectory() as workdir:
            print("| | " + " | ".join(m for m, _ in MODES) + " | adaptive / one thread |")
            print("|---|" + "---:|" * (len(MODES) + 1))
            for scenario, flags in cases:
                rtf = [[] for _ in MODES]
                for _ in range(a.rounds):
                    for k, (_, mode_flags) in enumerate(MODES):
                        rtf[k].append(flight(a.updraft, scenario, mode_flags + flags, a.duration,
                                             workdir))
                ratio = statistics.median(x / y for x, y in zip(rtf[2], rtf[0]))
                name = scenario + (", `--rti`" if flags else ", two iterations")
                cells = " | ".join(f"{statistics.median(r):.1f}" for r in rtf)
                print(f"| {name} | {cells} | {ratio:.3f} |", flush=True)
    finally:
        if busy:
            busy.kill()


if __name__ == "__main__":
    main()
