//! Numerical parity with the official model classes on a fixture set in the layout of
//! `shared/parity` (README there): `reduced_config.json` plus `*_weights`, `*_inputs`, `*_outputs`
//! safetensors for the point embedding, Geom-AE, SQ-VAE, SiT (velocity, timestep embedding,
//! per-block injection, Euler steps, dopri5 sample and its decode), Taubin smoothing and FPS. Sizes
//! (latent/context/query counts, widths, depths) are read from the config and tensor shapes.
//! Error metric per tensor: max |ours − reference| / max |reference| (scale-relative, so entries
//! near zero do not dominate).

use std::collections::BTreeMap;
use std::path::Path;

use burn::tensor::Tensor;

use crate::config::{split_out_key, NetsConfig};
use crate::embed::{timestep_features, PointEmbed};
use crate::error::{NetsError, Result};
use crate::fps::farthest_points;
use crate::host::{Ctx, HostTensor};
use crate::kl_ae::{JointVae, PointSet};
use crate::load::{read_host_tensors, Precision, SpecList, Weights};
use crate::sampler::{dopri5, fixed};
use crate::sit::{PreparedCondition, Sit, SitCondition};
use crate::taubin::{gaussian_weights, knn, taubin_smooth, TaubinParams};

/// Tolerance of single forward passes.
pub const TOL_FORWARD: f64 = 1e-4;
/// Tolerance of results of the adaptive dopri5 trajectory.
pub const TOL_DOPRI5: f64 = 1e-3;

/// One compared tensor.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ParityEntry {
    /// Fixture group (`geom_ae`, `sqvae`, `sqdiffuse`, ...).
    pub group: String,
    /// Tensor name in the outputs file.
    pub name: String,
    /// Shape of the reference.
    pub shape: Vec<usize>,
    /// max |ours − ref| / max |ref| (NaN when the shapes differ or the group failed).
    pub max_rel: f64,
    /// max |ours − ref|.
    pub max_abs: f64,
    /// Tolerance applied to `max_rel`.
    pub tol: f64,
    /// Within tolerance.
    pub pass: bool,
    /// Extra information (shape mismatch, failure reason, solver statistics).
    pub note: String,
}

/// The outcome of a parity run.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ParityReport {
    /// Backend the run used.
    pub backend: String,
    /// Every comparison.
    pub entries: Vec<ParityEntry>,
}

impl ParityReport {
    /// True when every entry is within tolerance (and there is at least one).
    pub fn passed(&self) -> bool {
        !self.entries.is_empty() && self.entries.iter().all(|e| e.pass)
    }

    /// Entry by group and name.
    pub fn get(&self, group: &str, name: &str) -> Option<&ParityEntry> {
        self.entries.iter().find(|e| e.group == group && e.name == name)
    }
}

/// A fixture set: file name → bytes.
#[derive(Debug, Clone, Default)]
pub struct Fixtures {
    /// The files, keyed by file name (`geom_ae_weights.safetensors`, `reduced_config.json`, ...).
    pub files: BTreeMap<String, Vec<u8>>,
}

impl Fixtures {
    /// Reads the `*.safetensors` files and `reduced_config.json` of a directory.
    pub fn from_dir(dir: &Path) -> Result<Self> {
        let io = |p: &Path, e| NetsError::Io { path: p.display().to_string(), source: e };
        let mut files = BTreeMap::new();
        for entry in std::fs::read_dir(dir).map_err(|e| io(dir, e))? {
            let entry = entry.map_err(|e| io(dir, e))?;
            let name = entry.file_name().to_string_lossy().to_string();
            if name.ends_with(".safetensors") || name == "reduced_config.json" {
                let p = entry.path();
                files.insert(name, std::fs::read(&p).map_err(|e| io(&p, e))?);
            }
        }
        if !files.contains_key("reduced_config.json") {
            return Err(NetsError::Config(format!("{} has no reduced_config.json", dir.display())));
        }
        Ok(Self { files })
    }

