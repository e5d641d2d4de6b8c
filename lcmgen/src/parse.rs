//! A parser for the `.lcm` language, with the checks `lcm-gen` makes.
//!
//! Grammar (LCM type reference): an optional `package NAME;`, then `struct` and `enum`
//! definitions. A struct holds members (`TYPE name [dims]…, name [dims]…;`) and constants
//! (`const TYPE NAME = VALUE, NAME = VALUE;`). Comments are `//` and `/* */`; the comment just
//! before a definition, member or constant becomes its documentation.

use crate::ast::{Constant, Dimension, EnumDef, Member, Primitive, StructDef, TypeDef, TypeRef};
use crate::Error;

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Word(String),
    Punct(char),
}

#[derive(Debug, Clone)]
struct Token {
    tok: Tok,
    line: usize,
    column: usize,
    /// The comment between the previous token and this one.
    comment: Option<String>,
}

struct Lexer<'a> {
    file: &'a str,
    chars: Vec<char>,
    pos: usize,
    line: usize,
    column: usize,
}

fn is_word_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_' || c == '.' || c == '-' || c == '+'
}

impl<'a> Lexer<'a> {
    fn error(&self, line: usize, column: usize, message: impl Into<String>) -> Error {
        Error::Syntax {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    fn bump(&mut self) -> Option<char> {
        let c = *self.chars.get(self.pos)?;
        self.pos += 1;
        if c == '\n' {
            self.line += 1;
            self.column = 1;
        } else {
            self.column += 1;
        }
        Some(c)
    }

    fn peek(&self, ahead: usize) -> Option<char> {
        self.chars.get(self.pos + ahead).copied()
    }

    fn tokens(mut self) -> Result<Vec<Token>, Error> {
        let mut out = Vec::new();
        let mut comment: Vec<String> = Vec::new();
        while let Some(c) = self.peek(0) {
            if c.is_whitespace() {
                // A blank line separates a comment from what follows.
                if c == '\n' && self.peek(1) == Some('\n') {
                    comment.clear();
                }
                self.bump();
                continue;
            }
            let (line, column) = (self.line, self.column);
            if c == '/' && self.peek(1) == Some('/') {
                let mut text = String::new();
                while let Some(c) = self.peek(0) {
                    if c == '\n' {
                        break;
                    }
                    text.push(c);
                    self.bump();
                }
                // A comment after code on the same line belongs to that code, not to what follows.
                if out.last().is_none_or(|t: &Token| t.line != line) {
                    comment.push(text.trim_start_matches('/').trim().to_string());
                }
                continue;
            }
            if c == '/' && self.peek(1) == Some('*') {
                self.bump();
                self.bump();
                let mut text = String::new();
                loop {
                    match self.peek(0) {
                        None => return Err(self.error(line, column, "unterminated comment")),
                        Some('*') if self.peek(1) == Some('/') => {
                            self.bump();
                            self.bump();
                            break;
                        }
                        Some(c) => {
                            text.push(c);
                            self.bump();
                        }
                    }
                }
                for l in text.lines() {
                    let l = l.trim().trim_start_matches('*').trim();
                    if !l.is_empty() {
                        comment.push(l.to_string());
                    }
                }
                continue;
            }
            let tok = if "{}[];,=".contains(c) {
                self.bump();
                Tok::Punct(c)
            } else if is_word_char(c) {
                let mut w = String::new();
                while let Some(c) = self.peek(0) {
                    if !is_word_char(c) {
                        break;
                    }
                    w.push(c);
                    self.bump();
                }
                Tok::Word(w)
            } else {
                return Err(self.error(line, column, format!("unexpected character '{c}'")));
            };
            let text = std::mem::take(&mut comment);
            out.push(Token {
                tok,
                line,
                column,
                comment: if text.is_empty() {
                    None
                } else {
                    Some(text.join("\n"))
                },
            });
        }
        Ok(out)
    }
}

struct Parser<'a> {
    file: &'a str,
    toks: Vec<Token>,
    pos: usize,
    package: String,
}

/// Whether `s` is a valid LCM identifier (letters, digits, underscores; not starting with a
/// digit).
pub fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    match chars.next() {
        Some(c) if c.is_ascii_alphabetic() || c == '_' => {}
        _ => return false,
    }
    chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

impl<'a> Parser<'a> {
    fn error_at(&self, idx: usize, message: impl Into<String>) -> Error {
        let (line, column) = match self.toks.get(idx).or(self.toks.last()) {
            Some(t) => (t.line, t.column),
            None => (1, 1),
        };
        Error::Syntax {
            file: self.file.to_string(),
            line,
            column,
            message: message.into(),
        }
    }

