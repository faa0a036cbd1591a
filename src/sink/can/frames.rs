//! The I/O-free CAN encoder: one `PoseFrame` into the frames of one cycle,
//! laid out exactly as `can/mocapd.dbc` (classic) and `can/mocapd_fd.dbc`
//! (CAN FD) describe them (docs/can.md). The DBC text itself is generated
//! from the same constants by `dbc`, so the two cannot drift apart.
//!
//! A cycle is: `Status` (base + 0x000), then per person slot k (the k-th
//! person of the frame): `PersonKRoot` (base + 0x010 + k), then, with
//! joints on, `PersonKJoints` (base + 0x020 + k): classic, 17 frames
//! multiplexed by `Joint` (one joint each); FD, 2 frames of 64 bytes
//! multiplexed by `Group` (joints 0-8, 9-16).
//!
//! Design: all signals little-endian (Intel byte order), positions as
//! signed 16-bit integer millimetres (DBC factor 0.001, unit "m"), so any
//! DBC tool shows metres and the raw value is plain mm (range +-32.767 m).

use crate::coco::NUM_KEYPOINTS;
use crate::formats::PoseFrame;

/// Person slots the DBC describes (ids base + 0x010..0x01F, 0x020..0x02F).
pub const SLOTS: usize = 16;
/// Id offsets from `base_id`.
pub const STATUS: u16 = 0x000;
pub const ROOT: u16 = 0x010;
pub const JOINTS: u16 = 0x020;
/// The highest id offset the DBC uses (`base_id` + this must be <= 0x7FF).
pub const HIGHEST_OFFSET: u16 = JOINTS + SLOTS as u16 - 1;
/// The largest standard (11-bit) arbitration id.
pub const MAX_STD_ID: u32 = 0x7FF;
/// Joints per FD group: group 0 carries joints 0..9, group 1 joints 9..17.
pub const FD_GROUPS: [std::ops::Range<usize>; 2] = [0..9, 9..NUM_KEYPOINTS];
/// Bytes of a classic frame and of an FD joints frame.
pub const CLASSIC_LEN: u8 = 8;
pub const FD_JOINTS_LEN: u8 = 64;
/// Raw value written for a coordinate that is not a finite number.
pub const RAW_INVALID: i16 = i16::MIN;

/// `Status.State` (the DBC's VAL_ table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum State {
    /// The first cycle after the sink opened.
    Starting = 0,
    Running = 1,
    /// No frame reached the sink over a stats interval (camera lost or
    /// stalled): a heartbeat with no persons.
    Degraded = 2,
    /// The last Status, sent when the sink closes.
    Stopping = 3,
}

/// One CAN frame as the encoder builds it (data past `len` is zero).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// The 11-bit arbitration id.
    pub id: u16,
    pub len: u8,
    /// A CAN FD frame (sent with the bit-rate switch flag).
    pub fd: bool,
    pub data: [u8; 64],
}

impl Frame {
    fn new(id: u16, len: u8, fd: bool) -> Frame {
        Frame {
            id,
            len,
            fd,
            data: [0; 64],
        }
    }

    pub fn payload(&self) -> &[u8] {
        &self.data[..usize::from(self.len)]
    }
}

/// Writes `raw`'s low `bits` bits at Intel (little-endian) `start` bit.
pub fn put(data: &mut [u8], start: usize, bits: usize, raw: u64) {
    if start % 8 == 0 && bits % 8 == 0 {
        let n = bits / 8;
        data[start / 8..start / 8 + n].copy_from_slice(&raw.to_le_bytes()[..n]);
        return;
    }
    for i in 0..bits {
        let (byte, bit) = ((start + i) / 8, (start + i) % 8);
        if raw >> i & 1 == 1 {
            data[byte] |= 1 << bit;
        } else {
            data[byte] &= !(1 << bit);
        }
    }
}

/// Metres to the raw signed millimetres of the DBC (clamped to +-32767).
pub fn mm(v: f64) -> i16 {
    if !v.is_finite() {
        return RAW_INVALID;
    }
    (v * 1000.0).round().clamp(-32767.0, 32767.0) as i16
}

fn put_xyz(data: &mut [u8], start: usize, p: &[f64; 3]) {
    for (i, v) in p.iter().enumerate() {
        put(data, start + 16 * i, 16, mm(*v) as u16 as u64);
    }
}

