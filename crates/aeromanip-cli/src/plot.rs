//! Comparison plot of runs as a hand-written SVG, in the manner of the paper's Fig. 4.
//!
//! Stacked panels against time: lateral displacement `y − y₀`, altitude change `z − z₀`
//! (m, from the run's first sample) and roll `φ` (deg), the paper's three; and, when a
//! run moves there (beyond the panel's round-off span), longitudinal displacement
//! `x − x₀` and pitch `θ`, so that an arm swinging in the x–z plane, or a rotor failure
//! that drifts the UAV forward, does not draw three flat lines. One polyline per run in
//! each panel. Runs whose label names a model kind get the paper's styles (coupled: solid
//! blue, decoupled: dashed red, corrected: dotted green); any other run gets the next free
//! style of a fixed palette. Lines are min/max-decimated to at most [`MAX_POINTS`] points,
//! so a long log keeps its peaks and a small file. The output is a pure function of the
//! inputs, and is written as [`crate::atomic`] says: a regular file under a temporary name,
//! then renamed (a failed plot leaves no file); a link followed; a device or FIFO in place.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use aeromanip_core::sim::SimLog;

use crate::atomic::{Interrupt, Output};

/// Most points of one polyline.
pub const MAX_POINTS: usize = 2000;

/// Why a plot could not be written. Every variant names the requested path.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Nothing (or something inconsistent) to plot.
    #[error("cannot write plot '{}': {reason}", .path.display())]
    Input { path: PathBuf, reason: String },
    /// File system error (creating, writing or renaming the file).
    #[error("cannot write plot '{}': {source}", .path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Writes the three-panel comparison of `runs` (`(label, log)`) to the SVG file `path`.
pub fn write_svg(path: &Path, title: &str, runs: &[(&str, &SimLog)]) -> Result<(), PlotError> {
    write_svg_interruptible(path, title, runs, None)
}

/// [`write_svg`], stopped by `interrupt` where given: once it is requested the write
/// fails, no temporary file is left and an existing file at `path` is left as it was.
pub fn write_svg_interruptible(
    path: &Path,
    title: &str,
    runs: &[(&str, &SimLog)],
    interrupt: Option<Interrupt>,
) -> Result<(), PlotError> {
    let svg = render_svg(title, runs).map_err(|reason| PlotError::Input {
        path: path.to_owned(),
        reason,
    })?;
    write_atomically(path, svg.as_bytes(), interrupt)
}

