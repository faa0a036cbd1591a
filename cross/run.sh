#!/usr/bin/env bash
# Runs an aarch64 binary (e.g. cross/build.sh's mocapd) here under qemu-user:
#   cross/run.sh BINARY ARGS...
# It keeps the caller's working directory (the daemon resolves models/ and
# relative paths from there; run it from the repository root), and:
#  - gives the binary the target's glibc and libstdc++ (qemu -L, the sysroot
#    of Debian's cross packages);
#  - emulates the CPU named by CROSS_CPU (default cortex-a72, the Raspberry
#    Pi 4's; cortex-a76 is the Pi 5's) and shows the matching committed
#    /proc/cpuinfo, cross/cpuinfo/$CROSS_CPU, bind-mounted over the host's in
#    a private mount namespace. The trap this avoids: ONNX Runtime parses
#    /proc/cpuinfo at start-up, and the host's x86 text makes it crash
#    (SIGSEGV) under qemu; the host's own /proc/cpuinfo is not touched;
#  - points the daemon at the aarch64 ONNX Runtime through ORT_DYLIB_PATH:
#    cross/.ort-aarch64/libonnxruntime.so from cross/setup.sh, or
#    ORT_DYLIB_PATH_AARCH64 if set (the host's ORT_DYLIB_PATH, an x86
#    library, is replaced). A config's [detector] ort_library still wins.
# The mount needs CAP_SYS_ADMIN: as root it is used directly; otherwise an
# unprivileged user namespace is tried (unshare --map-root-user).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
. "$root/cross/env.sh"
[ $# -ge 1 ] || { echo "usage: cross/run.sh BINARY ARGS..." >&2; exit 64; }
cpu=${CROSS_CPU:-cortex-a72}
cpuinfo="$root/cross/cpuinfo/$cpu"
[ -f "$cpuinfo" ] || { echo "cross/run: no $cpuinfo (CROSS_CPU: $(ls "$root/cross/cpuinfo" | tr '\n' ' '))" >&2; exit 64; }
[ -n "$CROSS_QEMU" ] || { echo "cross/run: no qemu-aarch64 (run cross/setup.sh)" >&2; exit 69; }
lib="$root/cross/.ort-aarch64/libonnxruntime.so"
[ -f "$lib" ] || echo "cross/run: warning: no $lib (run cross/setup.sh); the detector will not load" >&2
export ORT_DYLIB_PATH="${ORT_DYLIB_PATH_AARCH64:-$lib}"

if [ "$(id -u)" = 0 ]; then ns=(unshare --mount --propagation private); else ns=(unshare --user --map-root-user --mount --propagation private); fi
# Inside the namespace: mount, then exec qemu (one process: signals and the
# exit status are the binary's).
exec "${ns[@]}" sh -c 'mount --bind "$1" /proc/cpuinfo || { echo "cross/run: cannot bind-mount $1 over /proc/cpuinfo" >&2; exit 71; }; shift; exec "$@"' \
    sh "$cpuinfo" "$CROSS_QEMU" -L "$CROSS_SYSROOT" -cpu "$cpu" "$@"
