#!/usr/bin/env python3
"""Train the gesturec pose MLP on synthetic hands and export it as ONNX.

Data: `gesturec synth-poses` (the Rust kinematic hand model, features from
`gesturec::normalise`). Model: scikit-learn MLPClassifier (ReLU). Export: a
Gemm/Relu/.../Softmax graph written with the `onnx` package, the StandardScaler
folded into the first Gemm, float32 only, batch dimension named "batch",
input "features", output "probabilities" (columns in PoseLabel order).

Everything is seeded: the data seeds, the training seed, the held-out seeds.
See training/README.md for the exact command.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np
import onnx
from onnx import TensorProto, helper, numpy_helper
import sklearn
from sklearn.neural_network import MLPClassifier
from sklearn.preprocessing import StandardScaler

# PoseLabel order (src/pose.rs): the model's output columns.
LABELS = ["none", "point", "two", "three", "four", "palm", "thumb_up", "thumb_down", "pinch", "ok", "ily", "fist"]
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def synth(gesturec, n, seed, sizes, path):
    cmd = [gesturec, "synth-poses", "--n", str(n), "--seed", str(seed), "--sizes", sizes, "--format", "csv", "-o", path]
    print("+", " ".join(cmd), flush=True)
    subprocess.run(cmd, check=True)
    return cmd[1:]


def load(path):
    raw = np.genfromtxt(path, delimiter=",", dtype=str, skip_header=1)
    header = open(path).readline().strip().split(",")
    nfeat = sum(1 for h in header if h.startswith("f"))
    labels = raw[:, 0]
    variants = raw[:, 1]
    x = raw[:, 3 : 3 + nfeat].astype(np.float32)
    y = np.array([LABELS.index(l) for l in labels])
    return x, y, variants


def export_onnx(weights, biases, nfeat, path, feature_version):
    nodes, inits = [], []
    cur = "features"
    for i, (w, b) in enumerate(zip(weights, biases)):
        wn, bn, out = f"W{i}", f"B{i}", f"h{i}"
        inits.append(numpy_helper.from_array(w.astype(np.float32), wn))
        inits.append(numpy_helper.from_array(b.astype(np.float32), bn))
        nodes.append(helper.make_node("Gemm", [cur, wn, bn], [out], name=f"gemm{i}"))
        cur = out
        if i < len(weights) - 1:
            nodes.append(helper.make_node("Relu", [cur], [f"r{i}"], name=f"relu{i}"))
            cur = f"r{i}"
    nodes.append(helper.make_node("Softmax", [cur], ["probabilities"], axis=1, name="softmax"))
    graph = helper.make_graph(
        nodes,
        "gesture_mlp",
        [helper.make_tensor_value_info("features", TensorProto.FLOAT, ["batch", nfeat])],
        [helper.make_tensor_value_info("probabilities", TensorProto.FLOAT, ["batch", len(LABELS)])],
        inits,
    )
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 13)], producer_name="gesturec-training")
    model.ir_version = 8
    for k, v in {"feature_version": str(feature_version), "labels": ",".join(LABELS)}.items():
        p = model.metadata_props.add()
        p.key, p.value = k, v
    onnx.checker.check_model(model)
    onnx.save(model, path)


def forward(weights, biases, x):
    h = x.astype(np.float32)
    for i, (w, b) in enumerate(zip(weights, biases)):
        h = h @ w + b
        if i < len(weights) - 1:
            h = np.maximum(h, 0)
    h = h - h.max(axis=1, keepdims=True)
    e = np.exp(h)
    return e / e.sum(axis=1, keepdims=True)


def ece(p, y, bins=15):
    """Expected calibration error of the top label: sum over confidence bins of |accuracy - confidence| x share."""
    conf = p.max(axis=1)
    correct = (p.argmax(axis=1) == y).astype(np.float64)
    e = 0.0
    for i in range(bins):
        m = (conf > i / bins) & (conf <= (i + 1) / bins)
        if m.any():
            e += m.mean() * abs(correct[m].mean() - conf[m].mean())
    return float(e)


def fit_temperature(logits, y):
    """The softmax temperature that minimises the negative log-likelihood (golden-section search on log T)."""
    def nll(log_t):
        z = logits / np.exp(log_t)
        z = z - z.max(axis=1, keepdims=True)
        lp = z - np.log(np.exp(z).sum(axis=1, keepdims=True))
        return -lp[np.arange(len(y)), y].mean()
    a, b = np.log(0.25), np.log(8.0)
    g = (np.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    for _ in range(60):
        if nll(c) < nll(d):
            b = d
        else:
            a = c
        c, d = b - g * (b - a), a + g * (b - a)
    return float(np.exp((a + b) / 2))


def logits_of(weights, biases, x):
    h = x.astype(np.float64)
    for i, (w, b) in enumerate(zip(weights, biases)):
        h = h @ w + b
        if i < len(weights) - 1:
            h = np.maximum(h, 0)
    return h


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gesturec", default=os.path.join(ROOT, "target", "release", "gesturec"), help="the built gesturec binary")
    ap.add_argument("--n", type=int, default=120000, help="training hands")
    ap.add_argument("--data-seed", type=int, default=1)
    ap.add_argument("--train-seed", type=int, default=3, help="the committed model: seed 3 of the seeds 0-4 compared in docs/model.md, Session 8")
    ap.add_argument("--eval-n", type=int, default=15000)
    ap.add_argument("--eval-seed", type=int, default=1001, help="held-out data seed (hand sizes outside the training range)")
    ap.add_argument("--calib-n", type=int, default=15000)
    ap.add_argument("--calib-seed", type=int, default=2001, help="calibration data seed (training hand sizes): fits the softmax temperature")
    ap.add_argument("--hidden", default="128,64")
    ap.add_argument("--max-iter", type=int, default=80)
    ap.add_argument("--alpha", type=float, default=1e-4, help="L2 penalty of the weights (scikit-learn's alpha)")
    ap.add_argument("--swa-epochs", type=int, default=0,
                    help="after training, this many more epochs whose end-of-epoch weights are averaged "
                         "(stochastic weight averaging; 0: the last iterate, as the committed model)")
    ap.add_argument("--feature-version", type=int, default=1)
    ap.add_argument("--out", default=os.path.join(ROOT, "models"))
    a = ap.parse_args()
    if not os.path.exists(a.gesturec):
        sys.exit(f"{a.gesturec} not found: build it first (cargo build --release) or pass --gesturec")
    hidden = tuple(int(h) for h in a.hidden.split(","))
    tmp = tempfile.mkdtemp(prefix="gesturec-train-")
    train_csv, eval_csv = os.path.join(tmp, "train.csv"), os.path.join(tmp, "eval.csv")
    train_cmd = synth(a.gesturec, a.n, a.data_seed, "train", train_csv)
    eval_cmd = synth(a.gesturec, a.eval_n, a.eval_seed, "held-out", eval_csv)
    calib_csv = os.path.join(tmp, "calib.csv")
    calib_cmd = synth(a.gesturec, a.calib_n, a.calib_seed, "train", calib_csv)
    x, y, _ = load(train_csv)
    xe, ye, ve = load(eval_csv)
    xc, yc, _ = load(calib_csv)
    nfeat = x.shape[1]
    scaler = StandardScaler().fit(x)
    clf = MLPClassifier(hidden_layer_sizes=hidden, activation="relu", solver="adam", alpha=a.alpha, batch_size=256,
                        learning_rate_init=1e-3, max_iter=a.max_iter, random_state=a.train_seed, tol=1e-5,
                        n_iter_no_change=15)
    t0 = time.time()
    clf.fit(scaler.transform(x), y)
    epochs = int(clf.n_iter_)
    print(f"trained in {time.time() - t0:.0f} s, {epochs} epochs, loss {clf.loss_:.4f}", flush=True)
    if a.swa_epochs > 0:
        # Stochastic weight averaging (Izmailov et al. 2018): go on with the same Adam state
        # and data order (one partial_fit call is one epoch) and average the weights at the
        # end of each epoch, which lands nearer the centre of the flat region the last
        # iterates wander over than any one of them.
        sums_w = [np.zeros_like(w, dtype=np.float64) for w in clf.coefs_]
        sums_b = [np.zeros_like(b, dtype=np.float64) for b in clf.intercepts_]
        xs = scaler.transform(x)
        for _ in range(a.swa_epochs):
            clf.partial_fit(xs, y)
            for acc, w in zip(sums_w, clf.coefs_):
                acc += w
            for acc, b in zip(sums_b, clf.intercepts_):
                acc += b
        clf.coefs_ = [(w / a.swa_epochs).astype(clf.coefs_[0].dtype) for w in sums_w]
        clf.intercepts_ = [(b / a.swa_epochs).astype(clf.intercepts_[0].dtype) for b in sums_b]
        print(f"averaged the weights of {a.swa_epochs} more epochs ({time.time() - t0:.0f} s)", flush=True)
    train_s = time.time() - t0
    # Fold the scaler into layer 0 and order the output columns as LABELS.
    weights = [w.astype(np.float64) for w in clf.coefs_]
    biases = [b.astype(np.float64) for b in clf.intercepts_]
    mu, sd = scaler.mean_, scaler.scale_
    weights[0] = weights[0] / sd[:, None]
    biases[0] = biases[0] - (mu / sd) @ clf.coefs_[0]
    order = [list(clf.classes_).index(k) for k in range(len(LABELS))]
    weights[-1] = weights[-1][:, order]
    biases[-1] = biases[-1][order]
    # The exported graph (before calibration) must agree with scikit-learn.
    p_sk = clf.predict_proba(scaler.transform(xe))[:, order]
    p_ex = forward(weights, biases, xe)
    assert np.abs(p_sk - p_ex).max() < 1e-3, np.abs(p_sk - p_ex).max()
    # Calibration: one softmax temperature, fitted on the calibration set (another seed),
    # folded into the last Gemm. It rescales the logits, so the labels do not change.
    ece_before = ece(p_ex, ye)
    temperature = fit_temperature(logits_of(weights, biases, xc), yc)
    weights[-1] = weights[-1] / temperature
    biases[-1] = biases[-1] / temperature
    p_ex = forward(weights, biases, xe)
    ece_after = ece(p_ex, ye)
    print(f"temperature {temperature:.3f}: held-out ECE {ece_before:.4f} -> {ece_after:.4f}", flush=True)
    pred = p_ex.argmax(axis=1)
    acc = float((pred == ye).mean())
    per_variant = {v: float((pred[ve == v] == ye[ve == v]).mean()) for v in sorted(set(ve))}
    per_label = {LABELS[k]: float((pred[ye == k] == k).mean()) for k in range(len(LABELS))}
    train_acc = float((forward(weights, biases, x).argmax(axis=1) == y).mean())
    print(f"held-out accuracy {acc:.4f}", per_variant, flush=True)
    os.makedirs(a.out, exist_ok=True)
    onnx_path = os.path.join(a.out, "gesture_mlp.onnx")
    export_onnx(weights, biases, nfeat, onnx_path, a.feature_version)
    meta = {
        "model": "gesture_mlp.onnx",
        "labels": LABELS,
        "feature_version": a.feature_version,
        "feature_len": nfeat,
        "input": "features",
        "output": "probabilities",
        "architecture": {"hidden": list(hidden), "activation": "relu", "output": "softmax", "scaler": "folded into the first Gemm"},
        "data": {
            "generator": "gesturec synth-poses (src/handmodel.rs, src/synth.rs)",
            "train": {"command": " ".join(["gesturec"] + train_cmd[:-2]), "n": a.n, "seed": a.data_seed, "sizes": "train (palm 80-105 mm)"},
            "held_out": {"command": " ".join(["gesturec"] + eval_cmd[:-2]), "n": a.eval_n, "seed": a.eval_seed, "sizes": "held-out (palm 62-80 and 105-122 mm)"},
            "calibration": {"command": " ".join(["gesturec"] + calib_cmd[:-2]), "n": a.calib_n, "seed": a.calib_seed, "sizes": "train (palm 80-105 mm)"},
            "variants": "50% workspace metres (half left hands), 25% image-frame webcam, 25% selfie-mirrored image-frame; half the image hands shown to the camera as people show a pose (handmodel::presented_view), half from any side; z scale 0.03-0.25 (1/4) or 0.2-0.9, halved for a hand sideways or hanging down in the image; aspect 1, 3/4, 9/16 rectified or not",
            "recipes": "pose recipes measured on real hands through MediaPipe (docs/model.md, Real hands)",
            "labels_share": "none 4/15 (of those: 7/20 resting hands, 5/20 thinking hands, as gesturec synth shows between gestures, 1/20 the shh hand in image variants, the rest none shape recipes in any orientation), every other label 1/15; an image-frame point that the camera sees as the shh hand (the index within 35 deg of image-up, the palm within about 20 deg of edge-on, z scale <= 0.6: synth::upright_edge_on) is labelled none (about 1 image point in 20)",
        },
        "training": {"library": f"scikit-learn {sklearn.__version__}", "train_seed": a.train_seed, "epochs": epochs,
                     "max_iter": a.max_iter, "batch_size": 256, "alpha": a.alpha, "swa_epochs": a.swa_epochs,
                     "seconds": round(train_s, 1)},
        "calibration": {"method": "temperature scaling, folded into the last Gemm", "temperature": temperature,
                        "held_out_ece_uncalibrated": ece_before, "held_out_ece": ece_after, "ece_bins": 15},
        "accuracy": {"train": train_acc, "held_out": acc, "held_out_per_variant": per_variant, "held_out_per_label": per_label},
    }

    with open(os.path.join(a.out, "gesture_mlp.json"), "w") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    print(f"wrote {onnx_path} and gesture_mlp.json", flush=True)


if __name__ == "__main__":
    main()
