//! `[sinks.can]` (docs/can.md): where the frames go (`interface` or
//! `log`), their kind (`fd`, `base_id`, `joints`), the bus (`bitrate`,
//! `data_bitrate`) and the limits (`max_hz`, `bus_budget`), and their
//! validation, including the worst-case bus load at `tracking.max_persons`.

use crate::sink::can::busload::{Bus, Cost};
use crate::sink::can::frames::{cycle_lengths, HIGHEST_OFFSET, MAX_STD_ID, SLOTS};
use serde::Deserialize;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CanSinkConfig {
    /// A socketcan interface ("can0").
    pub interface: Option<String>,
    /// A file written in candump -L format instead of a bus.
    pub log: Option<String>,
    /// CAN FD frames (can/mocapd_fd.dbc) instead of classic (can/mocapd.dbc).
    pub fd: bool,
    /// The first arbitration id; frames use base_id + 0x000..=0x02F.
    pub base_id: u32,
    /// Nominal bit rate of the bus, bit/s (for the load arithmetic).
    pub bitrate: u32,
    /// FD data-phase bit rate, bit/s.
    pub data_bitrate: u32,
    /// Cycles per second of stream time at most.
    pub max_hz: f64,
    /// Fraction of the bus the sink may use.
    pub bus_budget: f64,
    /// Send the 17 joints of each person, or only Status and the roots.
    pub joints: bool,
}

impl Default for CanSinkConfig {
    fn default() -> Self {
        CanSinkConfig {
            interface: None,
            log: None,
            fd: false,
            base_id: 0x300,
            bitrate: 500_000,
            data_bitrate: 2_000_000,
            max_hz: 5.0,
            bus_budget: 0.3,
            joints: true,
        }
    }
}

impl CanSinkConfig {
    pub fn bus(&self) -> Bus {
        Bus {
            fd: self.fd,
            bitrate: self.bitrate,
            data_bitrate: self.data_bitrate,
        }
    }

    /// The interface name written in the log ("mocapd" without one).
    pub fn log_channel(&self) -> &str {
        self.interface.as_deref().unwrap_or("mocapd")
    }

