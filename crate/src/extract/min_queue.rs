//! The priority queue of region growing ([`super::cluster`], paper section 6.4): a radix heap
//! over `u128` keys with a binary heap beside it for keys below the last one popped. Growth keys
//! are nearly monotone (a chart's frontier moves away from its predicted centre), which a radix
//! heap serves with appends and linear bucket scans instead of a binary heap's sift through a
//! queue larger than the cache. A smaller key (plain growth again after crossing a wall: a third
//! of all keys on the benchmark's polycube) goes to the side heap, so the pop order is exactly
//! that of a binary min-heap.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A min-queue of `u128` keys; pops in ascending order, duplicates included.
#[derive(Debug)]
pub struct MinQueue {
    /// Every key in a bucket is at least `last`; bucket `i > 0` holds keys whose highest bit
    /// differing from `last` is bit `i − 1`, bucket 0 keys equal to `last`.
    buckets: Vec<Vec<u128>>,
    /// Bit `i` set when bucket `i` may be non-empty.
    occupied: [u64; 3],
    last: u128,
    /// Keys pushed below `last`: all smaller than every bucketed key.
    below: BinaryHeap<Reverse<u128>>,
}

impl Default for MinQueue {
    fn default() -> Self {
        Self { buckets: vec![Vec::new(); 129], occupied: [0; 3], last: 0, below: BinaryHeap::new() }
    }
}

impl MinQueue {
    /// An empty queue.
    pub fn new() -> Self {
        Self::default()
    }

    #[inline]
    fn bucket(&self, key: u128) -> usize {
        (128 - (key ^ self.last).leading_zeros()) as usize
    }

    #[inline]
    fn put(&mut self, key: u128) {
        let b = self.bucket(key);
        self.buckets[b].push(key);
        self.occupied[b / 64] |= 1 << (b % 64);
    }

    /// Queues `key`.
    #[inline]
    pub fn push(&mut self, key: u128) {
        if key < self.last {
            self.below.push(Reverse(key));
        } else {
            self.put(key);
        }
    }

    /// Removes and returns the smallest key.
    pub fn pop(&mut self) -> Option<u128> {
        if let Some(Reverse(key)) = self.below.pop() {
            return Some(key);
        }
        if self.buckets[0].is_empty() {
            // The lowest non-empty bucket holds the minimum; re-bucket it around that minimum,
            // which sends every key to a lower bucket (the minimum itself to bucket 0).
            let b = loop {
                let word = self.occupied.iter().position(|&w| w != 0)?;
                let b = word * 64 + self.occupied[word].trailing_zeros() as usize;
                if self.buckets[b].is_empty() {
                    self.occupied[word] &= !(1 << (b % 64));
                } else {
                    break b;
                }
            };
            let keys = std::mem::take(&mut self.buckets[b]);
            self.occupied[b / 64] &= !(1 << (b % 64));
            self.last = keys.iter().copied().min().expect("bucket is non-empty");
            for &k in &keys {
                self.put(k);
            }
            // Every key went lower, so bucket `b` is empty: give it back its allocation.
            let mut keys = keys;
            keys.clear();
            self.buckets[b] = keys;
        }
        self.buckets[0].pop()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// Random pushes and pops, nearly monotone like growth keys and with smaller keys mixed in:
    /// the same pop sequence as a binary min-heap.
    #[test]
    fn pops_in_the_order_of_a_binary_heap() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for round in 0..20 {
            let (mut q, mut h) = (MinQueue::new(), BinaryHeap::new());
            let mut base: u128 = 0;
            for _ in 0..5000 {
                if rng.gen_bool(0.55) {
                    let key = match rng.gen_range(0..10) {
                        0 => rng.gen::<u128>() >> rng.gen_range(0..128),
                        1 => base.saturating_sub(rng.gen_range(0..1000)),
                        2 => base,
                        _ => base + rng.gen_range(0..(1u128 << (round * 6 % 120 + 1))),
                    };
                    q.push(key);
                    h.push(Reverse(key));
                } else {
                    let (a, b) = (q.pop(), h.pop().map(|r| r.0));
                    assert_eq!(a, b);
                    if let Some(k) = a {
                        base = base.max(k);
                    }
                }
            }
            while let Some(Reverse(k)) = h.pop() {
                assert_eq!(q.pop(), Some(k));
            }
            assert!(q.pop().is_none());
        }
    }

    #[test]
    fn extreme_keys_and_duplicates() {
        let mut q = MinQueue::new();
        for k in [u128::MAX, 0, u128::MAX, 1 << 127, 0, 5, 5] {
            q.push(k);
        }
        let out: Vec<u128> = std::iter::from_fn(|| q.pop()).collect();
        assert_eq!(out, vec![0, 0, 5, 5, 1 << 127, u128::MAX, u128::MAX]);
    }
}
