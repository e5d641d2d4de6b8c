//! Fingerprints, computed exactly as `lcm-gen` computes them.
//!
//! LCM's type reference ("Fingerprint Computation"): a struct's base hash starts at
//! 0x12345678 and takes, for each member in order, its name, its type name if the type is
//! primitive, its number of dimensions, and each dimension's mode and size text; the struct's
//! name is not hashed. A type's fingerprint adds the fingerprints of its nested types (a type
//! already on the path counts 0, which makes recursive types finite) and rotates left by one.
//! `hash_update` works on signed 64-bit integers with an arithmetic right shift, and the byte
//! it adds is a C `char` (signed), which is why lengths and values are truncated to `i8`.

use crate::ast::{EnumDef, StructDef, TypeRef};

/// One step of `lcm-gen`'s hash: `((v << 8) ^ (v >> 55)) + c`, on signed 64-bit integers.
pub fn hash_update(v: i64, c: i8) -> i64 {
    (v.wrapping_shl(8) ^ (v >> 55)).wrapping_add(c as i64)
}

/// Hashes a string as `lcm-gen` does: its length, then each byte.
pub fn hash_string(mut v: i64, s: &str) -> i64 {
    v = hash_update(v, s.len() as i8);
    for b in s.bytes() {
        v = hash_update(v, b as i8);
    }
    v
}

/// The base hash of a struct (before nested types are added and the result rotated).
pub fn struct_base_hash(s: &StructDef) -> u64 {
    let mut v: i64 = 0x12345678;
    for m in &s.members {
        v = hash_string(v, &m.name);
        if let TypeRef::Primitive(p) = &m.ty {
            v = hash_string(v, p.lcm_name());
        }
        v = hash_update(v, m.dims.len() as i8);
        for d in &m.dims {
            v = hash_update(v, d.mode() as i8);
            v = hash_string(v, &d.size_text());
        }
    }
    v as u64
}

/// The hash of an enum: only its short name, so that values can be added over time (as
/// `lcm-gen` defines it). Enums are not rotated and take no nested types; this value is also
/// their fingerprint.
pub fn enum_hash(e: &EnumDef) -> u64 {
    hash_string(0x87654321, &e.name) as u64
}

/// Rotates a 64-bit hash left by one, the last step of a struct's fingerprint.
pub fn rotate(h: u64) -> u64 {
    h.rotate_left(1)
}