    /// Appends the section's problems; `max_persons` is `tracking.max_persons`.
    pub fn validate_into(&self, p: &mut Vec<String>, max_persons: usize) {
        match (&self.interface, &self.log) {
            (Some(_), Some(_)) => p.push(
                "sinks.can: give sinks.can.interface (a socketcan bus) or sinks.can.log (a candump file), not both".into(),
            ),
            (None, None) => p.push(
                "sinks.can: needs sinks.can.interface = \"can0\" (socketcan) or sinks.can.log = \"FILE\" (candump -L)".into(),
            ),
            _ => {}
        }
        if let Some(i) = &self.interface {
            let ok = !i.is_empty()
                && i.len() < 16
                && i.bytes()
                    .all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b));
            if !ok {
                p.push(format!(
                    "sinks.can.interface = {i:?} is not an interface name (e.g. \"can0\", at most 15 characters)"
                ));
            }
        }
        if self.log.as_deref() == Some("") {
            p.push("sinks.can.log must name a file".into());
        }
        let top = self.base_id.saturating_add(u32::from(HIGHEST_OFFSET));
        if top > MAX_STD_ID {
            p.push(format!(
                "sinks.can.base_id = {:#X}: the frames use base_id + 0x000..=0x{HIGHEST_OFFSET:03X}, up to {top:#X}, beyond the 11-bit id 0x7FF (use base_id <= {:#X})",
                self.base_id,
                MAX_STD_ID - u32::from(HIGHEST_OFFSET)
            ));
        }
        if max_persons > SLOTS {
            p.push(format!(
                "tracking.max_persons = {max_persons}: [sinks.can] carries at most {SLOTS} persons (the DBC's slots)"
            ));
        }
        let rates_ok = (10_000..=1_000_000).contains(&self.bitrate);
        if !rates_ok {
            p.push(format!(
                "sinks.can.bitrate = {} must be in 10000..=1000000 bit/s",
                self.bitrate
            ));
        }
        let data_ok = !self.fd || (self.bitrate..=8_000_000).contains(&self.data_bitrate);
        if !data_ok {
            p.push(format!(
                "sinks.can.data_bitrate = {} must be in sinks.can.bitrate..=8000000 bit/s",
                self.data_bitrate
            ));
        }
        let hz_ok = self.max_hz.is_finite() && self.max_hz > 0.0 && self.max_hz <= 1000.0;
        if !hz_ok {
            p.push(format!(
                "sinks.can.max_hz = {} must be in (0, 1000]",
                self.max_hz
            ));
        }
        let budget_ok =
            self.bus_budget.is_finite() && self.bus_budget > 0.0 && self.bus_budget <= 1.0;
        if !budget_ok {
            p.push(format!(
                "sinks.can.bus_budget = {} must be in (0, 1]",
                self.bus_budget
            ));
        }
        if rates_ok && data_ok && hz_ok && budget_ok {
            self.check_load(p, max_persons);
        }
    }

    /// One line for check-config: the worst-case load against the budget.
    pub fn summary(&self, max_persons: usize) -> String {
        let (persons, c) = self.worst_cycle(max_persons);
        format!(
            "sinks.can: worst case {:.1}% of the bus (budget {:.0}%): {} {} frames a cycle at {persons} persons, {} Hz, {} bit/s{}",
            100.0 * self.max_hz * c.seconds,
            100.0 * self.bus_budget,
            c.frames,
            if self.fd { "FD" } else { "classic" },
            self.max_hz,
            self.bitrate,
            if self.fd {
                format!(" ({} bit/s data phase)", self.data_bitrate)
            } else {
                String::new()
            }
        )
    }

    /// The persons a cycle can carry at `max_persons`, and that cycle's cost.
    fn worst_cycle(&self, max_persons: usize) -> (usize, Cost) {
        let persons = max_persons.min(SLOTS);
        let cost = (self.bus()).cost(cycle_lengths(self.fd, self.joints, persons));
        (persons, cost)
    }

    /// The worst case: every cycle at `max_persons` persons, at `max_hz`.
    fn check_load(&self, p: &mut Vec<String>, max_persons: usize) {
        let (persons, c) = self.worst_cycle(max_persons);
        let load = self.max_hz * c.seconds;
        if load > self.bus_budget {
            let bits = if self.fd {
                format!(
                    "{} bits at sinks.can.bitrate = {} + {} at sinks.can.data_bitrate = {}",
                    c.nominal_bits, self.bitrate, c.data_bits, self.data_bitrate
                )
            } else {
                format!(
                    "{} bits at sinks.can.bitrate = {}",
                    c.nominal_bits, self.bitrate
                )
            };
            p.push(format!(
                "sinks.can: worst-case bus load {:.1}% exceeds sinks.can.bus_budget = {} \
                 ({} frames per cycle at tracking.max_persons = {persons}, {bits}, \
                 {:.2} ms x sinks.can.max_hz = {}); lower max_hz to at most {:.2}, \
                 set joints = false, fd = true, or lower tracking.max_persons",
                100.0 * load,
                self.bus_budget,
                c.frames,
                1e3 * c.seconds,
                self.max_hz,
                self.bus_budget / c.seconds
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cfg(text: &str) -> CanSinkConfig {
        toml::from_str(text).unwrap()
    }

    fn problems(text: &str, persons: usize) -> Vec<String> {
        let mut p = Vec::new();
        cfg(text).validate_into(&mut p, persons);
        p
    }

    #[test]
    fn defaults_fit_the_default_tracker() {
        assert_eq!(problems("log = \"x.log\"", 8), Vec::<String>::new());
        assert_eq!(
            problems("interface = \"can0\"\nfd = true", 8),
            Vec::<String>::new()
        );
        let c = cfg("log = \"x\"");
        assert_eq!(
            (c.base_id, c.max_hz, c.bus_budget, c.joints),
            (0x300, 5.0, 0.3, true)
        );
        assert_eq!(c.log_channel(), "mocapd");
    }

    #[test]
    fn interface_or_log_exactly_one() {
        let p = problems("interface = \"can0\"\nlog = \"x\"", 8);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].contains("not both"), "{p:?}");
        let p = problems("fd = false", 8);
        assert!(
            p.len() == 1 && p[0].contains("sinks.can.interface") && p[0].contains("sinks.can.log"),
            "{p:?}"
        );
        let p = problems("interface = \"can 0; rm\"", 8);
        assert!(p[0].starts_with("sinks.can.interface ="), "{p:?}");
    }

    #[test]
    fn id_overflow_names_base_id() {
        assert!(problems("log = \"x\"\nbase_id = 0x7D0", 8).is_empty());
        let p = problems("log = \"x\"\nbase_id = 0x7D1", 8);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            p[0].starts_with("sinks.can.base_id = 0x7D1") && p[0].contains("0x800"),
            "{p:?}"
        );
    }

    #[test]
    fn budget_exceeded_names_the_keys() {
        // 145 frames x 135 bits / 500 kbit/s = 39.15 ms; at 10 Hz 39.2 % > 30 %.
        let p = problems("log = \"x\"\nmax_hz = 10", 8);
        assert_eq!(p.len(), 1, "{p:?}");
        let m = &p[0];
        for want in [
            "bus load 39.",
            "sinks.can.bus_budget = 0.3",
            "145 frames",
            "tracking.max_persons = 8",
            "19575 bits",
            "sinks.can.max_hz = 10",
            "at most 7.66",
        ] {
            assert!(m.contains(want), "{want:?} in {m}");
        }
        // Roots only, or six persons, fit at 10 Hz.
        assert!(problems("log = \"x\"\nmax_hz = 10\njoints = false", 8).is_empty());
        assert!(problems("log = \"x\"\nmax_hz = 10", 6).is_empty());
        let p = problems("log = \"x\"\njoints = false", 17);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(p[0].starts_with("tracking.max_persons = 17"), "{p:?}");
    }

    #[test]
    fn ranges() {
        let p = problems("log = \"x\"\nmax_hz = 0\nbus_budget = 2\nbitrate = 5", 8);
        assert_eq!(p.len(), 3, "{p:?}");
        let p = problems("log = \"x\"\nfd = true\ndata_bitrate = 100000", 8);
        assert!(p[0].starts_with("sinks.can.data_bitrate"), "{p:?}");
    }
}
