//! The contract's constant names in JSON: read wherever an integer is expected, written by
//! `--names` where a field owns the constants (docs/lcmtool.md).
//!
//! LCM constants belong to a type, not to a field, so two rules say which goes where:
//!
//! - **Reading** (`pub`, `json2log`): a string in an integer field (scalar or array element)
//!   of a type is the constant of that name among the type's constants *of the field's integer
//!   type*; another name is an error listing the valid ones. A type without constants of that
//!   integer type takes no names there (the string is an error of the JSON, as before).
//! - **Writing** (`echo --names`, `log2json --names`): a constant belongs to the integer field
//!   of the same integer type whose name, upper-cased and followed by `_`, starts the
//!   constant's name (`task` ↔ `TASK_*`, `state` ↔ `STATE_*`); when several fields match, the
//!   longest name wins. A field's value is written as the first such constant (in `.lcm`
//!   order) that has it, else as its number.

use lcm::schema::{ConstValue, Constant, MemberType, Primitive, Schema};
use serde_json::Value;

use crate::jsonl::Error;

/// Replaces, in `value` (the JSON of a message of `schema`'s type), every constant name that
/// stands in an integer field by its number. Values that are not where the schema expects them
/// are left for the decoder to report.
pub fn resolve_names(schema: &Schema, value: &mut Value) -> Result<(), Error> {
    resolve_struct(schema, value, "")
}

/// Replaces, in `value` (the JSON of a message of `schema`'s type), the value of every field
/// that owns constants by the name of the constant with that value, if there is one.
pub fn write_names(schema: &Schema, value: &mut Value) {
    write_struct(schema, value);
}

/// The integer type of a member, if it is one.
fn integer(ty: MemberType) -> Option<Primitive> {
    match ty {
        MemberType::Primitive(p) if p.is_integer() => Some(p),
        _ => None,
    }
}

/// Calls `f` on every element at `depth` levels of arrays below `v`, with its JSON path.
fn for_leaves(v: &mut Value, depth: usize, path: &str, f: &mut dyn FnMut(&mut Value, &str)) {
    if depth == 0 {
        f(v, path);
    } else if let Value::Array(a) = v {
        for (i, e) in a.iter_mut().enumerate() {
            for_leaves(e, depth - 1, &format!("{path}[{i}]"), f);
        }
    }
}

fn resolve_struct(schema: &Schema, value: &mut Value, path: &str) -> Result<(), Error> {
    let Value::Object(o) = value else {
        return Ok(());
    };
    let mut error = None;
    for m in schema.members() {
        let Some(v) = o.get_mut(m.name) else {
            continue;
        };
        let here = if path.is_empty() {
            m.name.to_string()
        } else {
            format!("{path}.{}", m.name)
        };
        match m.ty {
            MemberType::Named(sub) => {
                let sub = sub();
                for_leaves(v, m.dims.len(), &here, &mut |leaf, p| {
                    if error.is_none() {
                        error = resolve_struct(sub, leaf, p).err();
                    }
                });
            }
            MemberType::Primitive(p) if p.is_integer() => {
                let candidates: Vec<&Constant> =
                    schema.constants().iter().filter(|c| c.ty == p).collect();
                if candidates.is_empty() {
                    continue;
                }
                for_leaves(v, m.dims.len(), &here, &mut |leaf, at| {
                    let Value::String(name) = leaf else {
                        return;
                    };
                    match candidates.iter().find(|c| c.name == name.as_str()) {
                        Some(Constant {
                            value: ConstValue::Int(n),
                            ..
                        }) => *leaf = Value::from(*n),
                        _ => {
                            if error.is_none() {
                                error = Some(unknown(schema, at, p, name, &candidates));
                            }
                        }
                    }
                });
            }
            MemberType::Primitive(_) => {}
        }
        if let Some(e) = error {
            return Err(e);
        }
    }
    Ok(())
}

fn unknown(schema: &Schema, at: &str, p: Primitive, name: &str, valid: &[&Constant]) -> Error {
    let names: Vec<&str> = valid.iter().map(|c| c.name).collect();
    Error::Constant(format!(
        "{at}: unknown constant {name:?}; the {} constants of {} are {}",
        p.lcm_name(),
        schema.name,
        names.join(", ")
    ))
}

/// The constants that `--names` writes for each member of `schema` (by member index).
fn owned_constants(schema: &Schema) -> Vec<Vec<&'static Constant>> {
    let members = schema.members();
    let mut owned = vec![Vec::new(); members.len()];
    for c in schema.constants() {
        let owner = members
            .iter()
            .enumerate()
            .filter(|(_, m)| integer(m.ty) == Some(c.ty))
            .filter(|(_, m)| {
                c.name
                    .strip_prefix(m.name.to_uppercase().as_str())
                    .is_some_and(|rest| rest.starts_with('_'))
            })
            .max_by_key(|(_, m)| m.name.len());
        if let Some((i, _)) = owner {
            owned[i].push(c);
        }
    }
    owned
}

