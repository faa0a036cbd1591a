#!/usr/bin/env bash
# Builds the Debian package: scripts/package.sh [amd64|arm64] -> 
# target/deb/mocapd_<version>_<arch>.deb, with
#   /usr/bin/mocapd                          the daemon (stripped)
#   /usr/lib/mocapd/libonnxruntime.so        ONNX Runtime 1.32.0 (PyPI wheel's)
#   /usr/lib/mocapd/models/                  the models and their MANIFEST
#   /lib/systemd/system/mocapd.service       the unit (docs/service.md)
#   /usr/lib/sysusers.d/mocapd.conf          the user mocapd
#   /etc/mocapd/mocapd.toml                  the config (a conffile)
#   /usr/share/mocapd/can/*.dbc              the CAN databases
#   /usr/share/doc/mocapd/                   README, docs/, examples/
# Install on a board: apt install ./mocapd_*_arm64.deb, edit
# /etc/mocapd/mocapd.toml, systemctl enable --now mocapd.
# The binary: MOCAPD_BIN, else amd64's target/release/mocapd (built here if
# missing) or arm64's cross build (bash cross/build.sh). The library:
# .ort/ (scripts/setup.sh) or cross/.ort-aarch64/ (cross/setup.sh).
# OUT_DIR overrides target/deb.
set -euo pipefail
cd "$(dirname "$0")/.."

say() { echo "package: $*"; }
arch=${1:-amd64}
version=$(sed -n 's/^version = "\(.*\)"/\1/p' Cargo.toml | head -1)
target=${CARGO_TARGET_DIR:-target}
case "$arch" in
    amd64)
        bin=${MOCAPD_BIN:-$target/release/mocapd}
        [ -x "$bin" ] || cargo build --release --quiet
        ort=.ort/libonnxruntime.so
        strip=strip
        ;;
    arm64)
        bin=${MOCAPD_BIN:-$target/aarch64-unknown-linux-gnu/release/mocapd}
        [ -x "$bin" ] || { echo "package: no $bin: run bash cross/build.sh first" >&2; exit 1; }
        ort=cross/.ort-aarch64/libonnxruntime.so
        strip=aarch64-linux-gnu-strip
        ;;
    *)
        echo "package: unknown architecture '$arch' (amd64 or arm64)" >&2
        exit 64
        ;;
esac
[ -e "$ort" ] || { echo "package: no $ort: run scripts/setup.sh (amd64) or cross/setup.sh (arm64)" >&2; exit 1; }
(cd models && sha256sum --quiet -c MANIFEST) || { echo "package: models differ from models/MANIFEST: run scripts/setup.sh" >&2; exit 1; }

out=${OUT_DIR:-$target/deb}
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
install -D -m 755 "$bin" "$root/usr/bin/mocapd"
"$strip" "$root/usr/bin/mocapd"
install -D -m 644 "$(readlink -f "$ort")" "$root/usr/lib/mocapd/libonnxruntime.so"
for m in models/MANIFEST models/*.onnx models/LICENSE.Apache-2.0 models/README.md; do
    install -D -m 644 "$m" "$root/usr/lib/mocapd/$m"
done
install -D -m 644 systemd/mocapd.service "$root/lib/systemd/system/mocapd.service"
install -D -m 644 systemd/mocapd.sysusers "$root/usr/lib/sysusers.d/mocapd.conf"
install -D -m 644 packaging/mocapd.toml "$root/etc/mocapd/mocapd.toml"
for f in can/*.dbc; do install -D -m 644 "$f" "$root/usr/share/mocapd/$f"; done
doc=$root/usr/share/doc/mocapd
install -D -m 644 README.md "$doc/README.md"
for f in docs/*.md; do install -D -m 644 "$f" "$doc/$(basename "$f")"; done
for f in configs/*.toml; do install -D -m 644 "$f" "$doc/examples/$(basename "$f")"; done
cat > "$doc/copyright" <<COPY
Format: https://www.debian.org/doc/packaging-manuals/copyright-format/1.0/
Upstream-Name: mocapd

Files: *
License: Apache-2.0

Files: usr/lib/mocapd/libonnxruntime.so
Copyright: Microsoft Corporation
License: MIT (ONNX Runtime 1.32.0, from the onnxruntime wheel on PyPI)

Files: usr/lib/mocapd/models/*
License: Apache-2.0 (MoveNet MultiPose, converted by models/build.sh; see models/README.md)
COPY

mkdir -p "$root/DEBIAN"
for s in postinst prerm postrm; do install -m 755 "packaging/$s" "$root/DEBIAN/$s"; done
echo /etc/mocapd/mocapd.toml > "$root/DEBIAN/conffiles"
size=$(du -sk "$root" | cut -f1)
cat > "$root/DEBIAN/control" <<CONTROL
Package: mocapd
Version: $version
Architecture: $arch
Maintainer: mocapd developers <mocapd@localhost>
Installed-Size: $size
Depends: libc6 (>= 2.34), libgcc-s1, libstdc++6
Recommends: systemd
Suggests: mosquitto
Section: video
Priority: optional
Homepage: file:///usr/share/doc/mocapd/README.md
Description: multi-person 3D motion capture from one camera
 mocapd grabs frames from a V4L2 camera, detects people with a MoveNet
 model on ONNX Runtime, fits a person-specific 3D skeleton to each, and
 publishes the person count and 3D poses over MQTT (with Home Assistant
 discovery), a serial line or CAN. It runs as a systemd service.
CONTROL
mkdir -p "$out"
deb=$out/mocapd_${version}_${arch}.deb
dpkg-deb --root-owner-group -Zgzip --build "$root" "$deb" >/dev/null
say "$deb ($(du -h "$deb" | cut -f1), installed $((size / 1024)) MiB)"
