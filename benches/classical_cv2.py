#!/usr/bin/env python3
"""locbench's classical pipeline against a Python peer with OpenCV and scikit-learn, side by side.

Runs `cargo bench --bench classical` for ORB and SIFT with the `pnp` method alone, which prints
the data it rendered (a locbench manifest: poses.csv and camera.toml), locbench's wall time per
query and its figures. Then runs the same steps here, on the same manifest, with the same
settings (locbench's defaults):

- ORB (1000 features, scale 1.2, 8 levels, FAST 20) and SIFT (1000 features) on the grey image,
  a query's keypoints moved into the training camera's pixels where its split has its own
  camera (the atrium's medium and low do);
- a 50-word vocabulary: k-means (one run, at most 100 iterations) on 100,000 descriptors
  sampled from the training images, ORB's unpacked to bits;
- L1-normalized word histograms, the top 3 training images by histogram intersection;
- brute-force 2-NN matching with Lowe's ratio test at 0.8;
- fundamental-matrix RANSAC (OpenCV's USAC_DEFAULT, 1 px, confidence 0.999, 1000 iterations)
  for the inliers;
- a map triangulated between each training image and its 4 nearest training cameras that look
  within 40 degrees of it (fundamental RANSAC inliers, points in front of both cameras with a
  reprojection error under 2 px, the lowest error per keypoint);
- PnP RANSAC (solvePnPRansac on AP3P's samples, 4 px, 1000 iterations, confidence 0.999, at
  least 12 inliers, then solvePnPRefineLM on the inliers) on
  the 2D-3D matches through the retrieved images' map points, the closest descriptor per query
  keypoint.

Both sides are timed as a user runs them: locbench's queries spread over the cores, the peer as
a plain Python loop with OpenCV's own threads. Neither side judges its matches by the ground
truth (locbench's Table 3 columns of right matches and overlap, from the depth images): the peer
has no such step, so the bench times locbench's queries without the depth images. Per query: wall seconds for all queries (their
extraction included) over the number of queries. Prints both, their ratio (peer / locbench;
2.0 or more means locbench takes at most half the peer's time), each side's stage medians
(locbench's on one core while the other core runs another query; the peer's with OpenCV's
threads, so its SIFT extraction uses both cores), and the figures that show the two compute
the same thing: matches and inliers per retrieved image, PnP's share localized and median
position error.

The two RANSACs call OpenCV as locbench does, so that the ratio measures the pipeline and not a
choice of solver. CLASSICAL_PEER_SOLVERS=opencv-defaults gives the peer OpenCV's defaults instead
(FM_RANSAC, EPnP samples with SOLVEPNP_ITERATIVE), what locbench called before 2026-12-24.
CLASSICAL_PEER_THREADS=1 puts the peer's OpenCV on one thread, as each of locbench's queries is,
to tell the OpenCV version's part in the stage medians from the threads'.

OpenCV and scikit-learn are not dependencies of locbench: whoever runs this installs them
(`pip install opencv-python-headless scikit-learn`).

    python3 benches/classical_cv2.py                 # ORB and SIFT, atrium medium
    CLASSICAL_BENCH_FEATURES=orb python3 benches/classical_cv2.py
"""

import csv
import os
import re
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import cv2
import numpy as np
from sklearn.cluster import KMeans

FEATURES = os.environ.get("CLASSICAL_BENCH_FEATURES", "orb,sift").lower().split(",")
OPENCV_DEFAULTS = os.environ.get("CLASSICAL_PEER_SOLVERS", "locbench") == "opencv-defaults"
TRAIN_SPLIT, QUERY_SPLIT = "real", "medium"
WORDS, SAMPLES, KMEANS_ITERATIONS, SEED = 50, 100_000, 100, 2018
TOP_K, RATIO = 3, 0.8
RANSAC_PX, RANSAC_CONFIDENCE, RANSAC_ITERATIONS = 1.0, 0.999, 1000
COVISIBLE, MAX_VIEW_ANGLE_DEG, MAX_REPROJECTION_PX = 4, 40.0, 2.0
PNP_PX, PNP_ITERATIONS, PNP_CONFIDENCE, PNP_MIN_INLIERS = 4.0, 1000, 0.999, 12


