//! Densified fields for extraction (paper section 6.4's implementation note, appendix A.2):
//! when the clusters of the plain fields cannot form a polygon mesh (an open cylinder in two
//! patches shares all four corners; a one-chart torus has no boundary), every chart is split
//! into (2N)² charts by the pointwise transform of [`crate::cdf::densify`] on
//! (u, v) = (1 − CDF, DCDF), and clustering grows by the combined priority
//! ‖c_f,c − c_s,c‖ + ‖c_f,dc − c_s,dc‖ ([`ClusterOptions::dual_priority`]). This is for fields
//! that come as values (files, networks); the oracle evaluates densified fields exactly.

use super::{ClusterOptions, FieldValue};
use glam::DVec3;
use rayon::prelude::*;

/// The fields densified by factor `n` (0: unchanged). For n = 1 the new chart centre is the
/// subchart centre, midway between the chart centre and the corner (exact on parallelograms);
/// for larger n the offsets stay and the combined priority plus the new walls separate the
/// finer charts.
pub fn densify_fields(fields: &[FieldValue], n: u32) -> Vec<FieldValue> {
    if n == 0 {
        return fields.to_vec();
    }
    let n = n.min(crate::cdf::densify::MAX_DENSIFY);
    fields
        .par_iter()
        .map(|f| {
            let u = (1.0 - f.cdf).clamp(0.0, 1.0);
            let v = f.dcdf.clamp(0.0, 1.0);
            let d = crate::cdf::densify::densify(u, v, DVec3::ZERO, DVec3::ZERO, n);
            let to_centre =
                if n == 1 { 0.5 * (f.to_centre + f.to_dual_centre) } else { f.to_centre };
            FieldValue { cdf: d.cdf, dcdf: d.dcdf, to_centre, to_dual_centre: f.to_dual_centre }
        })
        .collect()
}

/// Clustering options for densified fields: the combined priority on.
pub fn densified_options(options: &ClusterOptions) -> ClusterOptions {
    ClusterOptions { dual_priority: true, ..*options }
}
