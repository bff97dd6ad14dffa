#!/usr/bin/env python3
"""A tiny test video with no hand: FRAMES frames at 10 fps, 160x120, of a grey square moving
right on a dark background (MJPG). For the tests of the camera tools (the bridge, the
browser's MediaPipe).

    python3 tools/tiny_video.py OUT.avi FRAMES

Needs OpenCV and numpy (installed with mediapipe: tools/requirements.txt). Exit 2 on a
usage error or when the video cannot be written.
"""
import sys


def main(argv):
    if len(argv) != 2 or not argv[1].isdigit() or int(argv[1]) < 1:
        print("usage: tiny_video.py OUT.avi FRAMES", file=sys.stderr)
        sys.exit(2)
    import cv2
    import numpy as np
    w = cv2.VideoWriter(argv[0], cv2.VideoWriter_fourcc(*"MJPG"), 10, (160, 120))
    if not w.isOpened():
        print(f"tiny_video.py: cannot write {argv[0]}", file=sys.stderr)
        sys.exit(2)
    for i in range(int(argv[1])):
        f = np.full((120, 160, 3), 40, np.uint8)
        f[30:60, 10 + 8 * i:40 + 8 * i] = 200
        w.write(f)
    w.release()


if __name__ == "__main__":
    main(sys.argv[1:])
