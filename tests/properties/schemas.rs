//! The schema-driven decoder on schemas of any shape (a recording's schema is input too):
//! generated type graphs with every arity, fixed arrays of any size including 0, then arbitrary
//! bytes. A schema compiles or is refused with a reason; a payload decodes or is refused;
//! never a panic, and what decoding holds stays bounded by the payload's length, however the
//! schema nests its arrays.

use super::alloc::peak;
use flapwing::bag::dynamic::Decoder;
use flapwing::bag::msgdef::SEPARATOR;
use proptest::collection::vec;
use proptest::prelude::*;

/// Bytes held per payload byte: each value takes at least one byte on the wire, under at most
/// [`TYPES`] levels of structs.
const BYTES_PER_INPUT_BYTE: usize = 1024;
const BASE_BYTES: usize = 8192;
const TYPES: usize = 5;

const PRIMITIVES: &[&str] = &[
    "bool",
    "byte",
    "char",
    "int8",
    "uint8",
    "int16",
    "uint16",
    "int32",
    "uint32",
    "int64",
    "uint64",
    "float32",
    "float64",
    "string",
    "string<=3",
];

/// A field line of type `t` (index < TYPES: a message type `a/Tn`, else a primitive).
fn field(t: usize, arity: usize, n: usize, i: usize) -> String {
    let base = if t < TYPES {
        format!("T{t}")
    } else {
        PRIMITIVES[t % PRIMITIVES.len()].to_owned()
    };
    let arity = match arity {
        0 => String::new(),
        1 => format!("[{n}]"),
        2 => format!("[<={n}]"),
        _ => "[]".into(),
    };
    format!("{base}{arity} f{i}\n")
}

/// A schema of up to [`TYPES`] types, each using only types after it (no cycle), or anything.
fn schema() -> impl Strategy<Value = String> {
    let f = (
        prop_oneof![0..TYPES, TYPES..TYPES + 40],
        0..4usize,
        prop_oneof![Just(0usize), 1..4usize, 40..70usize],
        prop::bool::weighted(0.9),
    );
    vec(vec(f, 1..4), 1..=TYPES).prop_map(|types| {
        let mut out = String::new();
        let count = types.len();
        for (k, fields) in types.into_iter().enumerate() {
            if k > 0 {
                out.push_str(&format!("{SEPARATOR}\nMSG: a/T{k}\n"));
            }
            for (i, (t, arity, n, forward)) in fields.into_iter().enumerate() {
                // Mostly a type defined later (acyclic), sometimes any (a cycle, a missing type).
                let t = match (t < TYPES, forward) {
                    (true, true) if k + 1 < count => k + 1 + t % (count - k - 1),
                    (true, true) => TYPES + t,
                    _ => t,
                };
                out.push_str(&field(t, arity, n, i));
            }
        }
        out
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5000))]

    #[test]
    fn any_schema_and_any_bytes_never_panic_and_stay_bounded(
        text in schema(),
        // Zeros decode as far as a schema goes (counts 0, strings "", false); random bytes fail early.
        body in prop_oneof![vec(any::<u8>(), 0..80), (0..80usize).prop_map(|n| vec![0; n])],
    ) {
        check(&text, &body)?;
    }
}

/// A chain of types, each a fixed array of the next (`T0 { T1[n0] f0 }` ...), ending in a type
/// whose one field is any primitive with any arity.
fn nested_arrays() -> impl Strategy<Value = String> {
    (
        vec(0..70usize, 1..4),
        TYPES..TYPES + PRIMITIVES.len(),
        0..4usize,
        0..4usize,
    )
        .prop_map(|(sizes, leaf, arity, n)| {
            let mut out = String::new();
            for (k, size) in sizes.iter().enumerate() {
                if k > 0 {
                    out.push_str(&format!("{SEPARATOR}\nMSG: a/T{k}\n"));
                }
                out.push_str(&format!("T{}[{size}] f0\n", k + 1));
            }
            out.push_str(&format!("{SEPARATOR}\nMSG: a/T{}\n", sizes.len()));
            out.push_str(&field(leaf, arity, n, 0));
            out
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn nested_fixed_arrays_stay_bounded_by_the_payload(
        text in nested_arrays(),
        body in (0..80usize).prop_map(|n| vec![0; n]),
    ) {
        check(&text, &body)?;
    }
}

/// Compiles `text` (refused only for a known reason) and decodes `body` after a
/// little-endian header, within the bound.
fn check(text: &str, body: &[u8]) -> Result<(), TestCaseError> {
    let d = match Decoder::from_schema("a/msg/T0", text) {
        Ok(d) => d,
        Err(e) => {
            // Refused only for a reason: a cycle, a missing type, elements of no bytes, depth.
            let e = e.to_string();
            let known = [
                "itself",
                "does not define",
                "take no bytes",
                "nest more than",
            ];
            prop_assert!(known.iter().any(|k| e.contains(k)), "{e}\n{text}");
            return Ok(());
        }
    };
    let mut bytes = vec![0, 1, 0, 0];
    bytes.extend_from_slice(body);
    let (_, held) = peak(|| d.decode(&bytes));
    prop_assert!(
        held <= BASE_BYTES + BYTES_PER_INPUT_BYTE * bytes.len(),
        "{held} bytes held decoding {} bytes with\n{text}",
        bytes.len()
    );
    Ok(())
}
