//! The schema-driven CDR decoder ([`Decoder`]) and the typed one ([`cdr`]), for every type the
//! project records: generated values go through encode and decode unchanged (floats by their
//! bits, NaNs included), the typed structs read the same bytes as the schema does, and bytes of
//! any shape give an error or a value, never a panic, with what they allocate bounded by the
//! input's length.

use super::alloc::peak;
use flapwing::bag::dynamic::{Decoder, Struct, Value};
use flapwing::bag::msgdef::{self, Arity, BaseType, MsgDef, Primitive};
use flapwing::bag::schema::{self, DEFINITIONS};
use flapwing::msgs::{self as m, RosMessage, cdr};
use proptest::collection::vec;
use proptest::prelude::*;
use std::collections::HashMap;

/// Bytes a decoder may hold per input byte: every value on the wire takes at least one byte,
/// and one byte can be the leaf of a nesting of structs (five deep in these types), each a
/// `Value` of 48 bytes and its field vector.
const BYTES_PER_INPUT_BYTE: usize = 512;
/// What any decode may allocate besides (the error's text, the root struct).
const BASE_BYTES: usize = 4096;

fn bound(len: usize) -> usize {
    BASE_BYTES + BYTES_PER_INPUT_BYTE * len
}

fn leak(s: &str) -> &'static str {
    Box::leak(s.to_owned().into_boxed_str())
}

/// Every definition the project records, parsed, by `pkg/Type`.
fn definitions() -> HashMap<String, MsgDef> {
    DEFINITIONS
        .iter()
        .map(|(name, text)| {
            let def = msgdef::parse(name, text).expect("an embedded definition parses");
            (name.to_string(), def)
        })
        .collect()
}

fn text() -> BoxedStrategy<String> {
    vec(any::<char>(), 0..6)
        .prop_map(|c| c.into_iter().filter(|&c| c != '\0').collect())
        .boxed()
}

fn primitive(p: Primitive) -> BoxedStrategy<Value> {
    match p {
        Primitive::Bool => any::<bool>().prop_map(Value::Bool).boxed(),
        Primitive::Byte | Primitive::Char | Primitive::Uint8 => {
            any::<u8>().prop_map(Value::U8).boxed()
        }
        Primitive::Int8 => any::<i8>().prop_map(Value::I8).boxed(),
        Primitive::Int16 => any::<i16>().prop_map(Value::I16).boxed(),
        Primitive::Uint16 => any::<u16>().prop_map(Value::U16).boxed(),
        Primitive::Int32 => any::<i32>().prop_map(Value::I32).boxed(),
        Primitive::Uint32 => any::<u32>().prop_map(Value::U32).boxed(),
        Primitive::Int64 => any::<i64>().prop_map(Value::I64).boxed(),
        Primitive::Uint64 => any::<u64>().prop_map(Value::U64).boxed(),
        // Every bit pattern: NaNs with payloads, infinities, subnormals, -0.
        Primitive::Float32 => any::<u32>()
            .prop_map(|b| Value::F32(f32::from_bits(b)))
            .boxed(),
        Primitive::Float64 => any::<u64>()
            .prop_map(|b| Value::F64(f64::from_bits(b)))
            .boxed(),
        Primitive::String => text().prop_map(Value::String).boxed(),
        Primitive::WString => unreachable!("no recorded type has a wstring"),
    }
}

fn element(defs: &HashMap<String, MsgDef>, base: &BaseType) -> BoxedStrategy<Value> {
    match base {
        BaseType::Primitive(p) => primitive(*p),
        BaseType::Message(name) => message(defs, name),
    }
}

fn is_byte(base: &BaseType) -> bool {
    matches!(
        base,
        BaseType::Primitive(Primitive::Uint8 | Primitive::Byte | Primitive::Char)
    )
}

