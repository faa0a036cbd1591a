//! The MQTT topic tree of one device (`<prefix>/<device_id>/...`) and the
//! Home Assistant discovery configs: the person count as a sensor and
//! "occupied" as a binary sensor, grouped as one device, both available
//! or unavailable with the `status` topic. Pure strings, no I/O.

use serde_json::json;

pub const ONLINE: &str = "online";
pub const OFFLINE: &str = "offline";

#[derive(Debug, Clone)]
pub struct Topics {
    pub status: String,
    pub count: String,
    pub poses: String,
    pub events: String,
    pub stats: String,
    /// Home Assistant's own birth/will topic, when discovery is on.
    pub ha_status: Option<String>,
    /// (topic, retained JSON payload) of each discovery config.
    pub discovery: Vec<(String, String)>,
}

/// A Home Assistant object id: letters, digits, `_` and `-` only.
fn object_id(s: &str) -> String {
    s.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

impl Topics {
    pub fn new(prefix: &str, device_id: &str, ha_prefix: Option<&str>) -> Topics {
        let base = format!("{prefix}/{device_id}");
        let t = |leaf: &str| format!("{base}/{leaf}");
        let mut topics = Topics {
            status: t("status"),
            count: t("count"),
            poses: t("poses"),
            events: t("events"),
            stats: t("stats"),
            ha_status: None,
            discovery: Vec::new(),
        };
        if let Some(ha) = ha_prefix {
            topics.ha_status = Some(format!("{ha}/status"));
            topics.discovery = discovery(ha, prefix, device_id, &topics);
        }
        topics
    }
}

fn discovery(ha: &str, prefix: &str, device_id: &str, t: &Topics) -> Vec<(String, String)> {
    let node = object_id(&format!("{prefix}_{device_id}"));
    let device = json!({
        "identifiers": [node],
        "name": format!("mocapd {device_id}"),
        "manufacturer": "mocapd",
        "model": "mocapd motion capture",
        "sw_version": env!("CARGO_PKG_VERSION"),
    });
    let common = |name: &str, key: &str| {
        json!({
            "name": name,
            "unique_id": format!("{node}_{key}"),
            "object_id": format!("{node}_{key}"),
            "state_topic": t.count,
            "availability_topic": t.status,
            "payload_available": ONLINE,
            "payload_not_available": OFFLINE,
            "device": device,
        })
    };
    let mut count = common("Person count", "count");
    count["unit_of_measurement"] = json!("persons");
    count["state_class"] = json!("measurement");
    count["icon"] = json!("mdi:account-group");
    let mut occupied = common("Occupied", "occupied");
    occupied["device_class"] = json!("occupancy");
    occupied["value_template"] = json!("{{ 'ON' if (value | int(0)) > 0 else 'OFF' }}");
    vec![
        (
            format!("{ha}/sensor/{node}/count/config"),
            count.to_string(),
        ),
        (
            format!("{ha}/binary_sensor/{node}/occupied/config"),
            occupied.to_string(),
        ),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tree_and_discovery() {
        let t = Topics::new("mocapd", "kiosk.1", Some("homeassistant"));
        assert_eq!(t.status, "mocapd/kiosk.1/status");
        assert_eq!(t.poses, "mocapd/kiosk.1/poses");
        assert_eq!(t.ha_status.as_deref(), Some("homeassistant/status"));
        let topics: Vec<&str> = t.discovery.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(
            topics,
            [
                "homeassistant/sensor/mocapd_kiosk_1/count/config",
                "homeassistant/binary_sensor/mocapd_kiosk_1/occupied/config"
            ]
        );
        let c: serde_json::Value = serde_json::from_str(&t.discovery[0].1).unwrap();
        let o: serde_json::Value = serde_json::from_str(&t.discovery[1].1).unwrap();
        assert_eq!(c["state_topic"], "mocapd/kiosk.1/count");
        assert_eq!(o["availability_topic"], "mocapd/kiosk.1/status");
        assert_eq!(o["device_class"], "occupancy");
        assert_eq!(c["device"], o["device"], "one device groups both");
        assert_ne!(c["unique_id"], o["unique_id"]);
        assert!(Topics::new("m", "d", None).discovery.is_empty());
    }
}
