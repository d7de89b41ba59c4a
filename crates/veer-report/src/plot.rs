//! Charts as SVG text and PNG bytes, drawn with plotters and the bundled DejaVu Sans.
//!
//! A [`Figure`] is one panel of series; several panels stack vertically in one image. A
//! [`Heatmap`] is a grid of values with an optional boundary line. Nothing here touches the
//! file system: callers write the returned bytes (atomically, see [`crate::output`]).

use plotters::coord::Shift;
use plotters::prelude::*;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The bundled font is valid; if registration ever failed, text would be missing
        // from PNGs but the SVGs would still name the font family.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A colour from veer's palette by index (colour-blind friendly, Okabe-Ito).
pub fn palette(index: usize) -> RGBColor {
    const P: [RGBColor; 8] = [
        RGBColor(0, 114, 178),
        RGBColor(213, 94, 0),
        RGBColor(0, 158, 115),
        RGBColor(204, 121, 167),
        RGBColor(230, 159, 0),
        RGBColor(86, 180, 233),
        RGBColor(120, 120, 120),
        RGBColor(240, 228, 66),
    ];
    P[index % P.len()]
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// A line in palette colour `n`.
    Line(usize),
    /// A thin, pale line in palette colour `n` (for many overlaid runs).
    Faint(usize),
    /// Markers in palette colour `n`.
    Points(usize),
    /// A thick black polyline: walls and obstacles.
    Wall,
    /// Vertical bars from zero, palette colour `colour`, centred at `x + offset`, `width`
    /// wide in x units.
    Bar {
        /// Palette index.
        colour: usize,
        /// Shift of the bar centre from its x value.
        offset: f64,
        /// Bar width in x units.
        width: f64,
    },
}

/// One named set of points.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// Legend text; empty for no legend entry.
    pub label: String,
    /// `(x, y)` points, in drawing order. A non-finite point breaks a line.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub style: Style,
}

impl Series {
    /// A series.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>, style: Style) -> Series {
        Series {
            label: label.into(),
            points,
            style,
        }
    }
}

/// One panel: axes, labels and series.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Figure {
    /// Panel title.
    pub title: String,
    /// X axis label, with unit.
    pub x_label: String,
    /// Y axis label, with unit.
    pub y_label: String,
    /// The series, drawn in order.
    pub series: Vec<Series>,
    /// Fixed x range; from the data if `None`.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; from the data if `None`.
    pub y_range: Option<(f64, f64)>,
    /// Same scale on both axes (maps).
    pub equal_aspect: bool,
    /// Names for the x values 1, 2, .. (a categorical axis); empty for numbers.
    pub x_names: Vec<String>,
    /// The y axis is a share (a fraction): it ends at most [`SHARE_TOP`], so no tick lies
    /// beyond 1, and a legend that would need room above the data goes to the right of
    /// the plot instead.
    pub share_y: bool,
}

/// The highest value a share axis ([`Figure::share_y`]) is drawn to: 1 and a little head
/// room so that a bar or line at 1 is not drawn on the frame.
pub const SHARE_TOP: f64 = 1.02;

impl Figure {
    /// An empty panel with a title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Figure {
        Figure {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            ..Figure::default()
        }
    }

    /// Marks the y axis as a share from 0 to 1 ([`Figure::share_y`]) and draws it over
    /// that whole range.
    pub fn share_axis(mut self) -> Figure {
        self.share_y = true;
        self.y_range = Some((0.0, SHARE_TOP));
        self
    }

    /// Adds a series.
    pub fn with(mut self, series: Series) -> Figure {
        self.series.push(series);
        self
    }

    /// The x and y ranges the panel is drawn over before the legend's room is added: the
    /// fixed ones, or the data's with a 4 % margin.
    pub fn data_range(&self) -> ((f64, f64), (f64, f64)) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &self.series {
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    let (xa, xb) = match s.style {
                        Style::Bar { offset, width, .. } => {
                            (x + offset - width / 2.0, x + offset + width / 2.0)
                        }
                        _ => (x, x),
                    };
                    x0 = x0.min(xa);
                    x1 = x1.max(xb);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                    if matches!(s.style, Style::Bar { .. }) {
                        y0 = y0.min(0.0);
                    }
                }
            }
        }
        let pad = |a: f64, b: f64| {
            if !a.is_finite() {
                (0.0, 1.0)
            } else if (b - a).abs() < 1e-12 {
                (a - 0.5, b + 0.5)
            } else {
                let m = 0.04 * (b - a);
                (a - m, b + m)
            }
        };
        (
            self.x_range.unwrap_or_else(|| pad(x0, x1)),
            self.y_range.unwrap_or_else(|| pad(y0, y1)),
        )
    }
}

