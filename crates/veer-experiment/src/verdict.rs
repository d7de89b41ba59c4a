//! The verdict: one line per claim of the paper's Experiments section, reproduced or not,
//! with our figure and its interval beside the paper's, and where our method differs.
//! `report.md` and the console summary of `veer experiment` open with these lines.
//!
//! The claims: (a) Table 2, every operator collides driving manually and none with the
//! assist; (b) the on/off worst case (case 2) never collides; (c) Fig. 6's time, assisted
//! over manual, 10.12 s / 9.42 s = 1.074, judged reproduced when our 95 % interval lies in
//! [`TIME_RATIO_BAND`] around it. The human + assist time ratio is not a claim of
//! the paper and is given after them, labelled so, never set against 1.074.

use crate::check::count;
use crate::claim::{TIME_RATIO_BAND, within_time_band};
use crate::report::{PAPER, Results, paper_time_ratio};
use crate::statistics::wilson95;

pub use crate::claim::{Claim, PAPER_COURSE, SERIES_WITH_COLLISION_MIN};

fn ci2(c: Option<[f64; 2]>) -> String {
    c.map_or("-".into(), |c| format!("{:.2}-{:.2}", c[0], c[1]))
}

fn ci3(c: Option<[f64; 2]>) -> String {
    c.map_or("-".into(), |c| format!("{:.3}-{:.3}", c[0], c[1]))
}

fn pct(c: Option<[f64; 2]>) -> String {
    c.map_or("-".into(), |c| {
        format!("{:.1}-{:.1} %", 100.0 * c[0], 100.0 * c[1])
    })
}

