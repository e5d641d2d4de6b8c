//! The parsed form of `.lcm` definitions.

/// LCM's primitive types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primitive {
    /// `int8_t`
    Int8,
    /// `int16_t`
    Int16,
    /// `int32_t`
    Int32,
    /// `int64_t`
    Int64,
    /// `byte` (unsigned 8 bits)
    Byte,
    /// `float` (IEEE 754 single)
    Float,
    /// `double` (IEEE 754 double)
    Double,
    /// `string` (UTF-8, length-prefixed, NUL-terminated on the wire)
    String,
    /// `boolean` (one byte on the wire)
    Boolean,
}

impl Primitive {
    /// Every primitive, in the order of the LCM reference.
    pub const ALL: [Primitive; 9] = [
        Primitive::Int8,
        Primitive::Int16,
        Primitive::Int32,
        Primitive::Int64,
        Primitive::Byte,
        Primitive::Float,
        Primitive::Double,
        Primitive::String,
        Primitive::Boolean,
    ];

    /// The name used in `.lcm` files (and hashed into fingerprints).
    pub fn lcm_name(self) -> &'static str {
        match self {
            Primitive::Int8 => "int8_t",
            Primitive::Int16 => "int16_t",
            Primitive::Int32 => "int32_t",
            Primitive::Int64 => "int64_t",
            Primitive::Byte => "byte",
            Primitive::Float => "float",
            Primitive::Double => "double",
            Primitive::String => "string",
            Primitive::Boolean => "boolean",
        }
    }

    /// The primitive named `name` in a `.lcm` file, if any.
    pub fn from_lcm_name(name: &str) -> Option<Primitive> {
        Primitive::ALL.into_iter().find(|p| p.lcm_name() == name)
    }

    /// Whether a member of this type may give the size of a variable-length array.
    pub fn is_array_size(self) -> bool {
        matches!(
            self,
            Primitive::Int8 | Primitive::Int16 | Primitive::Int32 | Primitive::Int64
        )
    }

    /// Whether a constant of this type may be declared.
    pub fn is_const_type(self) -> bool {
        self.is_array_size() || matches!(self, Primitive::Float | Primitive::Double)
    }

    /// The smallest encoding of one value, in bytes (a string's is its length and NUL).
    pub fn min_encoded_size(self) -> usize {
        match self {
            Primitive::Int8 | Primitive::Byte | Primitive::Boolean => 1,
            Primitive::Int16 => 2,
            Primitive::Int32 | Primitive::Float => 4,
            Primitive::Int64 | Primitive::Double => 8,
            Primitive::String => 5,
        }
    }
}

/// The type of a member: a primitive or a named struct or enum.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum TypeRef {
    /// A primitive type.
    Primitive(Primitive),
    /// A user type, fully qualified (`package.name`, or `name` without a package).
    Named(String),
}

/// One dimension of an array member.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dimension {
    /// A constant size, e.g. `[3]`.
    Const(usize),
    /// A size given by an earlier integer member of the same struct, e.g. `[num_points]`.
    Var(String),
}

impl Dimension {
    /// The mode code hashed into fingerprints (0 constant, 1 variable), as in `lcm-gen`.
    pub fn mode(&self) -> u8 {
        match self {
            Dimension::Const(_) => 0,
            Dimension::Var(_) => 1,
        }
    }

    /// The size as written in the `.lcm` file (hashed into fingerprints).
    pub fn size_text(&self) -> String {
        match self {
            Dimension::Const(n) => n.to_string(),
            Dimension::Var(name) => name.clone(),
        }
    }
}

/// A data member of a struct.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Member {
    /// The member's name.
    pub name: String,
    /// Its element type.
    pub ty: TypeRef,
    /// Its array dimensions, outermost first (empty for a scalar).
    pub dims: Vec<Dimension>,
    /// The comment written just before it, if any.
    pub comment: Option<String>,
}

/// A constant declared in a struct (`const int32_t X = 5;`).
#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    /// The constant's name.
    pub name: String,
    /// Its type (an integer type, `float` or `double`).
    pub ty: Primitive,
    /// The value as written (decimal or hex integer, or a floating-point literal).
    pub value: String,
    /// The comment written just before it, if any.
    pub comment: Option<String>,
}

/// A struct definition.
#[derive(Debug, Clone, PartialEq)]
pub struct StructDef {
    /// The package (empty when the file declares none).
    pub package: String,
    /// The short name, e.g. `pose_t`.
    pub name: String,
    /// Data members in declaration order (the wire order).
    pub members: Vec<Member>,
    /// Constants in declaration order.
    pub constants: Vec<Constant>,
    /// The comment written just before the struct, if any.
    pub comment: Option<String>,
    /// The file it was read from.
    pub file: String,
}

/// An enum definition (deprecated in LCM, still accepted by lcm-gen 1.3).
#[derive(Debug, Clone, PartialEq)]
pub struct EnumDef {
    /// The package (empty when the file declares none).
    pub package: String,
    /// The short name.
    pub name: String,
    /// Values in declaration order.
    pub values: Vec<(String, i32)>,
    /// The comment written just before the enum, if any.
    pub comment: Option<String>,
    /// The file it was read from.
    pub file: String,
}

/// A user type: a struct or an enum.
#[derive(Debug, Clone, PartialEq)]
pub enum TypeDef {
    /// A struct.
    Struct(StructDef),
    /// An enum.
    Enum(EnumDef),
}

impl TypeDef {
    /// The package, empty when none.
    pub fn package(&self) -> &str {
        match self {
            TypeDef::Struct(s) => &s.package,
            TypeDef::Enum(e) => &e.package,
        }
    }

    /// The short name.
    pub fn name(&self) -> &str {
        match self {
            TypeDef::Struct(s) => &s.name,
            TypeDef::Enum(e) => &e.name,
        }
    }

    /// `package.name`, or `name` without a package.
    pub fn full_name(&self) -> String {
        qualify(self.package(), self.name())
    }

    /// The file it was read from.
    pub fn file(&self) -> &str {
        match self {
            TypeDef::Struct(s) => &s.file,
            TypeDef::Enum(e) => &e.file,
        }
    }
}

/// Joins a package and a short name as LCM does.
pub fn qualify(package: &str, name: &str) -> String {
    if package.is_empty() {
        name.to_string()
    } else {
        format!("{package}.{name}")
    }
}
