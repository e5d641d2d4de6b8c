//! LCM's wire format: big-endian primitives, strings as an `int32` length (counting the NUL),
//! the bytes and a NUL, arrays as their elements in order, booleans as one byte.
//!
//! The decoder never trusts a length: every read is bounds-checked, and an array is allocated
//! only after checking that the remaining bytes can hold that many of its smallest elements.

use crate::error::{Error, Result};

/// Writes values in LCM's wire format.
#[derive(Debug, Default)]
pub struct Encoder {
    buf: Vec<u8>,
}

impl Encoder {
    /// An encoder with room for `capacity` bytes.
    pub fn with_capacity(capacity: usize) -> Encoder {
        Encoder {
            buf: Vec::with_capacity(capacity),
        }
    }

    /// The bytes written so far.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Writes an `int8_t`.
    pub fn write_i8(&mut self, v: i8) {
        self.buf.push(v as u8);
    }
    /// Writes an `int16_t`.
    pub fn write_i16(&mut self, v: i16) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes an `int32_t`.
    pub fn write_i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes an `int64_t`.
    pub fn write_i64(&mut self, v: i64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes the fingerprint that starts every message (an unsigned 64-bit value).
    pub fn write_u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes a `byte`.
    pub fn write_u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// Writes a `float`.
    pub fn write_f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes a `double`.
    pub fn write_f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes a `boolean`.
    pub fn write_bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }
    /// Writes a `string`; `field` names it in the error if it is too long for LCM.
    pub fn write_string(&mut self, v: &str, field: &'static str) -> Result<()> {
        let len = i32::try_from(v.len() + 1).map_err(|_| Error::Unencodable {
            field,
            what: format!("string of {} bytes is too long for LCM", v.len()),
        })?;
        self.write_i32(len);
        self.buf.extend_from_slice(v.as_bytes());
        self.buf.push(0);
        Ok(())
    }
}

/// Checks that an array has the length its size member gives, and returns that length.
pub fn check_len(field: &'static str, size: i64, actual: usize) -> Result<()> {
    let expected = usize::try_from(size).map_err(|_| Error::InvalidLength {
        field,
        value: size,
        offset: 0,
    })?;
    if expected != actual {
        return Err(Error::LengthMismatch {
            field,
            expected,
            actual,
        });
    }
    Ok(())
}

/// Reads values in LCM's wire format from a byte slice.
#[derive(Debug)]
pub struct Decoder<'a> {
    buf: &'a [u8],
    pos: usize,
}

macro_rules! read_be {
    ($name:ident, $t:ty, $n:expr, $doc:expr) => {
        #[doc = $doc]
        pub fn $name(&mut self) -> Result<$t> {
            let b = self.take($n)?;
            let mut a = [0u8; $n];
            a.copy_from_slice(b);
            Ok(<$t>::from_be_bytes(a))
        }
    };
}

impl<'a> Decoder<'a> {
    /// A decoder at the start of `buf`.
    pub fn new(buf: &'a [u8]) -> Decoder<'a> {
        Decoder { buf, pos: 0 }
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// The offset of the next byte.
    pub fn position(&self) -> usize {
        self.pos
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.remaining() < n {
            return Err(Error::Truncated {
                needed: n,
                offset: self.pos,
                remaining: self.remaining(),
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    read_be!(read_i16, i16, 2, "Reads an `int16_t`.");
    read_be!(read_i32, i32, 4, "Reads an `int32_t`.");
    read_be!(read_i64, i64, 8, "Reads an `int64_t`.");
    read_be!(
        read_u64,
        u64,
        8,
        "Reads the fingerprint (unsigned 64 bits)."
    );
    read_be!(read_f32, f32, 4, "Reads a `float`.");
    read_be!(read_f64, f64, 8, "Reads a `double`.");

    /// Reads an `int8_t`.
    pub fn read_i8(&mut self) -> Result<i8> {
        Ok(self.take(1)?[0] as i8)
    }
    /// Reads a `byte`.
    pub fn read_u8(&mut self) -> Result<u8> {
        Ok(self.take(1)?[0])
    }
    /// Reads a `boolean`: any non-zero byte is true, as in LCM's C decoder.
    pub fn read_bool(&mut self) -> Result<bool> {
        Ok(self.take(1)?[0] != 0)
    }

    /// Reads a `string`; `field` names it in errors.
    pub fn read_string(&mut self, field: &'static str) -> Result<String> {
        let at = self.pos;
        let len = self.read_i32()?;
        if len <= 0 {
            return Err(Error::InvalidLength {
                field,
                value: len.into(),
                offset: at,
            });
        }
        let start = self.pos;
        let bytes = self.take(len as usize)?;
        let (nul, text) = bytes.split_last().expect("len > 0");
        if *nul != 0 {
            return Err(Error::MissingNul {
                field,
                offset: start,
            });
        }
        match std::str::from_utf8(text) {
            Ok(s) => Ok(s.to_string()),
            Err(_) => Err(Error::InvalidUtf8 {
                field,
                offset: start,
            }),
        }
    }

    /// Turns the value of an array's size member into a length, and checks that the rest of
    /// the buffer can hold that many elements of at least `elem_min_size` bytes each.
    pub fn array_len(&self, field: &'static str, size: i64, elem_min_size: usize) -> Result<usize> {
        let n = usize::try_from(size).map_err(|_| Error::InvalidLength {
            field,
            value: size,
            offset: self.pos,
        })?;
        let needed = n.saturating_mul(elem_min_size);
        if needed > self.remaining() {
            return Err(Error::LengthExceedsBuffer {
                field,
                value: n,
                needed,
                remaining: self.remaining(),
                offset: self.pos,
            });
        }
        Ok(n)
    }

    /// Checks that the rest of the buffer can hold a constant-size array of `n` elements of
    /// at least `elem_min_size` bytes each, and returns `n`.
    pub fn fixed_len(&self, n: usize, elem_min_size: usize) -> Result<usize> {
        let needed = n.saturating_mul(elem_min_size);
        if needed > self.remaining() {
            return Err(Error::Truncated {
                needed,
                offset: self.pos,
                remaining: self.remaining(),
            });
        }
        Ok(n)
    }

    /// A vector for `n` elements, whose capacity never exceeds what the remaining bytes could
    /// hold (elements of zero minimum size get no head start).
    pub fn vec_for<T>(&self, n: usize, elem_min_size: usize) -> Vec<T> {
        let cap = self
            .remaining()
            .checked_div(elem_min_size)
            .map_or(0, |fits| n.min(fits));
        Vec::with_capacity(cap)
    }
}

/// Turns a vector of exactly `N` decoded elements into an array.
pub fn into_array<T, const N: usize>(v: Vec<T>) -> [T; N] {
    match v.try_into() {
        Ok(a) => a,
        // The generated decoders push exactly N elements before calling this.
        Err(v) => unreachable!("decoded {} elements for an array of {N}", v.len()),
    }
}
