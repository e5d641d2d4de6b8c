//! Message authentication for the stack's LCM traffic (docs/security.md).
//!
//! Every message that can cause motion (`PLAN`, `TASK_REQUEST`, `EXECUTOR_RESET`) and the
//! messages plans are computed from (`MOCAP_SCENE`, `ROBOT_STATE`) end with an
//! [`Auth`] field: the sender's name, a counter, a time and a tag.
//!
//! - [`Key`]: the shared 32-byte key, kept in a file of 64 hex characters (`lcmtool keygen`);
//! - [`KeyArgs`]: the `--key-file FILE` / `--insecure` options every process takes, and
//!   [`Security`], what they resolve to;
//! - [`Signer`]: fills a message's [`Auth`] before it is published;
//! - [`Verifier`]: checks a received message and counts what it refuses ([`Refusal`],
//!   [`RefusalCounts`]).
//!
//! # The tag
//!
//! `tag = HMAC-SHA256(key, channel ‖ 0x00 ‖ message)`, where `message` is the whole LCM
//! encoding of the message (fingerprint first, as [`lcm::Message::encode`] writes it) with
//! `auth.tag` set to 32 zero bytes. Because `auth` is the last field of every signed type and
//! `tag` the last field of `auth_t`, the tag is the last 32 bytes of the message on the wire:
//! a peer can check it on the raw bytes by zeroing those 32 bytes. The channel name is covered
//! so that a message signed for one channel is refused on another.
//!
//! # Counters and the window
//!
//! A [`Signer`] keeps one counter per channel; each message gets
//! `max(last + 1, lcm::utime_now())`, so counters keep rising across restarts. A [`Verifier`]
//! keeps the last accepted counter per (sender, channel) and refuses a counter that is not
//! above it (a replay, or a message that arrives after a later one). It also refuses a message
//! whose `auth.utime` is more than its window (default [`DEFAULT_WINDOW`], 2 s) away from its own
//! clock, which bounds a replay to a freshly started verifier.

#![warn(missing_docs)]

use std::collections::{BTreeMap, HashMap};
use std::fmt;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::time::Duration;

use hmac::{Hmac, Mac};
use lcmtypes::grasp::{
    Auth, ExecutorStatus, MocapScene, Plan, ResetRequest, RobotState, TaskRequest, TaskStatus,
};
use sha2::Sha256;

/// The environment variable that names the key file when `--key-file` is not given.
pub const KEY_ENV: &str = "GRASP_STACK_KEY_FILE";

/// The default replay window of a [`Verifier`]: a message whose time is more than this away
/// from the receiver's clock is refused as stale.
pub const DEFAULT_WINDOW: Duration = Duration::from_secs(2);

/// The length of a key in bytes (its file holds twice as many hex characters).
pub const KEY_LEN: usize = 32;

/// The length of a tag in bytes: the last this many bytes of a signed message on the wire.
pub const TAG_LEN: usize = 32;

/// The source [`Key::generate`] reads.
const RANDOM_SOURCE: &str = "/dev/urandom";

type HmacSha256 = Hmac<Sha256>;

