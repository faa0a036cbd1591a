#!/usr/bin/env bash
# Installs what building mocapd for aarch64 (Raspberry Pi 4/5 on a 64-bit
# OS, Jetson) and running it here under emulation need, idempotently:
#  - rustup: the aarch64-unknown-linux-gnu standard library
#  - Debian: gcc-aarch64-linux-gnu (linker and C compiler for ring; brings
#    the target's glibc and libstdc++, the sysroot /usr/aarch64-linux-gnu),
#    libc6-dev-arm64-cross and linux-libc-dev-arm64-cross (the target's C and
#    kernel headers, which bindgen reads for the v4l crate), libclang-dev
#    (bindgen itself, as in scripts/setup.sh), qemu-user (qemu-aarch64, to
#    run the result here) and util-linux's unshare (cross/run.sh); python3
#    (already needed by scripts/setup.sh) takes the library out of the wheel
#  - PyPI: the onnxruntime 1.32.0 manylinux aarch64 wheel, checked by
#    sha256; its libonnxruntime.so (also checked) goes to
#    cross/.ort-aarch64/libonnxruntime.so, which cross/run.sh gives the
#    daemon. The wheel is pinned to CPython 3.11 so that the digest below does
#    not depend on the host's Python: the shared library is the same in every
#    Python flavour of the wheel, only the Python bindings differ.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { echo "cross/setup: $*"; }

ORT_VERSION=1.32.0
ORT_WHEEL=onnxruntime-1.32.0-cp311-cp311-manylinux_2_28_aarch64.whl
ORT_WHEEL_SHA256=2303372a85299b6757b0e11e1cbf13e410ddf7e10c37f4b37e99d1c90e7daf7c
ORT_SO_SHA256=49852228a93995158b2a813d4df487d47a1b76b0eaa894507ef49e91b6d7954a
ORT_DIR=cross/.ort-aarch64

command -v rustup >/dev/null || { echo "cross/setup: rustup is needed (rustup.rs) to add the aarch64 target" >&2; exit 1; }
if ! rustup target list --installed | grep -qx aarch64-unknown-linux-gnu; then
    say "adding the Rust target aarch64-unknown-linux-gnu (rustup)"
    rustup target add aarch64-unknown-linux-gnu
fi
say "Rust target aarch64-unknown-linux-gnu installed"

need=()
command -v aarch64-linux-gnu-gcc >/dev/null || need+=(gcc-aarch64-linux-gnu)
[ -e /usr/aarch64-linux-gnu/lib/libc.so ] || need+=(libc6-dev-arm64-cross)
[ -e /usr/aarch64-linux-gnu/include/linux/videodev2.h ] || need+=(linux-libc-dev-arm64-cross)
# Debian 12 has both qemu-user (dynamic) and qemu-user-static; either gives
# qemu-aarch64 (the static one as qemu-aarch64-static). No binfmt is needed:
# cross/run.sh calls qemu explicitly.
command -v qemu-aarch64 >/dev/null || command -v qemu-aarch64-static >/dev/null || need+=(qemu-user)
command -v unshare >/dev/null || need+=(util-linux)
compgen -G '/usr/lib/llvm-*/lib/libclang.so*' >/dev/null \
    || compgen -G '/usr/lib/*/libclang.so*' >/dev/null \
    || compgen -G '/usr/lib/*/libclang-[0-9]*.so*' >/dev/null \
    || need+=(libclang-dev)
if [ ${#need[@]} -gt 0 ]; then
    say "installing ${need[*]} (Debian)"
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
qemu=$(command -v qemu-aarch64 || command -v qemu-aarch64-static)
say "cross toolchain: $(aarch64-linux-gnu-gcc --version | head -n 1); $("$qemu" --version | head -n 1)"

sha() { sha256sum "$1" | cut -d' ' -f1; }
if [ -f "$ORT_DIR/libonnxruntime.so" ] && [ "$(sha "$ORT_DIR/libonnxruntime.so")" = "$ORT_SO_SHA256" ]; then
    say "aarch64 ONNX Runtime $ORT_VERSION: $ORT_DIR/libonnxruntime.so (sha256 ok)"
else
    mkdir -p "$ORT_DIR/wheel"
    wheel="$ORT_DIR/wheel/$ORT_WHEEL"
    if [ ! -f "$wheel" ] || [ "$(sha "$wheel")" != "$ORT_WHEEL_SHA256" ]; then
        # pip from scripts/setup.sh's venv if there is one, else a venv of our own.
        if [ -x .venv/bin/pip ]; then
            pip=.venv/bin/pip
        else
            [ -x "$ORT_DIR/venv/bin/pip" ] || python3 -m venv "$ORT_DIR/venv"
            pip="$ORT_DIR/venv/bin/pip"
        fi
        say "downloading $ORT_WHEEL (PyPI, pip download)"
        rm -f "$wheel"
        "$pip" download -q --disable-pip-version-check "onnxruntime==$ORT_VERSION" \
            --platform manylinux_2_28_aarch64 --python-version 3.11 --implementation cp --abi cp311 \
            --only-binary=:all: --no-deps -d "$ORT_DIR/wheel"
        [ -f "$wheel" ] || { echo "cross/setup: pip did not download $ORT_WHEEL" >&2; exit 1; }
    fi
    got=$(sha "$wheel")
    [ "$got" = "$ORT_WHEEL_SHA256" ] || { echo "cross/setup: $wheel has sha256 $got, expected $ORT_WHEEL_SHA256" >&2; exit 1; }
    python3 - "$wheel" "$ORT_DIR/libonnxruntime.so.tmp" <<'EOF'
import shutil, sys, zipfile
with zipfile.ZipFile(sys.argv[1]) as z, z.open("onnxruntime/capi/libonnxruntime.so.1.32.0") as src, open(sys.argv[2], "wb") as dst:
    shutil.copyfileobj(src, dst)
EOF
    got=$(sha "$ORT_DIR/libonnxruntime.so.tmp")
    [ "$got" = "$ORT_SO_SHA256" ] || { echo "cross/setup: the wheel's libonnxruntime.so has sha256 $got, expected $ORT_SO_SHA256" >&2; exit 1; }
    mv "$ORT_DIR/libonnxruntime.so.tmp" "$ORT_DIR/libonnxruntime.so"
    say "aarch64 ONNX Runtime $ORT_VERSION: $ORT_DIR/libonnxruntime.so (from $ORT_WHEEL, sha256 ok)"
fi
