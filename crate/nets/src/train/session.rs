//! One training run of one net (paper §8, "Experimental Setup"): the trainable parameters, the
//! frozen nets it is conditioned on, the optimiser, seeded batches (step k draws the same batch
//! and noise whether or not the run was resumed), checkpoints under the official key layout that
//! the inference loaders read, and `--resume` from the last checkpoint.
//!
//! Files in the output folder:
//! - `geom_ae.safetensors` (`cond_vae.*`), `sqvae_geomae.safetensors` (`cond_vae.*` frozen +
//!   `latent_vae.*`) or `sqdiffuse.safetensors` (bare SiT keys; EMA weights when configured);
//! - `config.json`: the nets config in `reduced_config.json` form, with the latent statistics the
//!   SiT normalises by, measured on the data before its first step;
//! - `train_state.safetensors`: raw parameters, AdamW moments, EMA; its metadata holds the step
//!   and the run's settings;
//! - `loss.csv`: one row per step.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::Instant;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use squadgen_sampling::standard_normals;

use super::checkpoint::{read_safetensors, write_safetensors};
use super::data::{field_targets, surface_sets, udf_targets, Dataset, Sample};
use super::loss::{geom_ae_loss, geometry_code, sit_loss, sq_vae_loss, Loss, SurfaceSets};
use super::optim::{learning_rate, OptimConfig, Optimizer};
use super::params::Params;
use crate::config::NetsConfig;
use crate::error::{NetsError, Result};
use crate::host::{Ctx, HostTensor};
use crate::kl_ae::{JointVae, KlAutoEncoder};
use crate::load::{SpecList, Weights};
use crate::sit::{Sit, SitCondition};

/// Which net a run trains.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Net {
    /// The geometry autoencoder (`geom-ae`).
    GeomAe,
    /// The layout VAE on the frozen Geom-AE (`sq-vae`).
    SqVae,
    /// The flow model on the frozen Geom-AE and SQ-VAE (`sit`).
    Sit,
}

impl FromStr for Net {
    type Err = NetsError;
    fn from_str(s: &str) -> Result<Self> {
        match s {
            "geom-ae" => Ok(Self::GeomAe),
            "sq-vae" => Ok(Self::SqVae),
            "sit" => Ok(Self::Sit),
            other => {
                Err(NetsError::Config(format!("unknown net `{other}` (geom-ae, sq-vae, sit)")))
            }
        }
    }
}

impl Net {
    /// The checkpoint file this net's run writes (the released file names).
    pub fn checkpoint_name(self) -> &'static str {
        match self {
            Self::GeomAe => "geom_ae.safetensors",
            Self::SqVae => "sqvae_geomae.safetensors",
            Self::Sit => "sqdiffuse.safetensors",
        }
    }
}

/// Settings of one run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    /// The net.
    pub net: Net,
    /// Total optimiser steps (the cosine ends here).
    pub steps: usize,
    /// Shapes per batch.
    pub batch: usize,
    /// Latent tokens n (context set 4n).
    pub latents: usize,
    /// Geom-AE queries per shape: surface, near, box (published 2048, 1024, 1024).
    pub udf_queries: [usize; 3],
    /// SQ-VAE queries per shape (published 8192).
    pub field_queries: usize,
    /// The optimiser.
    pub optim: OptimConfig,
    /// Seed of initialisation, batches and noise.
    pub seed: u64,
}

impl TrainConfig {
    /// Published losses and optimiser settings at a batch and size for `net`; the SiT keeps its
    /// learning rate constant and averages its weights.
    pub fn new(net: Net, steps: usize, batch: usize, latents: usize, seed: u64) -> Self {
        let mut optim = OptimConfig { warmup_steps: (steps / 20).max(1), ..Default::default() };
        if net == Net::Sit {
            optim.lr_min = optim.lr;
            optim.ema_decay = Some(0.999);
        }
        Self {
            net,
            steps,
            batch,
            latents,
            udf_queries: [2048, 1024, 1024],
            field_queries: 8192,
            optim,
            seed,
        }
    }
}

