# Sourced by cross/build.sh (and cross/test.sh): the environment that makes
# cargo build mocapd for aarch64-unknown-linux-gnu on an x86-64 Debian host.
# Environment variables only, so nothing here touches an x86 build.
#  - linker and C compiler (ring, the rustls provider, compiles C and
#    assembly with the cc crate): Debian's gcc-aarch64-linux-gnu;
#  - bindgen (the v4l crate's v4l2-sys-mit generates its bindings at build
#    time): bindgen tells clang the target, and clang needs the target's
#    linux/videodev2.h and asm/ headers (linux-libc-dev-arm64-cross; the
#    host's /usr/include has x86 asm/ headers). Debian's clang 14 finds
#    /usr/aarch64-linux-gnu/include by itself (the bindings came out
#    byte-identical without this variable, and differ from x86's as they
#    must: __nlink_t, __blksize_t...); the explicit sysroot is for hosts whose
#    clang does not look there.
CROSS_TARGET=aarch64-unknown-linux-gnu
CROSS_SYSROOT=/usr/aarch64-linux-gnu
export CARGO_TARGET_AARCH64_UNKNOWN_LINUX_GNU_LINKER=aarch64-linux-gnu-gcc
export CC_aarch64_unknown_linux_gnu=aarch64-linux-gnu-gcc
export AR_aarch64_unknown_linux_gnu=aarch64-linux-gnu-ar
export BINDGEN_EXTRA_CLANG_ARGS_aarch64_unknown_linux_gnu="--sysroot=$CROSS_SYSROOT -I$CROSS_SYSROOT/include"
CROSS_BIN="${CARGO_TARGET_DIR:-target}/$CROSS_TARGET/release/mocapd"
# qemu-user's binary (Debian's qemu-user, or qemu-user-static's name).
CROSS_QEMU=$(command -v qemu-aarch64 || command -v qemu-aarch64-static || true)
