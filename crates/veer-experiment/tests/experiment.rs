//! The paper's claim, checked in simulation at small sizes (opt-level 2 test profile):
//! the assisted worst case never collides and always reaches the goal with the calibrated
//! preset, every operator of the Table 2 set collides when driving manually, the time
//! ratio is set against the paper's, the report opens with one verdict line per claim, Table 1 as printed does not move the robot, and results do not
//! depend on the number of threads.

use indicatif::ProgressBar;
use std::path::PathBuf;
use veer_experiment::config::{DEFAULT_COURSES, ExperimentConfig};
use veer_experiment::protocol::{self, Plan, trial_seed};
use veer_experiment::{report, work};
use veer_sim::scenario::Scenario;

fn scenarios(names: &[&str]) -> Vec<Scenario> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    names
        .iter()
        .map(|n| Scenario::load(&dir.join(format!("{n}.toml"))).expect("shipped scenario"))
        .collect()
}

fn config(seeds: u32) -> ExperimentConfig {
    ExperimentConfig {
        seeds,
        human_assisted: false,
        bootstrap_resamples: 200,
        ..ExperimentConfig::default()
    }
}

/// The headline: 6 operators x 20 seeds x 3 courses of the on/off worst case with the
/// calibrated preset, on the experiment's own seeds: no collision, every run at the goal.
#[test]
fn calibrated_worst_case_never_collides_and_always_arrives() {
    let cfg = config(20);
    let courses = protocol::with_preset(scenarios(&DEFAULT_COURSES), &cfg.preset, 1.0, 1.0)
        .expect("preset applies");
    let drives = protocol::run_on_off(
        &courses,
        &cfg.operators,
        cfg.seeds,
        cfg.master_seed,
        cfg.on_off_force_n,
    );
    assert_eq!(drives.len(), 3 * 6 * 20);
    let collided = drives.iter().filter(|d| d.collided).count();
    let missed = drives.iter().filter(|d| !d.reached_goal).count();
    assert_eq!((collided, missed), (0, 0));
}

