//! Bus-load arithmetic (docs/can.md, "Bus load"): how long each frame
//! holds the bus with worst-case bit stuffing, what one cycle costs, and
//! the two run-time limits: `max_hz` and the `bus_budget` token bucket.
//!
//! Design: both limits run on the frames' stream time `t`, not the wall
//! clock, so what is sent is a function of the stream (a `pace = "fast"`
//! replay sends the same cycles as a live run); with a camera `t` follows
//! the wall clock.

/// Classic CAN, 11-bit id, `n` data bytes: 47 + 8n bits of frame (SOF to
/// IFS) plus the worst case of floor((34 + 8n - 1) / 4) stuff bits.
pub fn classic_bits(n: u32) -> u32 {
    47 + 8 * n + (34 + 8 * n - 1) / 4
}

/// CAN FD, 11-bit id, bit-rate switch on, `n` data bytes: the bits at the
/// nominal (arbitration) rate and at the data rate, worst-case stuffed.
///
/// Nominal: SOF, id 11, RRS, IDE, FDF, res, BRS (17 bits), their worst
/// case floor((17 - 1) / 4) = 4 stuff bits, and CRC delimiter, ACK, ACK
/// delimiter, EOF 7, IFS 3 (13 bits): 34 bits. Data: ESI, DLC 4 and 8n data
/// bits, their worst case floor((5 + 8n - 1) / 4) stuff bits, the stuff
/// count (4), the CRC (17 bits up to 16 bytes, 21 above) and its fixed
/// stuff bits (6, or 7 with CRC-21).
pub fn fd_bits(n: u32) -> (u32, u32) {
    let (crc, fixed) = if n <= 16 { (17, 6) } else { (21, 7) };
    let dynamic = 5 + 8 * n;
    (34, dynamic + (dynamic - 1) / 4 + 4 + crc + fixed)
}

/// The bus as the arithmetic sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bus {
    pub fd: bool,
    /// Nominal (arbitration) bit rate, bit/s.
    pub bitrate: u32,
    /// FD data-phase bit rate, bit/s (ignored for classic).
    pub data_bitrate: u32,
}

/// What one cycle costs on the bus.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Cost {
    pub frames: u32,
    /// Bits at the nominal rate (all bits, for classic CAN).
    pub nominal_bits: u32,
    /// Bits at the FD data rate.
    pub data_bits: u32,
    /// Seconds the bus is busy.
    pub seconds: f64,
}

impl Bus {
    /// The cost of frames of these data lengths.
    pub fn cost(&self, lens: impl IntoIterator<Item = u8>) -> Cost {
        let mut c = Cost::default();
        for n in lens {
            let (nom, data) = if self.fd {
                fd_bits(u32::from(n))
            } else {
                (classic_bits(u32::from(n)), 0)
            };
            c.frames += 1;
            c.nominal_bits += nom;
            c.data_bits += data;
        }
        c.seconds = f64::from(c.nominal_bits) / f64::from(self.bitrate.max(1));
        if self.fd {
            c.seconds += f64::from(c.data_bits) / f64::from(self.data_bitrate.max(1));
        }
        c
    }
}

/// The window over which the run-time budget is enforced, seconds.
pub const BUDGET_WINDOW_S: f64 = 1.0;
/// Slack for frame times that are a period apart up to rounding.
const EPS_S: f64 = 1e-6;

/// At most one cycle per `1 / max_hz` seconds of stream time.
#[derive(Debug, Clone)]
pub struct RateGate {
    period: f64,
    next: Option<f64>,
}

impl RateGate {
    pub fn new(max_hz: f64) -> RateGate {
        RateGate {
            period: 1.0 / max_hz,
            next: None,
        }
    }

    /// Whether a cycle at stream time `t` may go out (and if so, counts it).
    pub fn allow(&mut self, t: f64) -> bool {
        if self.next.is_some_and(|n| t + EPS_S < n) {
            return false;
        }
        self.next = Some(match self.next {
            // On schedule: keep the grid, so 30 fps at 10 Hz is every 3rd frame.
            Some(n) if t - n < self.period => n + self.period,
            _ => t + self.period,
        });
        true
    }
}

