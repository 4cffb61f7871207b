//! SVG comparison plot: structure, decimation, determinism, and no file on failure.

mod common;

use aeromanip_cli::plot::{render_svg, write_svg, PlotError, MAX_POINTS};
#[cfg(unix)]
use common::{fifo_reader, is_fifo, received};
use common::{files_in, scratch_dir, synthetic_log};

/// A minimal well-formedness check: every tag closes in order, attributes are quoted.
fn check_well_formed(svg: &str) {
    let mut stack: Vec<&str> = Vec::new();
    let mut rest = svg;
    while let Some(open) = rest.find('<') {
        let text = &rest[..open];
        assert!(!text.contains('>'), "stray '>' in text {text:?}");
        let close = rest[open..].find('>').expect("unclosed tag") + open;
        let tag = &rest[open + 1..close];
        assert!(
            tag.matches('"').count().is_multiple_of(2),
            "unbalanced quotes in <{tag}>"
        );
        if let Some(name) = tag.strip_prefix('/') {
            assert_eq!(stack.pop(), Some(name.trim()), "mismatched </{name}>");
        } else if !tag.ends_with('/') {
            stack.push(tag.split_whitespace().next().unwrap());
        }
        rest = &rest[close + 1..];
    }
    assert!(stack.is_empty(), "unclosed {stack:?}");
    assert!(!rest.contains('>'));
}

fn polyline_points(svg: &str) -> Vec<usize> {
    svg.split("<polyline")
        .skip(1)
        .map(|p| {
            let pts = p
                .split(" points=\"")
                .nth(1)
                .unwrap()
                .split('"')
                .next()
                .unwrap();
            pts.split_whitespace().count()
        })
        .collect()
}

/// The paper's three panels, and x and pitch, which these runs move in; one line per run
/// in each.
#[test]
fn svg_has_a_panel_per_signal_with_one_line_per_run() {
    let (a, b, c) = (
        synthetic_log(500, 0.0),
        synthetic_log(500, 0.4),
        synthetic_log(300, 0.8),
    );
    let runs = [
        ("coupled", &a),
        ("decoupled", &b),
        ("corrected <fit & \"shift\">", &c),
    ];
    let dir = scratch_dir("plot");
    let path = dir.join("fig4.svg");
    write_svg(&path, "pick-place: coupled vs decoupled", &runs).unwrap();
    assert_eq!(files_in(&dir), ["fig4.svg"]);
    let svg = std::fs::read_to_string(&path).unwrap();
    assert!(svg.starts_with("<svg"));
    assert!(svg.trim_end().ends_with("</svg>"));
    check_well_formed(&svg);
    assert_eq!(svg.matches(r#"class="panel""#).count(), 5);
    for panel in svg.split(r#"class="panel""#).skip(1) {
        let panel = panel.split("</g>").next().unwrap();
        assert_eq!(panel.matches("<polyline").count(), runs.len());
    }
    assert_eq!(polyline_points(&svg), [500, 500, 300].repeat(5));
    for want in [
        "Lateral displacement",
        "Longitudinal displacement",
        "Altitude change",
        "Roll",
        "Pitch",
        "y − y₀ (m)",
        "x − x₀ (m)",
        "z − z₀ (m)",
        "φ (deg)",
        "θ (deg)",
        "time (s)",
    ] {
        assert!(svg.contains(want), "missing {want}");
    }
    // Paper styles: coupled solid blue, decoupled dashed red, corrected dotted green.
    let lines: Vec<&str> = svg.split("<polyline").skip(1).take(3).collect();
    assert!(lines[0].contains("#1f5fbf") && !lines[0].contains("dasharray"));
    assert!(lines[1].contains("#d62728") && lines[1].contains("stroke-dasharray=\"9 5\""));
    assert!(lines[2].contains("#2ca02c") && lines[2].contains("stroke-dasharray=\"1 4\""));
    // The label is escaped in the legend and the line's attribute.
    assert!(svg.contains("corrected &lt;fit &amp; &quot;shift&quot;&gt;"));
    // Deterministic.
    assert_eq!(
        render_svg("pick-place: coupled vs decoupled", &runs).unwrap(),
        svg
    );
}

#[test]
fn long_logs_are_decimated() {
    let long = synthetic_log(100_000, 0.0);
    let svg = render_svg("long", &[("coupled", &long)]).unwrap();
    let counts = polyline_points(&svg);
    assert_eq!(counts.len(), 5);
    assert!(
        counts
            .iter()
            .all(|&n| n <= MAX_POINTS && n > MAX_POINTS / 2),
        "{counts:?}"
    );
    assert!(svg.len() < 200_000, "{} bytes", svg.len());
}

#[test]
fn failed_plots_leave_no_file() {
    let a = synthetic_log(50, 0.0);
    let dir = scratch_dir("plot-fail");
    let missing = dir.join("no/such/dir/fig.svg");
    let err = write_svg(&missing, "t", &[("coupled", &a)]).unwrap_err();
    assert!(matches!(err, PlotError::Io { .. }));
    assert!(
        err.to_string().contains(&missing.display().to_string()),
        "{err}"
    );
    assert!(!missing.exists());

    let empty = dir.join("empty.svg");
    let err = write_svg(&empty, "t", &[]).unwrap_err();
    assert!(
        matches!(err, PlotError::Input { .. }) && err.to_string().contains("empty.svg"),
        "{err}"
    );
    let mut broken = a.clone();
    broken.attitude_rad.pop();
    assert!(write_svg(&empty, "t", &[("coupled", &broken)]).is_err());
    assert_eq!(files_in(&dir), Vec::<String>::new());
}

/// Plots used to replace a link, or a FIFO, by a regular file.
#[cfg(unix)]
#[test]
fn plot_through_a_link_or_into_a_fifo_keeps_it() {
    let a = synthetic_log(50, 0.0);
    let runs = [("coupled", &a)];
    let dir = scratch_dir("plot-special");
    let expected = render_svg("t", &runs).unwrap().into_bytes();

    let link = dir.join("link.svg");
    std::os::unix::fs::symlink("fig.svg", &link).unwrap();
    write_svg(&link, "t", &runs).unwrap();
    assert!(std::fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read(dir.join("fig.svg")).unwrap() == expected);

    let fifo = dir.join("fifo.svg");
    let rx = fifo_reader(&fifo);
    write_svg(&fifo, "t", &runs).unwrap();
    assert!(is_fifo(&fifo), "the FIFO was replaced by a regular file");
    assert!(received(&rx) == expected);
    assert_eq!(files_in(&dir), ["fifo.svg", "fig.svg", "link.svg"]);
}

#[cfg(target_os = "linux")]
#[test]
fn plot_to_a_full_device_reports_no_space() {
    let a = synthetic_log(50, 0.0);
    let dir = scratch_dir("plot-full");
    let full = dir.join("full");
    if !common::full_device(&full) {
        return;
    }
    let err = write_svg(&full, "t", &[("coupled", &a)]).unwrap_err();
    assert!(err.to_string().contains("No space left"), "{err}");
    assert!(common::is_char_device(&full), "the device was replaced");
}
