//! Occupancy-grid maps in the ROS map_server format, as worlds.
//!
//! A map is a YAML file (`image`, `resolution`, `origin`, `negate`, `occupied_thresh`,
//! `free_thresh`, `mode`) beside a PGM (binary `P5` or text `P2`) or PNG image. Each pixel
//! becomes a cell of `resolution` metres; as map_server reads it (mode `trinary`, the
//! default), a pixel's occupancy is `p = (255 - v) / 255` (`v / 255` with `negate: 1`):
//! occupied above `occupied_thresh`, free below `free_thresh`, unknown between. In mode
//! `scale` and `raw` the same thresholds apply to the same `p`. Unknown cells and the area
//! outside the image are solid for the robot and its sensors (a robot does not drive into
//! what its map does not know).
//!
//! The map becomes walls: every edge between a free cell and a solid one is a wall piece,
//! and pieces along the same row or column are merged into one segment, so a corridor of a
//! few hundred cells is a few walls. Rays and contacts then go through the world's
//! broadphase like any other wall, exactly (not within a cell: the walls are the cells'
//! edges). Row 0 of the image is the map's top (largest `y`); `origin` is the world pose of
//! the bottom-left corner of the bottom-left pixel, `[x_m, y_m, yaw_rad]`.

pub mod fig4;
pub mod generate;

use crate::geometry::{Shape, Vec2};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The most cells a map may have (a 4,000 x 4,000 image).
pub const MAX_CELLS: usize = 16_000_000;

/// A map's YAML, as map_server reads it.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MapMeta {
    /// The image, relative to the YAML file.
    pub image: String,
    /// Cell size, m.
    pub resolution: f64,
    /// World pose of the bottom-left corner: x, y (m), yaw (rad).
    pub origin: [f64; 3],
    /// 1: white is occupied.
    #[serde(default)]
    pub negate: u8,
    /// Occupied above this probability.
    #[serde(default = "occupied_default")]
    pub occupied_thresh: f64,
    /// Free below this probability.
    #[serde(default = "free_default")]
    pub free_thresh: f64,
    /// `trinary` (default), `scale` or `raw`.
    #[serde(default = "mode_default")]
    pub mode: String,
}

fn occupied_default() -> f64 {
    0.65
}
fn free_default() -> f64 {
    0.196
}
fn mode_default() -> String {
    "trinary".into()
}

/// A decoded map: which cells are free.
#[derive(Clone, Debug, PartialEq)]
pub struct Occupancy {
    /// Columns.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Row-major, row 0 the bottom (the image's last row): `true` where free.
    pub free: Vec<bool>,
    /// Cell size, m.
    pub resolution_m: f64,
    /// World pose of the bottom-left corner.
    pub origin: [f64; 3],
}

impl Occupancy {
    fn is_free(&self, col: isize, row: isize) -> bool {
        col >= 0
            && row >= 0
            && (col as usize) < self.width
            && (row as usize) < self.height
            && self.free[row as usize * self.width + col as usize]
    }

    fn world(&self, col: f64, row: f64) -> Vec2 {
        let (x, y) = (col * self.resolution_m, row * self.resolution_m);
        let (s, c) = self.origin[2].sin_cos();
        Vec2::new(
            self.origin[0] + c * x - s * y,
            self.origin[1] + s * x + c * y,
        )
    }

    /// The walls between free and solid cells, merged along rows and columns.
    pub fn walls(&self) -> Vec<Shape> {
        let mut out = Vec::new();
        let (w, h) = (self.width as isize, self.height as isize);
        // Horizontal edges: the line y = row, between rows row - 1 and row.
        for row in 0..=h {
            let mut run: Option<isize> = None;
            for col in 0..=w {
                let edge = col < w && self.is_free(col, row - 1) != self.is_free(col, row);
                match (edge, run) {
                    (true, None) => run = Some(col),
                    (false, Some(start)) => {
                        out.push(Shape::Segment {
                            a: self.world(start as f64, row as f64),
                            b: self.world(col as f64, row as f64),
                        });
                        run = None;
                    }
                    _ => {}
                }
            }
        }
        // Vertical edges: the line x = col.
        for col in 0..=w {
            let mut run: Option<isize> = None;
            for row in 0..=h {
                let edge = row < h && self.is_free(col - 1, row) != self.is_free(col, row);
                match (edge, run) {
                    (true, None) => run = Some(row),
                    (false, Some(start)) => {
                        out.push(Shape::Segment {
                            a: self.world(col as f64, start as f64),
                            b: self.world(col as f64, row as f64),
                        });
                        run = None;
                    }
                    _ => {}
                }
            }
        }
        out
    }
}

