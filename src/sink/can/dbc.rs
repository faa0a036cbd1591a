//! The DBC text of the frames `frames` encodes, for any `base_id`:
//! `can/mocapd.dbc` (classic) and `can/mocapd_fd.dbc` (CAN FD) in the repo
//! are this output for the default base 0x300 (a test keeps them equal);
//! `cargo run --release --example can_dbc -- 0x400 [--fd]` prints it for
//! another base.
//!
//! Design: generated, not hand-written: 16 slots x 17 joints x 3 axes are
//! over 800 signals, and one source for the layout (frames' constants)
//! means the DBC and the encoder cannot disagree.

use super::frames::{FD_GROUPS, FD_JOINTS_LEN, JOINTS, ROOT, SLOTS, STATUS};
use crate::coco::NAMES;
use std::fmt::Write;

/// "left_shoulder" -> "LeftShoulder".
fn camel(name: &str) -> String {
    name.split('_')
        .map(|w| {
            let mut c = w.chars();
            c.next()
                .map(|f| f.to_ascii_uppercase().to_string() + c.as_str())
                .unwrap_or_default()
        })
        .collect()
}

const RX: &str = "Vector__XXX";

fn mm_signal(s: &mut String, name: &str, mux: Option<usize>, start: usize) {
    let m = mux.map(|m| format!(" m{m}")).unwrap_or_default();
    let _ = writeln!(
        s,
        " SG_ {name}{m} : {start}|16@1- (0.001,0) [-32.768|32.767] \"m\" {RX}"
    );
}

fn uint(s: &mut String, name: &str, mux: &str, start: usize, bits: usize, max: u64) {
    let _ = writeln!(
        s,
        " SG_ {name}{mux} : {start}|{bits}@1+ (1,0) [0|{max}] \"\" {RX}"
    );
}

