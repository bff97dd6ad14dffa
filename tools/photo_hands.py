#!/usr/bin/env python3
"""Photographs of hands -> labelled hands for `gesturec eval-real`, through the real MediaPipe.

    python3 tools/photo_hands.py photos/ -o hands.jsonl      # photos/LABEL/*.jpg, as HaGRID is laid out
    python3 tools/photo_hands.py shots/*.jpg --label thumb_up -o ups.jsonl
    gesturec eval-real hands.jsonl

To measure the pose classifier on your own people's hands: photograph each pose in a
folder named after it (gesturec's names, `point`, `two`, ..., `oov:NAME` for shapes that are
none of the poses, or another dataset's class names that `eval-real` reads through its
alias table: HaGRID's `like`, `stop_inverted`, `no_gesture`, ...; docs/model.md, "Real
hands"), run this, then `gesturec eval-real` on the output.

Each ROOT is a folder, walked recursively in sorted order (files with an image extension:
.jpg .jpeg .png .bmp .webp .tif .tiff, any case), or one image file. An image's label is
the name of the folder it lies in, or `--label`. Every image goes through
`mp.solutions.hands.Hands(static_image_mode=True, max_num_hands=2, model_complexity=1)`
(MediaPipe 0.10.14, whose wheel bundles the models and runs offline: the settings of
gesturec's development set). `--hand largest` (default) keeps, per image, the hand that
covers the most pixels (a photo of one person's gesture shows that hand largest);
`--hand all` keeps every hand found, numbered in `hand`.

Output: one JSON line per hand, the format `eval-real` reads (docs/model.md):
`source`, `image` (the path below ROOT's parent, so its folder is the label's),
`label`, `image_width`, `image_height`, `handedness` and `handedness_score` (MediaPipe's,
as it gives them), `hand`, `landmarks` (21 [x, y, z], image-normalised) and
`world_landmarks` (metres). Written through a temporary file beside OUT, so an
interrupted run leaves no half file (and a run that finds no hand leaves OUT as it was);
OUT may not be one of the images.

Skipped and counted (stderr, the first five named): files that are not readable
images, files larger than `--max-bytes` (default 64 MiB), images of more than
`--max-pixels` (default 50 million; OpenCV refuses them before decoding, so a small file
holding a huge image cannot exhaust memory), and images in which MediaPipe finds no hand. Exit codes: 0 when at least
one hand was written; 1 when no image gave a hand (nothing for eval-real to score);
2 on a usage or I/O error (a missing ROOT, mediapipe not installed, OUT not writable).
"""
import argparse
import json
import os
import sys
import tempfile

EXTENSIONS = {".jpg", ".jpeg", ".png", ".bmp", ".webp", ".tif", ".tiff"}


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("roots", nargs="+", metavar="ROOT", help="folders of photos (LABEL/*.jpg) or image files")
    p.add_argument("-o", "--output", required=True, metavar="OUT", help="labelled hands, JSON lines")
    p.add_argument("--label", default=None, help="the label of every image (default: its folder's name)")
    p.add_argument("--hand", choices=["largest", "all"], default="largest",
                   help="largest: per image the hand covering the most pixels (default); all: every hand found")
    p.add_argument("--source", default=None, help="the `source` field (default: ROOT's name)")
    p.add_argument("--model-complexity", type=int, choices=[0, 1], default=1,
                   help="1: MediaPipe's full landmark model (default, as the development set); 0: lite")
    p.add_argument("--min-detection-confidence", type=float, default=0.5)
    p.add_argument("--max-bytes", type=int, default=64 << 20, help="larger files are skipped (default 64 MiB)")
    p.add_argument("--max-pixels", type=int, default=50_000_000,
                   help="images with more pixels are skipped (default 50 million)")
    a = p.parse_args(argv)
    if a.label is not None and not a.label.strip():
        p.error("--label must not be empty")
    if not 0.0 <= a.min_detection_confidence <= 1.0:
        p.error("--min-detection-confidence must lie in 0..1")
    return a


def fail(msg):
    print(f"photo_hands.py: {msg}", file=sys.stderr)
    return 2


def images_of(root):
    """(path, image path as written, folder label) of every image below ROOT, sorted."""
    if os.path.isfile(root):
        folder = os.path.basename(os.path.dirname(os.path.abspath(root)))
        shown = os.path.join(folder, os.path.basename(root))
        return [(root, shown, folder)]
    base = os.path.dirname(os.path.abspath(root).rstrip(os.sep))
    out = []
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames.sort()
        for f in sorted(filenames):
            if os.path.splitext(f)[1].lower() in EXTENSIONS:
                path = os.path.join(dirpath, f)
                shown = os.path.relpath(os.path.abspath(path), base)
                out.append((path, shown, os.path.basename(os.path.abspath(dirpath))))
    return out


class Skips:
    """Counts of skipped images by reason, the first five named."""

    def __init__(self):
        self.counts = {}
        self.first = []

    def add(self, reason, path):
        self.counts[reason] = self.counts.get(reason, 0) + 1
        if len(self.first) < 5:
            self.first.append(f"{path}: {reason}")

    def total(self):
        return sum(self.counts.values())