/// Loads the map whose YAML is at `path`. The YAML is read through `veer_input` (at most
/// [`veer_input::limit::MAP_HEADER_BYTES`]), the image likewise (at most
/// [`veer_input::limit::MAP_IMAGE_BYTES`]).
///
/// # Errors
/// The YAML key or `image` that is wrong, with the file; never the file's contents (a
/// `world.map` naming a file that is no map says where and what was expected, not what the
/// file holds).
pub fn load(path: &Path) -> Result<Occupancy, String> {
    let label = path.display().to_string();
    let text = veer_input::read_text(path, veer_input::limit::MAP_HEADER_BYTES)
        .map_err(|e| e.to_string())?;
    let meta: MapMeta = serde_yaml_ng::from_str(&text)
        .map_err(|e| format!("{label}: {}", veer_input::scrub(&e.to_string())))?;
    let bad = |key: &str, msg: String| format!("{label}: {key}: {msg}");
    if !(meta.resolution.is_finite() && (1e-3..=10.0).contains(&meta.resolution)) {
        return Err(bad(
            "resolution",
            format!("must be in [0.001, 10] m (got {})", meta.resolution),
        ));
    }
    if !meta
        .origin
        .iter()
        .all(|v| v.is_finite() && v.abs() <= 2.0e4)
    {
        return Err(bad(
            "origin",
            "must be three finite numbers within 20 km".into(),
        ));
    }
    if meta.negate > 1 {
        return Err(bad(
            "negate",
            format!("must be 0 or 1 (got {})", meta.negate),
        ));
    }
    for (key, v) in [
        ("occupied_thresh", meta.occupied_thresh),
        ("free_thresh", meta.free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(bad(key, format!("must be in [0, 1] (got {v})")));
        }
    }
    if meta.free_thresh > meta.occupied_thresh {
        return Err(bad("free_thresh", "must not exceed occupied_thresh".into()));
    }
    if !matches!(meta.mode.as_str(), "trinary" | "scale" | "raw") {
        return Err(bad(
            "mode",
            format!(
                "`{}` is not trinary, scale or raw",
                veer_input::excerpt(&meta.mode)
            ),
        ));
    }
    let image: PathBuf = path.parent().unwrap_or(Path::new(".")).join(&meta.image);
    let (width, height, pixels) = read_image(&image)
        .map_err(|e| format!("{label}: image `{}`: {e}", veer_input::excerpt(&meta.image)))?;
    let mut free = vec![false; width * height];
    for (i, v) in pixels.iter().enumerate() {
        let (r, c) = (i / width, i % width);
        let v = *v as f64 / 255.0;
        let p = if meta.negate == 1 { v } else { 1.0 - v };
        // Row 0 of the image is the top: it becomes the last row of the grid.
        free[(height - 1 - r) * width + c] = p < meta.free_thresh;
    }
    Ok(Occupancy {
        width,
        height,
        free,
        resolution_m: meta.resolution,
        origin: meta.origin,
    })
}

/// Reads a PGM (`P5`, `P2`) or PNG image as 8-bit grey levels, row 0 the top.
fn read_image(path: &Path) -> Result<(usize, usize, Vec<u8>), String> {
    let bytes = veer_input::read_bytes(path, veer_input::limit::MAP_IMAGE_BYTES)
        .map_err(|e| e.to_string())?;
    if bytes.starts_with(b"\x89PNG") {
        return read_png(&bytes);
    }
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        return read_pgm(&bytes);
    }
    Err("neither a PGM (P5, P2) nor a PNG image".into())
}