/// The DBC for frames from `base_id` (classic, or FD with `fd`).
pub fn text(base_id: u16, fd: bool) -> String {
    let id = |off: u16| u32::from(base_id + off);
    let mut s = String::with_capacity(128 * 1024);
    s.push_str("VERSION \"\"\n\n\nNS_ :\n\tNS_DESC_\n\tCM_\n\tBA_DEF_\n\tBA_\n\tVAL_\n\tBA_DEF_DEF_\n\nBS_:\n\nBU_: mocapd\n\n\n");

    let _ = writeln!(s, "BO_ {} Status: 8 mocapd", id(STATUS));
    uint(&mut s, "Seq", "", 0, 8, 255);
    uint(&mut s, "State", "", 8, 4, 3);
    uint(&mut s, "Joints", "", 12, 1, 1);
    uint(&mut s, "Idle", "", 13, 1, 1);
    uint(&mut s, "PersonCount", "", 16, 8, 255);
    uint(&mut s, "PersonsSent", "", 24, 8, SLOTS as u64);
    uint(&mut s, "Frame", "", 32, 32, u64::from(u32::MAX));
    s.push('\n');

    for k in 0..SLOTS {
        let off = k as u16;
        let _ = writeln!(s, "BO_ {} Person{k}Root: 8 mocapd", id(ROOT + off));
        uint(&mut s, "Id", "", 0, 16, 65535);
        for (i, axis) in ["X", "Y", "Z"].iter().enumerate() {
            mm_signal(&mut s, axis, None, 16 + 16 * i);
        }
        s.push('\n');
    }
    for k in 0..SLOTS {
        let off = k as u16;
        if fd {
            let _ = writeln!(
                s,
                "BO_ {} Person{k}Joints: {FD_JOINTS_LEN} mocapd",
                id(JOINTS + off)
            );
            uint(&mut s, "Group", " M", 0, 8, (FD_GROUPS.len() - 1) as u64);
            uint(&mut s, "Seq", "", 8, 8, 255);
            for (g, range) in FD_GROUPS.iter().enumerate() {
                for (i, j) in range.clone().enumerate() {
                    let n = camel(NAMES[j]);
                    for (a, axis) in ["X", "Y", "Z"].iter().enumerate() {
                        mm_signal(&mut s, &format!("{n}{axis}"), Some(g), 16 + 48 * i + 16 * a);
                    }
                }
            }
        } else {
            let _ = writeln!(s, "BO_ {} Person{k}Joints: 8 mocapd", id(JOINTS + off));
            uint(&mut s, "Joint", " M", 0, 8, (NAMES.len() - 1) as u64);
            uint(&mut s, "Seq", "", 8, 8, 255);
            for (j, name) in NAMES.iter().enumerate() {
                let n = camel(name);
                for (a, axis) in ["X", "Y", "Z"].iter().enumerate() {
                    mm_signal(&mut s, &format!("{n}{axis}"), Some(j), 16 + 16 * a);
                }
            }
        }
        s.push('\n');
    }
    s.push('\n');

    let kind = if fd { "CAN FD" } else { "classic CAN" };
    let file = if fd { "mocapd_fd.dbc" } else { "mocapd.dbc" };
    let _ = writeln!(
        s,
        "CM_ \"mocapd poses on {kind} (docs/can.md), generated for base_id 0x{base_id:03X}: \
         ids are base_id + 0x000 (Status), + 0x010 + k (PersonKRoot), + 0x020 + k \
         (PersonKJoints), slots k = 0..{}. Regenerate for another base with \
         cargo run --release --example can_dbc -- BASE{} > {file}. Positions are \
         camera-frame metres (x right, y down, z forward), raw signed mm; raw -32768 = not a number.\";",
        SLOTS - 1,
        if fd { " --fd" } else { "" }
    );
    let _ = writeln!(s, "CM_ BO_ {} \"Starts every cycle (one processed frame), then PersonKRoot and PersonKJoints for k < PersonsSent. Also sent alone with Idle = 1: a heartbeat when no frame reached the sink over a stats interval, and the last frame (State = Stopping).\";", id(STATUS));
    for (name, what) in [
        ("Seq", "Cycle counter (wraps at 255); the cycle's PersonKJoints frames carry the same Seq."),
        ("State", "0 Starting (first cycle), 1 Running, 2 Degraded (no frames: camera lost or stalled), 3 Stopping (last frame)."),
        ("Joints", "1: PersonKJoints frames follow this Status."),
        ("Idle", "1: no new frame (heartbeat or Stopping); Frame is the last frame seen."),
        ("PersonCount", "Persons tracked in this frame (may exceed PersonsSent)."),
        ("PersonsSent", "Person slots sent this cycle: Person0.. in the frame's order."),
        ("Frame", "The frame number (low 32 bits), as in the poses JSON stream."),
    ] {
        let _ = writeln!(s, "CM_ SG_ {} {name} \"{what}\";", id(STATUS));
    }
    for k in 0..SLOTS {
        let r = id(ROOT + k as u16);
        let _ = writeln!(
            s,
            "CM_ BO_ {r} \"Person slot {k}: track id and root (pelvis) position, camera frame.\";"
        );
        let _ = writeln!(
            s,
            "CM_ SG_ {r} Id \"Track id (low 16 bits), stable while the person is tracked.\";"
        );
        let j = id(JOINTS + k as u16);
        let what = if fd {
            "Person slot {k}: COCO-17 joints in two groups (Group 0: joints 0-8, Group 1: joints 9-16), camera frame."
        } else {
            "Person slot {k}: one COCO-17 joint per frame (Joint = its index), camera frame."
        };
        let _ = writeln!(
            s,
            "CM_ BO_ {j} \"{}\";",
            what.replace("{k}", &k.to_string())
        );
    }
    if fd {
        s.push_str("BA_DEF_ BO_  \"VFrameFormat\" ENUM  \"StandardCAN\",\"ExtendedCAN\",\"reserved\",\"J1939PG\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"StandardCAN_FD\",\"ExtendedCAN_FD\";\n");
        s.push_str("BA_DEF_ BO_  \"CANFD_BRS\" ENUM  \"0\",\"1\";\n");
        s.push_str("BA_DEF_  \"BusType\" STRING ;\n");
        s.push_str("BA_DEF_DEF_  \"VFrameFormat\" \"StandardCAN\";\n");
        s.push_str("BA_DEF_DEF_  \"CANFD_BRS\" \"1\";\n");
        s.push_str("BA_DEF_DEF_  \"BusType\" \"CAN\";\n");
        s.push_str("BA_ \"BusType\" \"CAN FD\";\n");
        let all = std::iter::once(id(STATUS))
            .chain((0..SLOTS as u16).map(|k| id(ROOT + k)))
            .chain((0..SLOTS as u16).map(|k| id(JOINTS + k)));
        for m in all {
            let _ = writeln!(s, "BA_ \"VFrameFormat\" BO_ {m} 14;");
        }
    }
    let _ = writeln!(
        s,
        "VAL_ {} State 3 \"Stopping\" 2 \"Degraded\" 1 \"Running\" 0 \"Starting\" ;",
        id(STATUS)
    );
    for k in 0..SLOTS {
        let j = id(JOINTS + k as u16);
        if fd {
            let _ = writeln!(s, "VAL_ {j} Group 1 \"Joints9to16\" 0 \"Joints0to8\" ;");
        } else {
            let _ = write!(s, "VAL_ {j} Joint");
            for (i, name) in NAMES.iter().enumerate().rev() {
                let _ = write!(s, " {i} \"{}\"", camel(name));
            }
            s.push_str(" ;\n");
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn committed_dbc_files_are_generated_for_0x300() {
        let regen = "regenerate: cargo run --release --example can_dbc -- 0x300 [--fd] > can/mocapd[_fd].dbc";
        let classic = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/can/mocapd.dbc"));
        assert!(
            classic == text(0x300, false),
            "can/mocapd.dbc is stale; {regen}"
        );
        let fd = include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/can/mocapd_fd.dbc"));
        assert!(
            fd == text(0x300, true),
            "can/mocapd_fd.dbc is stale; {regen}"
        );
    }

    #[test]
    fn ids_shift_with_the_base() {
        let t = text(0x100, false);
        assert!(t.contains("BO_ 256 Status: 8 mocapd"));
        assert!(t.contains("BO_ 303 Person15Joints: 8 mocapd"));
        assert!(t.contains(" SG_ LeftShoulderX m5 : 16|16@1- (0.001,0)"));
        let t = text(0x300, true);
        assert!(t.contains("BO_ 800 Person0Joints: 64 mocapd"));
        // Group 1 starts with joint 9 (left_wrist) at bit 16.
        assert!(t.contains(" SG_ LeftWristX m1 : 16|16@1-"));
        assert!(t.contains(" SG_ RightWristZ m1 : 96|16@1-"));
    }
}
