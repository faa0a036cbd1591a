//! The `log = FILE` transport: the encoder's frames as `candump -L` lines
//! (`(1700000000.123456) can0 300#0102030405060708`, FD
//! `320##1<64 bytes hex>` with the flags nibble, 1 = bit-rate switch), one
//! cycle written and flushed at once, so `canplayer`, `cantools` or
//! `candump`'s own readers take the file as a capture of the bus.
//!
//! Design: every frame of a cycle gets the same timestamp, the wall clock
//! when the cycle is written (a cycle takes microseconds to encode, less
//! than candump's own timestamp jitter).

use super::frames::Frame;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::time::{SystemTime, UNIX_EPOCH};

/// CAN FD flags nibble for frames sent with the bit-rate switch.
pub const FD_FLAGS_BRS: u8 = 1;

const HEX: &[u8; 16] = b"0123456789ABCDEF";

/// Appends one candump -L line (with its newline) for `f` to `out`.
pub fn line(out: &mut String, time: SystemTime, iface: &str, f: &Frame) {
    let d = time.duration_since(UNIX_EPOCH).unwrap_or_default();
    use std::fmt::Write as _;
    let _ = write!(
        out,
        "({}.{:06}) {iface} {:03X}#",
        d.as_secs(),
        d.subsec_micros(),
        f.id
    );
    if f.fd {
        out.push('#');
        out.push(char::from(HEX[usize::from(FD_FLAGS_BRS)]));
    }
    for b in f.payload() {
        out.push(char::from(HEX[usize::from(b >> 4)]));
        out.push(char::from(HEX[usize::from(b & 0xF)]));
    }
    out.push('\n');
}

/// A candump -L file being written.
pub struct CandumpLog {
    w: BufWriter<File>,
    iface: String,
    buf: String,
}

impl CandumpLog {
    /// Creates (or truncates; with `append`, appends to) `path`.
    pub fn open(path: &str, iface: &str, append: bool) -> std::io::Result<CandumpLog> {
        let f = std::fs::OpenOptions::new()
            .create(true)
            .write(true)
            .append(append)
            .truncate(!append)
            .open(path)?;
        Ok(CandumpLog {
            w: BufWriter::new(f),
            iface: iface.to_string(),
            buf: String::with_capacity(64 * 1024),
        })
    }

    /// Writes one cycle's frames, stamped `time`, and flushes.
    pub fn write_cycle(&mut self, frames: &[Frame], time: SystemTime) -> std::io::Result<()> {
        self.buf.clear();
        for f in frames {
            line(&mut self.buf, time, &self.iface, f);
        }
        self.w.write_all(self.buf.as_bytes())?;
        self.w.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    fn at() -> SystemTime {
        UNIX_EPOCH + Duration::from_micros(1_700_000_000_123_456)
    }

    #[test]
    fn classic_line() {
        let mut f = Frame {
            id: 0x300,
            len: 8,
            fd: false,
            data: [0; 64],
        };
        f.data[..8].copy_from_slice(&[1, 2, 3, 4, 5, 6, 7, 0xAB]);
        let mut s = String::new();
        line(&mut s, at(), "can0", &f);
        assert_eq!(s, "(1700000000.123456) can0 300#01020304050607AB\n");
        f.id = 0x05;
        f.len = 0;
        s.clear();
        line(
            &mut s,
            UNIX_EPOCH + Duration::from_millis(1500),
            "mocapd",
            &f,
        );
        assert_eq!(s, "(1.500000) mocapd 005#\n");
    }

    #[test]
    fn fd_line_has_flags_nibble() {
        let mut f = Frame {
            id: 0x320,
            len: 64,
            fd: true,
            data: [0; 64],
        };
        f.data[0] = 1;
        f.data[63] = 0xFF;
        let mut s = String::new();
        line(&mut s, at(), "can1", &f);
        let want = format!("(1700000000.123456) can1 320##101{}FF\n", "00".repeat(62));
        assert_eq!(s, want);
    }
}