type DrawResult<T> = Result<T, String>;

/// Height of the legend box for `n` entries, px (13 px text).
fn legend_px(n: usize) -> f64 {
    20.0 * n as f64 + 16.0
}

/// A tick label for `v` on an axis spanning `span`: as many decimals as ticks about a
/// twentieth of the span apart need, and never "-0".
fn tick(v: f64, span: f64) -> String {
    let step = (span / 20.0).abs();
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10()).ceil().clamp(0.0, 4.0) as usize
    } else {
        1
    };
    let text = format!("{v:.decimals$}");
    if text.starts_with('-') && text[1..].chars().all(|c| c == '0' || c == '.') {
        text[1..].to_string()
    } else {
        text
    }
}

/// Width of a legend drawn beside the plot for these labels, px: the longest label at
/// about 7.5 px a character (13 px text) and the swatch, at most 45 % of the panel.
fn side_legend_px(labels: &[&str], panel_w: u32) -> u32 {
    let chars = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    let want = 7.5 * chars as f64 + 48.0;
    want.min(0.45 * panel_w as f64) as u32
}

/// The y range a panel of `size` pixels is drawn over and whether its legend goes beside
/// the plot: the data's range ([`Figure::data_range`]) with room above the data for the
/// legend, except on a share axis whose room would pass [`SHARE_TOP`].
pub fn drawn_y_range(fig: &Figure, size: (u32, u32)) -> ((f64, f64), bool) {
    let (_, (y0, mut y1)) = fig.data_range();
    // Room for the legend above all the data, so that it covers none: the top `legend`
    // pixels of the plot area hold no data (with equal scales the centring in the panel
    // only adds room, as long as the legend is under half the plot's height).
    let labels = fig.series.iter().filter(|s| !s.label.is_empty()).count();
    let plot_h = (size.1 as f64 - 90.0).max(20.0);
    let legend = legend_px(labels).min(0.45 * plot_h);
    let mut beside = false;
    if labels > 0 && y1 > y0 {
        let room = (y1 - y0) * legend / (plot_h - legend);
        if fig.share_y && y1 + room > SHARE_TOP {
            beside = true;
        } else {
            y1 += room;
        }
    }
    if fig.share_y {
        y1 = y1.min(SHARE_TOP);
    }
    ((y0, y1.max(y0 + 1e-9)), beside)
}

/// Draws the legend of `fig` in `strip` (beside the plot), from the top down.
fn draw_side_legend<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> DrawResult<()> {
    let font = ("sans-serif", 13).into_font().color(&BLACK);
    let mut y = 50;
    for s in fig.series.iter().filter(|s| !s.label.is_empty()) {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        match s.style {
            Style::Line(c) => strip
                .draw(&PathElement::new(
                    vec![(6, y), (24, y)],
                    palette(c).stroke_width(2),
                ))
                .map_err(e)?,
            Style::Faint(c) => strip
                .draw(&PathElement::new(
                    vec![(6, y), (24, y)],
                    palette(c).mix(0.35).stroke_width(1),
                ))
                .map_err(e)?,
            Style::Wall => strip
                .draw(&PathElement::new(
                    vec![(6, y), (24, y)],
                    BLACK.stroke_width(3),
                ))
                .map_err(e)?,
            Style::Points(c) => strip
                .draw(&Circle::new((15, y), 4, palette(c).filled()))
                .map_err(e)?,
            Style::Bar { colour, .. } => strip
                .draw(&Rectangle::new(
                    [(6, y - 5), (24, y + 5)],
                    palette(colour).filled(),
                ))
                .map_err(e)?,
        }
        strip
            .draw(&Text::new(s.label.clone(), (30, y - 7), font.clone()))
            .map_err(e)?;
        y += 20;
    }
    Ok(())
}

type Chart<'a, DB> = ChartContext<
    'a,
    DB,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

