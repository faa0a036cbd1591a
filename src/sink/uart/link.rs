//! The serial port behind the UART sink: the thin device shim (`Device`,
//! the real port opened non-blocking), and `Link`, which opens it with
//! retry, writes one frame within a deadline, and notices a device that
//! vanished.
//!
//! Design: a write never waits for the line. The fd is non-blocking and
//! each frame gets `write_timeout` to go out; what did not fit is dropped
//! and the link is marked dirty, so the next frame starts with a
//! resynchronisation byte (0x00 in binary mode, `\n` in NDJSON mode) and a
//! reader discards the cut frame instead of merging it with the next one.

use std::io::{self, Write};
use std::os::fd::AsRawFd;
use std::time::{Duration, Instant};

/// Where a device's output queue is considered full: a frame that would
/// take the queued bytes beyond this is not started (the common
/// serial-driver transmit buffer, one page).
pub const OS_QUEUE_BYTES: usize = 4096;
pub const BACKOFF_FIRST: Duration = Duration::from_millis(500);
pub const BACKOFF_MAX: Duration = Duration::from_secs(5);

/// A serial device as the sink uses it.
pub trait Device: Send {
    /// Writes what fits now (perhaps part of `buf`); `WouldBlock` or
    /// `TimedOut` when nothing fits within the port's timeout; any other
    /// error means the device is gone.
    fn write(&mut self, buf: &[u8]) -> io::Result<usize>;
    /// Bytes the driver still holds for the line (0 when unknown).
    fn queued(&self) -> usize;
}

/// Opens the device; called again (with backoff) after a failure.
pub type Opener = Box<dyn FnMut() -> io::Result<Box<dyn Device>> + Send>;

struct Serial(serialport::TTYPort);

impl Device for Serial {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.write(buf)
    }
    fn queued(&self) -> usize {
        serialport::SerialPort::bytes_to_write(&self.0).map_or(0, |n| n as usize)
    }
}

/// The real port: 8N1, no flow control, `timeout` per write, non-blocking.
pub fn serial_opener(path: String, baud: u32, timeout: Duration) -> Opener {
    Box::new(move || {
        let port = serialport::new(&path, baud)
            .timeout(timeout)
            .open_native()
            .map_err(io::Error::from)?;
        // serialport clears O_NONBLOCK after opening; a blocking write of a
        // tty waits until all of it is queued, so it is set again here.
        let fd = port.as_raw_fd();
        // SAFETY: fcntl on an fd this port owns, with plain integer flags.
        let ok = unsafe {
            let fl = libc::fcntl(fd, libc::F_GETFL);
            fl >= 0 && libc::fcntl(fd, libc::F_SETFL, fl | libc::O_NONBLOCK) == 0
        };
        if !ok {
            return Err(io::Error::last_os_error());
        }
        Ok(Box::new(Serial(port)) as Box<dyn Device>)
    })
}

/// How one frame's write ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wrote {
    All,
    /// Nothing or part of it went out (buffer full); the link is dirty.
    Short,
    /// The device failed and was closed; reopening is scheduled.
    Lost,
    /// No device open.
    Closed,
}

pub struct Link {
    pub path: String,
    open: Opener,
    dev: Option<Box<dyn Device>>,
    timeout: Duration,
    sync: u8,
    /// The last frame was cut: send `sync` before the next one.
    dirty: bool,
    next_try: Instant,
    backoff: Duration,
    /// When the device was lost or first failed to open (for the log).
    down_since: Option<Instant>,
    warned: bool,
}

impl Link {
    pub fn new(path: String, open: Opener, timeout: Duration, sync: u8) -> Link {
        Link {
            path,
            open,
            dev: None,
            timeout,
            sync,
            dirty: true,
            next_try: Instant::now(),
            backoff: BACKOFF_FIRST,
            down_since: None,
            warned: false,
        }
    }

    pub fn is_open(&self) -> bool {
        self.dev.is_some()
    }