/// An error of this crate: reading, writing or making a key, or resolving the key options.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The random source could not be read.
    #[error("cannot read random bytes from {path}: {source}")]
    Random {
        /// The random source.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A key file could not be read.
    #[error("cannot read key file {path}: {source}")]
    ReadKey {
        /// The key file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// A key file was read but does not hold a key.
    #[error("key file {path} is not a key: {problem} (expected 64 hex characters, as `lcmtool keygen` writes)")]
    BadKey {
        /// The key file.
        path: PathBuf,
        /// What is wrong with it.
        problem: String,
    },
    /// [`Key::write_new`] found the file already there.
    #[error("key file {path} already exists; refusing to overwrite it")]
    KeyExists {
        /// The key file.
        path: PathBuf,
    },
    /// A key file could not be written.
    #[error("cannot write key file {path}: {source}")]
    WriteKey {
        /// The key file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Neither a key file nor `--insecure` was given.
    #[error("no key: give --key-file FILE, set {KEY_ENV}=FILE, or run with --insecure")]
    NoKey,
    /// Both a key file and `--insecure` were given.
    #[error("--insecure and a key file exclude each other (the key file came from --key-file or {KEY_ENV})")]
    InsecureAndKey,
}

/// This crate's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// The shared secret key: 32 bytes. Its `Debug` form does not show the bytes.
#[derive(Clone, PartialEq, Eq)]
pub struct Key([u8; KEY_LEN]);

impl fmt::Debug for Key {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Key(..)")
    }
}

impl Key {
    /// A new random key, from `/dev/urandom`.
    ///
    /// # Errors
    ///
    /// [`Error::Random`] if `/dev/urandom` cannot be opened or read.
    pub fn generate() -> Result<Key> {
        let mut bytes = [0u8; KEY_LEN];
        std::fs::File::open(RANDOM_SOURCE)
            .and_then(|mut f| f.read_exact(&mut bytes))
            .map_err(|source| Error::Random {
                path: PathBuf::from(RANDOM_SOURCE),
                source,
            })?;
        Ok(Key(bytes))
    }

    /// A key with these bytes (for tests and tools; a real key comes from [`Key::generate`]).
    pub fn from_bytes(bytes: [u8; KEY_LEN]) -> Key {
        Key(bytes)
    }

    /// Reads a key file: 64 hex characters (either case), optionally followed by one newline
    /// (`\n` or `\r\n`). Warns (through `tracing`) if the file can be read by group or others.
    ///
    /// # Errors
    ///
    /// [`Error::ReadKey`] if the file cannot be read; [`Error::BadKey`] if it does not hold
    /// exactly 64 hex characters. Both name the path.
    pub fn read(path: &Path) -> Result<Key> {
        let data = std::fs::read(path).map_err(|source| Error::ReadKey {
            path: path.to_path_buf(),
            source,
        })?;
        let bad = |problem: String| Error::BadKey {
            path: path.to_path_buf(),
            problem,
        };
        let text = data
            .strip_suffix(b"\r\n")
            .or_else(|| data.strip_suffix(b"\n"))
            .unwrap_or(&data);
        if text.is_empty() {
            return Err(bad("the file is empty".into()));
        }
        if text.len() != 2 * KEY_LEN {
            return Err(bad(format!(
                "it has {} characters{}",
                text.len(),
                if text.contains(&b'\n') {
                    " on more than one line"
                } else {
                    ""
                }
            )));
        }
        let mut bytes = [0u8; KEY_LEN];
        for (i, pair) in text.chunks_exact(2).enumerate() {
            match (hex_value(pair[0]), hex_value(pair[1])) {
                (Some(hi), Some(lo)) => bytes[i] = hi << 4 | lo,
                _ => {
                    let at = if hex_value(pair[0]).is_none() {
                        2 * i
                    } else {
                        2 * i + 1
                    };
                    return Err(bad(format!("character {} is not a hex digit", at + 1)));
                }
            }
        }
        warn_if_readable_by_others(path);
        Ok(Key(bytes))
    }

    /// Writes the key to a new file, as 64 lower-case hex characters and a newline. The file
    /// is created with mode 0600 (it is never readable by others, not even for a moment) and
    /// never overwritten.
    ///
    /// # Errors
    ///
    /// [`Error::KeyExists`] if `path` exists; [`Error::WriteKey`] if it cannot be created or
    /// written.
    pub fn write_new(&self, path: &Path) -> Result<()> {
        use std::os::unix::fs::OpenOptionsExt;
        let mut file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .mode(0o600)
            .open(path)
            .map_err(|source| {
                if source.kind() == std::io::ErrorKind::AlreadyExists {
                    Error::KeyExists {
                        path: path.to_path_buf(),
                    }
                } else {
                    Error::WriteKey {
                        path: path.to_path_buf(),
                        source,
                    }
                }
            })?;
        let mut text = String::with_capacity(2 * KEY_LEN + 1);
        for b in self.0 {
            text.push_str(&format!("{b:02x}"));
        }
        text.push('\n');
        file.write_all(text.as_bytes())
            .and_then(|()| file.sync_all())
            .map_err(|source| Error::WriteKey {
                path: path.to_path_buf(),
                source,
            })
    }

    fn mac(&self) -> HmacSha256 {
        <HmacSha256 as Mac>::new_from_slice(&self.0).expect("HMAC takes a key of any length")
    }
}

fn hex_value(c: u8) -> Option<u8> {
    match c {
        b'0'..=b'9' => Some(c - b'0'),
        b'a'..=b'f' => Some(c - b'a' + 10),
        b'A'..=b'F' => Some(c - b'A' + 10),
        _ => None,
    }
}

fn warn_if_readable_by_others(path: &Path) {
    use std::os::unix::fs::PermissionsExt;
    if let Ok(meta) = std::fs::metadata(path) {
        let mode = meta.permissions().mode();
        if mode & 0o077 != 0 {
            tracing::warn!(
                "key file {} has mode {:04o}: others may read it (chmod 600 it)",
                path.display(),
                mode & 0o7777
            );
        }
    }
}

/// The key options every process of the stack takes (flatten it into a clap parser).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct KeyArgs {
    /// The shared key file (64 hex characters, as `lcmtool keygen --out FILE` writes) that signs
    /// and checks the commands, the scene and the state.
    #[arg(long, value_name = "FILE", env = KEY_ENV)]
    pub key_file: Option<PathBuf>,
    /// Run without a key: sign nothing and accept unsigned messages. Logged, and reported on
    /// the status channel.
    #[arg(long)]
    pub insecure: bool,
}

