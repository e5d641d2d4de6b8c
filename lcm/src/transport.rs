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
    /// Opens LCM with `url`; `None` means `LCM_DEFAULT_URL`, then LCM's default.
    pub fn new(url: Option<&str>) -> Result<Lcm> {
        let url = url.map(str::to_string).or_else(default_url);
        let c_url = url.as_deref().map(|u| cstring("LCM URL", u)).transpose()?;
        // SAFETY: a NUL-terminated string or NULL, as lcm_create expects.
        let lcm =
            unsafe { sys::lcm_create(c_url.as_ref().map_or(std::ptr::null(), |c| c.as_ptr())) };
        if lcm.is_null() {
            return Err(Error::Create {
                url: url.unwrap_or_default(),
            });
        }
        Ok(Lcm {
            inner: Arc::new(Inner {
                lcm,
                url: url.unwrap_or_default(),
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
