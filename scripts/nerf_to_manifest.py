#!/usr/bin/env python3
"""Converts a NeRF / instant-ngp `transforms.json` into a locbench manifest v1.

    python3 scripts/nerf_to_manifest.py TRANSFORMS_JSON OUT_DIR [--test-every 8] [--scale S]

Writes OUT_DIR/poses.csv (`image,split,x,y,z,qw,qx,qy,qz`, camera-to-world with OpenCV
camera axes, w >= 0), OUT_DIR/camera.toml (`width, height, fx, fy, cx, cy`, and `k1, k2, p1,
p2` when the file has them) and the images, then checks nothing else: run
`bench data import --format manifest OUT_DIR` to validate the result.

- Poses. A NeRF `transform_matrix` is camera-to-world with OpenGL camera axes (x right, y up,
  z backwards); locbench's are OpenCV's (x right, y down, z forward), so the matrix's second
  and third columns are negated (R_cv = R_gl diag(1, -1, -1)); the camera centre stays. The
  world frame is the file's (instant-ngp's colmap2nerf.py recentres and rescales COLMAP's
  model, so its unit is not a metre unless the file says otherwise).
- Frames whose image is missing are skipped with a warning (instant-ngp's fox ships 50 of the
  67 images its transforms.json names).
- Splits. The frames that remain, sorted by image path, are numbered from 0; frame i is `test`
  when i % TEST_EVERY == 0 (LLFF's and NeRF's usual hold-out, `llffhold = 8`), else `train`.
- Images. With `--scale 1` (default) each image is copied as it is. With another scale (e.g.
  0.125 for 1/8) it is resized with PIL's antialiased bilinear filter to
  round(w * S) x round(h * S) and written as PNG (lossless, so that every reader sees the same
  pixels); the intrinsics follow: fx, fy by the scale of each axis, cx, cy about pixel centres
  ((c + 0.5) s - 0.5); the distortion coefficients (normalized coordinates) stay.

Needs numpy and, for `--scale` other than 1, PIL (`pip install numpy pillow`).
"""

import argparse
import json
import math
import shutil
import sys
from pathlib import Path

import numpy as np


