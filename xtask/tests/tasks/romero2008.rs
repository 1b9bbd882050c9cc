use contour_dtw::sim::{Generator, GeneratorParams, SequenceKind};
use oac_core::McapReader;
use xtask::romero2008::*;

#[test]
fn the_hand_contour_dataset_reads_back_as_generated() {
    let dir = tempfile::tempdir().unwrap();
    let params = generate_hand_contours(dir.path(), 0).unwrap();
    assert_eq!(params["seeds"]["pushing"], contour_dtw::eval::SEED + 1);
    // The schemas are JSON objects (viewers need them to parse).
    for schema in [CONTOURS_SCHEMA, OBJECTS_SCHEMA] {
        assert!(serde_json::from_str::<serde_json::Value>(schema)
            .unwrap()
            .is_object());
    }
    let r = McapReader::open(dir.path().join("hand_contours.mcap")).unwrap();
    assert_eq!(r.topics().len(), 4 * SequenceKind::ALL.len());
    let mut generator = Generator::new(GeneratorParams::default()).unwrap();
    let kind = SequenceKind::Pushing;
    let seq = generator
        .sequence(kind, contour_dtw::eval::SEED + 1)
        .unwrap();
    let contours: Vec<(f64, ContoursMessage)> = r
        .read_messages("/pushing/contours", CONTOURS_SCHEMA_NAME)
        .unwrap();
    assert_eq!(contours.len(), seq.frames.len());
    for ((t, m), f) in contours.iter().zip(&seq.frames) {
        assert_eq!(
            (*t, m.frame, m.hand_pixels),
            (f.time_s, f.index, f.hand_pixels)
        );
        for (v, c) in [(&m.left, &f.left), (&m.right, &f.right)] {
            assert_eq!(v.points.len(), c.points.len());
            assert!(v
                .points
                .iter()
                .zip(&c.points)
                .all(|(a, b)| *a == [b.x, b.y]));
            assert!(v
                .world
                .iter()
                .zip(&c.world)
                .all(|(a, b)| *a == [b.x, b.y, b.z]));
            assert_eq!(v.link, c.link);
        }
    }
    let q = r.read_trajectory("/pushing/joint_states").unwrap();
    assert_eq!(q.dim(), generator.model(kind).dof());
    assert_eq!(q.sample(10).unwrap(), &seq.frames[10].hand_state_q[..]);
    let tips = r.read_markers("/pushing/fingertips").unwrap();
    assert_eq!(tips.frame(0).unwrap()[2], Some(seq.frames[0].tips_world[2]));
    let objects: Vec<(f64, ObjectsMessage)> = r
        .read_messages("/pushing/objects", OBJECTS_SCHEMA_NAME)
        .unwrap();
    // Frame 0's objects: the sleeve (a cylinder) and the box, in the frame's order.
    let (written, truth) = (&objects[0].1.objects, &seq.frames[0].objects);
    assert_eq!(written.len(), truth.len());
    assert!(written
        .iter()
        .any(|o| o.shape == "box" && o.size.len() == 3));
    for (o, t) in written.iter().zip(truth) {
        let p = t.world_from_object().translation;
        assert_eq!(o.translation, [p.x, p.y, p.z]);
    }
    let index: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("index.json")).unwrap())
            .unwrap();
    assert_eq!(index["sequences"][1]["frames"], seq.frames.len());
    assert!(index["rig"].is_object());
}
