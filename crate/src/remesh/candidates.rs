//! Best of k (paper §8, "Inference": four results are synthesised per input and the one with the
//! best loop simplicity score is kept): each candidate is one noise seed's fields, extracted; the
//! kept one has the highest S_l, ties going to fewer charts, then to the earlier seed. A candidate
//! whose fields gave no layout is listed with its error and never kept while another gave one.
//!
//! The rule lives here, with no networks in it, so that the CLI (`remesh --candidates K`) and the
//! browser's geometry module pick alike.

use serde::{Deserialize, Serialize};

use crate::extract::ExtractReport;

/// Most candidates one run may ask for (each is a full generation).
pub const MAX_CANDIDATES: usize = 16;

/// One candidate as the reports list it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateSummary {
    /// The noise seed its fields were generated with.
    pub seed: u64,
    /// S_l of its extracted layout (`None` when extraction failed).
    pub s_l: Option<f64>,
    /// N_c, its charts.
    pub charts: Option<usize>,
    /// N_I, its irregular vertices.
    pub irregular_vertices: Option<usize>,
    /// Faces of its refined output.
    pub faces: Option<usize>,
    /// Why no layout came out of its fields, when none did.
    pub error: Option<String>,
}

impl CandidateSummary {
    /// The summary of seed `seed`'s extraction: its report, or the error it ended with.
    pub fn new(seed: u64, extraction: Result<&ExtractReport, String>) -> Self {
        match extraction {
            Ok(r) => Self {
                seed,
                s_l: Some(r.output.s_l),
                charts: Some(r.output.charts),
                irregular_vertices: Some(r.output.irregular_vertices),
                faces: Some(r.output.faces),
                error: None,
            },
            Err(error) => Self {
                seed,
                s_l: None,
                charts: None,
                irregular_vertices: None,
                faces: None,
                error: Some(error),
            },
        }
    }

    /// Whether this candidate is kept over `other`: it has a layout and `other` has none, or a
    /// higher S_l, or the same S_l with fewer charts. Never for equal scores, so that among
    /// equals the first one seen (the earliest seed) stays.
    pub fn beats(&self, other: &Self) -> bool {
        match ((self.s_l, self.charts), (other.s_l, other.charts)) {
            ((Some(a), Some(na)), (Some(b), Some(nb))) => a > b || (a == b && na < nb),
            ((Some(_), _), (None, _)) => true,
            _ => false,
        }
    }
}

/// Index of the candidate kept among `candidates` (in seed order); `None` when none has a layout.
pub fn best(candidates: &[CandidateSummary]) -> Option<usize> {
    let mut kept: Option<usize> = None;
    for (i, c) in candidates.iter().enumerate() {
        if c.s_l.is_some() && kept.is_none_or(|k| c.beats(&candidates[k])) {
            kept = Some(i);
        }
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scored(seed: u64, s_l: f64, charts: usize) -> CandidateSummary {
        CandidateSummary {
            seed,
            s_l: Some(s_l),
            charts: Some(charts),
            irregular_vertices: Some(8),
            faces: Some(100),
            error: None,
        }
    }

    fn failed(seed: u64) -> CandidateSummary {
        CandidateSummary {
            seed,
            s_l: None,
            charts: None,
            irregular_vertices: None,
            faces: None,
            error: Some("no layout".into()),
        }
    }

    #[test]
    fn the_highest_loop_simplicity_is_kept() {
        let c = [scored(0, 0.7, 6), scored(1, 0.9, 30), scored(2, 0.8, 6), scored(3, 0.2, 1)];
        assert_eq!(best(&c), Some(1));
    }

    #[test]
    fn ties_go_to_fewer_charts_then_to_the_earlier_seed() {
        let c = [scored(0, 0.9, 12), scored(1, 0.9, 6), scored(2, 0.9, 6), scored(3, 0.5, 1)];
        assert_eq!(best(&c), Some(1));
        let c = [scored(4, 1.0, 6), scored(5, 1.0, 6)];
        assert_eq!(best(&c), Some(0));
    }

    #[test]
    fn failed_extractions_are_kept_only_when_nothing_else_is_there() {
        let c = [failed(0), scored(1, 0.1, 40), failed(2)];
        assert_eq!(best(&c), Some(1));
        assert_eq!(best(&[failed(0), failed(1)]), None);
        assert_eq!(best(&[]), None);
        assert!(!failed(0).beats(&scored(1, 0.0, 1)));
        assert!(scored(1, 0.0, 1).beats(&failed(0)));
    }

    /// The selection against an exhaustive oracle: the kept candidate's (S_l, −charts, −index)
    /// is the lexicographic maximum over every candidate with a layout.
    #[test]
    fn best_is_the_lexicographic_maximum() {
        let values = [0.0, 0.5, 1.0];
        let mut state = 7u64;
        for _ in 0..500 {
            let n = (state % 6) as usize;
            let c: Vec<_> = (0..n)
                .map(|i| {
                    state =
                        state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
                    if (state >> 60) == 0 {
                        failed(i as u64)
                    } else {
                        scored(
                            i as u64,
                            values[(state >> 33) as usize % 3],
                            (state >> 40) as usize % 3,
                        )
                    }
                })
                .collect();
            let oracle = (0..n).filter(|&i| c[i].s_l.is_some()).max_by(|&i, &j| {
                let key =
                    |k: usize| (c[k].s_l.unwrap(), -(c[k].charts.unwrap() as i64), -(k as i64));
                key(i).partial_cmp(&key(j)).unwrap()
            });
            assert_eq!(best(&c), oracle, "{c:?}");
        }
    }
}
