//! A family of courses like the paper's Fig. 4 (start, a straight, a jog, a straight with an
//! obstacle standing out of one wall, the goal), drawn from a seed.
//!
//! The paper gives Fig. 4 without dimensions; `scenarios/course-fig4.toml` is veer's reading
//! of it (0.70 m wide, 1.5 m from the start to a 30 degree jog left by 0.8 m over 1.4 m, a
//! 0.30 m x 0.12 m box 0.7 m after the jog on the right). A member of the family varies each
//! of those within [`RANGES`], chosen so that every member stays a course the figure could
//! show (DESIGN.md, "Why a family of Fig. 4-like courses?"): a corridor both of whose walls
//! the side sensors see (0.10-0.80 m) from the centre line, the jog where the paper's
//! manual run collides (near `x = 1.8 m`, Fig. 7-8), a jog of 20 to 40 degrees, a box the
//! body passes on the centre line with room to spare, and about 10 s of driving (Fig. 6).
//! Every second member is mirrored (jog to the right, box on the left).
//!
//! The same seed gives the same members, byte for byte, on every machine; member `k` of a
//! seed does not depend on how many are drawn. The centre line's corners are arcs of
//! [`turn_radius_m`](super::generate::turn_radius_m), so the body can follow it.
//!
//! Frames and units: world metres, the start at the origin heading along `+x`, `y` to the
//! left; angles in radians (degrees only in descriptions).

use rand::{RngExt as _, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::fmt::Write as _;

/// Family seed of the tuning set (`scenarios/fig4-family/fig4-1-*.toml`).
pub const TUNING_SEED: u64 = 1;
/// Family seed of the evaluation set (`scenarios/fig4-family/fig4-4-*.toml`), never seen by
/// the tuning.
pub const EVALUATION_SEED: u64 = 4;
/// Members of the tuning set: 24, so that the family's harder corners (a narrow corridor
/// with a deep obstacle far after the jog) are among them; with 8, the evaluation set showed
/// a failure no tuning member had (DESIGN.md).
pub const TUNING_MEMBERS: u32 = 24;
/// Members of the evaluation set.
pub const EVALUATION_MEMBERS: u32 = 8;

/// The members shipped for family seed `seed`: [`TUNING_MEMBERS`] for the tuning seed,
/// [`EVALUATION_MEMBERS`] otherwise.
pub const fn members_of(seed: u64) -> u32 {
    if seed == TUNING_SEED {
        TUNING_MEMBERS
    } else {
        EVALUATION_MEMBERS
    }
}

/// Length of corridor behind the start, m (as `course-fig4`).
pub const BEHIND_START_M: f64 = 0.3;
/// Length of the goal box at the corridor's closed end, m (as `course-fig4`).
pub const GOAL_LENGTH_M: f64 = 0.4;
/// Corridor beyond the obstacle's centre, m (`course-fig4`: 1.0).
pub const AFTER_OBSTACLE_M: f64 = 1.0;

/// A range a member's dimension is drawn from, uniformly, m (angles: rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The dimension.
    pub name: &'static str,
    /// Least value.
    pub min: f64,
    /// Greatest value.
    pub max: f64,
    /// `course-fig4`'s value.
    pub fig4: f64,
}

const fn range(name: &'static str, min: f64, max: f64, fig4: f64) -> Range {
    Range {
        name,
        min,
        max,
        fig4,
    }
}

/// The ranges of the family, in drawing order (DESIGN.md says why each).
pub const RANGES: [Range; 7] = [
    range("width_m", 0.60, 0.80, 0.70),
    range("straight_m", 1.1, 1.9, 1.5),
    range("jog_length_m", 1.0, 1.8, 1.4),
    range("jog_offset_m", 0.5, 1.0, 0.8),
    range("obstacle_after_m", 0.5, 1.0, 0.7),
    range("obstacle_depth_m", 0.08, 0.16, 0.12),
    range("obstacle_length_m", 0.20, 0.40, 0.30),
];

/// The jog's angle to the corridor is kept within this, rad (20 to 40 degrees; a draw
/// outside is drawn again).
pub const JOG_ANGLE_RAD: (f64, f64) = (
    20.0 * std::f64::consts::PI / 180.0,
    40.0 * std::f64::consts::PI / 180.0,
);

