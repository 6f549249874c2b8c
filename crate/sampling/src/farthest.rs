//! Farthest-point sampling as the published pipeline runs it (torch_cluster `fps` with
//! `random_start=False`, `sample_points_on_mesh` in squadgen/util/util.py): start at index 0,
//! then repeatedly take the point farthest from those taken, keeping a running array of each
//! point's squared distance to the taken set. Ties go to the lowest index (argmax order).
//!
//! [`farthest_point_sampling`] gives exactly the indices of the plain O(n·k) loop
//! ([`farthest_point_sampling_reference`]) faster: after taking point c, whose running distance D
//! is the current maximum, only points within √D of c can get closer to the taken set, so only
//! those are visited (through a uniform grid), and the argmax comes from a max-heap whose stale
//! entries are dropped lazily (running distances only decrease). Distances are computed with the
//! same f32 expression, so both agree bit for bit. (A k-d tree such as kiddo would also do the
//! radius queries, but its buckets cannot split the many equal coordinates of planar samples.)

use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// More samples were asked for than there are points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error("{requested} farthest-point samples requested, but only {available} points")]
pub struct TooFewPoints {
    /// Samples asked for.
    pub requested: usize,
    /// Points given.
    pub available: usize,
}

#[inline]
fn d2(p: [f32; 3], c: [f32; 3]) -> f32 {
    let (dx, dy, dz) = (p[0] - c[0], p[1] - c[1], p[2] - c[2]);
    dx * dx + dy * dy + dz * dz
}

/// The plain loop: indices of `k` farthest-point samples of `points`, the first being 0.
pub fn farthest_point_sampling_reference(
    points: &[[f32; 3]],
    k: usize,
) -> Result<Vec<u32>, TooFewPoints> {
    if k > points.len() {
        return Err(TooFewPoints { requested: k, available: points.len() });
    }
    let mut taken = Vec::with_capacity(k);
    let mut min_d2 = vec![f32::INFINITY; points.len()];
    let mut cur = 0usize;
    for _ in 0..k {
        taken.push(cur as u32);
        let c = points[cur];
        let (mut best, mut best_d) = (0usize, -1.0f32);
        for (i, (p, d)) in points.iter().zip(min_d2.iter_mut()).enumerate() {
            let e = d2(*p, c);
            if e < *d {
                *d = e;
            }
            if *d > best_d {
                best_d = *d;
                best = i;
            }
        }
        cur = best;
    }
    Ok(taken)
}

/// Heap entry: larger distance first, then lower index.
#[derive(Clone, Copy, PartialEq)]
struct Entry(f32, u32);

impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        self.0.total_cmp(&other.0).then_with(|| other.1.cmp(&self.1))
    }
}

/// Points bucketed into a uniform grid (counting sort), for radius queries.
struct Grid {
    lo: [f32; 3],
    h: f32,
    dims: [usize; 3],
    start: Vec<u32>,
    order: Vec<u32>,
}

