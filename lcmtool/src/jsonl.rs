//! The JSON-lines form of LCM messages shared by `echo`, `log2json` and `json2log`.

use lcm::{Registry, TypeInfo};
use serde_json::{json, Map, Value};

/// The one error type of `lcmtool`.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// From the LCM layer (transport, codec, log files).
    #[error(transparent)]
    Lcm(#[from] lcm::Error),
    /// Text that is not JSON.
    #[error("{0}: invalid JSON: {1}")]
    Json(String, serde_json::Error),
    /// A file that cannot be read or written.
    #[error("{0}: {1}")]
    Io(String, std::io::Error),
    /// A type name that is not ours.
    #[error("unknown type {0:?} (see `lcmtool types`)")]
    UnknownType(String),
    /// A JSON line that does not describe an event.
    #[error("{0}")]
    Event(String),
    /// An error at a line of an input file.
    #[error("{0}: {1}")]
    Line(String, Box<Error>),
    /// From the key handling.
    #[error(transparent)]
    Auth(#[from] auth::Error),
    /// Bad arguments.
    #[error("{0}")]
    Usage(String),
    /// A constant name that the field's type does not have.
    #[error("{0}")]
    Constant(String),
    /// A log file that `json2log` did not write, because of the error.
    #[error("{1} ({0} not written)")]
    NotWritten(String, Box<Error>),
}

/// The type named `name`: its full LCM name (`grasp.pose_t`) or, when unambiguous, its
/// short name (`pose_t`).
pub fn find_type(registry: &Registry, name: &str) -> Result<&'static TypeInfo, Error> {
    if let Some(t) = registry.by_name(name) {
        return Ok(t);
    }
    let mut short = registry
        .types()
        .iter()
        .filter(|t| t.name.rsplit('.').next() == Some(name));
    match (short.next(), short.next()) {
        (Some(t), None) => Ok(t),
        _ => Err(Error::UnknownType(name.to_string())),
    }
}

fn hex(data: &[u8]) -> String {
    data.iter().map(|b| format!("{b:02x}")).collect()
}

fn unhex(s: &str) -> Option<Vec<u8>> {
    if !s.len().is_multiple_of(2) {
        return None;
    }
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(s.get(i..i + 2)?, 16).ok())
        .collect()
}

/// One message as a JSON object: `event` (logs only), `channel`, `utime`, `type` and `msg`;
/// a message that is not of a known type, or does not decode, carries `type` (null when
/// unknown), `fingerprint`, `error` and its bytes as `data_hex` instead of `msg`. With
/// `names`, the fields that own constants show them by name ([`crate::names::write_names`]).
pub fn event_to_json(
    registry: &Registry,
    event: Option<i64>,
    channel: &str,
    utime: i64,
    data: &[u8],
    names: bool,
) -> Value {
    let mut o = Map::new();
    if let Some(n) = event {
        o.insert("event".into(), json!(n));
    }
    o.insert("channel".into(), json!(channel));
    o.insert("utime".into(), json!(utime));
    let fingerprint = lcm::fingerprint_of(data);
    match registry.identify(data) {
        Some(t) => match (t.decode_json)(data) {
            Ok(mut msg) => {
                if names {
                    crate::names::write_names((t.schema)(), &mut msg);
                }
                o.insert("type".into(), json!(t.name));
                o.insert("msg".into(), msg);
            }
            Err(e) => {
                o.insert("type".into(), json!(t.name));
                o.insert("error".into(), json!(e.to_string()));
            }
        },
        None => {
            o.insert("type".into(), Value::Null);
            o.insert("error".into(), json!("unknown type"));
        }
    }
    if !o.contains_key("msg") {
        o.insert(
            "fingerprint".into(),
            fingerprint.map_or(Value::Null, |f| json!(format!("{f:#018x}"))),
        );
        o.insert("size".into(), json!(data.len()));
        o.insert("data_hex".into(), json!(hex(data)));
    }
    Value::Object(o)
}

/// One event read back from JSON by [`json_to_event`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JsonEvent {
    /// The event number the JSON gives (`event`, as `log2json` prints it), if any.
    pub event: Option<i64>,
    /// The channel.
    pub channel: String,
    /// The timestamp (µs).
    pub utime: i64,
    /// The encoded message.
    pub data: Vec<u8>,
}