/// A reduced reproduction (3 seeds): the report's safety checks pass (no assisted
/// collision, every assisted run at the goal, every operator collides manually in at least
/// half of its series). The time check (the paper's 1.074 inside our interval of the on/off
/// over manual ratio) is reported as it comes out, and the verdict says the same.
#[test]
fn reduced_reproduction_passes_the_safety_checks() {
    let cfg = config(3);
    let exp = work::run_experiment(&cfg, scenarios(&DEFAULT_COURSES), &ProgressBar::hidden())
        .expect("runs");
    let r = &exp.results;
    let ci = r.time_ratio_ci95.expect("paired runs");
    let holds = ci[0] <= 1.0743 && 1.0743 <= ci[1];
    // Table 2's claim is judged on the paper's course; at 3 series per operator whether
    // each collides in half of them is chance (tests/operators.rs holds the calibration).
    let fig4 = &r.per_course[0];
    assert_eq!(r.table2_course.as_deref(), Some(fig4.course.as_str()));
    let all_collide = fig4
        .operators
        .iter()
        .all(|o| o.manual.series_with_collision >= 0.5);
    for c in &r.checks {
        if c.name.starts_with("time ratio") {
            assert_eq!(c.pass, holds, "{}: {}", c.name, c.detail);
            assert!(
                c.name.contains("on/off worst case over manual"),
                "{}",
                c.name
            );
        } else if c.name.starts_with("manual:") {
            assert_eq!(c.pass, all_collide, "{}: {}", c.name, c.detail);
        } else {
            assert!(c.pass && c.applicable, "{}: {}", c.name, c.detail);
        }
    }
    // The verdict: one line per claim, in order, agreeing with the checks.
    let ids: Vec<char> = r.verdict.iter().map(|c| c.id).collect();
    assert_eq!(ids, ['a', 'b', 'c']);
    assert_eq!(r.verdict[0].reproduced, all_collide);
    assert!(r.verdict[1].reproduced);
    assert_eq!(r.verdict[2].reproduced, holds);
    assert!(r.verdict[2].line().contains(if holds {
        ": reproduced."
    } else {
        ": not reproduced."
    }));
    // No suite course in the paper's plan: no suite check.
    assert!(r.suite_checks.is_empty() && r.beside.iter().all(|b| b.checks.is_empty()));
    // Table 1 as printed: the robot does not move on any course (braking >= full stick)
    let table1 = &r.comparisons[0];
    assert_eq!((table1.steer_scale, table1.brake_scale), (1.0, 1.0));
    for (name, a) in &table1.courses {
        assert!(a.distance_m < 0.01, "{name}: {} m", a.distance_m);
        assert_eq!((a.collisions_total, a.reached_goal), (0, 0.0), "{name}");
    }
    // and with its braking off, its steering does not get the robot around the jog
    let steer_only = &r.comparisons[1];
    assert_eq!(steer_only.brake_scale, 0.0);
    assert!(steer_only.courses[0].1.collisions_total > 0);
    // the outputs render
    let md = report::markdown(r, &report::Notes::default());
    assert!(md.contains("Table 2") && md.contains("9.42"));
    let opening: Vec<&str> = md.lines().take(7).collect();
    assert_eq!(
        opening[..4],
        [
            "# The paper's experiment in simulation",
            "",
            "## Verdict",
            ""
        ]
    );
    for (line, id) in opening[4..].iter().zip(["(a)", "(b)", "(c)"]) {
        assert!(line.starts_with(&format!("- {id} ")), "{line}");
    }
    assert!(!md.contains("see below") && !md.contains(" 1 collisions"));
    let json = serde_json::to_value(r).unwrap();
    for key in [
        "operators",
        "mean_time_manual_s",
        "mean_time_assisted_s",
        "preset",
        "seeds",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
    let op = &json["operators"][0];
    for key in ["collisions", "trials", "time_to_goal_s"] {
        assert!(op["manual"].get(key).is_some(), "manual.{key}");
    }
    for key in ["collisions", "time_to_goal_s", "reached_goal"] {
        assert!(op["assisted"].get(key).is_some(), "assisted.{key}");
    }
}

/// Same plan on one thread and on two: identical cells.
#[test]
fn results_do_not_depend_on_the_thread_count() {
    let mut cfg = config(2);
    cfg.operators = vec!["operator-5".into(), "operator-6".into()];
    cfg.human_assisted = true;
    let plan = Plan::from_config(&cfg, scenarios(&["course-fig4", "corridor-straight"])).unwrap();
    let on = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
            .install(|| protocol::run(&plan, &ProgressBar::hidden()))
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.len(), 2 * 2 * 2);
    assert_eq!(one, two);
    let r1 = report::results(&plan, &cfg.preset, &one, vec![], (100, 1));
    let r2 = report::results(&plan, &cfg.preset, &two, vec![], (100, 1));
    assert_eq!(
        serde_json::to_string(&r1).unwrap(),
        serde_json::to_string(&r2).unwrap()
    );
}

/// A manual trial recorded again from its seed is the same trial (Fig. 8 relies on it).
#[test]
fn a_recorded_trial_reproduces_the_series_trial() {
    let mut cfg = config(1);
    cfg.operators = vec!["operator-6".into()];
    let plan = Plan::from_config(&cfg, scenarios(&["course-fig4"])).unwrap();
    let series = protocol::manual_series(&plan.courses[0], &plan.drivers[0], 0, 10, 2015);
    let last = series.trials.last().unwrap();
    assert_eq!(
        last.seed,
        trial_seed(
            2015,
            "course-fig4",
            "operator-6",
            0,
            series.trials.len() as u32 - 1
        )
    );
    let traj =
        protocol::record(&plan.courses[0], Some(&plan.drivers[0]), false, last.seed).unwrap();
    let x = traj.column("x_m").unwrap();
    let end = last.track_m.last().unwrap();
    assert!((x.last().unwrap() - end[0]).abs() < 1e-12);
}

/// The shipped `veer-calibrated` gains are the committed tuning result's winner, rounded to
/// six decimals: editing one without the other fails here.
#[test]
fn the_calibrated_preset_is_the_committed_tuning_winner() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../experiments/tune-result.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let w = &doc["winner"]["candidate"];
    assert_eq!(w["law"], "root-continuous");
    assert_eq!(w["n"].as_u64(), Some(u64::from(veer_presets::CALIBRATED_N)));
    for (key, shipped) in [
        ("alpha_front", veer_presets::CALIBRATED_ALPHA_1),
        ("alpha_rear", veer_presets::CALIBRATED_ALPHA_2),
        ("beta_front", veer_presets::CALIBRATED_BETA_1),
        ("beta_rear", veer_presets::CALIBRATED_BETA_2),
    ] {
        let tuned = w[key].as_f64().unwrap();
        assert!(
            (tuned - shipped).abs() <= 5e-7,
            "{key}: tuned {tuned}, shipped {shipped}"
        );
    }
    let cal = veer_presets::VEER_CALIBRATED;
    assert!(matches!(
        cal.sensors[0].steer,
        veer_assist::Shaping::RootContinuous { gain, n } if gain == veer_presets::CALIBRATED_ALPHA_1 && n == veer_presets::CALIBRATED_N
    ));
}

