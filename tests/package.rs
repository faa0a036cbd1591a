//! The Debian package (scripts/package.sh amd64) built from the binary
//! under test, checked with dpkg-deb, installed with dpkg into a scratch
//! root (its postinst creates the user there), run from there (the packaged
//! ONNX Runtime and models detect a person on real frames), then removed
//! and purged. The arm64 package is built by the cross test.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn ok(o: Output, what: &str) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{what}: {out}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn dpkg(root: &Path, args: &[&str]) -> String {
    let o = Command::new("dpkg")
        .arg(format!("--root={}", root.display()))
        .args([
            "--force-script-chrootless",
            "--force-depends",
            "--log=/dev/null",
        ])
        .args(args)
        .output()
        .unwrap();
    ok(o, &format!("dpkg {args:?}"))
}

#[test]
fn the_deb_installs_runs_detects_and_removes_in_a_scratch_root() {
    let d = std::env::temp_dir().join(format!("mocapd-package-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    let out = d.join("deb");
    ok(
        Command::new("bash")
            .arg(Path::new(ROOT).join("scripts/package.sh"))
            .arg("amd64")
            .env("MOCAPD_BIN", env!("CARGO_BIN_EXE_mocapd"))
            .env("OUT_DIR", &out)
            .output()
            .unwrap(),
        "scripts/package.sh amd64",
    );
    let version = env!("CARGO_PKG_VERSION");
    let deb = out.join(format!("mocapd_{version}_amd64.deb"));
    let info = ok(
        Command::new("dpkg-deb")
            .arg("--info")
            .arg(&deb)
            .output()
            .unwrap(),
        "dpkg-deb --info",
    );
    for field in [
        "Package: mocapd",
        "Architecture: amd64",
        &format!("Version: {version}"),
        "Depends: libc6 (>= 2.34)",
        "conffiles",
        "postinst",
    ] {
        assert!(info.contains(field), "{field}: {info}");
    }

    // Into an empty root, as dpkg would on a board.
    let root = d.join("root");
    for p in ["var/lib/dpkg/info", "var/lib/dpkg/updates", "etc"] {
        std::fs::create_dir_all(root.join(p)).unwrap();
    }
    std::fs::write(root.join("var/lib/dpkg/status"), "").unwrap();
    dpkg(&root, &["-i", &deb.display().to_string()]);
    let at = |p: &str| -> PathBuf { root.join(p.trim_start_matches('/')) };
    for p in [
        "/usr/bin/mocapd",
        "/usr/lib/mocapd/libonnxruntime.so",
        "/usr/lib/mocapd/models/MANIFEST",
        "/usr/lib/mocapd/models/movenet_multipose_fp32.onnx",
        "/usr/lib/mocapd/models/movenet_multipose_int8.onnx",
        "/usr/lib/sysusers.d/mocapd.conf",
        "/etc/mocapd/mocapd.toml",
        "/usr/share/mocapd/can/mocapd.dbc",
        "/usr/share/doc/mocapd/service.md",
        "/usr/share/doc/mocapd/examples/in-car-can.toml",
    ] {
        assert!(at(p).is_file(), "{p} installed");
    }
    assert_eq!(
        std::fs::read(at("/lib/systemd/system/mocapd.service")).unwrap(),
        std::fs::read(Path::new(ROOT).join("systemd/mocapd.service")).unwrap(),
        "the unit tests/service.rs verifies"
    );
    let passwd = std::fs::read_to_string(at("/etc/passwd")).unwrap();
    assert!(
        passwd.contains("mocapd:x:"),
        "postinst made the user: {passwd}"
    );

    // The installed binary, config, library and models work together.
    let bin = at("/usr/bin/mocapd");
    let v = ok(
        Command::new(&bin).arg("--version").output().unwrap(),
        "--version",
    );
    assert_eq!(v.trim(), format!("mocapd {version}"));
    let cfg = at("/etc/mocapd/mocapd.toml");
    ok(
        Command::new(&bin)
            .arg("check-config")
            .arg(&cfg)
            .output()
            .unwrap(),
        "check-config of the installed config",
    );
    let text = std::fs::read_to_string(&cfg).unwrap();
    assert!(text.contains("\"/usr/lib/mocapd/models/movenet_multipose_fp32.onnx\""));
    let local = d.join("installed.toml");
    let lib = at("/usr/lib/mocapd");
    std::fs::write(
        &local,
        text.replace("/usr/lib/mocapd", &lib.display().to_string()),
    )
    .unwrap();
    let clip = std::fs::read(Path::new(ROOT).join("target/clips/carphone_pristine.y4m"))
        .expect("the clip (run scripts/setup.sh)");
    let header = clip.iter().position(|&b| b == b'\n').unwrap() + 1;
    let three = d.join("three.y4m");
    std::fs::write(&three, &clip[..header + 3 * (6 + 176 * 144 * 3 / 2)]).unwrap();
    let det = ok(
        Command::new(&bin)
            .args(["detect", "--config"])
            .arg(&local)
            .arg("--source")
            .arg(format!("y4m:{}", three.display()))
            .args(["--out", "-"])
            .env_remove("ORT_DYLIB_PATH")
            .output()
            .unwrap(),
        "detect with the packaged library and models",
    );
    let frames: Vec<serde_json::Value> = det
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(frames.len(), 3, "{det}");
    assert!(
        frames
            .iter()
            .all(|f| f["persons"].as_array().is_some_and(|p| !p.is_empty())),
        "the man in the car is detected: {det}"
    );

    // Remove keeps the edited config (a conffile); purge takes it.
    dpkg(&root, &["-r", "mocapd"]);
    assert!(!at("/usr/bin/mocapd").exists() && cfg.is_file());
    dpkg(&root, &["--purge", "mocapd"]);
    assert!(!cfg.exists(), "purged");
    let _ = std::fs::remove_dir_all(&d);
}
