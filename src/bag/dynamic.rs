//! Schema-driven CDR: decode the payload of any recorded ROS 2 type from its `ros2msg` schema
//! alone, into a [`Value`] tree, and encode that tree back through serde.
//!
//! Why: `inspect`, `export`, `repair` and `replay` must work on recordings of types the crate has
//! no Rust struct for (any rosbag2 file). The wire format is plain CDR (XCDR1) as rosidl lays it
//! out: fields in order, each primitive aligned to its size counted from after the 4-byte
//! encapsulation header, `string` as a u32 length (NUL included) then the bytes and the NUL,
//! `T[N]` as N elements, `T[]` and `T[<=N]` as a u32 count then the elements.
//!
//! [`Value`]'s `Serialize` makes exactly the serde calls a `#[derive(Serialize)]` struct of the
//! same type makes (structs field by field, fixed arrays as tuples, sequences with their length,
//! each primitive at its own width), so `cdr_encoding` (ros2-client's serializer) gives back the
//! bytes the typed message gives: `replay` republishes any recorded type through it.
//!
//! Garbage never panics: every read is bounds-checked, counts are checked against the bytes
//! left before anything is allocated, and errors name the type and the field path.

use super::BagError;
use super::msgdef::{self, Arity, BaseType, MsgDef, Primitive};
use serde::ser::{SerializeSeq, SerializeStruct, SerializeTuple};
use std::collections::{HashMap, HashSet};
use std::sync::{Mutex, OnceLock};

/// A decoded message or field.
///
/// Primitives keep their exact ROS width (`byte` and `char` are `U8`), so that encoding a value
/// reproduces its bytes. The `as_*` accessors widen to i64/u64/f64.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    I8(i8),
    U8(u8),
    I16(i16),
    U16(u16),
    I32(i32),
    U32(u32),
    I64(i64),
    U64(u64),
    F32(f32),
    F64(f64),
    String(String),
    Struct(Struct),
    /// `T[N]`: exactly N elements, no count on the wire (serialized as a tuple).
    Array(Vec<Value>),
    /// `T[]` or `T[<=N]` of a non-byte type: a u32 count, then the elements.
    Sequence(Vec<Value>),
    /// `uint8[]`, `byte[]`, `char[]` (or bounded): a u32 count, then the bytes. Kept as bytes so
    /// that an image does not become a million `Value`s.
    Bytes(Vec<u8>),
}

/// A message: its `pkg/Type` and its fields in declaration order.
///
/// Names are interned (`&'static str`, one copy per distinct name for the life of the process)
/// because serde's `serialize_struct`/`serialize_field` take `&'static str`.
#[derive(Debug, Clone, PartialEq)]
pub struct Struct {
    pub type_name: &'static str,
    pub fields: Vec<(&'static str, Value)>,
}

impl Struct {
    pub fn get(&self, name: &str) -> Option<&Value> {
        self.fields.iter().find(|(n, _)| *n == name).map(|(_, v)| v)
    }
}

impl Value {
    /// A field of a struct value.
    pub fn get(&self, name: &str) -> Option<&Value> {
        match self {
            Value::Struct(s) => s.get(name),
            _ => None,
        }
    }

    /// A nested value by a dotted path: field names, and element indices for arrays
    /// (`header.stamp.sec`, `points.2.x`).
    pub fn path(&self, path: &str) -> Option<&Value> {
        let mut v = self;
        for part in path.split('.').filter(|p| !p.is_empty()) {
            v = match v {
                Value::Struct(s) => s.get(part)?,
                Value::Array(items) | Value::Sequence(items) => {
                    items.get(part.parse::<usize>().ok()?)?
                }
                _ => return None,
            };
        }
        Some(v)
    }

    /// Any integer (or bool) as i64, if it fits.
    pub fn as_i64(&self) -> Option<i64> {
        Some(match *self {
            Value::Bool(b) => i64::from(b),
            Value::I8(x) => x.into(),
            Value::U8(x) => x.into(),
            Value::I16(x) => x.into(),
            Value::U16(x) => x.into(),
            Value::I32(x) => x.into(),
            Value::U32(x) => x.into(),
            Value::I64(x) => x,
            Value::U64(x) => i64::try_from(x).ok()?,
            _ => return None,
        })
    }

    /// Any non-negative integer (or bool) as u64.
    pub fn as_u64(&self) -> Option<u64> {
        match *self {
            Value::U64(x) => Some(x),
            _ => self.as_i64().and_then(|x| u64::try_from(x).ok()),
        }
    }

