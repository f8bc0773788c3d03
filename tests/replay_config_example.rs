//! The example configuration shipped in `config/` parses and is valid.

#[test]
fn example_replay_config_is_valid() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/replay.toml");
    let c = navd::config::ReplayConfig::load(path).unwrap();
    assert_eq!(c.mechanization.frame, navd::mech::MechKind::Ned);
    assert_eq!(c.init.map(|i| i.lat_deg), Some(45.0));
}
