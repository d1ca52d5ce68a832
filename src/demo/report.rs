//! The demo's walking report: `report.html` (one self-contained file: the
//! plots inline as SVG, the see-saw animation inline, the key figures in a
//! table beside the paper's, links to each experiment's files) and
//! `report.md` (the same table and links, the plots as image links).
use super::{DemoError, DemoSummary};
use serde_json::Value;
use std::fmt::Write as _;
use std::path::Path;

/// One row of the key-figures table: figure, seawalk's value, the paper's.
pub type KeyRow = (String, String, String);

fn num(v: &Value, digits: usize) -> String {
    v.as_f64().map_or("—".into(), |x| format!("{x:.digits$}"))
}

fn status(m: &Value) -> String {
    m["status"].as_str().unwrap_or("not run").to_string()
}

/// The key figures beside the paper's, from the demo's summary.
pub fn key_rows(s: &DemoSummary) -> Vec<KeyRow> {
    let w = &s.walking;
    let mut rows: Vec<KeyRow> = Vec::new();
    flat_rows(&mut rows, &w["flat"]);
    seesaw_row(&mut rows, &w["seesaw"]);
    push_rows(&mut rows, &w["push"]);
    speed_row(&mut rows, &w["speed"]);
    mismatch_row(&mut rows, &w["mismatch"]);
    foundation_rows(&mut rows, s);
    rows
}

/// Appends a row: figure, seawalk's value, the paper's.
fn row(rows: &mut Vec<KeyRow>, a: &str, b: String, c: &str) {
    rows.push((a.into(), b, c.into()));
}

/// The flat walk `f`: distance, CoT simulated and of the primitive,
/// tracking, the planner's slowest solve, and Fig. 7 at 0.31 m/s.
fn flat_rows(rows: &mut Vec<KeyRow>, f: &Value) {
    row(
        rows,
        "flat walk at 0.175 m/s (closed loop)",
        format!("{}, {} m", status(f), num(&f["distance_m"], 2)),
        "18 m",
    );
    row(
        rows,
        "cost of transport link / mech / elec (simulated)",
        format!(
            "{} / {} / {}",
            num(&f["cot_link"], 3),
            num(&f["cot_mech"], 3),
            num(&f["cot_elec"], 2)
        ),
        "0.13 / 1.21 / 3.16",
    );
    let o = &f["cot_optimiser"];
    row(
        rows,
        "cost of transport of the optimal primitive (1 ms grid)",
        format!(
            "{} / {} / {}",
            num(&o["cot_link"], 3),
            num(&o["cot_mech"], 3),
            num(&o["cot_elec"], 2)
        ),
        "0.13 / 1.21 / 3.16",
    );
    row(
        rows,
        "CoM x tracking error RMS / max",
        format!(
            "{} / {} mm",
            num(&(f["com_error_rms_m"].as_f64().map(|x| x * 1e3).into()), 2),
            num(
                &(f["com_error_max_m"][0].as_f64().map(|x| x * 1e3).into()),
                1
            )
        ),
        "—",
    );
    for key in ["planner_max_solve_ms", "planner_max_solve_s"] {
        if let Some(x) = f[key].as_f64() {
            let ms = if key.ends_with("_s") { x * 1e3 } else { x };
            row(
                rows,
                "MPC step planner, slowest solve over the flat walk",
                format!("{ms:.3} ms"),
                "goal <= 0.5 ms",
            );
        }
    }
    let fast = &f["fast"];
    if !fast.is_null() {
        row(
            rows,
            "flat walk at 0.31 m/s (Fig. 7)",
            format!("{}, {} m", status(fast), num(&fast["distance_m"], 2)),
            "walked",
        );
    }
}

/// The see-saw obstacle `ss` (Fig. 1).
fn seesaw_row(rows: &mut Vec<KeyRow>, ss: &Value) {
    row(
        rows,
        "unmodelled see-saw obstacle (Fig. 1)",
        format!(
            "{}; crossed: {}; CoM x at the end {} m (obstacle ends at {} m)",
            status(ss),
            ss["crossed"],
            num(&ss["final_com_x"], 2),
            num(&ss["obstacle_end_x"], 2)
        ),
        "crossed",
    );
}

/// The push table `push`: per phase and direction, balancing only against
/// with step adaptation.
fn push_rows(rows: &mut Vec<KeyRow>, push: &Value) {
    let Some(rs) = push["rows"].as_array() else {
        return;
    };
    for phase in ["mid_ssp", "dsp"] {
        for dir in ["forward", "backward"] {
            let get = |a: bool| {
                rs.iter()
                    .find(|r| r["phase"] == phase && r["direction"] == dir && r["adaptation"] == a)
                    .map_or("—".into(), |r| num(&r["max_impulse_ns"], 1))
            };
            row(
                rows,
                &format!(
                    "every push survived up to, {phase} {dir}: balancing only / with adaptation"
                ),
                format!("{} / {} N s", get(false), get(true)),
                "adaptation >= 2x balancing",
            );
        }
    }
}

