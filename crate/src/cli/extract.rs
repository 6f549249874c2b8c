//! `squadgen extract TRI_MESH --fields FILE(.npz|.safetensors) -o OUT [--json]`: quad layout
//! extraction (paper section 6.4) from fields given per face of TRI_MESH, as the published
//! QuadExtraction reads them (`extract_mesh.npz`: cdf, dcdf, offset, offsetc; or the same keys in
//! safetensors). TRI_MESH is used as the discretisation as is (the fields belong to its faces);
//! the work is in `squadgen::extract::pipeline`.

use super::args::{self, MAX_LEVELS, MAX_REFINED_FACES, MAX_RING_SIZE, MAX_SMOOTH};
use super::input::read_surface;
use super::{print_json, UserError};
use squadgen::extract::StageSeconds;
use squadgen::extract::{
    extract_quad_mesh_reporting, ExtractOptions, ExtractReport, FileFields, Stage,
};
use squadgen::io::{read_regular_file, write_mesh_path, MeshAttributes};
use squadgen::refine::{RefineOptions, RefineTarget};
use std::path::PathBuf;
use std::process::ExitCode;

/// Settings shared by `extract` and `roundtrip` (published QuadExtraction defaults).
#[derive(clap::Args, Debug, Clone)]
pub struct StageArgs {
    /// Vertex rings of the local-maximum seed test (QuadExtraction's --ringsize; 1 to 64).
    #[arg(long, default_value_t = 8, value_parser = args::count(1, MAX_RING_SIZE))]
    pub ring_size: usize,
    /// Faces with CDF below this are walls (QuadExtraction's -t; in [0, 1)).
    #[arg(long, default_value_t = 0.1, value_parser = args::THRESHOLD)]
    pub threshold: f64,
    /// Dihedral angle in degrees (180 = flat) at or below which edges are sharp features (-a; in
    /// (0, 180]).
    #[arg(long, default_value_t = 150.0, value_parser = args::ANGLE_DEG)]
    pub sharp_angle: f64,
    /// Refinement target: this many subdivision levels (-s; 0 writes the layout itself; at most
    /// 16). One target at most of --levels, --faces, --edge, --max-deviation; without one, the
    /// default target: --max-deviation 0.005 under --max-faces.
    #[arg(long, value_parser = args::count_u32(0, MAX_LEVELS))]
    pub levels: Option<u32>,
    /// Refinement target: about this many quads (within 10 %; 1 to 10 000 000), levels while they
    /// fit, then sheet splits where the surface is farthest.
    #[arg(long, conflicts_with_all = ["levels", "edge", "max_deviation"], value_parser = args::count(1, MAX_REFINED_FACES))]
    pub faces: Option<usize>,
    /// Refinement target: mean edge length at or below this, in mesh units (0.05) or as a
    /// percentage of the bounding-box diagonal (1%).
    #[arg(long, conflicts_with_all = ["levels", "max_deviation"], value_parser = args::Length::parse)]
    pub edge: Option<args::Length>,
    /// Refinement target: symmetric Hausdorff distance to the surface at or below this, in
    /// bounding-box diagonals (0.002 = 0.2 %; in (0, 1]).
    #[arg(long, conflicts_with = "levels", value_parser = args::FRACTION)]
    pub max_deviation: Option<f64>,
    /// Smoothing rounds per refinement level (-r; 0 to 1000).
    #[arg(long, default_value_t = 15, value_parser = args::count_u32(0, MAX_SMOOTH))]
    pub smooth: u32,
    /// The hard cap of every target: no level or sheet split is done that would give more faces
    /// than this (1 to 10 000 000).
    #[arg(long, default_value_t = 20_000, value_parser = args::count(1, MAX_REFINED_FACES))]
    pub max_faces: usize,
    /// Print each stage to stderr as it starts (the default when stderr is a terminal).
    #[arg(long, conflicts_with = "quiet")]
    pub progress: bool,
    /// Print no stage lines.
    #[arg(long)]
    pub quiet: bool,
}

