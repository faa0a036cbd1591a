//! The UART sink's binary framing (docs/uart.md "Binary mode"), I/O-free:
//! a fixed little-endian packet (16-byte header, payload, CRC-16) per
//! message, COBS-encoded and ended by a 0x00 delimiter. Three messages:
//! poses (count, then per person id, root and the 17 COCO points in
//! millimetres), events (entered/left) and status (online, heartbeat,
//! offline).
//!
//! Design: the encoder owns two buffers sized once for `max_persons`
//! (the packet and its COBS form) and returns a slice into the second, so
//! encoding a frame allocates nothing. Every layout is fixed; the only
//! variable part is the person (or event) count, so a microcontroller can
//! parse a packet with offsets alone.

use crate::formats::{PoseFrame, PosePerson};
use crate::sink::TimedEvent;
use crc::{Crc, CRC_16_IBM_3740};

/// `M`, `C`: the first two bytes of every packet.
pub const MAGIC: [u8; 2] = [0x4D, 0x43];
pub const VERSION: u8 = 1;
pub const HEADER_LEN: usize = 16;
pub const CRC_LEN: usize = 2;
/// Bytes of one person in a poses payload.
pub const PERSON_LEN: usize = 130;
/// Bytes of one event in an events payload.
pub const EVENT_LEN: usize = 8;
pub const STATUS_LEN: usize = 16;
/// A coordinate that was not finite (never written by the fitter).
pub const MM_INVALID: i16 = i16::MIN;

/// CRC-16/CCITT-FALSE (the catalogue's CRC-16/IBM-3740): poly 0x1021,
/// init 0xFFFF, no reflection, xorout 0; check("123456789") = 0x29B1.
pub const CRC16: Crc<u16> = Crc::<u16>::new(&CRC_16_IBM_3740);

/// The message type, byte 3 of the header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum MsgType {
    Poses = 1,
    Events = 2,
    Status = 3,
}

/// The state carried by a status message.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(u8)]
pub enum State {
    Offline = 0,
    Online = 1,
    Heartbeat = 2,
}

/// What a status message reports besides its state: the sink's own
/// counters since it started (wrapping at 2^32).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct StatusInfo {
    /// Persons in the last poses frame the sink was given.
    pub count: u8,
    pub sent: u32,
    pub rate_limited: u32,
    pub undelivered: u32,
}

/// Packet bytes (before COBS) of a poses message with `n` persons.
pub const fn poses_packet_len(n: usize) -> usize {
    HEADER_LEN + 2 + n * PERSON_LEN + CRC_LEN
}

/// Bytes on the wire (COBS + the 0x00 delimiter) of a packet of `len` bytes,
/// at most.
pub const fn wire_len(packet_len: usize) -> usize {
    cobs::max_encoding_length(packet_len) + 1
}

/// Largest wire size of a poses message with `n` persons.
pub const fn max_poses_wire_len(n: usize) -> usize {
    wire_len(poses_packet_len(n))
}

pub const STATUS_WIRE_MAX: usize = wire_len(HEADER_LEN + STATUS_LEN + CRC_LEN);

/// Metres to millimetres as a saturated i16 (+-32.767 m); non-finite is
/// `MM_INVALID`.
pub fn mm(v: f64) -> i16 {
    if !v.is_finite() {
        return MM_INVALID;
    }
    (v * 1000.0).round().clamp(-32767.0, 32767.0) as i16
}

/// A value in [0, 1] as a u8 (v = round(c * 255)).
fn unit8(c: f64) -> u8 {
    if c.is_finite() {
        (c.clamp(0.0, 1.0) * 255.0).round() as u8
    } else {
        0
    }
}

pub struct Encoder {
    packet: Vec<u8>,
    wire: Vec<u8>,
    max_persons: usize,
}

impl Encoder {
    /// Buffers for frames of up to `max_persons` (more are cut, see `poses`).
    pub fn new(max_persons: usize) -> Encoder {
        let max_persons = max_persons.min(255);
        let packet = poses_packet_len(max_persons).max(HEADER_LEN + 2 + 255 * EVENT_LEN + CRC_LEN);
        Encoder {
            packet: Vec::with_capacity(packet),
            wire: vec![0; wire_len(packet)],
            max_persons,
        }
    }