/// One member of the family.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Member {
    /// Family seed.
    pub seed: u64,
    /// Index within the seed's members, from 1.
    pub index: u32,
    /// Corridor width, m.
    pub width_m: f64,
    /// Centre line from the start pose to the jog, m (the corridor goes on
    /// [`BEHIND_START_M`] behind it).
    pub straight_m: f64,
    /// The jog's length along the corridor, m.
    pub jog_length_m: f64,
    /// The jog's lateral offset, m (to the left; to the right if mirrored).
    pub jog_offset_m: f64,
    /// From the jog's end to the obstacle's centre, along the corridor, m.
    pub obstacle_after_m: f64,
    /// How far the obstacle stands out of the wall, m.
    pub obstacle_depth_m: f64,
    /// The obstacle's length along the wall, m.
    pub obstacle_length_m: f64,
    /// Jog to the right and obstacle on the left wall (`course-fig4-mirrored`'s way).
    pub mirrored: bool,
}

impl Member {
    /// `course-fig4`'s dimensions, as a member (seed 0, index 0).
    pub fn fig4() -> Member {
        Member {
            seed: 0,
            index: 0,
            width_m: RANGES[0].fig4,
            straight_m: RANGES[1].fig4,
            jog_length_m: RANGES[2].fig4,
            jog_offset_m: RANGES[3].fig4,
            obstacle_after_m: RANGES[4].fig4,
            obstacle_depth_m: RANGES[5].fig4,
            obstacle_length_m: RANGES[6].fig4,
            mirrored: false,
        }
    }

    /// The member's name: `fig4-SEED-INDEX` (index in two digits).
    pub fn name(&self) -> String {
        format!("fig4-{}-{:02}", self.seed, self.index)
    }

    /// The jog's angle to the corridor, rad.
    pub fn jog_angle_rad(&self) -> f64 {
        self.jog_offset_m.atan2(self.jog_length_m)
    }

    /// `y` on the unmirrored course to `y` on this one.
    fn y(&self, y: f64) -> f64 {
        if self.mirrored { -y } else { y }
    }

    /// The corridor's closed far end, `x` in m.
    pub fn end_x_m(&self) -> f64 {
        self.straight_m + self.jog_length_m + self.obstacle_after_m + AFTER_OBSTACLE_M
    }

    /// The centre line's corners (before rounding), m: behind the start, the jog's two
    /// ends, the far end.
    pub fn corners_m(&self) -> [[f64; 2]; 4] {
        let (s, j, o) = (
            self.straight_m,
            self.jog_length_m,
            self.y(self.jog_offset_m),
        );
        [
            [-BEHIND_START_M, 0.0],
            [s, 0.0],
            [s + j, o],
            [self.end_x_m(), o],
        ]
    }

    /// The centre line with its two corners rounded to arcs of `radius_m`, as chords of at
    /// most 5 degrees, points to the millimetre.
    pub fn path_m(&self, radius_m: f64) -> Vec<[f64; 2]> {
        let c = self.corners_m();
        let mut path = vec![c[0]];
        for k in 1..3 {
            let (a, b, n) = (c[k - 1], c[k], c[k + 1]);
            let h_in = (b[1] - a[1]).atan2(b[0] - a[0]);
            let h_out = (n[1] - b[1]).atan2(n[0] - b[0]);
            let turn = h_out - h_in;
            let cut = radius_m * (0.5 * turn.abs()).tan();
            let start = [b[0] - cut * h_in.cos(), b[1] - cut * h_in.sin()];
            let steps = (turn.abs() / 5f64.to_radians()).ceil().max(1.0) as usize;
            // The arc's centre is `radius_m` to the side the path turns to.
            let side = turn.signum();
            let centre = [
                start[0] - side * radius_m * h_in.sin(),
                start[1] + side * radius_m * h_in.cos(),
            ];
            for i in 0..=steps {
                let h = h_in + turn * i as f64 / steps as f64;
                path.push([
                    centre[0] + side * radius_m * h.sin(),
                    centre[1] - side * radius_m * h.cos(),
                ]);
            }
        }
        path.push(c[3]);
        path.iter().map(|p| [mm(p[0]), mm(p[1])]).collect()
    }

    /// The two side walls (left, then right, of the unmirrored course), m: the centre
    /// line's corners offset by half the width, mitred.
    pub fn walls_m(&self) -> [[[f64; 2]; 4]; 2] {
        let half = 0.5 * self.width_m;
        let t = half * (0.5 * self.jog_angle_rad()).tan();
        let c = self.corners_m();
        let wall = |side: f64| {
            let y = |v: f64| self.y(side * half) + v;
            [
                [c[0][0], y(c[0][1])],
                [c[1][0] - side * t, y(c[1][1])],
                [c[2][0] - side * t, y(c[2][1])],
                [c[3][0], y(c[3][1])],
            ]
        };
        [wall(1.0), wall(-1.0)]
    }

