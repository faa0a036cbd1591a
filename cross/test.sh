#!/usr/bin/env bash
# The cross test: mocapd built for aarch64 on this x86-64 host, run under
# qemu-user (cross/run.sh), must give what the x86 build gives:
#  (a) check-config on the bundled configs: the same exit status and output;
#  (b) fit of a benchmark scene (x86 `mocapd sim` writes its detections):
#      the same frames and ids, 3D points equal to the files' 0.1 mm;
#  (c) detect on real frames (the first frames of the carphone clip) with
#      the default FP32 model: the same persons, keypoints within 0.01 px,
#      scores within 0.001; with the INT8 model, whose ONNX Runtime kernels
#      differ between x86 and ARM, the differences are reported and aarch64's
#      INT8 is checked loosely against aarch64's FP32.
# It prints the figures and each step's time on x86 and under qemu. Emulated
# times are NOT ARM times: qemu translates every instruction (the detector
# runs tens of times slower than on the host, and than on a board).
# Installs and builds what it needs: scripts/setup.sh (models, clips, x86
# ONNX Runtime), cross/setup.sh, the x86 release build and cross/build.sh.
# Needs root for apt (or the packages already there) and, for the cpuinfo
# bind mount, root or unprivileged user namespaces. CROSS_JOBS (default 2)
# is cargo's -j.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { echo "cross/test: $*"; }
trap 'echo "cross/test: FAILED (cross/test.sh line $LINENO)" >&2' ERR
now() { date +%s.%N; }
secs() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; }
jobs=${CROSS_JOBS:-2}
t_start=$(now)
say "host: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg) (other work on the machine slows every figure below)"

echo "== scripts/setup.sh (models, clips, x86 ONNX Runtime)"
bash scripts/setup.sh
echo "== cross/setup.sh"
bash cross/setup.sh
. cross/env.sh

echo "== builds"
t0=$(now)
cargo build --release -j "$jobs" --quiet
t_x86_build=$(secs "$t0" "$(now)")
X86="${CARGO_TARGET_DIR:-target}/release/mocapd"
say "x86-64 release build: ${t_x86_build} s (incremental when scripts/test.sh built it already)"
t0=$(now)
bash cross/build.sh -j "$jobs" --quiet
t_arm_build=$(secs "$t0" "$(now)")
ARM="$CROSS_BIN"
say "aarch64 release build: ${t_arm_build} s"

W=target/cross
rm -rf "$W"
mkdir -p "$W"
timings=()
# timed VAR CMD...: runs CMD, stores its wall time in seconds in VAR,
# returns CMD's status.
timed() {
    local var=$1 t0 rc=0
    shift
    t0=$(now)
    "$@" || rc=$?
    printf -v "$var" '%s' "$(secs "$t0" "$(now)")"
    return "$rc"
}
arm() { bash cross/run.sh "$ARM" "$@"; }

echo "== (a) check-config on x86 and under qemu"
t_cc_x86=0
t_cc_arm=0
bad="$W/bad.toml"
printf '[camera]\nwidth = 0\nheight = 144\nhfov_deg = 55.0\n[fit]\niterations = 0\n' > "$bad"
for cfg in configs/demo.toml configs/example.toml configs/carphone.toml "$bad"; do
    set +e
    t0=$(now)
    # `|| rc=$?`: an expected exit 78 is not an error (nor the ERR trap's).
    rc_x86=0
    "$X86" check-config "$cfg" > "$W/cc.x86" 2>&1 || rc_x86=$?
    t1=$(now)
    rc_arm=0
    arm check-config "$cfg" > "$W/cc.arm" 2>&1 || rc_arm=$?
    t2=$(now)
    set -e
    t_cc_x86=$(awk -v s="$t_cc_x86" -v a="$t0" -v b="$t1" 'BEGIN { printf "%.3f", s + b - a }')
    t_cc_arm=$(awk -v s="$t_cc_arm" -v a="$t1" -v b="$t2" 'BEGIN { printf "%.3f", s + b - a }')
    if [ "$rc_x86" != "$rc_arm" ] || ! cmp -s "$W/cc.x86" "$W/cc.arm"; then
        say "FAIL: check-config $cfg: x86 exit $rc_x86, aarch64 exit $rc_arm; outputs:"
        diff "$W/cc.x86" "$W/cc.arm" || true
        exit 1
    fi
    want=0
    [ "$cfg" = "$bad" ] && want=78
    [ "$rc_x86" = "$want" ] || { say "FAIL: check-config $cfg: exit $rc_x86, expected $want"; cat "$W/cc.x86"; exit 1; }
    say "check-config $cfg: exit $rc_x86 on both, identical output ($(wc -l < "$W/cc.x86") lines)"
