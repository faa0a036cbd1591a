"""The CAN sink's real peer: decodes a candump -L log of mocapd's frames with
cantools and the repo's DBC only (no mocapd code), checks the cycle
structure the DBC comments describe, and compares every cycle with the
poses JSON lines of the same run (docs/formats.md).

usage: can_decode.py DBC CANDUMP_LOG POSES_JSONL

Prints one JSON line (frames, persons, max_count, max_err_mm, states) and exits 0, or
prints what disagrees and exits 1.
"""

import json
import re
import sys

import cantools
import cantools.logreader

COCO = [
    "nose", "left_eye", "right_eye", "left_ear", "right_ear",
    "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_hip", "right_hip",
    "left_knee", "right_knee", "left_ankle", "right_ankle",
]
CAMEL = ["".join(w.capitalize() for w in n.split("_")) for n in COCO]
TOL_M = 0.001 + 1e-9


def fail(msg):
    print(f"can_decode: {msg}")
    sys.exit(1)


def decode(db, path):
    """The log as cycles: each a Status and what follows it."""
    cycles = []
    with open(path) as f:
        for n, frame in enumerate(cantools.logreader.Parser(f), 1):
            if frame is None:
                fail(f"{path} line {n}: not a candump -L line")
            msg = db.get_message_by_frame_id(frame.frame_id)
            sig = db.decode_message(frame.frame_id, frame.data, decode_choices=False)
            if msg.name == "Status":
                cycles.append({"status": sig, "roots": {}, "joints": {}, "line": n})
                continue
            if not cycles:
                fail(f"line {n}: {msg.name} before any Status")
            cyc = cycles[-1]
            slot_m = re.fullmatch(r"Person(\d+)(Root|Joints)", msg.name)
            if not slot_m:
                fail(f"line {n}: unexpected message {msg.name}")
            slot, kind = int(slot_m.group(1)), slot_m.group(2)
            if kind == "Root":
                cyc["roots"][slot] = sig
            else:
                if sig["Seq"] != cyc["status"]["Seq"]:
                    fail(f"line {n}: {msg.name} Seq {sig['Seq']} in the cycle of Status Seq {cyc['status']['Seq']}")
                joints = cyc["joints"].setdefault(slot, {})
                for j, name in enumerate(CAMEL):
                    if name + "X" in sig:
                        joints[j] = [sig[name + "X"], sig[name + "Y"], sig[name + "Z"]]
    return cycles


def main():
    if len(sys.argv) != 4:
        fail(__doc__)
    dbc, log, poses_path = sys.argv[1:]
    db = cantools.database.load_file(dbc, strict=True)
    choices = db.get_message_by_name("Status").get_signal_by_name("State").choices
    states = {int(k): str(v) for k, v in choices.items()}
    poses = {}
    with open(poses_path) as f:
        for line in f:
            p = json.loads(line)
            poses[p["frame"] & 0xFFFFFFFF] = p
    cycles = decode(db, log)
    if not cycles:
        fail(f"{log}: no Status frame")
    seen, persons, max_err, names, max_count = [], 0, 0.0, [], 0
    prev_seq = None
    for c in cycles:
        st = c["status"]
        names.append(states[st["State"]])
        if prev_seq is not None and st["Seq"] != (prev_seq + 1) % 256:
            fail(f"line {c['line']}: Seq {st['Seq']} after {prev_seq}")
        prev_seq = st["Seq"]
        if st["Idle"]:
            if c["roots"] or c["joints"]:
                fail(f"line {c['line']}: an Idle Status followed by person frames")
            continue
        frame = st["Frame"]
        if frame not in poses:
            fail(f"line {c['line']}: Frame {frame} is not in {poses_path}")
        want = poses[frame]
        seen.append(frame)
        max_count = max(max_count, st["PersonCount"])
        if st["PersonCount"] != want["count"]:
            fail(f"frame {frame}: PersonCount {st['PersonCount']}, poses count {want['count']}")
        sent = st["PersonsSent"]
        if sent != min(want["count"], 16) or sorted(c["roots"]) != list(range(sent)):
            fail(f"frame {frame}: PersonsSent {sent}, roots of slots {sorted(c['roots'])}")
        if st["Joints"] and sorted(c["joints"]) != list(range(sent)):
            fail(f"frame {frame}: joints of slots {sorted(c['joints'])}, PersonsSent {sent}")
        for k in range(sent):
            wp, root = want["persons"][k], c["roots"][k]
            if root["Id"] != wp["id"] & 0xFFFF:
                fail(f"frame {frame} slot {k}: Id {root['Id']}, poses id {wp['id']}")
            errs = [abs(root[a] - wp["root"][i]) for i, a in enumerate("XYZ")]
            if st["Joints"]:
                js = c["joints"][k]
                if sorted(js) != list(range(17)):
                    fail(f"frame {frame} slot {k}: joints {sorted(js)} of 17")
                for j in range(17):
                    errs += [abs(js[j][i] - wp["keypoints3d"][j][i]) for i in range(3)]
            worst = max(errs)
            if worst > TOL_M:
                fail(f"frame {frame} slot {k}: a coordinate is {worst * 1000:.3f} mm off")
            max_err = max(max_err, worst)
            persons += 1
    print(json.dumps({
        "frames": seen,
        "persons": persons,
        "max_count": max_count,
        "max_err_mm": round(max_err * 1000, 4),
        "states": names,
        "is_fd": [m.is_fd for m in db.messages][:1] == [True],
    }))


if __name__ == "__main__":
    main()
