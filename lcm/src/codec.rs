//! LCM's wire format: big-endian primitives, strings as an `int32` length (counting the NUL),
//! the bytes and a NUL, arrays as their elements in order, booleans as one byte.
//!
//! The decoder never trusts a length: every read is bounds-checked, and an array is allocated
//! only after checking that the remaining bytes can hold that many of its smallest elements.
//! Malformed input gives an error, never a panic.
//!
//! Every function the generated code calls per field is `#[inline]`: the generated types live
//! in another crate, and without it each field would cost a call that cannot be optimised
//! across. The error paths are out of line (`#[cold]`), so that the inlined code stays small.

use crate::error::{Error, Result};

mod sealed {
    /// Keeps [`super::Scalar`] implemented only for LCM's fixed-size primitives.
    pub trait Sealed {}
}

/// An LCM primitive of fixed size on the wire (every primitive but `string`, and the
/// fingerprint's `u64`): arrays of it are read and written in bulk, with one bounds check for
/// the whole array.
pub trait Scalar: Copy + Default + sealed::Sealed {
    /// Its size on the wire, in bytes.
    const SIZE: usize;
    /// Its big-endian bytes, at the start of `out` (which has at least [`Self::SIZE`] bytes).
    fn put(self, out: &mut [u8]);
    /// The value whose big-endian bytes start `b` (which has at least [`Self::SIZE`] bytes).
    fn get(b: &[u8]) -> Self;
}

macro_rules! scalar_be {
    ($($t:ty),*) => {$(
        impl sealed::Sealed for $t {}
        impl Scalar for $t {
            const SIZE: usize = std::mem::size_of::<$t>();
            #[inline]
            fn put(self, out: &mut [u8]) {
                out[..Self::SIZE].copy_from_slice(&self.to_be_bytes());
            }
            #[inline]
            fn get(b: &[u8]) -> Self {
                let mut a = [0u8; std::mem::size_of::<$t>()];
                a.copy_from_slice(&b[..Self::SIZE]);
                <$t>::from_be_bytes(a)
            }
        }
    )*};
}
// `u64` is not an LCM type, but the fingerprint that starts every message is one.
scalar_be!(i8, i16, i32, i64, u8, f32, f64, u64);

impl sealed::Sealed for bool {}
impl Scalar for bool {
    const SIZE: usize = 1;
    #[inline]
    fn put(self, out: &mut [u8]) {
        out[0] = self as u8;
    }
    /// Any non-zero byte is true, as in LCM's C decoder.
    #[inline]
    fn get(b: &[u8]) -> Self {
        b[0] != 0
    }
}

/// Writes values in LCM's wire format, appending to a byte vector.
///
/// [`crate::Message::encode_into`] hands it a vector whose capacity is reused from one message
/// to the next and reserved up front for the exact encoded size, so that encoding allocates at
/// most once.
#[derive(Debug, Default)]
pub struct Encoder {
    buf: Vec<u8>,
}

impl Encoder {
    /// An encoder with room for `capacity` bytes.
    #[inline]
    pub fn with_capacity(capacity: usize) -> Encoder {
        Encoder {
            buf: Vec::with_capacity(capacity),
        }
    }

    /// An encoder that appends to `buf`, keeping its contents and its capacity.
    #[inline]
    pub fn from_vec(buf: Vec<u8>) -> Encoder {
        Encoder { buf }
    }

    /// Makes room for at least `additional` more bytes.
    #[inline]
    pub fn reserve(&mut self, additional: usize) {
        self.buf.reserve(additional);
    }