fn write_struct(schema: &Schema, value: &mut Value) {
    let Value::Object(o) = value else {
        return;
    };
    let owned = owned_constants(schema);
    for (m, constants) in schema.members().iter().zip(&owned) {
        let Some(v) = o.get_mut(m.name) else {
            continue;
        };
        match m.ty {
            MemberType::Named(sub) => {
                let sub = sub();
                for_leaves(v, m.dims.len(), "", &mut |leaf, _| write_struct(sub, leaf));
            }
            MemberType::Primitive(_) if !constants.is_empty() => {
                for_leaves(v, m.dims.len(), "", &mut |leaf, _| {
                    let Some(n) = leaf.as_i64() else {
                        return;
                    };
                    if let Some(c) = constants.iter().find(|c| c.value == ConstValue::Int(n)) {
                        *leaf = Value::String(c.name.to_string());
                    }
                });
            }
            MemberType::Primitive(_) => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lcm::schema::{Dim, Kind, Member};
    use serde_json::json;

    static INNER: Schema = Schema {
        name: "t.inner_t",
        kind: Kind::Struct {
            members: &[
                Member {
                    name: "mode",
                    ty: MemberType::Primitive(Primitive::Int16),
                    dims: &[Dim::Var("n")],
                },
                Member {
                    name: "mode_source",
                    ty: MemberType::Primitive(Primitive::Int16),
                    dims: &[],
                },
                Member {
                    name: "other",
                    ty: MemberType::Primitive(Primitive::Int32),
                    dims: &[],
                },
                Member {
                    name: "x",
                    ty: MemberType::Primitive(Primitive::Double),
                    dims: &[],
                },
            ],
            constants: &[
                Constant {
                    name: "MODE_A",
                    ty: Primitive::Int16,
                    value: ConstValue::Int(1),
                },
                Constant {
                    name: "MODE_SOURCE_B",
                    ty: Primitive::Int16,
                    value: ConstValue::Int(2),
                },
                Constant {
                    name: "MODE_ALIAS",
                    ty: Primitive::Int16,
                    value: ConstValue::Int(1),
                },
                Constant {
                    name: "OTHER_C",
                    ty: Primitive::Int8,
                    value: ConstValue::Int(3),
                },
            ],
        },
    };

    fn inner() -> &'static Schema {
        &INNER
    }

    static OUTER: Schema = Schema {
        name: "t.outer_t",
        kind: Kind::Struct {
            members: &[Member {
                name: "items",
                ty: MemberType::Named(inner),
                dims: &[Dim::Const(2)],
            }],
            constants: &[],
        },
    };

    #[test]
    fn names_are_read_by_integer_type_and_written_by_prefix() {
        let mut v = json!({"items": [
            {"mode": ["MODE_A", 2, "MODE_SOURCE_B"], "mode_source": "MODE_ALIAS", "other": 3},
            {"mode": [], "mode_source": 2, "other": "OTHER_C", "x": "NaN"},
        ]});
        // OTHER_C is an int8_t constant: no name of an int32_t field (the decoder says so).
        resolve_names(&OUTER, &mut v).unwrap();
        assert_eq!(v["items"][0]["mode"], json!([1, 2, 2]));
        assert_eq!(v["items"][0]["mode_source"], json!(1));
        assert_eq!(v["items"][1]["other"], json!("OTHER_C"));
        assert_eq!(v["items"][1]["x"], json!("NaN"));

        write_names(&OUTER, &mut v);
        // MODE_SOURCE_B belongs to mode_source (the longer prefix); MODE_A comes before its
        // alias; OTHER_C is not of other's type.
        assert_eq!(v["items"][0]["mode"], json!(["MODE_A", 2, 2]));
        assert_eq!(v["items"][0]["mode_source"], json!(1));
        assert_eq!(v["items"][1]["mode_source"], json!("MODE_SOURCE_B"));
        assert_eq!(v["items"][0]["other"], json!(3));

        let mut bad = json!({"items": [{}, {"mode": [1, "MODE_Z"]}]});
        let e = resolve_names(&OUTER, &mut bad).unwrap_err().to_string();
        assert_eq!(
            e,
            "items[1].mode[1]: unknown constant \"MODE_Z\"; the int16_t constants \
             of t.inner_t are MODE_A, MODE_SOURCE_B, MODE_ALIAS"
        );
    }

    /// The schema of every type names the members its JSON has.
    #[test]
    fn schemas_name_the_json_members() {
        for t in lcmtypes::REGISTRY.types() {
            let schema = (t.schema)();
            assert_eq!(schema.name, t.name);
            let v = (t.decode_json)(&(t.encode_json)(json!({})).unwrap()).unwrap();
            let mut keys: Vec<&str> = v.as_object().unwrap().keys().map(|k| k.as_str()).collect();
            let mut members: Vec<&str> = schema.members().iter().map(|m| m.name).collect();
            keys.sort_unstable();
            members.sort_unstable();
            assert_eq!(keys, members, "{}", t.name);
        }
    }

    /// Every constant of the contract that --names writes comes back through the reading rule.
    #[test]
    fn the_contract_s_names_round_trip() {
        let mut named = 0;
        for t in lcmtypes::REGISTRY.types() {
            let schema = (t.schema)();
            for (m, owned) in schema.members().iter().zip(owned_constants(schema)) {
                for c in owned {
                    let ConstValue::Int(n) = c.value else {
                        panic!("{}: {} is not an integer", schema.name, c.name)
                    };
                    // The value, inside as many arrays as the member has dimensions.
                    let mut leaf = json!(n);
                    for _ in m.dims {
                        leaf = json!([leaf]);
                    }
                    let mut v = json!({ m.name: leaf.clone() });
                    write_names(schema, &mut v);
                    let mut written = &v[m.name];
                    for _ in m.dims {
                        written = &written[0];
                    }
                    assert!(written.is_string(), "{}.{}: {v}", schema.name, m.name);
                    resolve_names(schema, &mut v).unwrap();
                    assert_eq!(v[m.name], leaf);
                    named += 1;
                }
            }
        }
        assert!(named >= 5, "{named}");
    }
}