/// Stage lines on stderr, with the seconds since the command began: remeshing a large mesh
/// takes a minute, and a command that prints nothing for that long looks hung.
pub struct StageLog {
    start: std::time::Instant,
    enabled: bool,
}

impl StageLog {
    /// Prints a stage (a pipeline [`Stage`], or one of the command's own) when enabled.
    pub fn line(&self, what: impl std::fmt::Display) {
        if self.enabled {
            eprintln!("squadgen: {:6.1} s  {what}", self.start.elapsed().as_secs_f64());
        }
    }
}

impl StageArgs {
    /// The stage log these arguments ask for (`--progress`, `--quiet`, else whether stderr is a
    /// terminal).
    pub fn stage_log(&self) -> StageLog {
        use std::io::IsTerminal;
        let enabled = self.progress || (!self.quiet && std::io::stderr().is_terminal());
        StageLog { start: std::time::Instant::now(), enabled }
    }

    /// The refinement target these arguments ask for; `diagonal` (the input's bounding-box
    /// diagonal) turns a percentage `--edge` into mesh units.
    pub fn target(&self, diagonal: f64) -> RefineTarget {
        // At most one is given (clap checks the conflicts).
        match (self.levels, self.faces, self.edge, self.max_deviation) {
            (Some(n), ..) => RefineTarget::Levels(n),
            (_, Some(n), ..) => RefineTarget::Faces(n),
            (_, _, Some(l), _) => RefineTarget::EdgeLength(l.resolve(diagonal)),
            (.., Some(d)) => RefineTarget::MaxDeviation(d),
            _ => RefineOptions::default().target,
        }
    }

    /// The extraction options these arguments describe for an input whose bounding-box
    /// diagonal is `diagonal` (remeshing left to the caller); the values were range-checked when
    /// parsed ([`super::args`]).
    pub fn options(&self, diagonal: f64) -> ExtractOptions {
        let mut o = ExtractOptions::default();
        o.cluster.ring_size = self.ring_size;
        o.cluster.threshold = self.threshold;
        o.sharp_angle_deg = self.sharp_angle;
        let target = self.target(diagonal);
        o.refine = (target != RefineTarget::Levels(0)).then(|| RefineOptions {
            target,
            smoothing_iterations: self.smooth,
            max_faces: self.max_faces,
            ..Default::default()
        });
        o
    }
}

/// The bounding-box diagonal of `positions` (0 without any).
pub fn diagonal(positions: &[glam::DVec3]) -> f64 {
    squadgen::mesh::bounding_box(positions).map_or(0.0, |(lo, hi)| (hi - lo).length())
}

/// Arguments of `squadgen extract`.
#[derive(clap::Args, Debug)]
pub struct ExtractArgs {
    /// Triangle mesh the fields were computed on (.obj, .ply, .stl, .off, .gltf, .glb).
    mesh: PathBuf,
    /// Per-face fields: .npz (the published extract_mesh.npz) or .safetensors with the same keys.
    #[arg(long)]
    fields: PathBuf,
    /// Output quad mesh (.obj or .ply; format from the extension).
    #[arg(short, long)]
    output: PathBuf,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    stages: StageArgs,
}