    /// The bytes written so far.
    #[inline]
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    /// Writes an `int8_t`.
    #[inline]
    pub fn write_i8(&mut self, v: i8) {
        self.buf.push(v as u8);
    }
    /// Writes an `int16_t`.
    #[inline]
    pub fn write_i16(&mut self, v: i16) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes an `int32_t`.
    #[inline]
    pub fn write_i32(&mut self, v: i32) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes an `int64_t`.
    #[inline]
    pub fn write_i64(&mut self, v: i64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes the fingerprint that starts every message (an unsigned 64-bit value).
    #[inline]
    pub fn write_u64(&mut self, v: u64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes a `byte`.
    #[inline]
    pub fn write_u8(&mut self, v: u8) {
        self.buf.push(v);
    }
    /// Writes a `float`.
    #[inline]
    pub fn write_f32(&mut self, v: f32) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes a `double`.
    #[inline]
    pub fn write_f64(&mut self, v: f64) {
        self.buf.extend_from_slice(&v.to_be_bytes());
    }
    /// Writes a `boolean`.
    #[inline]
    pub fn write_bool(&mut self, v: bool) {
        self.buf.push(v as u8);
    }

    /// Writes an array of a fixed-size primitive: its elements in order, in one pass over one
    /// reserved stretch of the buffer.
    #[inline]
    pub fn write_scalars<T: Scalar>(&mut self, v: &[T]) {
        let start = self.buf.len();
        // Zero-filled first, then overwritten: a loop over exact-size chunks with no capacity
        // check per element, which the compiler turns into byte swaps in bulk.
        self.buf.resize(start + v.len() * T::SIZE, 0);
        for (out, x) in self.buf[start..].chunks_exact_mut(T::SIZE).zip(v) {
            x.put(out);
        }
    }

    /// Writes a `string`; `field` names it in the error if it is too long for LCM.
    #[inline]
    pub fn write_string(&mut self, v: &str, field: &'static str) -> Result<()> {
        let Ok(len) = i32::try_from(v.len() + 1) else {
            return Err(string_too_long(field, v.len()));
        };
        self.write_i32(len);
        self.buf.extend_from_slice(v.as_bytes());
        self.buf.push(0);
        Ok(())
    }
}

#[cold]
fn string_too_long(field: &'static str, len: usize) -> Error {
    Error::Unencodable {
        field,
        what: format!("string of {len} bytes is too long for LCM"),
    }
}

/// The encoded size of a `string` member holding `s`: its length, its bytes and its NUL.
#[inline]
pub fn string_size(s: &str) -> usize {
    4 + s.len() + 1
}

/// Checks that an array has the length its size member gives.
#[inline]
pub fn check_len(field: &'static str, size: i64, actual: usize) -> Result<()> {
    match usize::try_from(size) {
        Ok(expected) if expected == actual => Ok(()),
        _ => Err(len_mismatch(field, size, actual)),
    }
}

#[cold]
fn len_mismatch(field: &'static str, size: i64, actual: usize) -> Error {
    match usize::try_from(size) {
        Ok(expected) => Error::LengthMismatch {
            field,
            expected,
            actual,
        },
        Err(_) => Error::InvalidLength {
            field,
            value: size,
            offset: 0,
        },
    }
}

/// Reads values in LCM's wire format from a byte slice.
#[derive(Debug)]
pub struct Decoder<'a> {
    /// The bytes not read yet: keeping the rest (rather than the whole buffer and an offset)
    /// makes each read one length comparison, with no second bounds check to slice it.
    rest: &'a [u8],
    /// The length of the whole buffer, for offsets in errors.
    len: usize,
}

macro_rules! read_be {
    ($name:ident, $t:ty, $doc:expr) => {
        #[doc = $doc]
        #[inline]
        pub fn $name(&mut self) -> Result<$t> {
            Ok(<$t as Scalar>::get(self.take(<$t as Scalar>::SIZE)?))
        }
    };
}

impl<'a> Decoder<'a> {
    /// A decoder at the start of `buf`.
    #[inline]
    pub fn new(buf: &'a [u8]) -> Decoder<'a> {
        Decoder {
            rest: buf,
            len: buf.len(),
        }
    }

    /// Bytes not read yet.
    #[inline]
    pub fn remaining(&self) -> usize {
        self.rest.len()
    }

    /// The offset of the next byte.
    #[inline]
    pub fn position(&self) -> usize {
        self.len - self.rest.len()
    }

    /// The next `n` bytes, or an error if fewer are left.
    #[inline]
    fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if n > self.rest.len() {
            return Err(self.truncated(n));
        }
        let (s, rest) = self.rest.split_at(n);
        self.rest = rest;
        Ok(s)
    }

    #[cold]
    fn truncated(&self, needed: usize) -> Error {
        Error::Truncated {
            needed,
            offset: self.position(),
            remaining: self.remaining(),
        }
    }

    read_be!(read_i16, i16, "Reads an `int16_t`.");
    read_be!(read_i32, i32, "Reads an `int32_t`.");
    read_be!(read_i64, i64, "Reads an `int64_t`.");
    read_be!(read_u64, u64, "Reads the fingerprint (unsigned 64 bits).");
    read_be!(read_f32, f32, "Reads a `float`.");
    read_be!(read_f64, f64, "Reads a `double`.");
    read_be!(read_i8, i8, "Reads an `int8_t`.");
    read_be!(read_u8, u8, "Reads a `byte`.");
    read_be!(
        read_bool,
        bool,
        "Reads a `boolean`: any non-zero byte is true, as in LCM's C decoder."
    );