def quaternion_wxyz(r):
    """A unit quaternion (w, x, y, z) with w >= 0 of a 3 x 3 rotation (Shepperd's method on the
    nearest rotation, so a matrix a little off orthonormal still gives a unit quaternion)."""
    u, _, vt = np.linalg.svd(r)
    r = u @ vt
    if np.linalg.det(r) < 0:
        raise ValueError("the rotation part is a reflection (determinant < 0)")
    t = np.trace(r)
    m = r
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [(m[2, 1] - m[1, 2]) / s, 0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s]
    elif m[1, 1] > m[2, 2]:
        s = math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 2] - m[2, 0]) / s, (m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[1, 0] - m[0, 1]) / s, (m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    if q[0] < 0:
        q = -q
    return q


def intrinsics(meta, frame, width, height):
    """fx, fy, cx, cy and the distortion of a frame (its own keys first, then the file's)."""

    def get(key):
        if key in frame:
            return float(frame[key])
        if key in meta:
            return float(meta[key])
        return None

    fx, fy = get("fl_x"), get("fl_y")
    if fx is None:
        ax = get("camera_angle_x")
        if ax is None:
            raise ValueError("no focal length: neither fl_x nor camera_angle_x")
        fx = 0.5 * width / math.tan(0.5 * ax)
    if fy is None:
        ay = get("camera_angle_y")
        fy = 0.5 * height / math.tan(0.5 * ay) if ay is not None else fx
    cx, cy = get("cx"), get("cy")
    cx = (width / 2.0) if cx is None else cx
    cy = (height / 2.0) if cy is None else cy
    distortion = {k: get(k) for k in ("k1", "k2", "p1", "p2") if get(k) is not None}
    return fx, fy, cx, cy, distortion


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("transforms", type=Path, help="transforms.json")
    ap.add_argument("out", type=Path, help="output folder (the manifest root)")
    ap.add_argument("--test-every", type=int, default=8,
                    help="frame i (sorted by image path) is test when i %% N == 0 (default 8)")
    ap.add_argument("--scale", type=float, default=1.0,
                    help="image scale, 0 < S <= 1 (default 1: copy; 0.125: 1/8 size, as PNG)")
    args = ap.parse_args()
    if not (0.0 < args.scale <= 1.0):
        sys.exit(f"--scale must be in (0, 1], got {args.scale}")
    if args.test_every < 1:
        sys.exit(f"--test-every must be at least 1, got {args.test_every}")

    meta = json.loads(args.transforms.read_text())
    root = args.transforms.parent
    frames = []
    for f in meta["frames"]:
        rel = f["file_path"]
        path = root / rel
        if not path.is_file() and path.suffix == "":
            for ext in (".png", ".jpg", ".jpeg"):
                if path.with_suffix(ext).is_file():
                    path = path.with_suffix(ext)
                    break
        if not path.is_file():
            print(f"warning: {rel}: no such image, frame skipped", file=sys.stderr)
            continue
        frames.append((rel, path, f))
    if not frames:
        sys.exit("no frame has its image")
    frames.sort(key=lambda t: t[0])

    args.out.mkdir(parents=True, exist_ok=True)
    camera = None
    rows = []
    resized = args.scale != 1.0
    if resized:
        from PIL import Image
    for i, (rel, path, f) in enumerate(frames):
        if resized:
            with Image.open(path) as im:
                im = im.convert("RGB")
                w0, h0 = im.size
                w1, h1 = max(1, round(w0 * args.scale)), max(1, round(h0 * args.scale))
                name = Path(rel).with_suffix(".png").name
                im.resize((w1, h1), Image.BILINEAR).save(args.out / name)
        else:
            name = Path(rel).name
            shutil.copyfile(path, args.out / name)
            if "w" in f or "w" in meta:
                w0, h0 = int(f.get("w", meta.get("w"))), int(f.get("h", meta.get("h")))
            else:
                from PIL import Image
                with Image.open(path) as im:
                    w0, h0 = im.size
            w1, h1 = w0, h0
        fx, fy, cx, cy, dist = intrinsics(meta, f, w0, h0)
        sx, sy = w1 / w0, h1 / h0
        cam = {
            "width": w1,
            "height": h1,
            "fx": fx * sx,
            "fy": fy * sy,
            "cx": (cx + 0.5) * sx - 0.5,
            "cy": (cy + 0.5) * sy - 0.5,
            **dist,
        }
        if camera is None:
            camera = cam
        elif any(abs(camera[k] - cam.get(k, 0.0)) > 1e-9 for k in camera):
            sys.exit(f"{rel}: another camera than the first frame's; one camera per manifest here")

        m = np.array(f["transform_matrix"], dtype=float)
        r_cv = m[:3, :3] @ np.diag([1.0, -1.0, -1.0])
        q = quaternion_wxyz(r_cv)
        c = m[:3, 3]
        split = "test" if i % args.test_every == 0 else "train"
        rows.append((name, split, *c, *q))

    with open(args.out / "poses.csv", "w") as fh:
        fh.write("image,split,x,y,z,qw,qx,qy,qz\n")
        for name, split, *v in rows:
            fh.write(f"{name},{split}," + ",".join(f"{x:.10f}" for x in v) + "\n")
    lines = [f"width = {camera['width']}", f"height = {camera['height']}"]
    for k in ("fx", "fy", "cx", "cy", "k1", "k2", "p1", "p2"):
        if k in camera:
            lines.append(f"{k} = {camera[k]!r}")
    (args.out / "camera.toml").write_text("\n".join(lines) + "\n")
    n_test = sum(1 for r in rows if r[1] == "test")
    print(f"{len(rows)} frames ({len(rows) - n_test} train, {n_test} test), "
          f"{camera['width']} x {camera['height']} px, to {args.out}")


if __name__ == "__main__":
    main()
