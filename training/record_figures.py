#!/usr/bin/env python3
"""Record measured figures in models/gesture_mlp.json (the model is not touched).

    python3 training/record_figures.py KEY REPORT.json [--command "the command that made it"]

puts the JSON report under `accuracy.KEY` of the metadata, e.g. the real-hand figures of
`gesturec eval-real --format json` as `real`. Measurement only: the model is trained on
synthetic hands alone (training/README.md).
"""
import argparse, json, os

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
ap.add_argument("key")
ap.add_argument("report")
ap.add_argument("--command", help="the command that produced the report")
ap.add_argument("--meta", default=os.path.join(ROOT, "models", "gesture_mlp.json"))
a = ap.parse_args()
meta = json.load(open(a.meta))
rep = json.load(open(a.report))
if a.command:
    rep = {"command": a.command, "report": rep}
meta.setdefault("accuracy", {})[a.key] = rep
with open(a.meta, "w") as f:
    json.dump(meta, f, indent=2)
    f.write("\n")
print(f"recorded accuracy.{a.key} in {a.meta}")