def locbench_side():
    """Runs the classical bench; returns the data root and, per feature, its printed figures."""
    env = dict(os.environ, CLASSICAL_BENCH_FEATURES=",".join(FEATURES), CLASSICAL_BENCH_METHODS="pnp")
    command = ["cargo", "bench", "--bench", "classical"]
    print("running", " ".join(command), "(ORB and SIFT, method pnp)", file=sys.stderr)
    out = subprocess.run(command, env=env, check=True, capture_output=True, text=True).stdout
    sys.stderr.write(out)
    root = Path(re.search(r"^data: (.+)$", out, re.M).group(1))
    figures = {}
    for line in out.splitlines():
        m = re.match(r"^(\w+) per query: (.*)$", line)
        if m:
            figures[m.group(1).lower()] = {k: float(v) for k, v in re.findall(r"(\w+)=([-\d.e+na]+)", m.group(2))}
    return root, figures


def intrinsics(camera):
    k = np.array([[camera["fx"], 0, camera["cx"]], [0, camera["fy"], camera["cy"]], [0, 0, 1.0]])
    return k, np.array([camera.get(n, 0.0) for n in ("k1", "k2", "p1", "p2")])


def read_manifest(root):
    """The main camera, the cameras of splits taken with their own ([splits.<name>]), frames."""
    camera = tomllib.loads((root / "camera.toml").read_text())
    cameras = {name: intrinsics(c) for name, c in camera.get("splits", {}).items()}
    frames = []
    with open(root / "poses.csv") as f:
        for row in csv.DictReader(f):
            c = np.array([float(row[n]) for n in "xyz"])
            q = [float(row[n]) for n in ("qw", "qx", "qy", "qz")]
            frames.append((row["image"], row["split"], c, rotation(q)))
    return intrinsics(camera), cameras, frames


def rotation(q):
    w, x, y, z = np.array(q) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def detector(name):
    if name == "orb":
        return cv2.ORB_create(1000, 1.2, 8, 31, 0, 2, cv2.ORB_HARRIS_SCORE, 31, 20), cv2.NORM_HAMMING
    return cv2.SIFT_create(1000, 3, 0.04, 10.0, 1.6), cv2.NORM_L2


def extract(det, root, image):
    grey = cv2.imread(str(root / image), cv2.IMREAD_GRAYSCALE)
    keypoints, descriptors = det.detectAndCompute(grey, None)
    points = np.array([kp.pt for kp in keypoints], dtype=np.float64).reshape(-1, 2)
    return points, descriptors


def as_rows(descriptors):
    if descriptors.dtype == np.uint8:
        return np.unpackbits(descriptors, axis=1, bitorder="little").astype(np.float64)
    return descriptors.astype(np.float64)


def histogram(kmeans, descriptors):
    if descriptors is None or len(descriptors) == 0:
        return np.zeros(WORDS)
    h = np.bincount(kmeans.predict(as_rows(descriptors)), minlength=WORDS).astype(np.float64)
    return h / h.sum()


def match(matcher, query, train):
    if query is None or train is None or len(query) < 2 or len(train) < 2:
        return []
    return [p[0] for p in matcher.knnMatch(query, train, k=2) if len(p) == 2 and p[0].distance < RATIO * p[1].distance]


def fundamental_inliers(p1, p2):
    if len(p1) < 8:
        return None
    method = cv2.FM_RANSAC if OPENCV_DEFAULTS else cv2.USAC_DEFAULT
    _, mask = cv2.findFundamentalMat(p1, p2, method, RANSAC_PX, RANSAC_CONFIDENCE, RANSAC_ITERATIONS)
    return None if mask is None else mask.ravel().astype(bool)


def view_angle_deg(r1, r2):
    return np.degrees(np.arccos(np.clip((np.trace(r1.T @ r2) - 1) / 2, -1, 1)))


def projection(k, c, r):
    return k @ np.hstack([r.T, (-r.T @ c)[:, None]])


def reprojection(k, c, r, x, observed):
    cam = (x - c) @ r
    uv = cam[:, :2] / cam[:, 2:3] * [k[0, 0], k[1, 1]] + [k[0, 2], k[1, 2]]
    return np.linalg.norm(uv - observed, axis=1), cam[:, 2]


