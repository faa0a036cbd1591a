//! `[sinks.mqtt]`: the broker, the topic tree's prefix and device id, the
//! poses rate, credentials, TLS files and Home Assistant discovery; the
//! broker URL parser; validation into the shared problem list.

use super::range_f;
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MqttSinkConfig {
    /// `mqtt://host[:port]` (1883) or `mqtts://host[:port]` (TLS, 8883).
    pub url: String,
    #[serde(default = "default_prefix")]
    pub prefix: String,
    /// Default: the host name.
    pub device_id: Option<String>,
    /// The poses topic gets at most this many messages a second; 0 = none.
    #[serde(default = "default_poses_hz")]
    pub poses_max_hz: f64,
    pub username: Option<String>,
    /// A file holding the password (one line); the password is never logged.
    pub password_file: Option<String>,
    /// PEM files for `mqtts://`: the CA that signed the broker's certificate
    /// (default: the system's bundle), and the client certificate and key.
    pub ca_file: Option<String>,
    pub cert_file: Option<String>,
    pub key_file: Option<String>,
    /// Home Assistant MQTT discovery: the count sensor and the occupancy
    /// binary sensor, grouped as one device.
    #[serde(default)]
    pub ha_discovery: bool,
    #[serde(default = "default_ha_prefix")]
    pub ha_prefix: String,
    /// MQTT keep-alive, seconds: how fast the broker notices a dead mocapd
    /// that could not close its socket and publishes the Last Will.
    #[serde(default = "default_keep_alive")]
    pub keep_alive_s: f64,
    /// Entered/left events kept while the broker is away; beyond it the
    /// oldest are dropped and counted.
    #[serde(default = "default_events_queue")]
    pub events_queue: usize,
    /// A new person count is published once it has held this long (frame
    /// time), so one missed detection does not flicker the count.
    #[serde(default = "default_count_hold")]
    pub count_hold_s: f64,
}

fn default_prefix() -> String {
    "mocapd".into()
}
fn default_poses_hz() -> f64 {
    10.0
}
fn default_ha_prefix() -> String {
    "homeassistant".into()
}
fn default_keep_alive() -> f64 {
    5.0
}
fn default_events_queue() -> usize {
    256
}
fn default_count_hold() -> f64 {
    0.5
}

/// A parsed broker address.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BrokerUrl {
    pub tls: bool,
    pub host: String,
    pub port: u16,
}

impl BrokerUrl {
    pub fn parse(url: &str) -> Result<BrokerUrl, String> {
        let (tls, rest) = if let Some(r) = url.strip_prefix("mqtts://") {
            (true, r)
        } else if let Some(r) = url.strip_prefix("mqtt://") {
            (false, r)
        } else {
            return Err("must start with mqtt:// or mqtts://".into());
        };
        let rest = rest.strip_suffix('/').unwrap_or(rest);
        if rest.contains(['/', '?', '#', '@']) {
            return Err("must be mqtt[s]://host[:port] with no path, query or user part (use username and password_file)".into());
        }
        let (host, port) = if let Some(r) = rest.strip_prefix('[') {
            // [v6]:port
            let (h, after) = r.split_once(']').ok_or("has an unclosed [")?;
            (h, after.strip_prefix(':'))
        } else {
            match rest.rsplit_once(':') {
                Some((h, p)) => (h, Some(p)),
                None => (rest, None),
            }
        };
        if host.is_empty() {
            return Err("names no host".into());
        }
        let port = match port {
            None => {
                if tls {
                    8883
                } else {
                    1883
                }
            }
            Some(p) => match p.parse::<u16>() {
                Ok(p) if p > 0 => p,
                _ => return Err(format!("port {p:?} is not in 1..=65535")),
            },
        };
        Ok(BrokerUrl {
            tls,
            host: host.to_string(),
            port,
        })
    }
}

impl std::fmt::Display for BrokerUrl {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let scheme = if self.tls { "mqtts" } else { "mqtt" };
        if self.host.contains(':') {
            write!(f, "{scheme}://[{}]:{}", self.host, self.port)
        } else {
            write!(f, "{scheme}://{}:{}", self.host, self.port)
        }
    }
}

/// The host name, for the default device id.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|s| s.trim().to_string())
        .ok()
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "mocapd".into())
}

/// A topic level: not empty, no wildcard, no separator.
fn topic_level_problem(v: &str) -> Option<&'static str> {
    if v.is_empty() {
        Some("must not be empty")
    } else if v.contains(['+', '#']) {
        Some("must not contain the MQTT wildcards + or #")
    } else if v.contains('\0') {
        Some("must not contain NUL")
    } else {
        None
    }
}

impl MqttSinkConfig {
    /// The device id in use: configured, else the host name.
    pub fn device(&self) -> String {
        self.device_id.clone().unwrap_or_else(host_name)
    }

