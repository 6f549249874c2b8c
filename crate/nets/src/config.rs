//! Network configurations: the `released` preset (exactly the published sizes), presets parsed from
//! a fixture's `reduced_config.json` (the OmegaConf dicts the official factories take), and small
//! presets for our own training. Reference: official-architecture.md §0 (configs and the
//! hard-coded factory defaults: self-attention 8×64 heads, no encoder self-attention, no q/k norm
//! in the autoencoders, context norm per `is_context_norm`).

use serde_json::Value;

use crate::error::{NetsError, Result};

/// Width of each per-point input/output feature (official `KEY_DIM_DICT`).
pub fn feature_dim(key: &str) -> Option<usize> {
    match key {
        "cdf" | "dcdf" | "udf" => Some(1),
        "gcdf" | "gdcdf" | "normal" => Some(3),
        k if k.starts_with("offset") => Some(3),
        _ => None,
    }
}

/// Output key → (head name, query-set name) by the official suffix rules.
pub fn split_out_key(key: &str) -> (&str, &'static str) {
    for (suffix, set) in
        [("_near", "xyz_near"), ("_global", "xyz_global"), ("_edge", "xyz_queryedge")]
    {
        if let Some(head) = key.strip_suffix(suffix) {
            return (head, set);
        }
    }
    (key, "xyz_query")
}

/// One KL autoencoder (Geom-AE or SQ-VAE).
#[derive(Debug, Clone, PartialEq)]
pub struct VaeConfig {
    /// Per-point input features, sorted by name (the official concat order).
    pub in_keys: Vec<String>,
    /// Output keys as configured (may carry `_near` etc. suffixes).
    pub out_keys: Vec<String>,
    /// Model width D.
    pub dim: usize,
    /// Channels of the latent code.
    pub latent_dim: usize,
    /// Number of decoder self-attention layers.
    pub depth: usize,
    /// Self-attention heads (hard-coded 8 in the official factory).
    pub heads: usize,
    /// Self-attention head width (hard-coded 64).
    pub dim_head: usize,
    /// LayerNorm on the attention context (encoder and decoder cross-attention).
    pub context_norm: bool,
    /// Width of a geometry code projected into the latent queries (SQ-VAE), if any.
    pub geom_code_dim: Option<usize>,
    /// Add the point embedding to the projected geometry code (official `use_geom_code_and_pe_as_fps`).
    pub geom_code_and_pe: bool,
    /// Divide gcdf/gdcdf by their norm (+1e-6) before embedding.
    pub grad_norm_in: bool,
}

impl VaeConfig {
    /// The `to_outputs` head names: sorted set of output keys without their query-set suffix.
    pub fn heads_out(&self) -> Vec<String> {
        let mut v: Vec<String> =
            self.out_keys.iter().map(|k| split_out_key(k).0.to_string()).collect();
        v.sort();
        v.dedup();
        v
    }
}

/// The joint checkpoint: Geom-AE (`cond_vae`) and optionally SQ-VAE (`latent_vae`).
#[derive(Debug, Clone, PartialEq)]
pub struct JointConfig {
    /// Geom-AE.
    pub cond: VaeConfig,
    /// SQ-VAE (absent for Geom-AE training, where its output weights are all 0).
    pub latent: Option<VaeConfig>,
}

/// SQ-Diffuse SiT.
#[derive(Debug, Clone, PartialEq)]
pub struct SitConfig {
    /// Number of blocks.
    pub depth: usize,
    /// Attention heads.
    pub heads: usize,
    /// Head width; hidden = heads × head_dim.
    pub head_dim: usize,
    /// Latent channels (SQ-VAE latent_dim).
    pub in_channels: usize,
    /// Width of the Geom-AE code injected per block.
    pub cond_dim: usize,
    /// Sinusoidal timestep features.
    pub freq_dim: usize,
    /// MLP hidden = mlp_ratio × hidden.
    pub mlp_ratio: usize,
    /// RMSNorm on q and k.
    pub qk_norm: bool,
    /// Per-block linear injection of the geometry code.
    pub pecode: bool,
    /// Per-block point embedding of xyz + normal.
    pub pecode_pe: bool,
    /// Latent normalisation mean (per channel).
    pub target_mu: Vec<f32>,
    /// Latent normalisation std (per channel).
    pub target_std: Vec<f32>,
}

