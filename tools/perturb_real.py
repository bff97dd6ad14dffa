#!/usr/bin/env python3
"""Label-preserving variants of labelled real hands: how far the classifier's real-hand
figures hold when the camera or the tracker changes.

    python3 tools/perturb_real.py REAL.jsonl KIND [AMOUNT] -o OUT.jsonl [--seed N]
    gesturec eval-real OUT.jsonl

REAL is a file of labelled MediaPipe hands (docs/model.md, "Real hands"). Every hand is
written again, label kept, with one change a person would not call another pose:

    mirror           the image flipped left to right (a selfie preview; handedness swapped)
    roll DEG         the camera rolled: the hand turned in the image plane by +DEG or -DEG
                     (random sign per hand) about its landmarks' centre
    roll-uniform DEG the same by a uniform angle in [-DEG, DEG]
    zscale F         MediaPipe's relative z multiplied by F (its depth scale is not metric
                     and differs between hands and model versions)
    jitter F         Gaussian noise of F palm lengths (wrist to middle knuckle, in the image)
                     on every coordinate
    pad F            the same pixels in an image F times as wide (the aspect-ratio handling)
    stretch F        the hand stretched F times horizontally about its centre (a wrong
                     aspect ratio)

Thumbs-up and thumbs-down depend on which way is up, so a large roll changes them by
definition (a thumbs-up turned 90° is a thumb pointing sideways); every other pose and the
out-of-vocabulary shapes should not move. `world_landmarks` are dropped (gesturec's
classifier uses the image landmarks). Standard library only.
"""
import argparse
import json
import math
import os
import random

KINDS = ("mirror", "roll", "roll-uniform", "zscale", "jitter", "pad", "stretch")


def perturb(h, kind, amount, rng):
    w, ht = float(h["image_width"]), float(h["image_height"])
    px = [[p[0] * w, p[1] * ht, p[2] * w] for p in h["landmarks"]]
    cx = sum(p[0] for p in px) / len(px)
    cy = sum(p[1] for p in px) / len(px)
    out = dict(h)
    if kind == "mirror":
        px = [[w - p[0], p[1], p[2]] for p in px]
        swap = {"Left": "Right", "Right": "Left"}
        out["handedness"] = swap.get(h.get("handedness"), h.get("handedness"))
    elif kind in ("roll", "roll-uniform"):
        deg = amount * rng.choice((-1.0, 1.0)) if kind == "roll" else rng.uniform(-amount, amount)
        c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
        px = [[cx + c * (p[0] - cx) - s * (p[1] - cy), cy + s * (p[0] - cx) + c * (p[1] - cy), p[2]]
              for p in px]
    elif kind == "zscale":
        px = [[p[0], p[1], p[2] * amount] for p in px]
    elif kind == "jitter":
        palm = math.dist(px[0][:2], px[9][:2])
        px = [[v + rng.gauss(0.0, amount * palm) for v in p] for p in px]
    elif kind == "pad":
        w *= amount
        out["image_width"] = w
    elif kind == "stretch":
        px = [[cx + (p[0] - cx) * amount, p[1], p[2] * amount] for p in px]
    out["landmarks"] = [[p[0] / w, p[1] / ht, p[2] / w] for p in px]
    out.pop("world_landmarks", None)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("real")
    ap.add_argument("kind", choices=KINDS)
    ap.add_argument("amount", nargs="?", type=float, default=None)
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    if a.kind != "mirror" and a.amount is None:
        ap.error(f"{a.kind} needs an AMOUNT")
    if a.kind in ("zscale", "pad", "stretch") and not a.amount > 0:
        ap.error(f"{a.kind} needs a positive AMOUNT")
    if os.path.exists(a.output) and os.path.samefile(a.real, a.output):
        ap.error(f"-o {a.output} is the input file: writing it would destroy the input")
    rng = random.Random(a.seed)
    n = 0
    tmp = a.output + ".tmp"
    with open(a.real, encoding="utf-8") as f, open(tmp, "w", encoding="utf-8") as g:
        for k, line in enumerate(f, 1):
            if not line.strip():
                continue
            try:
                h = perturb(json.loads(line), a.kind, a.amount or 0.0, rng)
            except (ValueError, KeyError, TypeError, IndexError) as e:
                g.close()
                os.remove(tmp)
                raise SystemExit(f"perturb_real: {a.real} line {k}: not a labelled hand ({e!r}); nothing written")
            g.write(json.dumps(h) + "\n")
            n += 1
    os.replace(tmp, a.output)
    print(f"perturb_real: {n} hands, {a.kind} {a.amount if a.amount is not None else ''}".rstrip())


if __name__ == "__main__":
    main()
