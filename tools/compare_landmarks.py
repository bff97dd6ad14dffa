#!/usr/bin/env python3
"""Compare two MediaPipe result files of the same video frame by frame: how deep one
tracker's image z runs against the other's, and how far apart their x, y landmarks lie.

    python3 tools/compare_landmarks.py A.jsonl B.jsonl --image-size 720x1280

A and B are HandLandmarker result lines (as tools/mediapipe_bridge.py and
tools/browser_landmarks.py write them), line k of each being frame k. For every frame
where both found a hand, the hands are paired nearest wrist first; per pair it gives the
least-squares ratio of A's image z to B's (z is relative to the wrist, in x's scale) and
the rms distance of the 21 landmarks in pixels. Prints the pairs' p10 / p50 / p90 of both.
Standard library only. Exit codes: 0 ok, 2 unreadable input or no frame with a hand in both.
"""
import argparse
import json
import math
import sys


def fail(msg):
    print(f"compare_landmarks: {msg}", file=sys.stderr)
    sys.exit(2)


def hands(path):
    out = []
    try:
        with open(path, encoding="utf-8") as f:
            for k, line in enumerate(f, 1):
                if not line.strip():
                    continue
                try:
                    d = json.loads(line)
                    hs = d.get("hand_landmarks", d.get("handLandmarks", []))
                    out.append([[(p["x"], p["y"], p["z"]) for p in h] for h in hs if len(h) == 21])
                except (ValueError, KeyError, TypeError, AttributeError) as e:
                    fail(f"{path}:{k}: not a MediaPipe result line ({e})")
    except OSError as e:
        fail(f"{path}: {e}")
    return out


def quantile(v, q):
    v = sorted(v)
    return v[int(q * (len(v) - 1))]


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("a")
    p.add_argument("b")
    p.add_argument("--image-size", required=True, metavar="WxH", help="the video's size in pixels")
    a = p.parse_args(argv)
    try:
        w, h = (int(x) for x in a.image_size.lower().split("x"))
        if w <= 0 or h <= 0:
            raise ValueError
    except ValueError:
        fail(f"--image-size {a.image_size}: expected WIDTHxHEIGHT, e.g. 720x1280")
    fa, fb = hands(a.a), hands(a.b)
    ratios, rms = [], []
    for ha, hb in zip(fa, fb):
        used = set()
        for x in ha:
            best = None
            for j, y in enumerate(hb):
                if j in used:
                    continue
                d = math.hypot((x[0][0] - y[0][0]) * w, (x[0][1] - y[0][1]) * h)
                if best is None or d < best[0]:
                    best = (d, j)
            if best is None:
                continue
            used.add(best[1])
            y = hb[best[1]]
            den = sum(q[2] * q[2] for q in y)
            if den > 0:
                ratios.append(sum(p_[2] * q[2] for p_, q in zip(x, y)) / den)
            rms.append(math.sqrt(sum(((p_[0] - q[0]) * w) ** 2 + ((p_[1] - q[1]) * h) ** 2
                                     for p_, q in zip(x, y)) / 21))
    if not rms:
        fail("no frame has a hand in both files")
    print(f"{len(rms)} hand pairs in {min(len(fa), len(fb))} frames")
    if ratios:
        print("image z of A / B: p10 {:.2f}, p50 {:.2f}, p90 {:.2f}".format(*(quantile(ratios, q) for q in (0.1, 0.5, 0.9))))
    print("x, y distance, rms px: p10 {:.1f}, p50 {:.1f}, p90 {:.1f}".format(*(quantile(rms, q) for q in (0.1, 0.5, 0.9))))


if __name__ == "__main__":
    main(sys.argv[1:])