    /// Opens the device if it is closed and its retry is due; true when it
    /// was opened now (the caller sends the online status).
    pub fn ensure_open(&mut self, now: Instant) -> bool {
        if self.dev.is_some() || now < self.next_try {
            return false;
        }
        match (self.open)() {
            Ok(d) => {
                self.dev = Some(d);
                self.dirty = true;
                self.backoff = BACKOFF_FIRST;
                match self.down_since.take() {
                    Some(t) => tracing::info!(
                        "uart: {} is back after {:.1} s",
                        self.path,
                        now.duration_since(t).as_secs_f64()
                    ),
                    None => tracing::info!("uart: {} open", self.path),
                }
                self.warned = false;
                true
            }
            Err(e) => {
                if !self.warned {
                    tracing::warn!(
                        "uart: {} not available: {e}; retrying every 0.5 to 5 s, frames count as undelivered meanwhile",
                        self.path
                    );
                    self.warned = true;
                }
                self.down_since.get_or_insert(now);
                self.next_try = now + self.backoff;
                self.backoff = (self.backoff * 2).min(BACKOFF_MAX);
                false
            }
        }
    }

    /// Writes `bytes` (after the resync byte if the link is dirty) within
    /// the timeout; never more than that.
    pub fn send(&mut self, bytes: &[u8]) -> Wrote {
        let Some(dev) = self.dev.as_mut() else {
            return Wrote::Closed;
        };
        let sync = [self.sync];
        let lead: &[u8] = if self.dirty { &sync } else { &[] };
        let queued = dev.queued();
        if queued > 0 && queued + lead.len() + bytes.len() > OS_QUEUE_BYTES {
            return Wrote::Short;
        }
        let deadline = Instant::now() + self.timeout;
        let mut done = 0;
        let total = lead.len() + bytes.len();
        while done < total {
            let part = if done < lead.len() {
                &lead[done..]
            } else {
                &bytes[done - lead.len()..]
            };
            match dev.write(part) {
                Ok(n) => done += n,
                Err(e)
                    if matches!(
                        e.kind(),
                        io::ErrorKind::WouldBlock
                            | io::ErrorKind::TimedOut
                            | io::ErrorKind::Interrupted
                    ) =>
                {
                    if e.kind() == io::ErrorKind::WouldBlock {
                        std::thread::sleep(Duration::from_millis(1));
                    }
                }
                Err(e) => {
                    self.lost(&e);
                    return Wrote::Lost;
                }
            }
            if done < total && Instant::now() >= deadline {
                break;
            }
        }
        if done == total {
            self.dirty = false;
            Wrote::All
        } else {
            // Only the resync byte, or nothing, went out: the line is clean
            // as far as the reader sees it.
            if done > lead.len() {
                self.dirty = true;
            } else if done == lead.len() {
                self.dirty = false;
            }
            Wrote::Short
        }
    }

    fn lost(&mut self, e: &io::Error) {
        tracing::warn!(
            "uart: {} lost: {e}; reopening every 0.5 to 5 s, frames count as undelivered meanwhile",
            self.path
        );
        self.dev = None;
        self.warned = true;
        let now = Instant::now();
        self.down_since = Some(now);
        self.backoff = BACKOFF_FIRST;
        self.next_try = now + self.backoff;
        self.backoff = (self.backoff * 2).min(BACKOFF_MAX);
    }

