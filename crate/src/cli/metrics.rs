//! `squadgen metrics MESH [--reference TRI_MESH] [--layout-mode] [--json] [--charts-out F.ply]`:
//! the paper's section 8 layout metrics (S_l, N_c, N_I, SJ, d_h) with QuadQuality's conventions.
//! Argument parsing and printing only; the work is in `squadgen::metrics`.

use super::input::{read_repaired, read_surface, RepairArgs};
use super::{print_json, UserError};
use squadgen::io::{write_atomically, write_ply, MeshAttributes};
use squadgen::mesh::ReportWithRepairs;
use squadgen::metrics::{analyze, ComplexMode, ComponentMetrics, MetricsOptions};
use std::path::PathBuf;
use std::process::ExitCode;

/// Arguments of `squadgen metrics`.
#[derive(clap::Args, Debug)]
pub struct MetricsArgs {
    /// Quad or quad-dominant mesh file (.obj, .ply, .stl, .off, .gltf, .glb).
    pub mesh: PathBuf,
    /// Reference triangle mesh for the symmetric Hausdorff distance (in units of its
    /// bounding-box diagonal).
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Count charts of the layout base complex (separatrices, sharp loops, extra loops until
    /// every chart is a 4-sided disk) instead of QuadQuality's NumOfComplex.
    #[arg(long)]
    pub layout_mode: bool,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the measured mesh as binary PLY with per-face `chart` id and a chart colour.
    #[arg(long, value_name = "FILE.ply")]
    pub charts_out: Option<PathBuf>,
    #[command(flatten)]
    pub repair: RepairArgs,
}

/// Runs `metrics`.
pub fn run(args: &MetricsArgs) -> Result<ExitCode, UserError> {
    if let Some(out) = &args.charts_out {
        let is_ply = out.extension().is_some_and(|e| e.eq_ignore_ascii_case("ply"));
        if !is_ply {
            return Err(UserError(format!(
                "{}: --charts-out writes PLY (per-face chart ids and colours): name the file .ply",
                out.display()
            )));
        }
    }
    let surface = read_repaired(&args.mesh, &args.repair)?;
    let mesh = surface.mesh;
    let at = |e: squadgen::metrics::LayoutError| UserError(format!("{}: {e}", args.mesh.display()));
    let options = MetricsOptions {
        mode: if args.layout_mode { ComplexMode::Layout } else { ComplexMode::Evaluation },
        ..MetricsOptions::default()
    };
    let reference = match &args.reference {
        None => None,
        Some(path) => Some(read_surface(path)?.triangulated().0),
    };
    let analysis = analyze(&mesh, options.mode).map_err(at)?;
    let metrics = analysis.metrics(reference.as_ref(), options.hausdorff_samples).map_err(at)?;
    if let Some(out) = &args.charts_out {
        let (chart_mesh, charts) = analysis.chart_mesh();
        let attributes = MeshAttributes {
            face_ints: vec![("chart".to_owned(), charts.iter().map(|&c| c as i32).collect())],
            face_colors: Some(charts.iter().map(|&c| chart_colour(c)).collect()),
            ..MeshAttributes::default()
        };
        let name = out.display().to_string();
        let bytes = write_ply(&name, &chart_mesh, &attributes)?;
        write_atomically(out, &bytes).map_err(|e| UserError(format!("{name}: {e}")))?;
    }
    if args.json {
        print_json(&ReportWithRepairs { report: &metrics, repairs: &surface.repairs })?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("file: {}", args.mesh.display());
    if !surface.repairs.is_empty() {
        println!("measured after repair ({} kinds of defect; see stderr)", surface.repairs.len());
    }
    println!(
        "chart mode: {}",
        if args.layout_mode { "layout (4-sided disks)" } else { "evaluation (QuadQuality)" }
    );
    print_metrics(&metrics.totals);
    match metrics.hausdorff {
        Some(d) => println!("hausdorff (ref bbox diagonals): {d:.6}"),
        None => println!("hausdorff: - (no --reference)"),
    }
    if metrics.components.len() > 1 {
        for (i, c) in metrics.components.iter().enumerate() {
            println!("\ncomponent {i}:");
            print_metrics(c);
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn print_metrics(m: &ComponentMetrics) {
    println!("faces: {} (quads {}, non-quads {})", m.faces, m.quads, m.non_quads);
    println!("irregular vertices (N_I): {}", m.irregular_vertices);
    println!("charts (N_c): {}", m.charts);
    println!(
        "S_fl {:.6}  S_el {:.6}  S_l {:.6}   (simple: no self-intersection, rotation index <= 1.1)",
        m.s_fl, m.s_el, m.s_l
    );
    println!(
        "paper variant (rotation index <= 1): S_fl {:.6}  S_el {:.6}  S_l {:.6}",
        m.paper.s_fl, m.paper.s_el, m.paper.s_l
    );
    println!("no self-intersection: faces {:.6}  edges {:.6}", m.s_fl_si, m.s_el_si);
    println!("spiral share: faces {:.6}  edges {:.6}", m.f_spiral, m.e_spiral);
    println!("scaled Jacobian: mean {:.6}  min {:.6}", m.sj_mean, m.sj_min);
}

/// A random but reproducible colour per chart (splitmix64 of the id), never too dark.
fn chart_colour(chart: u32) -> [u8; 3] {
    let mut z = (chart as u64).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^= z >> 31;
    [(z as u8) | 0x40, ((z >> 8) as u8) | 0x40, ((z >> 16) as u8) | 0x40]
}
