#!/usr/bin/env python3
"""Looks at a recording the way a reviewer does, and checks what the first look shows.

Serves RECORDING.rrd with the Rerun web viewer of the pinned version (`rerun --web-viewer`,
from the PyPI package rerun-sdk==0.36.3), opens it in headless Chromium with a software
renderer (Debian's `chromium`, driven by the PyPI package `playwright`), waits until it has
loaded, and saves a screenshot beside the recording (`<name>-viewer.png`). Then it checks:

- the designed layout is the one on screen: the titles of the first sequence's views
  ("paths <seq>", "query <seq>", "position error <seq>", "rotation error <seq>"), read from the
  screenshot with tesseract (Debian's `tesseract-ocr`), are there; the viewer's own layout
  names its views after entity paths instead;
- the 3D view is not empty: pixels of the ground truth's colour are inside it.

Exit 0 when both hold, 1 (with the reason) when not.

    python3 scripts/look_at_recording.py reports/smoke/smoke.rrd --sequence medium
"""

import argparse
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time

import numpy as np
from PIL import Image
from playwright.sync_api import sync_playwright

# `record::GT_COLOR` in src/record/mod.rs.
GT_COLOR = np.array([31, 119, 230])
VIEWPORT = (1600, 1000)
# Where the designed layout puts the first sequence's 3D view at this viewport size
# (fractions of width and height): right of the blueprint panel, left of the query image
# and the plots, under the tab bar, above the time panel.
VIEW_3D = (0.125, 0.56, 0.08, 0.84)


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ocr(png):
    """The screenshot's text, lower case, letters and digits only (read at twice the size:
    the viewer's 12 px font is too small for tesseract as it is)."""
    with tempfile.TemporaryDirectory() as tmp:
        big = os.path.join(tmp, "x2.png")
        image = Image.open(png)
        image.resize((image.width * 2, image.height * 2), Image.LANCZOS).save(big)
        # Automatic page segmentation merges a view's title with the plot under it when
        # legend lines come close; sparse-text segmentation reads each title on its own.
        # Both readings are kept.
        texts = [
            subprocess.run(["tesseract", big, "stdout", *psm], capture_output=True, text=True).stdout
            for psm in ([], ["--psm", "11"])
        ]
    return normalized("\n".join(texts))


def normalized(text):
    return "".join(c for c in text.lower() if c.isalnum())


def gt_pixels(png):
    image = np.asarray(Image.open(png).convert("RGB")).astype(int)
    h, w, _ = image.shape
    x0, x1, y0, y1 = VIEW_3D
    view = image[int(y0 * h):int(y1 * h), int(x0 * w):int(x1 * w)]
    return int((np.abs(view - GT_COLOR).max(axis=2) <= 40).sum())


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("recording")
    ap.add_argument("--sequence", default="medium", help="the suite's first sequence")
    ap.add_argument("--screenshot", help="where to save it (default: beside the recording)")
    ap.add_argument("--timeout", type=float, default=150, help="seconds to wait for the viewer")
    ap.add_argument("--min-gt-pixels", type=int, default=300)
    args = ap.parse_args()
    shot = args.screenshot or os.path.splitext(args.recording)[0] + "-viewer.png"
    # The units are left out: tesseract reads "(m)" and "(deg)" unreliably.
    titles = [f"paths {args.sequence}", f"query {args.sequence}",
              f"position error {args.sequence}", f"rotation error {args.sequence}"]

    web, grpc = free_port(), free_port()
    viewer = subprocess.Popen(
        ["rerun", "--web-viewer", "--web-viewer-port", str(web), "--port", str(grpc),
         args.recording],
        env=dict(os.environ, BROWSER="true"), stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        time.sleep(5)
        url = (f"http://127.0.0.1:{web}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{grpc}%2Fproxy")
        with sync_playwright() as p:
            browser = p.chromium.launch(
                executable_path=os.environ.get("CHROMIUM", "/usr/bin/chromium"),
                args=["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                      "--ignore-gpu-blocklist", "--disable-background-networking",
                      "--no-first-run", "--disable-component-update", "--disable-sync"])
            page = browser.new_page(viewport={"width": VIEWPORT[0], "height": VIEWPORT[1]})
            page.goto(url)
            # The software renderer takes tens of seconds to load the viewer and the file:
            # look again until the titles show or time runs out.
            # Loaded: the titles and the ground truth show, the time panel has the `frame`
            # timeline (a file still streaming in has none yet), and nothing moved since the
            # last look.
            start, previous = time.time(), None
            with tempfile.TemporaryDirectory() as tmp:
                probe = os.path.join(tmp, "probe.png")
                while time.time() - start < args.timeout:
                    time.sleep(10)
                    page.screenshot(path=probe)
                    pixels = np.asarray(Image.open(probe).convert("RGB")).astype(int)
                    still = previous is not None and np.abs(pixels - previous).mean() < 0.5
                    previous = pixels
                    text = ocr(probe)
                    found = [t for t in titles if normalized(t) in text]
                    streaming = "hasnotimeline" in text
                    if (len(found) == len(titles) and not streaming and still
                            and gt_pixels(probe) >= args.min_gt_pixels):
                        break
                time.sleep(3)
                page.screenshot(path=shot)
            browser.close()
    finally:
        # `rerun` is a launcher: the viewer server is its child, so stop the whole group.
        os.killpg(viewer.pid, signal.SIGTERM)
        viewer.wait()

    text, pixels = ocr(shot), gt_pixels(shot)
    missing = [t for t in titles if normalized(t) not in text]
    print(f"screenshot: {shot}")
    print(f"view titles found: {[t for t in titles if t not in missing]}; missing: {missing}")
    print(f"ground-truth pixels in the 3D view: {pixels} (at least {args.min_gt_pixels})")
    failures = []
    if missing:
        failures.append("the designed layout is not on screen (view titles missing: "
                        + ", ".join(missing) + ")")
    if pixels < args.min_gt_pixels:
        failures.append(f"the 3D view shows {pixels} ground-truth pixels")
    for f in failures:
        print(f"FAIL: {f}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
