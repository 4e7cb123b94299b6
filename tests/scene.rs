//! The wing's scene: its message structs against the `foxglove_msgs` definitions the recordings
//! embed, and `simulate --mcap` recording it (decoded from the file, the last scene is the
//! whole wing: planform, force arrow, the last wingbeat's tip path).

mod common;

use common::flapwing;
use common::scratch::Scratch;
use flapwing::bag::reader::Bag;
use flapwing::bag::schema;
use flapwing::bag::writer::from_cdr;
use flapwing::msgs::scene as fm;

#[test]
fn scene_types_match_their_embedded_definitions() {
    use common::definitions::assert_matches_embedded_definition as check;
    check::<fm::Color>();
    check::<fm::KeyValuePair>();
    check::<fm::ArrowPrimitive>();
    check::<fm::CubePrimitive>();
    check::<fm::SpherePrimitive>();
    check::<fm::CylinderPrimitive>();
    check::<fm::LinePrimitive>();
    check::<fm::TriangleListPrimitive>();
    check::<fm::TextPrimitive>();
    check::<fm::ModelPrimitive>();
    check::<fm::SceneEntity>();
    check::<fm::SceneEntityDeletion>();
    check::<fm::SceneUpdate>();
    assert!(schema::schema("foxglove_msgs/SceneUpdate").is_ok());
}

#[test]
fn simulate_records_the_scene() {
    let scratch = Scratch::new("scene");
    let out = scratch.join("b3.mcap");
    let o = flapwing(&[
        "simulate",
        "--params",
        "params/b3.yaml",
        "--beats",
        "3",
        "--eval-beats",
        "1",
        "--mcap",
        out.to_str().expect("path"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bag = Bag::open(&out).expect("opens");
    let ch = bag
        .channels_on("/flapwing/scene")
        .next()
        .expect("a scene channel");
    assert_eq!(ch.schema_name(), "foxglove_msgs/msg/SceneUpdate");
    assert_eq!(ch.message_encoding, "cdr");
    // 32 a wingbeat of simulated time, over 3 wingbeats.
    assert!(
        (95..=97).contains(&ch.message_count),
        "{}",
        ch.message_count
    );
    let decoder = ch.decoder().expect("a decoder from the file's schema");
    let mut last = None;
    for m in bag.messages() {
        let m = m.expect("readable");
        if m.topic() == "/flapwing/scene" {
            decoder
                .decode(&m.data)
                .expect("the file's schema decodes it");
            last = Some(m.data);
        }
    }
    let u: fm::SceneUpdate = from_cdr(&last.expect("scenes")).expect("decodes");
    let ids: Vec<&str> = u.entities.iter().map(|e| e.id.as_str()).collect();
    assert_eq!(ids, ["planform", "force", "tip_path"]);
    assert_eq!(u.entities[1].arrows.len(), 1);
    // The dense samples of the last wingbeat: 512 of them, give or take the boundary.
    let path = u.entities[2].lines[0].points.len();
    assert!((500..=530).contains(&path), "{path}");
}
