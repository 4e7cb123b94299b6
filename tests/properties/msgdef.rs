//! The `.msg` parser: a definition written out (with comments, blank lines and spacing) parses
//! back to itself, and so does a schema of several built by the same layout rosbag2 writes;
//! any text parses or is refused with its line, never a panic; and what is accepted is
//! well-formed (field and type names as rosidl allows them, each field name once).

use flapwing::bag::msgdef::{self, Arity, BaseType, Constant, Field, MsgDef, Primitive};
use proptest::collection::vec;
use proptest::prelude::*;

const PRIMITIVES: &[(&str, Primitive)] = &[
    ("bool", Primitive::Bool),
    ("byte", Primitive::Byte),
    ("char", Primitive::Char),
    ("float32", Primitive::Float32),
    ("float64", Primitive::Float64),
    ("int8", Primitive::Int8),
    ("uint8", Primitive::Uint8),
    ("int16", Primitive::Int16),
    ("uint16", Primitive::Uint16),
    ("int32", Primitive::Int32),
    ("uint32", Primitive::Uint32),
    ("int64", Primitive::Int64),
    ("uint64", Primitive::Uint64),
    ("string", Primitive::String),
    ("wstring", Primitive::WString),
];

fn primitive_name(p: Primitive) -> &'static str {
    PRIMITIVES
        .iter()
        .find(|(_, q)| *q == p)
        .map(|(n, _)| *n)
        .expect("listed")
}

fn ident(first: &'static str) -> impl Strategy<Value = String> {
    (
        prop::sample::select(first.chars().collect::<Vec<_>>()),
        vec(
            prop::sample::select(
                "abcdefghijklmnopqrstuvwxyz0123456789_"
                    .chars()
                    .collect::<Vec<_>>(),
            ),
            0..6,
        ),
    )
        .prop_map(|(c, rest)| std::iter::once(c).chain(rest).collect())
}

fn type_name() -> impl Strategy<Value = String> {
    (ident("abcxyz"), ident("ABCXYZ")).prop_map(|(p, t)| format!("{p}/{t}"))
}

fn base() -> impl Strategy<Value = BaseType> {
    prop_oneof![
        prop::sample::select(PRIMITIVES.iter().map(|(_, p)| *p).collect::<Vec<_>>())
            .prop_map(BaseType::Primitive),
        type_name().prop_map(BaseType::Message),
    ]
}

fn arity() -> impl Strategy<Value = Arity> {
    prop_oneof![
        Just(Arity::Single),
        (0..100usize).prop_map(Arity::Fixed),
        (0..100usize).prop_map(Arity::Bounded),
        Just(Arity::Unbounded),
    ]
}

/// A default value's text: numbers, quoted strings (with `#` and `=` inside), arrays.
fn default() -> impl Strategy<Value = Option<String>> {
    prop::option::of(prop_oneof![
        any::<i32>().prop_map(|x| x.to_string()),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| format!("{x:?}")),
        vec(
            prop::sample::select(vec!['a', ' ', '#', '=', '\'', 'z']),
            0..6
        )
        .prop_map(|c| format!("\"{}\"", c.into_iter().collect::<String>())),
        vec(any::<i8>(), 0..4).prop_map(|v| format!("{v:?}").replace(' ', "")),
    ])
}

fn definition() -> impl Strategy<Value = MsgDef> {
    let field = (
        ident("abcdefghijklmnopqrstuvwxyz"),
        base(),
        arity(),
        default(),
    );
    let constant = (
        ident("ABCXYZ"),
        prop::sample::select(vec![
            Primitive::Int32,
            Primitive::Float64,
            Primitive::String,
        ]),
        any::<i16>(),
    );
    (type_name(), vec(field, 0..6), vec(constant, 0..3)).prop_map(|(name, fields, constants)| {
        let mut seen = std::collections::HashSet::new();
        let fields = fields
            .into_iter()
            .filter(|f| seen.insert(f.0.clone()))
            .map(|(name, base, arity, default)| Field {
                name,
                base,
                arity,
                default,
            })
            .collect();
        let constants = constants
            .into_iter()
            .filter(|c| seen.insert(c.0.clone()))
            .map(|(name, primitive, v)| Constant {
                name,
                primitive,
                value: match primitive {
                    Primitive::String => format!("'{v}'"),
                    _ => v.to_string(),
                },
            })
            .collect();
        MsgDef {
            name,
            fields,
            constants,
        }
    })
}

