#!/usr/bin/env python3
"""The soak: `mocapd run` on a long y4m:- feed with MQTT and UART on, and
faults thrown at it; memory sampled throughout. Not a CI test (it runs for
about 40 minutes at the default 100,000 frames); `scripts/soak.sh` runs it.

What it does, all on this machine and loopback only:
- feeds the carphone clip to mocapd's stdin, over and over, as fast as
  mocapd takes it (`pace = "fast"`), until --frames frames are written;
  every --corrupt-every frames one is damaged, in turn a broken FRAME tag,
  a frame cut short, and garbage bytes before a header;
- starts Debian's mosquitto on a free port, with a paho-mqtt subscriber
  counting the poses, count and status messages; the broker is killed
  (SIGKILL) and restarted --broker-kills times, evenly spread;
- makes a socat pty pair for the UART sink, with a reader that decodes its
  COBS/CRC frames (tests/peers/uart_decode.py); socat is killed and
  restarted --uart-drops times, so the port vanishes and comes back;
- sends SIGHUP every --hup-every seconds, alternating two valid configs;
- samples mocapd's RSS, threads and open files every 10 s.

It passes when mocapd never exits before the feed ends, then exits 0;
every damaged frame is logged as resynchronised; every reload is done;
poses come back over MQTT after each broker restart and over the UART after
each reopen; and RSS grows by less than --rss-budget-mb after the warm-up.
The report goes to stdout and to OUT/report.md, the samples to
OUT/samples.csv, the faults' times to OUT/events.txt, mocapd's log to
OUT/mocapd.log.
"""

import argparse
import os
import signal
import socket
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tests", "peers"))
import uart_decode  # noqa: E402  (the UART peer of the tests)

import paho.mqtt.client as mqtt  # noqa: E402
import serial  # noqa: E402

CLIP = os.path.join(ROOT, "target", "clips", "carphone_pristine.y4m")
MOSQUITTO = "/usr/sbin/mosquitto"
SAMPLE_S = 10.0


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def clip_frames():
    data = open(CLIP, "rb").read()
    h = data.index(b"\n") + 1
    n = data.count(b"FRAME\n")
    size = (len(data) - h) // n
    return data[:h], [data[h + i * size : h + (i + 1) * size] for i in range(n)]


class Timeline:
    """Event times and counters shared by the threads."""

    def __init__(self):
        self.lock = threading.Lock()
        self.t0 = time.monotonic()
        self.counts = {}
        self.first_after = {}  # (what, since) -> first time seen after since

    def now(self):
        return time.monotonic() - self.t0

    def seen(self, what, n=1):
        t = self.now()
        with self.lock:
            self.counts[what] = self.counts.get(what, 0) + n
            for key in list(self.first_after):
                if key[0] == what and self.first_after[key] is None and t >= key[1]:
                    self.first_after[key] = t

    def watch(self, what, since):
        with self.lock:
            self.first_after[(what, since)] = None

    def count(self, what):
        with self.lock:
            return self.counts.get(what, 0)


class Broker:
    def __init__(self, d, port):
        self.conf = os.path.join(d, "mosquitto.conf")
        with open(self.conf, "w") as f:
            f.write(f"listener {port} 127.0.0.1\npersistence false\nallow_anonymous true\n")
        self.port, self.log, self.proc = port, os.path.join(d, "mosquitto.log"), None

    def start(self):
        self.proc = subprocess.Popen(
            [MOSQUITTO, "-c", self.conf],
            stdout=subprocess.DEVNULL,
            stderr=open(self.log, "a"),
        )
        for _ in range(100):
            try:
                socket.create_connection(("127.0.0.1", self.port), 0.2).close()
                return
            except OSError:
                time.sleep(0.05)
        raise SystemExit("soak: mosquitto did not listen")

    def kill(self):
        self.proc.send_signal(signal.SIGKILL)
        self.proc.wait()


