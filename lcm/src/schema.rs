//! What a generated type looks like, for tools that handle every type alike: its members
//! (name, type, dimensions, in `.lcm` order), its constants, an enum's values.
//!
//! `lcmgen` writes a [`Described`] implementation for every type it generates, and
//! [`crate::TypeInfo`] carries it, so that a tool (`lcmtool`) can walk a message's JSON
//! knowing which field is which without knowing the type at compile time.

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
    /// `string`
    String,
    /// `boolean`
    Boolean,
}

impl Primitive {
    /// The name used in `.lcm` files (`int8_t`, `double`, …).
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

    /// Whether this is one of the signed integer types (the types an integer constant may
    /// have).
    pub fn is_integer(self) -> bool {
        matches!(
            self,
            Primitive::Int8 | Primitive::Int16 | Primitive::Int32 | Primitive::Int64
        )
    }
}

/// The element type of a member.
#[derive(Debug, Clone, Copy)]
pub enum MemberType {
    /// A primitive.
    Primitive(Primitive),
    /// A struct or enum type, by its schema (a function, so that types may refer to each
    /// other, or to themselves).
    Named(fn() -> &'static Schema),
}

/// One dimension of an array member.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dim {
    /// A constant size (`[3]`).
    Const(usize),
    /// A size given by another member (`[num_points]`).
    Var(&'static str),
}

/// A data member of a struct.
#[derive(Debug, Clone, Copy)]
pub struct Member {
    /// The member's name (as in the `.lcm` file and the JSON).
    pub name: &'static str,
    /// Its element type.
    pub ty: MemberType,
    /// Its array dimensions, outermost first (empty for a scalar).
    pub dims: &'static [Dim],
}

/// A constant's value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ConstValue {
    /// The value of an integer constant.
    Int(i64),
    /// The value of a `float` or `double` constant.
    Float(f64),
}

/// A constant declared in a struct.
#[derive(Debug, Clone, Copy)]
pub struct Constant {
    /// The constant's name.
    pub name: &'static str,
    /// Its type (an integer type, `float` or `double`).
    pub ty: Primitive,
    /// Its value.
    pub value: ConstValue,
}

/// What a type is made of.
#[derive(Debug, Clone, Copy)]
pub enum Kind {
    /// A struct: its members and constants, in `.lcm` order.
    Struct {
        /// The data members.
        members: &'static [Member],
        /// The constants.
        constants: &'static [Constant],
    },
    /// An enum (an `int32_t` on the wire, a number in JSON): its values.
    Enum {
        /// Each value's name and number.
        values: &'static [(&'static str, i32)],
    },
}

/// The description of one type.
#[derive(Debug, Clone, Copy)]
pub struct Schema {
    /// `package.name`.
    pub name: &'static str,
    /// Struct or enum, with what it holds.
    pub kind: Kind,
}

impl Schema {
    /// The data members (none for an enum).
    pub fn members(&self) -> &'static [Member] {
        match self.kind {
            Kind::Struct { members, .. } => members,
            Kind::Enum { .. } => &[],
        }
    }

    /// The constants (none for an enum).
    pub fn constants(&self) -> &'static [Constant] {
        match self.kind {
            Kind::Struct { constants, .. } => constants,
            Kind::Enum { .. } => &[],
        }
    }
}

/// A type that knows its [`Schema`]; `lcmgen` implements it for every type it generates.
pub trait Described {
    /// The type's schema.
    fn schema() -> &'static Schema;
}
