#!/usr/bin/env python3
"""A video through the teaching page's own MediaPipe Hands (the vendored web files, in
headless Chromium) -> MediaPipe HandLandmarker result lines, as tools/mediapipe_bridge.py
writes them for the Python model.

    python3 tools/browser_landmarks.py --video clip.mp4 --model-complexity 1 -o browser.jsonl
    python3 tools/mediapipe_bridge.py --video clip.mp4 > python.jsonl
    python3 tools/compare_landmarks.py browser.jsonl python.jsonl --image-size 720x1280

It answers "does the page see what the Python MediaPipe sees?" (docs/monitor.md, "Which
landmark model"): every frame of the video is decoded with OpenCV and given to
`Hands.send` in order (tracking mode, as the page runs it on a camera), with the
`modelComplexity` asked for, `maxNumHands: 2` and the page's confidences.

Needs: `/usr/bin/chromium` and `/usr/bin/chromedriver` (apt: chromium chromium-driver; or
the programs `CHROMIUM` and `CHROMEDRIVER` name),
OpenCV (`cv2`, installed with mediapipe: tools/requirements.txt), and the vendored files in
crates/gesturec-web/web/mediapipe/. Uses only the standard library otherwise (WebDriver
over HTTP). Chromium runs with SwiftShader (`--use-gl=swiftshader`), the CPU emulation of
a GPU: about 1 s a frame for the lite model and 10 s for the full one on a 2-core machine,
so `--max-frames` is worth giving for the full model. Exit codes: 0 ok, 2 a missing
program, file or an error in the page. Writes through a temporary file; refuses `-o`
naming the video.
"""

import argparse
import functools
import http.server
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENDORED = os.path.join(ROOT, "crates", "gesturec-web", "web", "mediapipe")

PAGE = """<!doctype html><html><body><script src="hands.js"></script><script>
window.results = []; window.done = false; window.err = null;
async function run(n, complexity) {
  try {
    const hands = new Hands({ locateFile: (f) => f });
    hands.setOptions({ maxNumHands: 2, modelComplexity: complexity,
                       minDetectionConfidence: 0.5, minTrackingConfidence: 0.5 });
    let last = null;
    hands.onResults((r) => { last = r; });
    for (let i = 0; i < n; i++) {
      const img = new Image();
      img.src = 'frame' + i + '.png';
      await img.decode();
      last = null;
      await hands.send({ image: img });
      const r = last || {};
      window.results.push({
        lm: (r.multiHandLandmarks || []).map((h) => h.map((p) => [p.x, p.y, p.z])),
        wl: (r.multiHandWorldLandmarks || []).map((h) => h.map((p) => [p.x, p.y, p.z])),
        hd: (r.multiHandedness || []).map((h) => [h.label, h.score]),
      });
    }
  } catch (e) { window.err = String(e); }
  window.done = true;
}
</script></body></html>
"""


def fail(msg):
    print(f"browser_landmarks: {msg}", file=sys.stderr)
    sys.exit(2)


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--video", required=True, help="a video file")
    p.add_argument("--model-complexity", type=int, choices=[0, 1], default=1,
                   help="1: the full landmark model (the page's default), 0: the lite one")
    p.add_argument("--max-frames", type=int, default=None, help="stop after this many frames")
    p.add_argument("--timeout", type=float, default=3600.0, help="seconds to wait for the page (default 3600)")
    p.add_argument("-o", "--output", required=True, help="the result lines (JSONL)")
    return p.parse_args(argv)


