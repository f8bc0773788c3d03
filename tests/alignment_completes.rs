//! Alignment always completes: on navd-sim's drive15 (mid-grade MEMS IMU that cannot
//! gyrocompass, 1 Hz GNSS 1.5 m / 2 m), with GNSS positions only (no receiver velocity) and
//! with ZUPT off, the heading comes from the course of successive positions and the filter
//! runs within 10 s of the vehicle starting to move.

mod common;

use common::aided::{Run, rms, run_scenario_with_fixes};

const DRIVE: &str = "config/sim/drive15.toml";

fn positions_only(f: &mut navd::gnss::GnssFix) -> bool {
    f.vel = None;
    true
}

fn check(name: &str, run: &Run) {
    let t_run = run.first_running();
    let late = || run.aligned();
    let h = rms(late().map(|p| p.error().dr_n.xy().norm()));
    let y = rms(late().map(|p| p.euler_error_deg()[2]));
    eprintln!(
        "{name}: running {:.1} s after starting to move; horizontal RMS {h:.3} m, yaw RMS \
         {y:.3} deg (from 60 s after starting to move)",
        t_run - run.t_move
    );
    assert!(
        t_run - run.t_move <= 10.0,
        "{name}: {t_run} vs {}",
        run.t_move
    );
    // No worse than the fixes themselves (1.5 m per horizontal axis, about 2.1 m in all).
    assert!(h <= 1.5, "{name}: {h}");
    // The heading is observable from the positions' course and the accelerations: a
    // heading error of a degree would show as 0.35 m of cross-track error per 20 m/s second.
    assert!(y <= 1.0, "{name}: {y}");
}

#[test]
fn positions_only_gnss_aligns_from_the_course_of_successive_positions() {
    let run = run_scenario_with_fixes(
        DRIVE,
        15,
        |c, _| {
            c.gnss.velocity = false;
            c.nhc.enabled = true;
        },
        &positions_only,
    );
    check("positions only", &run);
}

#[test]
fn positions_only_with_zupt_off_still_aligns() {
    let run = run_scenario_with_fixes(
        DRIVE,
        15,
        |c, _| {
            c.gnss.velocity = false;
            c.zupt.enabled = false;
            c.zupt.zaru = false;
        },
        &positions_only,
    );
    check("positions only, ZUPT off", &run);
}

#[test]
fn a_moving_start_with_positions_only_and_no_rest_at_all_aligns() {
    // drive15 without its initial rest: the car is at 10 m/s from the first epoch and then
    // accelerates, turns and stops as in the scenario. Positions only, ZUPT off.
    let run = common::aided::run_scenario_with_edits(
        DRIVE,
        |sc| {
            sc.start.speed = 10.0;
            sc.segments.remove(0);
        },
        |c, _| {
            c.gnss.velocity = false;
            c.zupt.enabled = false;
            c.zupt.zaru = false;
        },
        &positions_only,
    );
    check("moving start, positions only, ZUPT off", &run);
}
