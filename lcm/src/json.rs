//! The JSON form of messages that tools print and read ([`crate::TypeInfo`]'s `decode_json`
//! and `encode_json`): serde_json's, except that a `float` or `double` that is not finite is a
//! string, so that every value comes back bit for bit:
//!
//! | value                                   | JSON                                      |
//! |-----------------------------------------|-------------------------------------------|
//! | a finite number                         | the number, shortest exact form (`-0.0`)  |
//! | +∞, −∞                                  | `"Infinity"`, `"-Infinity"`               |
//! | the quiet NaN (`f64::NAN`, `f32::NAN`)  | `"NaN"`                                   |
//! | any other NaN (sign, payload)           | `"NaN:0x"` and its bits in hex: 16 digits for a `double` (`"NaN:0xfff8000000000000"`), 8 for a `float` |
//!
//! serde_json alone writes every non-finite number as `null`, which reads back as nothing.
//! [`to_value`] and [`from_value`] are serde_json's `to_value` and `from_value` with this one
//! difference; any other string where a number is expected is still an error.

use serde::de::{self, DeserializeOwned, IntoDeserializer, Visitor};
use serde::ser::{self, Serialize};
use serde_json::{Map, Value};

/// The JSON string of the quiet NaN.
pub const NAN: &str = "NaN";
/// The JSON string of +∞.
pub const INFINITY: &str = "Infinity";
/// The JSON string of −∞.
pub const NEG_INFINITY: &str = "-Infinity";
/// What starts the JSON string of a NaN other than the quiet one (its bits follow, in hex).
pub const NAN_BITS_PREFIX: &str = "NaN:0x";

/// What a string in place of a number may be, for error messages.
const EXPECTED: &str =
    "a number, \"NaN\", \"Infinity\", \"-Infinity\" or \"NaN:0x\" and the NaN's bits in hex";

/// The JSON string of a non-finite `double`; `None` for a finite one.
pub fn f64_nonfinite_text(v: f64) -> Option<String> {
    if v.is_finite() {
        None
    } else if v.is_nan() {
        Some(if v.to_bits() == f64::NAN.to_bits() {
            NAN.to_string()
        } else {
            format!("{NAN_BITS_PREFIX}{:016x}", v.to_bits())
        })
    } else if v > 0.0 {
        Some(INFINITY.to_string())
    } else {
        Some(NEG_INFINITY.to_string())
    }
}

/// The JSON string of a non-finite `float`; `None` for a finite one.
pub fn f32_nonfinite_text(v: f32) -> Option<String> {
    if v.is_finite() {
        None
    } else if v.is_nan() {
        Some(if v.to_bits() == f32::NAN.to_bits() {
            NAN.to_string()
        } else {
            format!("{NAN_BITS_PREFIX}{:08x}", v.to_bits())
        })
    } else if v > 0.0 {
        Some(INFINITY.to_string())
    } else {
        Some(NEG_INFINITY.to_string())
    }
}

/// The `double` a JSON string stands for (see the module's doc), if it is one of the forms.
pub fn f64_from_text(s: &str) -> Option<f64> {
    match s {
        NAN => Some(f64::NAN),
        INFINITY => Some(f64::INFINITY),
        NEG_INFINITY => Some(f64::NEG_INFINITY),
        _ => {
            let hex = s.strip_prefix(NAN_BITS_PREFIX)?;
            if hex.len() != 16 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
                return None;
            }
            let v = f64::from_bits(u64::from_str_radix(hex, 16).ok()?);
            v.is_nan().then_some(v)
        }
    }
}

/// The `float` a JSON string stands for (see the module's doc), if it is one of the forms.
pub fn f32_from_text(s: &str) -> Option<f32> {
    match s {
        NAN => Some(f32::NAN),
        INFINITY => Some(f32::INFINITY),
        NEG_INFINITY => Some(f32::NEG_INFINITY),
        _ => {
            let hex = s.strip_prefix(NAN_BITS_PREFIX)?;
            if hex.len() != 8 || !hex.bytes().all(|b| b.is_ascii_hexdigit()) {
                return None;
            }
            let v = f32::from_bits(u32::from_str_radix(hex, 16).ok()?);
            v.is_nan().then_some(v)
        }
    }
}

