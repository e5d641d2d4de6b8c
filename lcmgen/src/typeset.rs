//! A checked set of types: every name resolved, fingerprints and minimum sizes computed.

use std::collections::BTreeMap;
use std::path::Path;

use crate::ast::{Dimension, Primitive, TypeDef, TypeRef};
use crate::fingerprint::{enum_hash, rotate, struct_base_hash};
use crate::parse::parse_file;
use crate::Error;

/// All the types of a group of `.lcm` files, checked as a whole.
#[derive(Debug, Clone)]
pub struct TypeSet {
    types: BTreeMap<String, TypeDef>,
}

impl TypeSet {
    /// Parses and checks the given `(file name, text)` pairs.
    pub fn parse_sources(sources: &[(String, String)]) -> Result<TypeSet, Error> {
        let mut types = BTreeMap::new();
        for (file, text) in sources {
            for def in parse_file(file, text)? {
                let name = def.full_name();
                if let Some(prev) = types.get(&name) {
                    let prev: &TypeDef = prev;
                    return Err(Error::Semantic(format!(
                        "type {name} is defined twice ({} and {})",
                        prev.file(),
                        def.file()
                    )));
                }
                types.insert(name, def);
            }
        }
        let set = TypeSet { types };
        set.check()?;
        Ok(set)
    }

    /// Reads, parses and checks `.lcm` files.
    pub fn parse_files<P: AsRef<Path>>(files: &[P]) -> Result<TypeSet, Error> {
        let mut sources = Vec::new();
        for f in files {
            let path = f.as_ref();
            let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
                path: path.to_path_buf(),
                source,
            })?;
            sources.push((path.display().to_string(), text));
        }
        TypeSet::parse_sources(&sources)
    }

    /// Every `*.lcm` file directly inside `dir`, sorted by name.
    pub fn lcm_files_in(dir: &Path) -> Result<Vec<std::path::PathBuf>, Error> {
        let io = |source| Error::Io {
            path: dir.to_path_buf(),
            source,
        };
        let mut files = Vec::new();
        for entry in std::fs::read_dir(dir).map_err(io)? {
            let path = entry.map_err(io)?.path();
            if path.extension().is_some_and(|e| e == "lcm") {
                files.push(path);
            }
        }
        files.sort();
        Ok(files)
    }

    fn check(&self) -> Result<(), Error> {
        for def in self.types.values() {
            if let TypeDef::Struct(s) = def {
                for m in &s.members {
                    if let TypeRef::Named(n) = &m.ty {
                        if !self.types.contains_key(n) {
                            return Err(Error::Semantic(format!(
                                "{}: member {} of {} has unknown type {n}",
                                s.file,
                                m.name,
                                def.full_name()
                            )));
                        }
                    }
                }
            }
        }
        // A struct that contains itself through constant-size members only would be infinite.
        for name in self.types.keys() {
            self.check_finite(name, &mut Vec::new())?;
        }
        Ok(())
    }

    fn check_finite(&self, name: &str, path: &mut Vec<String>) -> Result<(), Error> {
        if path.iter().any(|p| p == name) {
            path.push(name.to_string());
            return Err(Error::Semantic(format!(
                "type {} contains itself without a variable-length array: {}",
                path[0],
                path.join(" -> ")
            )));
        }
        let Some(TypeDef::Struct(s)) = self.types.get(name) else {
            return Ok(());
        };
        path.push(name.to_string());
        for m in &s.members {
            if let TypeRef::Named(n) = &m.ty {
                if m.dims.iter().all(|d| matches!(d, Dimension::Const(_))) {
                    self.check_finite(n, path)?;
                }
            }
        }
        path.pop();
        Ok(())
    }

    /// The type named `full_name` (`package.name`).
    pub fn get(&self, full_name: &str) -> Option<&TypeDef> {
        self.types.get(full_name)
    }

    /// Every type, sorted by full name.
    pub fn types(&self) -> impl Iterator<Item = &TypeDef> {
        self.types.values()
    }

    /// The fingerprint of a type, as `lcm-gen`'s generated code computes it.
    pub fn fingerprint(&self, def: &TypeDef) -> u64 {
        self.fingerprint_rec(def, &mut Vec::new())
    }

    fn fingerprint_rec(&self, def: &TypeDef, parents: &mut Vec<String>) -> u64 {
        let s = match def {
            TypeDef::Enum(e) => return enum_hash(e),
            TypeDef::Struct(s) => s,
        };
        let name = def.full_name();
        if parents.contains(&name) {
            return 0;
        }
        parents.push(name);
        let mut h = struct_base_hash(s);
        for m in &s.members {
            if let TypeRef::Named(n) = &m.ty {
                let nested = &self.types[n];
                h = h.wrapping_add(self.fingerprint_rec(nested, parents));
            }
        }
        parents.pop();
        rotate(h)
    }

    /// The fewest bytes a value of the type takes on the wire, without the fingerprint.
    ///
    /// Decoders use it to refuse an array length that the remaining bytes cannot hold before
    /// allocating anything.
    pub fn min_encoded_size(&self, def: &TypeDef) -> usize {
        match def {
            TypeDef::Enum(_) => 4,
            TypeDef::Struct(s) => s
                .members
                .iter()
                .map(|m| {
                    let mut count = 1usize;
                    for d in &m.dims {
                        match d {
                            Dimension::Const(n) => count = count.saturating_mul(*n),
                            Dimension::Var(_) => return 0,
                        }
                    }
                    count.saturating_mul(self.type_min_size(&m.ty))
                })
                .fold(0usize, usize::saturating_add),
        }
    }

    /// The minimum encoded size of one element of type `ty`.
    pub fn type_min_size(&self, ty: &TypeRef) -> usize {
        match ty {
            TypeRef::Primitive(p) => p.min_encoded_size(),
            TypeRef::Named(n) => self.min_encoded_size(&self.types[n]),
        }
    }

    /// Whether `ty` is the primitive `p`.
    pub fn is_primitive(ty: &TypeRef, p: Primitive) -> bool {
        matches!(ty, TypeRef::Primitive(q) if *q == p)
    }
}
