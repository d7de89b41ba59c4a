//! Building floors veer draws itself, at the paper's robot's scale, with routes through them.
//!
//! A floor is composed the way buildings are: corridors 0.5-0.7 m wide whose legs meet at
//! right angles and at slants, doors 0.30-0.40 m clear in 0.1 m walls, a door just after a
//! corner, rooms off a corridor, a hall with pillars, tables and shop fronts, and a block of
//! small offices joined like a maze. Three kinds ([`Kind`]), each drawn from a seed: the same
//! kind and seed give the same bytes on every machine, another seed another building of the
//! same kind (dimensions, door places, the maze's plan, the furniture).
//!
//! Each floor comes with routes ([`Route`]): a centre line through its doors, corridors and
//! rooms, corners rounded to [`TURN_RADIUS_M`] where the legs leave room, the start pose on
//! it and a goal box at its end. A route is drivable: every point of it keeps at least
//! [`ROUTE_CLEARANCE_MIN_M`] (the robot's half-width and a margin) from every solid cell;
//! furniture that would come nearer than [`FURNITURE_GAP_M`] to a route is left out.
//!
//! Frames and units: world metres, `x` right and `y` up, the map's origin at `(0, 0)`; the
//! image is [`RESOLUTION_M`] per cell.

use super::{Occupancy, write_pgm};
use rand::{RngExt as _, SeedableRng};
use rand_pcg::Pcg64Mcg;
use std::fmt::Write as _;

/// Cell size of a generated map, m.
pub const RESOLUTION_M: f64 = 0.02;

/// Half the default robot's width, m (`robot::Footprint::default().width_m / 2`).
pub const ROBOT_HALF_WIDTH_M: f64 = 0.08;

/// Clearance beyond the robot's half-width that every point of a route keeps from walls, m.
pub const CLEARANCE_MARGIN_M: f64 = 0.04;

/// The least distance from a route's centre line to any solid cell, m.
pub const ROUTE_CLEARANCE_MIN_M: f64 = ROBOT_HALF_WIDTH_M + CLEARANCE_MARGIN_M;

/// Furniture (tables, pillars) stays at least this far from a route's centre line, m: a gap
/// of at least 0.5 m between two pieces either side of it.
pub const FURNITURE_GAP_M: f64 = 0.26;

/// Radius a route's corners are rounded to where its legs leave room, m: a little over the
/// default robot's smallest turning radius (0.16 m wheelbase at the 0.61 rad steering limit:
/// 0.23 m).
pub const TURN_RADIUS_M: f64 = 0.30;

/// Wall thickness between rooms, m.
pub const WALL_M: f64 = 0.10;

/// The kinds of floor.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A corridor with rooms off it, a right-angle corner with a fire door just after it and
    /// a slanted leg beyond.
    Office,
    /// A block of small offices (about 1 m square) joined by doors and openings as a maze.
    Maze,
    /// A hall with shop fronts on two sides, pillars and tables, a slanted end wall, entered
    /// and left by corridors.
    Mall,
}

impl Kind {
    /// Every kind, in a fixed order.
    pub const ALL: [Kind; 3] = [Kind::Office, Kind::Maze, Kind::Mall];

    /// The kind's name (`office`, `maze`, `mall`).
    pub fn name(self) -> &'static str {
        match self {
            Kind::Office => "office",
            Kind::Maze => "maze",
            Kind::Mall => "mall",
        }
    }

    /// The kind of a name, if it is one.
    pub fn parse(name: &str) -> Option<Kind> {
        Kind::ALL.into_iter().find(|k| k.name() == name)
    }
}

/// A route through a floor.
#[derive(Clone, Debug, PartialEq)]
pub struct Route {
    /// Short name, unique within its floor (`corner-door`).
    pub name: String,
    /// One line saying what the route passes.
    pub description: String,
    /// Centre line from the start to the goal, corners rounded, m.
    pub path_m: Vec<[f64; 2]>,
    /// Start heading, rad counter-clockwise from `+x`: along the path's first leg.
    pub start_heading_rad: f64,
    /// The smallest radius a corner of the centre line was rounded to, m (infinite if it
    /// has no corner): below [`TURN_RADIUS_M`] where legs are short, as in and out of the
    /// maze's doors.
    pub tightest_turn_m: f64,
    /// Goal box, lower-left corner, m.
    pub goal_min_m: [f64; 2],
    /// Goal box, upper-right corner, m.
    pub goal_max_m: [f64; 2],
}

impl Route {
    /// Length of the centre line, m.
    pub fn length_m(&self) -> f64 {
        self.path_m.windows(2).map(|w| dist(w[0], w[1])).sum()
    }

    /// The longest run a scenario of this route allows, s: three times the time at the
    /// default robot's 0.49 m/s top speed, and 15 s more, rounded up to 5 s.
    pub fn duration_s(&self) -> f64 {
        let t = 3.0 * self.length_m() / 0.49 + 15.0;
        (t / 5.0).ceil() * 5.0
    }
}

/// A generated floor: the map and its routes.
#[derive(Clone, Debug, PartialEq)]
pub struct Building {
    /// The kind.
    pub kind: Kind,
    /// The seed it was drawn from.
    pub seed: u64,
    /// The occupancy grid (origin `(0, 0, 0)`, [`RESOLUTION_M`] per cell).
    pub map: Occupancy,
    /// The routes through it.
    pub routes: Vec<Route>,
    /// What it has, one line.
    pub description: String,
}