    /// A float (f32 widened exactly) or an integer as f64.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::F32(x) => Some(f64::from(x)),
            Value::F64(x) => Some(x),
            Value::U64(x) => Some(x as f64),
            _ => self.as_i64().map(|x| x as f64),
        }
    }

    pub fn as_bool(&self) -> Option<bool> {
        match *self {
            Value::Bool(b) => Some(b),
            _ => None,
        }
    }

    pub fn as_str(&self) -> Option<&str> {
        match self {
            Value::String(s) => Some(s),
            _ => None,
        }
    }

    pub fn as_struct(&self) -> Option<&Struct> {
        match self {
            Value::Struct(s) => Some(s),
            _ => None,
        }
    }

    /// The elements of an array or sequence (not of [`Value::Bytes`]).
    pub fn items(&self) -> Option<&[Value]> {
        match self {
            Value::Array(v) | Value::Sequence(v) => Some(v),
            _ => None,
        }
    }
}

impl serde::Serialize for Struct {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut st = s.serialize_struct(self.type_name, self.fields.len())?;
        for (name, v) in &self.fields {
            st.serialize_field(name, v)?;
        }
        st.end()
    }
}

impl serde::Serialize for Value {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Value::Bool(x) => s.serialize_bool(*x),
            Value::I8(x) => s.serialize_i8(*x),
            Value::U8(x) => s.serialize_u8(*x),
            Value::I16(x) => s.serialize_i16(*x),
            Value::U16(x) => s.serialize_u16(*x),
            Value::I32(x) => s.serialize_i32(*x),
            Value::U32(x) => s.serialize_u32(*x),
            Value::I64(x) => s.serialize_i64(*x),
            Value::U64(x) => s.serialize_u64(*x),
            Value::F32(x) => s.serialize_f32(*x),
            Value::F64(x) => s.serialize_f64(*x),
            Value::String(x) => s.serialize_str(x),
            Value::Struct(x) => x.serialize(s),
            Value::Array(items) => {
                let mut t = s.serialize_tuple(items.len())?;
                for v in items {
                    t.serialize_element(v)?;
                }
                t.end()
            }
            Value::Sequence(items) => {
                let mut q = s.serialize_seq(Some(items.len()))?;
                for v in items {
                    q.serialize_element(v)?;
                }
                q.end()
            }
            // As a derived `Vec<u8>` does: a sequence of u8, not serde bytes.
            Value::Bytes(bytes) => {
                let mut q = s.serialize_seq(Some(bytes.len()))?;
                for b in bytes {
                    q.serialize_element(b)?;
                }
                q.end()
            }
        }
    }
}

/// One copy of each name for the life of the process (bounded by the distinct names of the
/// schemas read).
fn intern(name: &str) -> &'static str {
    static NAMES: OnceLock<Mutex<HashSet<&'static str>>> = OnceLock::new();
    let mut set = NAMES
        .get_or_init(|| Mutex::new(HashSet::new()))
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(s) = set.get(name) {
        return s;
    }
    let s: &'static str = Box::leak(name.to_owned().into_boxed_str());
    set.insert(s);
    s
}

#[derive(Debug, Clone, Copy)]
enum Elem {
    Prim(Primitive),
    /// Index into [`Decoder::types`].
    Msg(usize),
}

#[derive(Debug, Clone)]
struct FieldLayout {
    name: &'static str,
    elem: Elem,
    arity: Arity,
}

#[derive(Debug, Clone)]
struct TypeLayout {
    name: &'static str,
    fields: Vec<FieldLayout>,
    /// The fewest bytes a value of the type takes on the wire (alignment aside).
    min_size: usize,
}

/// Types nested deeper than this are refused: the checks and the decoding recurse once per
/// level, and a schema is input (rosidl types nest a handful of levels).
pub const MAX_DEPTH: usize = 64;

impl Primitive {
    /// Bytes on the wire; a string's length word for strings.
    fn wire_size(self) -> usize {
        match self {
            Primitive::Bool
            | Primitive::Byte
            | Primitive::Char
            | Primitive::Int8
            | Primitive::Uint8 => 1,
            Primitive::Int16 | Primitive::Uint16 => 2,
            Primitive::Int32 | Primitive::Uint32 | Primitive::Float32 => 4,
            Primitive::Int64 | Primitive::Uint64 | Primitive::Float64 => 8,
            Primitive::String | Primitive::WString => 4,
        }
    }
}

/// A compiled schema: every type reachable from the root, resolved, checked (no missing type,
/// no cycle, no `wstring`). Build it once per channel and decode every message with it.
#[derive(Debug, Clone)]
pub struct Decoder {
    /// `types[0]` is the root.
    types: Vec<TypeLayout>,
}

fn schema_error(type_name: &str, reason: impl Into<String>) -> BagError {
    BagError::Schema {
        type_name: type_name.to_owned(),
        reason: reason.into(),
    }
}

