//! Emits Rust for a [`TypeSet`]: one module per LCM package, a struct per LCM struct, a
//! newtype per enum, and a registry of every type.
//!
//! The generated code implements `lcm::Message` (encode, decode, fingerprint, the exact
//! encoded size that encoding reserves up front, and decoding into an existing value, reusing
//! its strings and vectors), serde's `Serialize`/`Deserialize` with every field under its
//! `.lcm` name, and `lcm::schema::Described` (members, dimensions and constants, for tools).
//! Scalars map to Rust primitives (`byte` is `u8`, `boolean` is `bool`), constant-size
//! dimensions of at most 32 to arrays, all others to `Vec`. Arrays of fixed-size primitives
//! are read and written in bulk (one bounds check per array), and constant-size arrays are
//! decoded in place, with no temporary vector. A struct's name loses its `_t` suffix and
//! becomes UpperCamelCase (`mocap_scene_t` is `MocapScene`); members and constants keep
//! their names.

use std::collections::BTreeMap;
use std::fmt::Write;

use crate::ast::{Dimension, EnumDef, Member, Primitive, StructDef, TypeDef, TypeRef};
use crate::{Error, TypeSet};

/// Options of the Rust emitter.
#[derive(Debug, Clone)]
pub struct Options {
    /// The path under which the generated file is included (`crate` when it is included at
    /// the root of a crate).
    pub root: String,
    /// Whether to emit `ALL_TYPES` and `REGISTRY`, listing every type.
    pub registry: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            root: "crate".to_string(),
            registry: true,
        }
    }
}

/// Arrays up to this size become Rust arrays (serde and `Default` stop at 32).
const MAX_RUST_ARRAY: usize = 32;

const KEYWORDS: &[&str] = &[
    "as", "break", "const", "continue", "else", "enum", "extern", "false", "fn", "for", "if",
    "impl", "in", "let", "loop", "match", "mod", "move", "mut", "pub", "ref", "return", "static",
    "struct", "trait", "true", "type", "unsafe", "use", "where", "while", "async", "await", "dyn",
    "abstract", "become", "box", "do", "final", "macro", "override", "priv", "typeof", "unsized",
    "virtual", "yield", "try", "gen",
];
const NOT_RAW: &[&str] = &["self", "Self", "super", "crate", "_"];

/// The Rust identifier for an LCM member or constant name, and whether serde must rename it.
fn rust_ident(name: &str) -> (String, bool) {
    if NOT_RAW.contains(&name) {
        (format!("{name}_"), true)
    } else if KEYWORDS.contains(&name) {
        (format!("r#{name}"), false)
    } else {
        (name.to_string(), false)
    }
}

/// The Rust type name for an LCM type's short name: `_t` dropped, UpperCamelCase.
pub fn rust_type_name(short: &str) -> String {
    let base = short
        .strip_suffix("_t")
        .filter(|b| !b.is_empty())
        .unwrap_or(short);
    let mut out = String::new();
    for part in base.split('_').filter(|p| !p.is_empty()) {
        let mut chars = part.chars();
        if let Some(c) = chars.next() {
            out.extend(c.to_uppercase());
            out.push_str(chars.as_str());
        }
    }
    if out.is_empty() || out.starts_with(|c: char| c.is_ascii_digit()) {
        out.insert(0, 'T');
    }
    if KEYWORDS.contains(&out.as_str()) || NOT_RAW.contains(&out.as_str()) {
        out.push('_');
    }
    out
}

fn module_path(package: &str) -> Vec<String> {
    package
        .split('.')
        .filter(|p| !p.is_empty())
        .map(|p| rust_ident(p).0)
        .collect()
}

/// The expression for a size member already decoded: `self.<ident>` (the decoders fill
/// `self` member by member, and LCM declares a size member before its arrays).
fn size_ref(name: &str) -> String {
    format!("self.{}", rust_ident(name).0)
}

struct Emitter<'a> {
    set: &'a TypeSet,
    opts: &'a Options,
}

fn doc(out: &mut String, indent: &str, comment: &Option<String>) {
    if let Some(c) = comment {
        for line in c.lines() {
            let _ = writeln!(out, "{indent}/// {}", line.replace("```", "'''"));
        }
    }
}

