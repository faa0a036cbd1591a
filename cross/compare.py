#!/usr/bin/env python3
"""Compares two JSONL streams of mocapd written on x86 and on aarch64.

    compare.py detections X86 ARM --max-px 0.01 --max-score 0.001
    compare.py poses X86 ARM --max-mm 0.1

detections: the same frames, the same number of persons in each, in the
same order (the decoder sorts them), and per person the keypoints' max
|du|, |dv| (px) and the max difference of the person and keypoint scores.
poses: the same frames, the same person ids in each frame, and the max
difference of root and keypoints3d (mm), height_m (mm) and scores.

Prints one line of figures; exits 1 (saying what differs) when a structure
differs or a figure is over its bound. Standard library only.
"""
import argparse
import json
import sys


def frames(path):
    with open(path) as f:
        return [json.loads(line) for line in f if line.strip()]


def fail(msg):
    print(f"compare: FAIL: {msg}", file=sys.stderr)
    sys.exit(1)


def detections(a, b, args):
    if len(a) != len(b):
        fail(f"{len(a)} frames on x86, {len(b)} on aarch64")
    px = score = 0.0
    persons = 0
    for fa, fb in zip(a, b):
        pa, pb = fa["persons"], fb["persons"]
        if (fa["frame"], len(pa)) != (fb["frame"], len(pb)):
            fail(f"frame {fa['frame']}: {len(pa)} persons on x86, frame {fb['frame']}: {len(pb)} on aarch64")
        for qa, qb in zip(pa, pb):
            persons += 1
            score = max(score, abs(qa["score"] - qb["score"]))
            for ka, kb in zip(qa["keypoints"], qb["keypoints"]):
                px = max(px, abs(ka[0] - kb[0]), abs(ka[1] - kb[1]))
                score = max(score, abs(ka[2] - kb[2]))
    print(f"detections: {len(a)} frames, {persons} persons, {persons * 17} keypoints: "
          f"max |du|,|dv| {px:.4f} px (bound {args.max_px}), max score difference {score:.4f} (bound {args.max_score})")
    # The files hold 0.01 px and 0.001: allow the last digit's float noise.
    if px > args.max_px + 1e-6:
        fail(f"keypoints differ by {px:.4f} px > {args.max_px}")
    if score > args.max_score + 1e-6:
        fail(f"scores differ by {score:.4f} > {args.max_score}")


def poses(a, b, args):
    if len(a) != len(b):
        fail(f"{len(a)} frames on x86, {len(b)} on aarch64")
    mm = hmm = score = 0.0
    persons = 0
    for fa, fb in zip(a, b):
        ia = {p["id"]: p for p in fa["persons"]}
        ib = {p["id"]: p for p in fb["persons"]}
        if fa["frame"] != fb["frame"] or sorted(ia) != sorted(ib):
            fail(f"frame {fa['frame']}: ids {sorted(ia)} on x86, frame {fb['frame']}: ids {sorted(ib)} on aarch64")
        for pid, pa in ia.items():
            pb = ib[pid]
            persons += 1
            for ka, kb in zip(pa["keypoints3d"] + [pa["root"]], pb["keypoints3d"] + [pb["root"]]):
                mm = max(mm, *(abs(x - y) * 1000.0 for x, y in zip(ka, kb)))
            hmm = max(hmm, abs(pa["height_m"] - pb["height_m"]) * 1000.0)
            score = max(score, abs(pa["score"] - pb["score"]),
                        *(abs(x - y) for x, y in zip(pa.get("keypoints_conf", []), pb.get("keypoints_conf", []))))
    print(f"poses: {len(a)} frames, {persons} fitted persons (same ids in every frame): max 3D point difference "
          f"{mm:.4f} mm (bound {args.max_mm}), height {hmm:.4f} mm, scores {score:.4f}")
    # The files hold 0.1 mm: allow the last digit's float noise.
    if mm > args.max_mm + 1e-6 or hmm > args.max_mm + 1e-6:
        fail(f"3D points differ by {max(mm, hmm):.4f} mm > {args.max_mm}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("kind", choices=["detections", "poses"])
    ap.add_argument("x86")
    ap.add_argument("arm")
    ap.add_argument("--max-px", type=float, default=0.01)
    ap.add_argument("--max-score", type=float, default=0.001)
    ap.add_argument("--max-mm", type=float, default=0.1)
    args = ap.parse_args()
    a, b = frames(args.x86), frames(args.arm)
    if not a:
        fail(f"{args.x86} is empty")
    (detections if args.kind == "detections" else poses)(a, b, args)


if __name__ == "__main__":
    main()