impl Decoder {
    /// From the definitions [`msgdef::parse_schema`] returns (the root first).
    pub fn new(defs: &[MsgDef]) -> Result<Self, BagError> {
        let root = defs
            .first()
            .ok_or_else(|| schema_error("?", "the schema defines no type"))?;
        let by_name: HashMap<&str, &MsgDef> = defs.iter().map(|d| (d.name.as_str(), d)).collect();
        let mut index: HashMap<String, usize> = HashMap::new();
        let mut order: Vec<&MsgDef> = Vec::new();
        index.insert(root.name.clone(), 0);
        order.push(root);
        let mut types = Vec::new();
        let mut i = 0;
        while i < order.len() {
            let def = order[i];
            let mut fields = Vec::with_capacity(def.fields.len().max(1));
            for f in &def.fields {
                let elem = match &f.base {
                    BaseType::Primitive(Primitive::WString) => {
                        return Err(schema_error(
                            &def.name,
                            format!(
                                "field {} is a wstring: not supported (its CDR layout differs between DDS implementations)",
                                f.name
                            ),
                        ));
                    }
                    BaseType::Primitive(p) => Elem::Prim(*p),
                    BaseType::Message(m) => {
                        let at = match index.get(m) {
                            Some(&at) => at,
                            None => {
                                let dep = by_name.get(m.as_str()).ok_or_else(|| {
                                    schema_error(
                                        &def.name,
                                        format!(
                                            "field {} is of type {m}, which the schema does not define",
                                            f.name
                                        ),
                                    )
                                })?;
                                index.insert(m.clone(), order.len());
                                order.push(dep);
                                order.len() - 1
                            }
                        };
                        Elem::Msg(at)
                    }
                };
                fields.push(FieldLayout {
                    name: intern(&f.name),
                    elem,
                    arity: f.arity,
                });
            }
            // rosidl gives an empty message one uint8 member, and DDS carries it.
            if fields.is_empty() {
                fields.push(FieldLayout {
                    name: intern("structure_needs_at_least_one_member"),
                    elem: Elem::Prim(Primitive::Uint8),
                    arity: Arity::Single,
                });
            }
            types.push(TypeLayout {
                name: intern(&def.name),
                fields,
                min_size: 0,
            });
            i += 1;
        }
        let mut decoder = Self { types };
        decoder.check_acyclic()?;
        decoder.size_types()?;
        Ok(decoder)
    }

    /// From an MCAP schema record: `name` as written there (`pkg/msg/Type`), `text` its data.
    pub fn from_schema(name: &str, text: &str) -> Result<Self, BagError> {
        let defs = msgdef::parse_schema(&msgdef::short_name(name), text)?;
        Self::new(&defs)
    }

    /// For a type the crate embeds ([`super::schema`]).
    pub fn for_type(type_name: &str) -> Result<Self, BagError> {
        let text = super::schema::schema(type_name)?;
        let defs = msgdef::parse_schema(type_name, &text)?;
        Self::new(&defs)
    }