impl Grid {
    fn new(points: &[[f32; 3]]) -> Self {
        let mut lo = [f32::INFINITY; 3];
        let mut hi = [f32::NEG_INFINITY; 3];
        for p in points {
            for a in 0..3 {
                lo[a] = lo[a].min(p[a]);
                hi[a] = hi[a].max(p[a]);
            }
        }
        let ext: [f32; 3] = std::array::from_fn(|a| (hi[a] - lo[a]).max(0.0));
        let diag = (ext[0] * ext[0] + ext[1] * ext[1] + ext[2] * ext[2]).sqrt();
        // Samples lie on a surface: about 8 per cell at spacing diag / √(n / 8).
        let h = if diag > 0.0 && diag.is_finite() {
            diag / ((points.len() as f32 / 8.0).sqrt().max(1.0))
        } else {
            1.0
        };
        let dims: [usize; 3] = std::array::from_fn(|a| ((ext[a] / h) as usize + 1).min(1024));
        let h = (0..3).map(|a| ext[a] / dims[a] as f32).fold(h, f32::max).max(f32::MIN_POSITIVE);
        let mut g = Grid {
            lo,
            h,
            dims,
            start: vec![0; dims[0] * dims[1] * dims[2] + 1],
            order: vec![0; points.len()],
        };
        let cells: Vec<usize> = points.iter().map(|p| g.cell(*p)).collect();
        for &c in &cells {
            g.start[c + 1] += 1;
        }
        for i in 0..g.start.len() - 1 {
            g.start[i + 1] += g.start[i];
        }
        let mut fill = g.start.clone();
        for (i, &c) in cells.iter().enumerate() {
            g.order[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
        g
    }

    fn coord(&self, x: f32, a: usize) -> usize {
        (((x - self.lo[a]) / self.h).floor().max(0.0) as usize).min(self.dims[a] - 1)
    }

    fn cell(&self, p: [f32; 3]) -> usize {
        let [i, j, k] = [0, 1, 2].map(|a| self.coord(p[a], a));
        (k * self.dims[1] + j) * self.dims[0] + i
    }
}

/// Indices of `k` farthest-point samples of `points`, the first being 0 (same result as
/// [`farthest_point_sampling_reference`]).
pub fn farthest_point_sampling(points: &[[f32; 3]], k: usize) -> Result<Vec<u32>, TooFewPoints> {
    if k > points.len() {
        return Err(TooFewPoints { requested: k, available: points.len() });
    }
    let mut taken = Vec::with_capacity(k);
    if k == 0 {
        return Ok(taken);
    }
    if points.iter().any(|p| !p.iter().all(|v| v.is_finite())) {
        // The grid needs finite coordinates; the plain loop handles anything.
        return farthest_point_sampling_reference(points, k);
    }
    let grid = Grid::new(points);
    let mut min_d2 = vec![f32::INFINITY; points.len()];
    let mut heap: BinaryHeap<Entry> = BinaryHeap::with_capacity(points.len() * 2);
    let mut cur = 0usize;
    for step in 0..k {
        taken.push(cur as u32);
        let c = points[cur];
        let bound = min_d2[cur];
        let visit = |i: u32, min_d2: &mut [f32], heap: &mut BinaryHeap<Entry>| {
            let e = d2(points[i as usize], c);
            if e < min_d2[i as usize] {
                min_d2[i as usize] = e;
                heap.push(Entry(e, i));
            }
        };
        if step == 0 || !bound.is_finite() {
            for i in 0..points.len() as u32 {
                visit(i, &mut min_d2, &mut heap);
            }
        } else {
            // Cells within √bound of c (padded against rounding at the box faces).
            let r = bound.sqrt() * (1.0 + 1e-5) + grid.h * 1e-5;
            let lo: [usize; 3] = std::array::from_fn(|a| grid.coord(c[a] - r, a));
            let hi: [usize; 3] = std::array::from_fn(|a| grid.coord(c[a] + r, a));
            for z in lo[2]..=hi[2] {
                for y in lo[1]..=hi[1] {
                    let row = (z * grid.dims[1] + y) * grid.dims[0];
                    let (s, e) =
                        (grid.start[row + lo[0]] as usize, grid.start[row + hi[0] + 1] as usize);
                    for &i in &grid.order[s..e] {
                        visit(i, &mut min_d2, &mut heap);
                    }
                }
            }
        }
        // The largest running distance (lowest index on ties); stale entries are larger than
        // their point's running distance and are dropped.
        while let Some(&Entry(v, i)) = heap.peek() {
            if v.to_bits() == min_d2[i as usize].to_bits() {
                cur = i as usize;
                break;
            }
            heap.pop();
        }
    }
    Ok(taken)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn picks_the_extremes_of_a_line_first() {
        let pts: Vec<[f32; 3]> = (0..11).map(|i| [i as f32, 0.0, 0.0]).collect();
        let idx = farthest_point_sampling(&pts, 4).unwrap();
        // Start 0, farthest 10, then the middle 5; then 2, 3, 7 and 8 are all 2 away from the
        // taken set, and the lowest index wins.
        assert_eq!(idx, vec![0, 10, 5, 2]);
        assert!(farthest_point_sampling(&pts, 12).is_err());
    }

    fn lcg(seed: u32) -> impl FnMut() -> f32 {
        let mut s = seed;
        move || {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        }
    }

    #[test]
    fn reference_matches_the_definition() {
        let mut r = lcg(12345);
        let pts: Vec<[f32; 3]> = (0..300).map(|_| [r(), r(), r()]).collect();
        let idx = farthest_point_sampling_reference(&pts, 40).unwrap();
        for s in 1..idx.len() {
            let dist = |i: usize| {
                idx[..s].iter().map(|&j| d2(pts[i], pts[j as usize])).fold(f32::INFINITY, f32::min)
            };
            let best = (0..pts.len()).map(dist).fold(0.0, f32::max);
            assert_eq!(dist(idx[s] as usize), best);
        }
    }

    #[test]
    fn grid_version_equals_the_plain_loop() {
        let mut r = lcg(99);
        // Random points in a box, points on the faces of a cube (many equal coordinates), a
        // lattice (many exact ties) and duplicates.
        let cloud: Vec<[f32; 3]> = (0..3000).map(|_| [r() * 3.0, r(), r() * 0.5]).collect();
        let cube: Vec<[f32; 3]> = (0..3000)
            .map(|i| {
                let (a, b) = (r() * 2.0 - 1.0, r() * 2.0 - 1.0);
                let s = if i % 2 == 0 { 1.0 } else { -1.0 };
                match i % 3 {
                    0 => [s, a, b],
                    1 => [a, s, b],
                    _ => [a, b, s],
                }
            })
            .collect();
        let lattice: Vec<[f32; 3]> = (0..1000)
            .map(|i| [(i % 10) as f32, ((i / 10) % 10) as f32, (i / 100) as f32])
            .collect();
        let mut dups = lattice.clone();
        dups.extend_from_slice(&lattice[..200]);
        for pts in [cloud, cube, lattice, dups] {
            for k in [1, 2, 17, 300, pts.len()] {
                assert_eq!(
                    farthest_point_sampling(&pts, k).unwrap(),
                    farthest_point_sampling_reference(&pts, k).unwrap(),
                    "k = {k}"
                );
            }
        }
    }
}
