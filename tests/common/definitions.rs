//! A message struct's field table against the `.msg` text the recordings embed for its type,
//! both parsed by the schemas' own parser.

use flapwing::bag::{msgdef, schema};
use flapwing::msgs::RosMessage;

/// Panics, naming the type, unless `M`'s fields are the embedded definition's, in order.
pub fn assert_matches_embedded_definition<M: RosMessage>() {
    let name = format!("{}/{}", M::PACKAGE, M::TYPE);
    let text = schema::definition(&name).unwrap_or_else(|| panic!("no definition of {name}"));
    let want = msgdef::parse(&name, text).expect("parses").fields;
    let ours: String = M::FIELDS
        .iter()
        .map(|(n, t)| format!("{t} {n}\n"))
        .collect();
    let got = msgdef::parse(&name, &ours).expect("parses").fields;
    let strip = |fs: Vec<msgdef::Field>| -> Vec<_> {
        fs.into_iter().map(|f| (f.name, f.base, f.arity)).collect()
    };
    assert_eq!(strip(got), strip(want), "{name}");
}