    /// The root's `pkg/Type`.
    pub fn type_name(&self) -> &'static str {
        self.types[0].name
    }

    fn elem_size(&self, e: Elem) -> usize {
        match e {
            Elem::Prim(p) => p.wire_size(),
            Elem::Msg(t) => self.types[t].min_size,
        }
    }

    /// Each type's minimum wire size, leaves first; refuses a fixed array of elements that take
    /// no bytes (`T[n]` of a type made of `[0]` arrays), whose values the payload would not bound.
    fn size_types(&mut self) -> Result<(), BagError> {
        fn size(d: &mut Decoder, t: usize, done: &mut [bool]) -> Result<usize, BagError> {
            if done[t] {
                return Ok(d.types[t].min_size);
            }
            let mut total = 0usize;
            for i in 0..d.types[t].fields.len() {
                let f = d.types[t].fields[i].clone();
                if let Elem::Msg(m) = f.elem {
                    size(d, m, done)?;
                }
                let elem = d.elem_size(f.elem);
                let bytes = match f.arity {
                    Arity::Single => elem,
                    Arity::Fixed(0) => 0,
                    Arity::Fixed(n) if elem == 0 => {
                        return Err(schema_error(
                            d.types[t].name,
                            format!(
                                "field {} is a fixed array of {n} elements that take no bytes",
                                f.name
                            ),
                        ));
                    }
                    Arity::Fixed(n) => n.saturating_mul(elem),
                    Arity::Bounded(_) | Arity::Unbounded => 4,
                };
                total = total.saturating_add(bytes);
            }
            d.types[t].min_size = total;
            done[t] = true;
            Ok(total)
        }
        let mut done = vec![false; self.types.len()];
        size(self, 0, &mut done).map(|_| ())
    }

    fn check_acyclic(&self) -> Result<(), BagError> {
        // 0 = unvisited, 1 = on the stack, 2 = done; `depth` counts the types on the stack.
        fn visit(d: &Decoder, t: usize, state: &mut [u8], depth: usize) -> Result<(), BagError> {
            if depth > MAX_DEPTH {
                return Err(schema_error(
                    d.types[0].name,
                    format!(
                        "types nest more than {MAX_DEPTH} deep (at {})",
                        d.types[t].name
                    ),
                ));
            }
            state[t] = 1;
            for f in &d.types[t].fields {
                if let Elem::Msg(m) = f.elem {
                    match state[m] {
                        1 => {
                            return Err(schema_error(
                                d.types[t].name,
                                format!(
                                    "field {} makes the type contain itself ({})",
                                    f.name, d.types[m].name
                                ),
                            ));
                        }
                        0 => visit(d, m, state, depth + 1)?,
                        _ => {}
                    }
                }
            }
            state[t] = 2;
            Ok(())
        }
        let mut state = vec![0u8; self.types.len()];
        visit(self, 0, &mut state, 1)
    }

    /// Decodes one message: the 4-byte encapsulation header (00 01 little endian, 00 00 big
    /// endian; plain CDR only), then the body. Trailing bytes (padding) are ignored.
    pub fn decode(&self, data: &[u8]) -> Result<Value, BagError> {
        let big_endian = match data {
            [0, 1, _, _, ..] => false,
            [0, 0, _, _, ..] => true,
            [a, b, _, _, ..] => {
                return Err(self.fail(
                    Fail::new(format!(
                        "encapsulation {a:02x} {b:02x} is not plain CDR (00 01 little endian or 00 00 big endian)"
                    )),
                ));
            }
            _ => {
                return Err(self.fail(Fail::new(format!(
                    "{} bytes: shorter than the 4-byte encapsulation header",
                    data.len()
                ))));
            }
        };
        let mut c = Cursor {
            buf: &data[4..],
            pos: 0,
            big_endian,
        };
        self.decode_struct(0, &mut c).map_err(|f| self.fail(f))
    }

    fn fail(&self, f: Fail) -> BagError {
        let mut path = String::new();
        for seg in f.path.iter().rev() {
            match seg {
                Seg::Field(n) => {
                    if !path.is_empty() {
                        path.push('.');
                    }
                    path.push_str(n);
                }
                Seg::Index(i) => path.push_str(&format!("[{i}]")),
            }
        }
        BagError::Payload {
            type_name: self.type_name().to_owned(),
            path: if path.is_empty() {
                "(message)".into()
            } else {
                path
            },
            reason: f.reason,
        }
    }

    fn decode_struct(&self, t: usize, c: &mut Cursor) -> Result<Value, Fail> {
        let ty = &self.types[t];
        let mut fields = Vec::with_capacity(ty.fields.len());
        for f in &ty.fields {
            let v = self
                .decode_field(f, c)
                .map_err(|e| e.within(Seg::Field(f.name)))?;
            fields.push((f.name, v));
        }
        Ok(Value::Struct(Struct {
            type_name: ty.name,
            fields,
        }))
    }

    fn decode_field(&self, f: &FieldLayout, c: &mut Cursor) -> Result<Value, Fail> {
        let count = match f.arity {
            Arity::Single => return self.decode_elem(f.elem, c),
            Arity::Fixed(n) => {
                // Refused before allocating if the bytes left cannot hold the elements.
                let need = n.saturating_mul(self.elem_size(f.elem));
                if need > c.remaining() {
                    return Err(Fail::new(format!(
                        "fixed array of {n} elements needs at least {need} bytes, only {} left",
                        c.remaining()
                    )));
                }
                let mut items = Vec::with_capacity(n);
                for i in 0..n {
                    items.push(
                        self.decode_elem(f.elem, c)
                            .map_err(|e| e.within(Seg::Index(i)))?,
                    );
                }
                return Ok(Value::Array(items));
            }
            Arity::Bounded(max) => {
                let n = c.u32()? as usize;
                if n > max {
                    return Err(Fail::new(format!(
                        "sequence of {n} elements exceeds its bound {max}"
                    )));
                }
                n
            }
            Arity::Unbounded => c.u32()? as usize,
        };
        let need = count.saturating_mul(self.elem_size(f.elem).max(1));
        if need > c.remaining() {
            return Err(Fail::new(format!(
                "sequence count {count} needs at least {need} bytes, only {} left",
                c.remaining()
            )));
        }
        if let Elem::Prim(Primitive::Uint8 | Primitive::Byte | Primitive::Char) = f.elem {
            return Ok(Value::Bytes(c.take(count)?.to_vec()));
        }
        let mut items = Vec::with_capacity(count);
        for i in 0..count {
            items.push(
                self.decode_elem(f.elem, c)
                    .map_err(|e| e.within(Seg::Index(i)))?,
            );
        }
        Ok(Value::Sequence(items))
    }

    fn decode_elem(&self, e: Elem, c: &mut Cursor) -> Result<Value, Fail> {
        let p = match e {
            Elem::Msg(t) => return self.decode_struct(t, c),
            Elem::Prim(p) => p,
        };
        Ok(match p {
            Primitive::Bool => match c.take(1)?[0] {
                0 => Value::Bool(false),
                1 => Value::Bool(true),
                b => return Err(Fail::new(format!("bool byte {b} is neither 0 nor 1"))),
            },
            Primitive::Byte | Primitive::Char | Primitive::Uint8 => Value::U8(c.take(1)?[0]),
            Primitive::Int8 => Value::I8(c.take(1)?[0] as i8),
            Primitive::Int16 => Value::I16(i16::from_le_bytes(c.fixed::<2>()?)),
            Primitive::Uint16 => Value::U16(u16::from_le_bytes(c.fixed::<2>()?)),
            Primitive::Int32 => Value::I32(i32::from_le_bytes(c.fixed::<4>()?)),
            Primitive::Uint32 => Value::U32(c.u32()?),
            Primitive::Int64 => Value::I64(i64::from_le_bytes(c.fixed::<8>()?)),
            Primitive::Uint64 => Value::U64(u64::from_le_bytes(c.fixed::<8>()?)),
            Primitive::Float32 => Value::F32(f32::from_le_bytes(c.fixed::<4>()?)),
            Primitive::Float64 => Value::F64(f64::from_le_bytes(c.fixed::<8>()?)),
            Primitive::String => Value::String(c.string()?),
            Primitive::WString => return Err(Fail::new("wstring is not supported")),
        })
    }
}

