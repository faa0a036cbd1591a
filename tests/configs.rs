//! Every example under `configs/` passes `mocapd check-config`: one per use
//! case (in-car CAN, kiosk MQTT, smart space with Home Assistant, UART to a
//! microcontroller), the bundled demo and the engine examples. Files an
//! installer provides under /etc/mocapd (a CA, a password) are made in a
//! scratch folder first, as an installer would.

use std::path::Path;

mod common;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

#[test]
fn every_example_config_passes_check_config() {
    let etc = std::env::temp_dir().join(format!("mocapd-configs-{}", std::process::id()));
    std::fs::create_dir_all(&etc).unwrap();
    std::fs::write(etc.join("ca.pem"), "installer's CA\n").unwrap();
    std::fs::write(etc.join("mqtt.pass"), "secret\n").unwrap();
    let mut names: Vec<String> = std::fs::read_dir(Path::new(ROOT).join("configs"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    for uses in [
        "demo.toml",
        "in-car-can.toml",
        "kiosk-mqtt.toml",
        "smart-space-ha.toml",
        "uart-mcu.toml",
    ] {
        assert!(
            names.iter().any(|n| n == uses),
            "configs/{uses} in {names:?}"
        );
    }
    for name in &names {
        let text = std::fs::read_to_string(Path::new(ROOT).join("configs").join(name)).unwrap();
        let local = etc.join(name);
        std::fs::write(
            &local,
            text.replace("/etc/mocapd", &etc.display().to_string()),
        )
        .unwrap();
        let o = common::run_mocapd(
            &["check-config", &local.display().to_string()],
            b"",
            Some(Path::new(ROOT)),
        );
        let (out, err) = (
            String::from_utf8_lossy(&o.stdout),
            String::from_utf8_lossy(&o.stderr),
        );
        assert!(o.status.success(), "configs/{name}: {err}");
        assert!(out.contains(": ok ("), "configs/{name}: {out}");
        if text.contains("[sinks.can]") {
            assert!(out.contains("sinks.can: worst case"), "{out}");
        }
        if text.contains("[sinks.uart]") {
            assert!(out.contains("sinks.uart: worst case"), "{out}");
        }
    }
}