def build_map(k, train, features, matcher):
    """Per training image, per keypoint, a world point or None (see the module doc)."""
    best = [dict() for _ in train]
    for i, (_, _, ci, ri) in enumerate(train):
        neighbours = sorted(
            (np.linalg.norm(cj - ci), j)
            for j, (_, _, cj, rj) in enumerate(train)
            if j != i and view_angle_deg(ri, rj) < MAX_VIEW_ANGLE_DEG and np.linalg.norm(cj - ci) > 0.05
        )
        for _, j in neighbours[:COVISIBLE]:
            m = match(matcher, features[i][1], features[j][1])
            p1 = np.array([features[i][0][x.queryIdx] for x in m]).reshape(-1, 2)
            p2 = np.array([features[j][0][x.trainIdx] for x in m]).reshape(-1, 2)
            inliers = fundamental_inliers(p1, p2)
            if inliers is None or not inliers.any():
                continue
            cj, rj = train[j][2], train[j][3]
            h = cv2.triangulatePoints(projection(k, ci, ri), projection(k, cj, rj), p1[inliers].T, p2[inliers].T)
            x = (h[:3] / h[3]).T
            e1, z1 = reprojection(k, ci, ri, x, p1[inliers])
            e2, z2 = reprojection(k, cj, rj, x, p2[inliers])
            error = np.maximum(e1, e2)
            for mi, xi, err, front in zip(np.flatnonzero(inliers), x, error, (z1 > 0) & (z2 > 0)):
                q = m[mi].queryIdx
                if front and err < MAX_REPROJECTION_PX and (q not in best[i] or err < best[i][q][1]):
                    best[i][q] = (xi, err)
    return best


def peer(root, name, figures_out):
    (k, dist), cameras, frames = read_manifest(root)
    assert np.all(dist == 0), "the peer's map assumes training images without distortion"
    # Queries may come from another camera: their keypoints move into the main camera's pixels
    # (undistorted with theirs), as locbench moves them.
    query_camera = cameras.get(QUERY_SPLIT)
    train = [f for f in frames if f[1] == TRAIN_SPLIT]
    queries = [f for f in frames if f[1] == QUERY_SPLIT]
    det, norm = detector(name)
    matcher = cv2.BFMatcher(norm, crossCheck=False)

    start = time.perf_counter()
    features = [extract(det, root, f[0]) for f in train]
    database_s = {"features": time.perf_counter() - start}
    start = time.perf_counter()
    rows = [as_rows(d) for _, d in features if d is not None]
    everything = np.concatenate(rows)
    rng = np.random.default_rng(SEED)
    sample = everything[np.sort(rng.choice(len(everything), min(SAMPLES, len(everything)), replace=False))]
    kmeans = KMeans(WORDS, n_init=1, max_iter=KMEANS_ITERATIONS, tol=1e-4, random_state=SEED).fit(sample)
    database_s["k-means"] = time.perf_counter() - start
    start = time.perf_counter()
    histograms = np.array([histogram(kmeans, d) for _, d in features])
    database_s["histograms"] = time.perf_counter() - start
    start = time.perf_counter()
    world_map = build_map(k, train, features, matcher)
    database_s["map"] = time.perf_counter() - start

    stages = {s: [] for s in ("extract", "assign", "retrieve", "match", "ransac", "pnp")}
    matches_per_image, inliers_per_image, errors = [], [], []
    wall = time.perf_counter()
    for image, _, c_true, _ in queries:
        t = time.perf_counter()
        points, descriptors = extract(det, root, image)
        if query_camera is not None and len(points):
            points = cv2.undistortPoints(points.reshape(-1, 1, 2), *query_camera, P=k).reshape(-1, 2)
        stages["extract"].append(time.perf_counter() - t)
        t = time.perf_counter()
        h = histogram(kmeans, descriptors)
        stages["assign"].append(time.perf_counter() - t)
        t = time.perf_counter()
        similarity = np.minimum(histograms, h).sum(axis=1)
        retrieved = sorted(range(len(train)), key=lambda i: (-similarity[i], i))[:TOP_K]
        stages["retrieve"].append(time.perf_counter() - t)
        t = time.perf_counter()
        matches = [match(matcher, descriptors, features[i][1]) for i in retrieved]
        stages["match"].append(time.perf_counter() - t)
        t = time.perf_counter()
        for i, m in zip(retrieved, matches):
            pq = np.array([points[x.queryIdx] for x in m]).reshape(-1, 2)
            pt = np.array([features[i][0][x.trainIdx] for x in m]).reshape(-1, 2)
            inliers = fundamental_inliers(pt, pq)
            matches_per_image.append(len(m))
            inliers_per_image.append(0 if inliers is None else int(inliers.sum()))
        stages["ransac"].append(time.perf_counter() - t)
        t = time.perf_counter()
        best = {}
        for i, m in zip(retrieved, matches):
            for x in m:
                point = world_map[i].get(x.trainIdx)
                if point is not None and (x.queryIdx not in best or x.distance < best[x.queryIdx][0]):
                    best[x.queryIdx] = (x.distance, point[0])
        error = None
        if len(best) >= max(PNP_MIN_INLIERS, 6):
            keys = sorted(best)
            world = np.array([best[q][1] for q in keys])
            pixels = np.array([points[q] for q in keys])
            ok, rvec, tvec, inliers = cv2.solvePnPRansac(
                world, pixels, k, dist, iterationsCount=PNP_ITERATIONS, reprojectionError=PNP_PX,
                confidence=PNP_CONFIDENCE,
                flags=cv2.SOLVEPNP_ITERATIVE if OPENCV_DEFAULTS else cv2.SOLVEPNP_AP3P,
            )
            if ok and inliers is not None and len(inliers) >= PNP_MIN_INLIERS and not OPENCV_DEFAULTS:
                kept = inliers.ravel()
                rvec, tvec = cv2.solvePnPRefineLM(world[kept], pixels[kept], k, dist, rvec, tvec)
            if ok and inliers is not None and len(inliers) >= PNP_MIN_INLIERS:
                r_cw, _ = cv2.Rodrigues(rvec)
                error = float(np.linalg.norm(-r_cw.T @ tvec.ravel() - c_true))
        stages["pnp"].append(time.perf_counter() - t)
        errors.append(error)
    wall = time.perf_counter() - wall
    localized = [e for e in errors if e is not None]
    figures_out.update(
        wall_ms=wall / len(queries) * 1e3,
        matches=statistics.mean(matches_per_image),
        inliers=statistics.mean(inliers_per_image),
        localized=len(localized) / len(queries),
        pnp_median_m=statistics.median(localized) if localized else float("nan"),
        **{f"{s}_ms": statistics.median(v) * 1e3 for s, v in stages.items()},
    )
    return database_s