    /// Reads a constant-size array of `N` fixed-size primitives, checking once that the
    /// buffer holds all of them (the error is that of [`Decoder::fixed_len`]).
    #[inline]
    pub fn read_scalar_array<T: Scalar, const N: usize>(&mut self) -> Result<[T; N]> {
        let bytes = self.take(N * T::SIZE)?;
        let mut a = [T::default(); N];
        for (x, b) in a.iter_mut().zip(bytes.chunks_exact(T::SIZE)) {
            *x = T::get(b);
        }
        Ok(a)
    }

    /// Reads `n` fixed-size primitives into a vector, checking once that the buffer holds all
    /// of them; `n` comes from [`Decoder::array_len`] or [`Decoder::fixed_len`], which give
    /// the errors the generated code reports.
    #[inline]
    pub fn read_scalar_vec<T: Scalar>(&mut self, n: usize) -> Result<Vec<T>> {
        let Some(size) = n.checked_mul(T::SIZE) else {
            return Err(self.truncated(usize::MAX));
        };
        let bytes = self.take(size)?;
        // An exact-size iterator: one allocation, of the right size, filled in one pass.
        Ok(bytes.chunks_exact(T::SIZE).map(T::get).collect())
    }

    /// Reads `n` fixed-size primitives into `out`, replacing what it held but keeping its
    /// capacity (for [`crate::Message::decode_into`]); checks as [`Decoder::read_scalar_vec`].
    #[inline]
    pub fn read_scalar_vec_into<T: Scalar>(&mut self, out: &mut Vec<T>, n: usize) -> Result<()> {
        let Some(size) = n.checked_mul(T::SIZE) else {
            return Err(self.truncated(usize::MAX));
        };
        let bytes = self.take(size)?;
        let values = bytes.chunks_exact(T::SIZE).map(T::get);
        if out.capacity() >= n {
            out.clear();
            out.extend(values);
        } else {
            // Too small (a new value's empty vector, always): one allocation of exactly `n`,
            // directly, rather than through the vector's growth path.
            *out = values.collect();
        }
        Ok(())
    }