    /// The obstacle's centre and size `[along, out of the wall]`, m. It stands out of the
    /// wall on the outside of the jog (the right wall after a jog to the left).
    pub fn obstacle_m(&self) -> ([f64; 2], [f64; 2]) {
        let x = self.straight_m + self.jog_length_m + self.obstacle_after_m;
        let y = self.jog_offset_m - 0.5 * self.width_m + 0.5 * self.obstacle_depth_m;
        (
            [x, self.y(y)],
            [self.obstacle_length_m, self.obstacle_depth_m],
        )
    }

    /// Length of the centre line from the start (not the wall behind it) to the far end,
    /// m (corners not rounded).
    pub fn length_m(&self) -> f64 {
        let c = self.corners_m();
        -BEHIND_START_M
            + c.windows(2)
                .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
                .sum::<f64>()
    }

    /// Time limit, s: 30 s, or 6 s per metre of centre line on longer members, in 5 s
    /// steps (the slowest preset drives `course-fig4`'s 4.9 m in about 18 s).
    pub fn duration_s(&self) -> f64 {
        (6.0 * self.length_m() / 5.0).ceil().max(6.0) * 5.0
    }

    /// The member's scenario file.
    pub fn scenario(&self, radius_m: f64, count: u32) -> String {
        let p = |v: [f64; 2]| format!("[{}, {}]", fmt(v[0]), fmt(v[1]));
        let (turn, other) = if self.mirrored {
            ("right", "left")
        } else {
            ("left", "right")
        };
        let description = format!(
            "Fig. 4-like course: {:.2} m straight, {:.0} degree jog {turn} by {:.2} m over \
             {:.2} m, {:.2} m x {:.2} m obstacle on the {other} {:.2} m after it, {:.2} m wide",
            self.straight_m,
            self.jog_angle_rad().to_degrees(),
            self.jog_offset_m,
            self.jog_length_m,
            self.obstacle_length_m,
            self.obstacle_depth_m,
            self.obstacle_after_m,
            self.width_m,
        );
        let mut s = format!(
            "# Generated by `veer course generate --family fig4 --seed {} --count {count}`: \
             member {} of the Fig. 4 family\n\
             # (veer_sim::map::fig4; docs/experiment.md). {:.1} m of centre line.\n\
             name = \"{}\"\ndescription = \"{description}\"\nseed = 1\n\n\
             [timing]\nphysics_dt_s = 0.001\ncontrol_dt_s = 0.01\nduration_s = {:.0}\n\n\
             [assist]\nenabled = true\npreset = \"recommended\"\n\n[world]\n",
            self.seed,
            self.index,
            self.length_m(),
            self.name(),
            self.duration_s(),
        );
        let [a, b] = self.walls_m();
        for (w, side) in [(a, "left"), (b, "right")] {
            let side = match (self.mirrored, side) {
                (true, "left") => "right",
                (true, _) => "left",
                (false, s) => s,
            };
            let pts: Vec<String> = w.iter().map(|v| p(*v)).collect();
            let _ = writeln!(
                s,
                "[[world.walls]]   # {side} wall\npoints = [{}]",
                pts.join(", ")
            );
        }
        let end = self.end_x_m();
        let half = 0.5 * self.width_m;
        let o = self.y(self.jog_offset_m);
        let _ = writeln!(
            s,
            "[[world.walls]]   # closed end behind the start\npoints = [{}, {}]",
            p([-BEHIND_START_M, -half]),
            p([-BEHIND_START_M, half])
        );
        let _ = writeln!(
            s,
            "[[world.walls]]   # closed end beyond the goal\npoints = [{}, {}]",
            p([end, o - half]),
            p([end, o + half])
        );
        let (centre, size) = self.obstacle_m();
        let _ = writeln!(
            s,
            "[[world.rects]]   # the obstacle, on the {other} wall\ncentre = {}\nsize = {}\n",
            p(centre),
            p(size)
        );
        let _ = write!(
            s,
            "[start]\nx_m = 0.0\ny_m = 0.0\nheading_rad = 0.0\n\n\
             [goal]\nmin_m = {}\nmax_m = {}\n\n[operator]\nkind = \"on-off\"\n\n\
             [course]\n# centre line, its corners arcs of {radius_m:.3} m\npath = [",
            p([end - GOAL_LENGTH_M, o - half]),
            p([end, o + half]),
        );
        let pts: Vec<String> = self.path_m(radius_m).iter().map(|v| p(*v)).collect();
        s.push_str(&pts.join(", "));
        s.push_str("]\n");
        s
    }
}

/// `v` to the millimetre.
fn mm(v: f64) -> f64 {
    let r = (v * 1000.0).round() / 1000.0;
    if r == 0.0 { 0.0 } else { r }
}

