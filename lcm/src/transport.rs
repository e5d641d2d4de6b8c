//! A safe wrapper of `liblcm`: an LCM instance, publishing, subscriptions that deliver on
//! crossbeam channels, and a handling thread.
//!
//! LCM's C library serialises access to an `lcm_t` internally (publish, subscribe and handle
//! may be called from different threads), which is what makes [`Lcm`] `Send + Sync`.

use std::ffi::{c_char, c_void, CStr, CString};
use std::marker::PhantomData;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender};

use crate::error::{Error, Result};
use crate::message::Message;
use crate::sys;

/// How many messages LCM queues per subscription before dropping (LCM's own default is 30;
/// our callbacks only copy the bytes onto a channel, so a deeper queue only absorbs bursts).
const QUEUE_CAPACITY: i32 = 1000;

/// The kernel receive buffer, in bytes, that [`Lcm::new`] asks for on a `udpm://` URL that
/// does not set `recv_buf_size` itself: 4 MiB, which Linux doubles for its bookkeeping (the
/// socket then holds 8 MiB: a dozen plans or scenes of several hundred KB arriving at once; a
/// multi-fragment message is lost whole when one of its datagrams does not fit). The kernel
/// caps the request at `net.core.rmem_max`: 208 KiB on a stock Linux, which is why the
/// request is no larger than needed, so that a host set up as docs/stack.md says
/// (`rmem_max` at least 4 MiB) grants it in full and nothing warns.
const DEFAULT_RECV_BUF_SIZE: u64 = 4 * 1024 * 1024;

/// LCM's own default URL (what `lcm_create(NULL)` opens when `LCM_DEFAULT_URL` is not set).
const LCM_DEFAULT_UDPM_URL: &str = "udpm://239.255.76.67:7667?ttl=0";

/// Where the kernel's cap on a socket's receive buffer is published.
const RMEM_MAX_PATH: &str = "/proc/sys/net/core/rmem_max";

/// The URL given to `lcm_create` for `url` (`None`: LCM's default), and the receive buffer it
/// asks for: a `udpm://` URL without a `recv_buf_size` option gets
/// `recv_buf_size=`[`DEFAULT_RECV_BUF_SIZE`]; one that sets it keeps its own value; other
/// providers (`file://`, `memq://`, …) are passed as they are, asking for nothing.
fn url_with_recv_buf(url: Option<&str>) -> (String, Option<u64>) {
    let url = url.unwrap_or(LCM_DEFAULT_UDPM_URL);
    if !url.starts_with("udpm://") {
        return (url.to_string(), None);
    }
    let query = url.split_once('?').map_or("", |(_, q)| q);
    let explicit = query
        .split('&')
        .filter_map(|kv| kv.split_once('='))
        .find(|(k, _)| *k == "recv_buf_size")
        .map(|(_, v)| v.trim().parse::<u64>().ok());
    match explicit {
        Some(size) => (url.to_string(), size),
        None => {
            let sep = if url.contains('?') {
                if url.ends_with('?') || url.ends_with('&') {
                    ""
                } else {
                    "&"
                }
            } else {
                "?"
            };
            (
                format!("{url}{sep}recv_buf_size={DEFAULT_RECV_BUF_SIZE}"),
                Some(DEFAULT_RECV_BUF_SIZE),
            )
        }
    }
}

/// The warning for a receive buffer of `requested` bytes when the kernel caps it at
/// `rmem_max`: `None` when it fits.
fn recv_buf_warning(requested: u64, rmem_max: u64) -> Option<String> {
    (rmem_max < requested).then(|| {
        format!(
            "LCM receive buffer: {requested} bytes asked for (recv_buf_size), but the kernel \
             caps it at net.core.rmem_max = {rmem_max} bytes, the size in effect; a burst of \
             large messages (plans, scenes) may be lost: raise the cap with \
             `sysctl -w net.core.rmem_max={requested}` (docs/stack.md)"
        )
    })
}

