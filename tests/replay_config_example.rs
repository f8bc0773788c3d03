//! The example configuration shipped in `config/` parses and is valid.

#[test]
fn example_replay_config_is_valid() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/replay.toml");
    let c = navd::config::ReplayConfig::load(path).unwrap();
    assert_eq!(c.mechanization.frame, navd::mech::MechKind::Ned);
    assert_eq!(c.init.map(|i| i.lat_deg), Some(45.0));
}

#[test]
fn example_aided_configs_are_valid_and_set_what_they_say() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/replay_aided.toml");
    let c = navd::config::ReplayConfig::load(path).unwrap();
    let b = c.aiding(path).unwrap().unwrap();
    assert_eq!(b.states, 15);
    assert!(b.cfg.nhc.enabled && b.cfg.zupt.enabled && b.cfg.zupt.zaru);
    assert_eq!(
        b.cfg.gnss.lever_arm_b,
        nalgebra::Vector3::new(0.5, 0.0, -1.2)
    );
    assert!((b.cfg.imu_dt - 0.005).abs() < 1e-15);
    assert!(b.cfg.known_height.is_none());
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/config/replay_comma2k19.toml");
    let c = navd::config::ReplayConfig::load(path).unwrap();
    assert!(c.aiding(path).unwrap().is_some());
}