/// `value` as JSON, as `serde_json::to_value` gives it but with non-finite numbers as the
/// strings of the module's doc.
pub fn to_value<T: Serialize + ?Sized>(value: &T) -> serde_json::Result<Value> {
    value.serialize(ValueSerializer)
}

/// A `T` from JSON, as `serde_json::from_value` reads it but also taking the strings of the
/// module's doc where a `float` or `double` is expected.
pub fn from_value<T: DeserializeOwned>(value: Value) -> serde_json::Result<T> {
    T::deserialize(ValueDeserializer(value))
}

// ---------------------------------------------------------------------------------------------
// Serializing.

struct ValueSerializer;

fn key_error() -> serde_json::Error {
    ser::Error::custom("a map key must be a string or a number")
}

impl ser::Serializer for ValueSerializer {
    type Ok = Value;
    type Error = serde_json::Error;
    type SerializeSeq = SeqSerializer;
    type SerializeTuple = SeqSerializer;
    type SerializeTupleStruct = SeqSerializer;
    type SerializeTupleVariant = VariantSerializer<SeqSerializer>;
    type SerializeMap = MapSerializer;
    type SerializeStruct = MapSerializer;
    type SerializeStructVariant = VariantSerializer<MapSerializer>;

    fn serialize_bool(self, v: bool) -> serde_json::Result<Value> {
        Ok(Value::Bool(v))
    }
    fn serialize_i8(self, v: i8) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_i16(self, v: i16) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_i32(self, v: i32) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_i64(self, v: i64) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_i128(self, v: i128) -> serde_json::Result<Value> {
        serde_json::to_value(v)
    }
    fn serialize_u8(self, v: u8) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_u16(self, v: u16) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_u32(self, v: u32) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_u64(self, v: u64) -> serde_json::Result<Value> {
        Ok(Value::from(v))
    }
    fn serialize_u128(self, v: u128) -> serde_json::Result<Value> {
        serde_json::to_value(v)
    }
    fn serialize_f32(self, v: f32) -> serde_json::Result<Value> {
        Ok(f32_nonfinite_text(v).map_or_else(|| Value::from(v), Value::String))
    }
    fn serialize_f64(self, v: f64) -> serde_json::Result<Value> {
        Ok(f64_nonfinite_text(v).map_or_else(|| Value::from(v), Value::String))
    }
    fn serialize_char(self, v: char) -> serde_json::Result<Value> {
        Ok(Value::String(v.to_string()))
    }
    fn serialize_str(self, v: &str) -> serde_json::Result<Value> {
        Ok(Value::String(v.to_string()))
    }
    fn serialize_bytes(self, v: &[u8]) -> serde_json::Result<Value> {
        Ok(Value::Array(v.iter().map(|b| Value::from(*b)).collect()))
    }
    fn serialize_none(self) -> serde_json::Result<Value> {
        Ok(Value::Null)
    }
    fn serialize_some<T: Serialize + ?Sized>(self, value: &T) -> serde_json::Result<Value> {
        value.serialize(self)
    }
    fn serialize_unit(self) -> serde_json::Result<Value> {
        Ok(Value::Null)
    }
    fn serialize_unit_struct(self, _name: &'static str) -> serde_json::Result<Value> {
        Ok(Value::Null)
    }
    fn serialize_unit_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
    ) -> serde_json::Result<Value> {
        Ok(Value::String(variant.to_string()))
    }
    fn serialize_newtype_struct<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        value: &T,
    ) -> serde_json::Result<Value> {
        value.serialize(self)
    }
    fn serialize_newtype_variant<T: Serialize + ?Sized>(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        value: &T,
    ) -> serde_json::Result<Value> {
        let mut o = Map::new();
        o.insert(variant.to_string(), to_value(value)?);
        Ok(Value::Object(o))
    }
    fn serialize_seq(self, len: Option<usize>) -> serde_json::Result<SeqSerializer> {
        Ok(SeqSerializer(Vec::with_capacity(len.unwrap_or(0))))
    }
    fn serialize_tuple(self, len: usize) -> serde_json::Result<SeqSerializer> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_struct(
        self,
        _name: &'static str,
        len: usize,
    ) -> serde_json::Result<SeqSerializer> {
        self.serialize_seq(Some(len))
    }
    fn serialize_tuple_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        len: usize,
    ) -> serde_json::Result<VariantSerializer<SeqSerializer>> {
        Ok(VariantSerializer {
            variant,
            inner: SeqSerializer(Vec::with_capacity(len)),
        })
    }
    fn serialize_map(self, _len: Option<usize>) -> serde_json::Result<MapSerializer> {
        Ok(MapSerializer {
            map: Map::new(),
            key: None,
        })
    }
    fn serialize_struct(
        self,
        _name: &'static str,
        len: usize,
    ) -> serde_json::Result<MapSerializer> {
        self.serialize_map(Some(len))
    }
    fn serialize_struct_variant(
        self,
        _name: &'static str,
        _index: u32,
        variant: &'static str,
        _len: usize,
    ) -> serde_json::Result<VariantSerializer<MapSerializer>> {
        Ok(VariantSerializer {
            variant,
            inner: MapSerializer {
                map: Map::new(),
                key: None,
            },
        })
    }
}