def frames(video, root, max_frames):
    try:
        import cv2
    except ImportError:
        fail("needs OpenCV (pip install -r tools/requirements.txt)")
    cap = cv2.VideoCapture(video)
    if not cap.isOpened():
        fail(f"cannot open {video}")
    fps = cap.get(cv2.CAP_PROP_FPS) or 30.0
    n = 0
    size = None
    while max_frames is None or n < max_frames:
        ok, img = cap.read()
        if not ok:
            break
        size = (img.shape[1], img.shape[0])
        cv2.imwrite(os.path.join(root, f"frame{n}.png"), img)
        n += 1
    if n == 0:
        fail(f"{video}: no frames")
    return n, fps, size


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def main(argv):
    a = parse_args(argv)
    if os.path.exists(a.output) and os.path.samefile(a.output, a.video):
        fail("-o names the video")
    chromium = os.environ.get("CHROMIUM", "/usr/bin/chromium")
    chromedriver = os.environ.get("CHROMEDRIVER", "/usr/bin/chromedriver")
    for prog in (chromium, chromedriver):
        if not os.path.exists(prog):
            fail(f"needs {prog} (apt-get install -y chromium chromium-driver, or set CHROMIUM / CHROMEDRIVER)")
    model = ["hand_landmark_lite.tflite", "hand_landmark_full.tflite"][a.model_complexity]
    if not os.path.exists(os.path.join(VENDORED, model)):
        fail(f"{VENDORED}/{model} is missing")
    with tempfile.TemporaryDirectory(prefix="gesturec-browser-") as root:
        for f in os.listdir(VENDORED):
            shutil.copy(os.path.join(VENDORED, f), root)
        with open(os.path.join(root, "index.html"), "w") as f:
            f.write(PAGE)
        n, fps, size = frames(a.video, root, a.max_frames)
        class Quiet(http.server.SimpleHTTPRequestHandler):
            def log_message(self, *args):
                pass

        handler = functools.partial(Quiet, directory=root)
        srv = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
        threading.Thread(target=srv.serve_forever, daemon=True).start()
        port = free_port()
        driver = subprocess.Popen([chromedriver, f"--port={port}"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        profile = os.path.join(root, "profile")

        def call(method, path, body=None):
            req = urllib.request.Request(f"http://127.0.0.1:{port}{path}", method=method,
                                         data=None if body is None else json.dumps(body).encode(),
                                         headers={"Content-Type": "application/json"})
            return json.loads(urllib.request.urlopen(req, timeout=120).read())["value"]

        try:
            deadline = time.time() + 20
            while True:
                try:
                    caps = {"goog:chromeOptions": {"binary": chromium, "args": [
                        "--headless=new", "--no-sandbox", "--disable-dev-shm-usage",
                        "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
                        f"--user-data-dir={profile}"]}}
                    sid = call("POST", "/session", {"capabilities": {"alwaysMatch": caps}})["sessionId"]
                    break
                except OSError:
                    if time.time() > deadline:
                        fail("chromedriver did not start")
                    time.sleep(0.2)

            def js(script):
                return call("POST", f"/session/{sid}/execute/sync", {"script": script, "args": []})

            call("POST", f"/session/{sid}/url", {"url": f"http://127.0.0.1:{srv.server_address[1]}/index.html"})
            js(f"run({n}, {a.model_complexity}); return 0")
            t0 = time.time()
            while not js("return window.done"):
                if time.time() - t0 > a.timeout:
                    fail(f"the page did not finish in {a.timeout:.0f} s "
                         f"({js('return window.results.length')} of {n} frames)")
                time.sleep(1.0)
            err = js("return window.err")
            if err:
                fail(f"the page: {err}")
            res = js("return window.results")
            call("DELETE", f"/session/{sid}")
        finally:
            driver.kill()
            driver.wait()
            # Chromium outlives a killed chromedriver: end what runs on this profile.
            subprocess.run(["pkill", "-9", "-f", "--", f"--user-data-dir={profile}"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            srv.shutdown()
        out_dir = os.path.dirname(os.path.abspath(a.output))
        fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".browser_landmarks-")
        with os.fdopen(fd, "w") as f:
            for i, r in enumerate(res):
                f.write(json.dumps({
                    "timestamp_ms": round(i * 1000 / fps),
                    "hand_landmarks": [[{"x": p[0], "y": p[1], "z": p[2]} for p in h] for h in r["lm"]],
                    "hand_world_landmarks": [[{"x": p[0], "y": p[1], "z": p[2]} for p in h] for h in r["wl"]],
                    "handedness": [[{"category_name": lab, "score": sc}] for lab, sc in r["hd"]],
                }) + "\n")
        os.replace(tmp, a.output)
    print(f"browser_landmarks: {len(res)} frames written ({model}, {time.time() - t0:.0f} s in the page); "
          f"give gesturec --image-size {size[0]}x{size[1]}", file=sys.stderr)


if __name__ == "__main__":
    main(sys.argv[1:])