impl KeyArgs {
    /// What the options ask for: the key read from the key file, or insecure operation.
    ///
    /// # Errors
    ///
    /// [`Error::NoKey`] if neither a key file nor `--insecure` is given;
    /// [`Error::InsecureAndKey`] if both are; the errors of [`Key::read`] if the file is not a
    /// readable key.
    pub fn security(&self) -> Result<Security> {
        match (&self.key_file, self.insecure) {
            (Some(_), true) => Err(Error::InsecureAndKey),
            (None, true) => Ok(Security::Insecure),
            (Some(path), false) => Ok(Security::Keyed(Key::read(path)?)),
            (None, false) => Err(Error::NoKey),
        }
    }
}

/// How a process signs and checks messages.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Security {
    /// With this shared key.
    Keyed(Key),
    /// Not at all (`--insecure`): nothing is signed and everything is accepted.
    Insecure,
}

impl Security {
    /// Whether this is [`Security::Insecure`].
    pub fn is_insecure(&self) -> bool {
        matches!(self, Security::Insecure)
    }
}

/// A message type that carries an [`Auth`] as its last field.
///
/// The tag's position at the end of the wire message depends on `auth` being the last field;
/// implement this only for such types.
pub trait Signed: lcm::Message + Clone {
    /// The message's authentication.
    fn auth(&self) -> &Auth;
    /// The message's authentication, to fill in.
    fn auth_mut(&mut self) -> &mut Auth;
}

macro_rules! impl_signed {
    ($($t:ty),* $(,)?) => {$(
        impl Signed for $t {
            fn auth(&self) -> &Auth {
                &self.auth
            }
            fn auth_mut(&mut self) -> &mut Auth {
                &mut self.auth
            }
        }
    )*};
}

impl_signed!(
    Plan,
    TaskRequest,
    MocapScene,
    RobotState,
    ResetRequest,
    ExecutorStatus,
    TaskStatus
);

/// The tag of `encoded` (a whole message with its tag zeroed or not: its last 32 bytes are
/// taken as zeros) sent on `channel`.
fn compute_tag(mac: &HmacSha256, channel: &str, encoded: &[u8]) -> HmacSha256 {
    let body = &encoded[..encoded.len().saturating_sub(TAG_LEN)];
    let mut mac = mac.clone();
    mac.update(channel.as_bytes());
    mac.update(&[0]);
    mac.update(body);
    mac.update(&[0u8; TAG_LEN]);
    mac
}

/// Fills in the [`Auth`] of outgoing messages: one per process (or per sender).
pub struct Signer {
    mac: Option<HmacSha256>,
    sender: String,
    counters: HashMap<String, i64>,
}

impl fmt::Debug for Signer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Signer")
            .field("sender", &self.sender)
            .field("insecure", &self.mac.is_none())
            .field("counters", &self.counters)
            .finish()
    }
}

impl Signer {
    /// A signer that signs as `sender` (e.g. `"planner"`) with the key of `security`, or, when
    /// insecure, fills in everything but the tag.
    pub fn new(security: &Security, sender: &str) -> Signer {
        Signer {
            mac: match security {
                Security::Keyed(key) => Some(key.mac()),
                Security::Insecure => None,
            },
            sender: sender.to_string(),
            counters: HashMap::new(),
        }
    }

    /// Signs `msg` for publishing on `channel`: sets `auth.sender`, `auth.counter` (the
    /// channel's next counter, `max(last + 1, lcm::utime_now())`), `auth.utime`
    /// (`lcm::utime_now()`) and `auth.tag`. Insecure, the tag is left all zeros (the message is
    /// then "unsigned" to a keyed receiver).
    ///
    /// A message that cannot be encoded (e.g. an array whose length field disagrees with it) is
    /// left with a zero tag: publishing it fails with the same encoding error.
    pub fn sign<M: Signed>(&mut self, channel: &str, msg: &mut M) {
        let now = lcm::utime_now();
        let counter = match self.counters.get(channel) {
            Some(&last) => last.saturating_add(1).max(now),
            None => now,
        };
        self.counters.insert(channel.to_string(), counter);
        let auth = msg.auth_mut();
        auth.sender.clone_from(&self.sender);
        auth.counter = counter;
        auth.utime = now;
        auth.tag = [0; TAG_LEN];
        let Some(mac) = &self.mac else { return };
        let Ok(encoded) = msg.encode() else { return };
        let tag = compute_tag(mac, channel, &encoded).finalize().into_bytes();
        msg.auth_mut().tag.copy_from_slice(&tag);
    }
}