/// The definition's text, with a comment, blank lines and `spaces` wide gaps.
fn render(d: &MsgDef, spaces: usize) -> String {
    let gap = " ".repeat(spaces.max(1));
    let mut out = format!("# {} # a comment\n\n", d.name);
    for c in &d.constants {
        out.push_str(&format!(
            "{}{gap}{}{gap}={gap}{}\n",
            primitive_name(c.primitive),
            c.name,
            c.value
        ));
    }
    for f in &d.fields {
        let base = match &f.base {
            BaseType::Primitive(p) => primitive_name(*p).to_owned(),
            BaseType::Message(m) => m.clone(),
        };
        let arity = match f.arity {
            Arity::Single => String::new(),
            Arity::Fixed(n) => format!("[{n}]"),
            Arity::Bounded(n) => format!("[<={n}]"),
            Arity::Unbounded => "[]".into(),
        };
        out.push_str(&format!("{base}{arity}{gap}{}", f.name));
        if let Some(d) = &f.default {
            out.push_str(&format!("{gap}{d}"));
        }
        out.push_str(&format!("{gap}# why\n"));
    }
    out
}

fn valid_ident(s: &str) -> bool {
    s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn a_written_definition_parses_to_itself(d in definition(), spaces in 1..4usize) {
        let text = render(&d, spaces);
        let back = msgdef::parse(&d.name, &text);
        prop_assert!(matches!(&back, Ok(b) if *b == d), "{text}\n{back:?}");
    }

    #[test]
    fn a_schema_of_several_parses_to_each(defs in vec(definition(), 1..4)) {
        let mut text = render(&defs[0], 1);
        for d in &defs[1..] {
            text.push_str(&format!("{}\nMSG: {}\n{}", msgdef::SEPARATOR, d.name, render(d, 1)));
        }
        let back = msgdef::parse_schema(&defs[0].name, &text);
        prop_assert!(matches!(&back, Ok(b) if *b == defs), "{text}\n{back:?}");
    }

    #[test]
    fn any_text_parses_well_formed_or_is_refused_at_its_line(
        lines in vec(
            prop_oneof![
                vec(any::<char>(), 0..24).prop_map(String::from_iter),
                vec(
                    prop::sample::select(" \t#=[]<>/\"'_aZ09-.".chars().collect::<Vec<_>>()),
                    0..16,
                )
                .prop_map(String::from_iter),
                (base(), arity(), ident("ab")).prop_map(|(b, a, n)| {
                    let d = MsgDef { name: "p/T".into(), fields: vec![Field { name: n, base: b, arity: a, default: None }], constants: vec![] };
                    render(&d, 1)
                }),
            ],
            0..6,
        ),
    ) {
        let text = lines.join("\n");
        match msgdef::parse("pkg/Type", &text) {
            Ok(d) => {
                let mut names = std::collections::HashSet::new();
                for f in &d.fields {
                    prop_assert!(valid_ident(&f.name), "field name {:?} from {text:?}", f.name);
                    prop_assert!(names.insert(f.name.clone()), "field {} twice in {text:?}", f.name);
                    if let BaseType::Message(m) = &f.base {
                        let parts: Vec<&str> = m.split('/').collect();
                        prop_assert!(
                            parts.len() == 2 && parts.iter().all(|p| valid_ident(p)),
                            "type {m:?} from {text:?}"
                        );
                    }
                }
                for c in &d.constants {
                    prop_assert!(valid_ident(&c.name), "constant name {:?} from {text:?}", c.name);
                }
            }
            Err(e) => prop_assert!(e.to_string().contains("line "), "{e}"),
        }
    }
}