    fn error(&self, message: impl Into<String>) -> Error {
        self.error_at(self.pos, message)
    }

    fn peek(&self) -> Option<&Tok> {
        self.toks.get(self.pos).map(|t| &t.tok)
    }

    fn comment(&self) -> Option<String> {
        self.toks.get(self.pos).and_then(|t| t.comment.clone())
    }

    fn next_word(&mut self, what: &str) -> Result<String, Error> {
        match self.peek() {
            Some(Tok::Word(w)) => {
                let w = w.clone();
                self.pos += 1;
                Ok(w)
            }
            Some(Tok::Punct(c)) => Err(self.error(format!("expected {what}, found '{c}'"))),
            None => Err(self.error(format!("expected {what}, found the end of the file"))),
        }
    }

    fn identifier(&mut self, what: &str) -> Result<String, Error> {
        let w = self.next_word(what)?;
        if !is_identifier(&w) {
            return Err(self.error_at(self.pos - 1, format!("'{w}' is not a valid {what}")));
        }
        Ok(w)
    }

    fn expect(&mut self, c: char) -> Result<(), Error> {
        match self.peek() {
            Some(Tok::Punct(p)) if *p == c => {
                self.pos += 1;
                Ok(())
            }
            Some(Tok::Punct(p)) => Err(self.error(format!("expected '{c}', found '{p}'"))),
            Some(Tok::Word(w)) => Err(self.error(format!("expected '{c}', found '{w}'"))),
            None => Err(self.error(format!("expected '{c}', found the end of the file"))),
        }
    }