/// Why a [`Verifier`] refused a message. `Display` gives a full sentence for a log.
#[derive(Debug, Clone, PartialEq)]
pub enum Refusal {
    /// The message carries no tag (a zero tag, with or without a sender).
    Unsigned,
    /// The tag is not the one the key gives: a forged or altered message, or another key.
    BadTag {
        /// The sender the message names.
        sender: String,
    },
    /// The counter is not above the last one accepted from that sender on that channel: a
    /// replayed message, or one that arrived after a later one.
    Replayed {
        /// The sender.
        sender: String,
        /// The message's counter.
        counter: i64,
        /// The last counter accepted from the sender on the channel.
        last: i64,
    },
    /// The message's time is too far from the receiver's clock.
    Stale {
        /// The sender.
        sender: String,
        /// The message's time minus the receiver's, in seconds (negative: from the past).
        skew_s: f64,
    },
}

impl Refusal {
    /// The reason as the status channels count it: `"unsigned"`, `"bad tag"`, `"replayed"` or
    /// `"stale"`.
    pub fn reason(&self) -> &'static str {
        match self {
            Refusal::Unsigned => REASONS[0],
            Refusal::BadTag { .. } => REASONS[1],
            Refusal::Replayed { .. } => REASONS[2],
            Refusal::Stale { .. } => REASONS[3],
        }
    }

    /// The sentence of `Display`, led by the channel the message came on, e.g. "PLAN from
    /// planner replayed: counter 17 is not above the last seen, 20".
    pub fn describe(&self, channel: &str) -> String {
        match self {
            Refusal::Unsigned => format!("{channel} unsigned: it has no tag"),
            Refusal::BadTag { sender } => format!(
                "{channel} from {} has a bad tag: forged, altered, or signed with another key",
                sender_name(sender)
            ),
            Refusal::Replayed {
                sender,
                counter,
                last,
            } => format!(
                "{channel} from {} replayed: counter {counter} is not above the last seen, {last}",
                sender_name(sender)
            ),
            Refusal::Stale { sender, skew_s } => format!(
                "{channel} from {} stale: its time is {:.3} s {} ours",
                sender_name(sender),
                skew_s.abs(),
                if *skew_s < 0.0 { "behind" } else { "ahead of" }
            ),
        }
    }
}

fn sender_name(sender: &str) -> &str {
    if sender.is_empty() {
        "an unnamed sender"
    } else {
        sender
    }
}

impl fmt::Display for Refusal {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // Without the channel, which the refusal does not know: "a message from planner
        // replayed: …". Log `describe(channel)` where the channel is at hand.
        f.write_str(&self.describe("a message"))
    }
}

impl std::error::Error for Refusal {}

/// The reasons always listed by [`RefusalCounts::list`], in its order.
const REASONS: [&str; 4] = ["unsigned", "bad tag", "replayed", "stale"];

/// How many messages were refused, per reason, for the status channels.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RefusalCounts {
    counts: BTreeMap<String, i64>,
}

impl RefusalCounts {
    /// Counts one refusal for `reason` (e.g. [`Refusal::reason`]; any other reason a process
    /// has is counted too).
    pub fn add(&mut self, reason: &str) {
        *self.counts.entry(reason.to_string()).or_insert(0) += 1;
    }

    /// Every reason with its count: "unsigned", "bad tag", "replayed" and "stale" always, in
    /// that order (0 if none), then any other reason counted, sorted by name.
    pub fn list(&self) -> Vec<(String, i64)> {
        let mut out: Vec<(String, i64)> = REASONS
            .iter()
            .map(|r| (r.to_string(), self.counts.get(*r).copied().unwrap_or(0)))
            .collect();
        out.extend(
            self.counts
                .iter()
                .filter(|(r, _)| !REASONS.contains(&r.as_str()))
                .map(|(r, n)| (r.clone(), *n)),
        );
        out
    }

    /// All refusals counted.
    pub fn total(&self) -> i64 {
        self.counts.values().sum()
    }
}