/// The claims (a), (b), (c) from the results.
pub fn claims(r: &Results) -> Vec<Claim> {
    let all = &r.operators;
    let on_off_runs: usize = all.iter().map(|o| o.assisted.runs).sum();
    let on_off_coll: usize = all
        .iter()
        .map(|o| o.assisted.collisions_total as usize)
        .sum();
    let on_off_goal: usize = all
        .iter()
        .map(|o| (o.assisted.reached_goal * o.assisted.runs as f64).round() as usize)
        .sum();
    // Table 2's scope: the paper's course if the plan has it.
    let ops = r
        .table2_course
        .as_ref()
        .and_then(|n| r.per_course.iter().find(|c| &c.course == n))
        .map_or(all, |c| &c.operators);
    let series: usize = ops.iter().map(|o| o.manual.runs).sum();
    let t2_runs: usize = ops.iter().map(|o| o.assisted.runs).sum();
    let t2_coll: usize = ops
        .iter()
        .map(|o| o.assisted.collisions_total as usize)
        .sum();
    let range = |f: &dyn Fn(&crate::report::OperatorAgg) -> f64| {
        let v: Vec<f64> = ops.iter().map(f).collect();
        (
            v.iter().copied().fold(f64::INFINITY, f64::min),
            v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    };
    let (m_lo, m_hi) = range(&|o| o.manual.collisions);
    let (s_lo, s_hi) = range(&|o| o.manual.series_with_collision);
    let all_collide = !ops.is_empty()
        && ops
            .iter()
            .all(|o| o.manual.series_with_collision >= SERIES_WITH_COLLISION_MIN);
    let paper_total: u32 = PAPER.table2_manual.iter().sum();
    let paper_n = PAPER.table2_manual.len();
    let scope = match &r.table2_course {
        Some(c) => format!(
            "on `{c}`, the paper's course ({} each)",
            count(r.seeds as usize, "seed")
        ),
        None => format!(
            "{} on each of {} ({})",
            count(r.seeds as usize, "seed"),
            count(r.courses.len(), "course"),
            r.courses.join(", ")
        ),
    };
    let a = Claim {
        id: 'a',
        claim: "Table 2, manual collisions per operator against assisted: every operator \
                collides manually, none with the assist"
            .into(),
        reproduced: all_collide && t2_coll == 0,
        figure: format!(
            "Manually {:.2} collisions per series (bootstrap 95 % CI {}), by operator \
             {m_lo:.2}-{m_hi:.2}, each in {:.0}-{:.0} % of its series (needed: at least \
             {:.0} %); with the assist {} in {} (Wilson 95 % interval of the rate {}). \
             Paper: {paper_total} collisions in {paper_n} series ({:.2} per series, 1-3 each, \
             every operator), 0 with the assist",
            r.manual_collisions_per_series,
            ci2(r.manual_collisions_per_series_ci95),
            100.0 * s_lo,
            100.0 * s_hi,
            100.0 * SERIES_WITH_COLLISION_MIN,
            count(t2_coll, "collision"),
            count(t2_runs, "run"),
            pct(wilson95(t2_coll, t2_runs)),
            f64::from(paper_total) / paper_n as f64,
        ),
        method: format!(
            "{} model operators ({}), {series} series in all {scope}, against one series per \
             person, so rates, not counts; the assisted runs are the on/off worst case on each \
             operator's seeds, as the paper's Table 2 is",
            ops.len(),
            ops.iter()
                .map(|o| o.name.as_str())
                .collect::<Vec<_>>()
                .join(", "),
        ),
    };
    let b = Claim {
        id: 'b',
        claim: "The on/off worst case (the operator only switches forward motion on and off) \
                without collision"
            .into(),
        reproduced: on_off_runs > 0 && on_off_coll == 0 && on_off_goal == on_off_runs,
        figure: format!(
            "{} in {} on/off runs (Wilson 95 % interval of the rate {}), {on_off_goal} of \
             {on_off_runs} at the goal (Wilson 95 % {}). Paper: no collision, every operator at \
             the goal",
            count(on_off_coll, "collision"),
            on_off_runs,
            pct(wilson95(on_off_coll, on_off_runs)),
            pct(wilson95(on_off_goal, on_off_runs)),
        ),
        method: format!(
            "the paper's law with preset `{}`, not Table 1's gains as printed (which hold the \
             robot still, section \"Table 1's gains\"); simulated courses ({}) and distinct \
             sensor-noise seeds, not the paper's robot on its course",
            r.preset,
            r.courses.join(", ")
        ),
    };
    let paper = paper_time_ratio();
    let c = Claim {
        id: 'c',
        claim: format!(
            "Fig. 6, time to goal, on/off worst case over manual (last trial): the paper's \
             {:.2} s / {:.2} s = {paper:.3}",
            PAPER.mean_time_assisted_s, PAPER.mean_time_manual_s
        ),
        reproduced: r.time_ratio_ci95.is_some_and(within_time_band),
        figure: format!(
            "{} (bootstrap 95 % CI {}) over {}: {} the band {:.2}-{:.2} around the paper's \
             {paper:.3}, and {}; means {:.2} s on/off and {:.2} s manual",
            r.time_ratio.map_or("-".into(), |x| format!("{x:.3}")),
            ci3(r.time_ratio_ci95),
            count(r.time_ratio_pairs, "cell"),
            match r.time_ratio_ci95 {
                Some(c) if within_time_band(c) => "inside",
                Some(_) => "not inside",
                None => "no interval to set against",
            },
            TIME_RATIO_BAND[0],
            TIME_RATIO_BAND[1],
            if r.time_ratio_ci95
                .is_some_and(|c| c[0] <= paper && paper <= c[1])
            {
                "the interval holds the paper's figure"
            } else {
                "the interval does not hold the paper's figure itself"
            },
            r.mean_time_assisted_s,
            r.mean_time_manual_s,
        ),
        method: "the ratio of means over cells where the on/off run and the manual series' \
                 last trial both reached the goal; veer's courses and the robot's top speed \
                 at full stick (0.49 m/s) are assumptions, so absolute times are not the \
                 paper's"
            .into(),
    };
    vec![a, b, c]
}

/// The line after the claims: the human + assist ratio, not in the paper (`None` if the
/// plan did not run the human-like operators with the assist).
pub fn beyond_the_paper(r: &Results) -> Option<String> {
    let ratio = r.time_ratio_human_assisted?;
    Some(format!(
        "Not in the paper: the same operators with the assist over their own manual time \
         (each series' first trial, the same seed), {ratio:.3} (bootstrap 95 % CI {}) over \
         {}; the paper has no such run, so it is not set against {:.3}.",
        ci3(r.time_ratio_human_assisted_ci95),
        count(r.time_ratio_human_assisted_pairs, "paired run"),
        paper_time_ratio()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_claim_reads_as_one_line_with_its_verdict_figure_and_method() {
        let mut c = Claim {
            id: 'c',
            claim: "Fig. 6, time".into(),
            reproduced: false,
            figure: "1.490 (bootstrap 95 % CI 1.483-1.498)".into(),
            method: "veer's courses".into(),
        };
        assert_eq!(
            c.line(),
            "(c) Fig. 6, time: not reproduced. 1.490 (bootstrap 95 % CI 1.483-1.498). \
             Differs in method: veer's courses."
        );
        c.reproduced = true;
        assert!(c.line().contains(": reproduced. "));
        assert!(!c.line().contains('\n'));
        assert!((paper_time_ratio() - 1.0743).abs() < 1e-4);
    }
}