    fn try_punct(&mut self, c: char) -> bool {
        if self.peek() == Some(&Tok::Punct(c)) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn try_word(&mut self, w: &str) -> bool {
        if matches!(self.peek(), Some(Tok::Word(x)) if x == w) {
            self.pos += 1;
            true
        } else {
            false
        }
    }

    fn file(mut self) -> Result<Vec<TypeDef>, Error> {
        let mut defs = Vec::new();
        if self.try_word("package") {
            let name = self.next_word("a package name")?;
            if !name.split('.').all(is_identifier) {
                return Err(self.error_at(
                    self.pos - 1,
                    format!("'{name}' is not a valid package name"),
                ));
            }
            self.package = name;
            self.expect(';')?;
        }
        while self.peek().is_some() {
            let comment = self.comment();
            if self.try_word("struct") {
                defs.push(TypeDef::Struct(self.struct_def(comment)?));
            } else if self.try_word("enum") {
                defs.push(TypeDef::Enum(self.enum_def(comment)?));
            } else {
                return Err(self.error("expected 'struct' or 'enum'"));
            }
        }
        Ok(defs)
    }

    fn type_name(&mut self) -> Result<String, Error> {
        let w = self.next_word("a type name")?;
        if !w.split('.').all(is_identifier) {
            return Err(self.error_at(self.pos - 1, format!("'{w}' is not a valid type name")));
        }
        Ok(w)
    }

    fn struct_def(&mut self, comment: Option<String>) -> Result<StructDef, Error> {
        let name = self.identifier("struct name")?;
        self.expect('{')?;
        let mut def = StructDef {
            package: self.package.clone(),
            name,
            members: Vec::new(),
            constants: Vec::new(),
            comment,
            file: self.file.to_string(),
        };
        while !self.try_punct('}') {
            if self.peek().is_none() {
                return Err(self.error(format!("struct {} is not closed with '}}'", def.name)));
            }
            let comment = self.comment();
            if self.try_word("const") {
                self.constants(&mut def, comment)?;
            } else {
                self.members(&mut def, comment)?;
            }
        }
        Ok(def)
    }

    fn check_unique(&self, def: &StructDef, name: &str, idx: usize) -> Result<(), Error> {
        if def.members.iter().any(|m| m.name == name)
            || def.constants.iter().any(|c| c.name == name)
        {
            return Err(self.error_at(
                idx,
                format!("duplicate name '{name}' in struct {}", def.name),
            ));
        }
        Ok(())
    }

    fn constants(&mut self, def: &mut StructDef, comment: Option<String>) -> Result<(), Error> {
        let ty_idx = self.pos;
        let ty_name = self.type_name()?;
        let ty = Primitive::from_lcm_name(&ty_name)
            .filter(|p| p.is_const_type())
            .ok_or_else(|| {
                self.error_at(
                    ty_idx,
                    format!(
                        "constants must be of an integer type, float or double, not '{ty_name}'"
                    ),
                )
            })?;
        let mut comment = comment;
        loop {
            let idx = self.pos;
            let name = self.identifier("constant name")?;
            self.check_unique(def, &name, idx)?;
            self.expect('=')?;
            let vidx = self.pos;
            let value = self.next_word("a constant value")?;
            check_const_value(ty, &value).map_err(|m| self.error_at(vidx, m))?;
            def.constants.push(Constant {
                name,
                ty,
                value,
                comment: comment.take(),
            });
            if !self.try_punct(',') {
                break;
            }
        }
        self.expect(';')
    }

    fn members(&mut self, def: &mut StructDef, comment: Option<String>) -> Result<(), Error> {
        let ty_name = self.type_name()?;
        let ty = match Primitive::from_lcm_name(&ty_name) {
            Some(p) => TypeRef::Primitive(p),
            None if ty_name.contains('.') || self.package.is_empty() => TypeRef::Named(ty_name),
            None => TypeRef::Named(format!("{}.{}", self.package, ty_name)),
        };
        let mut comment = comment;
        loop {
            let idx = self.pos;
            let name = self.identifier("member name")?;
            self.check_unique(def, &name, idx)?;
            let mut dims = Vec::new();
            while self.try_punct('[') {
                let didx = self.pos;
                let size = self.next_word("an array size")?;
                let dim = if let Ok(n) = size.parse::<usize>() {
                    if n == 0 {
                        return Err(self.error_at(didx, "array size must be positive"));
                    }
                    Dimension::Const(n)
                } else if is_identifier(&size) {
                    let sizer = def
                        .members
                        .iter()
                        .find(|m| m.name == size && m.dims.is_empty());
                    match sizer.map(|m| &m.ty) {
                        Some(TypeRef::Primitive(p)) if p.is_array_size() => {}
                        Some(_) => {
                            return Err(self.error_at(
                                didx,
                                format!("array size '{size}' must be an integer member (int8_t, int16_t, int32_t or int64_t)"),
                            ))
                        }
                        None => {
                            return Err(self.error_at(
                                didx,
                                format!("unknown array size '{size}': size members must be declared before the array"),
                            ))
                        }
                    }
                    Dimension::Var(size)
                } else {
                    return Err(self.error_at(didx, format!("'{size}' is not a valid array size")));
                };
                dims.push(dim);
                self.expect(']')?;
            }
            def.members.push(Member {
                name,
                ty: ty.clone(),
                dims,
                comment: comment.take(),
            });
            if !self.try_punct(',') {
                break;
            }
        }
        self.expect(';')
    }

    fn enum_def(&mut self, comment: Option<String>) -> Result<EnumDef, Error> {
        let name = self.identifier("enum name")?;
        self.expect('{')?;
        let mut values: Vec<(String, i32)> = Vec::new();
        let mut next: i64 = 0;
        loop {
            let idx = self.pos;
            let vname = self.identifier("enum value name")?;
            if values.iter().any(|(n, _)| *n == vname) {
                return Err(self.error_at(idx, format!("duplicate enum value '{vname}'")));
            }
            if self.try_punct('=') {
                let vidx = self.pos;
                let text = self.next_word("an enum value")?;
                next = parse_int(&text)
                    .filter(|v| i32::try_from(*v).is_ok())
                    .ok_or_else(|| {
                        self.error_at(vidx, format!("'{text}' is not a 32-bit integer"))
                    })?;
            }
            let v = i32::try_from(next)
                .map_err(|_| self.error_at(idx, "enum value out of range for int32_t"))?;
            values.push((vname, v));
            next += 1;
            if !self.try_punct(',') {
                break;
            }
        }
        self.expect('}')?;
        self.try_punct(';');
        Ok(EnumDef {
            package: self.package.clone(),
            name,
            values,
            comment,
            file: self.file.to_string(),
        })
    }
}

/// Parses an integer literal as `lcm-gen` accepts it: decimal or `0x` hex, optionally negative.
pub fn parse_int(text: &str) -> Option<i64> {
    let (neg, body) = match text.strip_prefix('-') {
        Some(b) => (true, b),
        None => (false, text),
    };
    let mag: i128 = if let Some(hex) = body.strip_prefix("0x").or_else(|| body.strip_prefix("0X")) {
        u64::from_str_radix(hex, 16).ok()? as i128
    } else {
        if body.is_empty() || !body.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        body.parse::<u64>().ok()? as i128
    };
    let v = if neg { -mag } else { mag };
    i64::try_from(v).ok()
}

fn check_const_value(ty: Primitive, value: &str) -> Result<(), String> {
    let (lo, hi): (i64, i64) = match ty {
        Primitive::Int8 => (i8::MIN.into(), i8::MAX.into()),
        Primitive::Int16 => (i16::MIN.into(), i16::MAX.into()),
        Primitive::Int32 => (i32::MIN.into(), i32::MAX.into()),
        Primitive::Int64 => (i64::MIN, i64::MAX),
        Primitive::Float | Primitive::Double => {
            return match value.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(()),
                _ => Err(format!("'{value}' is not a valid {} value", ty.lcm_name())),
            };
        }
        _ => {
            return Err(format!(
                "constants of type {} are not allowed",
                ty.lcm_name()
            ))
        }
    };
    match parse_int(value) {
        Some(v) if (lo..=hi).contains(&v) => Ok(()),
        Some(_) => Err(format!(
            "integer value {value} out of bounds for {}",
            ty.lcm_name()
        )),
        None => Err(format!("'{value}' is not a valid {} value", ty.lcm_name())),
    }
}

/// Parses one `.lcm` file's text; `file` names it in error messages.
pub fn parse_file(file: &str, text: &str) -> Result<Vec<TypeDef>, Error> {
    let toks = Lexer {
        file,
        chars: text.chars().collect(),
        pos: 0,
        line: 1,
        column: 1,
    }
    .tokens()?;
    Parser {
        file,
        toks,
        pos: 0,
        package: String::new(),
    }
    .file()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_members_constants_and_dims() {
        let defs = parse_file(
            "t.lcm",
            "package p; // c\n/* doc */ struct s_t { int32_t n, m; double x[n][3], y;\n const int8_t A = -1, B = 0x7f; const double D = 1.5e3; q.r_t other; u_t local; }",
        )
        .unwrap();
        let TypeDef::Struct(s) = &defs[0] else {
            panic!()
        };
        assert_eq!(s.comment.as_deref(), Some("doc"));
        assert_eq!(s.members.len(), 6);
        assert_eq!(
            s.members[2].dims,
            vec![Dimension::Var("n".into()), Dimension::Const(3)]
        );
        assert_eq!(s.members[3].dims, vec![]);
        assert_eq!(s.members[4].ty, TypeRef::Named("q.r_t".into()));
        assert_eq!(s.members[5].ty, TypeRef::Named("p.u_t".into()));
        assert_eq!(s.constants.len(), 3);
    }

    /// Debian's `lcm-gen` (package liblcm-bin, installed by scripts/install-deps): the
    /// reference for what the language accepts.
    const DEBIAN_LCM_GEN: &str = "/usr/bin/lcm-gen";

    /// Runs Debian's `lcm-gen -c` on `src` (as a file `t.lcm` of a scratch directory): whether
    /// it accepted it, and what it printed. `None` when lcm-gen is not installed.
    fn run_lcm_gen(src: &str, n: usize) -> Option<(bool, String)> {
        let dir =
            std::env::temp_dir().join(format!("lcmgen-parse-test-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("t.lcm");
        std::fs::write(&file, format!("{src}\n")).unwrap();
        let out = std::process::Command::new(DEBIAN_LCM_GEN)
            .arg("-c")
            .arg("--c-cpath")
            .arg(&dir)
            .arg("--c-hpath")
            .arg(&dir)
            .arg(&file)
            .output();
        std::fs::remove_dir_all(&dir).ok();
        let out = out.ok()?;
        let text = format!(
            "{}{}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        );
        Some((out.status.success(), text))
    }

    #[test]
    fn rejects_what_lcm_gen_rejects() {
        // (input, our message, Debian lcm-gen 1.3.1's message): both reject each input.
        let cases = [
            (
                "struct a { const int8_t X = 200; }",
                "out of bounds",
                "Integer value out of bounds",
            ),
            (
                "struct a { double x[n]; int32_t n; }",
                "declared before",
                "must be declared before the array",
            ),
            (
                "struct a { double n; double x[n]; }",
                "integer member",
                "must be an integer type",
            ),
            (
                "struct a { int32_t x; int8_t x; }",
                "duplicate",
                "Duplicate member name",
            ),
            ("struct a { int32_t x }", "expected ';'", "expected token ;"),
            ("struct a { int32_t x;", "not closed", "End of file"),
            (
                "struct a { const string S = 1; }",
                "constants must be",
                "invalid type for const",
            ),
            (
                "struct a { double x[0]; }",
                "positive",
                "array size must be > 0",
            ),
            ("foo", "expected 'struct'", "Missing struct token"),
            (
                "struct a { int32_t $x; }",
                "unexpected character",
                "Invalid member name",
            ),
        ];
        for (src, why, _) in cases {
            let err = parse_file("t.lcm", src).unwrap_err().to_string();
            assert!(err.contains(why), "{src}: {err}");
        }
        // The reference: a valid file first (so that a rejection below is about the input,
        // not the command line), then every case.
        let Some((ok, text)) = run_lcm_gen("struct a { int32_t n; double x[n]; }", 0) else {
            eprintln!(
                "SKIPPED the comparison with lcm-gen: {DEBIAN_LCM_GEN} is not installed \
                 (Debian package liblcm-bin; scripts/install-deps installs it)"
            );
            return;
        };
        assert!(ok, "{DEBIAN_LCM_GEN} rejects a valid file: {text}");
        parse_file("t.lcm", "struct a { int32_t n; double x[n]; }").unwrap();
        for (i, (src, _, reference)) in cases.iter().enumerate() {
            let (ok, text) = run_lcm_gen(src, i + 1).unwrap();
            assert!(
                !ok,
                "{DEBIAN_LCM_GEN} accepts {src:?}, which we reject: {text}"
            );
            assert!(
                text.contains(reference),
                "{DEBIAN_LCM_GEN} rejects {src:?} for another reason than {reference:?}: {text}"
            );
        }
    }

    #[test]
    fn enums_number_like_c() {
        let defs = parse_file("e.lcm", "enum c_t { A = 2, B, C = -1, D }").unwrap();
        let TypeDef::Enum(e) = &defs[0] else { panic!() };
        assert_eq!(
            e.values,
            vec![
                ("A".into(), 2),
                ("B".into(), 3),
                ("C".into(), -1),
                ("D".into(), 0)
            ]
        );
    }
}