/// Values of type `name` as the decoder gives them (byte sequences as [`Value::Bytes`]).
fn message(defs: &HashMap<String, MsgDef>, name: &str) -> BoxedStrategy<Value> {
    let def = &defs[name];
    let type_name = leak(&def.name);
    let mut names = Vec::new();
    let mut fields = Vec::new();
    for f in &def.fields {
        names.push(leak(&f.name));
        let count = match f.arity {
            Arity::Single => {
                fields.push(element(defs, &f.base));
                continue;
            }
            Arity::Fixed(n) => {
                fields.push(
                    vec(element(defs, &f.base), n)
                        .prop_map(Value::Array)
                        .boxed(),
                );
                continue;
            }
            Arity::Bounded(n) => 0..=n,
            Arity::Unbounded => 0..=3,
        };
        fields.push(if is_byte(&f.base) {
            vec(any::<u8>(), count).prop_map(Value::Bytes).boxed()
        } else {
            vec(element(defs, &f.base), count)
                .prop_map(Value::Sequence)
                .boxed()
        });
    }
    fields
        .prop_map(move |values| {
            Value::Struct(Struct {
                type_name,
                fields: names.iter().copied().zip(values).collect(),
            })
        })
        .boxed()
}

/// Equal, floats by their bits (so that a NaN equals itself and -0 differs from 0).
fn same(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::F32(x), Value::F32(y)) => x.to_bits() == y.to_bits(),
        (Value::F64(x), Value::F64(y)) => x.to_bits() == y.to_bits(),
        (Value::Struct(x), Value::Struct(y)) => {
            x.type_name == y.type_name
                && x.fields.len() == y.fields.len()
                && x.fields
                    .iter()
                    .zip(&y.fields)
                    .all(|((n, u), (k, v))| n == k && same(u, v))
        }
        (Value::Array(x), Value::Array(y)) | (Value::Sequence(x), Value::Sequence(y)) => {
            x.len() == y.len() && x.iter().zip(y).all(|(u, v)| same(u, v))
        }
        _ => a == b,
    }
}

fn encode(v: &Value) -> Vec<u8> {
    cdr::encode(v).expect("a value encodes")
}

/// Decodes with the typed struct and encodes it again.
type Typed = fn(&[u8]) -> Result<Vec<u8>, cdr::CdrError>;

fn typed<M: RosMessage>(data: &[u8]) -> Result<Vec<u8>, cdr::CdrError> {
    cdr::encode(&cdr::decode::<M>(data)?)
}

/// Every message struct of [`flapwing::msgs`], by `pkg/Type`.
fn typed_table() -> HashMap<&'static str, Typed> {
    macro_rules! table {
        ($($t:ident),* $(,)?) => {
            HashMap::from([$(
                (leak(&format!("{}/{}", m::$t::PACKAGE, m::$t::TYPE)), typed::<m::$t> as Typed),
            )*])
        };
    }
    // The wing's 3D scene (foxglove_msgs), recorded and served next to the ROS types.
    macro_rules! scene {
        ($($t:ident),* $(,)?) => {
            [$(
                (leak(&format!("{}/{}", m::scene::$t::PACKAGE, m::scene::$t::TYPE)), typed::<m::scene::$t> as Typed),
            )*]
        };
    }
    let mut t = flapwing::for_each_message!(table);
    t.extend(scene!(
        Color,
        KeyValuePair,
        ArrowPrimitive,
        CubePrimitive,
        SpherePrimitive,
        CylinderPrimitive,
        LinePrimitive,
        TriangleListPrimitive,
        TextPrimitive,
        ModelPrimitive,
        SceneEntity,
        SceneEntityDeletion,
        SceneUpdate,
    ));
    t
}

/// (type index, generated value) over every recorded type.
fn any_message() -> impl Strategy<Value = (usize, Value)> {
    let defs = definitions();
    let strategies: Vec<BoxedStrategy<Value>> =
        DEFINITIONS.iter().map(|(n, _)| message(&defs, n)).collect();
    (0..strategies.len()).prop_flat_map(move |i| strategies[i].clone().prop_map(move |v| (i, v)))
}