impl Building {
    /// `KIND-SEED`, the stem of its files.
    pub fn name(&self) -> String {
        format!("{}-{}", self.kind.name(), self.seed)
    }

    /// The smallest clearance along `route`, m: the least distance from a point of its
    /// centre line (every 0.01 m) to a solid cell or the map's edge.
    pub fn route_clearance_m(&self, route: &Route) -> f64 {
        samples(&route.path_m, 0.01)
            .into_iter()
            .map(|p| clearance_m(&self.map, p, 0.5))
            .fold(f64::INFINITY, f64::min)
    }

    /// The map's YAML in the map_server format, its image `NAME.pgm` beside it.
    pub fn yaml(&self) -> String {
        format!(
            "# A {} floor drawn by `veer map generate --kind {} --seed {}` \
             (crates/veer-sim/src/map/generate.rs): {}\n\
             image: {}.pgm\nresolution: {RESOLUTION_M}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
             occupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n",
            self.kind.name(),
            self.kind.name(),
            self.seed,
            self.description,
            self.name()
        )
    }

    /// The map's image, a binary PGM.
    pub fn pgm(&self) -> Vec<u8> {
        write_pgm(self.map.width, self.map.height, &self.map.free)
    }

    /// A scenario file for `route`: the map, the route's start, goal and centre line, the
    /// on/off operator and the recommended assist (an experiment's plan sets both).
    pub fn scenario(&self, route: &Route) -> String {
        let p = |v: [f64; 2]| format!("[{:.3}, {:.3}]", v[0], v[1]);
        let mut s = format!(
            "# Generated by `veer map generate --kind {} --seed {}`: route `{}` of {}.\n\
             # {} ({:.1} m; least clearance of the centre line {:.3} m, tightest turn {:.2} m).\n\
             name = \"{}-{}\"\ndescription = \"{}\"\nseed = 1\n\n\
             [timing]\nphysics_dt_s = 0.001\ncontrol_dt_s = 0.01\nduration_s = {:.0}\n\n\
             [assist]\nenabled = true\npreset = \"recommended\"\n\n\
             [world]\nmap = \"{}.yaml\"\n\n",
            self.kind.name(),
            self.seed,
            route.name,
            self.name(),
            route.description,
            route.length_m(),
            self.route_clearance_m(route),
            route.tightest_turn_m,
            self.name(),
            route.name,
            route.description,
            route.duration_s(),
            self.name(),
        );
        let s0 = route.path_m[0];
        let _ = write!(
            s,
            "[start]\nx_m = {:.3}\ny_m = {:.3}\nheading_rad = {:.4}\n\n\
             [goal]\nmin_m = {}\nmax_m = {}\n\n[operator]\nkind = \"on-off\"\n\n[course]\npath = [",
            s0[0],
            s0[1],
            route.start_heading_rad,
            p(route.goal_min_m),
            p(route.goal_max_m),
        );
        for (i, v) in route.path_m.iter().enumerate() {
            if i > 0 {
                s.push_str(", ");
            }
            s.push_str(&p(*v));
        }
        s.push_str("]\n");
        s
    }

    /// Every file of the floor: `NAME.pgm`, `NAME.yaml` and `NAME-ROUTE.toml` per route.
    pub fn files(&self) -> Vec<(String, Vec<u8>)> {
        let mut v = vec![
            (format!("{}.pgm", self.name()), self.pgm()),
            (format!("{}.yaml", self.name()), self.yaml().into_bytes()),
        ];
        for r in &self.routes {
            v.push((
                format!("{}-{}.toml", self.name(), r.name),
                self.scenario(r).into_bytes(),
            ));
        }
        v
    }
}

/// The floor of `kind` drawn from `seed`.
pub fn generate(kind: Kind, seed: u64) -> Building {
    // Each kind has its own stream, so office 3 and maze 3 share nothing.
    let stream = match kind {
        Kind::Office => 0x0ff1_ce00,
        Kind::Maze => 0x3a2e_0000,
        Kind::Mall => 0x3a11_0000,
    };
    let mut rng = Pcg64Mcg::seed_from_u64(seed ^ (stream << 20));
    let (sketch, raw, description) = match kind {
        Kind::Office => office(&mut rng),
        Kind::Maze => maze(&mut rng),
        Kind::Mall => mall(&mut rng),
    };
    let map = sketch.raster();
    let routes = raw
        .into_iter()
        .map(|r| {
            let pts = if r.pull { pulled(&map, &r.pts) } else { r.pts };
            route(&r.name, &r.description, &pts)
        })
        .collect();
    Building {
        kind,
        seed,
        map,
        routes,
        description,
    }
}

/// A route as a kind draws it: waypoints, corners not yet rounded.
struct RawRoute {
    name: String,
    description: String,
    pts: Vec<P>,
    /// Whether waypoints may be left out where the straight line past them keeps
    /// [`PULL_CLEARANCE_M`] from walls (a driver cutting across a room).
    pull: bool,
}