    fn bytes(&self, name: &str) -> Result<&[u8]> {
        self.files
            .get(name)
            .map(Vec::as_slice)
            .ok_or_else(|| NetsError::MissingTensor(format!("fixture file {name}")))
    }

    fn tensors(&self, name: &str) -> Result<Tensors> {
        let (t, meta) = read_host_tensors(self.bytes(name)?)?;
        Ok(Tensors { file: name.to_string(), t, meta })
    }

    /// The parsed `reduced_config.json`.
    pub fn config(&self) -> Result<NetsConfig> {
        let text = std::str::from_utf8(self.bytes("reduced_config.json")?)
            .map_err(|e| NetsError::Config(format!("reduced_config.json: {e}")))?;
        NetsConfig::from_json("reduced", text)
    }
}

struct Tensors {
    file: String,
    t: BTreeMap<String, HostTensor>,
    meta: BTreeMap<String, String>,
}

impl Tensors {
    fn get(&self, k: &str) -> Result<&HostTensor> {
        self.t.get(k).ok_or_else(|| NetsError::MissingTensor(format!("{k} in {}", self.file)))
    }

    fn up<const D: usize>(&self, ctx: &Ctx, k: &str) -> Result<Tensor<D>> {
        ctx.upload(k, self.get(k)?)
    }

    /// The latent and context set sizes from the `xyz_fps_{n}` names (smaller = latents).
    fn fps_sizes(&self) -> Result<(usize, usize)> {
        let mut sizes: Vec<usize> = self
            .t
            .keys()
            .filter_map(|k| k.strip_prefix("xyz_fps_"))
            .filter_map(|s| s.parse().ok())
            .collect();
        sizes.sort_unstable();
        match sizes.as_slice() {
            [a, b] => Ok((*a, *b)),
            _ => Err(NetsError::Config(format!(
                "{}: expected two xyz_fps_<n> sets, found {sizes:?}",
                self.file
            ))),
        }
    }

    fn point_set(&self, ctx: &Ctx, n: usize, keys: &[String]) -> Result<PointSet> {
        let mut features = BTreeMap::new();
        for k in keys {
            features.insert(k.clone(), self.up::<3>(ctx, &format!("{k}_fps_{n}"))?);
        }
        Ok(PointSet { xyz: self.up(ctx, &format!("xyz_fps_{n}"))?, features })
    }
}

struct Run<'a> {
    ctx: &'a Ctx,
    entries: Vec<ParityEntry>,
}

/// Scale-relative and absolute max error.
pub fn compare(ours: &HostTensor, reference: &HostTensor) -> Option<(f64, f64)> {
    if ours.shape != reference.shape {
        return None;
    }
    let scale = reference.data.iter().fold(0.0f64, |m, v| m.max((*v as f64).abs()));
    let abs = ours.data.iter().zip(&reference.data).fold(0.0f64, |m, (a, b)| {
        let d = (*a as f64 - *b as f64).abs();
        if d.is_nan() {
            f64::INFINITY
        } else {
            m.max(d)
        }
    });
    Some((if scale > 0.0 { abs / scale } else { abs }, abs))
}

