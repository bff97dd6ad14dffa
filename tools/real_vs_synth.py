#!/usr/bin/env python3
"""Which features separate real hands from synthetic ones, per pose.

    gesturec synth-poses --n 30000 --seed 5 --format jsonl --image-fraction 1 -o synth.jsonl
    python3 tools/real_vs_synth.py synth.jsonl REAL.jsonl [REAL.jsonl ...]

REAL files are labelled MediaPipe hands (docs/model.md, "Real hands"). For every pose
present in both, prints the features whose medians differ most, in units of the mean
inter-quartile range: |median(real) - median(synthetic)| / ((IQR(real) + IQR(synth)) / 2).
Real features are computed as gesturec does (x and z times width / height, up = -y; a
numpy port of src/hands/normalise.rs layout 1, checked against `gesturec classify`);
synthetic ones are the image-frame rows of the synth-poses file. Needs numpy.
"""
import argparse, json, collections
import numpy as np

FINGERS = [[1, 2, 3, 4], [5, 6, 7, 8], [9, 10, 11, 12], [13, 14, 15, 16], [17, 18, 19, 20]]
NAMES = ([f"p{i // 3 + 1}{'xyz'[i % 3]}" for i in range(60)] + ["up_x", "up_y", "up_z"]
         + [f"straight_{f}" for f in "TIMRP"] + [f"tip_{a}{b}" for a in range(5) for b in range(a + 1, 5)]
         + [f"bend_{f}{j}" for f in "TIMRP" for j in range(3)])


def features(lm, up):
    """src/hands/normalise.rs, FEATURE_VERSION 1 (93 values)."""
    lm = np.asarray(lm, float)
    w = lm[0]
    palm = np.mean([np.linalg.norm(lm[i] - w) for i in (5, 9, 13, 17)])
    y = lm[9] - w
    y /= np.linalg.norm(y)
    a = lm[5] - lm[17]
    x = a - y * np.dot(a, y)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    s = sum(np.dot(lm[i] - w, z) for i in (2, 3, 4))
    for f in FINGERS[1:]:
        for i in f[1:]:
            s += np.dot(lm[i] - lm[f[0]], z)
    if s < 0:
        z = -z
    d = lm - w
    p = np.stack([d @ x, d @ y, d @ z], 1) / palm
    out = np.zeros(93)
    out[0:60] = p[1:].ravel()
    u = np.asarray(up, float) / np.linalg.norm(up)
    out[60:63] = [u @ x, u @ y, u @ z]
    for k, f in enumerate(FINGERS):
        ch = [p[0]] + [p[i] for i in f]
        bones = [ch[j + 1] - ch[j] for j in range(4)]
        out[63 + k] = np.linalg.norm(ch[4] - ch[1]) / sum(np.linalg.norm(b) for b in bones[1:])
        for j in range(3):
            out[78 + 3 * k + j] = bones[j] @ bones[j + 1] / (np.linalg.norm(bones[j]) * np.linalg.norm(bones[j + 1]))
    o = 68
    tips = [4, 8, 12, 16, 20]
    for i in range(5):
        for j in range(i + 1, 5):
            out[o] = np.linalg.norm(p[tips[i]] - p[tips[j]])
            o += 1
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("synth")
    ap.add_argument("real", nargs="+")
    ap.add_argument("--top", type=int, default=4)
    a = ap.parse_args()
    real, syn = collections.defaultdict(list), collections.defaultdict(list)
    for path in a.real:
        for line in open(path):
            r = json.loads(line)
            if "label" not in r or r["label"].startswith(("oov:", "mixed:")):
                continue
            lm = np.array(r["landmarks"], float)
            asp = r["image_width"] / r["image_height"]
            lm[:, 0] *= asp
            lm[:, 2] *= asp
            real[r["label"]].append(features(lm, [0, -1, 0]))
    for line in open(a.synth):
        d = json.loads(line)
        if d["variant"] != "workspace":
            syn[d["label"]].append(np.array(d["features"]))
    for lab in sorted(set(real) & set(syn)):
        r, s = np.array(real[lab]), np.array(syn[lab])
        mr, ms = np.median(r, 0), np.median(s, 0)
        iqr = (np.percentile(r, 75, 0) - np.percentile(r, 25, 0) + np.percentile(s, 75, 0) - np.percentile(s, 25, 0)) / 2 + 1e-6
        d = np.abs(mr - ms) / iqr
        top = np.argsort(-d)[: a.top]
        print(f"{lab:10s} (real {len(r)}, synthetic {len(s)}): "
              + "; ".join(f"{NAMES[i]} real {mr[i]:.2f} synth {ms[i]:.2f} ({d[i]:.1f} IQR)" for i in top))


if __name__ == "__main__":
    main()