impl SitConfig {
    /// Hidden width.
    pub fn hidden(&self) -> usize {
        self.heads * self.head_dim
    }

    /// FLOPs (multiply-add = 2) of one velocity evaluation at `n` tokens: per block 24·N·H² for
    /// the projections and MLP (at mlp_ratio 4) plus 4·N²·H for attention, plus the input and
    /// output projections; the per-block geometry injection (computed once per shape) is not
    /// counted.
    pub fn velocity_flops(&self, n: usize) -> f64 {
        let h = self.hidden() as f64;
        let n = n as f64;
        let per_block =
            2.0 * n * (3.0 * h * h + h * h + 2.0 * self.mlp_ratio as f64 * h * h) + 4.0 * n * n * h;
        let io = 2.0 * n * h * self.in_channels as f64 * 2.0;
        self.depth as f64 * per_block + io
    }
}

/// A full model set: Geom-AE alone, the joint VAE, and the SiT.
#[derive(Debug, Clone, PartialEq)]
pub struct NetsConfig {
    /// Preset name.
    pub name: String,
    /// `geom_ae.yaml`: Geom-AE alone (the joint with latent = None).
    pub geom_ae: JointConfig,
    /// `sqvae_geomae.yaml`: Geom-AE + SQ-VAE.
    pub sqvae: JointConfig,
    /// `sqdiffuse.yaml`.
    pub sit: SitConfig,
    /// Latent tokens used at training time (inference sets its own).
    pub num_latents: usize,
}

