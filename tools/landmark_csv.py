#!/usr/bin/env python3
"""Landmark CSVs (one hand a row: 63 numbers and a label) to labelled real hands for
`gesturec eval-real`.

    python3 tools/landmark_csv.py HANDS.csv -o OUT.jsonl [--labels 0=thumb_up,1=palm,...]
    gesturec eval-real OUT.jsonl --image-size 640x480

Many public sets of MediaPipe hand landmarks are CSV files written by a few lines of
Python: 21 landmarks of `mp.solutions.hands` as x, y, z (image-normalised, z relative to
the wrist) and a label, one hand a row, usually without the image's size (give it to
`eval-real --image-size`, or with `--image-size` here). The layout of the 63 numbers is
read from the data, not the header (headers are often wrong): interleaved
(x0, y0, z0, x1, ...) or planar (x0..x20, y0..y20, z0..z20) — MediaPipe's wrist z is 0
up to rounding, so the column that is always near 0 tells which. A row of another length,
a non-number or a layout that cannot be told is skipped and counted on stderr.

`--labels` maps the file's labels (numbers, or names; a name in another case matches
when no entry gives it exactly) to gesturec's (`point`, `two`, `palm`, `thumb_up`, ...,
`oov:NAME`); labels it does not name are written as they are and listed on stderr; without
it every label is written as it is and `eval-real` reads HaGRID's and MediaPipe's names
through its alias table (docs/model.md).
Where the label column is: the last one (`--label-column first` for the first).
Standard library only. Never writes into its input.
"""
import argparse
import csv
import json
import os
import sys

WRIST_Z = 1e-4  # |z| of MediaPipe's wrist, image units: 0 up to float rounding


def layout(values):
    """Index function for one row of 63 numbers, or None if the wrist z is not found."""
    inter = abs(values[2]) < WRIST_Z
    planar = abs(values[42]) < WRIST_Z
    if inter and not planar:
        return lambda i, c: values[3 * i + c]
    if planar and not inter:
        return lambda i, c: values[21 * c + i]
    if inter and planar:
        # Both near 0 (a wrist at y = 0 in the planar reading is unlikely but possible):
        # the interleaved reading's y column lies in [0, 1] like x; the planar z's do not.
        zs = [abs(values[3 * i + 2]) for i in range(21)]
        if max(zs) < 0.5:
            return lambda i, c: values[3 * i + c]
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("csv")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--labels", default="", help="FROM=TO,... (e.g. 0=thumb_up,3=oov:rock)")
    ap.add_argument("--label-column", choices=["last", "first"], default="last")
    ap.add_argument("--image-size", default=None, help="WxH written into every line")
    a = ap.parse_args()
    if os.path.abspath(a.output) == os.path.abspath(a.csv):
        sys.exit("landmark_csv.py: the output is the input; give another -o")
    mapping = {}
    for pair in filter(None, a.labels.split(",")):
        k, _, v = pair.partition("=")
        if not v:
            sys.exit(f"landmark_csv.py: --labels entry `{pair}` is not FROM=TO")
        mapping[k.strip()] = v.strip()
    # A file's `Up` matches `--labels up=...` when no entry gives `Up` itself.
    folded = {k.casefold(): v for k, v in mapping.items()}
    unmapped = {}
    size = None
    if a.image_size:
        w, _, h = a.image_size.lower().partition("x")
        try:
            size = (int(w), int(h))
        except ValueError:
            sys.exit(f"landmark_csv.py: --image-size `{a.image_size}` is not WxH")
    written, skipped, reasons = 0, 0, {}
    with open(a.csv, newline="") as f, open(a.output + ".tmp", "w") as out:
        for n, row in enumerate(csv.reader(f), 1):
            if not row:
                continue
            label, nums = (row[-1], row[:-1]) if a.label_column == "last" else (row[0], row[1:])
            why = None
            try:
                values = [float(x) for x in nums]
            except ValueError:
                why = "header or non-numeric row" if n == 1 else "a non-number"
            else:
                if len(values) != 63:
                    why = f"{len(values)} numbers, not 63"
                else:
                    at = layout(values)
                    if at is None:
                        why = "no wrist z near 0: the layout cannot be told"
            if why:
                if n > 1 or why != "header or non-numeric row":
                    skipped += 1
                    reasons[why] = reasons.get(why, 0) + 1
                continue
            name = label.strip()
            if name in mapping:
                name = mapping[name]
            elif name.casefold() in folded:
                name = folded[name.casefold()]
            elif mapping:
                unmapped[name] = unmapped.get(name, 0) + 1
            hand = {
                "label": name,
                "landmarks": [[at(i, c) for c in range(3)] for i in range(21)],
                "source": os.path.basename(a.csv),
                "row": n,
            }
            if size:
                hand["image_width"], hand["image_height"] = size
            out.write(json.dumps(hand, separators=(",", ":")) + "\n")
            written += 1
    os.replace(a.output + ".tmp", a.output)
    print(f"{a.output}: {written} hands, {skipped} rows skipped", file=sys.stderr)
    for why, k in sorted(reasons.items()):
        print(f"  {k} rows: {why}", file=sys.stderr)
    if unmapped:
        names = ", ".join(f"{k} ({v})" for k, v in sorted(unmapped.items()))
        print(f"  labels no --labels entry names, written as they are: {names}", file=sys.stderr)


if __name__ == "__main__":
    main()