/// Says once per process, at the first subscription (when liblcm opens the receive socket),
/// when `net.core.rmem_max` is below the receive buffer asked for. (liblcm itself warns only
/// when the size the kernel reports, twice the capped request, is below the request, that is
/// when `rmem_max` is below half of it, and does not name the cap.)
fn warn_if_recv_buf_capped(requested: u64) {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let rmem_max = std::fs::read_to_string(RMEM_MAX_PATH)
            .ok()
            .and_then(|s| s.trim().parse::<u64>().ok());
        match rmem_max {
            Some(max) => {
                if let Some(w) = recv_buf_warning(requested, max) {
                    tracing::warn!("{w}");
                } else {
                    tracing::debug!(
                        "LCM receive buffer: {requested} bytes (net.core.rmem_max = {max})"
                    );
                }
            }
            None => tracing::debug!(
                "LCM receive buffer: {requested} bytes asked for; {RMEM_MAX_PATH} unreadable"
            ),
        }
    });
}

/// The URL to use when none is given: `LCM_DEFAULT_URL` when set and not empty, else `None`
/// (LCM's own default, `udpm://239.255.76.67:7667?ttl=0`).
pub fn default_url() -> Option<String> {
    std::env::var("LCM_DEFAULT_URL")
        .ok()
        .filter(|u| !u.is_empty())
}

/// A message as it arrived: channel, receive time and the encoded bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RawMessage {
    /// The channel it arrived on.
    pub channel: String,
    /// When LCM received it, microseconds since the epoch.
    pub recv_utime: i64,
    /// The encoded message.
    pub data: Vec<u8>,
}

/// A decoded message with where and when it arrived.
#[derive(Debug, Clone, PartialEq)]
pub struct Received<M> {
    /// The channel it arrived on.
    pub channel: String,
    /// When LCM received it, microseconds since the epoch.
    pub recv_utime: i64,
    /// The message.
    pub msg: M,
}

type Deliver = Box<dyn Fn(RawMessage) + Send + Sync>;

struct SubState {
    deliver: Deliver,
}

struct Inner {
    lcm: *mut sys::lcm_t,
    url: String,
    // The kernel receive buffer asked for (udpm only), checked at the first subscription.
    recv_buf_size: Option<u64>,
    // Callback states live until lcm_destroy, so that no callback can see a freed one; boxed
    // so that their addresses, given to C, stay put when the vector grows.
    #[allow(clippy::vec_box)]
    subs: Mutex<Vec<Box<SubState>>>,
}

// SAFETY: liblcm locks its own state; the pointer is only freed in Drop, when no other
// reference to Inner exists.
unsafe impl Send for Inner {}
unsafe impl Sync for Inner {}

impl Drop for Inner {
    fn drop(&mut self) {
        // SAFETY: created by lcm_create, destroyed once, after every user is gone.
        unsafe { sys::lcm_destroy(self.lcm) };
    }
}

/// An LCM instance. Cheap to clone; the underlying `lcm_t` is destroyed with the last clone.
#[derive(Clone)]
pub struct Lcm {
    inner: Arc<Inner>,
}

impl std::fmt::Debug for Lcm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Lcm").field("url", &self.inner.url).finish()
    }
}

unsafe extern "C" fn on_message(
    rbuf: *const sys::lcm_recv_buf_t,
    channel: *const c_char,
    user: *mut c_void,
) {
    // A panic must not unwind into C.
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: LCM passes the SubState pointer given at subscription, valid until
        // lcm_destroy, and a receive buffer and channel valid for the call.
        let (state, rbuf, channel) = unsafe {
            (
                &*(user as *const SubState),
                &*rbuf,
                CStr::from_ptr(channel).to_string_lossy().into_owned(),
            )
        };
        let data = if rbuf.data.is_null() || rbuf.data_size == 0 {
            Vec::new()
        } else {
            // SAFETY: data points at data_size bytes for the duration of the call.
            unsafe { std::slice::from_raw_parts(rbuf.data as *const u8, rbuf.data_size as usize) }
                .to_vec()
        };
        (state.deliver)(RawMessage {
            channel,
            recv_utime: rbuf.recv_utime,
            data,
        });
    });
}

