"""The Python baseline of the detector bench: what a user would otherwise
write with onnxruntime's Python API. Reads the same Y4M clips, converts to
RGB and letterboxes with numpy and Pillow, runs the same model, decodes the
output with numpy; times each stage per frame.

usage: detect_python.py MODEL SIZE THREADS FRAMES CLIP.y4m [CLIP.y4m ...]
prints one JSON line: {"pre": [...], "infer": [...], "decode": [...]} in ms.
"""
import json
import sys
import time

import numpy as np
import onnxruntime as ort
from PIL import Image


def y4m_frames(path):
    with open(path, "rb") as f:
        header = f.readline().split()
        w = int([h for h in header if h.startswith(b"W")][0][1:])
        h = int([h for h in header if h.startswith(b"H")][0][1:])
        n = w * h + 2 * ((w + 1) // 2) * ((h + 1) // 2)
        while f.readline().startswith(b"FRAME"):
            data = np.frombuffer(f.read(n), np.uint8)
            yield w, h, data


def to_rgb(w, h, data):
    y = data[: w * h].reshape(h, w).astype(np.float32)
    cw, ch = (w + 1) // 2, (h + 1) // 2
    u = data[w * h : w * h + cw * ch].reshape(ch, cw).repeat(2, 0).repeat(2, 1)[:h, :w]
    v = data[w * h + cw * ch :].reshape(ch, cw).repeat(2, 0).repeat(2, 1)[:h, :w]
    y = (y - 16.0) * (255.0 / 219.0)
    u = (u.astype(np.float32) - 128.0) * (255.0 / 224.0)
    v = (v.astype(np.float32) - 128.0) * (255.0 / 224.0)
    rgb = np.stack([y + 1.402 * v, y - 0.344136 * u - 0.714136 * v, y + 1.772 * u], -1)
    return np.clip(rgb + 0.5, 0, 255).astype(np.uint8)


def letterbox(rgb, size):
    h, w = rgb.shape[:2]
    s = size / max(w, h)
    rw, rh = max(1, round(w * s)), max(1, round(h * s))
    img = Image.fromarray(rgb).resize((rw, rh), Image.BILINEAR)
    out = np.zeros((1, size, size, 3), np.int32)
    ox, oy = 0, 0  # top-left, as the models were calibrated
    out[0, oy : oy + rh, ox : ox + rw] = np.asarray(img)
    return out, s, ox, oy


def decode(out, size, s, ox, oy, min_score=0.2):
    persons = []
    for cand in out.reshape(6, 56):
        if cand[55] < min_score:
            continue
        k = cand[:51].reshape(17, 3)
        u = (k[:, 1] * size - ox) / s
        v = (k[:, 0] * size - oy) / s
        persons.append((float(cand[55]), np.stack([u, v, k[:, 2]], 1)))
    return persons


def main():
    model, size, threads, limit = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4])
    opts = ort.SessionOptions()
    opts.intra_op_num_threads = threads
    opts.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    # As mocapd's session: exact INT8 kernels on x86 without VNNI (the
    # default u8 x s8 ones saturate there and our INT8 model finds nobody).
    opts.add_session_config_entry("session.x64quantprecision", "1")
    sess = ort.InferenceSession(model, opts, providers=["CPUExecutionProvider"])
    name = sess.get_inputs()[0].name
    blank = np.zeros((1, size, size, 3), np.int32)
    for _ in range(2):
        sess.run(None, {name: blank})
    pre, infer, dec = [], [], []
    for clip in sys.argv[5:]:
        for i, (w, h, data) in enumerate(y4m_frames(clip)):
            if i >= limit:
                break
            t0 = time.perf_counter()
            x, s, ox, oy = letterbox(to_rgb(w, h, data), size)
            t1 = time.perf_counter()
            out = sess.run(None, {name: x})[0]
            t2 = time.perf_counter()
            decode(out, size, s, ox, oy)
            t3 = time.perf_counter()
            pre.append((t1 - t0) * 1e3)
            infer.append((t2 - t1) * 1e3)
            dec.append((t3 - t2) * 1e3)
    print(json.dumps({"pre": pre, "infer": infer, "decode": dec}))


if __name__ == "__main__":
    main()
