#!/usr/bin/env python3
"""The Python peer of `gesturec tokens`, for throughput comparisons only.

What a user would otherwise write: read the session JSONL line by line with
`json`, normalise each hand with numpy (wrist-relative, divided by the palm
size, plus finger straightness, fingertip distances and bend cosines: 93
values, the size of gesturec's feature row), run the same ONNX MLP with ONNX
Runtime once per frame, and turn labels into tokens with a majority vote over
a window of frames per hand slot. No tracking, no payloads, no diagnostics:
its tokens are not gesturec's and are not compared, only its speed is.

Usage: python3 tools/peer_tokens.py SESSION.jsonl [--model models/gesture_mlp.onnx]
         [--window 7] [--max-frames N]
Prints one JSON object: frames, hands, tokens, seconds, frames_per_s.
Requirements: tools/peer_requirements.txt (numpy, onnxruntime; pinned).
"""

import argparse
import json
import sys
import time
from collections import Counter, deque

import numpy as np
import onnxruntime as ort

# Bones as (from, to) landmark pairs per finger, the first from the wrist.
BONE_A = np.array([0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 0, 13, 14, 15, 0, 17, 18, 19])
BONE_B = np.array([1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20])
TIPS = np.array([4, 8, 12, 16, 20])
TIP_A, TIP_B = np.triu_indices(5, 1)
BASE = np.array([1, 5, 9, 13, 17])
UP = np.array([0.0, 0.0, 1.0])


def features(lm):
    """21x3 landmarks -> 93 float32 features (wrist-relative, palm-scaled), few numpy calls."""
    rel = lm - lm[0]
    palm = np.sqrt((rel[[5, 9, 13, 17]] ** 2).sum(axis=1)).mean()
    if not np.isfinite(palm) or palm <= 1e-9:
        return None
    p = rel / palm
    bones = (p[BONE_B] - p[BONE_A]).reshape(5, 4, 3)
    blen = np.sqrt((bones**2).sum(axis=2))
    reach = np.sqrt(((p[TIPS] - p[BASE]) ** 2).sum(axis=1))
    straight = reach / np.maximum(blen[:, 1:].sum(axis=1), 1e-9)
    bend = (bones[:, :-1] * bones[:, 1:]).sum(axis=2) / np.maximum(blen[:, :-1] * blen[:, 1:], 1e-12)
    t = p[TIPS]
    tipd = np.sqrt(((t[TIP_A] - t[TIP_B]) ** 2).sum(axis=1))
    return np.concatenate([p[1:].ravel(), UP, straight, tipd, bend.ravel()]).astype(np.float32)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("session")
    ap.add_argument("--model", default="models/gesture_mlp.onnx")
    ap.add_argument("--window", type=int, default=7)
    ap.add_argument("--max-frames", type=int, default=0)
    a = ap.parse_args()
    so = ort.SessionOptions()
    so.intra_op_num_threads = 1
    so.inter_op_num_threads = 1
    sess = ort.InferenceSession(a.model, so, providers=["CPUExecutionProvider"])
    inp = sess.get_inputs()[0].name
    windows = {}
    last = {}
    frames = hands = tokens = 0
    t0 = time.perf_counter()
    with open(a.session, "r", encoding="utf-8") as f:
        for line in f:
            obj = json.loads(line)
            if "format" in obj:
                continue
            frames += 1
            for slot, h in enumerate(obj.get("hands", [])):
                x = features(np.asarray(h["landmarks"], dtype=np.float64))
                label = 0
                if x is not None:
                    probs = sess.run(None, {inp: x[None, :]})[0][0]
                    label = int(np.argmax(probs))
                hands += 1
                w = windows.setdefault(slot, deque(maxlen=a.window))
                w.append(label)
                major, count = Counter(w).most_common(1)[0]
                if count * 2 > len(w) and major != last.get(slot):
                    last[slot] = major
                    if major != 0:
                        tokens += 1
            if a.max_frames and frames >= a.max_frames:
                break
    secs = time.perf_counter() - t0
    json.dump(
        {
            "frames": frames,
            "hands": hands,
            "tokens": tokens,
            "seconds": secs,
            "frames_per_s": frames / secs if secs > 0 else 0.0,
            "onnxruntime": ort.__version__,
            "numpy": np.__version__,
        },
        sys.stdout,
    )
    print()


if __name__ == "__main__":
    main()