/// Checks received messages: their tag, their time and their counter. One per receiving
/// process; it remembers the last counter accepted per (sender, channel).
pub struct Verifier {
    mac: Option<HmacSha256>,
    window_us: i64,
    last: HashMap<(String, String), i64>,
    counts: RefusalCounts,
}

impl fmt::Debug for Verifier {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Verifier")
            .field("insecure", &self.mac.is_none())
            .field("window_us", &self.window_us)
            .field("last", &self.last)
            .field("counts", &self.counts)
            .finish()
    }
}

impl Verifier {
    /// A verifier with the key of `security` (insecure: it accepts everything) that refuses a
    /// message whose time is more than `window` from the receiver's clock
    /// ([`DEFAULT_WINDOW`] is the stack's).
    pub fn new(security: &Security, window: Duration) -> Verifier {
        Verifier {
            mac: match security {
                Security::Keyed(key) => Some(key.mac()),
                Security::Insecure => None,
            },
            window_us: i64::try_from(window.as_micros()).unwrap_or(i64::MAX),
            last: HashMap::new(),
            counts: RefusalCounts::default(),
        }
    }

    /// Checks `msg`, received on `channel` at `now_utime` (the receiver's clock, usually
    /// `lcm::utime_now()`). In order: unsigned, bad tag, stale, replayed. Only an accepted
    /// message moves the sender's last counter on; every refusal is counted in
    /// [`Verifier::counts`]. Insecure, every message is accepted and nothing is counted.
    ///
    /// # Errors
    ///
    /// The [`Refusal`], if the message is refused.
    pub fn check<M: Signed>(
        &mut self,
        channel: &str,
        msg: &M,
        now_utime: i64,
    ) -> std::result::Result<(), Refusal> {
        let Some(mac) = &self.mac else {
            return Ok(());
        };
        let result = check_keyed(mac, self.window_us, &self.last, channel, msg, now_utime);
        match &result {
            Ok(()) => {
                let auth = msg.auth();
                self.last
                    .insert((auth.sender.clone(), channel.to_string()), auth.counter);
            }
            Err(refusal) => self.counts.add(refusal.reason()),
        }
        result
    }

    /// [`Verifier::check`] for a process: whether the message on `channel` is authentic; a
    /// refused one is counted and logged (`tracing::warn!`), the first of each reason and then
    /// at powers of two of its count, so that a flood does not flood the log.
    pub fn accept<M: Signed>(&mut self, channel: &str, msg: &M, now_utime: i64) -> bool {
        let Err(refusal) = self.check(channel, msg, now_utime) else {
            return true;
        };
        let reason = refusal.reason();
        let n = self
            .counts
            .list()
            .into_iter()
            .find_map(|(k, n)| (k == reason).then_some(n))
            .unwrap_or(0);
        if n > 0 && (n as u64).is_power_of_two() {
            tracing::warn!(
                "refused: {} ({n} refused as {reason} so far; logged at powers of two)",
                refusal.describe(channel)
            );
        }
        false
    }

    /// The refusals counted so far.
    pub fn counts(&self) -> &RefusalCounts {
        &self.counts
    }
}

fn check_keyed<M: Signed>(
    mac: &HmacSha256,
    window_us: i64,
    last: &HashMap<(String, String), i64>,
    channel: &str,
    msg: &M,
    now_utime: i64,
) -> std::result::Result<(), Refusal> {
    let auth = msg.auth();
    if auth.tag == [0; TAG_LEN] {
        return Err(Refusal::Unsigned);
    }
    let bad_tag = || Refusal::BadTag {
        sender: auth.sender.clone(),
    };
    let encoded = msg.encode().map_err(|_| bad_tag())?;
    // `auth` is the last field, so the tag is the last 32 bytes; `compute_tag` zeroes them.
    if encoded.len() < TAG_LEN || encoded[encoded.len() - TAG_LEN..] != auth.tag {
        return Err(bad_tag());
    }
    compute_tag(mac, channel, &encoded)
        .verify_slice(&auth.tag)
        .map_err(|_| bad_tag())?;
    let skew = i128::from(auth.utime) - i128::from(now_utime);
    if skew.abs() > i128::from(window_us) {
        return Err(Refusal::Stale {
            sender: auth.sender.clone(),
            skew_s: skew as f64 / 1e6,
        });
    }
    if let Some(&last) = last.get(&(auth.sender.clone(), channel.to_string())) {
        if auth.counter <= last {
            return Err(Refusal::Replayed {
                sender: auth.sender.clone(),
                counter: auth.counter,
                last,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
