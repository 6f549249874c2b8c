//! `squadgen cdf QUAD_MESH [--samples N] [--fps N] [--seed S] [--densify N] -o OUT`: chart
//! distance fields of a quad layout (paper section 5). OUT's extension picks the output: `.ply`
//! the quad mesh with per-vertex `cdf`/`dcdf` and the red-to-blue colour map; `.csv` one row
//! per sample (the largest farthest-point subset when `--fps` is given); `.safetensors` every
//! sample under the published feature names, plus `_fps_K` subsets for each K of `--fps`.

use super::args::{self, MAX_SAMPLES};
use super::input::{read_repaired, RepairArgs};
use super::UserError;
use squadgen::cdf::densify::MAX_DENSIFY;
use squadgen::cdf::write::{to_csv, to_safetensors, vertex_attributes, ColorField};
use squadgen::cdf::{
    farthest_point_sampling, prepare_quad_mesh, ChartSplit, DEFAULT_SAMPLES,
    DEFAULT_SHARP_ANGLE_DEG,
};
use squadgen::io::{write_atomically, write_mesh_path};
use std::collections::HashMap;
use std::path::PathBuf;
use std::process::ExitCode;

/// Which field colours the PLY output.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColorArg {
    /// Colour by the CDF.
    Cdf,
    /// Colour by the DCDF.
    Dcdf,
}

/// Arguments of `squadgen cdf`.
#[derive(clap::Args, Debug)]
pub struct CdfArgs {
    /// Pure-quad manifold mesh (.obj, .ply, .off, .gltf, .glb).
    mesh: PathBuf,
    /// Output file: .ply (mesh with fields), .csv or .safetensors (samples).
    #[arg(short, long)]
    output: PathBuf,
    /// Number of area-weighted uniform random samples (CDFGen's -n; 1 to 10 000 000).
    #[arg(long, default_value_t = DEFAULT_SAMPLES, value_parser = args::count(1, MAX_SAMPLES))]
    samples: usize,
    /// Also take farthest-point subsets of these sizes (comma-separated, e.g. 1024,4096; first
    /// point = sample 0; each 1 to --samples). CSV output writes the largest subset.
    #[arg(long, value_delimiter = ',', value_parser = args::count(1, MAX_SAMPLES))]
    fps: Vec<usize>,
    /// Random seed of the sampler (CDFGen's -s).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Densification factor N of appendix A.2 (0 = none; N = 1 splits every chart into 4; at
    /// most 64).
    #[arg(long, default_value_t = 0, value_parser = args::count_u32(0, MAX_DENSIFY.into()))]
    densify: u32,
    /// Dihedral angle in degrees below which edge loops bound charts (CDFGen's -a; in (0, 180]).
    #[arg(long, default_value_t = DEFAULT_SHARP_ANGLE_DEG, value_parser = args::ANGLE_DEG)]
    sharp_angle: f64,
    /// Also split every face into quads (through edge midpoints and centroids) when the mesh has
    /// non-quad faces, instead of failing; defects are repaired without it (see --strict).
    #[arg(long)]
    repair: bool,
    #[command(flatten)]
    input_repair: RepairArgs,
    /// Field shown by the PLY output's vertex colours.
    #[arg(long, value_enum, default_value_t = ColorArg::Cdf)]
    color: ColorArg,
}

enum Output {
    Ply,
    Csv,
    Safetensors,
}

/// Runs `cdf`.
pub fn run(args: &CdfArgs) -> Result<ExitCode, UserError> {
    let out_name = args.output.display().to_string();
    let ext = args.output.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let kind = match ext.as_deref() {
        Some("ply") => Output::Ply,
        Some("csv") => Output::Csv,
        Some("safetensors") => Output::Safetensors,
        _ => {
            return Err(UserError(format!(
                "{out_name}: output must end in .ply, .csv or .safetensors"
            )))
        }
    };
    let fps_max = args.fps.iter().copied().max();
    if let Some(k) = fps_max {
        if k > args.samples {
            return Err(UserError(format!("--fps {k} is more than --samples {}", args.samples)));
        }
    }
    let file = args.mesh.display().to_string();
    let input = read_repaired(&args.mesh, &args.input_repair)?.mesh;
    let prepared =
        prepare_quad_mesh(&input, args.repair).map_err(|e| UserError(format!("{file}: {e}")))?;
    for line in &prepared.repairs {
        eprintln!("squadgen: {file}: {line}");
    }
    let mesh = prepared.mesh;
    let split = ChartSplit::from_quad_mesh(&mesh, args.sharp_angle)
        .map_err(|e| UserError(format!("{file}: {e}")))?;
    match kind {
        Output::Ply => {
            let color =
                if args.color == ColorArg::Cdf { ColorField::Cdf } else { ColorField::Dcdf };
            write_mesh_path(&args.output, &mesh, &vertex_attributes(&split, args.densify, color))?;
            println!(
                "{file}: {} charts; {} vertices with cdf/dcdf written to {out_name}",
                split.charts.len(),
                mesh.num_vertices()
            );
        }
        Output::Csv | Output::Safetensors => {
            let samples = split
                .sample(args.samples, args.seed, args.densify)
                .map_err(|e| UserError(format!("{file}: {e}")))?;
            let fps = match fps_max {
                Some(k) => Some(farthest_point_sampling(&samples.position, k)?),
                None => None,
            };
            let bytes = if matches!(kind, Output::Csv) {
                match &fps {
                    Some(idx) => to_csv(&samples.select(idx)).into_bytes(),
                    None => to_csv(&samples).into_bytes(),
                }
            } else {
                let meta = HashMap::from([
                    ("source".to_owned(), file.clone()),
                    ("seed".to_owned(), args.seed.to_string()),
                    ("densify".to_owned(), args.densify.to_string()),
                    ("charts".to_owned(), split.charts.len().to_string()),
                ]);
                to_safetensors(&samples, fps.as_deref().unwrap_or(&[]), &args.fps, meta)?
            };
            write_atomically(&args.output, &bytes)
                .map_err(|e| UserError(format!("{out_name}: {e}")))?;
            let rows = fps.as_ref().map_or(samples.len(), |f| f.len());
            let what = if matches!(kind, Output::Csv) {
                format!("{rows} rows")
            } else {
                format!("{} samples", samples.len())
            };
            println!("{file}: {} charts; {what} written to {out_name}", split.charts.len());
        }
    }
    Ok(ExitCode::SUCCESS)
}