impl<'a> Emitter<'a> {
    fn type_path(&self, full: &str) -> String {
        let def = self.set.get(full).expect("checked by TypeSet");
        let mut p = vec![self.opts.root.clone()];
        p.extend(module_path(def.package()));
        p.push(rust_type_name(def.name()));
        p.join("::")
    }

    fn elem_type(&self, ty: &TypeRef) -> String {
        match ty {
            TypeRef::Primitive(p) => primitive_type(*p).to_string(),
            TypeRef::Named(n) => self.type_path(n),
        }
    }

    fn member_type(&self, ty: &TypeRef, dims: &[Dimension]) -> String {
        match dims.split_first() {
            None => self.elem_type(ty),
            Some((Dimension::Const(n), rest)) if *n <= MAX_RUST_ARRAY => {
                format!("[{}; {n}]", self.member_type(ty, rest))
            }
            Some((_, rest)) => format!("::std::vec::Vec<{}>", self.member_type(ty, rest)),
        }
    }

    /// The Rust type of `ty` if it is a primitive of fixed size on the wire (every primitive
    /// but `string`): arrays of those are read and written in bulk.
    fn scalar(&self, ty: &TypeRef) -> Option<&'static str> {
        match ty {
            TypeRef::Primitive(Primitive::String) | TypeRef::Named(_) => None,
            TypeRef::Primitive(p) => Some(primitive_type(*p)),
        }
    }

    /// Whether `ty` names a struct (which has `Default` and decodes in place).
    fn is_struct(&self, ty: &TypeRef) -> bool {
        matches!(ty, TypeRef::Named(n) if matches!(self.set.get(n), Some(TypeDef::Struct(_))))
    }

    /// The encoded size of every value of `ty` with the given remaining dimensions, if they
    /// all have the same (no string and no variable-length array anywhere inside).
    ///
    /// The recursion into member types ends: it follows only constant dimensions, and
    /// `TypeSet` refuses a type that contains itself through those.
    fn fixed_size(&self, ty: &TypeRef, dims: &[Dimension]) -> Option<usize> {
        let mut count = 1usize;
        for d in dims {
            match d {
                Dimension::Const(k) => count = count.checked_mul(*k)?,
                Dimension::Var(_) => return None,
            }
        }
        let one = match ty {
            TypeRef::Primitive(Primitive::String) => return None,
            TypeRef::Primitive(p) => p.min_encoded_size(),
            TypeRef::Named(n) => match self.set.get(n).expect("checked by TypeSet") {
                TypeDef::Enum(_) => 4,
                TypeDef::Struct(s) => s.members.iter().try_fold(0usize, |sum, m| {
                    sum.checked_add(self.fixed_size(&m.ty, &m.dims)?)
                })?,
            },
        };
        count.checked_mul(one)
    }

    /// An expression for the encoded size of `var` (a reference to a value of `m`'s type
    /// with the given remaining dimensions), at nesting `depth`.
    fn size_expr(&self, m: &Member, dims: &[Dimension], var: &str, depth: usize) -> String {
        if let Some(k) = self.fixed_size(&m.ty, dims) {
            return k.to_string();
        }
        match dims.split_first() {
            None => match &m.ty {
                TypeRef::Primitive(_) => format!("::lcm::codec::string_size({var})"),
                TypeRef::Named(_) => format!("::lcm::Message::encoded_body_size({var})"),
            },
            Some((_, rest)) => {
                if let Some(k) = self.fixed_size(&m.ty, rest) {
                    return format!("{var}.len() * {k}");
                }
                let inner = format!("v{depth}");
                format!(
                    "{var}.iter().map(|{inner}| {}).sum::<usize>()",
                    self.size_expr(m, rest, &inner, depth + 1)
                )
            }
        }
    }

    /// Minimum encoded size of a value of `ty` with the given remaining dimensions.
    fn min_size(&self, ty: &TypeRef, dims: &[Dimension]) -> usize {
        let mut n = self.set.type_min_size(ty);
        for d in dims {
            match d {
                Dimension::Const(k) => n = n.saturating_mul(*k),
                Dimension::Var(_) => return 0,
            }
        }
        n
    }

    fn default_expr(&self, dims: &[Dimension]) -> String {
        match dims.split_first() {
            None => "::core::default::Default::default()".to_string(),
            Some((Dimension::Const(n), rest)) if *n <= MAX_RUST_ARRAY => {
                format!("::core::array::from_fn(|_| {})", self.default_expr(rest))
            }
            Some((Dimension::Const(n), rest)) => {
                format!("(0..{n}).map(|_| {}).collect()", self.default_expr(rest))
            }
            Some((Dimension::Var(_), _)) => "::std::vec::Vec::new()".to_string(),
        }
    }

    fn encode_value(
        &self,
        out: &mut String,
        m: &Member,
        dims: &[Dimension],
        var: &str,
        depth: usize,
    ) {
        let ind = "        ".to_string() + &"    ".repeat(depth);
        let field = &m.name;
        match dims.split_first() {
            None => {
                let line = match &m.ty {
                    TypeRef::Primitive(p) => match p {
                        Primitive::Int8 => format!("enc.write_i8(*{var});"),
                        Primitive::Int16 => format!("enc.write_i16(*{var});"),
                        Primitive::Int32 => format!("enc.write_i32(*{var});"),
                        Primitive::Int64 => format!("enc.write_i64(*{var});"),
                        Primitive::Byte => format!("enc.write_u8(*{var});"),
                        Primitive::Float => format!("enc.write_f32(*{var});"),
                        Primitive::Double => format!("enc.write_f64(*{var});"),
                        Primitive::Boolean => format!("enc.write_bool(*{var});"),
                        Primitive::String => format!("enc.write_string({var}, {field:?})?;"),
                    },
                    TypeRef::Named(_) => format!("::lcm::Message::encode_body({var}, enc)?;"),
                };
                let _ = writeln!(out, "{ind}{line}");
            }
            Some((d, rest)) => {
                match d {
                    Dimension::Var(size) => {
                        let size = rust_ident(size).0;
                        let _ = writeln!(
                            out,
                            "{ind}::lcm::codec::check_len({field:?}, self.{size} as i64, {var}.len())?;"
                        );
                    }
                    Dimension::Const(n) if *n > MAX_RUST_ARRAY => {
                        let _ = writeln!(
                            out,
                            "{ind}::lcm::codec::check_len({field:?}, {n}, {var}.len())?;"
                        );
                    }
                    Dimension::Const(_) => {}
                }
                if let (true, Some(t)) = (rest.is_empty(), self.scalar(&m.ty)) {
                    let _ = writeln!(out, "{ind}enc.write_scalars::<{t}>(&{var}[..]);");
                    return;
                }
                let inner = format!("v{depth}");
                let _ = writeln!(out, "{ind}for {inner} in {var}.iter() {{");
                self.encode_value(out, m, rest, &inner, depth + 1);
                let _ = writeln!(out, "{ind}}}");
            }
        }
    }

    /// An expression decoding a new value of `m`'s type with the given remaining dimensions
    /// (inside `decode_body_into`, where the size members are in `self`).
    fn decode_value(&self, m: &Member, dims: &[Dimension]) -> String {
        let field = &m.name;
        match dims.split_first() {
            None => match &m.ty {
                TypeRef::Primitive(p) => match p {
                    Primitive::Int8 => "dec.read_i8()?".into(),
                    Primitive::Int16 => "dec.read_i16()?".into(),
                    Primitive::Int32 => "dec.read_i32()?".into(),
                    Primitive::Int64 => "dec.read_i64()?".into(),
                    Primitive::Byte => "dec.read_u8()?".into(),
                    Primitive::Float => "dec.read_f32()?".into(),
                    Primitive::Double => "dec.read_f64()?".into(),
                    Primitive::Boolean => "dec.read_bool()?".into(),
                    Primitive::String => format!("dec.read_string({field:?})?"),
                },
                TypeRef::Named(n) => {
                    format!(
                        "<{} as ::lcm::Message>::decode_body(dec)?",
                        self.type_path(n)
                    )
                }
            },
            Some((d, rest)) => {
                let min = self.min_size(&m.ty, rest);
                if let (true, Some(t)) = (rest.is_empty(), self.scalar(&m.ty)) {
                    // One bounds check for the whole array, whose errors are those of
                    // `array_len` and `fixed_len` (which `read_scalar_*` repeats).
                    return match d {
                        Dimension::Var(s) => format!(
                            "{{ let n = dec.array_len({field:?}, {} as i64, {min})?; dec.read_scalar_vec::<{t}>(n)? }}",
                            size_ref(s)
                        ),
                        Dimension::Const(n) if *n <= MAX_RUST_ARRAY => {
                            format!("dec.read_scalar_array::<{t}, {n}>()?")
                        }
                        Dimension::Const(n) => format!("dec.read_scalar_vec::<{t}>({n})?"),
                    };
                }
                let inner = self.decode_value(m, rest);
                match d {
                    Dimension::Const(n) if *n <= MAX_RUST_ARRAY => {
                        // Filled in place: defaults first (empty strings and vectors allocate
                        // nothing), each overwritten as decoded, so no temporary vector.
                        format!(
                            "{{ dec.fixed_len({n}, {min})?; let mut a: {} = {}; for x in a.iter_mut() {{ *x = {inner}; }} a }}",
                            self.member_type(&m.ty, dims),
                            self.default_expr(dims)
                        )
                    }
                    _ => {
                        let len = match d {
                            Dimension::Var(s) => {
                                format!("dec.array_len({field:?}, {} as i64, {min})?", size_ref(s))
                            }
                            Dimension::Const(n) => format!("dec.fixed_len({n}, {min})?"),
                        };
                        format!(
                            "{{ let n = {len}; let mut a = dec.vec_for(n, {min}); for _ in 0..n {{ a.push({inner}); }} a }}"
                        )
                    }
                }
            }
        }
    }

    /// The statements of `decode_body_into` that decode member `m` into `self.<ident>`,
    /// reusing the strings and vectors it holds: in place for scalars, strings, nested
    /// structs and one-dimensional arrays of them; other arrays are decoded afresh.
    fn decode_into_member(&self, m: &Member) -> String {
        let field = &m.name;
        let (ident, _) = rust_ident(&m.name);
        let target = format!("self.{ident}");
        // Decodes one element into `x` (a `&mut` to it), for strings and named types.
        let into = |x: &str| match &m.ty {
            TypeRef::Primitive(Primitive::String) => {
                format!("dec.read_string_into({x}, {field:?})?;")
            }
            _ => format!("::lcm::Message::decode_body_into({x}, dec)?;"),
        };
        match (m.dims.as_slice(), self.scalar(&m.ty)) {
            ([], Some(_)) => format!("{target} = {};", self.decode_value(m, &m.dims)),
            ([Dimension::Const(n)], Some(_)) if *n <= MAX_RUST_ARRAY => {
                format!("{target} = {};", self.decode_value(m, &m.dims))
            }
            ([], None) => into(&format!("&mut {target}")),
            ([d], Some(t)) => {
                let min = self.min_size(&m.ty, &[]);
                let n = match d {
                    Dimension::Var(s) => {
                        format!("dec.array_len({field:?}, {} as i64, {min})?", size_ref(s))
                    }
                    Dimension::Const(n) => n.to_string(),
                };
                format!("{{ let n = {n}; dec.read_scalar_vec_into::<{t}>(&mut {target}, n)?; }}")
            }
            ([d], None) => {
                let min = self.min_size(&m.ty, &[]);
                let n = match d {
                    Dimension::Var(s) => {
                        format!("dec.array_len({field:?}, {} as i64, {min})?", size_ref(s))
                    }
                    Dimension::Const(n) => format!("dec.fixed_len({n}, {min})?"),
                };
                if matches!(d, Dimension::Const(n) if *n <= MAX_RUST_ARRAY) {
                    return format!(
                        "{{ {n}; for x in {target}.iter_mut() {{ {} }} }}",
                        into("x")
                    );
                }
                // The elements already there are decoded into; the rest are pushed, a struct
                // as its default decoded into in place (returning it by value and moving it
                // into the vector costs more than decoding it). `reserve_for` bounds the
                // capacity by the bytes left, so a length on the wire never sizes an
                // allocation unchecked.
                let push = if self.is_struct(&m.ty) {
                    format!(
                        "a.push(::core::default::Default::default()); if let Some(x) = a.last_mut() {{ {} }}",
                        into("x")
                    )
                } else {
                    format!("a.push({});", self.decode_value(m, &[]))
                };
                format!(
                    "{{ let n = {n}; let a = &mut {target}; a.truncate(n); dec.reserve_for(a, n, {min}); for x in a.iter_mut() {{ {} }} while a.len() < n {{ {push} }} }}",
                    into("x"),
                )
            }
            _ => format!("{target} = {};", self.decode_value(m, &m.dims)),
        }
    }

    fn emit_struct(&self, out: &mut String, s: &StructDef, full: &str) -> Result<(), Error> {
        let name = rust_type_name(&s.name);
        let fp = self.set.fingerprint(self.set.get(full).expect("present"));
        let min = self
            .set
            .min_encoded_size(self.set.get(full).expect("present"));
        if s.comment.is_some() {
            doc(out, "", &s.comment);
            out.push_str("///\n");
        }
        let _ = writeln!(
            out,
            "/// LCM type `{full}` (fingerprint `{fp:#018x}`), from `{}`.",
            s.file.rsplit('/').next().unwrap_or(&s.file)
        );
        out.push_str(
            "#[derive(Debug, Clone, PartialEq, ::serde::Serialize, ::serde::Deserialize)]\n",
        );
        out.push_str("#[serde(default, deny_unknown_fields)]\n");
        let _ = writeln!(out, "pub struct {name} {{");
        for m in &s.members {
            doc(out, "    ", &m.comment);
            let (ident, rename) = rust_ident(&m.name);
            if rename {
                let _ = writeln!(out, "    #[serde(rename = {:?})]", m.name);
            }
            let _ = writeln!(
                out,
                "    pub {ident}: {},",
                self.member_type(&m.ty, &m.dims)
            );
        }
        out.push_str("}\n\n");

        if !s.constants.is_empty() {
            let _ = writeln!(out, "impl {name} {{");
            for c in &s.constants {
                doc(out, "    ", &c.comment);
                let (ident, _) = rust_ident(&c.name);
                let (ty, value) = match c.ty {
                    Primitive::Float | Primitive::Double => {
                        let v: f64 = c.value.parse().map_err(|_| {
                            Error::Semantic(format!("{full}.{}: bad value {}", c.name, c.value))
                        })?;
                        let ty = if c.ty == Primitive::Float {
                            "f32"
                        } else {
                            "f64"
                        };
                        (ty.to_string(), format!("{v:?}"))
                    }
                    p => {
                        let v = crate::parse::parse_int(&c.value).ok_or_else(|| {
                            Error::Semantic(format!("{full}.{}: bad value {}", c.name, c.value))
                        })?;
                        (self.elem_type(&TypeRef::Primitive(p)), v.to_string())
                    }
                };
                let _ = writeln!(
                    out,
                    "    /// `{} = {}` in the `.lcm` file.",
                    c.name, c.value
                );
                let _ = writeln!(out, "    pub const {ident}: {ty} = {value};");
            }
            out.push_str("}\n\n");
        }

        let _ = writeln!(out, "impl ::core::default::Default for {name} {{");
        out.push_str("    fn default() -> Self {\n        Self {\n");
        for m in &s.members {
            let (ident, _) = rust_ident(&m.name);
            let _ = writeln!(out, "            {ident}: {},", self.default_expr(&m.dims));
        }
        out.push_str("        }\n    }\n}\n\n");

        let _ = writeln!(out, "impl ::lcm::Message for {name} {{");
        let _ = writeln!(out, "    const TYPE_NAME: &'static str = {full:?};");
        let _ = writeln!(out, "    const FINGERPRINT: u64 = {fp:#018x};");
        let _ = writeln!(out, "    const MIN_ENCODED_SIZE: usize = {min};");
        // The exact size: the fixed-size members summed here, the others added at run time.
        let fixed: usize = s
            .members
            .iter()
            .filter_map(|m| self.fixed_size(&m.ty, &m.dims))
            .sum();
        let var: Vec<&Member> = s
            .members
            .iter()
            .filter(|m| self.fixed_size(&m.ty, &m.dims).is_none())
            .collect();
        let _ = writeln!(
            out,
            "    #[inline]\n    fn encoded_body_size(&self) -> usize {{"
        );
        let _ = writeln!(out, "        {fixed}");
        for m in var {
            let (ident, _) = rust_ident(&m.name);
            let _ = writeln!(
                out,
                "            + {{ let v = &self.{ident}; {} }}",
                self.size_expr(m, &m.dims, "v", 0)
            );
        }
        out.push_str("    }\n");
        let enc_name = if s.members.is_empty() { "_enc" } else { "enc" };
        let _ = writeln!(out, "    fn encode_body(&self, {enc_name}: &mut ::lcm::codec::Encoder) -> ::lcm::Result<()> {{");
        for m in &s.members {
            let (ident, _) = rust_ident(&m.name);
            let _ = writeln!(out, "        {{\n        let v = &self.{ident};");
            self.encode_value(out, m, &m.dims, "v", 0);
            out.push_str("        }\n");
        }
        out.push_str("        Ok(())\n    }\n");
        // A new value is its default decoded into in place: each member is written once,
        // where it stays, instead of being returned up through every level by value. (The
        // default allocates only constant-size arrays longer than 32, sized by the `.lcm`
        // file, never by the wire.)
        out.push_str(
            "    fn decode_body(dec: &mut ::lcm::codec::Decoder<'_>) -> ::lcm::Result<Self> {\n",
        );
        out.push_str("        let mut v = <Self as ::core::default::Default>::default();\n");
        out.push_str(
            "        ::lcm::Message::decode_body_into(&mut v, dec)?;\n        Ok(v)\n    }\n",
        );
        let dec_name = if s.members.is_empty() { "_dec" } else { "dec" };
        let _ = writeln!(out, "    fn decode_body_into(&mut self, {dec_name}: &mut ::lcm::codec::Decoder<'_>) -> ::lcm::Result<()> {{");
        for m in &s.members {
            let _ = writeln!(out, "        {}", self.decode_into_member(m));
        }
        out.push_str("        Ok(())\n    }\n}\n\n");
        self.emit_struct_schema(out, s, full, &name)?;
        Ok(())
    }

    /// The `lcm::schema::Described` implementation of a struct: members and constants.
    fn emit_struct_schema(
        &self,
        out: &mut String,
        s: &StructDef,
        full: &str,
        name: &str,
    ) -> Result<(), Error> {
        const S: &str = "::lcm::schema";
        let _ = writeln!(out, "impl {S}::Described for {name} {{");
        let _ = writeln!(out, "    fn schema() -> &'static {S}::Schema {{");
        let _ = writeln!(out, "        static SCHEMA: {S}::Schema = {S}::Schema {{");
        let _ = writeln!(out, "            name: {full:?},");
        let _ = writeln!(out, "            kind: {S}::Kind::Struct {{");
        out.push_str("                members: &[\n");
        for m in &s.members {
            let ty = match &m.ty {
                TypeRef::Primitive(p) => {
                    format!("{S}::MemberType::Primitive({S}::Primitive::{p:?})")
                }
                TypeRef::Named(n) => format!(
                    "{S}::MemberType::Named(<{} as {S}::Described>::schema)",
                    self.type_path(n)
                ),
            };
            let dims: Vec<String> = m
                .dims
                .iter()
                .map(|d| match d {
                    Dimension::Const(n) => format!("{S}::Dim::Const({n})"),
                    Dimension::Var(v) => format!("{S}::Dim::Var({v:?})"),
                })
                .collect();
            let _ = writeln!(
                out,
                "                    {S}::Member {{ name: {:?}, ty: {ty}, dims: &[{}] }},",
                m.name,
                dims.join(", ")
            );
        }
        out.push_str("                ],\n                constants: &[\n");
        for c in &s.constants {
            let value = match c.ty {
                Primitive::Float | Primitive::Double => {
                    let v: f64 = c.value.parse().map_err(|_| {
                        Error::Semantic(format!("{full}.{}: bad value {}", c.name, c.value))
                    })?;
                    format!("{S}::ConstValue::Float({v:?})")
                }
                _ => {
                    let v = crate::parse::parse_int(&c.value).ok_or_else(|| {
                        Error::Semantic(format!("{full}.{}: bad value {}", c.name, c.value))
                    })?;
                    format!("{S}::ConstValue::Int({v})")
                }
            };
            let _ = writeln!(
                out,
                "                    {S}::Constant {{ name: {:?}, ty: {S}::Primitive::{:?}, value: {value} }},",
                c.name, c.ty
            );
        }
        out.push_str(
            "                ],\n            },\n        };\n        &SCHEMA\n    }\n}\n\n",
        );
        Ok(())
    }

    fn emit_enum(&self, out: &mut String, e: &EnumDef, full: &str) {
        let name = rust_type_name(&e.name);
        let fp = self.set.fingerprint(self.set.get(full).expect("present"));
        if e.comment.is_some() {
            doc(out, "", &e.comment);
            out.push_str("///\n");
        }
        let _ = writeln!(
            out,
            "/// LCM enum `{full}` (fingerprint `{fp:#018x}`): an `int32_t` on the wire."
        );
        out.push_str("#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, ::serde::Serialize, ::serde::Deserialize)]\n");
        out.push_str("#[serde(try_from = \"i32\", into = \"i32\")]\n");
        let _ = writeln!(out, "pub struct {name}(i32);\n");
        let _ = writeln!(out, "impl {name} {{");
        for (v, value) in &e.values {
            let (ident, _) = rust_ident(v);
            let _ = writeln!(
                out,
                "    /// `{v} = {value}`.\n    pub const {ident}: {name} = {name}({value});"
            );
        }
        let values: Vec<String> = e.values.iter().map(|(_, v)| v.to_string()).collect();
        let _ = writeln!(
            out,
            "    /// The value as an integer.\n    pub fn value(self) -> i32 {{ self.0 }}"
        );
        let _ = writeln!(
            out,
            "    /// The enum value for `v`, if the enum defines it.\n    pub fn from_value(v: i32) -> ::core::option::Option<{name}> {{ match v {{ {} => Some({name}(v)), _ => None }} }}",
            values.join(" | ")
        );
        out.push_str("}\n\n");
        let first = e.values.first().map(|(_, v)| *v).unwrap_or(0);
        let _ = writeln!(out, "impl ::core::default::Default for {name} {{ fn default() -> Self {{ {name}({first}) }} }}\n");
        let _ = writeln!(out, "impl ::core::convert::From<{name}> for i32 {{ fn from(v: {name}) -> i32 {{ v.0 }} }}\n");
        let _ = writeln!(
            out,
            "impl ::core::convert::TryFrom<i32> for {name} {{\n    type Error = ::std::string::String;\n    fn try_from(v: i32) -> ::core::result::Result<Self, Self::Error> {{\n        {name}::from_value(v).ok_or_else(|| ::std::format!(\"{full}: unknown enum value {{v}}\"))\n    }}\n}}\n"
        );
        let _ = writeln!(out, "impl ::lcm::Message for {name} {{");
        let _ = writeln!(out, "    const TYPE_NAME: &'static str = {full:?};");
        let _ = writeln!(out, "    const FINGERPRINT: u64 = {fp:#018x};");
        out.push_str("    const MIN_ENCODED_SIZE: usize = 4;\n");
        out.push_str("    #[inline]\n    fn encoded_body_size(&self) -> usize { 4 }\n");
        out.push_str("    fn encode_body(&self, enc: &mut ::lcm::codec::Encoder) -> ::lcm::Result<()> { enc.write_i32(self.0); Ok(()) }\n");
        let _ = writeln!(
            out,
            "    fn decode_body(dec: &mut ::lcm::codec::Decoder<'_>) -> ::lcm::Result<Self> {{\n        let v = dec.read_i32()?;\n        {name}::from_value(v).ok_or(::lcm::Error::UnknownEnumValue {{ type_name: {full:?}, value: v }})\n    }}\n}}\n"
        );
        let values: Vec<String> = e
            .values
            .iter()
            .map(|(v, value)| format!("({v:?}, {value})"))
            .collect();
        let _ = writeln!(
            out,
            "impl ::lcm::schema::Described for {name} {{\n    fn schema() -> &'static ::lcm::schema::Schema {{\n        static SCHEMA: ::lcm::schema::Schema = ::lcm::schema::Schema {{\n            name: {full:?},\n            kind: ::lcm::schema::Kind::Enum {{ values: &[{}] }},\n        }};\n        &SCHEMA\n    }}\n}}\n",
            values.join(", ")
        );
    }
}