impl Run<'_> {
    fn record(
        &mut self,
        group: &str,
        name: &str,
        ours: HostTensor,
        reference: &HostTensor,
        tol: f64,
        note: String,
    ) {
        let (max_rel, max_abs, note) = match compare(&ours, reference) {
            Some((r, a)) => (r, a, note),
            None => (
                f64::NAN,
                f64::NAN,
                format!("shape {:?} vs reference {:?}", ours.shape, reference.shape),
            ),
        };
        // Exact entries (tolerance 0: indices) stay exact under every precision.
        let tol = if tol > 0.0 { tol.max(precision_tolerance(self.ctx.precision)) } else { tol };
        self.entries.push(ParityEntry {
            group: group.into(),
            name: name.into(),
            shape: reference.shape.clone(),
            pass: max_rel <= tol,
            max_rel,
            max_abs,
            tol,
            note,
        });
    }

    fn cmp<const D: usize>(
        &mut self,
        group: &str,
        name: &str,
        ours: Tensor<D>,
        out: &Tensors,
        tol: f64,
    ) -> Result<()> {
        let r = out.get(name)?;
        self.record(group, name, HostTensor::from_tensor(ours)?, r, tol, String::new());
        Ok(())
    }

    fn fail(&mut self, group: &str, err: NetsError) {
        self.entries.push(ParityEntry {
            group: group.into(),
            name: "(group)".into(),
            shape: vec![],
            max_rel: f64::NAN,
            max_abs: f64::NAN,
            tol: 0.0,
            pass: false,
            note: err.to_string(),
        });
    }

    fn weights(&self, fx: &Fixtures, file: &str, specs: &SpecList) -> Result<Weights> {
        Weights::from_bytes(fx.bytes(file)?, specs, self.ctx.precision, self.ctx)
    }
}

/// The smallest relative tolerance a float tensor is held to under `precision`. f16 storage
/// rounds each weight by up to 2⁻¹¹ ≈ 4.9e-4 of its value; through the networks' depth that
/// moved the shared fixtures' outputs by at most 6.2e-3 (the CDF decoded from our dopri5
/// trajectory; wgpu on lavapipe, f16 weights), so 1e-2: above the measured worst, and a tenth
/// of the extractor's wall threshold on the CDF (0.1), which the fields are read against.
/// All-f16 runs are held to the same bound and miss it (1.1e-2 on the decoded offsets, and
/// dopri5 stops: its error estimate never falls below the tolerances).
pub fn precision_tolerance(precision: Precision) -> f64 {
    match precision {
        Precision::F32 => 0.0,
        Precision::F16Weights | Precision::F16 => 1e-2,
    }
}

/// Runs every parity group of a fixture set on `ctx`; a group whose files are missing or whose
/// computation fails shows up as a failed entry (the run itself fails only on an unreadable config).
pub fn run_parity(fx: &Fixtures, ctx: &Ctx, backend: &str) -> Result<ParityReport> {
    let cfg = fx.config()?;
    let mut run = Run { ctx, entries: Vec::new() };
    type Group = fn(&mut Run, &Fixtures, &NetsConfig) -> Result<()>;
    let groups: [(&str, Group); 6] = [
        ("point_embed", point_embed_group),
        ("geom_ae", geom_ae_group),
        ("sqvae", sqvae_group),
        ("sqdiffuse", sqdiffuse_group),
        ("taubin", taubin_group),
        ("fps", fps_group),
    ];
    for (name, g) in groups {
        if let Err(e) = g(&mut run, fx, &cfg) {
            run.fail(name, e);
        }
    }
    Ok(ParityReport { backend: backend.into(), entries: run.entries })
}

fn point_embed_group(run: &mut Run, fx: &Fixtures, _cfg: &NetsConfig) -> Result<()> {
    let text = std::str::from_utf8(fx.bytes("reduced_config.json")?)
        .map_err(|e| NetsError::Config(e.to_string()))?;
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| NetsError::Config(e.to_string()))?;
    let pe =
        v.get("point_embed").ok_or_else(|| NetsError::Config("missing `point_embed`".into()))?;
    let dim = pe
        .get("dim")
        .and_then(|d| d.as_u64())
        .ok_or_else(|| NetsError::Config("point_embed.dim".into()))? as usize;
    let mut keys: Vec<String> = pe
        .get("in_keys_list")
        .and_then(|l| l.as_array())
        .map(|l| l.iter().filter_map(|s| s.as_str().map(String::from)).collect())
        .unwrap_or_default();
    keys.sort();
    let mut specs = SpecList::default();
    PointEmbed::spec(&mut specs, "", dim, &keys)?;
    let mut w = run.weights(fx, "point_embed_weights.safetensors", &specs)?;
    let pe = PointEmbed::take(&mut w, "", &keys)?;
    w.finish()?;
    let inp = fx.tensors("point_embed_inputs.safetensors")?;
    let out = fx.tensors("point_embed_outputs.safetensors")?;
    let xyz: Tensor<3> = inp.up(run.ctx, "xyz")?;
    let feats = keys.iter().map(|k| inp.up::<3>(run.ctx, k)).collect::<Result<Vec<_>>>()?;
    run.cmp("point_embed", "forward", pe.forward(xyz.clone(), feats)?, &out, TOL_FORWARD)?;
    run.cmp("point_embed", "query", pe.query(xyz), &out, TOL_FORWARD)
}