fn raw(name: &str, description: &str, pts: Vec<P>, pull: bool) -> RawRoute {
    RawRoute {
        name: name.into(),
        description: description.into(),
        pts,
        pull,
    }
}

/// How far a maze route runs straight either side of a door's middle, m.
const DOOR_RUN_M: f64 = 0.5 * WALL_M + 0.45;

/// Clearance a straight line must keep from walls to stand in for waypoints, m: more than
/// half of any door (0.40 m), so a route never crosses a door at a slant.
const PULL_CLEARANCE_M: f64 = 0.22;

/// `pts` with every waypoint left out that a straight line from the last one kept to a
/// later one passes with [`PULL_CLEARANCE_M`]: the farthest such point is taken each time.
fn pulled(map: &Occupancy, pts: &[P]) -> Vec<P> {
    let clear = |a: P, b: P| {
        samples(&[a, b], 0.01)
            .into_iter()
            .all(|p| clearance_m(map, p, 0.5) >= PULL_CLEARANCE_M)
    };
    let mut out = vec![pts[0]];
    let mut i = 0;
    while i + 1 < pts.len() {
        let j = (i + 2..pts.len())
            .rev()
            .find(|&j| clear(pts[i], pts[j]))
            .unwrap_or(i + 1);
        out.push(pts[j]);
        i = j;
    }
    out
}

// ---------------------------------------------------------------------------------------
// Drawing

type P = [f64; 2];

fn dist(a: P, b: P) -> f64 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

/// A region: a convex polygon (either winding) or a disc.
#[derive(Clone, Debug)]
enum Area {
    Poly(Vec<P>),
    Disc { c: P, r: f64 },
}

impl Area {
    fn contains(&self, p: P) -> bool {
        match self {
            Area::Disc { c, r } => dist(*c, p) < *r,
            Area::Poly(v) => {
                let (mut pos, mut neg) = (false, false);
                for i in 0..v.len() {
                    let (a, b) = (v[i], v[(i + 1) % v.len()]);
                    let cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
                    pos |= cross > 0.0;
                    neg |= cross < 0.0;
                }
                !(pos && neg)
            }
        }
    }

