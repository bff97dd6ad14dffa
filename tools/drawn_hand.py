#!/usr/bin/env python3
"""A drawn open hand that the real MediaPipe finds: an image, or a video of the hand held
still, for the tests of the camera tools (tools/photo_hands.py, tools/mediapipe_bridge.py)
from pixels to gesturec's poses and tokens, with no photograph of a person in the
repository.

    python3 tools/drawn_hand.py OUT.png                 # one image (any extension OpenCV writes)
    python3 tools/drawn_hand.py OUT.avi --frames 20     # 20 frames at 10 fps (MJPG)

The drawing: a right hand, palm to the camera, fingers up and a little apart, thumb out
to the side, shaded by the distance from its outline, on a grey noisy background,
480x480 (`--size WxH`; the hand scales with the smaller side). In a video the hand drifts
a few pixels from frame to frame, as a held hand does. MediaPipe 0.10.14 (`mp.solutions.hands`,
full model) finds it in static-image and tracking mode, and gesturec calls it `palm`.
Deterministic (`--seed`). Needs OpenCV and numpy (installed with mediapipe:
tools/requirements.txt). Exit 2 on a usage error or when OUT cannot be written.
"""
import argparse
import sys


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("out", metavar="OUT", help="an image file, or a video file ending in .avi")
    p.add_argument("--frames", type=int, default=1, help="video: number of frames (default 1)")
    p.add_argument("--fps", type=float, default=10.0, help="video: frames per second (default 10)")
    p.add_argument("--size", default="480x480", help="image width x height in pixels (default 480x480)")
    p.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
    a = p.parse_args(argv)
    try:
        w, h = (int(v) for v in a.size.lower().split("x"))
    except ValueError:
        p.error(f"--size must be WxH, e.g. 640x480, not {a.size!r}")
    if not (64 <= w <= 4096 and 64 <= h <= 4096):
        p.error(f"--size {a.size}: each side must be 64..4096 pixels")
    if a.frames < 1 or a.fps <= 0:
        p.error("--frames must be at least 1 and --fps positive")
    a.width, a.height = w, h
    return a


def draw(cv2, np, width, height, rng, dx=0.0, dy=0.0):
    """The drawn hand, offset by (dx, dy) pixels, as a BGR image."""
    img = np.empty((height, width, 3), np.float32)
    img[:] = (185, 195, 200)
    img += rng.normal(0, 6, img.shape)
    mask = np.zeros((height, width), np.uint8)
    s = min(width, height) / 480 * 1.1
    cx, cy = width / 2 + dx, height / 2 + 120 * s + dy

    def at(x, y):
        return int(round(cx + s * x)), int(round(cy + s * y))

    # The palm and the wrist (units: pixels of a 480-pixel image, y down).
    palm = [(-45, 0), (-62, -40), (-60, -95), (-40, -120), (45, -118), (60, -95), (55, -30), (35, 5)]
    cv2.fillPoly(mask, [np.array([at(*q) for q in palm])], 255)
    cv2.fillPoly(mask, [np.array([at(-45, 0), at(35, 5), at(40, 140), at(-50, 140)])], 255)
    # Index to pinky: knuckle, angle from vertical (degrees), bone lengths, radius.
    fingers = [
        ((-38, -115), -10, (45, 30, 25), 13.0),
        ((-12, -122), -3, (50, 32, 27), 13.5),
        ((14, -120), 4, (47, 30, 25), 13.0),
        ((40, -110), 13, (38, 24, 21), 11.0),
    ]

    def chain(start, dirs, radius):
        p = np.array(start, float)
        for d, length in dirs:
            q = p + np.array(d) * length
            cv2.line(mask, at(*p), at(*q), 255, max(1, int(2 * radius * s)))
            cv2.circle(mask, at(*q), max(1, int(radius * s)), 255, -1)
            p = q

    for base, angle, lengths, radius in fingers:
        a = np.radians(angle)
        d = (np.sin(a), -np.cos(a))
        chain(base, [(d, length) for length in lengths], radius)
    chain((-50, -20), [((-0.6, -0.8), 40), ((-0.5, -0.87), 32), ((-0.4, -0.92), 26)], 15)
    m = cv2.GaussianBlur(mask.astype(np.float32) / 255, (9, 9), 0)
    dist = cv2.distanceTransform(mask, cv2.DIST_L2, 5)
    dist = np.sqrt(dist / (dist.max() + 1e-6))
    skin = np.empty_like(img)
    for c, (lo, hi) in enumerate([(95, 150), (120, 175), (170, 225)]):
        skin[..., c] = lo + (hi - lo) * dist
    skin += rng.normal(0, 4, img.shape)
    out = img * (1 - m[..., None]) + skin * m[..., None]
    return np.clip(out, 0, 255).astype(np.uint8)


def main(argv):
    a = parse_args(argv)
    try:
        import cv2
        import numpy as np
    except ImportError as e:
        print(f"drawn_hand.py: {e}: pip install -r tools/requirements.txt", file=sys.stderr)
        return 2
    rng = np.random.default_rng(a.seed)
    if a.out.lower().endswith(".avi"):
        w = cv2.VideoWriter(a.out, cv2.VideoWriter_fourcc(*"MJPG"), a.fps, (a.width, a.height))
        if not w.isOpened():
            print(f"drawn_hand.py: cannot write {a.out}", file=sys.stderr)
            return 2
        for i in range(a.frames):
            w.write(draw(cv2, np, a.width, a.height, rng, dx=3 * np.sin(i / 3), dy=2 * np.cos(i / 4)))
        w.release()
        return 0
    if a.frames != 1:
        print("drawn_hand.py: --frames needs a video (OUT ending in .avi)", file=sys.stderr)
        return 2
    try:
        ok = cv2.imwrite(a.out, draw(cv2, np, a.width, a.height, rng))
    except cv2.error as e:
        ok = False
        print(f"drawn_hand.py: {e}", file=sys.stderr)
    if not ok:
        print(f"drawn_hand.py: cannot write {a.out} (an image extension OpenCV knows: .png, .jpg, ...)", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