/// What the frames of one cycle look like, for the bus-load arithmetic.
pub fn cycle_lengths(fd: bool, joints: bool, persons: usize) -> impl Iterator<Item = u8> {
    let per_person_joints = match (joints, fd) {
        (false, _) => 0,
        (true, false) => NUM_KEYPOINTS,
        (true, true) => FD_GROUPS.len(),
    };
    let joints_len = if fd { FD_JOINTS_LEN } else { CLASSIC_LEN };
    let persons = persons.min(SLOTS);
    std::iter::once(CLASSIC_LEN)
        .chain(std::iter::repeat_n(CLASSIC_LEN, persons))
        .chain(std::iter::repeat_n(joints_len, persons * per_person_joints))
}

/// Encodes cycles into a buffer it keeps (no allocation per frame).
#[derive(Debug)]
pub struct Encoder {
    base: u16,
    fd: bool,
    joints: bool,
    seq: u8,
    frames: Vec<Frame>,
}

impl Encoder {
    /// `base_id` + `HIGHEST_OFFSET` must be a standard id (config checks it).
    pub fn new(base_id: u16, fd: bool, joints: bool) -> Encoder {
        let most = cycle_lengths(fd, joints, SLOTS).count();
        Encoder {
            base: base_id,
            fd,
            joints,
            seq: 0,
            frames: Vec::with_capacity(most),
        }
    }

    /// The `Seq` the next cycle will carry.
    pub fn next_seq(&self) -> u8 {
        self.seq
    }

    fn push(&mut self, offset: u16, len: u8) -> &mut [u8] {
        self.frames
            .push(Frame::new(self.base + offset, len, self.fd));
        let f = self.frames.last_mut().expect("just pushed");
        &mut f.data[..usize::from(len)]
    }

    fn status(&mut self, frame: u64, count: usize, sent: usize, state: State, idle: bool) {
        let (seq, joints) = (self.seq, self.joints && sent > 0);
        let d = self.push(STATUS, CLASSIC_LEN);
        put(d, 0, 8, u64::from(seq));
        put(d, 8, 4, state as u64);
        put(d, 12, 1, u64::from(joints));
        put(d, 13, 1, u64::from(idle));
        put(d, 16, 8, count.min(255) as u64);
        put(d, 24, 8, sent as u64);
        put(d, 32, 32, frame & 0xFFFF_FFFF);
    }

    /// The frames of one cycle for `poses` (persons beyond `SLOTS` are
    /// counted in `PersonCount` but not sent).
    pub fn encode(&mut self, poses: &PoseFrame, state: State) -> &[Frame] {
        self.frames.clear();
        let sent = poses.persons.len().min(SLOTS);
        self.status(poses.frame, poses.persons.len(), sent, state, false);
        let seq = u64::from(self.seq);
        for (k, p) in poses.persons.iter().take(SLOTS).enumerate() {
            let k = k as u16;
            let d = self.push(ROOT + k, CLASSIC_LEN);
            put(d, 0, 16, u64::from(p.id & 0xFFFF));
            put_xyz(d, 16, &p.root);
            if !self.joints {
                continue;
            }
            if self.fd {
                for (g, range) in FD_GROUPS.iter().enumerate() {
                    let d = self.push(JOINTS + k, FD_JOINTS_LEN);
                    put(d, 0, 8, g as u64);
                    put(d, 8, 8, seq);
                    for (i, j) in range.clone().enumerate() {
                        put_xyz(d, 16 + 48 * i, &p.keypoints3d[j]);
                    }
                }
            } else {
                for (j, xyz) in p.keypoints3d.iter().enumerate() {
                    let d = self.push(JOINTS + k, CLASSIC_LEN);
                    put(d, 0, 8, j as u64);
                    put(d, 8, 8, seq);
                    put_xyz(d, 16, xyz);
                }
            }
        }
        self.seq = self.seq.wrapping_add(1);
        &self.frames
    }