/// A panel's layout in `area`: the part the chart is drawn in, the strip beside it for
/// the legend (if the legend goes there) and the x and y ranges.
#[allow(clippy::type_complexity)]
fn layout<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    fig: &Figure,
) -> (
    DrawingArea<DB, Shift>,
    Option<DrawingArea<DB, Shift>>,
    ((f64, f64), (f64, f64)),
) {
    let ((mut x0, mut x1), _) = fig.data_range();
    let ((mut y0, mut y1), beside) = drawn_y_range(fig, area.dim_in_pixel());
    let (chart_area, strip) = if beside {
        let labels: Vec<&str> = fig
            .series
            .iter()
            .filter(|s| !s.label.is_empty())
            .map(|s| s.label.as_str())
            .collect();
        let (w, _) = area.dim_in_pixel();
        let (a, b) = area.split_horizontally(w - side_legend_px(&labels, w));
        (a, Some(b))
    } else {
        (area.clone(), None)
    };
    let (w, h) = chart_area.dim_in_pixel();
    if fig.equal_aspect {
        // plot area is roughly the panel less the label margins
        let (pw, ph) = ((w as f64 - 90.0).max(10.0), (h as f64 - 80.0).max(10.0));
        let scale = ((x1 - x0) / pw).max((y1 - y0) / ph);
        let (cx, cy) = ((x0 + x1) / 2.0, (y0 + y1) / 2.0);
        x0 = cx - scale * pw / 2.0;
        x1 = cx + scale * pw / 2.0;
        y0 = cy - scale * ph / 2.0;
        y1 = cy + scale * ph / 2.0;
    }
    (chart_area, strip, ((x0, x1), (y0, y1)))
}

fn build_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    fig: &Figure,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
) -> DrawResult<Chart<'a, DB>> {
    ChartBuilder::on(area)
        .caption(&fig.title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())
}

/// Where the point `p` (in the panel's units) is drawn in the image of `fig` alone at
/// `size` pixels ([`svg`] or [`png`] of `&[fig]`): pixels from the top left corner.
///
/// # Errors
/// A drawing error from plotters, as text.
pub fn pixel_of(fig: &Figure, size: (u32, u32), p: (f64, f64)) -> DrawResult<(i32, i32)> {
    register_font();
    let mut sink = String::new();
    let root = SVGBackend::with_string(&mut sink, size).into_drawing_area();
    let (area, _, ranges) = layout(&root, fig);
    let chart = build_chart(&area, fig, ranges)?;
    Ok(chart.backend_coord(&p))
}

