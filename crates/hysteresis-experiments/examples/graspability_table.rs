//! Where the iCub left arm can grasp a stick, and the embodied stick the rule picks.
//!
//! `cargo run --release -p hysteresis-experiments --example graspability_table -- [SVG]` scans the
//! six candidate lines of `docs/frames.md` for the 7-joint arm (torso blocked) and the 10-joint
//! arm (torso released), t from -0.6 to 0.6 m in 2.5 cm steps, 1 mm and 1 degree, 60 restarts
//! per family seed (`GraspabilityConfig::standard()` with the wider range). Prints a Markdown
//! table and the choice of `choose_embodied`, writes the figure to `SVG` (default
//! `target/graspability.svg`) and the reports and the choice as JSON next to it (`.json`).
//! Errors go to stderr with a non-zero exit status.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use hysteresis_experiments::ExperimentError;
use hysteresis_experiments::graspability_report::{
    self, EmbodiedChoice, LineReport, MIN_ZONE_POINTS, Thumb, Zone,
};
use hysteresis_experiments::io::write_atomic;
use tool_use::ArmDescription;
use tool_use::graspability::{GraspabilityConfig, Span};

fn span(s: Option<Span>) -> String {
    s.map_or("none".into(), |[a, b]| {
        format!("[{a:+.3}, {b:+.3}] ({:.3})", b - a)
    })
}

fn thumb(t: Thumb) -> &'static str {
    match t {
        Thumb::Plus => "plus",
        Thumb::Minus => "minus",
    }
}

fn zone(z: Option<Zone>) -> String {
    z.map_or("none".into(), |z| {
        format!(
            "{} x{} [{:+.3}, {:+.3}]",
            thumb(z.thumb),
            z.points,
            z.span_m[0],
            z.span_m[1]
        )
    })
}

fn print_table(reports: &[LineReport]) {
    println!(
        "| arm | joints | line | plus span (m) | minus span (m) | both span B (m) | left zone | right zone |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for r in reports {
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            r.arm,
            r.dof,
            r.line.name,
            span(r.plus_span_m),
            span(r.minus_span_m),
            span(r.both_span_m),
            zone(r.left_zone),
            zone(r.right_zone),
        );
    }
}

fn print_choice(c: &EmbodiedChoice) {
    let p = &c.placement;
    let m = &c.stick.morphology;
    println!("- arm: {} ({} joints), line: {}", c.arm, c.dof, c.line_name);
    println!(
        "- B = [{:+.3}, {:+.3}] m, step {:.3} m, stick centre at t = {:+.4} m: ({:+.4}, {:+.4}, {:+.4}) m",
        c.both_span_m[0],
        c.both_span_m[1],
        c.t_step_m,
        c.centre_t_m,
        p.stick_centre_m.x,
        p.stick_centre_m.y,
        p.stick_centre_m.z
    );
    println!(
        "- stick axis (tool x) ({:+.4}, {:+.4}, {:+.4}), tool z ({:+.4}, {:+.4}, {:+.4})",
        p.tool_x_in_root.x,
        p.tool_x_in_root.y,
        p.tool_x_in_root.z,
        p.tool_z_in_root.x,
        p.tool_z_in_root.y,
        p.tool_z_in_root.z
    );
    println!(
        "- length {:.4} m (h = {:.4} m), indifference half-width w = {:.4} m, end thumbs {:?}",
        c.stick.length_m,
        c.half_length_m(),
        m.indifference_half_width_m,
        m.end_thumbs
    );
    println!(
        "- zones: left {}, right {}",
        zone(Some(c.left_zone)),
        zone(Some(c.right_zone))
    );
}

#[derive(serde::Serialize)]
struct Output<'a> {
    config: &'a GraspabilityConfig,
    min_zone_points: usize,
    reports: &'a [LineReport],
    choice: Option<&'a EmbodiedChoice>,
}

fn run() -> Result<(), ExperimentError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() > 1 {
        return Err(ExperimentError::config(
            "arguments",
            format!("expected at most one (the SVG path), got {}", args.len()),
        ));
    }
    let svg = PathBuf::from(
        args.first()
            .map_or("target/graspability.svg", |s| s.as_str()),
    );
    let arm7 = ArmDescription::icub_left_v2()?;
    let arm10 = ArmDescription::icub_left_v2_torso()?;
    let cfg = GraspabilityConfig {
        t_min_m: -0.6,
        t_max_m: 0.6,
        ..GraspabilityConfig::standard()
    };
    let start = Instant::now();
    let reports = graspability_report::scan_candidates(&[&arm7, &arm10], &cfg)?;
    let scan_s = start.elapsed().as_secs_f64();
    let choice = graspability_report::choose_embodied(&reports, MIN_ZONE_POINTS);
    print_table(&reports);
    println!();
    match &choice {
        Some(c) => print_choice(c),
        None => println!("- no line has opposite end zones of {MIN_ZONE_POINTS} points or more"),
    }
    graspability_report::graspability_svg(&reports, &svg)?;
    let json_path = svg.with_extension("json");
    let json = serde_json::to_string_pretty(&Output {
        config: &cfg,
        min_zone_points: MIN_ZONE_POINTS,
        reports: &reports,
        choice: choice.as_ref(),
    })
    .map_err(|source| ExperimentError::Json {
        path: json_path.clone(),
        source,
    })?;
    write_atomic(&json_path, json.as_bytes())?;
    println!();
    println!(
        "scan: {scan_s:.1} s for {} lines x {} points x 2 directions ({} rayon threads); wrote {} and {}",
        reports.len(),
        cfg.coordinates().len(),
        rayon::current_num_threads(),
        svg.display(),
        json_path.display()
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("graspability: {e}");
            ExitCode::FAILURE
        }
    }
}
