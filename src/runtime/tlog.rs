//! `.tlog` recording: each packet is an 8-byte big-endian timestamp (µs since the Unix epoch)
//! followed by the raw MAVLink frame, the format pymavlink's `mavlogdump.py` and
//! QGroundControl read.

use std::io::{self, Write};

/// Writes packets to a `.tlog` stream.
#[derive(Debug)]
pub struct TlogWriter<W: Write> {
    out: W,
    /// Unix time (µs) that simulated time zero maps to.
    epoch_unix_us: u64,
}

impl<W: Write> TlogWriter<W> {
    /// A writer whose timestamps are `epoch_unix_us + simulated µs`.
    pub fn new(out: W, epoch_unix_us: u64) -> Self {
        Self { out, epoch_unix_us }
    }

    /// Records one frame at simulated time `sim_us`.
    ///
    /// # Errors
    /// Any write error.
    pub fn record(&mut self, sim_us: u64, frame: &[u8]) -> io::Result<()> {
        self.out.write_all(&(self.epoch_unix_us + sim_us).to_be_bytes())?;
        self.out.write_all(frame)
    }

    /// Flushes buffered packets.
    ///
    /// # Errors
    /// Any write error.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_big_endian_stamp_then_frame() {
        let mut buf = Vec::new();
        let mut w = TlogWriter::new(&mut buf, 1_000);
        w.record(5, &[0xFD, 1, 2]).expect("write");
        assert_eq!(buf, vec![0, 0, 0, 0, 0, 0, 0x03, 0xED, 0xFD, 1, 2]);
    }
}