/// A message of type `t` from its JSON (constant names taken where integers go, see
/// [`crate::names`]), encoded.
pub fn encode_msg(t: &TypeInfo, mut msg: Value) -> Result<Vec<u8>, Error> {
    crate::names::resolve_names((t.schema)(), &mut msg)?;
    Ok((t.encode_json)(msg)?)
}

/// The reverse of [`event_to_json`]: event number (when the JSON has one), channel, utime and
/// encoded bytes.
pub fn json_to_event(registry: &Registry, v: Value) -> Result<JsonEvent, Error> {
    let Value::Object(mut o) = v else {
        return Err(Error::Event("expected a JSON object".into()));
    };
    let event = match o.get("event") {
        None | Some(Value::Null) => None,
        Some(n) => Some(n.as_i64().filter(|n| *n >= 0).ok_or_else(|| {
            Error::Event(format!(
                "\"event\" must be a non-negative integer (got {n})"
            ))
        })?),
    };
    let channel = match o.remove("channel") {
        Some(Value::String(c)) => c,
        _ => return Err(Error::Event("missing \"channel\" (a string)".into())),
    };
    let utime = o
        .get("utime")
        .and_then(Value::as_i64)
        .ok_or_else(|| Error::Event("missing \"utime\" (an integer)".into()))?;
    let event_of = |data| JsonEvent {
        event,
        channel,
        utime,
        data,
    };
    if let Some(msg) = o.remove("msg") {
        let name = o
            .get("type")
            .and_then(Value::as_str)
            .ok_or_else(|| Error::Event("\"msg\" needs a \"type\"".into()))?;
        let t = find_type(registry, name)?;
        return Ok(event_of(encode_msg(t, msg)?));
    }
    if let Some(h) = o.get("data_hex").and_then(Value::as_str) {
        let data = unhex(h).ok_or_else(|| Error::Event("\"data_hex\" is not hex".into()))?;
        return Ok(event_of(data));
    }
    Err(Error::Event(
        "needs \"msg\" with \"type\", or \"data_hex\"".into(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcm::Message;

    #[test]
    fn known_unknown_and_bad_messages_round_trip() {
        let reg = &lcmtypes::REGISTRY;
        let pose = lcmtypes::grasp::Pose {
            position: [1.0, 2.0, 3.0],
            orientation: [1.0, 0.0, 0.0, 0.0],
        };
        let good = pose.encode().unwrap();
        let mut unknown = good.clone();
        unknown[0] ^= 0xff;
        let truncated = good[..20].to_vec();
        for data in [good, unknown, truncated] {
            let v = event_to_json(reg, Some(3), "CH", 42, &data, false);
            let back = json_to_event(reg, v.clone()).unwrap();
            let want = JsonEvent {
                event: Some(3),
                channel: "CH".into(),
                utime: 42,
                data: data.clone(),
            };
            assert_eq!(back, want, "{v}");
            // Without a number (lines of `echo`): none.
            let v = event_to_json(reg, None, "CH", 42, &data, false);
            assert_eq!(json_to_event(reg, v).unwrap().event, None);
        }
        for bad in [json!(-1), json!(1.5), json!("3")] {
            let mut v = event_to_json(reg, Some(3), "CH", 42, &[1, 2, 3], false);
            v["event"] = bad.clone();
            let err = json_to_event(reg, v).unwrap_err().to_string();
            assert!(
                err.contains("\"event\" must be a non-negative integer"),
                "{bad}: {err}"
            );
        }
        let v = event_to_json(reg, None, "CH", 1, &[1, 2, 3], false);
        assert_eq!(v["type"], Value::Null);
        assert_eq!(v["fingerprint"], Value::Null);
        assert_eq!(v["data_hex"], "010203");
    }

    #[test]
    fn types_by_full_or_short_name() {
        let reg = &lcmtypes::REGISTRY;
        assert_eq!(find_type(reg, "grasp.plan_t").unwrap().name, "grasp.plan_t");
        assert_eq!(find_type(reg, "plan_t").unwrap().name, "grasp.plan_t");
        assert!(find_type(reg, "nope_t").is_err());
    }
}