    pub(super) fn validate_into(&self, p: &mut Vec<String>) {
        let url = BrokerUrl::parse(&self.url);
        if let Err(e) = &url {
            p.push(format!("sinks.mqtt.url = {:?} {e}", self.url));
        }
        if let Some(why) = topic_level_problem(&self.prefix) {
            p.push(format!("sinks.mqtt.prefix = {:?} {why}", self.prefix));
        }
        if let Some(d) = &self.device_id {
            match topic_level_problem(d) {
                Some(why) => p.push(format!("sinks.mqtt.device_id = {d:?} {why}")),
                None if d.contains('/') => p.push(format!(
                    "sinks.mqtt.device_id = {d:?} must be one topic level (no /)"
                )),
                None => {}
            }
        }
        if let Some(why) = topic_level_problem(&self.ha_prefix) {
            p.push(format!("sinks.mqtt.ha_prefix = {:?} {why}", self.ha_prefix));
        }
        range_f(p, "sinks.mqtt.poses_max_hz", self.poses_max_hz, 0.0, 1000.0);
        range_f(p, "sinks.mqtt.keep_alive_s", self.keep_alive_s, 1.0, 3600.0);
        range_f(p, "sinks.mqtt.count_hold_s", self.count_hold_s, 0.0, 60.0);
        if !(1..=65_536).contains(&self.events_queue) {
            p.push(format!(
                "sinks.mqtt.events_queue = {} must be in 1..=65536",
                self.events_queue
            ));
        }
        if self.password_file.is_some() && self.username.is_none() {
            p.push("sinks.mqtt.password_file is set but sinks.mqtt.username is not".into());
        }
        if self.cert_file.is_some() != self.key_file.is_some() {
            p.push(
                "sinks.mqtt.cert_file and sinks.mqtt.key_file go together (the client certificate and its key)"
                    .into(),
            );
        }
        let tls_files = [
            ("ca_file", &self.ca_file),
            ("cert_file", &self.cert_file),
            ("key_file", &self.key_file),
        ];
        if matches!(url, Ok(BrokerUrl { tls: false, .. })) {
            for (k, v) in tls_files {
                if v.is_some() {
                    p.push(format!(
                        "sinks.mqtt.{k} is set but sinks.mqtt.url = {:?} is not mqtts://",
                        self.url
                    ));
                }
            }
        }
        for (k, v) in tls_files
            .into_iter()
            .chain([("password_file", &self.password_file)])
        {
            if let Some(path) = v {
                if let Err(e) = std::fs::metadata(path) {
                    p.push(format!("sinks.mqtt.{k} = {path:?} cannot be read: {e}"));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn broker_urls() {
        let u = BrokerUrl::parse("mqtt://127.0.0.1:1884").unwrap();
        assert_eq!((u.tls, u.host.as_str(), u.port), (false, "127.0.0.1", 1884));
        assert_eq!(BrokerUrl::parse("mqtts://broker.lan").unwrap().port, 8883);
        assert_eq!(BrokerUrl::parse("mqtt://broker.lan/").unwrap().port, 1883);
        let v6 = BrokerUrl::parse("mqtt://[::1]:1900").unwrap();
        assert_eq!((v6.host.as_str(), v6.port), ("::1", 1900));
        assert_eq!(v6.to_string(), "mqtt://[::1]:1900");
        for bad in [
            "tcp://x:1",
            "mqtt://",
            "mqtt://x:0",
            "mqtt://x:99999",
            "mqtt://u:p@x",
            "mqtt://x/topic",
            "mqtt://[::1",
        ] {
            assert!(BrokerUrl::parse(bad).is_err(), "{bad} accepted");
        }
    }

    fn cfg(extra: &str) -> MqttSinkConfig {
        toml::from_str(&format!("url = \"mqtt://127.0.0.1\"\n{extra}")).unwrap()
    }

    #[test]
    fn defaults_and_problems() {
        let c = cfg("");
        assert_eq!((c.prefix.as_str(), c.poses_max_hz), ("mocapd", 10.0));
        assert!(!c.ha_discovery);
        let mut p = Vec::new();
        c.validate_into(&mut p);
        assert!(p.is_empty(), "{p:?}");

        let c = cfg(
            "device_id = \"a/b\"\nprefix = \"x/#\"\npassword_file = \"/nonexistent/pw\"\n\
             ca_file = \"/nonexistent/ca.pem\"\nposes_max_hz = -1.0",
        );
        let mut p = Vec::new();
        c.validate_into(&mut p);
        let all = p.join("\n");
        for want in [
            "sinks.mqtt.device_id = \"a/b\" must be one topic level",
            "sinks.mqtt.prefix = \"x/#\" must not contain the MQTT wildcards",
            "sinks.mqtt.password_file is set but sinks.mqtt.username is not",
            "sinks.mqtt.ca_file is set but sinks.mqtt.url = \"mqtt://127.0.0.1\" is not mqtts://",
            "sinks.mqtt.ca_file = \"/nonexistent/ca.pem\" cannot be read",
            "sinks.mqtt.password_file = \"/nonexistent/pw\" cannot be read",
            "sinks.mqtt.poses_max_hz = -1 must be in [0, 1000]",
        ] {
            assert!(all.contains(want), "missing {want:?} in\n{all}");
        }
    }
}
