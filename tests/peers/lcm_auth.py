#!/usr/bin/env python3
"""Signs and checks the stack's authenticated LCM messages, for Python test peers.

A second implementation of the rule in docs/security.md (the Rust one is the `auth` crate),
with nothing but the standard library (hmac, hashlib), for the classes `lcm-gen -p` writes:

    tag = HMAC-SHA256(key, channel ‖ 0x00 ‖ message encoded with auth.tag = 32 zero bytes)

The message's last field is `auth` (grasp.auth_t: sender, counter, utime, tag), so the tag is
the last 32 bytes of the encoded message.

    import lcm_auth
    key = lcm_auth.read_key(path)                       # 64 hex characters (+ newline)
    data = lcm_auth.sign(plan, "PLAN", key, "python")   # sets plan.auth; the bytes to publish
    lc.publish("PLAN", data)

Beware: `lcm-gen -p` initialises a `byte tag[32]` to b"", which encodes to *no* bytes. A peer
that publishes a message with an `auth` field must set the tag, signed (`sign`) or zero
(`unsigned`), or the message is 32 bytes short.
"""

import hashlib
import hmac
import time

TAG_LEN = 32
KEY_LEN = 32

# The last counter given per channel, so that counters keep rising within one process (as the
# Rust Signer does: max(last + 1, now)).
_last_counter = {}


def now_utime():
    """The time now in LCM's convention: microseconds since the Unix epoch."""
    return time.time_ns() // 1000


def read_key(path):
    """The 32 key bytes of a key file: 64 hex characters, optionally one newline after them.

    Raises ValueError naming the path if the file does not hold a key (OSError if it cannot
    be read)."""
    with open(path, "rb") as f:
        data = f.read()
    if data.endswith(b"\r\n"):
        data = data[:-2]
    elif data.endswith(b"\n"):
        data = data[:-1]
    if len(data) != 2 * KEY_LEN:
        raise ValueError("key file %s is not a key: it has %d characters "
                         "(expected 64 hex characters)" % (path, len(data)))
    try:
        return bytes.fromhex(data.decode("ascii"))
    except (UnicodeDecodeError, ValueError):
        raise ValueError("key file %s is not a key: not 64 hex characters" % path) from None


def tag_of(data, channel, key):
    """The tag that `data` (a whole encoded message; its last 32 bytes are taken as zeros)
    should carry on `channel`."""
    if len(data) < TAG_LEN:
        raise ValueError("a message of %d bytes has no tag" % len(data))
    mac = hmac.new(key, digestmod=hashlib.sha256)
    mac.update(channel.encode("utf-8"))
    mac.update(b"\0")
    mac.update(data[:-TAG_LEN])
    mac.update(bytes(TAG_LEN))
    return mac.digest()


def sign(msg, channel, key_bytes, sender, counter=None, utime=None):
    """Signs `msg` (an lcm-gen -p message with an `auth` field) for `channel`: sets
    msg.auth.sender, .counter (default: max(last + 1, utime) for this channel in this
    process), .utime (default: now) and .tag. Returns the encoded message, to publish."""
    if utime is None:
        utime = now_utime()
    if counter is None:
        counter = max(_last_counter.get(channel, 0) + 1, utime)
        _last_counter[channel] = counter
    msg.auth.sender = sender
    msg.auth.counter = counter
    msg.auth.utime = utime
    msg.auth.tag = bytes(TAG_LEN)
    data = msg.encode()
    if data[-TAG_LEN:] != bytes(TAG_LEN):
        raise ValueError("%s: auth is not the last field" % type(msg).__name__)
    tag = tag_of(data, channel, key_bytes)
    msg.auth.tag = tag
    return data[:-TAG_LEN] + tag


def unsigned(msg, sender="", counter=0, utime=0):
    """Gives `msg` an unsigned auth (a zero tag; by default no sender either). Returns the
    encoded message."""
    msg.auth.sender = sender
    msg.auth.counter = counter
    msg.auth.utime = utime
    msg.auth.tag = bytes(TAG_LEN)
    return msg.encode()


def verify(data, channel, key_bytes):
    """Whether the encoded message `data` carries the right tag for `channel` (in constant
    time). Checks neither the counter nor the time."""
    if len(data) < TAG_LEN or data[-TAG_LEN:] == bytes(TAG_LEN):
        return False
    return hmac.compare_digest(tag_of(data, channel, key_bytes), data[-TAG_LEN:])