def hand_lines(result, width, height, mode):
    """(index, landmarks, world, handedness, score) of the hands to keep."""
    found = []
    for i, lm in enumerate(result.multi_hand_landmarks or []):
        xs = [p.x * width for p in lm.landmark]
        ys = [p.y * height for p in lm.landmark]
        area = (max(xs) - min(xs)) * (max(ys) - min(ys))
        world = None
        if result.multi_hand_world_landmarks and i < len(result.multi_hand_world_landmarks):
            world = [[p.x, p.y, p.z] for p in result.multi_hand_world_landmarks[i].landmark]
        side, score = None, None
        if result.multi_handedness and i < len(result.multi_handedness):
            c = result.multi_handedness[i].classification[0]
            side, score = c.label, round(float(c.score), 4)
        found.append((area, i, [[p.x, p.y, p.z] for p in lm.landmark], world, side, score))
    if mode == "largest" and found:
        found = [max(found, key=lambda h: h[0])]
    return [h[1:] for h in found]


def main(argv):
    a = parse_args(argv)
    for r in a.roots:
        if not os.path.exists(r):
            return fail(f"{r}: no such file or folder")
    jobs = []
    for r in a.roots:
        source = a.source or os.path.basename(os.path.abspath(r).rstrip(os.sep))
        jobs.extend((path, shown, a.label or folder, source) for path, shown, folder in images_of(r))
    out_abs = os.path.abspath(a.output)
    if any(os.path.abspath(j[0]) == out_abs for j in jobs):
        return fail(f"{a.output} is one of the images: give another OUT")
    if not jobs:
        print(f"photo_hands.py: no images ({', '.join(sorted(EXTENSIONS))}) below {' '.join(a.roots)}", file=sys.stderr)
        return 1
    # OpenCV refuses to decode images over this many pixels (a small file can hold a huge
    # image): the --max-pixels bound holds before any pixel is allocated.
    os.environ["OPENCV_IO_MAX_IMAGE_PIXELS"] = str(a.max_pixels)
    try:
        import cv2
        import mediapipe as mp
    except ImportError as e:
        return fail(f"{e}: pip install -r tools/requirements.txt")
    out_dir = os.path.dirname(out_abs)
    try:
        fd, tmp = tempfile.mkstemp(prefix=".photo_hands.", suffix=".tmp", dir=out_dir)
    except OSError as e:
        return fail(f"cannot write beside {a.output}: {e.strerror}")
    skips = Skips()
    hands = 0
    per_label = {}
    try:
        with os.fdopen(fd, "w") as out, mp.solutions.hands.Hands(
            static_image_mode=True,
            max_num_hands=2,
            model_complexity=a.model_complexity,
            min_detection_confidence=a.min_detection_confidence,
        ) as tracker:
            for k, (path, shown, label, source) in enumerate(jobs):
                try:
                    size = os.path.getsize(path)
                except OSError as e:
                    skips.add(f"cannot read ({e.strerror})", path)
                    continue
                if size > a.max_bytes:
                    skips.add(f"larger than --max-bytes {a.max_bytes}", path)
                    continue
                try:
                    img = cv2.imread(path, cv2.IMREAD_COLOR)
                except cv2.error:
                    skips.add(f"more than --max-pixels {a.max_pixels}", path)
                    continue
                if img is None:
                    skips.add("not an image OpenCV can read", path)
                    continue
                height, width = img.shape[:2]
                result = tracker.process(cv2.cvtColor(img, cv2.COLOR_BGR2RGB))
                found = hand_lines(result, width, height, a.hand)
                if not found:
                    skips.add("no hand found", path)
                    continue
                for index, lm, world, side, score in found:
                    line = {"source": source, "image": shown.replace(os.sep, "/"), "label": label,
                            "image_width": width, "image_height": height,
                            "handedness": side, "handedness_score": score, "hand": index,
                            "landmarks": lm}
                    if world is not None:
                        line["world_landmarks"] = world
                    out.write(json.dumps(line) + "\n")
                    hands += 1
                    per_label[label] = per_label.get(label, 0) + 1
                if (k + 1) % 100 == 0:
                    print(f"photo_hands.py: {k + 1}/{len(jobs)} images", file=sys.stderr, flush=True)
        if hands:
            os.replace(tmp, a.output)
        else:
            os.unlink(tmp)
    except KeyboardInterrupt:
        os.unlink(tmp)
        return fail("interrupted: nothing written")
    except OSError as e:
        if os.path.exists(tmp):
            os.unlink(tmp)
        return fail(f"cannot write {a.output}: {e.strerror}")
    labels = ", ".join(f"{k} {v}" for k, v in sorted(per_label.items()))
    print(f"photo_hands.py: {len(jobs)} images, {hands} hands written, {skips.total()} images skipped"
          + (f" ({labels})" if labels else ""), file=sys.stderr)
    for reason, n in sorted(skips.counts.items()):
        print(f"  {n} image{'s' if n != 1 else ''}: {reason}", file=sys.stderr)
    for s in skips.first:
        print(f"  e.g. {s}", file=sys.stderr)
    if hands == 0:
        print(f"photo_hands.py: no image gave a hand: nothing for eval-real to score ({a.output} not written)",
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
