//! Module-tree summaries and parameter counts of a config (`squadgen nets info`), computed from the
//! parameter specs alone, so the released sizes are reported without allocating any weight.

use crate::config::NetsConfig;
use crate::error::Result;
use crate::kl_ae::JointVae;
use crate::load::SpecList;
use crate::sit::Sit;

/// Parameters of one sub-module group (indices collapsed: `cond_vae.layers.*`).
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct GroupInfo {
    /// Dotted path with `*` for repeated indices.
    pub path: String,
    /// Number of tensors.
    pub tensors: usize,
    /// Number of scalars.
    pub params: usize,
}

/// One checkpoint's module tree.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct ModelInfo {
    /// Model name (`geom_ae`, `sqvae_geomae`, `sqdiffuse`).
    pub name: String,
    /// Total scalars.
    pub params: usize,
    /// Scalars per top-level prefix (`cond_vae`, `latent_vae`) where there are several.
    pub parts: Vec<(String, usize)>,
    /// Sub-module groups in declaration order.
    pub groups: Vec<GroupInfo>,
}

/// The three models of a config.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct NetsInfo {
    /// Config name.
    pub config: String,
    /// Models.
    pub models: Vec<ModelInfo>,
}

fn group_path(key: &str) -> String {
    let parts: Vec<&str> = key.split('.').collect();
    let depth =
        if matches!(parts.first(), Some(&"cond_vae") | Some(&"latent_vae")) { 2 } else { 1 };
    let mut out = Vec::new();
    for p in parts.iter().take(parts.len().saturating_sub(1)) {
        let numeric = p.chars().all(|c| c.is_ascii_digit());
        if out.len() >= depth && !numeric {
            break;
        }
        out.push(if numeric { "*" } else { p });
        // Repeated blocks are collapsed at their first index.
        if numeric {
            break;
        }
    }
    if out.is_empty() {
        out.push(parts[0]);
    }
    out.join(".")
}

fn model_info(name: &str, specs: &SpecList) -> ModelInfo {
    let mut groups: Vec<GroupInfo> = Vec::new();
    for s in &specs.specs {
        let path = group_path(&s.key);
        match groups.iter_mut().find(|g| g.path == path) {
            Some(g) => {
                g.tensors += 1;
                g.params += s.numel();
            }
            None => groups.push(GroupInfo { path, tensors: 1, params: s.numel() }),
        }
    }
    let mut parts: Vec<(String, usize)> = Vec::new();
    for p in ["cond_vae", "latent_vae"] {
        let n = specs.numel_under(&format!("{p}."));
        if n > 0 {
            parts.push((p.to_string(), n));
        }
    }
    ModelInfo { name: name.into(), params: specs.numel(), parts, groups }
}

/// Specs of the three checkpoints of a config: (name, specs).
pub fn all_specs(cfg: &NetsConfig) -> Result<Vec<(String, SpecList)>> {
    Ok(vec![
        ("geom_ae".into(), JointVae::spec(&cfg.geom_ae)?),
        ("sqvae_geomae".into(), JointVae::spec(&cfg.sqvae)?),
        ("sqdiffuse".into(), Sit::spec(&cfg.sit)?),
    ])
}

/// Summaries of every model of `cfg`.
pub fn nets_info(cfg: &NetsConfig) -> Result<NetsInfo> {
    let models = all_specs(cfg)?.iter().map(|(n, s)| model_info(n, s)).collect();
    Ok(NetsInfo { config: cfg.name.clone(), models })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn released_parameter_counts() {
        let info = nets_info(&NetsConfig::released()).unwrap();
        let get = |n: &str| info.models.iter().find(|m| m.name == n).unwrap();
        assert_eq!(get("geom_ae").params, 107_505_537);
        let sq = get("sqvae_geomae");
        assert_eq!(
            sq.parts,
            vec![("cond_vae".into(), 107_505_537), ("latent_vae".into(), 114_834_775)]
        );
        assert_eq!(get("sqdiffuse").params, 802_034_528);
        assert!(get("geom_ae")
            .groups
            .iter()
            .any(|g| g.path == "cond_vae.layers.*" && g.tensors == 24 * 12));
    }

    #[test]
    fn released_weights_bytes_by_precision() {
        use crate::load::Precision;
        let cfg = NetsConfig::released();
        let bytes = |p: Precision| {
            JointVae::spec(&cfg.sqvae).unwrap().stored_bytes(p)
                + Sit::spec(&cfg.sit).unwrap().stored_bytes(p)
        };
        // The two released files hold f32: 889,361,248 + 3,208,138,112 bytes.
        assert_eq!(bytes(Precision::F32), 889_361_248 + 3_208_138_112);
        // web/src/nets.js RELEASED_NEEDS_F16_WEIGHTS holds this figure.
        assert_eq!(bytes(Precision::F16Weights), 2_050_698_976);
        assert_eq!(bytes(Precision::F16), bytes(Precision::F32) / 2);
    }

    #[test]
    fn group_paths() {
        assert_eq!(group_path("cond_vae.layers.3.0.fn.to_q.weight"), "cond_vae.layers.*");
        assert_eq!(group_path("blocks.7.attn.qkv.weight"), "blocks.*");
        assert_eq!(group_path("cond_vae.point_embed.mlp.weight"), "cond_vae.point_embed");
        assert_eq!(group_path("input_proj.weight"), "input_proj");
    }
}
