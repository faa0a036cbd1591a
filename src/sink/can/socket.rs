//! The `interface = "can0"` transport: a thin shim over a raw socketcan
//! socket (classic `CanSocket`, or `CanFdSocket` for `fd = true`) in
//! non-blocking mode. Bit rates are the system's (`ip link set can0 type
//! can bitrate ...`); this only writes frames.
//!
//! Not exercised by the tests: the build machine has no CAN hardware and
//! no vcan module. Everything above it (encoder, limits, retry policy) is.

use super::frames::Frame;
use socketcan::id::FdFlags;
use socketcan::{
    CanDataFrame, CanFdFrame, CanFdSocket, CanSocket, EmbeddedFrame, Socket, StandardId,
};
use std::io;

pub enum CanLink {
    Classic(CanSocket),
    Fd(CanFdSocket),
}

impl CanLink {
    /// Opens `iface` (e.g. "can0") for classic or FD frames, non-blocking.
    pub fn open(iface: &str, fd: bool) -> io::Result<CanLink> {
        let link = if fd {
            let s = CanFdSocket::open(iface)?;
            s.set_nonblocking(true)?;
            CanLink::Fd(s)
        } else {
            let s = CanSocket::open(iface)?;
            s.set_nonblocking(true)?;
            CanLink::Classic(s)
        };
        Ok(link)
    }

    /// Queues one frame; a full tx queue is `WouldBlock` or ENOBUFS.
    pub fn send(&self, f: &Frame) -> io::Result<()> {
        let id = StandardId::new(f.id)
            .ok_or_else(|| io::Error::new(io::ErrorKind::InvalidInput, "not an 11-bit id"))?;
        let bad = || io::Error::new(io::ErrorKind::InvalidInput, "frame too long");
        match self {
            CanLink::Classic(s) => {
                let frame = CanDataFrame::new(id, f.payload()).ok_or_else(bad)?;
                s.write_frame(&frame)
            }
            CanLink::Fd(s) => {
                let frame =
                    CanFdFrame::with_flags(id, f.payload(), FdFlags::BRS).ok_or_else(bad)?;
                s.write_frame(&frame)
            }
        }
    }
}

/// A full transmit queue: drop this cycle, keep the socket.
pub fn is_queue_full(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::WouldBlock || e.raw_os_error() == Some(libc::ENOBUFS)
}