/// Runs `extract`.
pub fn run(args: &ExtractArgs) -> Result<ExitCode, UserError> {
    let poly = read_surface(&args.mesh)?;
    let options = args.stages.options(diagonal(&poly.positions));
    let at = |e: &dyn std::fmt::Display| UserError(format!("{}: {e}", args.mesh.display()));
    if !poly.is_all_triangle() {
        return Err(at(&"not a triangle mesh (the fields are read per triangle)"));
    }
    let (tri, _) = poly.triangulated();
    let bytes = read_regular_file(&args.fields)?;
    let fat =
        |e: squadgen::extract::ExtractError| UserError(format!("{}: {e}", args.fields.display()));
    let name =
        args.fields.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let fields =
        FileFields::from_named_bytes(&name, &bytes, tri.num_triangles(), tri.num_vertices())
            .map_err(fat)?;
    let options = ExtractOptions { discretize: None, ..options };
    let log = args.stages.stage_log();
    let (x, densify) =
        extract_with_retries(&tri, &fields, &options, &|stage: Stage| log.line(stage))
            .map_err(|e| at(&e))?;
    // Measured before writing, so a report that fails leaves no output behind.
    let out = ExtractReport::new(&tri, &x).map_err(|e| at(&e))?;
    write_mesh_path(&args.output, &x.mesh, &MeshAttributes::default())?;
    if args.json {
        print_json(&out)?;
        return Ok(ExitCode::SUCCESS);
    }
    println!("{} + {} -> {}", args.mesh.display(), args.fields.display(), args.output.display());
    println!("  triangles           {}", out.triangles);
    println!("  clusters            {} (layout faces {})", out.clusters, out.layout_faces);
    println!(
        "  refinement levels   {} (folded charts re-placed: {})",
        out.levels, out.unfolded_charts
    );
    if densify > 0 {
        println!("  densified fields    factor {densify} (the plain fields' clusters form no polygon layout)");
    }
    let o = &out.output;
    println!("  faces               {} (quads {}, non-quads {})", o.faces, o.quads, o.non_quads);
    println!("  charts (N_c)        {}", o.charts);
    println!("  irregular (N_I)     {}", o.irregular_vertices);
    println!("  S_l                 {:.4}", o.s_l);
    println!("  hausdorff           {:.6} (input bbox diagonals)", o.hausdorff);
    print_target(&out.target, &out.reached);
    print_seconds(&out.seconds);
    Ok(ExitCode::SUCCESS)
}

/// Extraction from file fields, retried with the fields densified by factors 1 and 2 (appendix
/// A.2, with the combined priority) when the plain clusters form no polygon layout (a closed
/// cluster, two polygons on the same corners). Returns the extraction and the factor used; when
/// every attempt fails, the plain attempt's error.
fn extract_with_retries(
    tri: &squadgen::mesh::TriMesh,
    fields: &FileFields,
    options: &ExtractOptions,
    report: &dyn Fn(Stage),
) -> Result<(squadgen::extract::Extraction, u32), squadgen::extract::ExtractError> {
    use squadgen::extract::densify::{densified_options, densify_fields};
    use squadgen::extract::ExtractError;
    let first = match extract_quad_mesh_reporting(tri, fields, options, report) {
        Err(e @ ExtractError::Layout(_)) => e,
        other => return other.map(|x| (x, 0)),
    };
    let dense_options =
        ExtractOptions { cluster: densified_options(&options.cluster), ..options.clone() };
    for n in [1, 2] {
        let dense = FileFields { values: densify_fields(&fields.values, n), inv_t: fields.inv_t };
        if let Ok(x) = extract_quad_mesh_reporting(tri, &dense, &dense_options, report) {
            return Ok((x, n));
        }
    }
    Err(first)
}

/// Prints the refinement target and what was reached.
pub fn print_target(target: &RefineTarget, reached: &squadgen::extract::ReachedSummary) {
    let asked = match *target {
        RefineTarget::Levels(n) => format!("{n} levels"),
        RefineTarget::Faces(n) => format!("{n} faces"),
        RefineTarget::EdgeLength(l) => format!("mean edge {l:.6}"),
        RefineTarget::MaxDeviation(d) => format!("Hausdorff {d:.6}"),
    };
    let outcome = match (reached.met, reached.capped, reached.below_layout) {
        (true, _, _) => "met",
        (false, true, _) => "not met: stopped by --max-faces",
        (false, false, true) => {
            "not met: the layout alone has more faces (charts are never merged)"
        }
        (false, false, false) => "not met",
    };
    println!(
        "  target              {asked}: {outcome}; {} faces, mean edge {:.6}, Hausdorff {:.6}",
        reached.faces, reached.edge_length, reached.hausdorff,
    );
}

/// Prints the per-stage times.
pub fn print_seconds(s: &StageSeconds) {
    println!(
        "  seconds             remesh {:.3}  fields {:.3}  cluster {:.3}  layout {:.3}  refine {:.3}",
        s.remesh, s.fields, s.cluster, s.layout, s.refine
    );
}