fn draw_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, fig: &Figure) -> DrawResult<()> {
    let (area, strip, ranges) = layout(area, fig);
    let beside = strip.is_some();
    if let Some(strip) = &strip {
        draw_side_legend(strip, fig)?;
    }
    let ((x0, x1), (y0, y1)) = ranges;
    let mut chart = build_chart(&area, fig, ranges)?;
    let (x_span, y_span) = (x1 - x0, y1 - y0);
    let x_tick = |v: &f64| {
        if fig.x_names.is_empty() {
            return tick(*v, x_span);
        }
        let k = v.round();
        match fig.x_names.get((k as usize).wrapping_sub(1)) {
            Some(name) if (v - k).abs() < 1e-6 && k >= 1.0 => name.clone(),
            _ => String::new(),
        }
    };
    // On a share axis no tick beyond 1 is named (the head room carries none).
    let y_tick = |v: &f64| {
        if fig.share_y && *v > 1.0 + 1e-9 {
            String::new()
        } else {
            tick(*v, y_span)
        }
    };
    let mut mesh = chart.configure_mesh();
    mesh.x_desc(&fig.x_label)
        .y_desc(&fig.y_label)
        .label_style(("sans-serif", 13))
        .light_line_style(RGBColor(235, 235, 235))
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick);
    if !fig.x_names.is_empty() {
        // One tick per category: the range is cut into unit steps.
        mesh.x_labels(((x1 - x0).round() as usize).max(2) + 1);
    }
    mesh.draw().map_err(|e| e.to_string())?;
    let mut any_label = false;
    for s in &fig.series {
        let pieces = s.points.split(|(x, y)| !x.is_finite() || !y.is_finite());
        let labelled = !s.label.is_empty();
        any_label |= labelled;
        match s.style {
            Style::Line(_) | Style::Faint(_) | Style::Wall => {
                let style = match s.style {
                    Style::Line(c) => palette(c).stroke_width(2),
                    Style::Faint(c) => palette(c).mix(0.35).stroke_width(1),
                    _ => BLACK.stroke_width(3),
                };
                let mut first = true;
                for piece in pieces {
                    let ann = chart
                        .draw_series(LineSeries::new(piece.iter().copied(), style))
                        .map_err(|e| e.to_string())?;
                    if labelled && first {
                        ann.label(&s.label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 18, y)], style)
                        });
                    }
                    first = false;
                }
            }
            Style::Points(c) => {
                let colour = palette(c);
                let ann = chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|p| p.0.is_finite() && p.1.is_finite())
                            .map(|&p| Circle::new(p, 4, colour.filled())),
                    )
                    .map_err(|e| e.to_string())?;
                if labelled {
                    ann.label(&s.label)
                        .legend(move |(x, y)| Circle::new((x + 9, y), 4, colour.filled()));
                }
            }
            Style::Bar {
                colour,
                offset,
                width,
            } => {
                let col = palette(colour);
                let ann = chart
                    .draw_series(
                        s.points
                            .iter()
                            .filter(|p| p.0.is_finite() && p.1.is_finite())
                            .map(|&(x, y)| {
                                Rectangle::new(
                                    [
                                        (x + offset - width / 2.0, 0.0),
                                        (x + offset + width / 2.0, y),
                                    ],
                                    col.filled(),
                                )
                            }),
                    )
                    .map_err(|e| e.to_string())?;
                if labelled {
                    ann.label(&s.label).legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 18, y + 5)], col.filled())
                    });
                }
            }
        }
    }
    if any_label && !beside {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 13))
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn draw_panels<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    panels: &[Figure],
) -> DrawResult<()> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, fig) in areas.iter().zip(panels) {
        draw_panel(area, fig)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Renders panels stacked vertically as an SVG document of `size` pixels.
///
/// # Errors
/// A drawing error from plotters, as text.
pub fn svg(panels: &[Figure], size: (u32, u32)) -> DrawResult<String> {
    register_font();
    let mut out = String::new();
    draw_panels(
        SVGBackend::with_string(&mut out, size).into_drawing_area(),
        panels,
    )?;
    Ok(out)
}

/// Renders panels stacked vertically as PNG bytes of `size` pixels.
///
/// # Errors
/// A drawing or encoding error, as text.
pub fn png(panels: &[Figure], size: (u32, u32)) -> DrawResult<Vec<u8>> {
    register_font();
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw_panels(
        BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
        panels,
    )?;
    encode_png(rgb, size)
}

fn encode_png(rgb: Vec<u8>, size: (u32, u32)) -> DrawResult<Vec<u8>> {
    let img = image::RgbImage::from_raw(size.0, size.1, rgb).ok_or("bad image buffer")?;
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageOutputFormat::Png)
        .map_err(|e| e.to_string())?;
    Ok(bytes.into_inner())
}

/// A grid of values over two axes, coloured, with an optional boundary line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Heatmap {
    /// Title.
    pub title: String,
    /// X axis label with unit.
    pub x_label: String,
    /// Y axis label with unit.
    pub y_label: String,
    /// Cell centres along x, increasing.
    pub xs: Vec<f64>,
    /// Cell centres along y, increasing.
    pub ys: Vec<f64>,
    /// `values[j][i]` at `(xs[i], ys[j])`.
    pub values: Vec<Vec<f64>>,
    /// The colour scale is symmetric about zero and clipped at this magnitude.
    pub clip: f64,
    /// A line drawn over the map (for example a stability boundary), may be empty.
    pub boundary: Vec<(f64, f64)>,
    /// Legend text for the boundary.
    pub boundary_label: String,
    /// What the colours stand for, with unit (the colour bar's label).
    pub value_label: String,
}

/// Diverging colour: blue for negative, white at zero, red for positive.
fn diverging(v: f64, clip: f64) -> RGBColor {
    let t = (v / clip).clamp(-1.0, 1.0);
    let mix = |a: u8, b: u8, s: f64| (a as f64 + (b as f64 - a as f64) * s) as u8;
    if t < 0.0 {
        let s = -t;
        RGBColor(mix(255, 33, s), mix(255, 102, s), mix(255, 172, s))
    } else {
        RGBColor(mix(255, 178, t), mix(255, 24, t), mix(255, 43, t))
    }
}