def main():
    if "CLASSICAL_PEER_THREADS" in os.environ:
        cv2.setNumThreads(int(os.environ["CLASSICAL_PEER_THREADS"]))
    root, ours = locbench_side()
    print(f"\ndata: {root}, training split {TRAIN_SPLIT}, queries {QUERY_SPLIT}, OpenCV {cv2.__version__}, {cv2.getNumThreads()} OpenCV threads")
    print(f"{'':<5} {'per query (wall)':>28} {'ratio':>6}  {'matches':>15} {'inliers':>13} {'localized':>13} {'pnp median m':>15}")
    print(f"{'':<5} {'locbench':>13} {'peer':>14} {'':>6}  {'ours':>7} {'peer':>7} {'ours':>6} {'peer':>6} {'ours':>6} {'peer':>6} {'ours':>7} {'peer':>7}")
    rows = []
    for name in FEATURES:
        theirs = {}
        database_s = peer(root, name, theirs)
        mine = ours[name]
        rows.append((name, mine, theirs, database_s))
        print(
            f"{name.upper():<5} {mine['wall_ms']:>11.1f}ms {theirs['wall_ms']:>12.1f}ms {theirs['wall_ms'] / mine['wall_ms']:>6.2f}  "
            f"{mine['matches']:>7.1f} {theirs['matches']:>7.1f} {mine['inliers']:>6.1f} {theirs['inliers']:>6.1f} "
            f"{mine['localized']:>6.2f} {theirs['localized']:>6.2f} {mine['pnp_median_m']:>7.3f} {theirs['pnp_median_m']:>7.3f}"
        )
    print(f"\nstage medians per query, ms (locbench, one core per query | peer, {cv2.getNumThreads()} OpenCV threads):")
    for name, mine, theirs, database_s in rows:
        parts = [f"{s} {mine.get(s + '_ms', float('nan')):.1f} | {theirs[s + '_ms']:.1f}" for s in ("extract", "assign", "retrieve", "match", "ransac", "pnp")]
        print(f"{name.upper():<5} " + ", ".join(parts))
        print(f"{'':<5} peer database: " + ", ".join(f"{k} {v:.1f} s" for k, v in database_s.items()))


if __name__ == "__main__":
    main()