/// Generates the Rust source for every type of `set`.
pub fn generate(set: &TypeSet, opts: &Options) -> Result<String, Error> {
    let em = Emitter { set, opts };
    // Group by package, checking that Rust names do not collide.
    let mut packages: BTreeMap<String, Vec<&TypeDef>> = BTreeMap::new();
    for def in set.types() {
        packages
            .entry(def.package().to_string())
            .or_default()
            .push(def);
    }
    let mut bodies: BTreeMap<Vec<String>, String> = BTreeMap::new();
    for (package, defs) in &packages {
        let mut seen: BTreeMap<String, String> = BTreeMap::new();
        let mut body = String::new();
        for def in defs {
            let rname = rust_type_name(def.name());
            if let Some(prev) = seen.insert(rname.clone(), def.full_name()) {
                return Err(Error::Semantic(format!(
                    "types {prev} and {} would both be named {rname} in Rust",
                    def.full_name()
                )));
            }
            match def {
                TypeDef::Struct(s) => em.emit_struct(&mut body, s, &def.full_name())?,
                TypeDef::Enum(e) => em.emit_enum(&mut body, e, &def.full_name()),
            }
        }
        bodies.insert(module_path(package), body);
    }

    let mut out = String::new();
    out.push_str("// Generated by lcmgen from .lcm files. Do not edit.\n\n");
    // Emit nested modules: a package `a.b` lives in `mod a { mod b { … } }`.
    emit_modules(&mut out, &bodies, &[], 0);
    if opts.registry {
        out.push_str("/// Every LCM type generated here, for tools that look types up by name or fingerprint.\n");
        out.push_str("pub static ALL_TYPES: &[::lcm::TypeInfo] = &[\n");
        for def in set.types() {
            let _ = writeln!(
                out,
                "    ::lcm::TypeInfo::of::<{}>(),",
                em.type_path(&def.full_name())
            );
        }
        out.push_str("];\n\n");
        out.push_str("/// A registry of [`ALL_TYPES`].\npub static REGISTRY: ::lcm::Registry = ::lcm::Registry::new(ALL_TYPES);\n");
    }
    Ok(out)
}