fn read_pgm(bytes: &[u8]) -> Result<(usize, usize, Vec<u8>), String> {
    // Header: magic, width, height, maxval, whitespace-separated, `#` comments.
    let mut fields = Vec::new();
    let mut i = 2;
    while fields.len() < 3 {
        while i < bytes.len() && (bytes[i].is_ascii_whitespace() || bytes[i] == b'#') {
            if bytes[i] == b'#' {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            } else {
                i += 1;
            }
        }
        let start = i;
        while i < bytes.len() && bytes[i].is_ascii_digit() {
            i += 1;
        }
        let n: usize = std::str::from_utf8(&bytes[start..i])
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or("a PGM header needs width, height and maximum value")?;
        fields.push(n);
    }
    let (w, h, maxval) = (fields[0], fields[1], fields[2]);
    if w == 0 || h == 0 || w.saturating_mul(h) > MAX_CELLS {
        return Err(format!("{w} x {h} pixels: must be 1 to {MAX_CELLS} cells"));
    }
    if maxval == 0 || maxval > 255 {
        return Err(format!(
            "maximum value {maxval}: only 8-bit PGM (1 to 255) is read"
        ));
    }
    let scale = |v: usize| ((v * 255 + maxval / 2) / maxval).min(255) as u8;
    let pixels = if bytes.starts_with(b"P5") {
        let data = &bytes[(i + 1).min(bytes.len())..];
        if data.len() < w * h {
            return Err(format!(
                "{} bytes of pixels, {w} x {h} needs {}",
                data.len(),
                w * h
            ));
        }
        data[..w * h].iter().map(|v| scale(*v as usize)).collect()
    } else {
        let text = std::str::from_utf8(&bytes[i..]).map_err(|_| "P2 pixels are not text")?;
        let px: Result<Vec<u8>, String> = text
            .split_ascii_whitespace()
            .take(w * h)
            .enumerate()
            .map(|(k, t)| {
                t.parse::<usize>()
                    .ok()
                    .filter(|v| *v <= maxval)
                    .map(scale)
                    .ok_or_else(|| {
                        format!(
                            "pixel {} (row {}, column {}) is not a number in 0..={maxval}",
                            k + 1,
                            k / w,
                            k % w
                        )
                    })
            })
            .collect();
        let px = px?;
        if px.len() < w * h {
            return Err(format!("{} pixels, {w} x {h} needs {}", px.len(), w * h));
        }
        px
    };
    Ok((w, h, pixels))
}

/// What the PNG decoder may allocate beside the image veer keeps (its row buffers, text
/// and colour-profile chunks): 16 MiB.
const PNG_DECODER_BYTES: usize = 16 << 20;

fn read_png(bytes: &[u8]) -> Result<(usize, usize, Vec<u8>), String> {
    let mut decoder = png::Decoder::new_with_limits(
        bytes,
        png::Limits {
            bytes: PNG_DECODER_BYTES,
        },
    );
    decoder.set_transformations(png::Transformations::normalize_to_color8());
    let mut reader = decoder.read_info().map_err(|e| {
        format!(
            "not a PNG veer reads ({})",
            veer_input::scrub(&e.to_string())
        )
    })?;
    let (w, h) = {
        let info = reader.info();
        (info.width as usize, info.height as usize)
    };
    if w == 0 || h == 0 || w.saturating_mul(h) > MAX_CELLS {
        return Err(format!("{w} x {h} pixels: must be 1 to {MAX_CELLS} cells"));
    }
    // The header's size is checked before the image is allocated: at most `MAX_CELLS`
    // pixels of four 8-bit channels.
    let mut buf = vec![0; reader.output_buffer_size()];
    let frame = reader.next_frame(&mut buf).map_err(|e| {
        format!(
            "not a PNG veer reads ({})",
            veer_input::scrub(&e.to_string())
        )
    })?;
    let channels = frame.color_type.samples();
    // Colour images: the mean of the colour channels (alpha ignored), as map_server does.
    let colour = match frame.color_type {
        png::ColorType::Rgb | png::ColorType::Rgba => 3,
        _ => 1,
    };
    let mut pixels = Vec::with_capacity(w * h);
    for row in buf[..frame.buffer_size()].chunks(frame.line_size) {
        for px in row.chunks(channels).take(w) {
            let sum: usize = px[..colour].iter().map(|v| *v as usize).sum();
            pixels.push((sum / colour) as u8);
        }
    }
    Ok((w, h, pixels))
}

/// Writes `free` (row 0 the bottom) as a binary PGM, free cells white (254, as map_saver
/// writes them) and solid ones black (0).
pub fn write_pgm(width: usize, height: usize, free: &[bool]) -> Vec<u8> {
    let mut out = format!("P5\n# veer\n{width} {height}\n255\n").into_bytes();
    for r in (0..height).rev() {
        for c in 0..width {
            out.push(if free[r * width + c] { 254 } else { 0 });
        }
    }
    out
}