    /// Waits up to `wait` for the driver to pass the queued bytes to the
    /// line, then closes the device.
    pub fn close(&mut self, wait: Duration) {
        if let Some(d) = self.dev.take() {
            let end = Instant::now() + wait;
            while d.queued() > 0 && Instant::now() < end {
                std::thread::sleep(Duration::from_millis(5));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A device taking at most `room` bytes, then WouldBlock; `gone` makes
    /// every write fail as an unplugged adapter does (EIO).
    #[derive(Default)]
    struct Fake {
        wire: Vec<u8>,
        room: usize,
        gone: bool,
    }

    struct Dev(Arc<Mutex<Fake>>);

    impl Device for Dev {
        fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
            let mut f = self.0.lock().unwrap();
            if f.gone {
                return Err(io::Error::from_raw_os_error(libc::EIO));
            }
            let n = buf.len().min(f.room);
            if n == 0 {
                return Err(io::ErrorKind::WouldBlock.into());
            }
            f.room -= n;
            f.wire.extend_from_slice(&buf[..n]);
            Ok(n)
        }
        fn queued(&self) -> usize {
            0
        }
    }

    fn link(fake: &Arc<Mutex<Fake>>, opens: &Arc<Mutex<u32>>) -> Link {
        let (fake, opens) = (fake.clone(), opens.clone());
        let open: Opener = Box::new(move || {
            *opens.lock().unwrap() += 1;
            if fake.lock().unwrap().gone {
                return Err(io::ErrorKind::NotFound.into());
            }
            Ok(Box::new(Dev(fake.clone())) as Box<dyn Device>)
        });
        Link::new("/dev/fake".into(), open, Duration::from_millis(5), 0)
    }

    #[test]
    fn a_full_buffer_cuts_a_frame_and_the_next_one_resynchronises() {
        let fake = Arc::new(Mutex::new(Fake {
            room: 1 + 4 + 2,
            ..Fake::default()
        }));
        let opens = Arc::new(Mutex::new(0));
        let mut l = link(&fake, &opens);
        assert!(l.ensure_open(Instant::now()));
        // Opening makes the link dirty: the first frame starts with 0x00.
        assert_eq!(l.send(&[1, 2, 3, 0]), Wrote::All);
        assert_eq!(l.send(&[4, 5, 6, 0]), Wrote::Short, "2 of 4 bytes fit");
        assert_eq!(l.send(&[7, 0]), Wrote::Short, "no room at all");
        fake.lock().unwrap().room = 100;
        assert_eq!(l.send(&[8, 9, 0]), Wrote::All);
        assert_eq!(l.send(&[10, 0]), Wrote::All);
        // The cut frame [4, 5] ends at the resync 0x00; the reader drops it.
        assert_eq!(
            fake.lock().unwrap().wire,
            [0, 1, 2, 3, 0, 4, 5, 0, 8, 9, 0, 10, 0]
        );
    }

    #[test]
    fn a_lost_device_is_reopened_with_backoff() {
        let fake = Arc::new(Mutex::new(Fake {
            room: 1000,
            gone: true,
            ..Fake::default()
        }));
        let opens = Arc::new(Mutex::new(0));
        let mut l = link(&fake, &opens);
        let t0 = Instant::now();
        let ms = |n| t0 + Duration::from_millis(n);
        assert!(!l.ensure_open(t0), "absent at start");
        assert_eq!(l.send(&[1, 0]), Wrote::Closed);
        // Retries at 0.5 s, then 1 s later, then 2 s later.
        for (at, tries) in [
            (400, 1),
            (500, 2),
            (1400, 2),
            (1500, 3),
            (3400, 3),
            (3500, 4),
        ] {
            assert!(!l.ensure_open(ms(at)));
            assert_eq!(*opens.lock().unwrap(), tries, "at {at} ms");
        }
        fake.lock().unwrap().gone = false;
        assert!(l.ensure_open(ms(7500)), "back");
        assert_eq!(l.send(&[2, 0]), Wrote::All);
        fake.lock().unwrap().gone = true;
        assert_eq!(l.send(&[3, 0]), Wrote::Lost);
        assert!(!l.is_open());
        // The backoff starts again at 0.5 s after a loss.
        fake.lock().unwrap().gone = false;
        let later = Instant::now() + Duration::from_millis(600);
        assert!(l.ensure_open(later));
        assert_eq!(l.send(&[4, 0]), Wrote::All);
        assert_eq!(fake.lock().unwrap().wire, [0, 2, 0, 0, 4, 0]);
    }
}