fn geom_ae_group(run: &mut Run, fx: &Fixtures, cfg: &NetsConfig) -> Result<()> {
    let g = "geom_ae";
    let jc = &cfg.geom_ae;
    let vae = JointVae::from_weights(
        run.weights(fx, "geom_ae_weights.safetensors", &JointVae::spec(jc)?)?,
        jc,
    )?;
    let inp = fx.tensors("geom_ae_inputs.safetensors")?;
    let out = fx.tensors("geom_ae_outputs.safetensors")?;
    let (n, m) = inp.fps_sizes()?;
    let keys = &jc.cond.in_keys;
    let fps = inp.point_set(run.ctx, n, keys)?;
    let kv = inp.point_set(run.ctx, m, keys)?;
    let ae = &vae.cond;
    run.cmp(g, "fps_embed", ae.embed_set(&fps)?, &out, TOL_FORWARD)?;
    run.cmp(g, "pc_embed", ae.embed_set(&kv)?, &out, TOL_FORWARD)?;
    let post = ae.encode(&fps, &kv, None)?;
    run.cmp(g, "mean", post.mean.clone(), &out, TOL_FORWARD)?;
    run.cmp(g, "logvar_clamped", post.logvar.clone(), &out, TOL_FORWARD)?;
    run.cmp(g, "latent_mode", post.mode(), &out, TOL_FORWARD)?;
    run.cmp(g, "kl", post.kl(), &out, TOL_FORWARD)?;
    run.cmp(g, "last_features", ae.last_features(post.mode()), &out, TOL_FORWARD)?;
    run.cmp(g, "last_features_normed", ae.last_features_and_norm(post.mode()), &out, TOL_FORWARD)?;
    let sets = query_sets(run.ctx, &inp, &jc.cond.out_keys)?;
    for (k, t) in ae.decode(post.mode(), &sets)? {
        run.cmp(g, &k, t, &out, TOL_FORWARD)?;
    }
    Ok(())
}

/// Query sets the outputs need, read from an inputs file.
fn query_sets(
    ctx: &Ctx,
    inp: &Tensors,
    out_keys: &[String],
) -> Result<BTreeMap<String, Tensor<3>>> {
    let mut sets = BTreeMap::new();
    for k in out_keys {
        let set = split_out_key(k).1;
        if !sets.contains_key(set) {
            sets.insert(set.to_string(), inp.up::<3>(ctx, set)?);
        }
    }
    Ok(sets)
}