struct SeqSerializer(Vec<Value>);

impl ser::SerializeSeq for SeqSerializer {
    type Ok = Value;
    type Error = serde_json::Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> serde_json::Result<()> {
        self.0.push(to_value(value)?);
        Ok(())
    }
    fn end(self) -> serde_json::Result<Value> {
        Ok(Value::Array(self.0))
    }
}

impl ser::SerializeTuple for SeqSerializer {
    type Ok = Value;
    type Error = serde_json::Error;
    fn serialize_element<T: Serialize + ?Sized>(&mut self, value: &T) -> serde_json::Result<()> {
        ser::SerializeSeq::serialize_element(self, value)
    }
    fn end(self) -> serde_json::Result<Value> {
        ser::SerializeSeq::end(self)
    }
}

impl ser::SerializeTupleStruct for SeqSerializer {
    type Ok = Value;
    type Error = serde_json::Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> serde_json::Result<()> {
        ser::SerializeSeq::serialize_element(self, value)
    }
    fn end(self) -> serde_json::Result<Value> {
        ser::SerializeSeq::end(self)
    }
}

struct MapSerializer {
    map: Map<String, Value>,
    key: Option<String>,
}

impl ser::SerializeMap for MapSerializer {
    type Ok = Value;
    type Error = serde_json::Error;
    fn serialize_key<T: Serialize + ?Sized>(&mut self, key: &T) -> serde_json::Result<()> {
        self.key = Some(match serde_json::to_value(key)? {
            Value::String(s) => s,
            Value::Number(n) => n.to_string(),
            _ => return Err(key_error()),
        });
        Ok(())
    }
    fn serialize_value<T: Serialize + ?Sized>(&mut self, value: &T) -> serde_json::Result<()> {
        let key = self.key.take().ok_or_else(key_error)?;
        self.map.insert(key, to_value(value)?);
        Ok(())
    }
    fn end(self) -> serde_json::Result<Value> {
        Ok(Value::Object(self.map))
    }
}

impl ser::SerializeStruct for MapSerializer {
    type Ok = Value;
    type Error = serde_json::Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> serde_json::Result<()> {
        self.map.insert(key.to_string(), to_value(value)?);
        Ok(())
    }
    fn end(self) -> serde_json::Result<Value> {
        Ok(Value::Object(self.map))
    }
}

/// An enum variant with data: `{variant: data}`.
struct VariantSerializer<S> {
    variant: &'static str,
    inner: S,
}

impl<S> VariantSerializer<S> {
    fn wrap(variant: &'static str, v: Value) -> Value {
        let mut o = Map::new();
        o.insert(variant.to_string(), v);
        Value::Object(o)
    }
}

impl ser::SerializeTupleVariant for VariantSerializer<SeqSerializer> {
    type Ok = Value;
    type Error = serde_json::Error;
    fn serialize_field<T: Serialize + ?Sized>(&mut self, value: &T) -> serde_json::Result<()> {
        ser::SerializeSeq::serialize_element(&mut self.inner, value)
    }
    fn end(self) -> serde_json::Result<Value> {
        Ok(Self::wrap(
            self.variant,
            ser::SerializeSeq::end(self.inner)?,
        ))
    }
}

impl ser::SerializeStructVariant for VariantSerializer<MapSerializer> {
    type Ok = Value;
    type Error = serde_json::Error;
    fn serialize_field<T: Serialize + ?Sized>(
        &mut self,
        key: &'static str,
        value: &T,
    ) -> serde_json::Result<()> {
        ser::SerializeStruct::serialize_field(&mut self.inner, key, value)
    }
    fn end(self) -> serde_json::Result<Value> {
        Ok(Self::wrap(
            self.variant,
            ser::SerializeStruct::end(self.inner)?,
        ))
    }
}

