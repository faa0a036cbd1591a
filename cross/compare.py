#!/usr/bin/env python3
"""Compares two JSONL streams of mocapd written on x86 and on aarch64.

    compare.py detections X86 ARM --max-px 0.01 --max-score 0.001 --max-kscore 0.001
    compare.py poses X86 ARM --max-mm 0.1

detections: the same frames, the same number of persons in each, in the
same order (the decoder sorts them), and the keypoints' max |du|, |dv| (px),
over all of them and over those of confidence >= --min-conf on both sides,
and the max difference of the person and of the keypoint scores; each
bound is optional (unset: reported only).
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
    px = px_conf = kscore = pscore = 0.0
    persons = confident = 0
    for fa, fb in zip(a, b):
        pa, pb = fa["persons"], fb["persons"]
        if (fa["frame"], len(pa)) != (fb["frame"], len(pb)):
            fail(f"frame {fa['frame']}: {len(pa)} persons on x86, frame {fb['frame']}: {len(pb)} on aarch64")
        for qa, qb in zip(pa, pb):
            persons += 1
            pscore = max(pscore, abs(qa["score"] - qb["score"]))
            for ka, kb in zip(qa["keypoints"], qb["keypoints"]):
                d = max(abs(ka[0] - kb[0]), abs(ka[1] - kb[1]))
                px = max(px, d)
                if min(ka[2], kb[2]) >= args.min_conf:
                    confident += 1
                    px_conf = max(px_conf, d)
                kscore = max(kscore, abs(ka[2] - kb[2]))
    print(f"detections: {len(a)} frames, {persons} persons, {persons * 17} keypoints: max |du|,|dv| {px:.2f} px "
          f"(all), {px_conf:.2f} px ({confident} keypoints of confidence >= {args.min_conf} on both); "
          f"max score difference: person {pscore:.3f}, keypoint {kscore:.3f}")
    # The files hold 0.01 px and 0.001: allow the last digit's float noise.
    checks = [("keypoints", px, args.max_px, "px"), ("confident keypoints", px_conf, args.max_px_conf, "px"),
              ("person scores", pscore, args.max_score, ""), ("keypoint scores", kscore, args.max_kscore, "")]
    for what, got, bound, unit in checks:
        if bound is not None and got > bound + 1e-6:
            fail(f"{what} differ by {got:.3f}{unit} > {bound}{unit}")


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
    ap.add_argument("--max-px", type=float, help="bound of every keypoint's |du|, |dv| (px)")
    ap.add_argument("--min-conf", type=float, default=0.3, help="confidence of the 'confident' keypoints")
    ap.add_argument("--max-px-conf", type=float, help="bound of confident keypoints' |du|, |dv| (px)")
    ap.add_argument("--max-score", type=float, help="bound of the person scores' difference")
    ap.add_argument("--max-kscore", type=float, help="bound of the keypoint scores' difference")
    ap.add_argument("--max-mm", type=float, default=0.1)
    args = ap.parse_args()
    a, b = frames(args.x86), frames(args.arm)
    if not a:
        fail(f"{args.x86} is empty")
    (detections if args.kind == "detections" else poses)(a, b, args)


if __name__ == "__main__":
    main()