/// The speed table `sp`: SEA-optimal against rigid-optimal primitives.
fn speed_row(rows: &mut Vec<KeyRow>, sp: &Value) {
    if sp.is_null() {
        return;
    }
    row(
        rows,
        "fastest speed walked for 10 s: SEA-optimal / rigid-optimal primitives",
        format!(
            "{} / {} m/s",
            num(&sp["fastest_sea_m_s"], 3),
            num(&sp["fastest_rigid_m_s"], 3)
        ),
        "rigid fails above 0.1 m/s",
    );
}

/// The model-mismatch cases `mm`, one cell each.
fn mismatch_row(rows: &mut Vec<KeyRow>, mm: &Value) {
    let Some(rs) = mm["rows"].as_array() else {
        return;
    };
    let cells: Vec<String> = rs
        .iter()
        .map(|r| {
            format!(
                "{}: {} {} m, CoT elec {}",
                r["case"].as_str().unwrap_or(""),
                status(r),
                num(&r["distance_m"], 2),
                num(&r["cot_elec"], 2)
            )
        })
        .collect();
    row(
        rows,
        "model mismatch (plant masses ±10 %, sensor noise)",
        cells.join("; "),
        "—",
    );
}

/// The figures below walking: K_x,opt, the SQP on the HS set, the
/// balancing controller's push sweep.
fn foundation_rows(rows: &mut Vec<KeyRow>, s: &DemoSummary) {
    row(
        rows,
        "K_x,opt (33)-(34)",
        format!("{:.1} N/m", s.k_x_opt),
        "about 700 N/m",
    );
    row(
        rows,
        "SQP on Hock-Schittkowski",
        format!(
            "{}/{} at the published optimum",
            s.nlp_solved[0], s.nlp_solved[1]
        ),
        "—",
    );
    row(
        rows,
        "balancing controller alone, standing: largest push fwd / bwd",
        format!(
            "{:.1} / {:.1} N s",
            s.max_impulse_survived_ns, s.max_backward_impulse_survived_ns
        ),
        "—",
    );
}

/// The figures of the report: (title, file relative to the demo directory).
pub const FIGURES: [(&str, &str); 11] = [
    (
        "Flat walk: planned vs measured CoM and trunk pitch",
        "walk/flat/com.svg",
    ),
    (
        "Fig. 7: footholds planned, targeted and measured, CoM at touchdown",
        "walk/flat/footholds.svg",
    ),
    ("Fig. 7 at 0.31 m/s", "walk/flat/fast/footholds.svg"),
    (
        "Fig. 8: the steps generated when starting to walk",
        "walk/flat/fig8.svg",
    ),
    (
        "See-saw: planned vs measured CoM and trunk pitch",
        "walk/seesaw/com.svg",
    ),
    (
        "Push recovery with and without step adaptation",
        "walk/push/push.svg",
    ),
    (
        "SEA-optimal vs rigid-optimal primitives on the SEA robot",
        "walk/speed/speed.svg",
    ),
    (
        "Model mismatch: distance",
        "walk/mismatch/mismatch_distance.svg",
    ),
    (
        "Model mismatch: electrical cost of transport",
        "walk/mismatch/mismatch_cot.svg",
    ),
    (
        "Balancing controller: push sweep while standing",
        "push_sweep/push_sweep.svg",
    ),
    ("Flat walk: simulator summary", "walk/flat/summary.svg"),
];