fn decoders() -> Vec<Decoder> {
    DEFINITIONS
        .iter()
        .map(|(n, _)| Decoder::for_type(n).expect("an embedded schema compiles"))
        .collect()
}

#[test]
fn every_message_struct_is_a_recorded_type_and_back() {
    let table = typed_table();
    for (name, _) in DEFINITIONS {
        assert!(table.contains_key(name), "no struct for {name}");
        schema::schema(name).expect("schema");
    }
    assert_eq!(table.len(), DEFINITIONS.len());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1500))]

    #[test]
    fn decode_of_encode_is_the_value_for_every_type((i, v) in any_message()) {
        let decoders = decoders();
        let bytes = encode(&v);
        let back = decoders[i].decode(&bytes);
        prop_assert!(back.is_ok(), "{}: {:?}", DEFINITIONS[i].0, back);
        let back = back.expect("checked");
        prop_assert!(same(&back, &v), "{}: {v:?} came back as {back:?}", DEFINITIONS[i].0);
        // The typed struct reads the same bytes and writes them again, byte for byte.
        let again = typed_table()[DEFINITIONS[i].0](&bytes);
        prop_assert!(matches!(&again, Ok(b) if *b == bytes), "{}: typed {again:?}", DEFINITIONS[i].0);
    }

    #[test]
    fn mutated_payloads_are_an_error_or_a_value_never_a_panic(
        (i, v) in any_message(),
        cut in any::<prop::sample::Index>(),
        flips in vec((any::<prop::sample::Index>(), 1..=255u8), 0..4),
        tail in vec(any::<u8>(), 0..8),
        how in 0..3usize,
    ) {
        let decoders = decoders();
        let mut bytes = encode(&v);
        for (at, x) in flips {
            let at = at.index(bytes.len());
            bytes[at] ^= x;
        }
        match how {
            0 => bytes.truncate(cut.index(bytes.len() + 1)),
            1 => bytes.extend_from_slice(&tail),
            _ => {}
        }
        check_any_bytes(&decoders[i], DEFINITIONS[i].0, &bytes)?;
    }

    #[test]
    fn arbitrary_bytes_are_an_error_or_a_value_never_a_panic(
        i in 0..DEFINITIONS.len(),
        header in prop_oneof![Just([0u8, 1, 0, 0]), Just([0u8, 0, 0, 0]), any::<[u8; 4]>()],
        body in vec(any::<u8>(), 0..300),
    ) {
        let decoders = decoders();
        let mut bytes = header.to_vec();
        bytes.extend_from_slice(&body);
        check_any_bytes(&decoders[i], DEFINITIONS[i].0, &bytes)?;
    }
}

/// Whatever the bytes: no panic, allocation bounded by their length, a value that decodes is a
/// fixed point (encoded and decoded again, it is itself), and where the typed struct also reads
/// the bytes, it reads the same message.
fn check_any_bytes(d: &Decoder, name: &str, bytes: &[u8]) -> Result<(), TestCaseError> {
    let typed = typed_table()[name];
    let (got, held) = peak(|| d.decode(bytes));
    prop_assert!(
        held <= bound(bytes.len()),
        "{name}: {held} bytes held decoding {} bytes",
        bytes.len()
    );
    let (again_typed, held) = peak(|| typed(bytes));
    prop_assert!(
        held <= bound(bytes.len()),
        "{name}: typed decode held {held} bytes for {} bytes",
        bytes.len()
    );
    if let Ok(v) = got {
        let encoded = encode(&v);
        let again = d.decode(&encoded);
        prop_assert!(
            matches!(&again, Ok(w) if same(w, &v)),
            "{name}: {v:?} then {again:?}"
        );
        if let Ok(t) = again_typed {
            prop_assert_eq!(
                t,
                encoded,
                "{}: the typed struct read {:?} otherwise",
                name,
                v
            );
        }
    }
    Ok(())
}
