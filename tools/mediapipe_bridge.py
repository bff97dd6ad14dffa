#!/usr/bin/env python3
"""A camera or a video file -> MediaPipe hand landmarks on stdout, for `gesturec live`.

    python3 tools/mediapipe_bridge.py --camera 0 | gesturec live --scene my_scene.json
    python3 tools/mediapipe_bridge.py --video clip.mp4 --format session | gesturec live --format text

Output (one JSON object per line, flushed per frame, one line for every frame
read, hands or not):

* ``--format mediapipe`` (default): MediaPipe HandLandmarker results with the
  Python Tasks API field names that gesturec's session reader accepts
  (docs/session.md, "MediaPipe HandLandmarker results"): ``timestamp_ms``,
  ``hand_landmarks`` (per hand 21 ``{x, y, z}``, image-normalised),
  ``hand_world_landmarks`` (metres) and ``handedness``. A frame without a hand
  is ``{"timestamp_ms": ..., "hand_landmarks": [], ...}`` (an empty frame for
  gesturec, not an error). MediaPipe lines carry no image size: the bridge
  prints ``--image-size WxH`` for gesturec on stderr; give it to ``gesturec
  live`` for a non-square image (aspect-ratio correction).
* ``--format session``: a gesturec-session (``"frame": "image"``) whose header
  line carries ``image_width`` / ``image_height``, so gesturec corrects the
  aspect ratio with no flag; then ``{"t": s, "hands": [...]}`` per frame.

Uses ``mediapipe==0.10.14`` (tools/requirements.txt): its wheel bundles the
hand models, and ``mp.solutions.hands`` runs offline. Exit codes: 0 at the end
of the video (or on Ctrl-C / a closed pipe), 2 when the camera or file cannot be
opened or mediapipe is missing.
"""

import argparse
import json
import signal
import sys
import time


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    src = p.add_mutually_exclusive_group(required=True)
    src.add_argument("--camera", type=int, metavar="N", help="camera index (OpenCV), e.g. 0")
    src.add_argument("--video", metavar="FILE", help="a video file")
    p.add_argument("--fps", type=float, default=None,
                   help="frames per second to process: a camera is asked for this rate and throttled to it; "
                        "a video is subsampled to it (default: the camera's or the video's own rate)")
    p.add_argument("--mirror", action="store_true", help="flip the image left-right first (selfie view)")
    p.add_argument("--max-hands", type=int, default=2, help="most hands to detect (default 2; TEN and UNDO need two)")
    p.add_argument("--format", choices=["mediapipe", "session"], default="mediapipe",
                   help="mediapipe: HandLandmarker result lines (default); session: gesturec-session with the image size in the header")
    p.add_argument("--realtime", action="store_true",
                   help="video only: write frames no faster than the video plays (to watch `gesturec live` follow it)")
    p.add_argument("--max-frames", type=int, default=None, help="stop after this many frames")
    p.add_argument("--min-detection-confidence", type=float, default=0.5)
    p.add_argument("--min-tracking-confidence", type=float, default=0.5)
    p.add_argument("--model-complexity", type=int, choices=[0, 1], default=1,
                   help="1: the full landmark model (default; the one the real-hand figures are measured with); "
                        "0: the lite model, faster, but its depth runs about 1.5x deeper (docs/monitor.md)")
    return p.parse_args(argv)


def fail(msg):
    print(f"mediapipe_bridge: {msg}", file=sys.stderr)
    sys.exit(2)


def landmark_list(lms, nd=6):
    return [{"x": round(l.x, nd), "y": round(l.y, nd), "z": round(l.z, nd)} for l in lms.landmark]


def handedness_list(h):
    out = []
    for c in h.classification:
        out.append({"score": round(c.score, 4), "index": c.index, "category_name": c.label, "display_name": c.label})
    return out


def mediapipe_line(ms, res):
    hands = res.multi_hand_landmarks or []
    worlds = res.multi_hand_world_landmarks or []
    cats = res.multi_handedness or []
    return {
        "timestamp_ms": ms,
        "hand_landmarks": [landmark_list(h) for h in hands],
        "hand_world_landmarks": [landmark_list(w) for w in worlds],
        "handedness": [handedness_list(c) for c in cats],
    }