fn cstring(what: &'static str, text: &str) -> Result<CString> {
    CString::new(text).map_err(|_| Error::Nul {
        what,
        text: text.to_string(),
    })
}

impl Lcm {
    /// Opens LCM with `url`; `None` means `LCM_DEFAULT_URL`, then LCM's default
    /// (`udpm://239.255.76.67:7667?ttl=0`).
    ///
    /// A `udpm://` URL (LCM's default included) that does not set `recv_buf_size` gets
    /// `recv_buf_size=4194304`: a 4 MiB kernel receive buffer (8 MiB as the kernel counts it),
    /// so that plans and scenes of several hundred KB are not dropped by the kernel when they
    /// arrive together. The kernel caps the request at `net.core.rmem_max`; when that is lower
    /// than the size asked for, the first subscription logs a warning naming the size in
    /// effect and the `sysctl` that raises it (docs/stack.md). [`Lcm::url`] still returns the
    /// URL as given.
    pub fn new(url: Option<&str>) -> Result<Lcm> {
        let url = url.map(str::to_string).or_else(default_url);
        let (c_url, recv_buf_size) = url_with_recv_buf(url.as_deref());
        let c_url = cstring("LCM URL", &c_url)?;
        // SAFETY: a NUL-terminated string, as lcm_create expects.
        let lcm = unsafe { sys::lcm_create(c_url.as_ptr()) };
        if lcm.is_null() {
            return Err(Error::Create {
                url: url.unwrap_or_default(),
            });
        }
        Ok(Lcm {
            inner: Arc::new(Inner {
                lcm,
                url: url.unwrap_or_default(),
                recv_buf_size,
                subs: Mutex::new(Vec::new()),
            }),
        })
    }

    /// The URL it was opened with (empty for LCM's default).
    pub fn url(&self) -> &str {
        &self.inner.url
    }

    /// Publishes encoded bytes on `channel`.
    pub fn publish_raw(&self, channel: &str, data: &[u8]) -> Result<()> {
        let c = cstring("channel name", channel)?;
        let len = u32::try_from(data.len()).map_err(|_| Error::Publish {
            channel: channel.to_string(),
        })?;
        // SAFETY: valid lcm_t, channel and buffer for the duration of the call.
        let rc = unsafe {
            sys::lcm_publish(
                self.inner.lcm,
                c.as_ptr(),
                data.as_ptr() as *const c_void,
                len,
            )
        };
        if rc != 0 {
            return Err(Error::Publish {
                channel: channel.to_string(),
            });
        }
        Ok(())
    }

    /// Encodes `msg` and publishes it on `channel`.
    pub fn publish<M: Message>(&self, channel: &str, msg: &M) -> Result<()> {
        self.publish_raw(channel, &msg.encode()?)
    }

    fn subscribe_with(&self, pattern: &str, deliver: Deliver) -> Result<SubscriptionHandle> {
        let c = cstring("channel pattern", pattern)?;
        let state = Box::new(SubState { deliver });
        let user = &*state as *const SubState as *mut c_void;
        if let Some(size) = self.inner.recv_buf_size {
            warn_if_recv_buf_capped(size);
        }
        let mut subs = self.inner.subs.lock().unwrap_or_else(|p| p.into_inner());
        // SAFETY: the handler and user pointer stay valid until lcm_destroy (state is kept
        // in `subs`, which Inner owns).
        let sub = unsafe { sys::lcm_subscribe(self.inner.lcm, c.as_ptr(), Some(on_message), user) };
        if sub.is_null() {
            return Err(Error::Subscribe {
                pattern: pattern.to_string(),
            });
        }
        // SAFETY: sub was just returned by lcm_subscribe.
        unsafe { sys::lcm_subscription_set_queue_capacity(sub, QUEUE_CAPACITY) };
        subs.push(state);
        Ok(SubscriptionHandle {
            lcm: self.inner.clone(),
            sub,
        })
    }

