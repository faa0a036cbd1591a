#!/usr/bin/env python3
"""Measure the FP32 and INT8 models on real frames; write a JSON + Markdown report.

 - latency: median of 200 runs over real 256x256 frames of both clips, 1 and
   2 intra-op threads (inter-op 1, sequential, ORT_ENABLE_ALL), each
   (model, threads) in a fresh process, 3 interleaved rounds; the reported
   number is the median of the 3 medians. Before each run the script waits
   (up to 2 min) until the machine is idle (common.wait_idle), and flags a run
   that was not.
 - agreement FP32 vs INT8 on the held-out frames (index % 4 != 0, not used for
   calibration) where FP32 finds a person: person score, keypoint distance in
   pixels at the model input (all 17 keypoints, and those FP32 scores > 0.3).
 - person found (top score > 0.3): fraction of ALL frames of each clip, per
   model, at 256x256 and 320x320 (the input H, W are dynamic).
 - with --tfjs: the FP32 ONNX model against the original TF.js model run by
   TensorFlow.js (verify_tfjs.cjs) on a few frames at 256 and 320.

Usage: evaluate.py --fp32 A.onnx --int8 B.onnx --work DIR --json OUT.json --md OUT.md
                   [--tfjs-model-dir DIR --node-path DIR]
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np
import onnxruntime as ort

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import common  # noqa: E402
import quantize  # noqa: E402  (session, run_all, agreement, bench_subprocess)

ROUNDS = 3


def log(msg):
    print(f"[evaluate] {msg}", flush=True)


def latencies(models):
    runs = {(m, t): [] for m in models for t in (1, 2)}
    contended = []
    for r in range(ROUNDS):
        for (m, t) in runs:
            idle, busy = common.wait_idle()
            if not idle:
                contended.append(f"round {r + 1} {m} {t}T: machine {busy:.0%} busy before the run")
                log("WARNING: " + contended[-1])
            runs[(m, t)].append(quantize.bench_subprocess(models[m], t))
        log(f"latency round {r + 1}: " + ", ".join(f"{m} {t}T {v[-1]:.1f} ms" for (m, t), v in runs.items()))
    return {f"{m}_{t}t": {"median_ms": float(np.median(v)), "rounds_ms": v} for (m, t), v in runs.items()}, contended


def found(models, size):
    data = common.load_frames(size)
    res = {}
    for m, path in models.items():
        sess = quantize.session(path, 2)
        for clip, (x, _) in data.items():
            out = quantize.run_all(sess, x)
            top = out[:, 0, :, 55].max(axis=1)
            res[f"{m}_{clip}_{size}"] = {"frames": len(x), "found_fraction": float((top > common.PERSON_THRESHOLD).mean()),
                                         "top_score_mean": float(top.mean())}
        del sess
    return res


def agreement(models):
    data = common.load_frames(256)
    held = {k: x[~m] for k, (x, m) in data.items()}
    fp, q = quantize.session(models["fp32"], 2), quantize.session(models["int8"], 2)
    res = {k: quantize.agreement(quantize.run_all(fp, v), quantize.run_all(q, v)) for k, v in held.items()}
    res["held_out_frames"] = {k: len(v) for k, v in held.items()}
    return res


def tfjs_check(fp32, model_dir, node_path, work):
    res = {}
    for size, picks in ((256, {"bikes": [10, 120, 200], "carphone": [10, 100]}), (320, {"bikes": [120],
                                                                                        "carphone": [60]})):
        data = common.load_frames(size)
        x = np.concatenate([data[c][0][i] for c, idx in picks.items() for i in idx])  # [n, S, S, 3]
        n = len(x)
        fin, fout = os.path.join(work, f"tfjs_in_{size}.i32"), os.path.join(work, f"tfjs_out_{size}.f32")
        x.astype("<i4").tofile(fin)
        script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "verify-tfjs", "verify_tfjs.cjs")
        p = subprocess.run(["node", script, model_dir, fin, str(n), str(size), fout, "cpu"],
                           env=dict(os.environ, NODE_PATH=node_path), capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"verify_tfjs.cjs failed:\n{p.stdout}{p.stderr}")
        ref = np.fromfile(fout, "<f4").reshape(n, 1, 6, 56)
        sess = ort.InferenceSession(fp32, providers=["CPUExecutionProvider"])
        got = np.stack([sess.run(None, {"input": xi[None]})[0] for xi in x])
        res[str(size)] = {"frames": n, "max_abs_diff": float(np.abs(got - ref).max()),
                          "person_scores_tfjs": ref[:, 0, :, 55].max(axis=1).round(4).tolist(),
                          "person_scores_onnx": got[:, 0, :, 55].max(axis=1).round(4).tolist()}
        log(f"TF.js vs ONNX FP32 at {size}x{size}: max |diff| {res[str(size)]['max_abs_diff']:.2e} over {n} frames")
    return res


def markdown(r):
    L = r["latency"]
    a = r["agreement"]
    f = r["found"]
    md = [f"onnxruntime {r['onnxruntime']} (Python API, CPUExecutionProvider), {r['cpu']}, "
          f"{os.cpu_count()} cores.", ""]
    md += ["| latency, 256x256, median | 1 thread | 2 threads |", "| --- | --- | --- |"]
    for m in ("fp32", "int8"):
        md.append(f"| {m.upper()} | {L[m + '_1t']['median_ms']:.1f} ms | {L[m + '_2t']['median_ms']:.1f} ms |")
    md.append(f"| INT8 speed-up | {L['fp32_1t']['median_ms'] / L['int8_1t']['median_ms']:.2f}x | "
              f"{L['fp32_2t']['median_ms'] / L['int8_2t']['median_ms']:.2f}x |")
    if r["latency_contended"]:
        md += ["", "WARNING, the machine was busy during: " + "; ".join(r["latency_contended"])]
    md += ["", "| agreement FP32 vs INT8 (held-out frames where FP32 finds a person) | bikes | carphone |",
           "| --- | --- | --- |"]
    rows = [("frames compared", "frames", "{:d}"),
            ("person score FP32, mean", "score_fp32_mean", "{:.3f}"),
            ("person score INT8, mean", "score_int8_mean", "{:.3f}"),
            ("mean abs person-score difference", "score_absdiff_mean", "{:.3f}"),
            ("keypoint distance, all 17, mean (px at 256)", "kp_dist_px_mean", "{:.2f}"),
            ("keypoint distance, all 17, median of frames (px)", "kp_dist_px_median", "{:.2f}"),
            ("keypoint distance, keypoints FP32 scores > 0.3, mean (px)", "kp_dist_conf_px_mean", "{:.2f}")]
    for label, k, fmt in rows:
        md.append(f"| {label} | {fmt.format(a['bikes'][k])} | {fmt.format(a['carphone'][k])} |")
    md += ["", "| person found (top score > 0.3), all frames | bikes (250) | carphone (120) |", "| --- | --- | --- |"]
    for size in (256, 320):
        for m in ("fp32", "int8"):
            b, c = f[f"{m}_bikes_{size}"], f[f"{m}_carphone_{size}"]
            md.append(f"| {m.upper()} {size}x{size} | {b['found_fraction']:.1%} | {c['found_fraction']:.1%} |")
    if r.get("tfjs"):
        md += ["", "TF.js (original model, @tensorflow/tfjs-backend-cpu) vs ONNX FP32: " + ", ".join(
            f"{s}x{s}: max |diff| {v['max_abs_diff']:.1e} over {v['frames']} frames" for s, v in r["tfjs"].items())]
    return "\n".join(md) + "\n"


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--fp32", required=True)
    ap.add_argument("--int8", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--json", required=True)
    ap.add_argument("--md", required=True)
    ap.add_argument("--tfjs-model-dir")
    ap.add_argument("--node-path")
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    models = {"fp32": args.fp32, "int8": args.int8}
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    r = {"onnxruntime": ort.__version__, "cpu": cpu}
    if args.tfjs_model_dir:
        r["tfjs"] = tfjs_check(args.fp32, args.tfjs_model_dir, args.node_path, args.work)
    r["agreement"] = agreement(models)
    r["found"] = {**found(models, 256), **found(models, 320)}
    r["latency"], r["latency_contended"] = latencies(models)
    with open(args.json, "w") as f:
        json.dump(r, f, indent=1)
    md = markdown(r)
    with open(args.md, "w") as f:
        f.write(md)
    print(md)


if __name__ == "__main__":
    main()
