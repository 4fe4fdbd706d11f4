#!/usr/bin/env python3
"""portrait-figures: the likeness figures of docs/portraits.md, one markdown row per photo and
budget: the mode auto chose, the framing, the faces our finder reads again in the drawing, the
faces the independent witness (OpenCV's Haar cascades, not our finder) finds on the photo and
again in the drawing, the blurred tone's SSIM and correlation (1 mm), the time sketchd's timed
path gives the plan, and the preparation time; then for each budget the means over the photos
(a photo where our finder, or the witness, finds no face on the photo is left out of that
mean).

  tools/portrait-figures.py [--config C] [--budgets 600,120] [PHOTO...] [-- SKETCH-PLAN OPTIONS]

Without photos: the bundled photos of people, and messi5.jpg (a sports photo with a small face)
from Debian's opencv-doc package when it is installed or can be downloaded with apt-get (it is
not bundled: its licence is not stated as public domain). Standard library only.
"""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.environ.get("SKETCHBOT_BIN", os.path.join(HERE, "build/default/bin"))
MESSI = "usr/share/doc/opencv-doc/examples/data/messi5.jpg"


def opencv_doc_photo(work):
    """messi5.jpg from opencv-doc: installed, else the package unpacked into `work`."""
    if os.path.isfile("/" + MESSI):
        return "/" + MESSI
    try:
        subprocess.run(["apt-get", "download", "opencv-doc"], cwd=work, check=True,
                       capture_output=True)
        deb = [f for f in os.listdir(work) if f.startswith("opencv-doc_")][0]
        subprocess.run(["dpkg-deb", "-x", deb, "x"], cwd=work, check=True, capture_output=True)
        path = os.path.join(work, "x", MESSI)
        return path if os.path.isfile(path) else None
    except (OSError, subprocess.CalledProcessError, IndexError):
        return None


def plan(photo, budget, config, extra, work):
    stats = os.path.join(work, "p.json")
    cmd = [os.path.join(BIN, "sketch-plan"), photo, "-o", os.path.join(work, "p.yaml"),
           "--stats", stats, "--config", config, "--time-budget", str(budget), "--quiet"] + extra
    subprocess.run(cmd, check=True)
    with open(stats) as f:
        return json.load(f)


def row(name, budget, s):
    fr, w, fm, tone = s.get("faces_read"), s.get("faces_witness"), s.get("framing"), s.get("tone")
    ours = f"{fr['read']} of {fr['of']}" if fr else "no face found"
    wit = f"{w['read']} of {w['in_photo']}" if w else "-"
    frame = (f"cropped, face {100 * fm['face_share']:.0f} %" if fm and fm["cropped"]
             else (f"whole, face {100 * fm['face_share']:.0f} %" if fm else "whole"))
    ton = f"{tone['ssim']:.2f} / {tone['corr']:.2f}" if tone else "-"
    est = s["estimate_s"]["total"]
    return (f"| {name} | {budget} s | {s['mode_chosen']} | {frame} | {ours} | {wit} | {ton} | "
            f"{est:.0f} s | {s['prep_ms']['total']:.0f} ms |")


def share(s):
    """Per photo: the shares of its faces read by ours and by the witness, its tone correlation
    (None where a figure does not apply: no face found, the witness finds none on the photo)."""
    fr, w, tone = s.get("faces_read"), s.get("faces_witness"), s.get("tone")
    ours = fr["read"] / fr["of"] if fr and fr["of"] else None
    wit = w["read"] / w["in_photo"] if w and w["in_photo"] else None
    return ours, wit, (tone["corr"] if tone else None), s["estimate_s"]["total"]


def summary(budget, rows):
    def mean(k):
        v = [r[k] for r in rows if r[k] is not None]
        return (f"{sum(v) / len(v):.2f} over {len(v)}") if v else "-"
    longest = max(r[3] for r in rows) if rows else 0
    return (f"{budget} s: mean share of faces read: ours {mean(0)}, witness {mean(1)}; "
            f"mean tone corr {mean(2)}; longest {longest:.0f} s")


def main(argv):
    config, budgets, photos, extra = os.path.join(HERE, "config/loopback.yaml"), [600, 120], [], []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a == "--config":
            config = argv[i + 1]
            i += 2
        elif a == "--budgets":
            budgets = [int(b) for b in argv[i + 1].split(",")]
            i += 2
        elif a in ("-h", "--help"):
            print(__doc__)
            return 0
        elif a == "--":
            extra = argv[i + 1:]
            break
        elif a.startswith("-"):
            print(f"portrait-figures: unknown option {a}", file=sys.stderr)
            return 2
        else:
            photos.append(a)
            i += 1
    with tempfile.TemporaryDirectory() as work:
        if not photos:
            photos = [os.path.join(HERE, "examples/images", p + ".jpg")
                      for p in ("astronaut", "hopper", "camera")]
            messi = opencv_doc_photo(work)
            if messi:
                photos.append(messi)
            else:
                print("portrait-figures: opencv-doc's messi5.jpg not found", file=sys.stderr)
        print("| photo | budget | mode | framing | faces read (ours) | witness: read of found "
              "| tone SSIM / corr | est. time | prep |")
        print("|---|---|---|---|---|---|---|---|---|")
        shares = {b: [] for b in budgets}
        for photo in photos:
            for b in budgets:
                s = plan(photo, b, config, extra, work)
                print(row(os.path.basename(photo), b, s), flush=True)
                shares[b].append(share(s))
        print()
        for b in budgets:
            print(summary(b, shares[b]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
