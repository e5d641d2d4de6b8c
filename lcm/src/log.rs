//! LCM log files, as `lcm-logger` writes them and `lcm-logplayer` plays them.
//!
//! A log is a sequence of events, each: the sync word `0xEDA1DA01`, the event number
//! (`int64`), the receive time in microseconds (`int64`), the channel name's length and the
//! data's length (`int32` each), the channel name (no NUL), and the data; all big-endian.
//!
//! The reader checks every length against the bytes the file still has before allocating,
//! and reports a corrupt or truncated event with its offset instead of guessing.

use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Write};
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// The word that starts every event.
pub const SYNC_WORD: u32 = 0xEDA1_DA01;
/// The longest channel name accepted when reading (LCM itself allows 63 bytes).
pub const MAX_CHANNEL_LEN: usize = 1024;
const HEADER_LEN: u64 = 4 + 8 + 8 + 4 + 4;

/// One event of a log.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogEvent {
    /// The event's number in the log (`lcm-logger` counts from 0).
    pub event_number: i64,
    /// Receive time, microseconds since the epoch.
    pub utime: i64,
    /// The channel.
    pub channel: String,
    /// The encoded message.
    pub data: Vec<u8>,
}

/// Reads the events of a log file in order.
#[derive(Debug)]
pub struct LogReader {
    path: PathBuf,
    file: BufReader<File>,
    offset: u64,
    len: u64,
    failed: bool,
}

impl LogReader {
    /// Opens a log file.
    pub fn open(path: impl AsRef<Path>) -> Result<LogReader> {
        let path = path.as_ref().to_path_buf();
        let io = |source| Error::LogIo {
            path: path.clone(),
            source,
        };
        let file = File::open(&path).map_err(io)?;
        let len = file.metadata().map_err(io)?.len();
        Ok(LogReader {
            path,
            file: BufReader::new(file),
            offset: 0,
            len,
            failed: false,
        })
    }

    fn corrupt(&mut self, offset: u64, what: impl Into<String>) -> Error {
        self.failed = true;
        Error::LogCorrupt {
            path: self.path.clone(),
            offset,
            what: what.into(),
        }
    }

    fn read_exact(&mut self, buf: &mut [u8]) -> Result<()> {
        self.file.read_exact(buf).map_err(|source| Error::LogIo {
            path: self.path.clone(),
            source,
        })?;
        self.offset += buf.len() as u64;
        Ok(())
    }

    fn read_event(&mut self) -> Result<LogEvent> {
        let start = self.offset;
        let remaining = self.len - start;
        if remaining < HEADER_LEN {
            return Err(self.corrupt(start, format!("truncated event header ({remaining} bytes)")));
        }
        let mut h = [0u8; HEADER_LEN as usize];
        self.read_exact(&mut h)?;
        let word = |r: std::ops::Range<usize>| -> [u8; 8] {
            let mut a = [0u8; 8];
            a[8 - r.len()..].copy_from_slice(&h[r]);
            a
        };
        let sync = u64::from_be_bytes(word(0..4)) as u32;
        if sync != SYNC_WORD {
            return Err(self.corrupt(start, format!("bad sync word {sync:#010x}")));
        }
        let event_number = i64::from_be_bytes(word(4..12));
        let utime = i64::from_be_bytes(word(12..20));
        let channel_len = u64::from_be_bytes(word(20..24)) as u32 as i32;
        let data_len = u64::from_be_bytes(word(24..28)) as u32 as i32;
        if channel_len <= 0 || channel_len as usize > MAX_CHANNEL_LEN {
            return Err(self.corrupt(start, format!("invalid channel length {channel_len}")));
        }
        if data_len < 0 {
            return Err(self.corrupt(start, format!("negative data length {data_len}")));
        }
        let body = channel_len as u64 + data_len as u64;
        if body > self.len - self.offset {
            return Err(self.corrupt(
                start,
                format!(
                    "truncated event: needs {body} bytes after its header, the file has {}",
                    self.len - self.offset
                ),
            ));
        }
        let mut channel = vec![0u8; channel_len as usize];
        self.read_exact(&mut channel)?;
        let mut data = vec![0u8; data_len as usize];
        self.read_exact(&mut data)?;
        let channel = match String::from_utf8(channel) {
            Ok(c) => c,
            Err(_) => return Err(self.corrupt(start, "channel name is not UTF-8")),
        };
        Ok(LogEvent {
            event_number,
            utime,
            channel,
            data,
        })
    }
}

impl Iterator for LogReader {
    type Item = Result<LogEvent>;

