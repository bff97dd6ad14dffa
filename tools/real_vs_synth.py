#!/usr/bin/env python3
"""Which features separate real hands from synthetic ones, per pose.

    gesturec synth-poses --n 30000 --seed 5 --format jsonl --image-fraction 1 -o synth.jsonl
    python3 tools/real_vs_synth.py synth.jsonl REAL.jsonl [REAL.jsonl ...]
    python3 tools/real_vs_synth.py synth.jsonl REAL.jsonl --feature p4x [--above 0.3]

REAL files are labelled MediaPipe hands (docs/model.md, "Real hands"). For every pose
present in both, prints the features whose medians differ most, in units of the mean
inter-quartile range: |median(real) - median(synthetic)| / ((IQR(real) + IQR(synth)) / 2).
With --feature NAME (p4x: the thumb tip's radial offset in the hand frame, bend_T1, ...)
it prints that feature's p10 / p50 / p90 per pose instead, real against synthetic, and
with --above X the share of hands whose value exceeds X.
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
    ap.add_argument("--feature", choices=NAMES, help="print this feature's quantiles per pose")
    ap.add_argument("--above", type=float, help="with --feature: also the share above this value")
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
    if a.feature:
        k = NAMES.index(a.feature)
        for lab in sorted(set(real) & set(syn)):
            cells = []
            for name, rows in (("real", real[lab]), ("synthetic", syn[lab])):
                v = np.array(rows)[:, k]
                q = " / ".join(f"{x:.2f}" for x in np.percentile(v, [10, 50, 90]))
                share = f", {np.mean(v > a.above):.1%} above {a.above}" if a.above is not None else ""
                cells.append(f"{name} {len(v)}: {q}{share}")
            print(f"{lab:10s} {a.feature} p10 / p50 / p90 — " + "; ".join(cells))
        return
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
