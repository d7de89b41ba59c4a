//! The benchmark at small sizes: deterministic for any thread count, the tuning picks its
//! best candidate and starts from the preset, and the committed tuning file fits the
//! assists' present parameters.

use std::path::{Path, PathBuf};
use veer_experiment::benchmark::{self, BenchmarkConfig, Contender, Field, Tuning};
use veer_experiment::knobs;
use veer_experiment::protocol::Driver;
use veer_sim::scenario::Scenario;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenarios(names: &[&str]) -> Vec<Scenario> {
    names
        .iter()
        .map(|n| {
            Scenario::load(&root().join(format!("scenarios/{n}.toml"))).expect("shipped scenario")
        })
        .collect()
}

fn drivers(names: &[&str]) -> Vec<Driver> {
    names.iter().map(|n| Driver::named(n).unwrap()).collect()
}

fn pool(n: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
}

#[test]
fn every_assist_gives_the_same_benchmark_on_one_thread_and_on_two() {
    let courses = scenarios(&["suite-opening-left-0.5", "suite-forward-box"]);
    let drivers = drivers(&["operator-6"]);
    let field = Field {
        drivers: &drivers,
        seeds: 1,
        master_seed: 2027,
        on_off_force_n: 0.5405,
    };
    let contenders: Vec<Contender> = benchmark::ASSISTS
        .iter()
        .map(|a| Contender::new(a, &knobs::defaults(a).unwrap(), &courses).unwrap())
        .collect();
    let on = |n| {
        pool(n).install(|| {
            let runs = benchmark::run(&contenders, &field, &|| ());
            let s = benchmark::summaries(&contenders, &runs, &field, &[true, false]);
            (runs, serde_json::to_string(&s).unwrap())
        })
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.0.assisted.len(), benchmark::ASSISTS.len());
    assert_eq!(one.0.assisted[0].len(), 2 * 2);
    assert_eq!(one.0.manual.len(), 2);
    assert_eq!(one.0, two.0);
    assert_eq!(one.1, two.1);
    // Every assist met the same seeds: the on/off trial on a course has one seed for all.
    let seeds: Vec<u64> = one.0.assisted.iter().map(|r| r[0].drive.seed).collect();
    assert!(seeds.windows(2).all(|w| w[0] == w[1]));
}

#[test]
fn the_tuning_keeps_its_best_candidate_and_the_preset_comes_first() {
    let courses = scenarios(&["suite-opening-left-0.5"]);
    let drivers = drivers(&["operator-3"]);
    let field = Field {
        drivers: &drivers,
        seeds: 1,
        master_seed: 9,
        on_off_force_n: 0.5405,
    };
    let assists = vec!["zones".to_string(), "paper-table1".to_string()];
    let t = pool(2)
        .install(|| benchmark::tune(&assists, &courses, &field, 4, &|| ()))
        .unwrap();
    let zones = &t.assists[0];
    assert_eq!(zones.candidates.len(), 4);
    assert_eq!(
        zones.candidates[0].params,
        knobs::defaults("zones").unwrap()
    );
    let best = zones
        .candidates
        .iter()
        .filter_map(|c| c.objective)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(zones.objective, best);
    let winner = zones
        .candidates
        .iter()
        .find(|c| c.objective == Some(best))
        .unwrap();
    assert_eq!(winner.params, zones.params);
    // Table 1 is run as printed: one candidate, no parameters.
    assert_eq!(t.assists[1].candidates.len(), 1);
    assert!(t.assists[1].params.is_empty());
    // The file round-trips.
    let text = serde_json::to_string(&t).unwrap();
    assert_eq!(serde_json::from_str::<Tuning>(&text).unwrap(), t);
}

#[test]
fn the_committed_tuning_fits_every_assist_of_the_shipped_configurations() {
    for cfg_name in ["benchmark.toml", "benchmark-heldout.toml"] {
        let path = root().join("experiments").join(cfg_name);
        let text = std::fs::read_to_string(&path).unwrap();
        let cfg = BenchmarkConfig::parse(&text, cfg_name).unwrap();
        let dir = path.parent().unwrap();
        let tuning: Tuning = serde_json::from_str(
            &std::fs::read_to_string(Path::new(dir).join(&cfg.tuning)).unwrap(),
        )
        .unwrap();
        assert_eq!(tuning.courses, {
            let main = root().join("experiments/benchmark.toml");
            let main =
                BenchmarkConfig::parse(&std::fs::read_to_string(main).unwrap(), "b").unwrap();
            main.tuning_courses
        });
        assert_ne!(tuning.master_seed, cfg.master_seed, "{cfg_name}");
        for a in &cfg.assists {
            let p = tuning.params(a, cfg_name).unwrap();
            for k in knobs::knobs(a).unwrap() {
                assert!(p[k.name] >= k.min && p[k.name] <= k.max, "{a}.{}", k.name);
            }
            // The winner is the best of its candidates, the preset's values among them.
            if let Some(t) = tuning.assists.iter().find(|t| &t.name == a) {
                assert_eq!(t.candidates[0].params, knobs::defaults(a).unwrap(), "{a}");
                assert!(
                    t.candidates
                        .iter()
                        .filter_map(|c| c.objective)
                        .all(|o| o >= t.objective)
                );
            }
        }
    }
}
