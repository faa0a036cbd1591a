#!/usr/bin/env python3
"""An independent reader of mocapd's UART sink, written from docs/uart.md.

Opens a serial port with pyserial and writes what it decoded as JSON lines
to --out (flushed per line), until the port goes away or SIGTERM:

  binary mode: {"kind": "poses" | "events" | "status", "seq", "frame",
                "t_ms", ...} per valid packet, {"kind": "bad", "reason"}
                per frame that fails COBS, length or CRC checks.
  ndjson mode: {"kind": "line", "value": <the parsed line>} or
               {"kind": "bad", "reason", "text"}.

Own COBS decoder and own bitwise CRC-16/CCITT-FALSE; stdlib + pyserial only.
"""

import argparse
import json
import signal
import struct
import sys

try:
    import serial
except ImportError:
    sys.stderr.write("pyserial is missing: run `bash scripts/setup.sh`\n")
    sys.exit(3)

MAGIC = b"MC"
HEADER = struct.Struct("<2sBBHHII")  # magic, version, type, seq, length, frame, t_ms
PERSON_LEN = 130
STATES = {0: "offline", 1: "online", 2: "heartbeat"}
EVENTS = {1: "entered", 2: "left"}


def crc16_ccitt_false(data):
    crc = 0xFFFF
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


def cobs_decode(data):
    out = bytearray()
    i = 0
    while i < len(data):
        code = data[i]
        if code == 0:
            raise ValueError("0x00 inside a frame")
        block = data[i + 1 : i + code]
        if len(block) != code - 1:
            raise ValueError("block runs past the end")
        out += block
        i += code
        if code != 0xFF and i < len(data):
            out.append(0)
    return bytes(out)


def parse_packet(p):
    if len(p) < HEADER.size + 2:
        return {"kind": "bad", "reason": "short packet (%d bytes)" % len(p)}
    body, crc = p[:-2], struct.unpack("<H", p[-2:])[0]
    if crc16_ccitt_false(body) != crc:
        return {"kind": "bad", "reason": "crc"}
    magic, version, typ, seq, length, frame, t_ms = HEADER.unpack_from(body)
    if magic != MAGIC or version != 1:
        return {"kind": "bad", "reason": "magic/version"}
    payload = body[HEADER.size :]
    if len(payload) != length:
        return {"kind": "bad", "reason": "length %d != %d" % (len(payload), length)}
    rec = {"seq": seq, "frame": frame, "t_ms": t_ms, "crc_ok": True}
    if typ == 1:
        n = payload[0]
        if len(payload) != 2 + n * PERSON_LEN:
            return {"kind": "bad", "reason": "poses length"}
        persons = []
        for k in range(n):
            o = 2 + k * PERSON_LEN
            pid = struct.unpack_from("<I", payload, o)[0]
            mm = struct.unpack_from("<54h", payload, o + 4)
            conf = payload[o + 112 : o + 129]
            persons.append(
                {
                    "id": pid,
                    "root_mm": list(mm[0:3]),
                    "keypoints_mm": [list(mm[3 + 3 * j : 6 + 3 * j]) for j in range(17)],
                    "conf": [c / 255 for c in conf],
                    "score": payload[o + 129] / 255,
                }
            )
        rec.update(kind="poses", count=n, persons=persons)
    elif typ == 2:
        n = payload[0]
        if len(payload) != 2 + 8 * n:
            return {"kind": "bad", "reason": "events length"}
        evs = []
        for k in range(n):
            kind, pid = struct.unpack_from("<B3xI", payload, 2 + 8 * k)
            evs.append({"event": EVENTS.get(kind, kind), "id": pid})
        rec.update(kind="events", events=evs)
    elif typ == 3:
        if len(payload) != 16:
            return {"kind": "bad", "reason": "status length"}
        state, count, sent, limited, undelivered = struct.unpack("<BB2xIII", payload)
        rec.update(
            kind="status",
            state=STATES.get(state, state),
            count=count,
            sent=sent,
            rate_limited=limited,
            undelivered=undelivered,
        )
    else:
        rec.update(kind="unknown", type=typ)
    return rec


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--port", required=True)
    ap.add_argument("--baud", type=int, default=115200)
    ap.add_argument("--mode", choices=["binary", "ndjson"], default="binary")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(0))
    port = serial.Serial(a.port, a.baud, timeout=0.2)
    # Created once the port is open: a test waits for the file to exist.
    out = open(a.out, "w")

    def emit(rec):
        out.write(json.dumps(rec) + "\n")
        out.flush()

    sys.stderr.write("uart_decode: reading %s\n" % a.port)
    sys.stderr.flush()
    buf = bytearray()
    delim = 0 if a.mode == "binary" else 0x0A
    try:
        while True:
            chunk = port.read(4096)
            if not chunk:
                continue
            buf += chunk
            while True:
                i = buf.find(bytes([delim]))
                if i < 0:
                    break
                frame, buf = bytes(buf[:i]), buf[i + 1 :]
                if not frame:
                    continue  # a resync delimiter
                if a.mode == "binary":
                    try:
                        emit(parse_packet(cobs_decode(frame)))
                    except ValueError as e:
                        emit({"kind": "bad", "reason": "cobs: %s" % e})
                else:
                    try:
                        emit({"kind": "line", "value": json.loads(frame)})
                    except ValueError as e:
                        emit({"kind": "bad", "reason": str(e), "text": frame.decode("utf-8", "replace")})
    except serial.SerialException as e:
        sys.stderr.write("uart_decode: port gone: %s\n" % e)
    finally:
        out.close()


if __name__ == "__main__":
    main()