/// What one step measured.
#[derive(Debug, Clone)]
pub struct StepRecord {
    /// Step index (0-based).
    pub step: usize,
    /// Total loss.
    pub loss: f64,
    /// Named parts of the loss.
    pub parts: Vec<(String, f64)>,
    /// Global gradient norm before clipping.
    pub grad_norm: f64,
    /// Learning rate used.
    pub lr: f64,
    /// Wall time of the step.
    pub seconds: f64,
}

/// The frozen nets a run is conditioned on.
struct Frozen {
    geom: Option<KlAutoEncoder>,
    vae: Option<KlAutoEncoder>,
    /// Host copy of the frozen Geom-AE, written into the SQ-VAE's joint checkpoint.
    geom_host: BTreeMap<String, HostTensor>,
}

/// A run in progress.
pub struct Session {
    cfg: TrainConfig,
    nets: NetsConfig,
    ctx: Ctx,
    params: Params,
    optim: Optimizer,
    frozen: Frozen,
    step: usize,
    dir: PathBuf,
}

const STATE_FILE: &str = "train_state.safetensors";
const CONFIG_FILE: &str = "config.json";
const LOSS_FILE: &str = "loss.csv";

impl Session {
    /// A fresh run writing to `dir`. `conditioning` is the checkpoint of the frozen nets: the
    /// Geom-AE's for `sq-vae`, the joint SQ-VAE's for `sit`; `data` is read here only by the SiT,
    /// which measures its latent statistics before the first step. `ctx` must have autodiff.
    pub fn start(
        cfg: TrainConfig,
        mut nets: NetsConfig,
        conditioning: Option<BTreeMap<String, HostTensor>>,
        data: &Dataset,
        dir: &Path,
        ctx: &Ctx,
    ) -> Result<Self> {
        let frozen = Frozen::build(cfg.net, &nets, conditioning, ctx)?;
        if cfg.net == Net::Sit {
            let (mu, std) = latent_statistics(&frozen, &nets, data, cfg.latents, ctx)?;
            nets.sit.target_mu = mu;
            nets.sit.target_std = std;
        }
        let specs = trainable_specs(cfg.net, &nets)?;
        let params = Params::init(&specs, cfg.seed, ctx);
        let optim = Optimizer::new(&cfg.optim, &params);
        std::fs::create_dir_all(dir).map_err(|source| io_error(dir, source))?;
        let s =
            Self { cfg, nets, ctx: ctx.clone(), params, optim, frozen, step: 0, dir: dir.into() };
        std::fs::write(s.dir.join(LOSS_FILE), s.csv_header())
            .map_err(|source| io_error(&s.dir.join(LOSS_FILE), source))?;
        Ok(s)
    }

    /// Continues the run whose checkpoint is in `dir` (its settings, step, optimiser state and
    /// the frozen nets' weights come from there). The loss CSV keeps its rows up to that step.
    pub fn resume(
        dir: &Path,
        conditioning: Option<BTreeMap<String, HostTensor>>,
        ctx: &Ctx,
    ) -> Result<Self> {
        let (tensors, meta) = read_safetensors(&dir.join(STATE_FILE))?;
        let field = |k: &str| {
            meta.get(k).ok_or_else(|| NetsError::Config(format!("{STATE_FILE}: no `{k}`")))
        };
        let cfg: TrainConfig = serde_json::from_str(field("train_config")?)
            .map_err(|e| NetsError::Config(format!("{STATE_FILE}: {e}")))?;
        let step: usize = field("step")?
            .parse()
            .map_err(|e| NetsError::Config(format!("{STATE_FILE}: step: {e}")))?;
        let times: BTreeMap<String, usize> = serde_json::from_str(field("adam_steps")?)
            .map_err(|e| NetsError::Config(format!("{STATE_FILE}: {e}")))?;
        let config_text = std::fs::read_to_string(dir.join(CONFIG_FILE))
            .map_err(|source| io_error(&dir.join(CONFIG_FILE), source))?;
        let nets = NetsConfig::from_json(field("nets_name")?, &config_text)?;
        let frozen = Frozen::build(cfg.net, &nets, conditioning, ctx)?;
        let mut raw = BTreeMap::new();
        let mut rest = BTreeMap::new();
        for (k, v) in tensors {
            match k.strip_prefix("param/") {
                Some(p) => raw.insert(p.to_string(), v),
                None => rest.insert(k, v),
            };
        }
        let params = Params::from_host(raw, ctx);
        let mut optim = Optimizer::new(&cfg.optim, &params);
        optim.restore(&rest, &times, ctx)?;
        truncate_csv(&dir.join(LOSS_FILE), step)?;
        Ok(Self { cfg, nets, ctx: ctx.clone(), params, optim, frozen, step, dir: dir.into() })
    }