class Socat:
    def __init__(self, d):
        self.ours, self.peer, self.proc = (
            os.path.join(d, "mocapd-tty"),
            os.path.join(d, "peer-tty"),
            None,
        )

    def start(self):
        link = lambda p: f"pty,raw,echo=0,link={p}"  # noqa: E731
        self.proc = subprocess.Popen(
            ["socat", link(self.ours), link(self.peer)],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        for _ in range(100):
            if os.path.exists(self.ours) and os.path.exists(self.peer):
                return
            time.sleep(0.05)
        raise SystemExit("soak: socat made no pty pair")

    def kill(self):
        self.proc.terminate()
        self.proc.wait()


def uart_reader(path, baud, tl, stop):
    """Decodes the UART stream; reopens the port whenever it goes away."""
    while not stop.is_set():
        try:
            port = serial.Serial(path, baud, timeout=0.5)
        except (serial.SerialException, OSError):
            time.sleep(0.2)
            continue
        buf = bytearray()
        try:
            while not stop.is_set():
                chunk = port.read(4096)
                if not chunk:
                    if not os.path.exists(path):
                        break
                    continue
                buf += chunk
                while b"\x00" in buf:
                    frame, _, rest = buf.partition(b"\x00")
                    buf = bytearray(rest)
                    if not frame:
                        continue
                    try:
                        rec = uart_decode.parse_packet(uart_decode.cobs_decode(bytes(frame)))
                    except ValueError:
                        rec = {"kind": "bad"}
                    tl.seen("uart_" + rec["kind"])
        except (serial.SerialException, OSError):
            pass
        finally:
            port.close()


def subscriber(port, prefix, tl):
    c = mqtt.Client(mqtt.CallbackAPIVersion.VERSION2, client_id="soak-sub")
    c.reconnect_delay_set(min_delay=1, max_delay=2)
    c.on_connect = lambda c, u, f, rc, p: c.subscribe(f"{prefix}/#")

    def on_message(c, u, m):
        tl.seen("mqtt_" + m.topic.rsplit("/", 1)[-1])

    c.on_message = on_message
    c.connect_async("127.0.0.1", port, keepalive=5)
    c.loop_start()
    return c


def sample(pid):
    status = open(f"/proc/{pid}/status").read()
    get = lambda k: int(next(l for l in status.splitlines() if l.startswith(k)).split()[1])  # noqa: E731
    return {
        "rss_mb": get("VmRSS:") / 1024,
        "hwm_mb": get("VmHWM:") / 1024,
        "threads": get("Threads:"),
        "fds": len(os.listdir(f"/proc/{pid}/fd")),
    }


def config(out, mqtt_port, tty, iterations):
    return f"""# soak config (scripts/soak.py)
[camera]
width = 176
height = 144
hfov_deg = 55.0
[fit]
iterations = {iterations}
[source]
uri = "y4m:-"
pace = "fast"
[pipeline]
stats_interval_s = 10.0
[sinks.mqtt]
url = "mqtt://127.0.0.1:{mqtt_port}"
prefix = "soak"
device_id = "box"
poses_max_hz = 10.0
[sinks.uart]
port = "{tty}"
baud = 921600
mode = "binary"
"""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--mocapd", default=os.path.join(ROOT, "target", "release", "mocapd"))
    ap.add_argument("--frames", type=int, default=100_000)
    ap.add_argument("--corrupt-every", type=int, default=1000)
    ap.add_argument("--broker-kills", type=int, default=5)
    ap.add_argument("--broker-down-s", type=float, default=5.0)
    ap.add_argument("--uart-drops", type=int, default=3)
    ap.add_argument("--hup-every", type=float, default=180.0)
    ap.add_argument("--warmup-s", type=float, default=60.0)
    ap.add_argument("--rss-budget-mb", type=float, default=5.0)
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "soak"))
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    tl = Timeline()
    header, frames = clip_frames()

    broker = Broker(a.out, free_port())
    broker.start()
    socat = Socat(a.out)
    socat.start()
    stop = threading.Event()
    reader = threading.Thread(target=uart_reader, args=(socat.peer, 921600, tl, stop), daemon=True)
    reader.start()
    sub = subscriber(broker.port, "soak/box", tl)

    cfg = os.path.join(a.out, "soak.toml")
    configs = [config(a.out, broker.port, socat.ours, it) for it in (6, 8)]
    open(cfg, "w").write(configs[0])
    log = open(os.path.join(a.out, "mocapd.log"), "w")
    d = subprocess.Popen(
        [a.mocapd, "run", "--config", cfg], stdin=subprocess.PIPE, stderr=log, cwd=ROOT
    )

    # The fault schedule, by frames fed.
    kills = [int(a.frames * (k + 1) / (a.broker_kills + 1)) for k in range(a.broker_kills)]
    drops = [int(a.frames * (k + 0.5) / (a.uart_drops + 0.5)) for k in range(a.uart_drops)]
    events = []  # (time, what)
    fed = {"frames": 0, "damaged": 0, "lost": 0}

    def feed():
        try:
            d.stdin.write(header)
            for i in range(a.frames):
                f = frames[i % len(frames)]
                if i and i % a.corrupt_every == 0:
                    kind = (i // a.corrupt_every) % 3
                    if kind == 0:  # a broken FRAME tag: the frame is lost
                        f = b"FRAMX" + f[5:]
                        fed["lost"] += 1
                    elif kind == 1:  # cut short: lost
                        f = f[: len(f) - 1000]
                        fed["lost"] += 1
                    else:  # garbage before the header: nothing lost
                        f = os.urandom(500).replace(b"F", b"f") + f
                    fed["damaged"] += 1
                d.stdin.write(f)
                fed["frames"] = i + 1
            d.stdin.close()
        except BrokenPipeError:
            events.append((tl.now(), "feed: mocapd closed its stdin"))

    feeder = threading.Thread(target=feed, daemon=True)
    feeder.start()

    samples, next_sample, next_hup, hups = [], SAMPLE_S, a.hup_every, 0
    restarts = []  # (what, down at, up at)
    hup_times = []
    early_exit = None
    while feeder.is_alive():
        t = tl.now()
        if d.poll() is not None:
            early_exit = (t, d.returncode)
            break
        if t >= next_sample:
            s = sample(d.pid)
            s.update(t=t, frames=fed["frames"], mqtt_poses=tl.count("mqtt_poses"),
                     uart_poses=tl.count("uart_poses"))
            samples.append(s)
            print(f"[{t:7.0f} s] {fed['frames']:6d} frames fed, RSS {s['rss_mb']:.1f} MB, "
                  f"threads {s['threads']}, fds {s['fds']}, mqtt poses {s['mqtt_poses']}, "
                  f"uart poses {s['uart_poses']}", flush=True)
            next_sample += SAMPLE_S
        if kills and fed["frames"] >= kills[0]:
            kills.pop(0)
            broker.kill()
            down = tl.now()
            time.sleep(a.broker_down_s)
            broker.start()
            up = tl.now()
            tl.watch("mqtt_poses", up)
            tl.watch("mqtt_status", up)
            restarts.append(("broker", down, up))
            events.append((down, f"broker killed, back after {up - down:.1f} s"))
        if drops and fed["frames"] >= drops[0]:
            drops.pop(0)
            socat.kill()
            down = tl.now()
            time.sleep(3.0)
            socat.start()
            up = tl.now()
            tl.watch("uart_poses", up)
            restarts.append(("uart", down, up))
            events.append((down, f"UART pty removed, back after {up - down:.1f} s"))
        if t >= next_hup:
            hups += 1
            open(cfg, "w").write(configs[hups % 2])
            d.send_signal(signal.SIGHUP)
            events.append((t, f"SIGHUP {hups} (fit.iterations = {(6, 8)[hups % 2]})"))
            hup_times.append(t)
            next_hup += a.hup_every
        time.sleep(0.1)

    rc = d.wait(timeout=30) if early_exit is None else early_exit[1]
    t_end = tl.now()
    time.sleep(3)  # the subscriber and reader catch the last messages
    stop.set()
    sub.loop_stop()
    broker.kill()
    socat.kill()
    log.close()
    text = open(os.path.join(a.out, "mocapd.log")).read()
    with open(os.path.join(a.out, "events.txt"), "w") as f:
        f.writelines(f"{t:8.1f} s  {what}\n" for t, what in events)
    report(a, samples, restarts, hup_times, fed, rc, early_exit, t_end, text, tl)


def segments(samples, hup_times, warmup_s):
    """RSS between reloads: (start, first, last, spread) of each stretch,
    leaving out the sample taken while a reload was in progress."""
    bounds = [warmup_s] + [t for t in hup_times if t > warmup_s] + [float("inf")]
    out = []
    for lo, hi in zip(bounds, bounds[1:]):
        v = [s["rss_mb"] for s in samples if lo + SAMPLE_S < s["t"] < hi]
        if len(v) >= 2:
            out.append((lo, v[0], v[-1], max(v) - min(v)))
    return out


def report(a, samples, restarts, hup_times, fed, rc, early_exit, t_end, log, tl):
    hups = len(hup_times)
    with open(os.path.join(a.out, "samples.csv"), "w") as f:
        keys = ["t", "frames", "rss_mb", "hwm_mb", "threads", "fds", "mqtt_poses", "uart_poses"]
        f.write(",".join(keys) + "\n")
        for s in samples:
            f.write(",".join(f"{s[k]:.2f}" if isinstance(s[k], float) else str(s[k]) for k in keys) + "\n")
    warm = [s for s in samples if s["t"] >= a.warmup_s] or samples
    rss = [s["rss_mb"] for s in warm]
    ts = [s["t"] for s in warm]
    n = len(rss)
    slope = 0.0
    if n >= 2:
        mt, mr = sum(ts) / n, sum(rss) / n
        var = sum((t - mt) ** 2 for t in ts)
        slope = sum((t - mt) * (r - mr) for t, r in zip(ts, rss)) / var * 3600 if var else 0.0
    growth = rss[-1] - rss[0] if rss else float("nan")
    # A reload rebuilds the detector and moves RSS to a new level, up or
    # down; between reloads it must stay flat, and the levels must not climb.
    segs = segments(samples, hup_times, a.warmup_s)
    spread = max((sg[3] for sg in segs), default=float("nan"))
    half = [s["rss_mb"] for s in warm if s["t"] < warm[-1]["t"] / 2] or rss
    q = max(1, n // 4)
    climb = max(rss[-q:]) - max(half) if rss else float("nan")
    resync = log.count("damaged stream at frame")
    lost = sum(int(l.split(" frame(s) lost")[0].rsplit(" ", 1)[-1])
               for l in log.splitlines() if "damaged stream at frame" in l)
    reloaded = log.count("config reloaded")
    refused = log.count("reload refused")
    errors = sorted({l.split("  ", 1)[-1][:110] for l in log.splitlines() if " ERROR " in l})
    recov = []
    for what, down, up in restarts:
        topic = "mqtt_poses" if what == "broker" else "uart_poses"
        first = tl.first_after.get((topic, up))
        recov.append((what, down, up, None if first is None else first - up))
    checks = [
        ("mocapd ran to the end of the feed", early_exit is None),
        ("and exited 0", rc == 0),
        (f"every damaged frame resynchronised ({resync} of {fed['damaged']})", resync == fed["damaged"]),
        (f"frames counted lost as injected ({lost} of {fed['lost']})", lost == fed["lost"]),
        (f"every SIGHUP reloaded ({reloaded} of {hups}, {refused} refused)", reloaded == hups and refused == 0),
        ("poses back after every broker restart and UART reopen", all(r[3] is not None for r in recov)),
        (f"RSS flat between reloads (largest spread {spread:.2f} MB < 1 MB)", spread < 1.0),
        (f"RSS levels do not climb (last quarter's peak {climb:+.2f} MB over the first half's "
         f"< {a.rss_budget_mb} MB)", climb < a.rss_budget_mb),
        ("no panics", "panicked" not in log),
    ]
    lines = [
        "# mocapd soak",
        "",
        f"{fed['frames']} frames fed in {t_end / 60:.1f} min ({fed['frames'] / max(t_end, 1e-9):.1f} fps); "
        f"{fed['damaged']} damaged frames, {len(restarts)} outages, {hups} SIGHUPs.",
        "",
        "| check | result |",
        "|---|---|",
    ]
    lines += [f"| {c} | {'pass' if ok else 'FAIL'} |" for c, ok in checks]
    if samples:
        first, last = samples[0], samples[-1]
        lines += [
            "",
            "| memory and resources | value |",
            "|---|---|",
            f"| RSS at the first sample ({first['t']:.0f} s) / after warm-up ({a.warmup_s:.0f} s) / at the end | "
            f"{first['rss_mb']:.1f} / {rss[0]:.1f} / {last['rss_mb']:.1f} MB |",
            f"| RSS min / max after warm-up | {min(rss):.1f} / {max(rss):.1f} MB |",
            f"| RSS end minus after warm-up | {growth:+.2f} MB |",
            f"| RSS level after each reload (MB) | {' '.join(f'{sg[1]:.1f}' for sg in segs)} |",
            f"| RSS trend after warm-up (least squares) | {slope:+.2f} MB/h |",
            f"| peak RSS (VmHWM) | {last['hwm_mb']:.1f} MB |",
            f"| threads first / max / last | {first['threads']} / {max(s['threads'] for s in samples)} / {last['threads']} |",
            f"| open files first / max / last | {first['fds']} / {max(s['fds'] for s in samples)} / {last['fds']} |",
            f"| MQTT poses / status messages received | {tl.count('mqtt_poses')} / {tl.count('mqtt_status')} |",
            f"| UART poses frames decoded / bad | {tl.count('uart_poses')} / {tl.count('uart_bad')} |",
        ]
    lines += ["", "| outage | down at | back at | first poses after it |", "|---|---|---|---|"]
    for what, down, up, after in recov:
        lines.append(f"| {what} | {down:.0f} s | {up:.0f} s | "
                     f"{'never' if after is None else f'{after:.1f} s'} |")
    if errors:
        lines += ["", "ERROR lines in the log (distinct):", ""] + [f"- `{e}`" for e in errors]
    if early_exit:
        lines += ["", f"mocapd exited early at {early_exit[0]:.0f} s with code {early_exit[1]}"]
    text = "\n".join(lines) + "\n"
    open(os.path.join(a.out, "report.md"), "w").write(text)
    print(text)
    sys.exit(0 if all(ok for _, ok in checks) else 1)


if __name__ == "__main__":
    main()