fn sqvae_group(run: &mut Run, fx: &Fixtures, cfg: &NetsConfig) -> Result<()> {
    let g = "sqvae";
    let jc = &cfg.sqvae;
    let vae = JointVae::from_weights(
        run.weights(fx, "sqvae_weights.safetensors", &JointVae::spec(jc)?)?,
        jc,
    )?;
    let lat = vae
        .latent
        .as_ref()
        .ok_or_else(|| NetsError::Config("sqvae_geomae has no latent_vae".into()))?;
    let inp = fx.tensors("sqvae_inputs.safetensors")?;
    let out = fx.tensors("sqvae_outputs.safetensors")?;
    if let Some(order) = inp.meta.get("feature_key_order_in_point_embed") {
        let ours = lat.point_embed().feature_keys().join(",");
        if &ours != order {
            return Err(NetsError::Config(format!(
                "feature order {ours} differs from the fixture's {order}"
            )));
        }
    }
    let (n, m) = inp.fps_sizes()?;
    let cond_fps = inp.point_set(run.ctx, n, &jc.cond.in_keys)?;
    let cond_kv = inp.point_set(run.ctx, m, &jc.cond.in_keys)?;
    let (cpost, code) = vae.geometry_code(&cond_fps, &cond_kv)?;
    run.cmp(g, "cond_latent_mode", cpost.mode(), &out, TOL_FORWARD)?;
    run.cmp(g, "cond_last_feature_normed", code.clone(), &out, TOL_FORWARD)?;
    let fps = inp.point_set(run.ctx, n, &lat.cfg.in_keys)?;
    let kv = inp.point_set(run.ctx, m, &lat.cfg.in_keys)?;
    run.cmp(g, "fps_point_embed", lat.embed_set(&fps)?, &out, TOL_FORWARD)?;
    run.cmp(g, "fps_queries", lat.latent_queries(&fps, Some(code.clone()))?, &out, TOL_FORWARD)?;
    run.cmp(g, "pc_embed", lat.embed_set(&kv)?, &out, TOL_FORWARD)?;
    let post = lat.encode(&fps, &kv, Some(code))?;
    run.cmp(g, "mean", post.mean.clone(), &out, TOL_FORWARD)?;
    run.cmp(g, "logvar_clamped", post.logvar.clone(), &out, TOL_FORWARD)?;
    run.cmp(g, "latent_mode", post.mode(), &out, TOL_FORWARD)?;
    run.cmp(g, "kl", post.kl(), &out, TOL_FORWARD)?;
    run.cmp(g, "dec_last_features", lat.last_features(post.mode()), &out, TOL_FORWARD)?;
    let sets = query_sets(run.ctx, &inp, &jc.cond.out_keys)?;
    for (k, t) in vae.cond.decode(cpost.mode(), &sets)? {
        run.cmp(g, &format!("out_cond_{k}"), t, &out, TOL_FORWARD)?;
    }
    let sets = query_sets(run.ctx, &inp, &lat.cfg.out_keys)?;
    for (k, t) in lat.decode(post.mode(), &sets)? {
        run.cmp(g, &format!("out_{k}"), t, &out, TOL_FORWARD)?;
    }
    Ok(())
}

/// 6-D Taubin points [B, N, 6] = xyz ⊕ w·normal from host tensors [B, N, 3].
fn points6_host(xyz: &HostTensor, normal: &HostTensor, w: f32) -> Result<HostTensor> {
    if xyz.shape != normal.shape || xyz.shape.last() != Some(&3) {
        return Err(NetsError::Shape {
            name: "xyz/normal".into(),
            got: normal.shape.clone(),
            expected: format!("{:?}", xyz.shape),
        });
    }
    let mut data = Vec::with_capacity(xyz.len() * 2);
    for (p, n) in xyz.data.chunks_exact(3).zip(normal.data.chunks_exact(3)) {
        data.extend_from_slice(p);
        data.extend(n.iter().map(|v| v * w));
    }
    let mut shape = xyz.shape.clone();
    *shape.last_mut().unwrap_or(&mut 0) = 6;
    HostTensor::new(shape, data)
}