fn strs(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// SQ-VAE input features of the released config (sorted order).
pub const SQVAE_IN_KEYS: [&str; 12] = [
    "cdf", "dcdf", "gcdf", "gdcdf", "normal", "offset", "offset1", "offset2", "offset3", "offsetb",
    "offsetc", "offsetd",
];
/// SQ-VAE outputs of the released config.
pub const SQVAE_OUT_KEYS: [&str; 9] =
    ["dcdf", "cdf", "offset", "offset1", "offset2", "offset3", "offsetb", "offsetc", "offsetd"];

/// Published latent mean (sqdiffuse.yaml `target_mu`).
// The digits are the yaml's, as published; f32 rounds them.
#[allow(clippy::excessive_precision)]
pub const TARGET_MU: [f32; 32] = [
    -0.24537603557109833,
    -0.7267504930496216,
    -0.0816086083650589,
    -0.17939254641532898,
    0.1138397604227066,
    -0.8360004425048828,
    0.47255510091781616,
    -0.07358624786138535,
    0.1038229838013649,
    -0.07785441726446152,
    0.7885988354682922,
    -1.165297269821167,
    -0.2916831970214844,
    0.5662569403648376,
    -0.6377986669540405,
    -0.05221424624323845,
    -0.6274069547653198,
    0.13630224764347076,
    -0.29677602648735046,
    -0.6062723398208618,
    -0.2247072458267212,
    0.35355159640312195,
    0.36897560954093933,
    0.27751320600509644,
    -0.14971300959587097,
    -0.19294434785842896,
    -0.1479526162147522,
    -0.02374897710978985,
    -0.14040935039520264,
    0.25790536403656006,
    0.16871976852416992,
    -0.06627867370843887,
];
/// Published latent std (sqdiffuse.yaml `target_std`).
#[allow(clippy::excessive_precision)]
pub const TARGET_STD: [f32; 32] = [
    2.350555181503296,
    1.936501145362854,
    1.0859044790267944,
    3.1779537200927734,
    1.4753531217575073,
    2.520535707473755,
    2.101593017578125,
    3.3897223472595215,
    1.3110147714614868,
    1.770803451538086,
    1.8564962148666382,
    2.5058887004852295,
    2.455212354660034,
    2.7981133460998535,
    2.7846906185150146,
    2.51442289352417,
    2.157825469970703,
    1.4927104711532593,
    2.9518864154815674,
    1.0375343561172485,
    3.0358963012695312,
    2.821928024291992,
    1.0281389951705933,
    2.0190064907073975,
    2.2814815044403076,
    2.8889224529266357,
    0.8938020467758179,
    2.296116352081299,
    2.3712480068206787,
    1.9524204730987549,
    2.948482036590576,
    1.6851431131362915,
];

/// Attention heads of every published autoencoder layer (models_ae fixes them).
const PUBLISHED_HEADS: usize = 8;
/// Width of each of those heads.
const PUBLISHED_DIM_HEAD: usize = 64;

impl NetsConfig {
    /// Exactly the published sizes (107,505,537 + 114,834,775 + 802,034,528 parameters).
    pub fn released() -> Self {
        Self::scaled("released", 512, 24, 64, 32, 28, 16, 72)
    }

    /// A small preset for our own training runs (same structure, D = 256, 8 layers, SiT 384).
    pub fn small() -> Self {
        Self::scaled("small", 256, 8, 32, 32, 8, 6, 64)
    }

    /// Our compact model: small enough to train on a 2-core CPU in hours and to run in seconds
    /// (D = 128, 4 layers, 32-channel latents, attention 4 heads of 32 in the autoencoders and the
    /// SiT, 256 latents). The published factories hard-code 8 × 64 heads, which at D = 128 would
    /// give every attention an inner width of 512: 1.5× the parameters and slower training, so
    /// the head layout travels in `config.json` (`heads`, `dim_head`) instead.
    pub fn compact() -> Self {
        let mut c = Self::scaled("compact", 128, 4, 32, 32, 4, 4, 32);
        c.num_latents = 256;
        c.sit.target_mu = vec![0.0; 32];
        c.sit.target_std = vec![1.0; 32];
        let vaes = [&mut c.geom_ae.cond, &mut c.sqvae.cond];
        for v in vaes.into_iter().chain(c.sqvae.latent.as_mut()) {
            v.heads = 4;
            v.dim_head = 32;
        }
        c
    }

    #[allow(clippy::too_many_arguments)]
    fn scaled(
        name: &str,
        dim: usize,
        depth: usize,
        geom_latent: usize,
        sq_latent: usize,
        sit_depth: usize,
        sit_heads: usize,
        sit_head_dim: usize,
    ) -> Self {
        let geom = |out: &str| VaeConfig {
            in_keys: strs(&["normal"]),
            out_keys: strs(&[out]),
            dim,
            latent_dim: geom_latent,
            depth,
            heads: PUBLISHED_HEADS,
            dim_head: PUBLISHED_DIM_HEAD,
            context_norm: true,
            geom_code_dim: None,
            geom_code_and_pe: false,
            grad_norm_in: false,
        };
        let sq = VaeConfig {
            in_keys: strs(&SQVAE_IN_KEYS),
            out_keys: strs(&SQVAE_OUT_KEYS),
            dim,
            latent_dim: sq_latent,
            depth,
            heads: PUBLISHED_HEADS,
            dim_head: PUBLISHED_DIM_HEAD,
            context_norm: false,
            geom_code_dim: Some(dim),
            geom_code_and_pe: true,
            grad_norm_in: true,
        };
        let (target_mu, target_std) = if sq_latent == 32 {
            (TARGET_MU.to_vec(), TARGET_STD.to_vec())
        } else {
            (vec![0.0; sq_latent], vec![1.0; sq_latent])
        };
        Self {
            name: name.into(),
            geom_ae: JointConfig { cond: geom("udf_near"), latent: None },
            sqvae: JointConfig { cond: geom("udf"), latent: Some(sq) },
            sit: SitConfig {
                depth: sit_depth,
                heads: sit_heads,
                head_dim: sit_head_dim,
                in_channels: sq_latent,
                cond_dim: dim,
                freq_dim: 256,
                mlp_ratio: 4,
                qk_norm: true,
                pecode: true,
                pecode_pe: true,
                target_mu,
                target_std,
            },
            num_latents: 1024,
        }
    }

    /// Parses a fixture's `reduced_config.json` (keys `geom_ae`, `sqvae_geomae`, `sqdiffuse`).
    pub fn from_json(name: &str, text: &str) -> Result<Self> {
        let v: Value =
            serde_json::from_str(text).map_err(|e| NetsError::Config(format!("JSON: {e}")))?;
        let geom_ae = parse_joint(get(&v, "geom_ae")?)?;
        let sqvae = parse_joint(get(&v, "sqvae_geomae")?)?;
        let latent = sqvae
            .latent
            .as_ref()
            .ok_or_else(|| NetsError::Config("sqvae_geomae has no latent_vae".into()))?;
        let sit = parse_sit(get(&v, "sqdiffuse")?, latent.latent_dim, sqvae.cond.dim)?;
        let num_latents = v
            .get("common")
            .and_then(|c| c.get("num_latents"))
            .and_then(Value::as_u64)
            .map(|n| n as usize)
            .unwrap_or(1024);
        Ok(Self { name: name.into(), geom_ae, sqvae, sit, num_latents })
    }

    /// Looks up a named preset (`released`, `small`).
    pub fn preset(name: &str) -> Result<Self> {
        match name {
            "released" => Ok(Self::released()),
            "small" => Ok(Self::small()),
            "compact" => Ok(Self::compact()),
            other => Err(NetsError::Config(format!(
                "unknown preset `{other}` (known: released, small, compact, reduced = a fixture's reduced_config.json)"
            ))),
        }
    }
}

impl NetsConfig {
    /// The config as a `reduced_config.json` (the OmegaConf dicts [`Self::from_json`] reads), so
    /// trained weights travel with the config that built them, latent statistics included.
    pub fn to_json(&self) -> Value {
        let vae = |c: Option<&VaeConfig>, kl: f64| match c {
            Some(c) => serde_json::json!({
                "in_keys_list": c.in_keys,
                "out_keys_list": c.out_keys,
                "out_weights_list": vec![1; c.out_keys.len()],
                "dim": c.dim,
                "num_latents": self.num_latents,
                "latent_dim": c.latent_dim,
                "attn_depth": c.depth,
                "heads": c.heads,
                "dim_head": c.dim_head,
                "loss_params": { "kl_weight": kl },
                "is_context_norm": u8::from(c.context_norm),
                "use_geom_code_as_fps": u8::from(c.geom_code_dim.is_some()),
                "use_geom_code_and_pe_as_fps": u8::from(c.geom_code_and_pe),
                "gcolor_grad_norm_in": u8::from(c.grad_norm_in),
            }),
            None => serde_json::json!({
                "in_keys_list": ["dcdf"], "out_keys_list": ["dcdf"], "out_weights_list": [0],
                "dim": 8, "num_latents": 8, "latent_dim": 8, "attn_depth": 0,
            }),
        };
        let joint = |j: &JointConfig| {
            serde_json::json!({
                "cond_vae_params": vae(Some(&j.cond), 0.0),
                "latent_vae_params": vae(j.latent.as_ref(), 0.001),
            })
        };
        let s = &self.sit;
        serde_json::json!({
            "geom_ae": joint(&self.geom_ae),
            "sqvae_geomae": joint(&self.sqvae),
            "sqdiffuse": {
                "depth": s.depth, "n_heads": s.heads, "d_head": s.head_dim,
                "condition_global_keys_list": [], "is_last_feature": 1,
                "qk_norm": u8::from(s.qk_norm), "is_pecode_latent": u8::from(s.pecode),
                "is_pecode_latent_pe": u8::from(s.pecode_pe),
                "target_mu": s.target_mu, "target_std": s.target_std,
            },
            "common": { "num_latents": self.num_latents },
        })
    }
}

fn get<'a>(v: &'a Value, key: &str) -> Result<&'a Value> {
    v.get(key).ok_or_else(|| NetsError::Config(format!("missing `{key}`")))
}