    /// Reads a `string` without copying it: the text, borrowed from the buffer, checked to be
    /// UTF-8 (once) and to end with its NUL; `field` names it in errors.
    #[inline]
    pub fn read_str(&mut self, field: &'static str) -> Result<&'a str> {
        let at = self.position();
        let len = self.read_i32()?;
        // The length counts the NUL, so it is at least 1.
        let Some(len) = usize::try_from(len).ok().filter(|&n| n > 0) else {
            return Err(invalid_length(field, len.into(), at));
        };
        let start = self.position();
        let bytes = self.take(len)?;
        let (text, nul) = bytes.split_at(len - 1);
        if nul != [0] {
            return Err(missing_nul(field, start));
        }
        // Nearly every string on our channels is ASCII (names, ids): that check is inlined,
        // word by word, where `from_utf8` is a call per string (about a tenth of a decode).
        if is_ascii(text) {
            // SAFETY: ASCII bytes are valid UTF-8, as just checked.
            return Ok(unsafe { std::str::from_utf8_unchecked(text) });
        }
        std::str::from_utf8(text).map_err(|_| invalid_utf8(field, start))
    }

    /// Reads a `string`; `field` names it in errors. The text is checked once (by
    /// [`Decoder::read_str`]) and copied once; an empty string allocates nothing.
    #[inline]
    pub fn read_string(&mut self, field: &'static str) -> Result<String> {
        self.read_str(field).map(String::from)
    }

    /// Reads a `string` into `out`, replacing what it held but keeping its capacity (for
    /// [`crate::Message::decode_into`]); checks as [`Decoder::read_str`]. On error `out` is
    /// left as it was.
    #[inline]
    pub fn read_string_into(&mut self, out: &mut String, field: &'static str) -> Result<()> {
        let s = self.read_str(field)?;
        if out.capacity() >= s.len() {
            out.clear();
            out.push_str(s);
        } else {
            // Too small (a new value's empty string, always): a fresh allocation of exactly
            // the length, without `push_str`'s copy of the old contents and amortised growth.
            *out = String::from(s);
        }
        Ok(())
    }

    /// Turns the value of an array's size member into a length, and checks that the rest of
    /// the buffer can hold that many elements of at least `elem_min_size` bytes each.
    #[inline]
    pub fn array_len(&self, field: &'static str, size: i64, elem_min_size: usize) -> Result<usize> {
        match usize::try_from(size) {
            Ok(n) if n.saturating_mul(elem_min_size) <= self.remaining() => Ok(n),
            _ => Err(self.bad_array_len(field, size, elem_min_size)),
        }
    }

    #[cold]
    fn bad_array_len(&self, field: &'static str, size: i64, elem_min_size: usize) -> Error {
        match usize::try_from(size) {
            Err(_) => invalid_length(field, size, self.position()),
            Ok(n) => Error::LengthExceedsBuffer {
                field,
                value: n,
                needed: n.saturating_mul(elem_min_size),
                remaining: self.remaining(),
                offset: self.position(),
            },
        }
    }

    /// Checks that the rest of the buffer can hold a constant-size array of `n` elements of
    /// at least `elem_min_size` bytes each, and returns `n`.
    #[inline]
    pub fn fixed_len(&self, n: usize, elem_min_size: usize) -> Result<usize> {
        let needed = n.saturating_mul(elem_min_size);
        if needed > self.remaining() {
            return Err(self.truncated(needed));
        }
        Ok(n)
    }

    /// Makes room in `v` for `n` elements in all, as [`Decoder::vec_for`] would: never more
    /// than the remaining bytes could hold.
    #[inline]
    pub fn reserve_for<T>(&self, v: &mut Vec<T>, n: usize, elem_min_size: usize) {
        let cap = self
            .remaining()
            .checked_div(elem_min_size)
            .map_or(0, |fits| n.min(fits));
        if v.capacity() == 0 {
            // A new value's empty vector: allocated directly, as `vec_for` does (cheaper than
            // the growth path of `reserve_exact`).
            *v = Vec::with_capacity(cap);
        } else {
            v.reserve_exact(cap.saturating_sub(v.len()));
        }
    }

    /// A vector for `n` elements, whose capacity never exceeds what the remaining bytes could
    /// hold (elements of zero minimum size get no head start).
    #[inline]
    pub fn vec_for<T>(&self, n: usize, elem_min_size: usize) -> Vec<T> {
        let cap = self
            .remaining()
            .checked_div(elem_min_size)
            .map_or(0, |fits| n.min(fits));
        Vec::with_capacity(cap)
    }
}

/// Whether `b` is ASCII: `<[u8]>::is_ascii`, with the short strings that names and ids are
/// checked in two overlapping loads instead of byte by byte.
#[inline]
fn is_ascii(b: &[u8]) -> bool {
    let n = b.len();
    if (8..=16).contains(&n) {
        if let (Ok(head), Ok(tail)) = (<[u8; 8]>::try_from(&b[..8]), b[n - 8..].try_into()) {
            let (head, tail) = (u64::from_ne_bytes(head), u64::from_ne_bytes(tail));
            return (head | tail) & 0x8080_8080_8080_8080 == 0;
        }
    } else if (4..8).contains(&n) {
        if let (Ok(head), Ok(tail)) = (<[u8; 4]>::try_from(&b[..4]), b[n - 4..].try_into()) {
            let (head, tail) = (u32::from_ne_bytes(head), u32::from_ne_bytes(tail));
            return (head | tail) & 0x8080_8080 == 0;
        }
    }
    b.is_ascii()
}

#[cold]
fn invalid_length(field: &'static str, value: i64, offset: usize) -> Error {
    Error::InvalidLength {
        field,
        value,
        offset,
    }
}

#[cold]
fn missing_nul(field: &'static str, offset: usize) -> Error {
    Error::MissingNul { field, offset }
}

#[cold]
fn invalid_utf8(field: &'static str, offset: usize) -> Error {
    Error::InvalidUtf8 { field, offset }
}

/// Turns a vector of exactly `N` decoded elements into an array.
///
/// The generated decoders no longer use it (they fill arrays in place); it stays for code
/// written against the earlier generator.
pub fn into_array<T, const N: usize>(v: Vec<T>) -> [T; N] {
    match v.try_into() {
        Ok(a) => a,
        // The generated decoders push exactly N elements before calling this.
        Err(v) => unreachable!("decoded {} elements for an array of {N}", v.len()),
    }
}