    /// Steps done so far.
    pub fn step_index(&self) -> usize {
        self.step
    }

    /// The run's settings.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// The trainable parameters.
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// The trainable parameters, to change (tests perturb them).
    #[cfg(test)]
    pub(crate) fn params_mut(&mut self) -> &mut Params {
        &mut self.params
    }

    /// Number of trainable scalars.
    pub fn trainable_parameters(&self) -> usize {
        self.params.numel()
    }

    /// One optimiser step on a seeded batch of `data`; appends its row to the loss CSV.
    pub fn train_step(&mut self, data: &Dataset) -> Result<StepRecord> {
        let start = Instant::now();
        let mut rng = step_rng(self.cfg.seed, self.step);
        let batch = pick_batch(data, self.cfg.batch, &mut rng)?;
        let loss = self.loss(&batch, &mut rng)?;
        let parts = loss
            .parts
            .iter()
            .map(|(k, t)| Ok((k.clone(), scalar(t.clone())?)))
            .collect::<Result<Vec<_>>>()?;
        let total = scalar(loss.total.clone())?;
        if !total.is_finite() {
            return Err(NetsError::Numeric(format!("loss is {total} at step {}", self.step)));
        }
        let grads = loss.total.backward();
        let lr = learning_rate(&self.cfg.optim, self.step, self.cfg.steps);
        let report = self.optim.step(&mut self.params, &grads, lr)?;
        let record = StepRecord {
            step: self.step,
            loss: total,
            parts,
            grad_norm: report.grad_norm,
            lr,
            seconds: start.elapsed().as_secs_f64(),
        };
        self.append_csv(&record)?;
        self.step += 1;
        Ok(record)
    }