/// The SVG text of [`write_svg`].
pub fn render_svg(title: &str, runs: &[(&str, &SimLog)]) -> Result<String, String> {
    if runs.is_empty() {
        return Err("no runs to plot".into());
    }
    for (label, log) in runs {
        let n = log.step.len();
        if log.position_m.len() != n || log.attitude_rad.len() != n {
            return Err(format!(
                "run '{label}': {n} steps but {} positions and {} attitudes",
                log.position_m.len(),
                log.attitude_rad.len()
            ));
        }
    }

    // Signals: time (s) and one value per panel, per run.
    let series: Vec<Series> = runs.iter().map(|(_, log)| Series::of(log)).collect();
    let styles = assign_styles(runs.iter().map(|(label, _)| *label));

    let (t_lo, t_hi) = range(series.iter().flat_map(|s| s.t.iter().copied()));
    let t_axis = Axis::nice(t_lo, t_hi);

    let shown = shown_panels(&series);
    let mut svg = String::with_capacity(64 * 1024);
    let height = PANEL_TOP + shown.len() as f64 * (PANEL_H + PANEL_GAP) - PANEL_GAP + BOTTOM;
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{height}" viewBox="0 0 {W} {height}" font-family="DejaVu Sans, Helvetica, Arial, sans-serif">"#
    );
    let _ = writeln!(
        svg,
        r#"<rect x="0" y="0" width="{W}" height="{height}" fill="white"/>"#
    );
    // A long title (a scenario's description) shrinks to fit the width: bold sans-serif
    // glyphs average about 0.62 of the font size.
    let title_size = (19.0f64).min((W - 40.0) / (0.62 * title.chars().count().max(1) as f64));
    let _ = writeln!(
        svg,
        r#"<text x="{}" y="30" font-size="{title_size:.1}" font-weight="bold" text-anchor="middle">{}</text>"#,
        W / 2.0,
        escape(title)
    );
    legend(&mut svg, runs, &styles);

    for (row, &p) in shown.iter().enumerate() {
        let panel = &PANELS[p];
        let top = PANEL_TOP + row as f64 * (PANEL_H + PANEL_GAP);
        let data = finite_span(series.iter().flat_map(|s| s.values[p].iter().copied()));
        // A panel widened past its data (round-off, or nothing moving) says so: its axis
        // alone reads as a signal.
        let flat = data.is_some_and(|(lo, hi)| hi - lo < panel.min_span);
        let (lo, hi) = widened(data);
        let (lo, hi) = at_least(lo, hi, panel.min_span);
        let y_axis = Axis::nice(lo, hi);
        let x_px = |t: f64| LEFT + (t - t_axis.lo) / (t_axis.hi - t_axis.lo) * PLOT_W;
        // A few pixels inside the frame, so a line at the axis limit stays visible.
        let inner = PANEL_H - 2.0 * PAD_Y;
        let y_px = |v: f64| top + PAD_Y + inner - (v - y_axis.lo) / (y_axis.hi - y_axis.lo) * inner;

        let _ = writeln!(svg, r#"<g class="panel" id="panel-{p}">"#);
        let _ = writeln!(
            svg,
            r#"<clipPath id="clip-{p}"><rect x="{LEFT}" y="{top}" width="{PLOT_W}" height="{PANEL_H}"/></clipPath>"#
        );
        let _ = writeln!(
            svg,
            r#"<text x="{LEFT}" y="{:.1}" font-size="14" font-weight="bold">{}</text>"#,
            top - 9.0,
            escape(panel.title)
        );
        if flat {
            let _ = writeln!(
                svg,
                r##"<text x="{:.1}" y="{:.1}" font-size="12" fill="#777" text-anchor="end">flat: it varies by less than {} {} here</text>"##,
                LEFT + PLOT_W,
                top - 9.0,
                panel.min_span,
                unit_of(panel.axis_label)
            );
        }
        // Grid and tick labels.
        for v in y_axis.ticks() {
            let y = y_px(v);
            let stroke = if v == 0.0 { "#b5b5b5" } else { "#e6e6e6" };
            let _ = writeln!(
                svg,
                r##"<line x1="{LEFT}" y1="{y:.2}" x2="{:.2}" y2="{y:.2}" stroke="{stroke}" stroke-width="1"/>"##,
                LEFT + PLOT_W
            );
            let _ = writeln!(
                svg,
                r#"<text x="{:.1}" y="{:.2}" font-size="11" text-anchor="end">{}</text>"#,
                LEFT - 6.0,
                y + 4.0,
                y_axis.label(v)
            );
        }
        for t in t_axis.ticks() {
            let x = x_px(t);
            let _ = writeln!(
                svg,
                r##"<line x1="{x:.2}" y1="{top}" x2="{x:.2}" y2="{:.2}" stroke="#e6e6e6" stroke-width="1"/>"##,
                top + PANEL_H
            );
            let _ = writeln!(
                svg,
                r#"<text x="{x:.2}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"#,
                top + PANEL_H + 16.0,
                t_axis.label(t)
            );
        }
        // Axis label, rotated, left of the tick labels.
        let yc = top + PANEL_H / 2.0;
        let _ = writeln!(
            svg,
            r#"<text x="24" y="{yc:.1}" font-size="12" text-anchor="middle" transform="rotate(-90 24 {yc:.1})">{}</text>"#,
            escape(panel.axis_label)
        );
        // One line per run.
        for (r, s) in series.iter().enumerate() {
            let style = &styles[r];
            let points = decimate(&s.t, &s.values[p], MAX_POINTS);
            let mut pts = String::with_capacity(points.len() * 16);
            for (i, &(t, v)) in points.iter().enumerate() {
                if i > 0 {
                    pts.push(' ');
                }
                let _ = write!(pts, "{:.2},{:.2}", x_px(t), y_px(v));
            }
            let dash = if style.dash.is_empty() {
                String::new()
            } else {
                format!(r#" stroke-dasharray="{}""#, style.dash)
            };
            let _ = writeln!(
                svg,
                r#"<polyline class="run" data-run="{}" fill="none" stroke="{}" stroke-width="2" stroke-linecap="round" stroke-linejoin="round"{dash} clip-path="url(#clip-{p})" points="{pts}"/>"#,
                escape(runs[r].0),
                style.color
            );
        }
        let _ = writeln!(
            svg,
            r##"<rect x="{LEFT}" y="{top}" width="{PLOT_W}" height="{PANEL_H}" fill="none" stroke="#444" stroke-width="1"/>"##
        );
        let _ = writeln!(svg, "</g>");
    }
    let last_bottom = PANEL_TOP + shown.len() as f64 * (PANEL_H + PANEL_GAP) - PANEL_GAP;
    let _ = writeln!(
        svg,
        r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">time (s)</text>"#,
        LEFT + PLOT_W / 2.0,
        last_bottom + 36.0
    );
    svg.push_str("</svg>\n");
    Ok(svg)
}

// ---- layout --------------------------------------------------------------------------------

const W: f64 = 900.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 24.0;
const PLOT_W: f64 = W - LEFT - RIGHT;
const PANEL_TOP: f64 = 100.0;
const PANEL_H: f64 = 200.0;
const PANEL_GAP: f64 = 62.0;
const PAD_Y: f64 = 6.0;
const BOTTOM: f64 = 50.0;

struct Panel {
    title: &'static str,
    axis_label: &'static str,
    /// The narrowest y range drawn, in the axis's unit: below it is round-off.
    min_span: f64,
    /// Drawn always (the paper's panels), or only when a run spans more than `min_span`.
    always: bool,
}

/// Every panel, in the order drawn; [`Series::values`] follows it.
const PANELS: [Panel; 5] = [
    Panel {
        title: "Lateral displacement",
        axis_label: "y − y₀ (m)",
        min_span: 1e-3,
        always: true,
    },
    Panel {
        title: "Longitudinal displacement",
        axis_label: "x − x₀ (m)",
        min_span: 1e-3,
        always: false,
    },
    Panel {
        title: "Altitude change",
        axis_label: "z − z₀ (m)",
        min_span: 1e-3,
        always: true,
    },
    Panel {
        title: "Roll",
        axis_label: "φ (deg)",
        min_span: 1e-3,
        always: true,
    },
    Panel {
        title: "Pitch",
        axis_label: "θ (deg)",
        min_span: 1e-3,
        always: false,
    },
];

/// The panels drawn: the paper's, and the others where a run spans more than their
/// round-off span.
fn shown_panels(series: &[Series]) -> Vec<usize> {
    let spans = |p: usize| {
        let (lo, hi) = range(series.iter().flat_map(|s| s.values[p].iter().copied()));
        hi - lo > PANELS[p].min_span
    };
    (0..PANELS.len())
        .filter(|&p| PANELS[p].always || spans(p))
        .collect()
}

/// Time and the panel signals of one run, finite samples only per signal.
struct Series {
    t: Vec<f64>,
    values: [Vec<f64>; 5],
}

impl Series {
    fn of(log: &SimLog) -> Self {
        let n = log.step.len();
        let t: Vec<f64> = (0..n).map(|k| log.log_time_ns(k) as f64 / 1e9).collect();
        let p0 = log.position_m.first().copied().unwrap_or([0.0; 3]);
        let moved = |i: usize| log.position_m.iter().map(|p| p[i] - p0[i]).collect();
        let degrees = |i: usize| log.attitude_rad.iter().map(|a| a[i].to_degrees()).collect();
        Series {
            t,
            values: [moved(1), moved(0), moved(2), degrees(0), degrees(1)],
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
struct Style {
    color: &'static str,
    dash: &'static str,
}

const COUPLED: Style = Style {
    color: "#1f5fbf",
    dash: "",
};
const DECOUPLED: Style = Style {
    color: "#d62728",
    dash: "9 5",
};
const CORRECTED: Style = Style {
    color: "#2ca02c",
    dash: "1 4",
};
const PALETTE: [Style; 8] = [
    COUPLED,
    DECOUPLED,
    CORRECTED,
    Style {
        color: "#ff7f0e",
        dash: "12 4 2 4",
    },
    Style {
        color: "#9467bd",
        dash: "5 3",
    },
    Style {
        color: "#8c564b",
        dash: "",
    },
    Style {
        color: "#17becf",
        dash: "2 3",
    },
    Style {
        color: "#7f7f7f",
        dash: "14 4",
    },
];

/// The paper's style for a known model kind in the label, else the next unused palette
/// entry (cycling when there are more runs than styles).
fn assign_styles<'a>(labels: impl Iterator<Item = &'a str>) -> Vec<Style> {
    let labels: Vec<String> = labels.map(str::to_lowercase).collect();
    let known = |l: &str| {
        if l.contains("decoupled") {
            Some(DECOUPLED)
        } else if l.contains("corrected") {
            Some(CORRECTED)
        } else if l.contains("coupled") {
            Some(COUPLED)
        } else {
            None
        }
    };
    let mut styles: Vec<Option<Style>> = vec![None; labels.len()];
    let mut used: Vec<Style> = Vec::new();
    for (i, l) in labels.iter().enumerate() {
        if let Some(s) = known(l).filter(|s| !used.contains(s)) {
            used.push(s.clone());
            styles[i] = Some(s);
        }
    }
    let mut next = 0;
    for s in styles.iter_mut().filter(|s| s.is_none()) {
        let free = PALETTE.iter().find(|p| !used.contains(p));
        let pick = match free {
            Some(p) => p.clone(),
            None => {
                next += 1;
                PALETTE[(next - 1) % PALETTE.len()].clone()
            }
        };
        used.push(pick.clone());
        *s = Some(pick);
    }
    styles.into_iter().map(|s| s.unwrap_or(COUPLED)).collect()
}

fn legend(svg: &mut String, runs: &[(&str, &SimLog)], styles: &[Style]) {
    const SAMPLE: f64 = 34.0;
    const GAP: f64 = 8.0;
    const SPACING: f64 = 26.0;
    const CHAR_W: f64 = 7.4; // approximate advance of a 13 px sans-serif character
    let widths: Vec<f64> = runs
        .iter()
        .map(|(l, _)| SAMPLE + GAP + l.chars().count() as f64 * CHAR_W)
        .collect();
    let total = widths.iter().sum::<f64>() + SPACING * (runs.len().saturating_sub(1)) as f64;
    let mut x = ((W - total) / 2.0).max(LEFT);
    let y = 58.0;
    let _ = writeln!(svg, r#"<g class="legend">"#);
    for (((label, _), style), w) in runs.iter().zip(styles).zip(&widths) {
        let dash = if style.dash.is_empty() {
            String::new()
        } else {
            format!(r#" stroke-dasharray="{}""#, style.dash)
        };
        let _ = writeln!(
            svg,
            r#"<line x1="{x:.1}" y1="{y}" x2="{:.1}" y2="{y}" stroke="{}" stroke-width="2.5" stroke-linecap="round"{dash}/>"#,
            x + SAMPLE,
            style.color
        );
        let _ = writeln!(
            svg,
            r#"<text x="{:.1}" y="{:.1}" font-size="13">{}</text>"#,
            x + SAMPLE + GAP,
            y + 4.5,
            escape(label)
        );
        x += w + SPACING;
    }
    let _ = writeln!(svg, "</g>");
}

// ---- axes ----------------------------------------------------------------------------------

/// The unit of an axis label, in its parentheses: "m" of "y − y₀ (m)".
fn unit_of(label: &str) -> &str {
    let inner = label.rsplit_once('(').map_or("", |(_, u)| u);
    inner.trim_end_matches(')')
}

/// Range of the finite values; a flat or empty range is widened so the axis has extent.
fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    widened(finite_span(values))
}

/// The least and greatest of the finite values; `None` when there are none.
fn finite_span(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let finite = values.filter(|v| v.is_finite());
    finite.fold(None, |span, v| match span {
        None => Some((v, v)),
        Some((lo, hi)) => Some((f64::min(lo, v), f64::max(hi, v))),
    })
}

/// [`range`] of a span: `(0, 1)` for none, a flat one widened so the axis has extent.
fn widened(span: Option<(f64, f64)>) -> (f64, f64) {
    let Some((lo, hi)) = span else {
        return (0.0, 1.0);
    };
    let scale = lo.abs().max(hi.abs());
    if hi - lo <= 1e-9 * scale.max(1e-300) || hi - lo < 1e-12 {
        let half = if scale > 0.0 { 0.1 * scale } else { 1.0 };
        return (lo - half, hi + half);
    }
    (lo, hi)
}

/// `lo..hi` widened about its middle to `span` when narrower: a hover's round-off
/// (1e-16 m) was drawn over the whole panel with ticks of 0.0000000000000004.
fn at_least(lo: f64, hi: f64, span: f64) -> (f64, f64) {
    if hi - lo >= span {
        return (lo, hi);
    }
    let mid = 0.5 * (lo + hi);
    (mid - 0.5 * span, mid + 0.5 * span)
}

/// An axis from `lo` to `hi`, both multiples of the tick step (1, 2 or 5 × 10ᵏ).
#[derive(Debug)]
struct Axis {
    lo: f64,
    hi: f64,
    step: f64,
    first: i64,
    count: i64,
    decimals: usize,
}

impl Axis {
    fn nice(lo: f64, hi: f64) -> Axis {
        // The smallest 1-2-5 step giving at most six intervals over the data.
        let raw = (hi - lo) / 6.0;
        let mag = 10f64.powf(raw.log10().floor());
        let residual = raw / mag;
        let nice = if residual <= 1.0 + 1e-9 {
            1.0
        } else if residual <= 2.0 + 1e-9 {
            2.0
        } else if residual <= 5.0 + 1e-9 {
            5.0
        } else {
            10.0
        };
        let step = nice * mag;
        // Tolerate rounding: a value a hair past a tick does not add another step.
        let first = (lo / step + 1e-9).floor() as i64;
        let last = (hi / step - 1e-9).ceil() as i64;
        let decimals = (-(step.log10() + 1e-9).floor()).max(0.0) as usize;
        Axis {
            lo: first as f64 * step,
            hi: last as f64 * step,
            step,
            first,
            count: last - first + 1,
            decimals,
        }
    }

    fn ticks(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.count).map(move |i| (self.first + i) as f64 * self.step)
    }

    fn label(&self, v: f64) -> String {
        let s = format!("{:.*}", self.decimals, v);
        // No "-0.0": a tick at zero is exactly 0 but a rounded tiny one is not.
        if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
            s[1..].to_string()
        } else {
            s.replace('-', "−")
        }
    }
}

/// At most `max` points of `(t, v)` keeping the extremes: the first and last finite
/// samples, and the minimum and maximum of each of `(max − 2)/2` buckets, in time order.
fn decimate(t: &[f64], v: &[f64], max: usize) -> Vec<(f64, f64)> {
    let finite: Vec<(f64, f64)> = t
        .iter()
        .zip(v)
        .filter(|(t, v)| t.is_finite() && v.is_finite())
        .map(|(&t, &v)| (t, v))
        .collect();
    let n = finite.len();
    if n <= max {
        return finite;
    }
    let buckets = (max - 2) / 2;
    let mut out = Vec::with_capacity(max);
    out.push(finite[0]);
    let mut last = 0usize;
    for b in 0..buckets {
        let start = 1 + b * (n - 2) / buckets;
        let end = 1 + (b + 1) * (n - 2) / buckets;
        if start >= end {
            continue;
        }
        let (mut imin, mut imax) = (start, start);
        for i in start..end {
            if finite[i].1 < finite[imin].1 {
                imin = i;
            }
            if finite[i].1 > finite[imax].1 {
                imax = i;
            }
        }
        for i in [imin.min(imax), imin.max(imax)] {
            if i != last {
                out.push(finite[i]);
                last = i;
            }
        }
    }
    out.push(finite[n - 1]);
    out
}

fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

// ---- output file ---------------------------------------------------------------------------

/// Writes `bytes` to `path` through [`Output`]: a regular file appears whole or not at all.
fn write_atomically(
    path: &Path,
    bytes: &[u8],
    interrupt: Option<Interrupt>,
) -> Result<(), PlotError> {
    let io = |source| PlotError::Io {
        path: path.to_owned(),
        source,
    };
    let mut out = Output::create(path, interrupt).map_err(io)?;
    out.write_all(bytes).map_err(io)?;
    out.commit().map_err(io)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The hover's log with `overrides`, over 2 s.
    fn hover_log(overrides: &[(&str, toml::Value)]) -> SimLog {
        use aeromanip_core::sim::{Scenario, Simulation};
        let mut o: Vec<(String, toml::Value)> = overrides
            .iter()
            .map(|(k, v)| (k.to_string(), v.clone()))
            .collect();
        o.push(("simulation.duration_s".into(), toml::Value::Float(2.0)));
        let sc = Scenario::builtin("hover")
            .unwrap()
            .with_overrides(&o)
            .unwrap();
        let mut sim = Simulation::new(&sc).unwrap();
        sim.run_to_end().unwrap();
        sim.log().clone()
    }

    /// The panel titles of the plot of `log`.
    fn panel_titles(log: &SimLog) -> Vec<String> {
        let svg = render_svg("t", &[("coupled", log)]).unwrap();
        let titles = PANELS.iter().map(|p| p.title);
        titles
            .filter(|t| svg.contains(&format!(">{t}</text>")))
            .map(String::from)
            .collect()
    }

    /// The paper's three panels always; x and pitch when a run moves there (a forward
    /// drift used to be drawn as three flat lines). A flat panel says it is.
    #[test]
    fn panels_for_x_and_pitch_appear_when_a_run_moves_there() {
        let still = panel_titles(&hover_log(&[]));
        assert_eq!(still, ["Lateral displacement", "Altitude change", "Roll"]);
        let svg = render_svg("t", &[("coupled", &hover_log(&[]))]).unwrap();
        let flat = |unit: &str| format!(">flat: it varies by less than 0.001 {unit} here</text>");
        assert_eq!(
            svg.matches(&flat("m")).count(),
            2,
            "a hover moves in y and z by round-off"
        );
        assert_eq!(svg.matches(&flat("deg")).count(), 1, "and in roll");
        let v = toml::Value::Array(vec![0.0.into(), 0.5.into(), 0.0.into()]);
        let svg = render_svg(
            "t",
            &[("coupled", &hover_log(&[("initial.velocity_m_s", v)]))],
        )
        .unwrap();
        assert_eq!(
            svg.matches(&flat("m")).count(),
            1,
            "a sideways drift moves y (z stays)"
        );
        let v = toml::Value::Array(vec![0.5.into(), 0.0.into(), 0.0.into()]);
        let forward = panel_titles(&hover_log(&[("initial.velocity_m_s", v)]));
        assert!(
            forward.contains(&"Longitudinal displacement".to_string()),
            "{forward:?}"
        );
        let tilt = toml::Value::Array(vec![0.0.into(), 5.0.into(), 0.0.into()]);
        let pitched = panel_titles(&hover_log(&[("initial.attitude_deg", tilt)]));
        assert!(pitched.contains(&"Pitch".to_string()), "{pitched:?}");
        assert_eq!(pitched.len(), 5, "{pitched:?}: x moves as the pitch levels");
    }

    #[test]
    fn nice_axes_cover_the_range_with_round_ticks() {
        let a = Axis::nice(-0.013, 0.061);
        assert_eq!(a.step, 0.02);
        assert!(a.lo <= -0.013 && a.hi >= 0.061);
        let labels: Vec<String> = a.ticks().map(|v| a.label(v)).collect();
        assert_eq!(labels, ["−0.02", "0.00", "0.02", "0.04", "0.06", "0.08"]);
        let t = Axis::nice(0.0, 20.0);
        assert_eq!(
            t.ticks().map(|v| t.label(v)).collect::<Vec<_>>(),
            ["0", "5", "10", "15", "20"]
        );
    }

    #[test]
    fn a_range_of_round_off_is_drawn_at_the_panels_smallest_span() {
        let (lo, hi) = at_least(-2e-16, 3e-16, 1e-3);
        assert!((hi - lo - 1e-3).abs() < 1e-15 && lo < -2e-16 && hi > 3e-16);
        let a = Axis::nice(lo, hi);
        let labels: Vec<String> = a.ticks().map(|v| a.label(v)).collect();
        assert!(labels.iter().all(|l| l.chars().count() <= 7), "{labels:?}");
        assert_eq!(at_least(0.0, 0.2, 1e-3), (0.0, 0.2));
    }

    #[test]
    fn flat_and_empty_ranges_get_extent() {
        assert_eq!(range([0.0, 0.0].into_iter()), (-1.0, 1.0));
        let (lo, hi) = range([2.0].into_iter());
        assert!(lo < 2.0 && hi > 2.0);
        assert_eq!(range([f64::NAN].into_iter()), (0.0, 1.0));
    }

    #[test]
    fn decimation_keeps_extremes_and_bounds_points() {
        let n = 100_000;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * 1e-3).collect();
        let mut v: Vec<f64> = t.iter().map(|t| (t * 3.0).sin()).collect();
        v[54_321] = 7.0;
        let d = decimate(&t, &v, MAX_POINTS);
        assert!(d.len() <= MAX_POINTS, "{}", d.len());
        assert!(d.iter().any(|p| p.1 == 7.0));
        assert_eq!(d.first().unwrap().0, 0.0);
        assert_eq!(d.last().unwrap().0, t[n - 1]);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    }

    #[test]
    fn styles_follow_the_paper_and_stay_distinct() {
        let s = assign_styles(
            [
                "decoupled",
                "coupled",
                "corrected",
                "other",
                "coupled (again)",
            ]
            .into_iter(),
        );
        assert_eq!(s[0], DECOUPLED);
        assert_eq!(s[1], COUPLED);
        assert_eq!(s[2], CORRECTED);
        for i in 0..s.len() {
            for j in 0..i {
                assert_ne!(s[i], s[j]);
            }
        }
    }

    #[test]
    fn escape_handles_markup() {
        assert_eq!(escape("a<b & \"c\""), "a&lt;b &amp; &quot;c&quot;");
    }
}