done
timings+=("check-config x4|$t_cc_x86|$t_cc_arm")

echo "== (b) fit of the walk scene on x86 and under qemu"
"$X86" sim --scenario walk --seed 1 --detections "$W/walk.detections.jsonl" \
    --truth "$W/walk.truth.jsonl" --config "$W/walk.camera.toml"
say "scene walk, seed 1: $(wc -l < "$W/walk.detections.jsonl") frames of detections (x86 mocapd sim)"
timed t_fit_x86 "$X86" fit --config configs/example.toml --detections "$W/walk.detections.jsonl" --out "$W/walk.poses.x86.jsonl"
timed t_fit_arm arm fit --config configs/example.toml --detections "$W/walk.detections.jsonl" --out "$W/walk.poses.arm.jsonl"
timings+=("fit walk (600 frames)|$t_fit_x86|$t_fit_arm")
if cmp -s "$W/walk.poses.x86.jsonl" "$W/walk.poses.arm.jsonl"; then
    say "poses: byte-identical ($(wc -c < "$W/walk.poses.x86.jsonl") bytes)"
else
    say "poses: not byte-identical; comparing values"
fi
python3 cross/compare.py poses "$W/walk.poses.x86.jsonl" "$W/walk.poses.arm.jsonl" --max-mm 0.1
for which in x86 arm; do
    "$X86" eval --config configs/example.toml --truth "$W/walk.truth.jsonl" --poses "$W/walk.poses.$which.jsonl" > "$W/walk.eval.$which.txt"
done
if cmp -s "$W/walk.eval.x86.txt" "$W/walk.eval.arm.txt"; then
    say "eval against the ground truth: identical on both ($(grep -i -m1 -o 'mpjpe[^,]*' "$W/walk.eval.x86.txt" || head -n 1 "$W/walk.eval.x86.txt"))"
else
    say "eval differs:"
    diff "$W/walk.eval.x86.txt" "$W/walk.eval.arm.txt" || true
fi

