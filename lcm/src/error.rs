//! The one error type of the `lcm` crate.

use std::path::PathBuf;

/// Everything that can go wrong encoding, decoding, or talking to LCM.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The message starts with another type's fingerprint.
    #[error("{type_name}: wrong fingerprint {found:#018x} (expected {expected:#018x})")]
    WrongFingerprint {
        /// The type being decoded.
        type_name: &'static str,
        /// Its fingerprint.
        expected: u64,
        /// The first eight bytes of the message.
        found: u64,
    },
    /// The buffer ended before the value did.
    #[error("truncated message: {needed} more bytes needed at offset {offset}, {remaining} left")]
    Truncated {
        /// Bytes the next value needs.
        needed: usize,
        /// Where the value starts.
        offset: usize,
        /// Bytes left in the buffer.
        remaining: usize,
    },
    /// A length on the wire (array size or string length) is negative or zero where that
    /// cannot be.
    #[error("{field}: invalid length {value} at offset {offset}")]
    InvalidLength {
        /// The member whose length it is.
        field: &'static str,
        /// The length read.
        value: i64,
        /// Where it was read.
        offset: usize,
    },
    /// An array length that the rest of the buffer cannot hold.
    #[error("{field}: length {value} needs at least {needed} bytes but only {remaining} are left (offset {offset})")]
    LengthExceedsBuffer {
        /// The member whose length it is.
        field: &'static str,
        /// The length read.
        value: usize,
        /// The fewest bytes that many elements take.
        needed: usize,
        /// Bytes left in the buffer.
        remaining: usize,
        /// Where the array starts.
        offset: usize,
    },
    /// A string on the wire does not end with its NUL byte.
    #[error("{field}: string at offset {offset} does not end with NUL")]
    MissingNul {
        /// The string member.
        field: &'static str,
        /// Where the string's bytes start.
        offset: usize,
    },
    /// A string on the wire is not UTF-8.
    #[error("{field}: string at offset {offset} is not valid UTF-8")]
    InvalidUtf8 {
        /// The string member.
        field: &'static str,
        /// Where the string's bytes start.
        offset: usize,
    },
    /// Bytes left over after a complete message.
    #[error("{type_name}: {extra} bytes left after the end of the message")]
    TrailingBytes {
        /// The type decoded.
        type_name: &'static str,
        /// How many bytes were left.
        extra: usize,
    },
    /// An enum value that the enum does not define.
    #[error("{type_name}: unknown enum value {value}")]
    UnknownEnumValue {
        /// The enum type.
        type_name: &'static str,
        /// The value read.
        value: i32,
    },
    /// A variable-length array whose length differs from its size member.
    #[error("{field}: has {actual} elements but its size member says {expected}")]
    LengthMismatch {
        /// The array member.
        field: &'static str,
        /// The length its size member gives.
        expected: usize,
        /// The array's actual length.
        actual: usize,
    },
    /// A value too large for the wire (a string or array longer than the size type holds).
    #[error("{field}: {what}")]
    Unencodable {
        /// The member.
        field: &'static str,
        /// Why.
        what: String,
    },
    /// JSON that does not describe a value of the type.
    #[error("{type_name}: invalid JSON: {source}")]
    Json {
        /// The type.
        type_name: &'static str,
        /// serde_json's error.
        source: serde_json::Error,
    },
    /// No type with that name or fingerprint is known.
    #[error("unknown message type {0}")]
    UnknownType(String),
    /// `lcm_create` failed.
    #[error("cannot open LCM with URL {url:?} (is the network up, with a multicast route?)")]
    Create {
        /// The URL given (empty for LCM's default).
        url: String,
    },
    /// A channel name or URL with an interior NUL byte.
    #[error("{what} contains a NUL byte: {text:?}")]
    Nul {
        /// What it is.
        what: &'static str,
        /// The text.
        text: String,
    },
    /// `lcm_publish` failed.
    #[error("cannot publish on {channel}")]
    Publish {
        /// The channel.
        channel: String,
    },
    /// `lcm_subscribe` failed.
    #[error("cannot subscribe to {pattern}")]
    Subscribe {
        /// The channel pattern.
        pattern: String,
    },
    /// `lcm_handle_timeout` reported an error.
    #[error("LCM handling failed")]
    Handle,
    /// A log file could not be read or written.
    #[error("{path}: {source}")]
    LogIo {
        /// The log file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A log file whose bytes are not an LCM log.
    #[error("{path}: corrupt LCM log at byte {offset}: {what}")]
    LogCorrupt {
        /// The log file.
        path: PathBuf,
        /// Where the bad event starts.
        offset: u64,
        /// What is wrong.
        what: String,
    },
}

/// `Result` with this crate's error.
pub type Result<T, E = Error> = std::result::Result<T, E>;