    /// Distance from `p` to the region (0 inside), m.
    fn distance(&self, p: P) -> f64 {
        match self {
            Area::Disc { c, r } => (dist(*c, p) - r).max(0.0),
            Area::Poly(v) => {
                if self.contains(p) {
                    return 0.0;
                }
                (0..v.len())
                    .map(|i| segment_distance(p, v[i], v[(i + 1) % v.len()]))
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }
}

fn segment_distance(p: P, a: P, b: P) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let l2 = dx * dx + dy * dy;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    dist(p, [a[0] + t * dx, a[1] + t * dy])
}

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Area {
    Area::Poly(vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
}

/// Free space drawn, then solid pieces (furniture, cross walls) over it.
struct Sketch {
    width_m: f64,
    height_m: f64,
    free: Vec<Area>,
    solid: Vec<Area>,
}

impl Sketch {
    fn new(width_m: f64, height_m: f64) -> Sketch {
        Sketch {
            width_m,
            height_m,
            free: Vec::new(),
            solid: Vec::new(),
        }
    }

    fn open(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        self.free.push(rect(x0, y0, x1, y1));
    }

    fn block(&mut self, x0: f64, y0: f64, x1: f64, y1: f64) {
        self.solid.push(rect(x0, y0, x1, y1));
    }

    /// A corridor along `pts`, leg `i` of width `widths[i]`, its walls meeting in mitres
    /// at the bends: one convex quadrilateral per leg.
    fn corridor(&mut self, pts: &[P], widths: &[f64]) {
        let n = pts.len();
        let dir = |i: usize| {
            let (a, b) = (pts[i], pts[i + 1]);
            let l = dist(a, b);
            [(b[0] - a[0]) / l, (b[1] - a[1]) / l]
        };
        // The offset point on side `s` (+1 left, -1 right) at vertex `i`.
        let offset = |i: usize, s: f64| -> P {
            let side = |k: usize| {
                let d = dir(k);
                let h = 0.5 * widths[k] * s;
                ([pts[k][0] - d[1] * h, pts[k][1] + d[0] * h], d)
            };
            if i == 0 {
                let (o, _) = side(0);
                return o;
            }
            if i == n - 1 {
                let d = dir(n - 2);
                let h = 0.5 * widths[n - 2] * s;
                return [pts[i][0] - d[1] * h, pts[i][1] + d[0] * h];
            }
            // Intersection of the offset lines of legs i - 1 and i.
            let (d1, d2) = (dir(i - 1), dir(i));
            let (h1, h2) = (0.5 * widths[i - 1] * s, 0.5 * widths[i] * s);
            let a = [pts[i][0] - d1[1] * h1, pts[i][1] + d1[0] * h1];
            let b = [pts[i][0] - d2[1] * h2, pts[i][1] + d2[0] * h2];
            let cross = d1[0] * d2[1] - d1[1] * d2[0];
            if cross.abs() < 1e-9 {
                return b;
            }
            let t = ((b[0] - a[0]) * d2[1] - (b[1] - a[1]) * d2[0]) / cross;
            [a[0] + t * d1[0], a[1] + t * d1[1]]
        };
        for i in 0..n - 1 {
            self.free.push(Area::Poly(vec![
                offset(i, 1.0),
                offset(i + 1, 1.0),
                offset(i + 1, -1.0),
                offset(i, -1.0),
            ]));
        }
    }

    /// Places `piece` unless it comes within [`FURNITURE_GAP_M`] of a route.
    fn furnish(&mut self, piece: Area, routes: &[Vec<P>]) -> bool {
        let near = routes
            .iter()
            .flat_map(|r| samples(r, 0.02))
            .any(|p| piece.distance(p) < FURNITURE_GAP_M);
        if !near {
            self.solid.push(piece);
        }
        !near
    }

    fn raster(&self) -> Occupancy {
        let cells = |m: f64| (m / RESOLUTION_M).round() as usize;
        let (w, h) = (cells(self.width_m), cells(self.height_m));
        let mut free = vec![false; w * h];
        for r in 0..h {
            for c in 0..w {
                let p = [
                    (c as f64 + 0.5) * RESOLUTION_M,
                    (r as f64 + 0.5) * RESOLUTION_M,
                ];
                free[r * w + c] = self.free.iter().any(|a| a.contains(p))
                    && !self.solid.iter().any(|a| a.contains(p));
            }
        }
        Occupancy {
            width: w,
            height: h,
            free,
            resolution_m: RESOLUTION_M,
            origin: [0.0, 0.0, 0.0],
        }
    }
}

/// Distance from `p` (world, m) to the nearest solid cell or the map's edge, looked for
/// within `search_m` (returned if none is nearer). The map's origin must be unrotated.
pub fn clearance_m(map: &Occupancy, p: [f64; 2], search_m: f64) -> f64 {
    let res = map.resolution_m;
    let (x, y) = ((p[0] - map.origin[0]) / res, (p[1] - map.origin[1]) / res);
    let reach = (search_m / res).ceil() as isize + 1;
    let (cx, cy) = (x.floor() as isize, y.floor() as isize);
    let mut best = search_m;
    for r in cy - reach..=cy + reach {
        for c in cx - reach..=cx + reach {
            if map.is_free(c, r) {
                continue;
            }
            let dx = (x - (c as f64 + 0.5)).abs() - 0.5;
            let dy = (y - (r as f64 + 0.5)).abs() - 0.5;
            let d = dx.max(0.0).hypot(dy.max(0.0)) * res;
            best = best.min(d);
        }
    }
    best
}

/// Points along a polyline every `step_m` (and its vertices).
fn samples(path: &[P], step_m: f64) -> Vec<P> {
    let mut out = Vec::new();
    for w in path.windows(2) {
        let n = (dist(w[0], w[1]) / step_m).ceil().max(1.0) as usize;
        for k in 0..n {
            let t = k as f64 / n as f64;
            out.push([
                w[0][0] + t * (w[1][0] - w[0][0]),
                w[0][1] + t * (w[1][1] - w[0][1]),
            ]);
        }
    }
    if let Some(l) = path.last() {
        out.push(*l);
    }
    out
}

/// `pts` with each interior corner replaced by an arc of [`TURN_RADIUS_M`], smaller where
/// the legs either side are short (an arc takes at most 45 % of either leg).
fn rounded(pts: &[P]) -> Vec<P> {
    rounded_with_radius(pts).0
}

/// As [`rounded`], and the smallest radius used (infinite with no corner).
fn rounded_with_radius(pts: &[P]) -> (Vec<P>, f64) {
    let mut tightest = f64::INFINITY;
    let mut out = vec![pts[0]];
    for i in 1..pts.len() - 1 {
        let (a, v, b) = (pts[i - 1], pts[i], pts[i + 1]);
        let (l1, l2) = (dist(a, v), dist(v, b));
        let d1 = [(v[0] - a[0]) / l1, (v[1] - a[1]) / l1];
        let d2 = [(b[0] - v[0]) / l2, (b[1] - v[1]) / l2];
        let turn = (d1[0] * d2[1] - d1[1] * d2[0]).atan2(d1[0] * d2[0] + d1[1] * d2[1]);
        if turn.abs() < 1e-3 {
            out.push(v);
            continue;
        }
        let tan = (0.5 * turn.abs()).tan();
        let r = TURN_RADIUS_M.min(0.45 * l1.min(l2) / tan);
        tightest = tightest.min(r);
        let t = r * tan;
        let p1 = [v[0] - d1[0] * t, v[1] - d1[1] * t];
        // The arc's centre is to the left of the first leg for a left turn.
        let s = turn.signum();
        let c = [p1[0] - d1[1] * r * s, p1[1] + d1[0] * r * s];
        let a0 = (p1[1] - c[1]).atan2(p1[0] - c[0]);
        let steps = ((turn.abs() / 0.2).ceil() as usize).max(2);
        for k in 0..=steps {
            let ang = a0 + turn * k as f64 / steps as f64;
            out.push([c[0] + r * ang.cos(), c[1] + r * ang.sin()]);
        }
    }
    out.push(pts[pts.len() - 1]);
    // Arc points are kept to the millimetre, as the scenario files write them.
    let out = out
        .iter()
        .map(|p| {
            [
                (p[0] * 1000.0).round() / 1000.0,
                (p[1] * 1000.0).round() / 1000.0,
            ]
        })
        .collect();
    (out, tightest)
}

/// A route along `pts` (corners rounded), its goal a 0.3 m box on the last point.
fn route(name: &str, description: &str, pts: &[P]) -> Route {
    let (path_m, tightest_turn_m) = rounded_with_radius(pts);
    let (a, b) = (path_m[0], path_m[1]);
    let end = path_m[path_m.len() - 1];
    let h = 0.15;
    Route {
        name: name.into(),
        description: description.into(),
        start_heading_rad: (b[1] - a[1]).atan2(b[0] - a[0]),
        tightest_turn_m,
        goal_min_m: [end[0] - h, end[1] - h],
        goal_max_m: [end[0] + h, end[1] + h],
        path_m,
    }
}

/// A length drawn uniformly from `[lo, hi]`, rounded to two cells: half of it is still on
/// the map's grid, so a door centred on a corridor has both jambs on cell edges.
fn draw(rng: &mut Pcg64Mcg, lo: f64, hi: f64) -> f64 {
    let v = rng.random_range(lo..=hi);
    let two = 2.0 * RESOLUTION_M;
    (v / two).round() * two
}

// ---------------------------------------------------------------------------------------
// The kinds

/// Office floor: corridor A along the bottom (rooms above and below it, doors 0.30-0.40 m),
/// a right-angle corner left into corridor B, a fire door across B just after the corner,
/// and at B's top a leg C slanted 25-40 degrees to the right.
fn office(rng: &mut Pcg64Mcg) -> (Sketch, Vec<RawRoute>, String) {
    let o = 0.2;
    let w_a = draw(rng, 0.56, 0.70);
    let w_b = draw(rng, 0.50, 0.64);
    let depth_s = draw(rng, 1.2, 1.5);
    let y_a0 = o + depth_s + WALL_M;
    let y_a = y_a0 + 0.5 * w_a;
    let y_a1 = y_a0 + w_a;
    let room_w = [draw(rng, 1.6, 2.0), draw(rng, 1.4, 1.8)];
    let x_c = o + room_w[0] + WALL_M + room_w[1] + WALL_M;
    let x_b = x_c + 0.5 * w_b;
    let after = draw(rng, 0.30, 0.55);
    let y_f = y_a1 + after;
    let door_f = draw(rng, 0.30, 0.36);
    let len_b2 = draw(rng, 1.3, 1.7);
    let y_j = y_f + WALL_M + len_b2;
    let slant = rng.random_range(25f64..=40.0).to_radians();
    let len_c = draw(rng, 1.5, 2.0);
    let c_end = [x_b + len_c * slant.sin(), y_j + len_c * slant.cos()];
    let depth_n = draw(rng, 1.5, 1.9);
    let width = (c_end[0] + w_b + o + 0.2).max(x_c + w_b + o + 0.6);
    let height = (c_end[1] + w_b + o + 0.2).max(y_a1 + WALL_M + depth_n + o + 0.2);
    let mut s = Sketch::new((width / 0.1).ceil() * 0.1, (height / 0.1).ceil() * 0.1);
    // A, B and C as one corridor; the fire door is a cross wall with a door in it.
    s.corridor(&[[o, y_a], [x_b, y_a], [x_b, y_j], c_end], &[w_a, w_b, w_b]);
    s.block(x_c - 0.1, y_f, x_b - 0.5 * door_f, y_f + WALL_M);
    s.block(x_b + 0.5 * door_f, y_f, x_c + w_b + 0.1, y_f + WALL_M);
    // Rooms above A, each with a door in A's wall; the second's beside the corner.
    let y_n0 = y_a1 + WALL_M;
    let mut doors = Vec::new();
    let mut x0 = o;
    for (k, w) in room_w.iter().enumerate() {
        s.open(x0, y_n0, x0 + w, y_n0 + depth_n);
        let cw = draw(rng, 0.30, 0.40);
        let centre = if k == 0 {
            // Far enough from the start for a turn of TURN_RADIUS_M into it.
            x0 + draw(rng, 1.0, w - 0.4)
        } else {
            // Just before the corner: the jamb 0.10-0.20 m from the room's far wall.
            x0 + w - draw(rng, 0.10, 0.20) - 0.5 * cw
        };
        s.open(centre - 0.5 * cw, y_a1, centre + 0.5 * cw, y_n0);
        doors.push(centre);
        x0 += w + WALL_M;
    }
    // A room below A with its door near the start: passed, not entered.
    let cw = draw(rng, 0.30, 0.40);
    let xs = o + draw(rng, 0.9, 1.3);
    s.open(o, o, x_c - 0.1, o + depth_s);
    s.open(xs - 0.5 * cw, o + depth_s, xs + 0.5 * cw, y_a0);
    let start = [o + 0.35, y_a];
    // Route 1: along A, round the corner, through the fire door, up B, along C.
    let r1 = vec![
        start,
        [x_b, y_a],
        [x_b, y_j],
        [c_end[0] - 0.35 * slant.sin(), c_end[1] - 0.35 * slant.cos()],
    ];
    // Route 2: along A and left through the first room's door, to the room's far corner.
    let inside = y_n0 + 0.4;
    let goal = [o + room_w[0] - 0.4, y_n0 + depth_n - 0.4];
    let goal = if (goal[0] - doors[0]).abs() < 0.3 {
        [o + 0.4, goal[1]]
    } else {
        goal
    };
    let r2 = vec![start, [doors[0], y_a], [doors[0], inside], goal];
    // A desk in each room above A, and one below: left out where a route runs.
    let routes_pts = [rounded(&r1), rounded(&r2)];
    let mut x0 = o;
    for w in room_w {
        let (tw, td) = (draw(rng, 0.5, 0.7), draw(rng, 0.4, 0.5));
        let tx = x0 + draw(rng, 0.2, w - tw - 0.2);
        let ty = y_n0 + draw(rng, 0.5, depth_n - td - 0.15);
        s.furnish(rect(tx, ty, tx + tw, ty + td), &routes_pts);
        x0 += w + WALL_M;
    }
    let desc = format!(
        "{w_a:.2} m corridor past three rooms (doors {:.2}-{:.2} m), a right-angle corner \
         left into a {w_b:.2} m corridor with a {door_f:.2} m fire door {after:.2} m after \
         it, and a leg slanted {:.0} degrees",
        0.30,
        0.40,
        slant.to_degrees()
    );
    let routes = vec![
        raw(
            "corner-door",
            &format!(
                "along the corridor, left round the corner, through the {door_f:.2} m fire \
                 door just after it, up and along the {:.0} degree slanted leg",
                slant.to_degrees()
            ),
            r1,
            false,
        ),
        raw(
            "into-room",
            "along the corridor and left through a door into a room, round its desk to the far corner",
            r2,
            false,
        ),
    ];
    (s, routes, desc)
}

/// Maze-like office block: 4 x 3 offices of 1.0-1.2 m joined as a maze drawn from the seed
/// (each office reachable from every other one way), by doors 0.30-0.40 m (half of them
/// beside a corner) and 0.5-0.7 m openings; routes between opposite corners.
fn maze(rng: &mut Pcg64Mcg) -> (Sketch, Vec<RawRoute>, String) {
    let (nx, ny) = (4usize, 3usize);
    let o = 0.2;
    let cell = draw(rng, 1.00, 1.20);
    let pitch = cell + WALL_M;
    let x0 = |i: usize| o + i as f64 * pitch;
    let y0 = |j: usize| o + j as f64 * pitch;
    let mut s = Sketch::new(
        ((2.0 * o + nx as f64 * pitch - WALL_M) / 0.1).ceil() * 0.1,
        ((2.0 * o + ny as f64 * pitch - WALL_M) / 0.1).ceil() * 0.1,
    );
    for i in 0..nx {
        for j in 0..ny {
            s.open(x0(i), y0(j), x0(i) + cell, y0(j) + cell);
        }
    }
    // A maze by depth-first search from office (0, 0), neighbours in a seeded order.
    let id = |i: usize, j: usize| j * nx + i;
    let mut seen = vec![false; nx * ny];
    let mut links: Vec<(usize, usize)> = Vec::new();
    let mut stack = vec![(0usize, 0usize)];
    seen[0] = true;
    while let Some(&(i, j)) = stack.last() {
        let mut next: Vec<(usize, usize)> = Vec::new();
        if i > 0 {
            next.push((i - 1, j));
        }
        if i + 1 < nx {
            next.push((i + 1, j));
        }
        if j > 0 {
            next.push((i, j - 1));
        }
        if j + 1 < ny {
            next.push((i, j + 1));
        }
        next.retain(|&(a, b)| !seen[id(a, b)]);
        if next.is_empty() {
            stack.pop();
            continue;
        }
        let (a, b) = next[rng.random_range(0..next.len())];
        seen[id(a, b)] = true;
        links.push((id(i, j), id(a, b)));
        stack.push((a, b));
    }
    links.sort_unstable_by_key(|&(a, b)| (a.min(b), a.max(b)));
    // Each link: a door (centre, normal from the lower office to the higher, clear width).
    let mut doors: Vec<((usize, usize), P, P)> = Vec::new();
    let (mut narrow, mut wide) = (0, 0);
    for &(a, b) in &links {
        let (lo, hi) = (a.min(b), a.max(b));
        let (i, j) = (lo % nx, lo / nx);
        let horizontal = hi == lo + 1;
        let opening = rng.random_range(0..10) < 3;
        let cw = if opening {
            wide += 1;
            draw(rng, 0.50, 0.70)
        } else {
            narrow += 1;
            draw(rng, 0.30, 0.40)
        };
        // A door beside a corner (the jamb 0.10-0.15 m from it) or in the middle.
        let along = if !opening && rng.random_range(0..2) == 0 {
            let jamb = draw(rng, 0.10, 0.15);
            if rng.random_range(0..2) == 0 {
                jamb + 0.5 * cw
            } else {
                cell - jamb - 0.5 * cw
            }
        } else {
            0.5 * cell
        };
        let (c, n) = if horizontal {
            let xw = x0(i) + cell;
            s.open(
                xw,
                y0(j) + along - 0.5 * cw,
                xw + WALL_M,
                y0(j) + along + 0.5 * cw,
            );
            ([xw + 0.5 * WALL_M, y0(j) + along], [1.0, 0.0])
        } else {
            let yw = y0(j) + cell;
            s.open(
                x0(i) + along - 0.5 * cw,
                yw,
                x0(i) + along + 0.5 * cw,
                yw + WALL_M,
            );
            ([x0(i) + along, yw + 0.5 * WALL_M], [0.0, 1.0])
        };
        doors.push(((lo, hi), c, n));
    }
    // The way between two offices through the maze, as a route: from office middle to
    // office middle, 0.45 m straight in and out of each door, waypoints left out where a
    // straight line clears them.
    let centre = |k: usize| [x0(k % nx) + 0.5 * cell, y0(k / nx) + 0.5 * cell];
    let way = |from: usize, to: usize| -> Vec<P> {
        // Breadth-first search over the links.
        let mut prev = vec![usize::MAX; nx * ny];
        prev[from] = from;
        let mut queue = std::collections::VecDeque::from([from]);
        while let Some(k) = queue.pop_front() {
            for &((a, b), _, _) in &doors {
                let other = if a == k {
                    b
                } else if b == k {
                    a
                } else {
                    continue;
                };
                if prev[other] == usize::MAX {
                    prev[other] = k;
                    queue.push_back(other);
                }
            }
        }
        let mut cells = vec![to];
        while *cells.last().expect("non-empty") != from {
            let k = prev[*cells.last().expect("non-empty")];
            cells.push(k);
        }
        cells.reverse();
        let mut pts = vec![centre(from)];
        for w in cells.windows(2) {
            let key = (w[0].min(w[1]), w[0].max(w[1]));
            let &(_, c, n) = doors.iter().find(|d| d.0 == key).expect("a linked pair");
            let s = if w[1] > w[0] { 1.0 } else { -1.0 };
            // Straight through the door from 0.45 m before its wall to 0.45 m after: a turn
            // rounded at the far points leaves the body (0.11 m behind the centre of
            // gravity) straight past the jambs, which a turn begun in the door does not.
            for off in [
                -DOOR_RUN_M,
                -0.5 * WALL_M - 0.05,
                0.5 * WALL_M + 0.05,
                DOOR_RUN_M,
            ] {
                pts.push([c[0] + s * n[0] * off, c[1] + s * n[1] * off]);
            }
            pts.push(centre(w[1]));
        }
        // Drop points that repeat one (in and out of an office at the same spot).
        pts.dedup_by(|a, b| dist(*a, *b) < 0.05);
        pts
    };
    let routes = vec![
        raw(
            "across",
            "through the offices from the bottom-left one to the top-right one",
            way(id(0, 0), id(nx - 1, ny - 1)),
            true,
        ),
        raw(
            "diagonal",
            "through the offices from the top-left one to the bottom-right one",
            way(id(0, ny - 1), id(nx - 1, 0)),
            true,
        ),
    ];
    let desc = format!(
        "{nx} x {ny} offices of {cell:.2} m joined as a maze by {narrow} doors (0.30-0.40 m) \
         and {wide} openings (0.50-0.70 m)"
    );
    (s, routes, desc)
}

/// Mall: an entrance corridor into a hall with shop fronts along both long sides, two rows
/// of pillars, tables, the far wall slanted, and an exit corridor through it.
fn mall(rng: &mut Pcg64Mcg) -> (Sketch, Vec<RawRoute>, String) {
    let o = 0.2;
    let w_in = draw(rng, 0.60, 0.70);
    let len_in = draw(rng, 1.2, 1.6);
    let hall_l = draw(rng, 4.6, 5.6);
    let hall_w = draw(rng, 2.8, 3.4);
    let slant = draw(rng, 0.8, 1.4);
    let w_out = draw(rng, 0.56, 0.66);
    let depth = [draw(rng, 1.0, 1.3), draw(rng, 1.0, 1.3)];
    let y_h0 = o + depth[0] + WALL_M;
    let y_h1 = y_h0 + hall_w;
    let y_c = y_h0 + 0.5 * hall_w;
    let x_h0 = o + len_in;
    let x_h1 = x_h0 + hall_l;
    // The east wall runs from (x_h1, y_h0) to (x_h1 + slant, y_h1): at the middle height it
    // is at x_mid.
    let x_mid = x_h1 + 0.5 * slant;
    let len_out = draw(rng, 1.2, 1.6);
    let x_end = x_mid + len_out;
    let mut s = Sketch::new(
        ((x_end.max(x_h1 + slant) + o) / 0.1).ceil() * 0.1,
        ((y_h1 + WALL_M + depth[1] + o) / 0.1).ceil() * 0.1,
    );
    s.open(o, y_c - 0.5 * w_in, x_h0 + 0.1, y_c + 0.5 * w_in);
    s.free.push(Area::Poly(vec![
        [x_h0, y_h0],
        [x_h1, y_h0],
        [x_h1 + slant, y_h1],
        [x_h0, y_h1],
    ]));
    s.open(x_mid - 0.6, y_c - 0.5 * w_out, x_end, y_c + 0.5 * w_out);
    // Shops along both sides, each behind a front with an entrance; one entrance on the
    // north side a 0.30-0.36 m door, the others 0.5-1.0 m.
    let mut fronts: Vec<(P, f64, bool)> = Vec::new();
    let door_shop = rng.random_range(0..2usize);
    for side in 0..2 {
        let mut x = x_h0;
        let mut k = 0;
        loop {
            let w = draw(rng, 1.2, 1.6);
            if x + w > x_h1 - 0.1 {
                break;
            }
            let (ya, yb, yf) = if side == 0 {
                (o, o + depth[0], o + depth[0])
            } else {
                (y_h1 + WALL_M, y_h1 + WALL_M + depth[1], y_h1)
            };
            s.open(x, ya, x + w, yb);
            let door = side == 1 && k == door_shop;
            let cw = if door {
                draw(rng, 0.30, 0.36)
            } else {
                draw(rng, 0.5, (w - 0.3).min(1.0))
            };
            let c = x + draw(rng, 0.15 + 0.5 * cw, w - 0.15 - 0.5 * cw);
            s.open(c - 0.5 * cw, yf, c + 0.5 * cw, yf + WALL_M);
            fronts.push(([c, yf + 0.5 * WALL_M], cw, side == 1));
            x += w + WALL_M;
            k += 1;
        }
    }
    let start = [o + 0.35, y_c];
    let amp = draw(rng, 0.30, 0.45);
    let r1 = vec![
        start,
        [x_h0 + 0.3, y_c],
        [x_h0 + 0.35 * hall_l, y_c + amp],
        [x_h0 + 0.7 * hall_l, y_c - amp],
        [x_mid - 0.6, y_c],
        [x_end - 0.35, y_c],
    ];
    let &(door, _, _) = fronts
        .iter()
        .filter(|f| f.2)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .expect("the north side has shops");
    let r2 = vec![
        start,
        [x_h0 + 0.3, y_c],
        [door[0], y_c + 0.2],
        [door[0], y_h1 - 0.35],
        [door[0], y_h1 + WALL_M + 0.5 * depth[1]],
    ];
    let routes_pts = [rounded(&r1), rounded(&r2)];
    // Two rows of pillars at a regular pitch, and tables scattered over the hall.
    let pitch = draw(rng, 1.3, 1.7);
    let r_p = draw(rng, 0.10, 0.15);
    let rows = [y_c - 0.25 * hall_w - 0.1, y_c + 0.25 * hall_w + 0.1];
    let mut pillars = 0;
    for y in rows {
        let mut x = x_h0 + 0.5 * pitch + 0.3;
        while x < x_h1 - 0.3 {
            pillars += usize::from(s.furnish(Area::Disc { c: [x, y], r: r_p }, &routes_pts));
            x += pitch;
        }
    }
    let mut tables = 0;
    for _ in 0..14 {
        let (tw, td) = (draw(rng, 0.4, 0.6), draw(rng, 0.4, 0.6));
        let tx = draw(rng, x_h0 + 0.2, x_h1 - tw - 0.2);
        let ty = draw(rng, y_h0 + 0.3, y_h1 - td - 0.3);
        tables += usize::from(s.furnish(rect(tx, ty, tx + tw, ty + td), &routes_pts));
    }
    let routes = vec![
        raw(
            "across",
            "from the entrance corridor weaving between the hall's pillars and tables to the \
             exit corridor through the slanted far wall",
            r1,
            false,
        ),
        raw(
            "into-shop",
            "from the entrance corridor across the hall and through a shop's narrow door",
            r2,
            false,
        ),
    ];
    let desc = format!(
        "a {hall_l:.1} m x {hall_w:.1} m hall with {} shop fronts, {pillars} pillars of \
         {r_p:.2} m radius, {tables} tables, the far wall slanted {:.0} degrees",
        fronts.len(),
        (slant / hall_w).atan().to_degrees()
    );
    (s, routes, desc)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_convex_polygon_contains_its_inside_either_winding() {
        let a = rect(0.0, 0.0, 1.0, 1.0);
        assert!(a.contains([0.5, 0.5]) && !a.contains([1.5, 0.5]));
        let Area::Poly(mut v) = a else { unreachable!() };
        v.reverse();
        let b = Area::Poly(v);
        assert!(b.contains([0.5, 0.5]) && !b.contains([0.5, -0.1]));
        assert!((b.distance([2.0, 0.5]) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_rounded_corner_stays_between_its_legs_and_keeps_the_ends() {
        let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]];
        let r = rounded(&pts);
        assert_eq!(r[0], pts[0]);
        assert_eq!(*r.last().unwrap(), pts[2]);
        // The arc's middle is TURN_RADIUS_M (sqrt 2 - 1) inside the corner.
        let inset = r
            .iter()
            .map(|p| dist(*p, [1.0, 0.0]))
            .fold(f64::INFINITY, f64::min);
        let want = TURN_RADIUS_M * (std::f64::consts::SQRT_2 - 1.0);
        assert!((inset - want).abs() < 0.01, "{inset} vs {want}");
    }

    #[test]
    fn clearance_is_the_distance_to_the_nearest_solid_cell() {
        let mut s = Sketch::new(1.0, 1.0);
        s.open(0.2, 0.2, 0.8, 0.8);
        let m = s.raster();
        assert!((clearance_m(&m, [0.5, 0.5], 0.5) - 0.3).abs() < 1e-9);
        assert!((clearance_m(&m, [0.3, 0.5], 0.5) - 0.1).abs() < 1e-9);
    }
}
