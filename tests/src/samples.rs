//! Random messages of any LCM type, built from its `.lcm` definition, as JSON that the
//! generated types deserialize: the size members agree with their arrays, strings mix ASCII,
//! multi-byte UTF-8 and empty ones, enums take defined values. Seeded, so failures repeat.

use lcmgen::{Dimension, Primitive, TypeDef, TypeRef, TypeSet};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde_json::{json, Map, Value};

const STRINGS: &[&str] = &[
    "",
    "a",
    "hand",
    "объект",
    "把手",
    "tab\tand \"quote\"",
    "ε=0.4 😀",
];

/// The set of all `.lcm` types (contract and tests), parsed with the project's generator.
pub fn type_set() -> TypeSet {
    TypeSet::parse_files(&crate::all_lcm_files()).expect("the .lcm files parse")
}

/// A random value of the type named `full_name`, as JSON. `depth` bounds recursive types.
pub fn sample(set: &TypeSet, full_name: &str, rng: &mut ChaCha8Rng, depth: usize) -> Value {
    let def = set
        .get(full_name)
        .unwrap_or_else(|| panic!("unknown type {full_name}"));
    match def {
        TypeDef::Enum(e) => json!(e.values[rng.gen_range(0..e.values.len())].1),
        TypeDef::Struct(s) => {
            let mut o = Map::new();
            // Size members first: pick lengths, then fill arrays to match.
            let mut sizes = std::collections::HashMap::new();
            for m in &s.members {
                if let TypeRef::Primitive(p) = m.ty {
                    if p.is_array_size()
                        && s.members
                            .iter()
                            .any(|a| a.dims.contains(&Dimension::Var(m.name.clone())))
                    {
                        let max = if depth == 0 { 0 } else { 3 };
                        sizes.insert(m.name.clone(), rng.gen_range(0..=max) as i64);
                    }
                }
            }
            for m in &s.members {
                let v = if let Some(n) = sizes.get(&m.name) {
                    json!(n)
                } else {
                    array(set, &m.ty, &m.dims, &sizes, rng, depth)
                };
                o.insert(m.name.clone(), v);
            }
            Value::Object(o)
        }
    }
}

fn array(
    set: &TypeSet,
    ty: &TypeRef,
    dims: &[Dimension],
    sizes: &std::collections::HashMap<String, i64>,
    rng: &mut ChaCha8Rng,
    depth: usize,
) -> Value {
    match dims.split_first() {
        None => scalar(set, ty, rng, depth),
        Some((d, rest)) => {
            let n = match d {
                Dimension::Const(n) => *n,
                Dimension::Var(s) => sizes[s] as usize,
            };
            Value::Array(
                (0..n)
                    .map(|_| array(set, ty, rest, sizes, rng, depth))
                    .collect(),
            )
        }
    }
}

fn scalar(set: &TypeSet, ty: &TypeRef, rng: &mut ChaCha8Rng, depth: usize) -> Value {
    match ty {
        TypeRef::Named(n) => sample(set, n, rng, depth.saturating_sub(1)),
        TypeRef::Primitive(p) => match p {
            Primitive::Int8 => json!(rng.gen::<i8>()),
            Primitive::Int16 => json!(rng.gen::<i16>()),
            Primitive::Int32 => json!(rng.gen::<i32>()),
            Primitive::Int64 => json!(rng.gen::<i64>()),
            Primitive::Byte => json!(rng.gen::<u8>()),
            Primitive::Float => json!(rng.gen_range(-1e6f32..1e6f32)),
            Primitive::Double => {
                let mantissa: f64 = rng.gen_range(-1.0..1.0);
                json!(mantissa * 10f64.powi(rng.gen_range(-30..30)))
            }
            Primitive::String => json!(STRINGS[rng.gen_range(0..STRINGS.len())]),
            Primitive::Boolean => json!(rng.gen::<bool>()),
        },
    }
}

/// Whether two JSON values are equal, numbers within a relative 1e-6 (a `float` printed by
/// Python is the double nearest the single, Rust prints the shortest single).
pub fn json_close(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Number(x), Value::Number(y)) => {
            if x == y {
                return true;
            }
            match (x.as_f64(), y.as_f64()) {
                (Some(x), Some(y)) => (x - y).abs() <= 1e-6 * x.abs().max(y.abs()),
                _ => false,
            }
        }
        (Value::Array(x), Value::Array(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(a, b)| json_close(a, b))
        }
        (Value::Object(x), Value::Object(y)) => {
            x.len() == y.len()
                && x.iter()
                    .all(|(k, v)| y.get(k).is_some_and(|w| json_close(v, w)))
        }
        _ => a == b,
    }
}