/// A step of a field path, innermost first while an error unwinds.
#[derive(Debug)]
enum Seg {
    Field(&'static str),
    Index(usize),
}

/// A decoding failure on its way up: the path is built only when something went wrong.
#[derive(Debug)]
struct Fail {
    path: Vec<Seg>,
    reason: String,
}

impl Fail {
    fn new(reason: impl Into<String>) -> Self {
        Self {
            path: Vec::new(),
            reason: reason.into(),
        }
    }

    fn within(mut self, seg: Seg) -> Self {
        self.path.push(seg);
        self
    }
}

/// The body after the encapsulation header; `pos` counts from its start (CDR alignment origin).
struct Cursor<'a> {
    buf: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl<'a> Cursor<'a> {
    fn remaining(&self) -> usize {
        self.buf.len().saturating_sub(self.pos)
    }

    fn align(&mut self, n: usize) {
        let r = self.pos % n;
        if r != 0 {
            self.pos += n - r;
        }
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], Fail> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.buf.len());
        match end {
            Some(end) => {
                let s = &self.buf[self.pos..end];
                self.pos = end;
                Ok(s)
            }
            None => Err(Fail::new(format!(
                "truncated: needs {n} bytes at body offset {}, {} left",
                self.pos,
                self.remaining()
            ))),
        }
    }

    /// N aligned bytes, in little-endian order whatever the payload's byte order.
    fn fixed<const N: usize>(&mut self) -> Result<[u8; N], Fail> {
        self.align(N);
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N)?);
        if self.big_endian {
            out.reverse();
        }
        Ok(out)
    }

    fn u32(&mut self) -> Result<u32, Fail> {
        Ok(u32::from_le_bytes(self.fixed::<4>()?))
    }

    fn string(&mut self) -> Result<String, Fail> {
        let n = self.u32()? as usize;
        if n > self.remaining() {
            return Err(Fail::new(format!(
                "string length {n} exceeds the {} bytes left",
                self.remaining()
            )));
        }
        let raw = self.take(n)?;
        // The length counts the NUL. A length of 0 for "" is tolerated (one DDS writes it); a
        // last byte that is not NUL is refused, because the typed decoder (cdr_encoding) drops
        // it and the two would read different strings from the same bytes.
        let text = match raw.split_last() {
            None => raw,
            Some((0, text)) => text,
            Some((last, _)) => {
                return Err(Fail::new(format!(
                    "string of {n} bytes ends in {last:#04x}, not its NUL terminator"
                )));
            }
        };
        match std::str::from_utf8(text) {
            Ok(s) => Ok(s.to_owned()),
            Err(e) => Err(Fail::new(format!("string is not UTF-8 ({e})"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bag::writer::cdr_bytes;
    use crate::msgs as m;
    use rand::{Rng, SeedableRng};

    fn encode(v: &Value) -> Vec<u8> {
        let body = cdr_encoding::to_vec::<_, byteorder::LittleEndian>(v).expect("encode");
        let mut out = vec![0, 1, 0, 0];
        out.extend_from_slice(&body);
        out
    }

    fn header(sec: i32, frame: &str) -> m::Header {
        m::Header {
            stamp: m::Time {
                sec,
                nanosec: 123_456_789,
            },
            frame_id: frame.into(),
        }
    }

    fn marker() -> m::Marker {
        m::Marker {
            header: header(7, "flapwing/body"),
            ns: "wing".into(),
            id: 3,
            marker_type: m::Marker::TRIANGLE_LIST,
            action: m::Marker::ADD,
            pose: m::Pose::default(),
            scale: m::Vector3 {
                x: 1.0,
                y: 1.0,
                z: 1.0,
            },
            color: m::ColorRGBA {
                r: 0.1,
                g: 0.2,
                b: 0.3,
                a: 1.0,
            },
            lifetime: m::Duration { sec: 1, nanosec: 5 },
            frame_locked: true,
            points: (0..5)
                .map(|i| m::Point {
                    x: f64::from(i) * 0.1,
                    y: -f64::from(i),
                    z: 1e-300,
                })
                .collect(),
            colors: vec![m::ColorRGBA {
                r: 0.5,
                g: 0.25,
                b: 0.125,
                a: 0.75,
            }],
            texture_resource: String::new(),
            texture: m::CompressedImage {
                header: header(1, ""),
                format: "png".into(),
                data: vec![1, 2, 3, 255],
            },
            uv_coordinates: vec![m::UVCoordinate { u: 0.5, v: 0.25 }; 2],
            text: "ψ wing".into(),
            mesh_resource: String::new(),
            mesh_file: m::MeshFile {
                filename: "x".into(),
                data: vec![],
            },
            mesh_use_embedded_materials: false,
        }
    }

    /// Real payloads of every shape the project records, with their type names.
    pub(crate) fn samples() -> Vec<(&'static str, Vec<u8>)> {
        let state = m::WingState {
            header: header(1_700_000_000, "flapwing/wing"),
            stroke: 1.25,
            deviation: -0.1,
            rotation: std::f64::consts::PI,
            stroke_rate: 1e10,
            deviation_rate: f64::MIN_POSITIVE,
            rotation_rate: -0.0,
            angular_velocity: m::Vector3 {
                x: 1.0,
                y: 2.0,
                z: 3.0,
            },
            stroke_cycle: 0.5,
            wingbeat: 42,
            step: u64::MAX,
        };
        let summary = m::WingbeatSummary {
            header: header(2, ""),
            wingbeat: 9,
            lift_to_weight: 1.5672,
            stroke: m::FourierSeries {
                a0: 0.1,
                frequency: std::f64::consts::TAU,
                amplitude: [1.0, 2.0, 3.0],
                phase: [-1.0, -2.0, -3.0],
            },
            pattern: "figure-of-eight".into(),
            coefficients: m::Coefficients {
                k_phi: 33.92,
                k_theta: 1410.0,
                k_psi: 8.0,
                m_max: 21.0,
            },
            ..Default::default()
        };
        let diag = m::DiagnosticArray {
            header: header(3, ""),
            status: vec![
                m::DiagnosticStatus {
                    level: m::DiagnosticStatus::WARN,
                    name: "flapwing: loop".into(),
                    message: "jitter".into(),
                    hardware_id: "cpu".into(),
                    values: vec![
                        m::KeyValue {
                            key: "rate".into(),
                            value: "240".into(),
                        },
                        m::KeyValue {
                            key: "".into(),
                            value: "".into(),
                        },
                    ],
                },
                m::DiagnosticStatus::default(),
            ],
        };
        let tf = m::TFMessage {
            transforms: vec![m::TransformStamped {
                header: header(4, "flapwing/body"),
                child_frame_id: "flapwing/wing".into(),
                transform: m::Transform::default(),
            }],
        };
        let status = m::CommandStatus {
            header: header(5, ""),
            accepted: true,
            field: "k_psi".into(),
            reason: "ok".into(),
            applied_at_step: 17,
            ..Default::default()
        };
        vec![
            ("flapwing_msgs/WingState", cdr_bytes(&state).expect("cdr")),
            (
                "flapwing_msgs/WingAero",
                cdr_bytes(&m::WingAero {
                    angle_of_attack: 0.3,
                    ..Default::default()
                })
                .expect("cdr"),
            ),
            (
                "flapwing_msgs/WingPower",
                cdr_bytes(&m::WingPower {
                    power_loading: f64::INFINITY,
                    ..Default::default()
                })
                .expect("cdr"),
            ),
            (
                "flapwing_msgs/WingbeatSummary",
                cdr_bytes(&summary).expect("cdr"),
            ),
            (
                "flapwing_msgs/WingCommand",
                cdr_bytes(&m::WingCommand {
                    k_psi: 10.0,
                    ..Default::default()
                })
                .expect("cdr"),
            ),
            (
                "flapwing_msgs/CommandStatus",
                cdr_bytes(&status).expect("cdr"),
            ),
            (
                "diagnostic_msgs/DiagnosticArray",
                cdr_bytes(&diag).expect("cdr"),
            ),
            ("tf2_msgs/TFMessage", cdr_bytes(&tf).expect("cdr")),
            (
                "visualization_msgs/Marker",
                cdr_bytes(&marker()).expect("cdr"),
            ),
            (
                "visualization_msgs/Marker",
                cdr_bytes(&m::Marker::default()).expect("cdr"),
            ),
        ]
    }

    #[test]
    fn every_recorded_type_re_encodes_byte_for_byte() {
        for (ty, bytes) in samples() {
            let d = Decoder::for_type(ty).expect(ty);
            let v = d.decode(&bytes).expect(ty);
            assert_eq!(encode(&v), bytes, "{ty}");
        }
    }

    #[test]
    fn decoded_values_are_the_typed_values() {
        let d = Decoder::for_type("visualization_msgs/Marker").expect("marker");
        let mk = marker();
        let v = d.decode(&cdr_bytes(&mk).expect("cdr")).expect("decode");
        assert_eq!(
            v.as_struct().expect("struct").type_name,
            "visualization_msgs/Marker"
        );
        assert_eq!(v.path("header.stamp.sec"), Some(&Value::I32(7)));
        assert_eq!(
            v.path("header.stamp.nanosec"),
            Some(&Value::U32(123_456_789))
        );
        assert_eq!(
            v.path("header.frame_id").and_then(Value::as_str),
            Some("flapwing/body")
        );
        assert_eq!(v.path("type"), Some(&Value::I32(11)));
        assert_eq!(v.path("color.g"), Some(&Value::F32(0.2)));
        assert_eq!(v.path("frame_locked"), Some(&Value::Bool(true)));
        assert_eq!(
            v.path("points").and_then(Value::items).map(<[Value]>::len),
            Some(5)
        );
        assert_eq!(v.path("points.3.y").and_then(Value::as_f64), Some(-3.0));
        assert_eq!(v.path("points.4.z"), Some(&Value::F64(1e-300)));
        assert_eq!(
            v.path("texture.data"),
            Some(&Value::Bytes(vec![1, 2, 3, 255]))
        );
        assert_eq!(v.path("uv_coordinates.1.u"), Some(&Value::F32(0.5)));
        assert_eq!(v.path("text").and_then(Value::as_str), Some("ψ wing"));
        assert_eq!(v.path("mesh_file.data"), Some(&Value::Bytes(vec![])));
        assert_eq!(v.path("nope"), None);

        let d = Decoder::for_type("flapwing_msgs/WingbeatSummary").expect("summary");
        let (_, bytes) = &samples()[3];
        let v = d.decode(bytes).expect("decode");
        assert_eq!(
            v.path("stroke.amplitude"),
            Some(&Value::Array(vec![
                Value::F64(1.0),
                Value::F64(2.0),
                Value::F64(3.0)
            ]))
        );
        assert_eq!(v.path("coefficients.k_theta"), Some(&Value::F64(1410.0)));
        assert_eq!(v.path("wingbeat").and_then(Value::as_u64), Some(9));
    }

    #[test]
    fn big_endian_payloads_decode_to_the_same_values() {
        let bytes = cdr_bytes(&m::WingState {
            wingbeat: 7,
            stroke: 0.75,
            header: header(-3, "w"),
            ..Default::default()
        })
        .expect("cdr");
        let d = Decoder::for_type("flapwing_msgs/WingState").expect("state");
        let le = d.decode(&bytes).expect("le");
        let be_body = cdr_encoding::to_vec::<_, byteorder::BigEndian>(&le).expect("be");
        let mut be = vec![0, 0, 0, 0];
        be.extend_from_slice(&be_body);
        assert_ne!(be, bytes);
        assert_eq!(d.decode(&be).expect("be decode"), le);
        assert_eq!(le.path("header.stamp.sec"), Some(&Value::I32(-3)));
    }

    #[test]
    fn truncations_and_garbage_are_errors_with_a_path_never_panics() {
        let samples = samples();
        for (ty, bytes) in &samples {
            let d = Decoder::for_type(ty).expect(ty);
            for cut in 0..bytes.len() {
                // cdr_encoding writes no trailing padding: every cut loses a field.
                match d.decode(&bytes[..cut]) {
                    Err(BagError::Payload { type_name, .. }) => assert_eq!(type_name, *ty),
                    other => panic!("{ty} cut at {cut}: {other:?}"),
                }
            }
        }
        let d = Decoder::for_type("flapwing_msgs/WingState").expect("state");
        let e = d.decode(&samples[0].1[..10]).expect_err("cut");
        let text = e.to_string();
        assert!(
            text.contains("flapwing_msgs/WingState") && text.contains("header.stamp.nanosec"),
            "{text}"
        );
        let e = d.decode(&[0, 2, 0, 0, 1]).expect_err("pl_cdr");
        assert!(e.to_string().contains("00 02"), "{e}");
        // A string whose last counted byte is not its NUL (the typed decoder would drop it).
        let d = Decoder::for_type("std_msgs/Header").expect("header");
        let e = d
            .decode(&[0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 2, 0, 0, 0, b'a', b'R'])
            .expect_err("no NUL");
        assert!(
            e.to_string().contains("frame_id") && e.to_string().contains("0x52"),
            "{e}"
        );
        let empty = d
            .decode(&[0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])
            .expect("a length of 0 for an empty string");
        assert_eq!(empty.path("frame_id").and_then(Value::as_str), Some(""));

        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for (ty, bytes) in &samples {
            let d = Decoder::for_type(ty).expect(ty);
            for _ in 0..2000 {
                let mut b = bytes.clone();
                for _ in 0..rng.random_range(1..4) {
                    let i = rng.random_range(4..b.len());
                    b[i] = rng.random();
                }
                if let Ok(v) = d.decode(&b) {
                    // Whatever decodes must encode again without error.
                    let _bytes = encode(&v);
                }
            }
        }
        // A sequence count far beyond the payload is refused before allocating.
        let d = Decoder::for_type("tf2_msgs/TFMessage").expect("tf");
        let e = d
            .decode(&[0, 1, 0, 0, 0xff, 0xff, 0xff, 0xff])
            .expect_err("count");
        assert!(e.to_string().contains("transforms"), "{e}");
    }

    #[test]
    fn schema_problems_are_named() {
        let e = Decoder::from_schema("a/msg/T", "wstring w\n").expect_err("wstring");
        assert!(
            e.to_string().contains("wstring") && e.to_string().contains("a/T"),
            "{e}"
        );
        let e = Decoder::from_schema("a/msg/T", "a/Missing m\n").expect_err("missing");
        assert!(e.to_string().contains("a/Missing"), "{e}");
        let cyclic = format!("B b\n{}\nMSG: a/B\nT t\n", msgdef::SEPARATOR);
        let e = Decoder::from_schema("a/msg/T", &cyclic).expect_err("cycle");
        assert!(e.to_string().contains("itself"), "{e}");
        // Fixed arrays of elements that take no bytes would let 4 bytes make millions of values.
        let zero = format!(
            "B[60] b\n{s}\nMSG: a/B\nC[60] c\n{s}\nMSG: a/C\nint8[0] z\n",
            s = msgdef::SEPARATOR
        );
        let e = Decoder::from_schema("a/msg/T", &zero).expect_err("zero-size elements");
        assert!(e.to_string().contains("take no bytes"), "{e}");
        let d = Decoder::from_schema("a/msg/T", "int8[0] z\nint8 x\n").expect("[0] alone");
        assert_eq!(
            d.decode(&[0, 1, 0, 0, 5]).expect("decodes").get("x"),
            Some(&Value::I8(5))
        );
        // A chain of types deeper than MAX_DEPTH is refused, not a stack overflow.
        let mut deep = String::from("T1 t\n");
        for k in 1..=10 * MAX_DEPTH {
            deep.push_str(&format!(
                "{}\nMSG: a/T{k}\nT{} t\n",
                msgdef::SEPARATOR,
                k + 1
            ));
        }
        deep.push_str(&format!(
            "{}\nMSG: a/T{}\nint8 x\n",
            msgdef::SEPARATOR,
            10 * MAX_DEPTH + 1
        ));
        let e = Decoder::from_schema("a/msg/T0", &deep).expect_err("deep");
        assert!(e.to_string().contains("nest more than"), "{e}");
        // A fixed array of 8-byte elements is sized by its elements, not by its count.
        let d = Decoder::from_schema("a/msg/T", "float64[4] xs\n").expect("fixed");
        let e = d
            .decode(&[0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])
            .expect_err("short");
        assert!(e.to_string().contains("needs at least 32 bytes"), "{e}");
        // An empty message carries rosidl's one-byte placeholder.
        let d = Decoder::from_schema("std_msgs/msg/Empty", "").expect("empty");
        let v = d.decode(&[0, 1, 0, 0, 0]).expect("decode");
        assert_eq!(
            v.get("structure_needs_at_least_one_member"),
            Some(&Value::U8(0))
        );
        assert_eq!(encode(&v), [0, 1, 0, 0, 0]);
        // Bounded sequences are checked against their bound.
        let d = Decoder::from_schema("a/msg/T", "int16[<=2] xs\nstring<=3 s\n").expect("bounded");
        let ok = d
            .decode(&[
                0, 1, 0, 0, 2, 0, 0, 0, 1, 0, 2, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0,
            ])
            .expect("ok");
        assert_eq!(
            ok.get("xs"),
            Some(&Value::Sequence(vec![Value::I16(1), Value::I16(2)]))
        );
        let e = d
            .decode(&[0, 1, 0, 0, 3, 0, 0, 0, 1, 0, 2, 0, 3, 0])
            .expect_err("bound");
        assert!(e.to_string().contains("bound 2"), "{e}");
    }
}