fn emit_modules(
    out: &mut String,
    bodies: &BTreeMap<Vec<String>, String>,
    prefix: &[String],
    depth: usize,
) {
    if let Some(body) = bodies.get(prefix) {
        if prefix.is_empty() {
            out.push_str(body);
        } else {
            for line in body.lines() {
                if line.is_empty() {
                    out.push('\n');
                } else {
                    let _ = writeln!(out, "{}{line}", "    ".repeat(depth));
                }
            }
        }
    }
    let mut children: Vec<&String> = bodies
        .keys()
        .filter(|k| k.len() > prefix.len() && k.starts_with(prefix))
        .map(|k| &k[prefix.len()])
        .collect();
    children.dedup();
    for child in children {
        let ind = "    ".repeat(depth);
        let mut path = prefix.to_vec();
        path.push(child.clone());
        let _ = writeln!(out, "{ind}/// LCM package `{}`.", path.join("."));
        let _ = writeln!(
            out,
            "{ind}#[allow(non_snake_case, non_camel_case_types, clippy::all)]"
        );
        let _ = writeln!(out, "{ind}pub mod {child} {{");
        emit_modules(out, bodies, &path, depth + 1);
        let _ = writeln!(out, "{ind}}}\n");
    }
}

/// The Rust type of an LCM primitive.
fn primitive_type(p: Primitive) -> &'static str {
    match p {
        Primitive::Int8 => "i8",
        Primitive::Int16 => "i16",
        Primitive::Int32 => "i32",
        Primitive::Int64 => "i64",
        Primitive::Byte => "u8",
        Primitive::Float => "f32",
        Primitive::Double => "f64",
        Primitive::String => "::std::string::String",
        Primitive::Boolean => "bool",
    }
}