    /// Subscribes to every channel matching the regular expression `pattern` (LCM's syntax,
    /// anchored at both ends); messages arrive undecoded.
    pub fn subscribe_raw(&self, pattern: &str) -> Result<RawSubscription> {
        let (tx, rx): (Sender<RawMessage>, Receiver<RawMessage>) = crossbeam_channel::unbounded();
        let handle = self.subscribe_with(
            pattern,
            Box::new(move |m| {
                let _ = tx.send(m);
            }),
        )?;
        Ok(RawSubscription {
            receiver: rx,
            _handle: handle,
        })
    }

    /// Subscribes to channels matching `pattern` and decodes every message as `M`; messages
    /// that do not decode arrive as errors, with their bytes.
    pub fn subscribe<M: Message + Send + 'static>(&self, pattern: &str) -> Result<Subscription<M>> {
        let (tx, rx) = crossbeam_channel::unbounded();
        let handle = self.subscribe_with(
            pattern,
            Box::new(move |raw: RawMessage| {
                let item = match M::decode(&raw.data) {
                    Ok(msg) => Ok(Received {
                        channel: raw.channel,
                        recv_utime: raw.recv_utime,
                        msg,
                    }),
                    Err(error) => Err(DecodeFailure { raw, error }),
                };
                let _ = tx.send(item);
            }),
        )?;
        Ok(Subscription {
            receiver: rx,
            _handle: handle,
            _type: PhantomData,
        })
    }

    /// Waits up to `timeout` for one message and dispatches it to its subscriptions; `Ok(true)`
    /// when one was handled, `Ok(false)` on timeout.
    pub fn handle_timeout(&self, timeout: Duration) -> Result<bool> {
        let ms = i32::try_from(timeout.as_millis()).unwrap_or(i32::MAX);
        // SAFETY: valid lcm_t.
        let rc = unsafe { sys::lcm_handle_timeout(self.inner.lcm, ms) };
        match rc {
            0 => Ok(false),
            r if r > 0 => Ok(true),
            _ => Err(Error::Handle),
        }
    }

    /// Starts a thread that handles messages until [`HandlerThread::stop`] or drop; it checks
    /// for shutdown every `poll` (e.g. 50 ms).
    pub fn spawn_handler(&self, poll: Duration) -> HandlerThread {
        let stop = Arc::new(AtomicBool::new(false));
        let lcm = self.clone();
        let flag = stop.clone();
        let join = std::thread::Builder::new()
            .name("lcm-handler".into())
            .spawn(move || {
                while !flag.load(Ordering::Relaxed) {
                    if let Err(e) = lcm.handle_timeout(poll) {
                        tracing::error!("LCM handler thread stops: {e}");
                        return Err(e);
                    }
                }
                Ok(())
            })
            .expect("spawning a thread");
        HandlerThread {
            stop,
            join: Some(join),
        }
    }
}

/// Unsubscribes when dropped.
struct SubscriptionHandle {
    lcm: Arc<Inner>,
    sub: *mut sys::lcm_subscription_t,
}

// SAFETY: the subscription pointer is only passed back to liblcm, which locks internally.
unsafe impl Send for SubscriptionHandle {}
unsafe impl Sync for SubscriptionHandle {}

impl Drop for SubscriptionHandle {
    fn drop(&mut self) {
        // SAFETY: sub came from lcm_subscribe on this lcm_t and is unsubscribed once.
        unsafe { sys::lcm_unsubscribe(self.lcm.lcm, self.sub) };
    }
}

/// A subscription delivering raw messages; unsubscribes when dropped.
pub struct RawSubscription {
    receiver: Receiver<RawMessage>,
    _handle: SubscriptionHandle,
}