fn get_usize(v: &Value, key: &str) -> Result<usize> {
    get(v, key)?
        .as_u64()
        .map(|n| n as usize)
        .ok_or_else(|| NetsError::Config(format!("`{key}` is not a non-negative integer")))
}

/// `key` when present, else `default` (keys our own configs add to the published layout).
fn get_usize_or(v: &Value, key: &str, default: usize) -> Result<usize> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(default),
        Some(_) => get_usize(v, key),
    }
}

fn get_flag(v: &Value, key: &str, default: bool) -> Result<bool> {
    match v.get(key) {
        None | Some(Value::Null) => Ok(default),
        Some(Value::Bool(b)) => Ok(*b),
        Some(x) => x
            .as_i64()
            .map(|n| n != 0)
            .ok_or_else(|| NetsError::Config(format!("`{key}` is not a flag"))),
    }
}

fn get_strs(v: &Value, key: &str) -> Result<Vec<String>> {
    get(v, key)?
        .as_array()
        .ok_or_else(|| NetsError::Config(format!("`{key}` is not a list")))?
        .iter()
        .map(|x| {
            x.as_str()
                .map(str::to_string)
                .ok_or_else(|| NetsError::Config(format!("`{key}` holds a non-string")))
        })
        .collect()
}

fn parse_vae(v: &Value, geom_code_dim: Option<usize>) -> Result<Option<VaeConfig>> {
    let weights: Vec<f64> = get(v, "out_weights_list")?
        .as_array()
        .ok_or_else(|| NetsError::Config("out_weights_list is not a list".into()))?
        .iter()
        .map(|x| x.as_f64().unwrap_or(0.0))
        .collect();
    // The official factory returns None when every output weight is zero.
    if weights.iter().all(|w| *w == 0.0) {
        return Ok(None);
    }
    for (flag, what) in [
        ("is_learnable_latents", "learnable latents"),
        ("qknorm", "q/k norm in the autoencoder"),
        ("decoder_ff", "a decoder feed-forward"),
    ] {
        if get_flag(v, flag, false)? {
            return Err(NetsError::Config(format!(
                "{what} (`{flag}`) is not part of the published models"
            )));
        }
    }
    if v.get("attn_depth_enc").and_then(Value::as_u64).unwrap_or(0) != 0 {
        return Err(NetsError::Config(
            "encoder self-attention (`attn_depth_enc`) is not supported".into(),
        ));
    }
    let mut in_keys = get_strs(v, "in_keys_list")?;
    in_keys.sort();
    in_keys.dedup();
    let out_keys = get_strs(v, "out_keys_list")?;
    let heads: Vec<&str> = out_keys.iter().map(|k| split_out_key(k).0).collect();
    for k in in_keys.iter().map(String::as_str).chain(heads) {
        if feature_dim(k).is_none() {
            return Err(NetsError::Config(format!("unknown feature `{k}`")));
        }
    }
    let geom_code = get_flag(v, "use_geom_code_as_fps", false)?;
    Ok(Some(VaeConfig {
        in_keys,
        out_keys,
        dim: get_usize(v, "dim")?,
        latent_dim: get_usize(v, "latent_dim")?,
        depth: get_usize(v, "attn_depth")?,
        heads: get_usize_or(v, "heads", PUBLISHED_HEADS)?,
        dim_head: get_usize_or(v, "dim_head", PUBLISHED_DIM_HEAD)?,
        context_norm: get_flag(v, "is_context_norm", true)?,
        geom_code_dim: if geom_code { geom_code_dim } else { None },
        geom_code_and_pe: get_flag(v, "use_geom_code_and_pe_as_fps", false)?,
        grad_norm_in: get_flag(v, "gcolor_grad_norm_in", false)?,
    }))
}

