#!/usr/bin/env python3
"""The whole sketch-plan process, wall time: the median of N runs per bundled image (and of
--help), as docs/sketch-plan.md ("Decoding and start-up") reports it.

    tools/startup-time.py [BIN] [N]     BIN defaults to build/default/bin/sketch-plan, N to 10
"""
import os
import statistics
import subprocess
import sys
import tempfile
import time

here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "build/default/bin/sketch-plan")
n = int(sys.argv[2]) if len(sys.argv) > 2 else 10


def median_ms(cmd):
    times = []
    for _ in range(n):
        t = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
        times.append((time.perf_counter() - t) * 1e3)
    return statistics.median(times)


with tempfile.TemporaryDirectory() as out:
    for image in ["house.png", "text.png", "horse.png", "chelsea.jpg", "astronaut.jpg"]:
        path = os.path.join(here, "examples/images", image)
        ms = median_ms([binary, path, "-o", os.path.join(out, "p.yaml"), "--quiet"])
        print(f"{image:15s} {ms:6.1f} ms")
    print(f"{'--help':15s} {median_ms([binary, '--help']):6.1f} ms")