/// A small building floor veer draws itself: a corridor along the bottom with a door into
/// each of three rooms above it and a cross corridor to the right, at `resolution_m` per cell
/// (the shipped `scenarios/maps/building.pgm` is this at 0.025 m). Returns
/// `(width, height, free)`.
pub fn building_floor(resolution_m: f64) -> (usize, usize, Vec<bool>) {
    let cells = |m: f64| (m / resolution_m).round() as usize;
    let (w, h) = (cells(12.0), cells(6.0));
    let mut free = vec![false; w * h];
    let mut open = |x0: f64, y0: f64, x1: f64, y1: f64| {
        for r in cells(y0)..cells(y1).min(h) {
            for c in cells(x0)..cells(x1).min(w) {
                free[r * w + c] = true;
            }
        }
    };
    // The main corridor, 0.7 m wide, from x = 0.5 to 11.5 m.
    open(0.5, 0.5, 11.5, 1.2);
    // Three rooms above it, 2.6 m x 3 m, behind 0.1 m walls, each with a 0.8 m door.
    for k in 0..3 {
        let x0 = 0.6 + 2.8 * k as f64;
        open(x0, 1.4, x0 + 2.6, 4.4);
        open(x0 + 0.9, 1.2, x0 + 1.7, 1.4); // the door
    }
    // A cross corridor at the right end, 0.9 m wide, up to y = 5.5 m.
    open(9.8, 1.2, 10.7, 5.5);
    (w, h, free)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(rows: &[&str]) -> Occupancy {
        // Strings top row first, '.' free, '#' solid.
        let height = rows.len();
        let width = rows[0].len();
        let mut free = vec![false; width * height];
        for (r, line) in rows.iter().enumerate() {
            for (c, ch) in line.chars().enumerate() {
                free[(height - 1 - r) * width + c] = ch == '.';
            }
        }
        Occupancy {
            width,
            height,
            free,
            resolution_m: 0.1,
            origin: [1.0, 2.0, 0.0],
        }
    }

    #[test]
    fn walls_are_the_merged_edges_between_free_and_solid_cells() {
        let g = grid(&["#####", "#...#", "#####"]);
        let walls = g.walls();
        // A 3-cell free run: a wall above, below, left and right.
        assert_eq!(walls.len(), 4, "{walls:?}");
        let has = |ax: f64, ay: f64, bx: f64, by: f64| {
            walls.iter().any(|w| match w {
                Shape::Segment { a, b } => {
                    (a.x - ax).abs() < 1e-12
                        && (a.y - ay).abs() < 1e-12
                        && (b.x - bx).abs() < 1e-12
                        && (b.y - by).abs() < 1e-12
                }
                _ => false,
            })
        };
        // Bottom edge of the free run: y = 2.0 + 1 * 0.1, x from 1.1 to 1.4.
        assert!(has(1.1, 2.1, 1.4, 2.1));
        assert!(has(1.1, 2.2, 1.4, 2.2));
        assert!(has(1.1, 2.1, 1.1, 2.2));
        assert!(has(1.4, 2.1, 1.4, 2.2));
    }

    #[test]
    fn pgm_round_trips_and_bad_headers_are_refused() {
        let (w, h, free) = (
            4,
            3,
            vec![
                true, false, true, false, true, true, false, false, true, true, true, true,
            ],
        );
        let bytes = write_pgm(w, h, &free);
        let (w2, h2, px) = read_pgm(&bytes).unwrap();
        assert_eq!((w2, h2), (w, h));
        // Row 0 of the image is the top: the grid's last row.
        assert_eq!(px[0], 254);
        assert_eq!(px[4 * 2], if free[0] { 254 } else { 0 });
        assert!(read_pgm(b"P5\n4 3\n65535\n").unwrap_err().contains("8-bit"));
        assert!(
            read_pgm(b"P5\n4 3\n255\n\x00")
                .unwrap_err()
                .contains("needs 12")
        );
        assert!(
            read_pgm(b"P2\n2 1\n255\n0 300\n")
                .unwrap_err()
                .contains("pixel 2 (row 0, column 1) is not a number in 0..=255")
        );
        assert!(read_pgm(b"P5\n0 3\n255\n").is_err());
    }

    const SECRET: &str = "-----BEGIN OPENSSH PRIVATE KEY-----\n\
        b3BlbnNzaC1rZXktdjEAAAAABG5vbmUAAAAEbm9uZQAAAAAAAAABAAAAMwAAAAtzc2gtZW\n\
        -----END OPENSSH PRIVATE KEY-----\n\
        AWS_SECRET=wJalrXUtnFEMIK7MDENGbPxRfiCYEXAMPLEKEY\n";

    fn assert_quiet(e: &str) {
        for piece in [
            "BEGIN",
            "OPENSSH",
            "b3Blbn",
            "AWS_SECRET",
            "wJalr",
            "EXAMPLEKEY",
        ] {
            assert!(!e.contains(piece), "shows `{piece}`: {e}");
        }
    }

    #[test]
    fn a_map_or_image_that_is_a_secret_is_named_not_shown() {
        let dir = std::env::temp_dir().join(format!("veer-map-secret-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let key = dir.join("id_ed25519");
        std::fs::write(&key, SECRET).unwrap();
        let e = load(&key).unwrap_err();
        assert!(e.starts_with(&key.display().to_string()), "{e}");
        assert_quiet(&e);
        // The same through a scenario's `world.map`.
        let scenario = format!("[world]\nmap = \"{}\"\n", key.display());
        let e = crate::scenario::Scenario::parse(&scenario, "s.toml", "s")
            .unwrap_err()
            .to_string();
        assert!(e.contains("world.map") && e.contains("id_ed25519"), "{e}");
        assert_quiet(&e);
        // As the image, and as the pixels of a text PGM.
        std::fs::write(dir.join("key.pgm"), format!("P2\n4 4\n255\n{SECRET}")).unwrap();
        for image in [key.display().to_string(), "key.pgm".into()] {
            let yaml = dir.join("m.yaml");
            std::fs::write(
                &yaml,
                format!("image: {image}\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n"),
            )
            .unwrap();
            let e = load(&yaml).unwrap_err();
            assert!(
                e.starts_with(&yaml.display().to_string()) && e.contains("image"),
                "{e}"
            );
            assert_quiet(&e);
        }
        // A key whose value is the secret, as YAML: the key is named, the value is not.
        let yaml = dir.join("v.yaml");
        std::fs::write(
            &yaml,
            "image: m.pgm\nresolution: wJalrXUtnFEMIK7MDENGbPxRfiCYEXAMPLEKEY\norigin: [0, 0, 0]\n",
        )
        .unwrap();
        let e = load(&yaml).unwrap_err();
        assert!(e.contains("resolution") && e.contains("line 2"), "{e}");
        assert_quiet(&e);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The CRC-32 of PNG chunks (ISO 3309), bit by bit: enough for a test's few bytes.
    fn crc32(bytes: &[u8]) -> u32 {
        let mut c = 0xffff_ffff_u32;
        for &b in bytes {
            c ^= u32::from(b);
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    0xedb8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }

    /// A PNG signature, an IHDR chunk for an 8-bit grey image of `w` x `h` and an empty
    /// IDAT chunk: a header and no pixels.
    fn png_header(w: u32, h: u32) -> Vec<u8> {
        let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
        let mut chunk = |kind: &[u8], data: &[u8]| {
            let mut body = kind.to_vec();
            body.extend(data);
            out.extend((data.len() as u32).to_be_bytes());
            out.extend(&body);
            out.extend(crc32(&body).to_be_bytes());
        };
        let mut ihdr = w.to_be_bytes().to_vec();
        ihdr.extend(h.to_be_bytes());
        ihdr.extend([8, 0, 0, 0, 0]);
        chunk(b"IHDR", &ihdr);
        chunk(b"IDAT", &[]);
        out
    }

    #[test]
    fn an_absurd_png_header_is_refused_before_the_image_is_allocated() {
        // 100 000 x 100 000 pixels would be 10 GB: refused from the header.
        let e = read_png(&png_header(100_000, 100_000)).unwrap_err();
        assert!(e.contains("100000 x 100000 pixels: must be 1"), "{e}");
        let e = read_png(&png_header(4001, 4000)).unwrap_err();
        assert!(e.contains("must be 1 to 16000000 cells"), "{e}");
        // A header within the limit but no pixels: the decoder's own error, no panic.
        assert!(read_png(&png_header(10, 10)).is_err());
    }

    #[test]
    fn map_yaml_is_checked_key_by_key() {
        let dir = std::env::temp_dir().join(format!("veer-map-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("m.pgm"),
            write_pgm(
                3,
                3,
                &[false, true, false, true, true, true, false, true, false],
            ),
        )
        .unwrap();
        let yaml = |extra: &str| {
            let p = dir.join("m.yaml");
            std::fs::write(
                &p,
                format!("image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n{extra}"),
            )
            .unwrap();
            load(&p)
        };
        let m =
            yaml("negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n").unwrap();
        assert_eq!((m.width, m.height), (3, 3));
        assert_eq!(m.free.iter().filter(|f| **f).count(), 5);
        for (extra, want) in [
            ("negate: 2\n", "negate: must be 0 or 1"),
            ("mode: fuzzy\n", "mode: `fuzzy`"),
            ("free_thresh: 0.9\n", "free_thresh: must not exceed"),
            ("colour: red\n", "unknown field `colour`"),
        ] {
            let e = yaml(extra).unwrap_err();
            assert!(e.contains(want), "{extra}: {e}");
        }
        std::fs::write(
            dir.join("m.yaml"),
            "image: none.pgm\nresolution: 0.05\norigin: [0, 0, 0]\n",
        )
        .unwrap();
        assert!(
            load(&dir.join("m.yaml"))
                .unwrap_err()
                .contains("image `none.pgm`")
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