    /// The loss of the current parameters on `batch` (also what the gradient check
    /// differentiates).
    pub fn loss(&self, batch: &[&Sample], rng: &mut StdRng) -> Result<Loss> {
        let n = self.cfg.latents;
        let b = batch.len();
        let geom_keys = vec!["normal".to_string()];
        match self.cfg.net {
            Net::GeomAe => {
                let ae = KlAutoEncoder::take(
                    &mut self.params.weights(),
                    "cond_vae",
                    &self.nets.geom_ae.cond,
                )?;
                let sets = surface_sets(batch, n, &geom_keys, &self.ctx)?;
                let targets = udf_targets(batch, self.cfg.udf_queries, rng, &self.ctx)?;
                let eps = self.noise(rng, [b, n, ae.cfg.latent_dim]);
                geom_ae_loss(&ae, &sets, &targets, eps)
            }
            Net::SqVae => {
                let cfg = self.sq_vae_config()?;
                let vae = KlAutoEncoder::take(&mut self.params.weights(), "latent_vae", cfg)?;
                let sets = self.layout_sets(batch)?;
                let code = geometry_code(self.frozen.geom()?, &sets)?;
                let targets =
                    field_targets(batch, &cfg.heads_out(), self.cfg.field_queries, rng, &self.ctx)?;
                let eps = self.noise(rng, [b, n, cfg.latent_dim]);
                sq_vae_loss(&vae, code, &sets, &targets, eps)
            }
            Net::Sit => {
                let sit = Sit::from_weights(self.params.weights(), &self.nets.sit, &self.ctx)?;
                let sets = self.layout_sets(batch)?;
                let code = geometry_code(self.frozen.geom()?, &sets)?;
                let c = self.nets.sit.in_channels;
                let post =
                    self.frozen.vae()?.encode(&sets.latent, &sets.context, Some(code.clone()))?;
                let z = post.sample_with(self.noise(rng, [b, n, c]));
                let x1 = sit.normalize(z);
                let x0 = self.noise(rng, [b, n, c]);
                let t: Vec<f32> = (0..b).map(|_| rng.gen::<f32>()).collect();
                let t = self.ctx.tensor::<1>(t, vec![b]);
                let normal = sets
                    .latent
                    .features
                    .get("normal")
                    .cloned()
                    .ok_or_else(|| NetsError::MissingTensor("normal".into()))?;
                let cond = SitCondition { code, xyz: sets.latent.xyz.clone(), normal };
                sit_loss(&sit, x1, x0, t, &cond)
            }
        }
    }

    fn sq_vae_config(&self) -> Result<&crate::config::VaeConfig> {
        self.nets
            .sqvae
            .latent
            .as_ref()
            .ok_or_else(|| NetsError::Config("the nets config has no SQ-VAE".into()))
    }

    /// Latent and context sets with every feature the SQ-VAE (and the Geom-AE) read.
    fn layout_sets(&self, batch: &[&Sample]) -> Result<SurfaceSets> {
        let mut keys = self.sq_vae_config()?.in_keys.clone();
        if !keys.iter().any(|k| k == "normal") {
            keys.push("normal".into());
        }
        surface_sets(batch, self.cfg.latents, &keys, &self.ctx)
    }

    fn noise(&self, rng: &mut StdRng, shape: [usize; 3]) -> burn::tensor::Tensor<3> {
        let n = shape.iter().product();
        self.ctx.tensor(standard_normals(rng, n), shape.to_vec())
    }

    /// Writes the shipping checkpoint, the config and the resumable state.
    pub fn save(&self) -> Result<()> {
        let mut weights = match self.optim.ema() {
            Some(ema) => ema
                .iter()
                .map(|(k, t)| {
                    let shape =
                        self.params.iter().find(|(pk, _)| *pk == k).map(|(_, p)| p.shape.clone());
                    let mut h = HostTensor::from_tensor(t.clone())?;
                    h.shape = shape.unwrap_or(h.shape);
                    Ok((k.clone(), h))
                })
                .collect::<Result<BTreeMap<_, _>>>()?,
            None => self.params.to_host()?,
        };
        if self.cfg.net == Net::SqVae {
            weights.extend(self.frozen.geom_host.clone());
        }
        let meta = BTreeMap::from([
            ("format".to_string(), "pt".to_string()),
            ("step".to_string(), self.step.to_string()),
            ("trained_by".to_string(), "squadgen train".to_string()),
        ]);
        let ckpt = self.dir.join(self.cfg.net.checkpoint_name());
        write_safetensors(&ckpt, &weights, &meta)?;
        let config = self.dir.join(CONFIG_FILE);
        let text = serde_json::to_string_pretty(&self.nets.to_json())
            .map_err(|e| NetsError::Config(e.to_string()))?;
        std::fs::write(&config, text).map_err(|source| io_error(&config, source))?;
        let (mut state, times) = self.optim.to_host()?;
        for (k, h) in self.params.to_host()? {
            state.insert(format!("param/{k}"), h);
        }
        let meta = BTreeMap::from([
            ("step".to_string(), self.step.to_string()),
            ("train_config".to_string(), to_json(&self.cfg)?),
            ("adam_steps".to_string(), to_json(&times)?),
            ("nets_name".to_string(), self.nets.name.clone()),
        ]);
        write_safetensors(&self.dir.join(STATE_FILE), &state, &meta)
    }

