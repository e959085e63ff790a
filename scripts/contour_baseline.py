#!/usr/bin/env python3
"""A few lines of OpenCV as the fingertip tracker's yardstick: contours and convexity defects.

Reads a touchless-seq/1 folder and writes touchless-track/1 JSON lines, so that
`touchless eval --tracks DIR SEQ...` scores it exactly as it scores touchless:

    python3 scripts/contour_baseline.py SEQ_DIR OUT.jsonl

Per frame: the pixels within 150 mm of the nearest reading are the hands; each connected
blob of them big enough to be a hand (by its area in square metres, not pixels) gets its
palm (the distance transform's peak) and its convex hull, and the hull points either side
of a deep convexity defect whose angle is under 90 degrees, beyond the palm and off the
image border, are its fingertips (at most five; a lone finger: the contour point farthest
from the palm, when far enough out). Each tip goes to 3D through the depth near it.
Needs numpy and opencv-python-headless (pip install opencv-python-headless).
"""
import json
import math
import os
import sys

import cv2
import numpy as np

BAND_MM = 150.0       # the hands: readings this far behind the nearest
MIN_AREA_M2 = 0.004   # a blob smaller than 40 cm^2 is no hand
DEFECT_MM = 20.0      # a defect this deep separates two fingers
LONE_MM = 70.0        # a lone finger reaches this far from the blob's centre


def back_project(u, v, z, k):
    return [(u - k["cx"]) * z / k["fx"], (v - k["cy"]) * z / k["fy"], z]


def tip_depth(mm, mask, u, v):
    """The median depth of the hand's pixels in a 7x7 window around (u, v)."""
    h, w = mm.shape
    y0, y1, x0, x1 = max(v - 3, 0), min(v + 4, h), max(u - 3, 0), min(u + 4, w)
    vals = mm[y0:y1, x0:x1][mask[y0:y1, x0:x1] > 0]
    return float(np.median(vals)) if vals.size else 0.0


def blob_tips(contour, mm, mask, k):
    """Fingertip pixels of one blob: hull points beside deep, sharp defects, out beyond the
    palm (the distance transform's peak and radius)."""
    dist = cv2.distanceTransform(mask, cv2.DIST_L2, 5)
    _, radius, _, (cu, cv_) = cv2.minMaxLoc(dist)
    if radius <= 0:
        return [], None
    z = tip_depth(mm, mask, int(cu), int(cv_)) or float(np.median(mm[mask > 0]))
    px_per_mm = k["fx"] / max(z, 1.0)
    h, w = mask.shape
    out_of_palm = lambda p: math.hypot(p[0] - cu, p[1] - cv_) > 1.6 * radius
    inside = lambda p: 2 <= p[0] < w - 2 and 2 <= p[1] < h - 2
    hull = cv2.convexHull(contour, returnPoints=False)
    tips = []
    if hull is not None and len(hull) > 3:
        try:
            defects = cv2.convexityDefects(contour, hull)
        except cv2.error:
            defects = None
        for s, e, f, d in (defects.reshape(-1, 4) if defects is not None else []):
            if d / 256.0 < DEFECT_MM * px_per_mm:
                continue
            ps, pe, pf = contour[s][0], contour[e][0], contour[f][0]
            a, b = ps - pf, pe - pf
            cos = float(np.dot(a, b)) / (np.linalg.norm(a) * np.linalg.norm(b) + 1e-9)
            if math.degrees(math.acos(max(-1.0, min(1.0, cos)))) < 90.0:
                tips += [tuple(p) for p in (ps, pe) if out_of_palm(p) and inside(p)]
    if not tips:
        pts = contour[:, 0]
        far = pts[np.argmax(np.hypot(pts[:, 0] - cu, pts[:, 1] - cv_))]
        if math.hypot(far[0] - cu, far[1] - cv_) > max(LONE_MM * px_per_mm, 2.0 * radius) and inside(far):
            tips = [tuple(far)]
    # Merge tips closer than 10 mm in the image (a defect's end is the next one's start).
    merged = []
    for t in tips:
        if all(math.hypot(t[0] - o[0], t[1] - o[1]) > 10.0 * px_per_mm for o in merged):
            merged.append(t)
    return merged[:5], (cu, cv_, z)


def frame_hands(mm, k):
    valid = mm > 0
    if not valid.any():
        return []
    near = float(mm[valid].min())
    mask = (valid & (mm <= near + BAND_MM)).astype(np.uint8) * 255
    mask = cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    hands = []
    for c in contours:
        area_px = cv2.contourArea(c)
        z = float(np.median(mm[mask > 0])) if area_px else 0.0
        if z <= 0 or area_px * (z / k["fx"]) * (z / k["fy"]) / 1e6 < MIN_AREA_M2:
            continue
        blob = np.zeros_like(mask)
        cv2.drawContours(blob, [c], -1, 255, cv2.FILLED)
        blob &= mask
        tips, centre = blob_tips(c, mm, blob, k)
        if centre is None:
            continue
        out = []
        for u, v in tips:
            d = tip_depth(mm, blob, int(u), int(v))
            if d > 0:
                out.append({"id": len(out), "finger": None, "pos": [round(x, 2) for x in back_project(u, v, d, k)], "px": [float(u), float(v)]})
        cu, cv_, cz = centre
        hands.append({"id": len(hands), "side": None, "palm": [round(x, 2) for x in back_project(cu, cv_, cz, k)],
                      "tips": out, "joints": None, "letter": None})
    return hands


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: contour_baseline.py SEQ_DIR OUT.jsonl")
    seq, out = sys.argv[1], sys.argv[2]
    with open(os.path.join(seq, "sequence.json")) as f:
        meta = json.load(f)
    if meta.get("format") != "touchless-seq/1":
        sys.exit(f"{seq}: not a touchless-seq/1 sequence")
    k, scale, fps = meta["intrinsics"], float(meta.get("depth_scale_mm", 1.0)), float(meta.get("fps", 30.0))
    times = []
    truth = os.path.join(seq, "truth.jsonl")
    if os.path.exists(truth):
        with open(truth) as f:
            times = [json.loads(line)["t_ms"] for line in f if line.strip()]
    with open(out, "w") as w:
        for i in range(int(meta["frames"])):
            raw = cv2.imread(os.path.join(seq, "depth", f"{i:06}.png"), cv2.IMREAD_UNCHANGED)
            if raw is None:
                sys.exit(f"{seq}: frame {i} unreadable")
            mm = raw.astype(np.float32) * scale
            t = times[i] if i < len(times) else i * 1000.0 / fps
            w.write(json.dumps({"frame": i, "t_ms": t, "hands": frame_hands(mm, k), "events": []}) + "\n")


if __name__ == "__main__":
    main()