    /// A poses message: the wire bytes (COBS, then 0x00). Persons beyond
    /// `max_persons` are left out (the tracker never reports more).
    pub fn poses(&mut self, seq: u16, f: &PoseFrame) -> &[u8] {
        let n = f.persons.len().min(self.max_persons);
        self.header(MsgType::Poses, seq, f.frame, f.t);
        self.packet.extend_from_slice(&[n as u8, 0]);
        for p in &f.persons[..n] {
            self.person(p);
        }
        self.finish()
    }

    /// An events message for the entered/left events of one frame (at most
    /// 255; the header's frame and t are those of the frame).
    pub fn events(&mut self, seq: u16, frame: u64, t: f64, events: &[TimedEvent]) -> &[u8] {
        let n = events.len().min(255);
        self.header(MsgType::Events, seq, frame, t);
        self.packet.extend_from_slice(&[n as u8, 0]);
        for e in &events[..n] {
            let kind = if e.event == "entered" { 1 } else { 2 };
            self.packet.extend_from_slice(&[kind, 0, 0, 0]);
            self.packet.extend_from_slice(&e.id.to_le_bytes());
        }
        self.finish()
    }

    /// A status message; `frame` and `t` are those of the last poses frame
    /// the sink was given (0 before the first).
    pub fn status(&mut self, seq: u16, frame: u64, t: f64, st: State, info: &StatusInfo) -> &[u8] {
        self.header(MsgType::Status, seq, frame, t);
        self.packet.extend_from_slice(&[st as u8, info.count, 0, 0]);
        for v in [info.sent, info.rate_limited, info.undelivered] {
            self.packet.extend_from_slice(&v.to_le_bytes());
        }
        self.finish()
    }

    fn header(&mut self, ty: MsgType, seq: u16, frame: u64, t: f64) {
        self.packet.clear();
        self.packet.extend_from_slice(&MAGIC);
        self.packet.extend_from_slice(&[VERSION, ty as u8]);
        self.packet.extend_from_slice(&seq.to_le_bytes());
        // Payload length, patched in `finish`.
        self.packet.extend_from_slice(&[0, 0]);
        self.packet.extend_from_slice(&(frame as u32).to_le_bytes());
        let t_ms = if t.is_finite() && t > 0.0 {
            ((t * 1000.0).round() as u64) as u32
        } else {
            0
        };
        self.packet.extend_from_slice(&t_ms.to_le_bytes());
    }

    fn person(&mut self, p: &PosePerson) {
        self.packet.extend_from_slice(&p.id.to_le_bytes());
        for v in p.root.iter().chain(p.keypoints3d.iter().flatten()) {
            self.packet.extend_from_slice(&mm(*v).to_le_bytes());
        }
        for c in &p.keypoints_conf {
            self.packet.push(unit8(*c));
        }
        self.packet.push(unit8(p.score));
    }