fn draw_heatmap<DB: DrawingBackend>(root: DrawingArea<DB, Shift>, h: &Heatmap) -> DrawResult<()> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let edges = |c: &[f64]| -> Vec<f64> {
        let n = c.len();
        if n == 1 {
            return vec![c[0] - 0.5, c[0] + 0.5];
        }
        let mut e = Vec::with_capacity(n + 1);
        e.push(c[0] - (c[1] - c[0]) / 2.0);
        for i in 0..n - 1 {
            e.push((c[i] + c[i + 1]) / 2.0);
        }
        e.push(c[n - 1] + (c[n - 1] - c[n - 2]) / 2.0);
        e
    };
    if h.xs.is_empty() || h.ys.is_empty() {
        return Err("empty heat map".into());
    }
    let (xe, ye) = (edges(&h.xs), edges(&h.ys));
    let clip = if h.clip > 0.0 { h.clip } else { 1.0 };
    // The colour bar: a strip at the right from -clip to +clip (values beyond are drawn in
    // the end colours).
    let (w, _) = root.dim_in_pixel();
    let (root, bar) = root.split_horizontally(w.saturating_sub(120));
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(10)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..1.0, -clip..clip)
        .map_err(|e| e.to_string())?;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(&h.value_label)
        .y_labels(5)
        .y_label_formatter(&|v| tick(*v, 2.0 * clip))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 64;
    scale
        .draw_series((0..steps).map(|k| {
            let a = -clip + 2.0 * clip * k as f64 / steps as f64;
            let b = -clip + 2.0 * clip * (k + 1) as f64 / steps as f64;
            Rectangle::new(
                [(0.0, a), (1.0, b)],
                diverging(0.5 * (a + b), clip).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(&h.title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(|e| e.to_string())?;
    let x_desc = if h.boundary.is_empty() || h.boundary_label.is_empty() {
        h.x_label.clone()
    } else {
        format!("{}; black line: {}", h.x_label, h.boundary_label)
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(&x_desc)
        .y_desc(&h.y_label)
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(|e| e.to_string())?;
    chart
        .draw_series(h.values.iter().enumerate().flat_map(|(j, row)| {
            let (xe, ye) = (&xe, &ye);
            row.iter().enumerate().map(move |(i, &v)| {
                Rectangle::new(
                    [(xe[i], ye[j]), (xe[i + 1], ye[j + 1])],
                    diverging(v, clip).filled(),
                )
            })
        }))
        .map_err(|e| e.to_string())?;
    if !h.boundary.is_empty() {
        // Named under the axis rather than in a legend, which would cover cells.
        chart
            .draw_series(LineSeries::new(
                h.boundary.iter().copied(),
                BLACK.stroke_width(3),
            ))
            .map_err(|e| e.to_string())?;
    }
    root.present().map_err(|e| e.to_string())
}

/// Renders a heat map as SVG.
///
/// # Errors
/// A drawing error, or an empty grid.
pub fn heatmap_svg(h: &Heatmap, size: (u32, u32)) -> DrawResult<String> {
    register_font();
    let mut out = String::new();
    draw_heatmap(
        SVGBackend::with_string(&mut out, size).into_drawing_area(),
        h,
    )?;
    Ok(out)
}

/// Renders a heat map as PNG bytes.
///
/// # Errors
/// A drawing or encoding error, or an empty grid.
pub fn heatmap_png(h: &Heatmap, size: (u32, u32)) -> DrawResult<Vec<u8>> {
    register_font();
    let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
    draw_heatmap(
        BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area(),
        h,
    )?;
    encode_png(rgb, size)
}

#[cfg(test)]
mod tests {

    #[test]
    fn tick_labels_have_the_decimals_their_spacing_needs_and_no_minus_zero() {
        assert_eq!(tick(-0.0001, 1.0), "0.00");
        assert_eq!(tick(-1e-17, 10.0), "0.0");
        assert_eq!(tick(-0.25, 1.0), "-0.25");
        assert_eq!(tick(120.0, 400.0), "120");
        assert_eq!(tick(0.0035, 0.01), "0.0035");
    }

    use super::*;

    fn sample() -> Figure {
        Figure::new("title here", "x (m)", "y (m)")
            .with(Series::new(
                "curve",
                vec![(0.0, 0.0), (1.0, 1.0), (f64::NAN, 0.0), (2.0, 0.5)],
                Style::Line(0),
            ))
            .with(Series::new("", vec![(0.0, 1.0), (2.0, 1.0)], Style::Wall))
            .with(Series::new(
                "bars",
                vec![(1.0, 0.7)],
                Style::Bar {
                    colour: 1,
                    offset: 0.1,
                    width: 0.2,
                },
            ))
    }

    #[test]
    fn svg_contains_labels_and_lines() {
        let s = svg(&[sample(), sample()], (600, 600)).unwrap();
        assert!(s.starts_with("<svg"));
        assert!(s.contains("title here") && s.contains("x (m)") && s.contains("curve"));
        assert_eq!(s.matches("title here").count(), 2);
    }

    #[test]
    fn png_has_text_pixels() {
        let bytes = png(&[sample()], (400, 300)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
        // The title is drawn in black text above the plot area: some dark pixels in the top rows.
        let dark = (0..400)
            .flat_map(|x| (0..25).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0[0] < 100)
            .count();
        assert!(dark > 20, "no text drawn: {dark}");
    }

    /// The numbers among the SVG's text elements.
    fn numbers_in(svg: &str) -> Vec<f64> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = t.split_once('>')?.1.split_once("</text>")?.0;
                body.trim().parse::<f64>().ok()
            })
            .collect()
    }

    #[test]
    fn a_share_axis_ends_at_one_and_its_legend_goes_beside_the_data() {
        let bars = |label: &str, colour, offset| {
            Series::new(
                label,
                vec![(1.0, 1.0), (2.0, 0.5), (3.0, 1.0)],
                Style::Bar {
                    colour,
                    offset,
                    width: 0.35,
                },
            )
        };
        let mut f = Figure::new("shares", "fault", "share of runs")
            .share_axis()
            .with(bars("at the goal", 0, -0.2))
            .with(bars("stopped", 1, 0.2));
        f.x_names = vec!["one".into(), "two".into(), "three".into()];
        let ((lo, hi), beside) = drawn_y_range(&f, (900, 380));
        assert_eq!(lo, 0.0);
        assert!((1.0..=SHARE_TOP).contains(&hi), "{hi}");
        assert!(beside, "bars at 1 leave no room above them for the legend");
        let svg = svg(&[f.clone()], (900, 380)).unwrap();
        let ticks = numbers_in(&svg);
        assert!(ticks.contains(&1.0), "{ticks:?}");
        assert!(
            ticks.iter().all(|&v| v <= 1.0),
            "a tick beyond 1: {ticks:?}"
        );
        assert!(svg.contains("at the goal") && svg.contains("stopped"));
        assert!(png(&[f.clone()], (900, 380)).is_ok());
        // The same panel as a plain axis takes the legend's room above the data.
        f.share_y = false;
        let ((_, hi), beside) = drawn_y_range(&f, (900, 380));
        assert!(hi > 1.2 && !beside, "{hi}");
        // A share axis whose data leave room under 1 keeps the legend above them.
        let low = Figure {
            share_y: true,
            ..Figure::new("low", "x", "share")
        }
        .with(Series::new(
            "a",
            vec![(0.0, 0.0), (1.0, 0.1)],
            Style::Line(0),
        ));
        let ((_, hi), beside) = drawn_y_range(&low, (900, 380));
        assert!(!beside && hi < 1.0, "{hi}");
    }

    #[test]
    fn heatmap_renders_and_colours_by_sign() {
        let h = Heatmap {
            title: "map".into(),
            xs: vec![0.0, 1.0],
            ys: vec![0.0, 1.0, 2.0],
            values: vec![vec![-1.0, 1.0]; 3],
            clip: 1.0,
            boundary: vec![(0.5, 0.0), (0.5, 2.0)],
            boundary_label: "edge".into(),
            value_label: "growth (1/s)".into(),
            ..Heatmap::default()
        };
        let svg = heatmap_svg(&h, (400, 300)).unwrap();
        assert!(
            svg.contains("edge") && svg.contains("growth (1/s)"),
            "{svg}"
        );
        assert!(heatmap_png(&h, (300, 300)).is_ok());
        assert_eq!(diverging(-1.0, 1.0), RGBColor(33, 102, 172));
        assert_eq!(diverging(0.0, 1.0), RGBColor(255, 255, 255));
        assert!(heatmap_svg(&Heatmap::default(), (100, 100)).is_err());
    }
}
