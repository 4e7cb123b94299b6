//! The ROS 2 `.msg` language, as far as a recording needs it: fields (primitive or nested, with
//! fixed, bounded or unbounded arrays, bounded strings, default values) and constants. Pure text
//! in, a definition out.
//!
//! Also the `ros2msg` schema layout of MCAP files (mcap-conventions.md): the root type's text,
//! then every dependency once, each after a line of 80 `=` and a line `MSG: pkg/Type`.

use super::BagError;

/// A primitive ROS 2 type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    Bool,
    Byte,
    Char,
    Float32,
    Float64,
    Int8,
    Uint8,
    Int16,
    Uint16,
    Int32,
    Uint32,
    Int64,
    Uint64,
    String,
    WString,
}

impl Primitive {
    pub fn parse(name: &str) -> Option<Self> {
        Some(match name {
            "bool" => Self::Bool,
            "byte" => Self::Byte,
            "char" => Self::Char,
            "float32" => Self::Float32,
            "float64" => Self::Float64,
            "int8" => Self::Int8,
            "uint8" => Self::Uint8,
            "int16" => Self::Int16,
            "uint16" => Self::Uint16,
            "int32" => Self::Int32,
            "uint32" => Self::Uint32,
            "int64" => Self::Int64,
            "uint64" => Self::Uint64,
            "string" => Self::String,
            "wstring" => Self::WString,
            _ => return None,
        })
    }
}

/// The element type of a field.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum BaseType {
    Primitive(Primitive),
    /// A nested message, always package-qualified (`pkg/Type`).
    Message(String),
}

/// Array-ness of a field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Arity {
    Single,
    /// `T[N]`: exactly N elements, no count on the wire.
    Fixed(usize),
    /// `T[<=N]`: a count, then at most N elements.
    Bounded(usize),
    /// `T[]`.
    Unbounded,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub base: BaseType,
    pub arity: Arity,
    /// The default value's text, if the definition gives one.
    pub default: Option<String>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    pub name: String,
    pub primitive: Primitive,
    pub value: String,
}

/// One message definition.
#[derive(Debug, Clone, PartialEq)]
pub struct MsgDef {
    /// `pkg/Type`.
    pub name: String,
    pub fields: Vec<Field>,
    pub constants: Vec<Constant>,
}

impl MsgDef {
    /// The nested message types this definition names, each once, in order of first use.
    pub fn dependencies(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        for f in &self.fields {
            if let BaseType::Message(m) = &f.base
                && !out.contains(&m.as_str())
            {
                out.push(m);
            }
        }
        out
    }
}

fn bad(type_name: &str, line: usize, reason: impl Into<String>) -> BagError {
    BagError::MessageDefinition {
        type_name: type_name.to_owned(),
        line,
        reason: reason.into(),
    }
}

/// Strips a trailing comment (a `#` outside quotes).
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (i, ch) in line.char_indices() {
        match (quote, ch) {
            (None, '#') => return &line[..i],
            (None, '"' | '\'') => quote = Some(ch),
            (Some(q), c) if c == q => quote = None,
            _ => {}
        }
    }
    line
}

/// Splits `type[...]` into the type and its arity; `string<=N` bounds are dropped (they do not
/// change the wire format).
fn split_arity(ty: &str) -> Result<(&str, Arity), String> {
    let (base, arity) = match ty.find('[') {
        None => (ty, Arity::Single),
        Some(i) => {
            let inner = ty[i + 1..]
                .strip_suffix(']')
                .ok_or_else(|| format!("unclosed array bracket in `{ty}`"))?;
            let arity = if inner.is_empty() {
                Arity::Unbounded
            } else if let Some(n) = inner.strip_prefix("<=") {
                Arity::Bounded(
                    n.parse()
                        .map_err(|_| format!("bad array bound `{inner}`"))?,
                )
            } else {
                Arity::Fixed(
                    inner
                        .parse()
                        .map_err(|_| format!("bad array size `{inner}`"))?,
                )
            };
            (&ty[..i], arity)
        }
    };
    let base = match base.find("<=") {
        Some(i) => &base[..i],
        None => base,
    };
    Ok((base, arity))
}