    fn finish(&mut self) -> &[u8] {
        let payload = (self.packet.len() - HEADER_LEN) as u16;
        self.packet[6..8].copy_from_slice(&payload.to_le_bytes());
        let crc = CRC16.checksum(&self.packet);
        self.packet.extend_from_slice(&crc.to_le_bytes());
        let n = cobs::encode(&self.packet, &mut self.wire);
        self.wire[n] = 0;
        &self.wire[..=n]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn person(id: u32) -> PosePerson {
        let mut kp = [[0.0; 3]; 17];
        for (i, k) in kp.iter_mut().enumerate() {
            let i = i as f64;
            *k = [0.01 * i - 0.08, 0.1 * i - 0.5, 2.0 + 0.001 * i];
        }
        PosePerson {
            id,
            score: 0.5,
            height_m: 1.7,
            height_sd_m: 0.05,
            root: [0.0307, 0.6711, 0.5925],
            keypoints3d: kp,
            keypoints_conf: [1.0; 17],
            t_first_seen: 0.0,
        }
    }

    /// The worked example of docs/uart.md: one small person so the hex fits
    /// a page.
    fn example() -> PoseFrame {
        let mut p = person(7);
        p.root = [0.0307, -0.6711, 2.5925];
        for (i, k) in p.keypoints3d.iter_mut().enumerate() {
            *k = [0.001 * i as f64, -0.002, 1.5];
        }
        p.keypoints_conf = [0.0; 17];
        p.keypoints_conf[0] = 0.601;
        p.score = 0.564;
        PoseFrame {
            frame: 42,
            t: 1.4014,
            count: 1,
            persons: vec![p],
        }
    }

    fn hex(b: &[u8]) -> String {
        b.iter()
            .map(|x| format!("{x:02x}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    fn unwire(w: &[u8]) -> Vec<u8> {
        assert_eq!(w.last(), Some(&0), "ends with the delimiter");
        assert!(!w[..w.len() - 1].contains(&0), "no 0x00 inside a frame");
        cobs::decode_vec(&w[..w.len() - 1]).expect("valid COBS")
    }

    #[test]
    fn crc_check_value_is_ccitt_false() {
        assert_eq!(CRC16.checksum(b"123456789"), 0x29B1);
    }

    #[test]
    fn cobs_round_trips_zero_runs_and_long_blocks() {
        let mut e = Encoder::new(8);
        for n in [0usize, 1, 253, 254, 255, 508, 1000] {
            let data: Vec<u8> = (0..n).map(|i| (i % 7) as u8 * ((i % 3) as u8)).collect();
            let long: Vec<u8> = (0..n).map(|i| (i % 255) as u8 + 1).collect();
            for d in [data, long] {
                let enc = cobs::encode_vec(&d);
                assert!(!enc.contains(&0));
                assert!(enc.len() <= cobs::max_encoding_length(d.len()));
                assert_eq!(cobs::decode_vec(&enc).unwrap(), d, "n = {n}");
            }
        }
        let f = example();
        let packet = unwire(e.poses(9, &f));
        assert_eq!(packet.len(), poses_packet_len(1));
    }

    /// 16 bytes a line, as docs/uart.md shows them.
    fn hex_lines(b: &[u8]) -> String {
        b.chunks(16).map(hex).collect::<Vec<_>>().join("\n")
    }

    const EXAMPLE_PACKET: &str = "\
4d 43 01 01 03 00 84 00 2a 00 00 00 79 05 00 00
01 00 07 00 00 00 1f 00 61 fd 21 0a 00 00 fe ff
dc 05 01 00 fe ff dc 05 02 00 fe ff dc 05 03 00
fe ff dc 05 04 00 fe ff dc 05 05 00 fe ff dc 05
06 00 fe ff dc 05 07 00 fe ff dc 05 08 00 fe ff
dc 05 09 00 fe ff dc 05 0a 00 fe ff dc 05 0b 00
fe ff dc 05 0c 00 fe ff dc 05 0d 00 fe ff dc 05
0e 00 fe ff dc 05 0f 00 fe ff dc 05 10 00 fe ff
dc 05 99 00 00 00 00 00 00 00 00 00 00 00 00 00
00 00 00 90 04 53";

    const EXAMPLE_WIRE: &str = "\
06 4d 43 01 01 03 02 84 02 2a 01 01 03 79 05 01
02 01 02 07 01 01 02 1f 05 61 fd 21 0a 01 06 fe
ff dc 05 01 06 fe ff dc 05 02 06 fe ff dc 05 03
06 fe ff dc 05 04 06 fe ff dc 05 05 06 fe ff dc
05 06 06 fe ff dc 05 07 06 fe ff dc 05 08 06 fe
ff dc 05 09 06 fe ff dc 05 0a 06 fe ff dc 05 0b
06 fe ff dc 05 0c 06 fe ff dc 05 0d 06 fe ff dc
05 0e 06 fe ff dc 05 0f 06 fe ff dc 05 10 06 fe
ff dc 05 99 01 01 01 01 01 01 01 01 01 01 01 01
01 01 01 04 90 04 53 00";

    #[test]
    fn worked_example_bytes() {
        let mut e = Encoder::new(8);
        let w = e.poses(3, &example()).to_vec();
        let p = unwire(&w);
        // Header: magic, version, type, seq 3, payload 132, frame 42, t 1401 ms.
        assert_eq!(
            hex(&p[..16]),
            "4d 43 01 01 03 00 84 00 2a 00 00 00 79 05 00 00"
        );
        assert_eq!(
            CRC16.checksum(&p[..p.len() - 2]).to_le_bytes(),
            p[p.len() - 2..]
        );
        assert_eq!(hex_lines(&p), EXAMPLE_PACKET);
        assert_eq!(hex_lines(&w), EXAMPLE_WIRE);
        let doc = include_str!("../../../docs/uart.md");
        for (what, text) in [("packet", EXAMPLE_PACKET), ("wire bytes", EXAMPLE_WIRE)] {
            assert!(
                doc.contains(text),
                "docs/uart.md must show the example's {what}:\n{text}"
            );
        }
    }

    #[test]
    fn poses_fields_at_documented_offsets() {
        let mut e = Encoder::new(8);
        let mut f = example();
        f.persons.push(person(8));
        f.persons[1].root = [40.0, -40.0, f64::NAN];
        let p = unwire(e.poses(0xBEEF, &f));
        assert_eq!(u16::from_le_bytes([p[4], p[5]]), 0xBEEF);
        assert_eq!(usize::from(u16::from_le_bytes([p[6], p[7]])), p.len() - 18);
        assert_eq!(p[16], 2, "count");
        let second = &p[18 + PERSON_LEN..];
        assert_eq!(u32::from_le_bytes(second[..4].try_into().unwrap()), 8);
        let i16_at = |b: &[u8], o: usize| i16::from_le_bytes([b[o], b[o + 1]]);
        assert_eq!(
            [i16_at(second, 4), i16_at(second, 6), i16_at(second, 8)],
            [32767, -32767, MM_INVALID]
        );
        // Keypoint 16's z (2.016 m) and its confidence (1.0 -> 255), score.
        assert_eq!(i16_at(second, 10 + 16 * 6 + 4), 2016);
        assert_eq!(second[112 + 16], 255);
        assert_eq!(second[129], 128);
    }

    #[test]
    fn a_frame_at_max_persons_fits_the_documented_size() {
        for n in [1usize, 8, 32] {
            let mut e = Encoder::new(n);
            let f = PoseFrame {
                frame: u64::MAX,
                t: 1e9,
                count: n,
                persons: (0..n as u32).map(|i| person(u32::MAX - i)).collect(),
            };
            let w = e.poses(u16::MAX, &f);
            assert!(w.len() <= max_poses_wire_len(n), "{n}: {}", w.len());
            assert_eq!(unwire(w).len(), poses_packet_len(n));
        }
        assert_eq!(max_poses_wire_len(1), 152);
        assert_eq!(max_poses_wire_len(8), 1066);
        assert_eq!(max_poses_wire_len(32), 4198);
    }

    #[test]
    fn events_and_status_layouts() {
        let mut e = Encoder::new(2);
        let ev = [
            TimedEvent {
                event: "entered",
                id: 5,
                t: 2.0,
                frame: 60,
            },
            TimedEvent {
                event: "left",
                id: 0x01020304,
                t: 2.0,
                frame: 60,
            },
        ];
        let p = unwire(e.events(1, 60, 2.0, &ev));
        assert_eq!(p[3], MsgType::Events as u8);
        assert_eq!(&p[16..18], &[2, 0]);
        assert_eq!(&p[18..26], &[1, 0, 0, 0, 5, 0, 0, 0]);
        assert_eq!(&p[26..34], &[2, 0, 0, 0, 4, 3, 2, 1]);
        let info = StatusInfo {
            count: 1,
            sent: 10,
            rate_limited: 2,
            undelivered: 0x0A0B0C0D,
        };
        let w = e.status(2, 60, 2.0, State::Heartbeat, &info).to_vec();
        assert!(w.len() <= STATUS_WIRE_MAX);
        let p = unwire(&w);
        assert_eq!(p.len(), HEADER_LEN + STATUS_LEN + CRC_LEN);
        assert_eq!(&p[16..20], &[2, 1, 0, 0]);
        assert_eq!(&p[28..32], &[0x0D, 0x0C, 0x0B, 0x0A]);
    }
}
