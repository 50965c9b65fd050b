//! Frames on a port: writing one message, reading until a deadline.
//!
//! Both ends keep one [`FrameReader`] per port and fixed buffers; nothing
//! here allocates.

use std::io::{self, Read};
use std::time::{Duration, Instant};

use std::os::fd::AsRawFd;

use serialport::{SerialPort, TTYPort};

use super::frame::{encode_frame, FrameReader, MAX_WIRE};
use super::message::{Message, MAX_MESSAGE};

/// What a read brought, frame by frame.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Incoming {
    /// A checked message and its counter.
    Message(u32, Message),
    /// A frame that failed its CRC, its encoding or its message check.
    Damaged,
}

/// Whether bytes can be read from `port` within `wait` (`ppoll`, without
/// allocating). A hang-up or an error of the port is reported as readable:
/// the read that follows says what happened.
fn readable(port: &TTYPort, wait: Duration) -> io::Result<bool> {
    let mut fd = libc::pollfd {
        fd: port.as_raw_fd(),
        events: libc::POLLIN,
        revents: 0,
    };
    let timeout = libc::timespec {
        tv_sec: wait.as_secs() as libc::time_t,
        tv_nsec: wait.subsec_nanos() as libc::c_long,
    };
    loop {
        // SAFETY: one valid pollfd, a valid timespec, no signal mask; all
        // live for the call.
        let n = unsafe { libc::ppoll(&mut fd, 1, &timeout, std::ptr::null()) };
        match n {
            0 => return Ok(false),
            n if n > 0 => return Ok(true),
            _ => {
                let e = io::Error::last_os_error();
                if e.kind() != io::ErrorKind::Interrupted {
                    return Err(e);
                }
            }
        }
    }
}

/// Writes `message` with `counter` as one frame.
pub fn send(port: &mut dyn SerialPort, counter: u32, message: &Message) -> io::Result<()> {
    let mut payload = [0u8; MAX_MESSAGE];
    let n = message.encode(counter, &mut payload);
    let mut wire = [0u8; MAX_WIRE];
    let len = encode_frame(&payload[..n], &mut wire);
    port.write_all(&wire[..len])
}

/// A port's reading end: bytes into frames.
pub struct Receiver {
    frames: FrameReader,
    buffer: [u8; 512],
    /// Bytes of `buffer` read but not yet pushed into `frames`.
    pending: (usize, usize),
}

impl Default for Receiver {
    fn default() -> Self {
        Receiver {
            frames: FrameReader::new(),
            buffer: [0; 512],
            pending: (0, 0),
        }
    }
}

/// Why a read ended.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Ended {
    /// The deadline passed.
    Deadline,
    /// `take` asked to stop.
    Taken,
}

impl Receiver {
    /// Hands every frame that arrives before `deadline` to `take`, until
    /// `take` returns true (bytes after that frame are kept for the next
    /// call). `Err`: the port failed (closed, the cable pulled).
    pub fn read_until(
        &mut self,
        port: &mut TTYPort,
        deadline: Instant,
        take: &mut dyn FnMut(Incoming) -> bool,
    ) -> io::Result<Ended> {
        loop {
            if self.drain(take) {
                return Ok(Ended::Taken);
            }
            let wait = deadline.saturating_duration_since(Instant::now());
            if !readable(port, wait)? {
                return Ok(Ended::Deadline);
            }
            // bytes are waiting: the read returns at once (and serialport's
            // timeout, whose error allocates, never fires)
            port.set_timeout(Duration::from_millis(100))
                .map_err(io::Error::other)?;
            match port.read(&mut self.buffer) {
                Ok(0) => {
                    return Err(io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        "the port was closed",
                    ))
                }
                Ok(n) => self.pending = (0, n),
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
    }

    /// Pushes the pending bytes into frames; true if `take` asked to stop.
    fn drain(&mut self, take: &mut dyn FnMut(Incoming) -> bool) -> bool {
        while self.pending.0 < self.pending.1 {
            let byte = self.buffer[self.pending.0];
            self.pending.0 += 1;
            let incoming = match self.frames.push(byte) {
                None => continue,
                Some(Ok(payload)) => match Message::decode(payload) {
                    Ok((counter, message)) => Incoming::Message(counter, message),
                    Err(_) => Incoming::Damaged,
                },
                Some(Err(_)) => Incoming::Damaged,
            };
            if take(incoming) {
                return true;
            }
        }
        false
    }
}