/// `v` to the millimetre, as text with no trailing zeros beyond one decimal.
fn fmt(v: f64) -> String {
    let s = format!("{:.3}", mm(v));
    let s = s.trim_end_matches('0');
    if s.ends_with('.') {
        format!("{s}0")
    } else {
        s.to_string()
    }
}

/// The first `count` members of family seed `seed` (indices from 1). Each dimension is
/// drawn uniformly from its [`RANGES`] entry, in that order, rounded to the centimetre
/// (the obstacle's depth and length to 5 mm); a jog outside [`JOG_ANGLE_RAD`] is drawn
/// again. Odd members are as drawn, even members mirrored.
pub fn members(seed: u64, count: u32) -> Vec<Member> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ 0x4649_4734_4641_4d31);
    (1..=count)
        .map(|index| {
            let mut draw = |r: &Range, step: f64| {
                let v = r.min + rng.random::<f64>() * (r.max - r.min);
                ((v / step).round() * step).clamp(r.min, r.max)
            };
            let width_m = draw(&RANGES[0], 0.01);
            let straight_m = draw(&RANGES[1], 0.01);
            let (jog_length_m, jog_offset_m) = loop {
                let l = draw(&RANGES[2], 0.01);
                let o = draw(&RANGES[3], 0.01);
                let a = o.atan2(l);
                if (JOG_ANGLE_RAD.0..=JOG_ANGLE_RAD.1).contains(&a) {
                    break (l, o);
                }
            };
            Member {
                seed,
                index,
                width_m,
                straight_m,
                jog_length_m,
                jog_offset_m,
                obstacle_after_m: draw(&RANGES[4], 0.01),
                obstacle_depth_m: draw(&RANGES[5], 0.005),
                obstacle_length_m: draw(&RANGES[6], 0.005),
                mirrored: index % 2 == 0,
            }
        })
        .collect()
}

/// The scenario files of the first `count` members of `seed`: `(file name, text)`, the
/// centre line's corners rounded to [`turn_radius_m`](super::generate::turn_radius_m).
pub fn files(seed: u64, count: u32) -> Vec<(String, String)> {
    let radius = super::generate::turn_radius_m();
    members(seed, count)
        .iter()
        .map(|m| (format!("{}.toml", m.name()), m.scenario(radius, count)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fig4s_dimensions_give_course_fig4s_walls() {
        let m = Member::fig4();
        let [l, r] = m.walls_m();
        let close =
            |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-3 && (a[1] - b[1]).abs() < 1e-3;
        assert!(
            close(l[1], [1.4071, 0.35]) && close(l[2], [2.8071, 1.15]),
            "{l:?}"
        );
        assert!(
            close(r[1], [1.5929, -0.35]) && close(r[2], [2.9929, 0.45]),
            "{r:?}"
        );
        assert!((m.end_x_m() - 4.6).abs() < 1e-9);
        let (c, s) = m.obstacle_m();
        assert!(close(c, [3.6, 0.51]) && close(s, [0.30, 0.12]), "{c:?}");
        assert!((m.jog_angle_rad().to_degrees() - 29.74).abs() < 0.01);
    }

    #[test]
    fn members_stay_in_range_alternate_sides_and_do_not_depend_on_the_count() {
        let a = members(7, 12);
        assert_eq!(&members(7, 5)[..], &a[..5]);
        assert_ne!(members(8, 1)[0], a[0]);
        for m in &a {
            let v = [
                m.width_m,
                m.straight_m,
                m.jog_length_m,
                m.jog_offset_m,
                m.obstacle_after_m,
                m.obstacle_depth_m,
                m.obstacle_length_m,
            ];
            for (x, r) in v.iter().zip(&RANGES) {
                assert!((r.min..=r.max).contains(x), "{}: {x}", r.name);
            }
            let angle = m.jog_angle_rad();
            assert!((JOG_ANGLE_RAD.0..=JOG_ANGLE_RAD.1).contains(&angle));
            assert_eq!(m.mirrored, m.index % 2 == 0);
        }
    }

    #[test]
    fn a_rounded_corner_stays_within_the_turn_and_ends_on_the_next_leg() {
        let m = Member::fig4();
        let p = m.path_m(0.3);
        assert_eq!(p[0], [-0.3, 0.0]);
        assert_eq!(*p.last().unwrap(), [4.6, 0.8]);
        // every point is between the two straights' ends, and near the unrounded corners
        for q in &p {
            assert!(
                (-0.3..=4.6).contains(&q[0]) && (-0.001..=0.801).contains(&q[1]),
                "{q:?}"
            );
        }
    }
}