    /// A `Status` alone with `Idle` set (heartbeat or the last one): no
    /// new frame, `Frame` is the last one seen, no persons follow.
    pub fn status_only(&mut self, frame: u64, state: State) -> &[Frame] {
        self.frames.clear();
        self.status(frame, 0, 0, state, true);
        self.seq = self.seq.wrapping_add(1);
        &self.frames
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formats::PosePerson;

    fn person(id: u32) -> PosePerson {
        let mut kp = [[0.0; 3]; NUM_KEYPOINTS];
        for (j, p) in kp.iter_mut().enumerate() {
            *p = [0.001 * j as f64, -0.5, 2.0 + 0.01 * j as f64];
        }
        PosePerson {
            id,
            score: 0.9,
            height_m: 1.7,
            height_sd_m: 0.05,
            root: [0.1234, -1.0, 3.0],
            keypoints3d: kp,
            keypoints_conf: [1.0; NUM_KEYPOINTS],
            t_first_seen: 0.0,
        }
    }

    fn frame(n: usize) -> PoseFrame {
        PoseFrame {
            frame: 0x1_2345_6789,
            t: 1.0,
            count: n,
            persons: (0..n).map(|i| person(7 + i as u32)).collect(),
        }
    }

    #[test]
    fn put_packs_intel_bits() {
        let mut d = [0u8; 8];
        put(&mut d, 8, 4, 3);
        put(&mut d, 12, 1, 1);
        put(&mut d, 16, 16, 0xBEEF);
        assert_eq!(d, [0, 0x13, 0xEF, 0xBE, 0, 0, 0, 0]);
        put(&mut d, 8, 4, 0);
        assert_eq!(d[1], 0x10);
    }

    #[test]
    fn millimetres_round_clamp_and_mark_invalid() {
        assert_eq!(mm(0.1234), 123);
        assert_eq!(mm(-0.0006), -1);
        assert_eq!(mm(40.0), 32767);
        assert_eq!(mm(-40.0), -32767);
        assert_eq!(mm(f64::NAN), -32768);
    }

    #[test]
    fn status_root_and_joint_bytes_by_hand() {
        let mut e = Encoder::new(0x300, false, true);
        let f = e.encode(&frame(1), State::Running).to_vec();
        assert_eq!(f.len(), 1 + 1 + 17);
        // Status: Seq 0, State 1 | Joints bit 4, count 1, sent 1, frame low 32 bits LE.
        assert_eq!(f[0].id, 0x300);
        assert_eq!(f[0].payload(), [0, 0x11, 1, 1, 0x89, 0x67, 0x45, 0x23]);
        // Root: id 7, x 123 mm = 0x007B, y -1000 = 0xFC18, z 3000 = 0x0BB8.
        assert_eq!(f[1].id, 0x310);
        assert_eq!(f[1].payload(), [7, 0, 0x7B, 0, 0x18, 0xFC, 0xB8, 0x0B]);
        // Joint 5 (left_shoulder): mux 5, seq 0, x 5 mm, y -500 = 0xFE0C, z 2050 = 0x0802.
        assert_eq!(f[7].id, 0x320);
        assert_eq!(f[7].payload(), [5, 0, 5, 0, 0x0C, 0xFE, 0x02, 0x08]);
        assert!(f.iter().all(|x| !x.fd && x.len == 8));
        // The next cycle counts on.
        let f = e.encode(&frame(0), State::Running);
        assert_eq!(f.len(), 1);
        assert_eq!(f[0].payload()[..4], [1, 0x01, 0, 0]);
    }

    #[test]
    fn fd_groups_carry_nine_and_eight_joints() {
        let mut e = Encoder::new(0x300, true, true);
        let f = e.encode(&frame(2), State::Starting).to_vec();
        assert_eq!(f.len(), 1 + 2 * (1 + 2));
        assert!(f.iter().all(|x| x.fd));
        assert_eq!(f[0].payload()[..4], [0, 0x10, 2, 2]);
        let (g0, g1) = (&f[2], &f[3]);
        assert_eq!((g0.id, g0.len, g1.id), (0x320, 64, 0x320));
        assert_eq!(g0.data[..2], [0, 0]);
        assert_eq!(g1.data[..2], [1, 0]);
        // Group 0, slot 8 (joint 8) at bit 16 + 48 * 8 = byte 50: x 8 mm.
        assert_eq!(g0.data[50..56], [8, 0, 0x0C, 0xFE, 0x20, 0x08]);
        // Group 1, slot 0 is joint 9: x 9 mm, z 2090 = 0x082A; 8 joints end at byte 50.
        assert_eq!(g1.data[2..8], [9, 0, 0x0C, 0xFE, 0x2A, 0x08]);
        assert!(g1.data[50..].iter().all(|&b| b == 0));
        // Second person: root id 8 at base + 0x011.
        assert_eq!((f[4].id, f[4].data[0]), (0x311, 8));
    }

    #[test]
    fn roots_only_and_status_only() {
        let mut e = Encoder::new(0x100, false, false);
        let f = e.encode(&frame(3), State::Running).to_vec();
        assert_eq!(
            f.iter().map(|x| x.id).collect::<Vec<_>>(),
            [0x100, 0x110, 0x111, 0x112]
        );
        assert_eq!(f[0].payload()[1], 0x01, "Joints bit off");
        let f = e.status_only(42, State::Stopping);
        assert_eq!(f[0].payload(), [1, 0x23, 0, 0, 42, 0, 0, 0]);
        assert_eq!(cycle_lengths(false, false, 3).count(), 4);
        assert_eq!(cycle_lengths(false, true, 6).count(), 1 + 6 * 18);
        assert_eq!(
            cycle_lengths(true, true, 6).filter(|&l| l == 64).count(),
            12
        );
    }
}