fn parse_joint(v: &Value) -> Result<JointConfig> {
    let cond = parse_vae(get(v, "cond_vae_params")?, None)?
        .ok_or_else(|| NetsError::Config("cond_vae has all-zero output weights".into()))?;
    let latent = parse_vae(get(v, "latent_vae_params")?, Some(cond.dim))?;
    Ok(JointConfig { cond, latent })
}

fn parse_sit(v: &Value, in_channels: usize, cond_dim: usize) -> Result<SitConfig> {
    if !get_flag(v, "is_last_feature", false)? {
        return Err(NetsError::Config(
            "only is_last_feature = 1 (Geom-AE last features) is supported".into(),
        ));
    }
    if let Some(list) = v.get("condition_global_keys_list").and_then(Value::as_array) {
        if !list.is_empty() {
            return Err(NetsError::Config("global conditioning keys are not supported".into()));
        }
    }
    let floats = |key: &str| -> Result<Vec<f32>> {
        get(v, key)?
            .as_array()
            .ok_or_else(|| NetsError::Config(format!("`{key}` is not a list")))?
            .iter()
            .map(|x| {
                x.as_f64()
                    .map(|f| f as f32)
                    .ok_or_else(|| NetsError::Config(format!("`{key}` holds a non-number")))
            })
            .collect()
    };
    let target_mu = floats("target_mu")?;
    let target_std = floats("target_std")?;
    if target_mu.len() != in_channels || target_std.len() != in_channels {
        return Err(NetsError::Config(format!(
            "target_mu/target_std need {in_channels} values, got {}/{}",
            target_mu.len(),
            target_std.len()
        )));
    }
    Ok(SitConfig {
        depth: get_usize(v, "depth")?,
        heads: get_usize(v, "n_heads")?,
        head_dim: get_usize(v, "d_head")?,
        in_channels,
        cond_dim,
        freq_dim: 256,
        mlp_ratio: 4,
        qk_norm: get_flag(v, "qk_norm", false)?,
        pecode: get_flag(v, "is_pecode_latent", false)?,
        pecode_pe: get_flag(v, "is_pecode_latent_pe", false)?,
        target_mu,
        target_std,
    })
}