/// A token bucket of bus time: `fraction` of each second of stream time
/// accrues, up to `fraction * BUDGET_WINDOW_S`; a cycle costing more than
/// what is left is dropped.
#[derive(Debug, Clone)]
pub struct Budget {
    fraction: f64,
    credit: f64,
    last_t: Option<f64>,
}

impl Budget {
    pub fn new(fraction: f64) -> Budget {
        Budget {
            fraction,
            credit: fraction * BUDGET_WINDOW_S,
            last_t: None,
        }
    }

    /// Takes `seconds` of bus time at stream time `t` if there is enough.
    pub fn take(&mut self, t: f64, seconds: f64) -> bool {
        let cap = self.fraction * BUDGET_WINDOW_S;
        if let Some(last) = self.last_t {
            self.credit = (self.credit + self.fraction * (t - last).max(0.0)).min(cap);
        }
        self.last_t = Some(t);
        if seconds <= self.credit + 1e-12 {
            self.credit -= seconds;
            true
        } else {
            false
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sink::can::frames::cycle_lengths;

    #[test]
    fn classic_frame_bits_worst_case() {
        // 47 + 64 + floor(97 / 4) = 135; empty frame 47 + 8 = 55.
        assert_eq!(classic_bits(8), 135);
        assert_eq!(classic_bits(0), 55);
    }

    #[test]
    fn fd_frame_bits_worst_case() {
        // 8 bytes: 69 + 17 + 4 + 17 + 6 = 113; 64 bytes: 517 + 129 + 4 + 21 + 7 = 678.
        assert_eq!(fd_bits(8), (34, 113));
        assert_eq!(fd_bits(64), (34, 678));
    }

    /// The worked example of docs/can.md.
    #[test]
    fn worked_example_defaults() {
        let classic = Bus {
            fd: false,
            bitrate: 500_000,
            data_bitrate: 2_000_000,
        };
        let c = classic.cost(cycle_lengths(false, true, 8));
        assert_eq!((c.frames, c.nominal_bits), (145, 19_575));
        assert!((c.seconds - 0.03915).abs() < 1e-9);
        // At max_hz 5: 19.6 % of the bus, within the 0.3 budget; at 10: 39 %.
        assert!((5.0 * c.seconds - 0.19575).abs() < 1e-9);
        let one = classic.cost(cycle_lengths(false, true, 1));
        let six = classic.cost(cycle_lengths(false, true, 6));
        assert_eq!((one.frames, one.nominal_bits), (19, 2565));
        assert_eq!((six.frames, six.nominal_bits), (109, 14_715));

        let fd = Bus {
            fd: true,
            ..classic
        };
        let c = fd.cost(cycle_lengths(true, true, 8));
        // 9 frames of 8 bytes + 16 of 64: 25 * 34 nominal, 9 * 113 + 16 * 678 data.
        assert_eq!((c.frames, c.nominal_bits, c.data_bits), (25, 850, 11_865));
        assert!((c.seconds - (850.0 / 500e3 + 11_865.0 / 2e6)).abs() < 1e-12);
        let six = fd.cost(cycle_lengths(true, true, 6));
        assert_eq!(
            (six.frames, six.nominal_bits, six.data_bits),
            (19, 646, 8927)
        );
    }

    #[test]
    fn gate_keeps_every_third_frame_at_30_fps() {
        let mut g = RateGate::new(10.0);
        let sent: Vec<usize> = (0..12).filter(|&i| g.allow(i as f64 / 30.0)).collect();
        assert_eq!(sent, [0, 3, 6, 9]);
        // After a gap the grid restarts at the new frame.
        assert!(g.allow(5.0) && !g.allow(5.05) && g.allow(5.1));
    }

    #[test]
    fn budget_drops_what_does_not_fit() {
        // 10 % of the bus: 0.1 s of credit, 10 ms more per 100 ms of stream
        // time; cycles of 38 ms every 100 ms need 38 % and drain it.
        let mut b = Budget::new(0.1);
        let sent: Vec<bool> = (0..8).map(|i| b.take(i as f64 * 0.1, 0.038)).collect();
        assert_eq!(sent, [true, true, true, false, false, false, true, false]);
        // 5 ms cycles (5 %) always fit.
        let mut b = Budget::new(0.1);
        assert!((0..100).all(|i| b.take(i as f64 * 0.1, 0.005)));
    }
}
