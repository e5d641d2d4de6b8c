//! The trait every generated LCM type implements, and the type registry used by tools.

use crate::codec::{Decoder, Encoder};
use crate::error::{Error, Result};
use crate::schema::{Described, Schema};

/// An LCM message type: generated from a `.lcm` struct by `lcmgen`.
pub trait Message: Sized {
    /// The LCM name, `package.name` (e.g. `grasp.pose_t`).
    const TYPE_NAME: &'static str;
    /// The fingerprint that starts every encoded message, as `lcm-gen` computes it.
    const FINGERPRINT: u64;
    /// The fewest bytes the body of a value takes (without the fingerprint).
    const MIN_ENCODED_SIZE: usize;

    /// Writes the body (no fingerprint), as a nested member is written.
    fn encode_body(&self, enc: &mut Encoder) -> Result<()>;
    /// Reads a body (no fingerprint).
    fn decode_body(dec: &mut Decoder<'_>) -> Result<Self>;

    /// The number of bytes [`Message::encode_body`] writes for this value, which encoding
    /// reserves up front so that it allocates once.
    ///
    /// The generated types compute it exactly (for a value that encodes: one whose arrays
    /// have the lengths their size members give). This default, for implementations that do
    /// not, is [`Message::MIN_ENCODED_SIZE`]: a lower bound, still correct as a capacity hint.
    fn encoded_body_size(&self) -> usize {
        Self::MIN_ENCODED_SIZE
    }

    /// The number of bytes [`Message::encode`] gives: the fingerprint and the body.
    fn encoded_size(&self) -> usize {
        8 + self.encoded_body_size()
    }

    /// Encodes a whole message (fingerprint, then body) into `buf`, replacing what it held.
    ///
    /// `buf`'s capacity is kept, so that a publisher reusing one buffer allocates nothing once
    /// it is large enough. On error `buf` is left empty (never holding a partial message).
    fn encode_into(&self, buf: &mut Vec<u8>) -> Result<()> {
        buf.clear();
        // The encoder owns its vector; moving `buf`'s in and out again keeps its capacity.
        let mut enc = Encoder::from_vec(std::mem::take(buf));
        enc.reserve(self.encoded_size());
        enc.write_u64(Self::FINGERPRINT);
        let written = self.encode_body(&mut enc);
        *buf = enc.into_bytes();
        if written.is_err() {
            buf.clear();
        }
        written
    }

    /// Encodes a whole message: fingerprint, then body, in one allocation of the exact size.
    fn encode(&self) -> Result<Vec<u8>> {
        let mut buf = Vec::new();
        self.encode_into(&mut buf)?;
        Ok(buf)
    }

    /// Decodes a whole message, checking the fingerprint and that nothing is left over.
    fn decode(data: &[u8]) -> Result<Self> {
        let mut dec = Decoder::new(data);
        check_fingerprint::<Self>(&mut dec)?;
        let msg = Self::decode_body(&mut dec)?;
        check_end::<Self>(&dec)?;
        Ok(msg)
    }

    /// Reads a body (no fingerprint) into `self`, reusing the strings and vectors it holds.
    ///
    /// The generated types decode in place; this default, for implementations that do not,
    /// decodes a new value. On error `self` holds a mix of old and new values (each of them a
    /// valid value of its field, but the whole not a message that was sent).
    fn decode_body_into(&mut self, dec: &mut Decoder<'_>) -> Result<()> {
        *self = Self::decode_body(dec)?;
        Ok(())
    }

    /// Decodes a whole message into `self`, with the checks of [`Message::decode`], reusing
    /// the strings and vectors `self` holds: a subscriber that decodes every message into the
    /// same value allocates nothing once its strings and arrays are long enough.
    ///
    /// On error `self` is not a message that was sent (see [`Message::decode_body_into`]).
    fn decode_into(&mut self, data: &[u8]) -> Result<()> {
        let mut dec = Decoder::new(data);
        check_fingerprint::<Self>(&mut dec)?;
        self.decode_body_into(&mut dec)?;
        check_end::<Self>(&dec)
    }
}

/// Reads the fingerprint that starts a message of type `M`, and checks it.
fn check_fingerprint<M: Message>(dec: &mut Decoder<'_>) -> Result<()> {
    let found = dec.read_u64()?;
    if found != M::FINGERPRINT {
        return Err(Error::WrongFingerprint {
            type_name: M::TYPE_NAME,
            expected: M::FINGERPRINT,
            found,
        });
    }
    Ok(())
}

/// Checks that a message of type `M` took all of its bytes.
fn check_end<M: Message>(dec: &Decoder<'_>) -> Result<()> {
    if dec.remaining() != 0 {
        return Err(Error::TrailingBytes {
            type_name: M::TYPE_NAME,
            extra: dec.remaining(),
        });
    }
    Ok(())
}

/// The fingerprint at the start of an encoded message, if it has eight bytes.
pub fn fingerprint_of(data: &[u8]) -> Option<u64> {
    let head: [u8; 8] = data.get(..8)?.try_into().ok()?;
    Some(u64::from_be_bytes(head))
}

/// What tools need to know of a type without knowing it at compile time.
#[derive(Debug, Clone, Copy)]
pub struct TypeInfo {
    /// `package.name`.
    pub name: &'static str,
    /// The fingerprint.
    pub fingerprint: u64,
    /// Decodes a whole message into JSON (fields under their `.lcm` names; non-finite numbers
    /// as the strings of [`crate::json`]).
    pub decode_json: fn(&[u8]) -> Result<serde_json::Value>,
    /// Encodes a whole message from JSON (as `decode_json` writes it).
    pub encode_json: fn(serde_json::Value) -> Result<Vec<u8>>,
    /// The type's members and constants.
    pub schema: fn() -> &'static Schema,
}

impl TypeInfo {
    /// The registry entry of `M`.
    pub const fn of<M>() -> TypeInfo
    where
        M: Message + Described + serde::Serialize + serde::de::DeserializeOwned,
    {
        TypeInfo {
            name: M::TYPE_NAME,
            fingerprint: M::FINGERPRINT,
            decode_json: decode_json::<M>,
            encode_json: encode_json::<M>,
            schema: M::schema,
        }
    }
}

fn decode_json<M: Message + serde::Serialize>(data: &[u8]) -> Result<serde_json::Value> {
    let msg = M::decode(data)?;
    crate::json::to_value(&msg).map_err(|source| Error::Json {
        type_name: M::TYPE_NAME,
        source,
    })
}

fn encode_json<M: Message + serde::de::DeserializeOwned>(v: serde_json::Value) -> Result<Vec<u8>> {
    let msg: M = crate::json::from_value(v).map_err(|source| Error::Json {
        type_name: M::TYPE_NAME,
        source,
    })?;
    msg.encode()
}

/// A set of types that tools look up by name or by fingerprint.
#[derive(Debug, Clone, Copy)]
pub struct Registry {
    types: &'static [TypeInfo],
}

impl Registry {
    /// A registry of the given types.
    pub const fn new(types: &'static [TypeInfo]) -> Registry {
        Registry { types }
    }

    /// Every type.
    pub fn types(&self) -> &'static [TypeInfo] {
        self.types
    }

    /// The type with this fingerprint.
    pub fn by_fingerprint(&self, fingerprint: u64) -> Option<&'static TypeInfo> {
        self.types.iter().find(|t| t.fingerprint == fingerprint)
    }

    /// The type with this name (`package.name`).
    pub fn by_name(&self, name: &str) -> Option<&'static TypeInfo> {
        self.types.iter().find(|t| t.name == name)
    }

    /// The type an encoded message claims to be, by its fingerprint.
    pub fn identify(&self, data: &[u8]) -> Option<&'static TypeInfo> {
        fingerprint_of(data).and_then(|f| self.by_fingerprint(f))
    }
}