impl NetsConfig {
    /// Resolves a config name for tools: a preset (`released`, `small`), `reduced` (the shared
    /// fixture config: `$SQUADGEN_SHARED/parity`, else `../shared/parity` from the working
    /// directory), or a path to a `reduced_config.json` or to a directory holding one.
    pub fn resolve(spec: &str) -> Result<Self> {
        if let Ok(c) = Self::preset(spec) {
            return Ok(c);
        }
        let path = if spec == "reduced" {
            let base = std::env::var_os("SQUADGEN_SHARED")
                .map(std::path::PathBuf::from)
                .unwrap_or_else(|| std::path::PathBuf::from("../shared"));
            base.join("parity").join("reduced_config.json")
        } else {
            let p = std::path::PathBuf::from(spec);
            if p.is_dir() {
                // A fixture folder holds reduced_config.json, a training run's folder config.json.
                let fixture = p.join("reduced_config.json");
                if fixture.exists() {
                    fixture
                } else {
                    p.join("config.json")
                }
            } else {
                p
            }
        };
        let text = std::fs::read_to_string(&path).map_err(|e| {
            NetsError::Config(format!(
                "`{spec}` is not a preset (compact, released, small, reduced) and {} is unreadable: {e}",
                path.display()
            ))
        })?;
        Self::from_json(if spec == "reduced" { "reduced" } else { spec }, &text)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::info::all_specs;

    #[test]
    fn to_json_round_trips_through_from_json() {
        for mut c in [NetsConfig::compact(), NetsConfig::small(), NetsConfig::released()] {
            c.sit.target_mu[3] = 0.25;
            let back = NetsConfig::from_json(&c.name, &c.to_json().to_string()).unwrap();
            assert_eq!(back, c, "{}", c.name);
            // A head layout other than the published 8 × 64 (the tiny training tests use one).
            c.geom_ae.cond.heads = 2;
            c.sqvae.cond.dim_head = 16;
            let back = NetsConfig::from_json(&c.name, &c.to_json().to_string()).unwrap();
            assert_eq!(back, c, "{}", c.name);
        }
    }

    #[test]
    fn the_compact_model_fits_the_shipping_budget() {
        // What ships: the joint SQ-VAE file (the frozen Geom-AE inside) and the SiT. 20 MB at
        // f16 allows 10M parameters; the compact model must stay well under.
        let shipped: usize = all_specs(&NetsConfig::compact())
            .unwrap()
            .iter()
            .filter(|(name, _)| name != "geom_ae")
            .map(|(_, s)| s.numel())
            .sum();
        assert!((1_000_000..8_000_000).contains(&shipped), "{shipped} parameters");
    }
}