impl RawSubscription {
    /// The channel the messages arrive on.
    pub fn receiver(&self) -> &Receiver<RawMessage> {
        &self.receiver
    }
}

/// A message that arrived but did not decode as the subscribed type.
#[derive(Debug)]
pub struct DecodeFailure {
    /// The message as it arrived.
    pub raw: RawMessage,
    /// Why it did not decode.
    pub error: Error,
}

impl std::fmt::Display for DecodeFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "bad message on {} ({} bytes): {}",
            self.raw.channel,
            self.raw.data.len(),
            self.error
        )
    }
}

/// A typed subscription: decoded messages, or decode failures; unsubscribes when dropped.
pub struct Subscription<M> {
    receiver: Receiver<std::result::Result<Received<M>, DecodeFailure>>,
    _handle: SubscriptionHandle,
    _type: PhantomData<fn() -> M>,
}

impl<M> Subscription<M> {
    /// The channel the messages arrive on.
    pub fn receiver(&self) -> &Receiver<std::result::Result<Received<M>, DecodeFailure>> {
        &self.receiver
    }
}

/// A thread that handles LCM messages; stopped and joined on [`HandlerThread::stop`] or drop.
#[derive(Debug)]
pub struct HandlerThread {
    stop: Arc<AtomicBool>,
    join: Option<JoinHandle<Result<()>>>,
}

impl HandlerThread {
    /// Stops the thread, waits for it, and returns the error that ended it early, if any.
    pub fn stop(mut self) -> Result<()> {
        self.shutdown()
    }

    /// Whether the thread has ended (after an error, or after stop).
    pub fn is_finished(&self) -> bool {
        self.join.as_ref().is_none_or(|j| j.is_finished())
    }

    fn shutdown(&mut self) -> Result<()> {
        self.stop.store(true, Ordering::Relaxed);
        match self.join.take() {
            Some(j) => j.join().unwrap_or(Err(Error::Handle)),
            None => Ok(()),
        }
    }
}

impl Drop for HandlerThread {
    fn drop(&mut self) {
        let _ = self.shutdown();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn udpm_urls_get_the_default_receive_buffer_unless_they_set_one() {
        let def = Some(DEFAULT_RECV_BUF_SIZE);
        assert_eq!(
            url_with_recv_buf(None),
            (
                "udpm://239.255.76.67:7667?ttl=0&recv_buf_size=4194304".to_string(),
                def
            )
        );
        assert_eq!(
            url_with_recv_buf(Some("udpm://239.255.76.67:7667")),
            (
                "udpm://239.255.76.67:7667?recv_buf_size=4194304".to_string(),
                def
            )
        );
        assert_eq!(
            url_with_recv_buf(Some("udpm://239.255.76.67:7667?ttl=1")).0,
            "udpm://239.255.76.67:7667?ttl=1&recv_buf_size=4194304"
        );
        assert_eq!(
            url_with_recv_buf(Some("udpm://239.255.76.67:7667?recv_buf_size=65536&ttl=0")),
            (
                "udpm://239.255.76.67:7667?recv_buf_size=65536&ttl=0".to_string(),
                Some(65536)
            )
        );
        assert_eq!(
            url_with_recv_buf(Some("file:///tmp/x.lcmlog?mode=w")),
            ("file:///tmp/x.lcmlog?mode=w".to_string(), None)
        );
        assert_eq!(
            url_with_recv_buf(Some("memq://")),
            ("memq://".to_string(), None)
        );
    }

    #[test]
    fn the_warning_names_the_cap_and_the_sysctl() {
        assert_eq!(recv_buf_warning(8 << 20, 8 << 20), None);
        let w = recv_buf_warning(8 << 20, 212_992).unwrap();
        assert!(w.contains("net.core.rmem_max = 212992"), "{w}");
        assert!(w.contains("sysctl -w net.core.rmem_max=8388608"), "{w}");
    }
}