/// SQ-Diffuse: the SiT's forward pass and embeddings, the Taubin-smoothed initial noise, Euler and
/// dopri5 trajectories, and the SQ-VAE decode of the sampled latent.
fn sqdiffuse_group(run: &mut Run, fx: &Fixtures, cfg: &NetsConfig) -> Result<()> {
    let ctx = run.ctx;
    let sit = Sit::from_weights(
        run.weights(fx, "sqdiffuse_weights.safetensors", &Sit::spec(&cfg.sit)?)?,
        &cfg.sit,
        ctx,
    )?;
    let inp = fx.tensors("sqdiffuse_inputs.safetensors")?;
    let out = fx.tensors("sqdiffuse_outputs.safetensors")?;
    let n = inp.get("cond_code")?.shape.get(1).copied().unwrap_or(0);
    let cond = SitCondition {
        code: inp.up(ctx, "cond_code")?,
        xyz: inp.up(ctx, &format!("xyz_fps_{n}"))?,
        normal: inp.up(ctx, &format!("normal_fps_{n}"))?,
    };
    let prep = sit.prepare(&cond)?;
    let b = inp.get("x_t")?.shape.first().copied().unwrap_or(0);
    let sit = SitUnderTest { sit: &sit, cond: &cond, prep: &prep, batch: b };
    sit_forward_parity(run, &sit, &inp, &out, cfg)?;
    let x0 = noise_and_euler_parity(run, &sit, &inp, &out, n)?;
    dopri5_and_decode_parity(run, fx, &sit, x0, &inp, &out, cfg)
}

/// The SiT of the parity run, with its condition prepared once.
struct SitUnderTest<'a> {
    sit: &'a Sit,
    cond: &'a SitCondition,
    prep: &'a PreparedCondition,
    batch: usize,
}

impl SitUnderTest<'_> {
    /// The velocity at `x` and time `t` (every batch row at the same time).
    fn velocity(&self, ctx: &Ctx, x: &Tensor<3>, t: f64) -> Result<Tensor<3>> {
        self.sit.forward(
            x.clone(),
            ctx.tensor(vec![t as f32; self.batch], vec![self.batch]),
            self.prep,
        )
    }
}

/// The velocity, the time features and embedding, and block 0's injection.
fn sit_forward_parity(
    run: &mut Run,
    s: &SitUnderTest,
    inp: &Tensors,
    out: &Tensors,
    cfg: &NetsConfig,
) -> Result<()> {
    let (g, ctx, sit, prep, cond) = ("sqdiffuse", run.ctx, s.sit, s.prep, s.cond);
    let x_t: Tensor<3> = inp.up(ctx, "x_t")?;
    run.cmp(g, "velocity", sit.forward(x_t, inp.up(ctx, "t")?, prep)?, out, TOL_FORWARD)?;
    let t_list: Tensor<1> = inp.up(ctx, "t_list")?;
    run.cmp(
        g,
        "t_freq",
        timestep_features(ctx, t_list.clone(), cfg.sit.freq_dim),
        out,
        TOL_FORWARD,
    )?;
    run.cmp(g, "t_emb", sit.time_embedding(t_list), out, TOL_FORWARD)?;
    if let Some(inj) = sit.injection(0, cond)? {
        run.cmp(g, "pe_block0", inj, out, TOL_FORWARD)?;
    }
    Ok(())
}