// ---------------------------------------------------------------------------------------------
// Deserializing.

struct ValueDeserializer(Value);

impl<'de> de::Deserializer<'de> for ValueDeserializer {
    type Error = serde_json::Error;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> serde_json::Result<V::Value> {
        match self.0 {
            Value::Null => visitor.visit_unit(),
            Value::Bool(b) => visitor.visit_bool(b),
            Value::Number(n) => {
                if let Some(u) = n.as_u64() {
                    visitor.visit_u64(u)
                } else if let Some(i) = n.as_i64() {
                    visitor.visit_i64(i)
                } else {
                    // Without arbitrary_precision, a number is one of the three.
                    visitor.visit_f64(n.as_f64().unwrap_or(f64::NAN))
                }
            }
            Value::String(s) => visitor.visit_string(s),
            Value::Array(a) => {
                let len = a.len();
                let mut seq = SeqAccess(a.into_iter());
                let v = visitor.visit_seq(&mut seq)?;
                if seq.0.len() == 0 {
                    Ok(v)
                } else {
                    Err(de::Error::invalid_length(len, &"fewer elements in array"))
                }
            }
            Value::Object(o) => {
                let len = o.len();
                let mut map = MapAccess {
                    iter: o.into_iter(),
                    value: None,
                };
                let v = visitor.visit_map(&mut map)?;
                if map.iter.len() == 0 {
                    Ok(v)
                } else {
                    Err(de::Error::invalid_length(len, &"fewer elements in map"))
                }
            }
        }
    }

    fn deserialize_f64<V: Visitor<'de>>(self, visitor: V) -> serde_json::Result<V::Value> {
        match self.0 {
            Value::String(s) => match f64_from_text(&s) {
                Some(v) => visitor.visit_f64(v),
                None => Err(de::Error::invalid_value(de::Unexpected::Str(&s), &EXPECTED)),
            },
            other => ValueDeserializer(other).deserialize_any(visitor),
        }
    }

    fn deserialize_f32<V: Visitor<'de>>(self, visitor: V) -> serde_json::Result<V::Value> {
        match self.0 {
            Value::String(s) => match f32_from_text(&s) {
                Some(v) => visitor.visit_f32(v),
                None => Err(de::Error::invalid_value(de::Unexpected::Str(&s), &EXPECTED)),
            },
            other => ValueDeserializer(other).deserialize_any(visitor),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> serde_json::Result<V::Value> {
        match self.0 {
            Value::Null => visitor.visit_none(),
            other => visitor.visit_some(ValueDeserializer(other)),
        }
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> serde_json::Result<V::Value> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        variants: &'static [&'static str],
        visitor: V,
    ) -> serde_json::Result<V::Value> {
        match self.0 {
            // A unit variant by its name; the generated types have no other enums.
            Value::String(s) => visitor.visit_enum(s.into_deserializer()),
            other => de::Deserializer::deserialize_enum(other, name, variants, visitor),
        }
    }

    fn deserialize_ignored_any<V: Visitor<'de>>(self, visitor: V) -> serde_json::Result<V::Value> {
        visitor.visit_unit()
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 char str string bytes byte_buf unit
        unit_struct seq tuple tuple_struct map struct identifier
    }
}

struct SeqAccess(std::vec::IntoIter<Value>);