    /// The loss parts in the order the loss reports them (the CSV columns).
    fn part_names(&self) -> Vec<String> {
        match self.cfg.net {
            Net::GeomAe => ["udf_surface", "udf_near", "udf_box"]
                .iter()
                .zip(self.cfg.udf_queries)
                .filter(|(_, q)| *q > 0)
                .map(|(n, _)| n.to_string())
                .collect(),
            Net::SqVae => {
                let mut v = self.sq_vae_config().map(|c| c.heads_out()).unwrap_or_default();
                v.push("kl".into());
                v
            }
            Net::Sit => vec!["velocity".into()],
        }
    }

    fn csv_header(&self) -> String {
        format!("step,loss,{},grad_norm,lr,seconds\n", self.part_names().join(","))
    }

    fn append_csv(&self, r: &StepRecord) -> Result<()> {
        use std::io::Write as _;
        let path = self.dir.join(LOSS_FILE);
        let mut line = format!("{},{:.6e}", r.step, r.loss);
        for (_, v) in &r.parts {
            let _ = write!(line, ",{v:.6e}");
        }
        let _ = writeln!(line, ",{:.6e},{:.3e},{:.3}", r.grad_norm, r.lr, r.seconds);
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .map_err(|source| io_error(&path, source))?;
        f.write_all(line.as_bytes()).map_err(|source| io_error(&path, source))
    }
}

fn to_json<T: Serialize>(v: &T) -> Result<String> {
    serde_json::to_string(v).map_err(|e| NetsError::Config(e.to_string()))
}

impl Frozen {
    fn build(
        net: Net,
        nets: &NetsConfig,
        conditioning: Option<BTreeMap<String, HostTensor>>,
        ctx: &Ctx,
    ) -> Result<Self> {
        let none = Self { geom: None, vae: None, geom_host: BTreeMap::new() };
        if net == Net::GeomAe {
            return Ok(none);
        }
        let host = conditioning.ok_or_else(|| {
            NetsError::Config(match net {
                Net::SqVae => {
                    "training the SQ-VAE needs the trained Geom-AE (geom_ae.safetensors)".into()
                }
                _ => "training the SiT needs the trained SQ-VAE (sqvae_geomae.safetensors)".into(),
            })
        })?;
        let inner = ctx.on(ctx.device.clone().inner());
        let geom_host: BTreeMap<String, HostTensor> = host
            .iter()
            .filter(|(k, _)| k.starts_with("cond_vae."))
            .map(|(k, v)| (k.clone(), v.clone()))
            .collect();
        let frozen = Params::from_host(host, &inner);
        let mut w: Weights = frozen.weights();
        let geom = KlAutoEncoder::take(&mut w, "cond_vae", &nets.sqvae.cond)?;
        let vae = match (net, &nets.sqvae.latent) {
            (Net::Sit, Some(cfg)) => Some(KlAutoEncoder::take(&mut w, "latent_vae", cfg)?),
            (Net::Sit, None) => {
                return Err(NetsError::Config("the nets config has no SQ-VAE".into()))
            }
            _ => None,
        };
        Ok(Self { geom: Some(geom), vae, geom_host })
    }

    fn geom(&self) -> Result<&KlAutoEncoder> {
        self.geom.as_ref().ok_or_else(|| NetsError::Config("no frozen Geom-AE".into()))
    }

    fn vae(&self) -> Result<&KlAutoEncoder> {
        self.vae.as_ref().ok_or_else(|| NetsError::Config("no frozen SQ-VAE".into()))
    }
}

