#!/usr/bin/env python3
"""Compare a pose recipe over several training seeds (docs/model.md, "Session 13").

    python3 training/compare_seeds.py --gesturec RECIPE_BUILD --out DIR \\
        [--eval-gesturec target/release/gesturec] [--seeds 0-4] [--token-seeds 1-20] \\
        [--train-args "--alpha 0.01"] \\
        REAL.jsonl [HANDS.jsonl@640x480] [SESSION.json] ...

The training seed moves the real and the token figures more than most recipe changes do,
so one model per recipe says little: this trains `--seeds` models with `train_mlp.py`
(the data made by RECIPE_BUILD, a `gesturec` built from the recipe under test; the other
settings are train_mlp.py's defaults) and measures each with the evaluation build
(`--eval-gesturec`, default the checkout's `target/release/gesturec`, so every recipe is
measured on the same synthesized sessions): `gesturec eval-real --model M --format json`
on every real file (`FILE@WxH` gives the lines without an image size that size), and
`gesturec eval-tokens --model M --sessions 200 --seed K --idle-minutes 0` for each token
seed K. Prints a Markdown table, one row per training seed and their mean, and writes it
with the raw reports to DIR (DIR/seedS/ holds each model). Real files are only measured,
never trained on.
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def seed_range(text):
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-", 1)
            out.extend(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def run(cmd, **kw):
    print("+", " ".join(cmd), file=sys.stderr, flush=True)
    return subprocess.run(cmd, check=True, text=True, **kw)


def real_figures(gesturec, model, spec):
    path, _, size = spec.partition("@")
    cmd = [gesturec, "eval-real", "--model", model, "--format", "json", path]
    if size:
        cmd += ["--image-size", size]
    rep = json.loads(run(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL).stdout)
    f = rep["files"][0]
    if f["kind"] == "session":
        cell = "exact" if f["exact"] else " ".join(t["token"] for t in f["tokens"]) or "no tokens"
        return rep, cell, f["exact"]
    oov = f["oov"]
    cell = f"{f['macro_accuracy']:.3f}"
    if oov["n"]:
        cell += f" ({100 * oov['share']:.1f} %)"
    return rep, cell, f["macro_accuracy"]


TOKEN_LINE = re.compile(r"token accuracy .*= ([0-9.]+)%")


def token_figure(gesturec, model, seed):
    cmd = [gesturec, "eval-tokens", "--model", model, "--sessions", "200", "--seed", str(seed), "--idle-minutes", "0"]
    out = run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT).stdout
    m = TOKEN_LINE.search(out)
    if not m:
        sys.exit(f"no token accuracy in the output of {' '.join(cmd)}:\n{out}")
    return float(m.group(1))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("real", nargs="*", help="labelled real hands or session manifests (FILE or FILE@WxH)")
    ap.add_argument("--gesturec", required=True, help="the gesturec build whose synth-poses makes the training data")
    ap.add_argument("--eval-gesturec", default=os.path.join(ROOT, "target", "release", "gesturec"))
    ap.add_argument("--seeds", default="0-4", help="training seeds, e.g. 0-4 or 0,3")
    ap.add_argument("--token-seeds", default="1-20", help="eval-tokens seeds (200 sessions each)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--train-args", default="", help="more train_mlp.py arguments, e.g. \"--alpha 0.01\"")
    ap.add_argument("--keep", action="store_true", help="reuse a model already trained in DIR/seedS")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    token_seeds = seed_range(a.token_seeds)
    names = [os.path.basename(r.partition("@")[0]) for r in a.real]
    header = ["training seed", "synthetic held-out"] + names + [f"tokens, seeds {a.token_seeds} (below 98 %)"]
    rows, raw = [], {}
    for s in seed_range(a.seeds):
        mdir = os.path.join(a.out, f"seed{s}")
        model = os.path.join(mdir, "gesture_mlp.onnx")
        if not (a.keep and os.path.exists(model)):
            run([sys.executable, os.path.join(ROOT, "training", "train_mlp.py"), "--gesturec", a.gesturec,
                 "--train-seed", str(s), "--out", mdir] + a.train_args.split(), stdout=subprocess.DEVNULL)
        held_out = json.load(open(os.path.join(mdir, "gesture_mlp.json")))["accuracy"]["held_out"]
        cells, values, reps = [], [], []
        for spec in a.real:
            rep, cell, value = real_figures(a.eval_gesturec, model, spec)
            cells.append(cell)
            values.append(value)
            reps.append(rep)
        tokens = [token_figure(a.eval_gesturec, model, k) for k in token_seeds]
        raw[s] = {"held_out": held_out, "real": reps, "tokens": dict(zip(token_seeds, tokens))}
        rows.append((s, held_out, cells, tokens, values))
        print(f"seed {s}: held-out {held_out:.4f}, tokens mean {statistics.mean(tokens):.2f} %", file=sys.stderr, flush=True)

    def fmt_tokens(t):
        return f"{statistics.mean(t):.2f} % ({sum(x < 98.0 for x in t)})"

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for s, h, cells, t, _ in rows:
        lines.append("| " + " | ".join([str(s), f"{h:.4f}"] + cells + [fmt_tokens(t)]) + " |")
    means = []
    for i in range(len(a.real)):
        vals = [r[4][i] for r in rows]
        if all(isinstance(v, bool) for v in vals):
            means.append(f"exact {sum(vals)}/{len(vals)}")
        else:
            nums = [v for v in vals if v is not None]
            means.append(f"{statistics.mean(nums):.3f}" if nums else "—")
    all_tokens = [x for r in rows for x in r[3]]
    lines.append("| " + " | ".join(["mean", f"{statistics.mean(r[1] for r in rows):.4f}"] + means + [fmt_tokens(all_tokens)]) + " |")
    table = "\n".join(lines)
    print(table)
    with open(os.path.join(a.out, "table.md"), "w") as f:
        f.write(table + "\n")
    with open(os.path.join(a.out, "reports.json"), "w") as f:
        json.dump(raw, f, indent=1)


if __name__ == "__main__":
    main()