/// Per experiment: its directory and the files linked from the report.
pub const LINKS: [(&str, &[&str]); 5] = [
    (
        "walk/flat",
        &[
            "metrics.json",
            "log.csv",
            "walk.csv",
            "footholds.csv",
            "animation.html",
        ],
    ),
    (
        "walk/seesaw",
        &["metrics.json", "log.csv", "walk.csv", "animation.html"],
    ),
    ("walk/push", &["metrics.json", "log.csv", "animation.html"]),
    (
        "walk/speed",
        &["metrics.json", "speed.csv", "animation.html"],
    ),
    (
        "walk/mismatch",
        &["metrics.json", "log.csv", "animation.html"],
    ),
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The inline SVG of a plotters file (its XML declaration dropped).
fn inline_svg(text: &str) -> &str {
    text.find("<svg").map_or(text, |i| &text[i..])
}

fn write(path: &Path, text: &str) -> Result<(), DemoError> {
    crate::util::write_atomic(path, text.as_bytes()).map_err(|e| DemoError::Write {
        file: path.display().to_string(),
        reason: e.to_string(),
    })
}

/// Writes `report.html` and `report.md` into `dir` (the demo's directory,
/// whose files the figures and links refer to).
pub fn write_report(s: &DemoSummary, dir: &Path) -> Result<(), DemoError> {
    let rows = key_rows(s);
    let mut h = String::new();
    let mut md = String::new();
    let head = format!(
        "seawalk demo: bundled robot ({:.0} kg), SEA data {} (sha256 {}), kernels vs URDF: {}, \
         primitive library {}, demo wall time {:.1} s",
        s.mass_kg,
        s.provenance.sea.file,
        &s.provenance.sea.sha256[..12.min(s.provenance.sea.sha256.len())],
        s.model_check,
        s.library,
        s.wall_s
    );
    let _ = write!(
        h,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>seawalk walking report</title>\n\
         <style>body{{font-family:sans-serif;margin:1.5em;max-width:1000px}}table{{border-collapse:collapse}}\
         td,th{{border:1px solid #bbb;padding:4px 8px;text-align:left;vertical-align:top}}\
         figure{{margin:1em 0}}iframe{{border:1px solid #ccc}}</style>\n</head><body>\n\
         <h1>seawalk: optimal and robust walking of a series-elastic biped</h1>\n<p>{}</p>\n\
         <h2>Key figures beside the paper's</h2>\n<table id=\"key\"><tr><th>figure</th><th>seawalk</th><th>paper</th></tr>\n",
        esc(&head)
    );
    let _ = writeln!(
        md,
        "# seawalk walking report\n\n{head}\n\n## Key figures beside the paper's\n"
    );
    let _ = writeln!(md, "| figure | seawalk | paper |\n| --- | --- | --- |");
    for (a, b, c) in &rows {
        let _ = writeln!(
            h,
            "<tr><td>{}</td><td>{}</td><td>{}</td></tr>",
            esc(a),
            esc(b),
            esc(c)
        );
        let _ = writeln!(md, "| {a} | {b} | {c} |");
    }
    h.push_str("</table>\n");
    for n in &s.notes {
        let _ = writeln!(h, "<p>note: {}</p>", esc(n));
        let _ = writeln!(md, "\nnote: {n}");
    }
    // The walking robot on the see-saw, inline (the animation page as srcdoc).
    let anim = dir.join("walk/seesaw/animation.html");
    if let Ok(a) = std::fs::read_to_string(&anim) {
        let _ = write!(
            h,
            "<h2>The walk over the unmodelled see-saw</h2>\n<iframe id=\"anim\" width=\"1000\" height=\"640\" srcdoc=\"{}\"></iframe>\n",
            esc(&a)
        );
        let _ = writeln!(
            md,
            "\n[the walk over the see-saw (animation)](walk/seesaw/animation.html)"
        );
    }
    h.push_str("<h2>Figures</h2>\n");
    let _ = writeln!(md, "\n## Figures\n");
    for (title, file) in FIGURES {
        let Ok(svg) = std::fs::read_to_string(dir.join(file)) else {
            continue;
        };
        let _ = write!(
            h,
            "<figure><figcaption>{} (<a href=\"{file}\">{file}</a>)</figcaption>\n{}\n</figure>\n",
            esc(title),
            inline_svg(&svg)
        );
        let _ = writeln!(md, "### {title}\n\n![{title}]({file})\n");
    }
    h.push_str("<h2>Each experiment's files</h2>\n<ul>\n");
    let _ = writeln!(md, "## Each experiment's files\n");
    for (d, files) in LINKS {
        if !dir.join(d).is_dir() {
            continue;
        }
        let present: Vec<&str> = files
            .iter()
            .copied()
            .filter(|f| dir.join(d).join(f).is_file())
            .collect();
        let html: Vec<String> = present
            .iter()
            .map(|f| format!("<a href=\"{d}/{f}\">{f}</a>"))
            .collect();
        let mdl: Vec<String> = present.iter().map(|f| format!("[{f}]({d}/{f})")).collect();
        let _ = writeln!(h, "<li>{d}: {}</li>", html.join(", "));
        let _ = writeln!(md, "- {d}: {}", mdl.join(", "));
    }
    h.push_str(
        "</ul>\n<p>All numbers: <a href=\"summary.json\">summary.json</a>.</p>\n</body></html>\n",
    );
    let _ = writeln!(md, "\nAll numbers: [summary.json](summary.json).");
    write(&dir.join("report.html"), &h)?;
    write(&dir.join("report.md"), &md)
}