/// The parameters a run trains.
fn trainable_specs(net: Net, nets: &NetsConfig) -> Result<SpecList> {
    match net {
        Net::GeomAe => JointVae::spec(&nets.geom_ae),
        Net::SqVae => {
            let all = JointVae::spec(&nets.sqvae)?;
            let specs =
                all.specs.into_iter().filter(|s| s.key.starts_with("latent_vae.")).collect();
            Ok(SpecList { specs })
        }
        Net::Sit => Sit::spec(&nets.sit),
    }
}

/// Per-channel mean and standard deviation of the SQ-VAE's posterior means over (up to 256
/// shapes of) the data: the SiT's `target_mu` / `target_std`.
fn latent_statistics(
    frozen: &Frozen,
    nets: &NetsConfig,
    data: &Dataset,
    latents: usize,
    ctx: &Ctx,
) -> Result<(Vec<f32>, Vec<f32>)> {
    let cfg = nets.sqvae.latent.as_ref().ok_or_else(|| NetsError::Config("no SQ-VAE".into()))?;
    let c = cfg.latent_dim;
    let inner = ctx.on(ctx.device.clone().inner());
    let mut keys = cfg.in_keys.clone();
    if !keys.iter().any(|k| k == "normal") {
        keys.push("normal".into());
    }
    let (mut sum, mut sq, mut count) = (vec![0f64; c], vec![0f64; c], 0usize);
    for chunk in data.samples.iter().take(256).collect::<Vec<_>>().chunks(8) {
        let sets = surface_sets(chunk, latents, &keys, &inner)?;
        let code = geometry_code(frozen.geom()?, &sets)?;
        let post = frozen.vae()?.encode(&sets.latent, &sets.context, Some(code))?;
        let m = HostTensor::from_tensor(post.mode())?;
        for row in m.data.chunks_exact(c) {
            for (j, v) in row.iter().enumerate() {
                sum[j] += *v as f64;
                sq[j] += (*v as f64) * (*v as f64);
            }
            count += 1;
        }
    }
    if count == 0 {
        return Err(NetsError::Dataset("no samples to measure the latent statistics on".into()));
    }
    let mu: Vec<f32> = sum.iter().map(|s| (s / count as f64) as f32).collect();
    let std = sq
        .iter()
        .zip(&mu)
        .map(|(s, m)| ((s / count as f64 - (*m as f64).powi(2)).max(1e-12).sqrt() as f32).max(1e-3))
        .collect();
    Ok((mu, std))
}

/// The generator of step `step`: the same batch and noise on a resumed run.
fn step_rng(seed: u64, step: usize) -> StdRng {
    StdRng::seed_from_u64(seed ^ (step as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// `batch` samples drawn uniformly with replacement.
pub fn pick_batch<'a>(
    data: &'a Dataset,
    batch: usize,
    rng: &mut StdRng,
) -> Result<Vec<&'a Sample>> {
    if data.is_empty() {
        return Err(NetsError::Dataset("the dataset is empty".into()));
    }
    Ok((0..batch.max(1)).map(|_| &data.samples[rng.gen_range(0..data.len())]).collect())
}

fn scalar(t: burn::tensor::Tensor<1>) -> Result<f64> {
    let h = HostTensor::from_tensor(t.inner())?;
    Ok(h.data.first().copied().unwrap_or(f32::NAN) as f64)
}

fn io_error(path: &Path, source: std::io::Error) -> NetsError {
    NetsError::Io { path: path.display().to_string(), source }
}

/// Keeps the header and the rows of steps before `step`.
fn truncate_csv(path: &Path, step: usize) -> Result<()> {
    let text = std::fs::read_to_string(path).map_err(|source| io_error(path, source))?;
    let mut out = String::new();
    for (i, line) in text.lines().enumerate() {
        let keep = i == 0
            || line
                .split(',')
                .next()
                .and_then(|s| s.parse::<usize>().ok())
                .is_some_and(|s| s < step);
        if keep {
            out.push_str(line);
            out.push('\n');
        }
    }
    std::fs::write(path, out).map_err(|source| io_error(path, source))
}
