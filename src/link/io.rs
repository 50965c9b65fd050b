//! Frames on a port: writing one message, reading until a deadline.
//!
//! Both ends keep one [`FrameReader`] per port and fixed buffers; nothing
//! here allocates.

use std::io;
use std::time::{Duration, Instant};

use serialport::SerialPort;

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
        port: &mut dyn SerialPort,
        deadline: Instant,
        take: &mut dyn FnMut(Incoming) -> bool,
    ) -> io::Result<Ended> {
        loop {
            if self.drain(take) {
                return Ok(Ended::Taken);
            }
            let now = Instant::now();
            let wait = deadline.saturating_duration_since(now);
            port.set_timeout(wait.max(Duration::from_micros(1)))
                .map_err(io::Error::other)?;
            match port.read(&mut self.buffer) {
                Ok(0) => {
                    return Err(io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        "the port was closed",
                    ))
                }
                Ok(n) => self.pending = (0, n),
                Err(e) if e.kind() == io::ErrorKind::TimedOut => {
                    if Instant::now() >= deadline {
                        return Ok(Ended::Deadline);
                    }
                }
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
            if wait.is_zero() && self.pending.0 == self.pending.1 {
                return Ok(Ended::Deadline);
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