    /// The next event; `None` at the end of the file, or after an error (a corrupt log is not
    /// resynchronised, so that nothing is silently skipped).
    fn next(&mut self) -> Option<Self::Item> {
        if self.failed || self.offset >= self.len {
            return None;
        }
        Some(self.read_event())
    }
}

/// Writes a log file that `lcm-logplayer` and `lcm-logger`'s readers accept.
#[derive(Debug)]
pub struct LogWriter {
    path: PathBuf,
    file: BufWriter<File>,
    next_event: i64,
}

impl LogWriter {
    /// Creates (or truncates) a log file.
    pub fn create(path: impl AsRef<Path>) -> Result<LogWriter> {
        let path = path.as_ref().to_path_buf();
        let file = File::create(&path).map_err(|source| Error::LogIo {
            path: path.clone(),
            source,
        })?;
        Ok(LogWriter {
            path,
            file: BufWriter::new(file),
            next_event: 0,
        })
    }

    /// Appends an event, numbered after the previous one.
    pub fn write(&mut self, utime: i64, channel: &str, data: &[u8]) -> Result<()> {
        let io = |path: &Path, source| Error::LogIo {
            path: path.to_path_buf(),
            source,
        };
        if channel.is_empty() || channel.len() > MAX_CHANNEL_LEN {
            return Err(Error::Unencodable {
                field: "channel",
                what: format!("channel name of {} bytes cannot be logged", channel.len()),
            });
        }
        let data_len = i32::try_from(data.len()).map_err(|_| Error::Unencodable {
            field: "data",
            what: format!("{} bytes is too large for a log event", data.len()),
        })?;
        let mut h = Vec::with_capacity(HEADER_LEN as usize + channel.len());
        h.extend_from_slice(&SYNC_WORD.to_be_bytes());
        h.extend_from_slice(&self.next_event.to_be_bytes());
        h.extend_from_slice(&utime.to_be_bytes());
        h.extend_from_slice(&(channel.len() as i32).to_be_bytes());
        h.extend_from_slice(&data_len.to_be_bytes());
        h.extend_from_slice(channel.as_bytes());
        self.file.write_all(&h).map_err(|e| io(&self.path, e))?;
        self.file.write_all(data).map_err(|e| io(&self.path, e))?;
        self.next_event += 1;
        Ok(())
    }

    /// Flushes everything to the file.
    pub fn finish(mut self) -> Result<()> {
        self.file.flush().map_err(|source| Error::LogIo {
            path: self.path.clone(),
            source,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corruption() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.lcmlog");
        let mut w = LogWriter::create(&p).unwrap();
        w.write(10, "A", b"hello").unwrap();
        w.write(20, "BB", b"").unwrap();
        w.finish().unwrap();
        let ev: Vec<_> = LogReader::open(&p).unwrap().collect::<Result<_>>().unwrap();
        assert_eq!(ev.len(), 2);
        assert_eq!(
            (ev[0].event_number, ev[0].utime, ev[0].channel.as_str()),
            (0, 10, "A")
        );
        assert_eq!(ev[0].data, b"hello");
        assert_eq!(
            (ev[1].event_number, ev[1].channel.as_str(), ev[1].data.len()),
            (1, "BB", 0)
        );

        let bytes = std::fs::read(&p).unwrap();
        // Every truncation gives the complete events before it, then one error.
        for cut in 1..bytes.len() {
            let q = dir.path().join("cut.lcmlog");
            std::fs::write(&q, &bytes[..cut]).unwrap();
            let items: Vec<_> = LogReader::open(&q).unwrap().collect();
            let first_event_len = 28 + 1 + 5;
            let ok = items.iter().filter(|r| r.is_ok()).count();
            assert_eq!(ok, usize::from(cut >= first_event_len), "cut {cut}");
            if cut != first_event_len {
                assert!(items.last().unwrap().is_err(), "cut {cut}");
            }
        }
        // A bad sync word, and a huge data length, are errors, not allocations.
        let mut bad = bytes.clone();
        bad[0] = 0;
        assert!(matches!(
            LogReader::open_bytes(&dir, &bad).next(),
            Some(Err(Error::LogCorrupt { .. }))
        ));
        let mut huge = bytes;
        huge[24..28].copy_from_slice(&i32::MAX.to_be_bytes());
        let e = LogReader::open_bytes(&dir, &huge)
            .next()
            .unwrap()
            .unwrap_err();
        assert!(e.to_string().contains("truncated event"), "{e}");
    }

    impl LogReader {
        fn open_bytes(dir: &tempfile::TempDir, bytes: &[u8]) -> LogReader {
            let p = dir.path().join("x.lcmlog");
            std::fs::write(&p, bytes).unwrap();
            LogReader::open(p).unwrap()
        }
    }
}