/// A field, constant, package or type name as rosidl allows it: a letter, then letters, digits
/// and underscores.
fn is_name(s: &str) -> bool {
    s.chars().next().is_some_and(|c| c.is_ascii_alphabetic())
        && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// `Type`, `pkg/Type` or `pkg/msg/Type`, each part a name.
fn is_type_name(s: &str) -> bool {
    match s.split('/').collect::<Vec<_>>().as_slice() {
        [t] => is_name(t),
        [p, t] => is_name(p) && is_name(t),
        [p, "msg", t] => is_name(p) && is_name(t),
        _ => false,
    }
}

/// Resolves a field's type name against the package of the definition that uses it:
/// `Header` is `std_msgs/Header` (ROS 1 habit kept by rosidl), a bare name is the same
/// package, `pkg/msg/Type` is `pkg/Type`.
fn resolve(package: &str, name: &str) -> String {
    if name == "Header" {
        return "std_msgs/Header".into();
    }
    let parts: Vec<&str> = name.split('/').collect();
    match parts.as_slice() {
        [t] => format!("{package}/{t}"),
        [p, "msg", t] => format!("{p}/{t}"),
        _ => name.to_owned(),
    }
}

/// Parses the text of one `.msg` file for type `pkg/Type`.
pub fn parse(type_name: &str, text: &str) -> Result<MsgDef, BagError> {
    let package = type_name.split('/').next().unwrap_or("");
    let mut def = MsgDef {
        name: type_name.to_owned(),
        fields: Vec::new(),
        constants: Vec::new(),
    };
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = strip_comment(raw).trim();
        if line.is_empty() {
            continue;
        }
        let (ty, rest) = line.split_once(char::is_whitespace).ok_or_else(|| {
            bad(
                type_name,
                line_no,
                format!("expected `type name`, got `{line}`"),
            )
        })?;
        let rest = rest.trim();
        let (base, arity) = split_arity(ty).map_err(|r| bad(type_name, line_no, r))?;
        if Primitive::parse(base).is_none() && !is_type_name(base) {
            return Err(bad(type_name, line_no, format!("bad type name `{base}`")));
        }
        let unique = |name: &str| {
            if def.fields.iter().any(|f| f.name == name)
                || def.constants.iter().any(|c| c.name == name)
            {
                Err(bad(
                    type_name,
                    line_no,
                    format!("`{name}` is defined twice"),
                ))
            } else {
                Ok(())
            }
        };
        // A constant: `type NAME=value` (the `=` may have spaces around it).
        if let Some((name, value)) = rest.split_once('=') {
            let name = name.trim();
            if !name.contains(char::is_whitespace) {
                if !is_name(name) {
                    return Err(bad(
                        type_name,
                        line_no,
                        format!("bad constant name `{name}`"),
                    ));
                }
                unique(name)?;
                let primitive = Primitive::parse(base).ok_or_else(|| {
                    bad(
                        type_name,
                        line_no,
                        format!("constant {name} of non-primitive type {base}"),
                    )
                })?;
                def.constants.push(Constant {
                    name: name.to_owned(),
                    primitive,
                    value: value.trim().to_owned(),
                });
                continue;
            }
        }
        let (name, default) = match rest.split_once(char::is_whitespace) {
            Some((n, d)) => (n, Some(d.trim().to_owned())),
            None => (rest, None),
        };
        if !is_name(name) {
            return Err(bad(type_name, line_no, format!("bad field name `{name}`")));
        }
        unique(name)?;
        let base = match Primitive::parse(base) {
            Some(p) => BaseType::Primitive(p),
            None => BaseType::Message(resolve(package, base)),
        };
        def.fields.push(Field {
            name: name.to_owned(),
            base,
            arity,
            default,
        });
    }
    Ok(def)
}

/// The separator between definitions in a `ros2msg` schema.
pub const SEPARATOR: &str =
    "================================================================================";

/// Splits a `ros2msg` schema (the root's text, then `MSG: pkg/Type` sections) and parses every
/// definition. The root is first; `root` is its `pkg/Type` (schema names are `pkg/msg/Type`).
pub fn parse_schema(root: &str, schema: &str) -> Result<Vec<MsgDef>, BagError> {
    let mut defs = Vec::new();
    let mut name = root.to_owned();
    let mut text = String::new();
    let mut lines = schema.lines().peekable();
    while let Some(line) = lines.next() {
        if line.trim_end() == SEPARATOR
            && let Some(next) = lines.peek().and_then(|l| l.strip_prefix("MSG: "))
        {
            let next = next.trim().to_owned();
            lines.next();
            defs.push(parse(&name, &text)?);
            let package = name.split('/').next().unwrap_or("").to_owned();
            name = resolve(&package, &next);
            text.clear();
            continue;
        }
        text.push_str(line);
        text.push('\n');
    }
    defs.push(parse(&name, &text)?);
    Ok(defs)
}

/// `pkg/msg/Type` → `pkg/Type`.
pub fn short_name(schema_name: &str) -> String {
    resolve("", schema_name)
}

/// `pkg/Type` → `pkg/msg/Type`.
pub fn schema_name(type_name: &str) -> String {
    match type_name.split_once('/') {
        Some((p, t)) => format!("{p}/msg/{t}"),
        None => type_name.to_owned(),
    }
}