def session_line(ms, res):
    hands = []
    cats = res.multi_handedness or []
    for i, h in enumerate(res.multi_hand_landmarks or []):
        hand = {"landmarks": [[round(l.x, 6), round(l.y, 6), round(l.z, 6)] for l in h.landmark]}
        if i < len(cats) and cats[i].classification:
            c = cats[i].classification[0]
            hand["handedness"] = c.label
            hand["score"] = round(c.score, 4)
        hands.append(hand)
    return {"t": round(ms / 1000.0, 4), "hands": hands}


def main(argv=None):
    args = parse_args(sys.argv[1:] if argv is None else argv)
    try:
        import cv2
        import mediapipe as mp
    except ImportError as e:
        fail(f"{e}; install with: pip install -r tools/requirements.txt")
    # A closed pipe (gesturec stopped) ends the bridge quietly.
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)

    cap = cv2.VideoCapture(args.camera if args.camera is not None else args.video)
    if not cap.isOpened():
        fail(f"cannot open {'camera %d' % args.camera if args.camera is not None else args.video}")
    if args.camera is not None and args.fps:
        cap.set(cv2.CAP_PROP_FPS, args.fps)
    src_fps = cap.get(cv2.CAP_PROP_FPS) or 0.0
    if not (src_fps > 0 and src_fps < 1000):
        src_fps = args.fps or 30.0
    width = int(cap.get(cv2.CAP_PROP_FRAME_WIDTH))
    height = int(cap.get(cv2.CAP_PROP_FRAME_HEIGHT))

    out = sys.stdout
    if width > 0 and height > 0:
        print(f"mediapipe_bridge: image {width}x{height}, {src_fps:g} fps; "
              f"for MediaPipe lines give gesturec --image-size {width}x{height}", file=sys.stderr)
    if args.format == "session":
        header = {"format": "gesturec-session", "version": 1, "frame": "image",
                  "source": "tools/mediapipe_bridge.py", "generator": f"mediapipe {mp.__version__}"}
        if width > 0 and height > 0:
            header["image_width"] = width
            header["image_height"] = height
        if args.fps or src_fps:
            header["fps"] = args.fps or src_fps
        out.write(json.dumps(header) + "\n")
        out.flush()

    hands = mp.solutions.hands.Hands(
        static_image_mode=False,
        max_num_hands=args.max_hands,
        model_complexity=args.model_complexity,
        min_detection_confidence=args.min_detection_confidence,
        min_tracking_confidence=args.min_tracking_confidence,
    )
    step = 1
    if args.video is not None and args.fps and args.fps < src_fps:
        step = max(1, round(src_fps / args.fps))
    start = time.monotonic()
    index = 0
    written = 0
    last_ms = -1
    try:
        while True:
            ok, image = cap.read()
            if not ok:
                break
            index += 1
            if (index - 1) % step:
                continue
            if args.video is not None:
                ms = int(round((index - 1) * 1000.0 / src_fps))
                if args.realtime:
                    delay = start + ms / 1000.0 - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
            else:
                if args.fps:
                    due = start + written / args.fps
                    now = time.monotonic()
                    if now < due:
                        continue
                ms = int(round((time.monotonic() - start) * 1000.0))
            ms = max(ms, last_ms)
            last_ms = ms
            if args.mirror:
                image = cv2.flip(image, 1)
            rgb = cv2.cvtColor(image, cv2.COLOR_BGR2RGB)
            res = hands.process(rgb)
            line = mediapipe_line(ms, res) if args.format == "mediapipe" else session_line(ms, res)
            out.write(json.dumps(line, separators=(",", ":")) + "\n")
            out.flush()
            written += 1
            if args.max_frames is not None and written >= args.max_frames:
                break
    except KeyboardInterrupt:
        pass
    finally:
        hands.close()
        cap.release()
    print(f"mediapipe_bridge: {written} frames written", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