impl<'de> de::SeqAccess<'de> for SeqAccess {
    type Error = serde_json::Error;
    fn next_element_seed<T: de::DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> serde_json::Result<Option<T::Value>> {
        self.0
            .next()
            .map(|v| seed.deserialize(ValueDeserializer(v)))
            .transpose()
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
}

struct MapAccess {
    iter: <Map<String, Value> as IntoIterator>::IntoIter,
    value: Option<Value>,
}

impl<'de> de::MapAccess<'de> for MapAccess {
    type Error = serde_json::Error;
    fn next_key_seed<K: de::DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> serde_json::Result<Option<K::Value>> {
        match self.iter.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(ValueDeserializer(Value::String(k)))
                    .map(Some)
            }
            None => Ok(None),
        }
    }
    fn next_value_seed<V: de::DeserializeSeed<'de>>(
        &mut self,
        seed: V,
    ) -> serde_json::Result<V::Value> {
        match self.value.take() {
            Some(v) => seed.deserialize(ValueDeserializer(v)),
            None => Err(de::Error::custom("a map value without its key")),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.iter.len())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct T {
        d: f64,
        f: f32,
        a: [f64; 2],
        v: Vec<f32>,
        i: i8,
        h: [i16; 2],
        s: String,
    }

    #[test]
    fn non_finite_numbers_are_strings_and_come_back_bit_for_bit() {
        let doubles = [
            f64::NAN,
            -f64::NAN,
            f64::from_bits(0x7ff0_0000_0000_0001),
            f64::from_bits(0xfff8_0000_0000_1234),
            f64::INFINITY,
            f64::NEG_INFINITY,
            -0.0,
            5e-324,
            f64::MAX,
            0.1 + 0.2,
        ];
        let floats = [
            f32::NAN,
            -f32::NAN,
            f32::from_bits(0x7f80_0001),
            f32::INFINITY,
            f32::NEG_INFINITY,
            -0.0,
            f32::from_bits(1),
            f32::MIN_POSITIVE,
            f32::MAX,
            0.1 + 0.2,
        ];
        for (&d, &f) in doubles.iter().zip(&floats) {
            let t = T {
                d,
                f,
                a: [d, 1.5],
                v: vec![f, f],
                i: -128,
                h: [i16::MIN, i16::MAX],
                s: "x".into(),
            };
            let v = to_value(&t).unwrap();
            // Through text, as the tools write and read it.
            let text = serde_json::to_string(&v).unwrap();
            let back: T = from_value(serde_json::from_str(&text).unwrap()).unwrap();
            assert_eq!(back.d.to_bits(), d.to_bits(), "{text}");
            assert_eq!(back.a[0].to_bits(), d.to_bits(), "{text}");
            assert_eq!(back.f.to_bits(), f.to_bits(), "{text}");
            assert_eq!(back.v[1].to_bits(), f.to_bits(), "{text}");
            assert_eq!((back.i, back.h, back.s.as_str()), (-128, t.h, "x"));
            // Finite numbers as serde_json writes them.
            if d.is_finite() {
                assert_eq!(v["d"], serde_json::to_value(d).unwrap());
            }
        }
        assert_eq!(to_value(&f64::NAN).unwrap(), "NaN");
        assert_eq!(to_value(&-f64::INFINITY).unwrap(), "-Infinity");
        assert_eq!(to_value(&-f64::NAN).unwrap(), "NaN:0xfff8000000000000");
        assert_eq!(to_value(&-f32::NAN).unwrap(), "NaN:0xffc00000");
    }

    #[test]
    fn bad_numbers_are_errors() {
        let ok =
            serde_json::json!({"d": 1, "f": 2, "a": [1, 2], "v": [], "i": 1, "h": [0, 0], "s": ""});
        assert!(from_value::<T>(ok.clone()).is_ok());
        for (field, bad, needle) in [
            (
                "d",
                serde_json::json!("nan"),
                "invalid value: string \"nan\"",
            ),
            ("d", serde_json::json!("NaN:0x7fc00000"), "invalid value"),
            (
                "f",
                serde_json::json!("NaN:0x7ff8000000000000"),
                "invalid value",
            ),
            (
                "d",
                serde_json::json!("NaN:0x3ff0000000000000"),
                "invalid value",
            ),
            ("d", serde_json::json!(null), "invalid type: null"),
            ("i", serde_json::json!(128), "invalid value: integer `128`"),
            (
                "i",
                serde_json::json!("x"),
                "invalid type: string \"x\", expected i8",
            ),
            ("a", serde_json::json!([1, 2, 3]), "invalid length 3"),
            ("a", serde_json::json!([1]), "invalid length 1"),
        ] {
            let mut v = ok.clone();
            v[field] = bad;
            let e = from_value::<T>(v).unwrap_err().to_string();
            assert!(e.contains(needle), "{field}: {e}");
        }
        let mut v = ok;
        v["zz"] = serde_json::json!(1);
        let e = from_value::<T>(v).unwrap_err().to_string();
        assert!(e.contains("unknown field `zz`"), "{e}");
    }
}
