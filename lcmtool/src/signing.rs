//! The types that carry an `auth` field: signing them for `pub`, checking them for
//! `echo --verify`.

use auth::{Key, Security, Signed, Signer, Verifier};
use lcmtypes::grasp::{
    ExecutorStatus, MocapScene, Plan, ResetRequest, RobotState, TaskRequest, TaskStatus,
};

use crate::jsonl::Error;

/// Decodes JSON into a message of a signed type, signs it for `channel`, encodes it.
pub type SignJson = fn(serde_json::Value, &str, &mut Signer) -> Result<Vec<u8>, Error>;

/// Checks an encoded message of a signed type received on `channel` (`None`: it does not
/// decode, so it is reported as such by `echo` already).
type CheckBytes = fn(&mut Verifier, &str, &[u8], i64) -> Option<Result<(), auth::Refusal>>;

struct SignedType {
    name: &'static str,
    fingerprint: u64,
    sign: SignJson,
    check: CheckBytes,
}

const fn entry<M>() -> SignedType
where
    M: Signed + serde::de::DeserializeOwned,
{
    SignedType {
        name: M::TYPE_NAME,
        fingerprint: M::FINGERPRINT,
        sign: sign_json::<M>,
        check: check_bytes::<M>,
    }
}

/// Every type with an `auth` field (a test checks that this covers the registry).
const SIGNED: &[SignedType] = &[
    entry::<Plan>(),
    entry::<TaskRequest>(),
    entry::<MocapScene>(),
    entry::<RobotState>(),
    entry::<ResetRequest>(),
    entry::<ExecutorStatus>(),
    entry::<TaskStatus>(),
];

fn sign_json<M: Signed + serde::de::DeserializeOwned>(
    value: serde_json::Value,
    channel: &str,
    signer: &mut Signer,
) -> Result<Vec<u8>, Error> {
    let mut msg: M = lcm::json::from_value(value).map_err(|source| lcm::Error::Json {
        type_name: M::TYPE_NAME,
        source,
    })?;
    // Encoding first reports a message that cannot be encoded (which `sign` leaves unsigned).
    msg.encode()?;
    signer.sign(channel, &mut msg);
    Ok(msg.encode()?)
}

fn check_bytes<M: Signed>(
    verifier: &mut Verifier,
    channel: &str,
    data: &[u8],
    now: i64,
) -> Option<Result<(), auth::Refusal>> {
    let msg = M::decode(data).ok()?;
    Some(verifier.check(channel, &msg, now))
}

/// How to sign JSON of the type named `type_name` (`package.name`), if it has an `auth` field.
pub fn signer_of(type_name: &str) -> Option<SignJson> {
    SIGNED.iter().find(|t| t.name == type_name).map(|t| t.sign)
}

/// Checks what `echo --verify` prints.
pub struct EchoVerifier {
    verifier: Verifier,
}

impl EchoVerifier {
    /// A verifier with this key and the stack's window.
    pub fn new(key: Key) -> EchoVerifier {
        EchoVerifier {
            verifier: Verifier::new(&Security::Keyed(key), auth::DEFAULT_WINDOW),
        }
    }

    /// `"ok"` or the sentence of the refusal, for a message of a signed type; `None` for any
    /// other message (or one that does not decode).
    pub fn check(&mut self, channel: &str, data: &[u8]) -> Option<String> {
        let fingerprint = lcm::fingerprint_of(data)?;
        let t = SIGNED.iter().find(|t| t.fingerprint == fingerprint)?;
        match (t.check)(&mut self.verifier, channel, data, lcm::utime_now())? {
            Ok(()) => Some("ok".into()),
            Err(refusal) => Some(refusal.describe(channel)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcm::Message;

    /// A type has an `auth` field exactly when it is in [`SIGNED`].
    #[test]
    fn signed_covers_every_type_with_auth() {
        for t in lcmtypes::REGISTRY.types() {
            // The default message, through JSON, shows the fields.
            let fields = (t.decode_json)(&default_bytes(t)).expect("the default decodes");
            let has_auth = fields.get("auth").is_some();
            assert_eq!(
                has_auth,
                signer_of(t.name).is_some(),
                "{}: auth field {has_auth} but SIGNED disagrees",
                t.name
            );
        }
    }

    fn default_bytes(t: &lcm::TypeInfo) -> Vec<u8> {
        (t.encode_json)(serde_json::json!({})).expect("the default encodes")
    }

    #[test]
    fn sign_then_check() {
        let key = Key::from_bytes([3; 32]);
        let mut signer = Signer::new(&Security::Keyed(key.clone()), "lcmtool");
        let sign = signer_of("grasp.reset_request_t").unwrap();
        let data = sign(
            serde_json::json!({"reason": "x"}),
            "EXECUTOR_RESET",
            &mut signer,
        )
        .unwrap();
        let msg = ResetRequest::decode(&data).unwrap();
        assert_eq!(msg.auth.sender, "lcmtool");
        assert_eq!(msg.reason, "x");
        let mut v = EchoVerifier::new(key);
        assert_eq!(v.check("EXECUTOR_RESET", &data).as_deref(), Some("ok"));
        assert!(v
            .check("EXECUTOR_RESET", &data)
            .unwrap()
            .starts_with("EXECUTOR_RESET from lcmtool replayed"));
        assert!(v.check("OTHER", &data).unwrap().contains("bad tag"));
        let stop = lcmtypes::grasp::StopRequest::default().encode().unwrap();
        assert_eq!(v.check("EXECUTOR_STOP", &stop), None);
    }
}