/// Builds the `ros2msg` schema text of `root` (`pkg/Type`) from a source of `.msg` texts:
/// the root's text, then every transitive dependency once, depth first, each level in sorted
/// order (what rosbag2 writes).
pub fn build_schema(
    root: &str,
    source: &dyn Fn(&str) -> Option<&'static str>,
) -> Result<String, BagError> {
    let text = source(root).ok_or_else(|| BagError::UnknownType(root.to_owned()))?;
    let mut out = text.to_owned();
    let mut seen: Vec<String> = vec![root.to_owned()];
    fn visit(
        name: &str,
        source: &dyn Fn(&str) -> Option<&'static str>,
        seen: &mut Vec<String>,
        order: &mut Vec<(String, &'static str)>,
    ) -> Result<(), BagError> {
        let text = source(name).ok_or_else(|| BagError::UnknownType(name.to_owned()))?;
        let def = parse(name, text)?;
        let mut deps: Vec<String> = def.dependencies().iter().map(|s| s.to_string()).collect();
        deps.sort();
        for d in deps {
            if seen.contains(&d) {
                continue;
            }
            seen.push(d.clone());
            let t = source(&d).ok_or_else(|| BagError::UnknownType(d.clone()))?;
            order.push((d.clone(), t));
            visit(&d, source, seen, order)?;
        }
        Ok(())
    }
    let mut order = Vec::new();
    visit(root, source, &mut seen, &mut order)?;
    for (name, text) in order {
        out.push('\n');
        out.push_str(SEPARATOR);
        out.push_str("\nMSG: ");
        out.push_str(&name);
        out.push('\n');
        out.push_str(text);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_constants_arrays_defaults() {
        let text = "# comment\nint32 ARROW=0\nstring FOO = \"a # b\"\nHeader header\n\
                    float64[3] xs # trailing\nPoint[] points\nuint8[<=4] small\n\
                    string<=10 name \"x\"\ngeometry_msgs/msg/Pose pose\n";
        let d = parse("pkg/T", text).expect("parses");
        assert_eq!(d.constants.len(), 2);
        assert_eq!(d.constants[1].value, "\"a # b\"");
        let names: Vec<&str> = d.fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["header", "xs", "points", "small", "name", "pose"]);
        assert_eq!(
            d.fields[0].base,
            BaseType::Message("std_msgs/Header".into())
        );
        assert_eq!(d.fields[1].arity, Arity::Fixed(3));
        assert_eq!(d.fields[2].base, BaseType::Message("pkg/Point".into()));
        assert_eq!(d.fields[2].arity, Arity::Unbounded);
        assert_eq!(d.fields[3].arity, Arity::Bounded(4));
        assert_eq!(d.fields[4].default.as_deref(), Some("\"x\""));
        assert_eq!(
            d.fields[5].base,
            BaseType::Message("geometry_msgs/Pose".into())
        );
    }

    #[test]
    fn names_are_checked_and_defined_once() {
        for (text, why) in [
            ("= _\n", "bad type name `=`"),
            ("int32 _x\n", "bad field name `_x`"),
            ("int32 9x\n", "bad field name `9x`"),
            ("a/b/c x\n", "bad type name `a/b/c`"),
            ("[3] x\n", "bad type name ``"),
            ("int32 x\nfloat64 x\n", "`x` is defined twice"),
            ("int32 X=1\nint32 X=2\n", "`X` is defined twice"),
            ("int32 -X=1\n", "bad constant name `-X`"),
        ] {
            let e = parse("pkg/T", text).expect_err(text);
            assert!(e.to_string().contains(why), "{text:?}: {e}");
        }
        assert!(parse("pkg/T", "pkg/msg/Type_1 a_b1\nHeader h\n").is_ok());
    }

    #[test]
    fn bad_lines_name_the_line() {
        let e = parse("pkg/T", "int32 ok\nfloat64[ x\n").unwrap_err();
        assert!(
            e.to_string().contains("pkg/T") && e.to_string().contains("line 2"),
            "{e}"
        );
    }

    #[test]
    fn schema_layout_round_trips() {
        let src = |n: &str| -> Option<&'static str> {
            match n {
                "a/Root" => Some("b/Mid m\nLeaf l\n"),
                "b/Mid" => Some("a/Leaf x\n"),
                "a/Leaf" => Some("int8 v\n"),
                _ => None,
            }
        };
        let s = build_schema("a/Root", &src).expect("builds");
        assert_eq!(s.matches("MSG: ").count(), 2, "{s}");
        assert!(s.find("MSG: a/Leaf").expect("leaf") < s.find("MSG: b/Mid").expect("mid"));
        let defs = parse_schema("a/Root", &s).expect("parses");
        let names: Vec<&str> = defs.iter().map(|d| d.name.as_str()).collect();
        assert_eq!(names, ["a/Root", "a/Leaf", "b/Mid"]);
        assert_eq!(short_name("a/msg/Root"), "a/Root");
        assert_eq!(schema_name("a/Root"), "a/msg/Root");
        assert!(matches!(
            build_schema("a/Nope", &src),
            Err(BagError::UnknownType(_))
        ));
    }
}