/// The Taubin-smoothed initial noise and a fixed-step Euler trajectory; returns the reference
/// smoothed noise, which the dopri5 run starts from.
fn noise_and_euler_parity(
    run: &mut Run,
    s: &SitUnderTest,
    inp: &Tensors,
    out: &Tensors,
    n: usize,
) -> Result<Tensor<3>> {
    let (g, ctx) = ("sqdiffuse", run.ctx);
    // Initial noise: Taubin smoothing over xyz ⊕ 0.1·normal.
    let tp = TaubinParams::default();
    let pts = points6_host(
        inp.get(&format!("xyz_fps_{n}"))?,
        inp.get(&format!("normal_fps_{n}"))?,
        tp.normal_weight,
    )?;
    let smoothed = taubin_smooth(&pts, inp.get("noise_seed0")?, &tp)?;
    run.record(
        g,
        "noise_taubin",
        smoothed.clone(),
        out.get("noise_taubin")?,
        TOL_FORWARD,
        String::new(),
    );
    // Fixed-step Euler from the reference smoothed noise (isolates the integrator from Taubin).
    let x0: Tensor<3> = out.up(ctx, "noise_taubin")?;
    let ts = out.get("euler_ts")?;
    let steps = ts.len().saturating_sub(1);
    let mut velocity = |x: &Tensor<3>, t: f64| s.velocity(ctx, x, t);
    let (_, _, traj) = fixed(&mut velocity, x0.clone(), 0.0, 1.0, steps, false)?;
    let our_ts: Vec<f32> =
        (0..=steps).map(|i| crate::sampler::linspace_at(0.0, 1.0, steps + 1, i) as f32).collect();
    run.record(
        g,
        "euler_ts",
        HostTensor::new(vec![steps + 1], our_ts)?,
        ts,
        TOL_FORWARD,
        String::new(),
    );
    let mut vs = Vec::with_capacity(steps);
    for (i, x) in traj.iter().take(steps).enumerate() {
        vs.push(velocity(x, ts.data[i] as f64)?.unsqueeze_dim::<4>(0));
    }
    run.cmp(
        g,
        "euler_x",
        Tensor::cat(traj.into_iter().map(|x| x.unsqueeze_dim::<4>(0)).collect(), 0),
        out,
        TOL_FORWARD,
    )?;
    run.cmp(g, "euler_v", Tensor::cat(vs, 0), out, TOL_FORWARD)?;
    Ok(x0)
}

/// dopri5 from the smoothed noise `x0` (the published sampler), the target statistics, and the
/// SQ-VAE decode of the reference latent (decoder parity) and of ours (end to end).
fn dopri5_and_decode_parity(
    run: &mut Run,
    fx: &Fixtures,
    s: &SitUnderTest,
    x0: Tensor<3>,
    inp: &Tensors,
    out: &Tensors,
    cfg: &NetsConfig,
) -> Result<()> {
    let (g, ctx) = ("sqdiffuse", run.ctx);
    let mut velocity = |x: &Tensor<3>, t: f64| s.velocity(ctx, x, t);
    // The published sampler: dopri5 from the smoothed noise, then denormalise.
    let (x1, st) = dopri5(&mut velocity, x0, 0.0, 1.0, 1e-6, 1e-3, 100_000)?;
    let lat = s.sit.denormalize(x1);
    let r = out.get("dopri5_latent_denorm")?;
    run.record(
        g,
        "dopri5_latent_denorm",
        HostTensor::from_tensor(lat.clone())?,
        r,
        TOL_DOPRI5,
        format!(
            "{} evaluations, {} accepted / {} rejected steps",
            st.evaluations, st.accepted, st.rejected
        ),
    );
    let mu = HostTensor::new(vec![cfg.sit.target_mu.len()], cfg.sit.target_mu.clone())?;
    let sd = HostTensor::new(vec![cfg.sit.target_std.len()], cfg.sit.target_std.clone())?;
    run.record(g, "target_mu", mu, out.get("target_mu")?, TOL_FORWARD, "config vs fixture".into());
    run.record(
        g,
        "target_std",
        sd,
        out.get("target_std")?,
        TOL_FORWARD,
        "config vs fixture".into(),
    );
    // Decode with the SQ-VAE decoder: the reference latent (decoder parity) and ours (end to end).
    let jc = &cfg.sqvae;
    let vae = JointVae::from_weights(
        run.weights(fx, "sqvae_weights.safetensors", &JointVae::spec(jc)?)?,
        jc,
    )?;
    let dec = vae.latent.as_ref().ok_or_else(|| NetsError::Config("no latent_vae".into()))?;
    let sets = query_sets(ctx, inp, &dec.cfg.out_keys)?;
    let ref_lat: Tensor<3> = out.up(ctx, "dopri5_latent_denorm")?;
    for (k, t) in dec.decode(ref_lat, &sets)? {
        run.cmp(g, &format!("decoded_{k}"), t, out, TOL_FORWARD)?;
    }
    for (k, t) in dec.decode(lat, &sets)? {
        let name = format!("decoded_{k}");
        let r = out.get(&name)?;
        run.record(
            g,
            &format!("{name} (from our dopri5)"),
            HostTensor::from_tensor(t)?,
            r,
            TOL_DOPRI5,
            String::new(),
        );
    }
    Ok(())
}

