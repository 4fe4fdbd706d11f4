#!/usr/bin/env python3
"""tracking-figures: the feed-forward figures of docs/sketchd.md, "Tracking": the house (or
PLAN) drawn by sketchd on the virtual clock with each feed-forward term off and on, at the
set-up's motion limits and at twice them, one markdown row per run: the tracking RMS and max
(pen down, table frame, as sketchd's stats give them) and the drawing's time.

  tools/tracking-figures.py [--config C] [--plan P] [--speeds V1,V2,...]

With --speeds: instead, the RMS against the draw speed, every limit scaled with it (V m/s
pen down at 10·V m/s², travel at 2.5·V m/s and 20·V m/s²: 0.02 is the defaults), with the
feed-forward off and as the set-up has it.

C (default config/loopback.yaml) must have a one-line `feedforward: {...}` block; the variants
replace that line. Standard library only.
"""
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("SKETCHBOT_BIN", os.path.join(HERE, "build/default/bin"))

VARIANTS = [
    ("none (every term off)", "lead_s: 0, inertia: 0, friction: 0, gravity: 0"),
    ("lead only", "lead_s: LEAD, inertia: 0, friction: 0, gravity: 0"),
    ("inertia only", "lead_s: 0, inertia: 1, friction: 0, gravity: 0"),
    ("friction only", "lead_s: 0, inertia: 0, friction: 1, gravity: 0"),
    ("gravity only", "lead_s: 0, inertia: 0, friction: 0, gravity: 1"),
    ("torque terms, no lead", "lead_s: 0, inertia: 1, friction: 1, gravity: 1"),
    ("all (the set-up's)", None),
]
DOUBLED = ("motion: {draw_speed_m_s: 0.04, draw_accel_m_s2: 0.4, travel_speed_m_s: 0.1, "
           "travel_accel_m_s2: 0.8}\n")
FF = re.compile(r"^feedforward: \{(.*)\}\s*$", re.M)


def run(config_text, plan, work):
    cfg = os.path.join(work, "c.yaml")
    stats = os.path.join(work, "s.json")
    with open(cfg, "w") as f:
        f.write(config_text)
    r = subprocess.run([os.path.join(BIN, "sketchd"), "--config", cfg, "--plan", plan,
                        "--clock", "virtual", "--stats", stats], capture_output=True, text=True)
    if r.returncode != 0:
        raise SystemExit(f"tracking-figures: sketchd exited {r.returncode}: {r.stderr.strip()}")
    with open(stats) as f:
        s = json.load(f)
    return s["tracking_rms_mm"], s["tracking_max_mm"], s["cycles"] * s["period_ms"] / 1e3


def limits(v):
    return (f"motion: {{draw_speed_m_s: {v:g}, draw_accel_m_s2: {10 * v:g}, "
            f"travel_speed_m_s: {2.5 * v:g}, travel_accel_m_s2: {20 * v:g}}}\n")


def with_motion(text, motion):
    text = re.sub(r"^motion:.*\n", "", text, flags=re.M)
    return FF.sub(lambda x: motion + x.group(0), text)


def speed_table(base, plan, speeds, work):
    off = FF.sub("feedforward: {lead_s: 0, inertia: 0, friction: 0, gravity: 0}", base)
    print("| draw speed | draw accel | RMS, max: feed-forward off | on | time |")
    print("|---|---|---|---|---|")
    for v in speeds:
        r0, m0, _ = run(with_motion(off, limits(v)), plan, work)
        r1, m1, t = run(with_motion(base, limits(v)), plan, work)
        print(f"| {1e3 * v:g} mm/s | {10 * v:g} m/s² | {r0:.3f}, {m0:.3f} mm | "
              f"{r1:.3f}, {m1:.3f} mm | {t:.1f} s |", flush=True)


def main(argv):
    config = os.path.join(HERE, "config/loopback.yaml")
    plan = os.path.join(HERE, "examples/plans/house.yaml")
    speeds = None
    i = 0
    while i < len(argv):
        if argv[i] == "--speeds" and i + 1 < len(argv):
            speeds = [float(v) for v in argv[i + 1].split(",")]
            i += 2
        elif argv[i] in ("--config", "--plan") and i + 1 < len(argv):
            if argv[i] == "--config":
                config = argv[i + 1]
            else:
                plan = argv[i + 1]
            i += 2
        elif argv[i] in ("-h", "--help"):
            print(__doc__)
            return 0
        else:
            print(f"tracking-figures: unknown argument {argv[i]}", file=sys.stderr)
            return 2
    with open(config) as f:
        base = f.read()
    m = FF.search(base)
    if not m:
        print(f"tracking-figures: {config} has no one-line feedforward block", file=sys.stderr)
        return 1
    lead = re.search(r"lead_s:\s*([0-9.eE+-]+)", m.group(1))
    lead = lead.group(1) if lead else "0"
    # The config's folder: relative paths in it (hand-guide scripts) stay valid.
    with tempfile.TemporaryDirectory(dir=os.path.dirname(os.path.abspath(config))) as work:
        if speeds:
            speed_table(base, plan, speeds, work)
            return 0
        print("| limits | feed-forward | RMS | max | time |")
        print("|---|---|---|---|---|")
        for which in ("the set-up's", "twice them"):
            for name, terms in VARIANTS:
                if which == "twice them" and name not in ("none (every term off)",
                                                           "all (the set-up's)"):
                    continue
                text = base if terms is None else FF.sub(
                    "feedforward: {" + terms.replace("LEAD", lead) + "}", base)
                if which == "twice them":
                    text = with_motion(text, DOUBLED)
                rms, mx, t = run(text, plan, work)
                print(f"| {which} | {name} | {rms:.3f} mm | {mx:.3f} mm | {t:.1f} s |",
                      flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