/// The shipped `paper-fig4-tuned` scales are the committed scale search's winner, and that
/// search ran on the Fig. 4 family's tuning set only: editing one without the other fails
/// here.
#[test]
fn the_fig4_preset_is_the_committed_scale_winner_tuned_off_the_evaluation_set() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../experiments/fig4-tune-result.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let w = &doc["winner"];
    assert_eq!(
        w["steer_scale"].as_f64(),
        Some(veer_presets::FIG4_STEER_SCALE)
    );
    assert_eq!(
        w["brake_scale"].as_f64(),
        Some(veer_presets::FIG4_BRAKE_SCALE)
    );
    assert_eq!(doc["config"]["preset"], "veer-calibrated");
    let courses: Vec<&str> = doc["config"]["courses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    assert_eq!(courses, veer_experiment::tune::scales::tuning_courses());
    let cfg = ExperimentConfig::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../experiments/paper.toml"),
    )
    .unwrap();
    assert_eq!(cfg.preset, "paper-fig4-tuned");
    for c in &cfg.courses {
        assert!(!c.contains("fig4-1-"), "{c} is a tuning course");
    }
}

/// The tuner refuses, by course, a course whose robot the paper's law cannot drive (six
/// sensors), instead of panicking in a worker; and its default tuning set is none of the
/// experiment's courses.
#[test]
fn the_tuner_refuses_a_course_it_cannot_drive_and_never_tunes_on_the_experiment() {
    use veer_experiment::tune::{self, CALIBRATION_COURSES, TuneConfig};
    let drivers: Vec<protocol::Driver> = ["operator-1"]
        .iter()
        .map(|n| protocol::Driver {
            name: n.to_string(),
            params: veer_sim::operator::human::named(n).unwrap(),
        })
        .collect();
    let e = tune::search(
        &TuneConfig::default(),
        &scenarios(&["suite-forward-box"]),
        &drivers,
        &ProgressBar::hidden(),
    )
    .unwrap_err();
    assert!(e.contains("suite-forward-box"), "{e}");
    assert_eq!(TuneConfig::default().courses, CALIBRATION_COURSES);
    for c in DEFAULT_COURSES {
        assert!(!CALIBRATION_COURSES.contains(&c), "{c}");
    }
    // The benchmark's tuning set contains the calibration's.
    let bench: toml::Table = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../experiments/benchmark.toml"),
    )
    .unwrap()
    .parse()
    .unwrap();
    let tuning: Vec<&str> = bench["tuning_courses"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    for c in CALIBRATION_COURSES {
        assert!(tuning.contains(&c), "{c} is not a benchmark tuning course");
    }
}

/// A plan that does not drive the paper's course (here the straight corridor alone) makes
/// no claim of the paper: its four claim checks read "not applicable", so they cannot fail
/// the command, and it has no verdict.
#[test]
fn a_plan_without_the_papers_course_judges_none_of_its_claims() {
    let cfg = ExperimentConfig {
        courses: vec!["corridor-straight".into()],
        ..config(1)
    };
    let exp = work::run_experiment(
        &cfg,
        scenarios(&["corridor-straight"]),
        &ProgressBar::hidden(),
    )
    .expect("runs");
    let r = &exp.results;
    assert_eq!(r.table2_course, None);
    assert!(r.verdict.is_empty());
    let claims: Vec<_> = r
        .checks
        .iter()
        .filter(|c| {
            c.name.starts_with("assisted worst case")
                || c.name.starts_with("manual:")
                || c.name.starts_with("time ratio")
        })
        .collect();
    assert_eq!(claims.len(), 4);
    for c in claims {
        assert!(!c.applicable && !c.failed(), "{}", c.line());
        assert!(c.detail.contains("course-fig4"), "{}", c.detail);
    }
}