echo "== (c) detect on real frames on x86 and under qemu (CROSS_CPU=${CROSS_CPU:-cortex-a72})"
frames=${CROSS_DETECT_FRAMES:-3}
clip="$W/carphone.first$frames.y4m"
ffmpeg -loglevel error -y -i target/clips/carphone_pristine.y4m -frames:v "$frames" -f yuv4mpegpipe "$clip"
for model in fp32 int8; do
    cfg="$W/detect.$model.toml"
    # One warm-up inference (the default is 2): each costs seconds under qemu.
    printf '[detector]\nmodel = "models/movenet_multipose_%s.onnx"\nwarmup = 1\n' "$model" > "$cfg"
    timed t_det_x86 "$X86" -v detect --config "$cfg" --source "y4m:$clip" --out "$W/det.$model.x86.jsonl" 2> "$W/det.$model.x86.log" \
        || { say "FAIL: x86 detect ($model):"; cat "$W/det.$model.x86.log"; exit 1; }
    timed t_det_arm arm -v detect --config "$cfg" --source "y4m:$clip" --out "$W/det.$model.arm.jsonl" 2> "$W/det.$model.arm.log" \
        || { say "FAIL: aarch64 detect ($model) under qemu:"; cat "$W/det.$model.arm.log"; exit 1; }
    inf_x86=$(grep -o 'inference_ms=[0-9.]*' "$W/det.$model.x86.log" | tail -n 1 | cut -d= -f2)
    inf_arm=$(grep -o 'inference_ms=[0-9.]*' "$W/det.$model.arm.log" | tail -n 1 | cut -d= -f2)
    timings+=("detect $model, $frames frames (process)|$t_det_x86|$t_det_arm")
    timings+=("  inference per frame, ms|$(printf '%.1f' "$inf_x86")|$(printf '%.1f' "$inf_arm")")
    say "$model: $(grep -c '"score"' "$W/det.$model.x86.jsonl" || true) of $frames frames with persons"
    if [ "$model" = fp32 ]; then
        # The default model: the same figures to the files' last digit.
        python3 cross/compare.py detections "$W/det.$model.x86.jsonl" "$W/det.$model.arm.jsonl" \
            --max-px 0.01 --max-score 0.001 --max-kscore 0.001
    else
        # ONNX Runtime's int8 kernels differ between x86 (AVX2/AVX-512 VNNI)
        # and ARM (NEON, the same on Cortex-A72, A76 and qemu's max): the
        # quantised model is not reproducible across architectures. Reported,
        # and aarch64's INT8 is checked against aarch64's FP32 as loosely as
        # INT8 agrees with FP32 on x86 (a broken quantised run, as dynamic
        # quantisation once gave, scores persons near 0).
        # Reported only, so a difference does not stop the script: on an
        # x86 CPU without AVX-512 VNNI / AVX-VNNI (an AVX2-only AMD EPYC,
        # 2026-12-18) ONNX Runtime's default INT8 kernels scored no person
        # at all, until the session asked for its exact ones
        # (src/detect/session.rs); the flags are printed should it recur.
        say "int8, x86 vs aarch64 (reported, not bounded):"
        python3 cross/compare.py detections "$W/det.int8.x86.jsonl" "$W/det.int8.arm.jsonl" \
            || say "int8, x86 vs aarch64: they differ (reported, not bounded)"
        say "int8 vs fp32 on x86 (reported):"
        python3 cross/compare.py detections "$W/det.fp32.x86.jsonl" "$W/det.int8.x86.jsonl" \
            || say "int8 vs fp32 on x86: they differ (reported; this CPU's vnni flags: $(grep -o -m1 -w 'avx512_vnni\|avx_vnni' /proc/cpuinfo || echo none))"
        say "int8 vs fp32 on aarch64 (bounded: confident keypoints within 10 px, person scores within 0.15):"
        python3 cross/compare.py detections "$W/det.fp32.arm.jsonl" "$W/det.int8.arm.jsonl" \
            --max-px-conf 10 --max-score 0.15
    fi
done

echo "== the arm64 Debian package (scripts/package.sh arm64)"
bash scripts/package.sh arm64
deb=$(ls -t "${CARGO_TARGET_DIR:-target}"/deb/mocapd_*_arm64.deb | head -1)
# Not piped into grep -q: with pipefail, dpkg-deb's SIGPIPE would fail it.
info=$(dpkg-deb --info "$deb")
grep -q '^ Architecture: arm64$' <<< "$info"
dpkg-deb -x "$deb" "$W/deb"
# e_machine of the packaged ELF files: 0xb7, AArch64.
for f in usr/bin/mocapd usr/lib/mocapd/libonnxruntime.so; do
    machine=$(od -An -tx1 -j18 -N2 "$W/deb/$f" | tr -d ' ')
    [ "$machine" = b700 ] || { say "packaged $f is not AArch64 (e_machine $machine)"; false; }
done
# The packaged binary runs under qemu and accepts the packaged config.
cross/run.sh "$W/deb/usr/bin/mocapd" check-config "$W/deb/etc/mocapd/mocapd.toml"
say "$deb: arm64, AArch64 binary and ONNX Runtime"

echo "== timings: wall seconds; qemu times are emulated on this host, NOT ARM times"
printf '%-34s %10s %12s %8s\n' step x86-64 "aarch64/qemu" ratio
for row in "${timings[@]}"; do
    IFS='|' read -r name a b <<< "$row"
    printf '%-34s %10s %12s %8s\n' "$name" "$a" "$b" "$(awk -v a="$a" -v b="$b" 'BEGIN { if (a > 0) printf "%.0fx", b / a; else print "-" }')"
done
printf '%-34s %10s %12s\n' "release build" "$t_x86_build" "$t_arm_build"
say "load average at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
say "all cross checks passed in $(secs "$t_start" "$(now)") s"
