//! The daemon's configuration file (`navd --config`, `DaemonConfig::parse`): any text either
//! is refused with an error that names the file, or gives a configuration whose summary and
//! file list can be made, whose filter is the one its sections build, and whose pipeline can be
//! specified (the sources are not opened).
#![no_main]
use libfuzzer_sys::fuzz_target;
use navd::daemon::config::{ConfigFileError, DaemonConfig};
use navd::daemon::launch::pipeline_spec;

fuzz_target!(|data: &[u8]| {
    let Some(text) = navd_fuzz::text(data) else {
        return;
    };
    match DaemonConfig::parse(text, navd_fuzz::FILE) {
        Ok(cfg) => {
            let _ = cfg.summary();
            let _ = cfg.paths();
            let again = cfg
                .filter_sections
                .aiding(navd_fuzz::FILE)
                .expect("the accepted sections build")
                .expect("the daemon always has [filter]");
            assert_eq!(again, cfg.built);
            assert!(cfg.daemon.solution_every >= 1);
            let _ = pipeline_spec(&cfg);
        }
        Err(e) => {
            let file = match &e {
                ConfigFileError::Io { file, .. }
                | ConfigFileError::Syntax { file, .. }
                | ConfigFileError::Key { file, .. } => file,
            };
            assert_eq!(file, navd_fuzz::FILE);
        }
    }
});