fn taubin_group(run: &mut Run, fx: &Fixtures, _cfg: &NetsConfig) -> Result<()> {
    let g = "taubin";
    let inp = fx.tensors("taubin_inputs.safetensors")?;
    let out = fx.tensors("taubin_outputs.safetensors")?;
    let meta = |k: &str, d: f64| inp.meta.get(k).and_then(|v| v.parse::<f64>().ok()).unwrap_or(d);
    let p = TaubinParams {
        k: meta("k", 32.0) as usize,
        ring_size: meta("ring_size", 2.0) as f32,
        iterations: meta("smooth_iter", 10.0) as usize,
        normal_weight: meta("normal_weight", 0.1) as f32,
    };
    let pts = inp.get("pts6")?;
    let noise = inp.get("noise_in")?;
    run.record(
        g,
        "noise_out",
        taubin_smooth(pts, noise, &p)?,
        out.get("noise_out")?,
        TOL_FORWARD,
        String::new(),
    );
    let one = TaubinParams { iterations: 1, ..p };
    run.record(
        g,
        "noise_out_1iter",
        taubin_smooth(pts, noise, &one)?,
        out.get("noise_out_1iter")?,
        TOL_FORWARD,
        String::new(),
    );
    // k-NN tables of the first batch element.
    let n = pts.shape.get(pts.shape.len().saturating_sub(2)).copied().unwrap_or(0);
    let p6: Vec<[f32; 6]> =
        pts.data[..n * 6].chunks_exact(6).map(|r| [r[0], r[1], r[2], r[3], r[4], r[5]]).collect();
    let nn = knn(&p6, p.k);
    let shape = vec![1, n, nn.k];
    let idx_ref = out.get("knn_indices")?;
    let idx = HostTensor::new(shape.clone(), nn.indices.iter().map(|i| *i as f32).collect())?;
    let mismatched = idx.data.iter().zip(&idx_ref.data).filter(|(a, b)| a != b).count();
    run.record(g, "knn_indices", idx, idx_ref, 0.0, format!("{mismatched} differing indices"));
    run.record(
        g,
        "knn_sq_dist",
        HostTensor::new(shape.clone(), nn.sq_dist.clone())?,
        out.get("knn_sq_dist")?,
        TOL_FORWARD,
        String::new(),
    );
    let w = gaussian_weights(&nn, p.ring_size);
    run.record(
        g,
        "knn_weights",
        HostTensor::new(shape, w.clone())?,
        out.get("knn_weights")?,
        TOL_FORWARD,
        String::new(),
    );
    Ok(())
}

fn fps_group(run: &mut Run, fx: &Fixtures, _cfg: &NetsConfig) -> Result<()> {
    let f = fx.tensors("fps_reference.safetensors")?;
    let pts: Vec<[f32; 3]> =
        f.get("points_all")?.data.chunks_exact(3).map(|r| [r[0], r[1], r[2]]).collect();
    let names: Vec<String> = f.t.keys().filter(|k| k.starts_with("fps_idx_")).cloned().collect();
    for name in names {
        let r = f.get(&name)?;
        let ours = farthest_points(&pts, r.len());
        let h = HostTensor::new(r.shape.clone(), ours.iter().map(|i| *i as f32).collect())?;
        let mismatched = h.data.iter().zip(&r.data).filter(|(a, b)| a != b).count();
        run.record("fps", &name, h, r, 0.0, format!("{mismatched} differing indices"));
    }
    Ok(())
}
