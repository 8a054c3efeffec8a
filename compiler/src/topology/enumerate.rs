//! Every layered fingerprint with N cells (thesis §2.4.3; docs/method.md §5), streamed.
//!
//! The rule, layer by layer: the left end sends `b ≥ 1` cells; each following layer splits the
//! previous layer's cells into a set partition (blocks ordered by their lowest cell, one block
//! per new mass) and each new mass sends `≥ 1` cells onward (an ordered composition), never
//! more than remain; when none remain, the right end takes every cell of the last layer.
//!
//! The order is deterministic: `b` ascending; then, per layer, the partition as a
//! restricted-growth string in lexicographic order, the number of cells sent ascending, the
//! composition in lexicographic order; deeper layers vary fastest. [`Enumerator`] walks that
//! order as an odometer over one reusable [`Fingerprint`] (memory O(N), whatever the count).
//!
//! [`count`] is combinatorial: with `f(p, r)` the number of completions after a layer of `p`
//! cells with `r` cells left, `f(p, 0) = 1` and
//! `f(p, r) = Σ_k S(p, k) · Σ_{s=k..r} C(s−1, k−1) · f(s, r − s)` (S: Stirling numbers of the
//! second kind, C(s−1, k−1): compositions of s into k parts); `count(n) = Σ_b f(b, n − b)`.
//! The same table *unranks*: [`Enumerator::range`] starts at any index without listing what
//! comes before, so a [`Shard`] is a contiguous, balanced slice of the list and costs only its
//! own length.

use std::fmt;
use std::str::FromStr;

use super::{Fingerprint, FpMass};

/// The largest N whose count fits in a `u128` (so [`count`], shards and ranges work).
pub const MAX_N: usize = 50;

/// The counting table for up to `n` cells: `f[p][r]`, binomials and Stirling numbers.
#[derive(Clone, Debug)]
struct Table {
    n: usize,
    /// `f[p][r]` for `p + r ≤ n`, `p ≥ 1`.
    f: Vec<Vec<u128>>,
    /// `binom[a][b]` for `a, b ≤ n`.
    binom: Vec<Vec<u128>>,
}

impl Table {
    // Indices are the formula's own (p cells, k blocks, r remaining).
    #[allow(clippy::needless_range_loop)]
    fn new(n: usize) -> Option<Table> {
        let mut binom = vec![vec![0u128; n + 1]; n + 1];
        for a in 0..=n {
            binom[a][0] = 1;
            for b in 1..=a {
                binom[a][b] = binom[a - 1][b - 1].checked_add(binom[a - 1][b])?;
            }
        }
        // stirling[p][k]: partitions of p items into k non-empty blocks; only k ≤ n − p is
        // ever used (a layer of p cells leaves at most n − p to send), which keeps every
        // entry within the counts themselves.
        let mut stirling = vec![vec![0u128; n + 1]; n + 1];
        stirling[0][0] = 1;
        for p in 1..=n {
            for k in 1..=p.min(n - p) {
                stirling[p][k] = (k as u128)
                    .checked_mul(stirling[p - 1][k])?
                    .checked_add(stirling[p - 1][k - 1])?;
            }
        }
        let mut t = Table {
            n,
            f: vec![vec![0u128; n + 1]; n + 1],
            binom,
        };
        for p in 1..=n {
            t.f[p][0] = 1;
        }
        for r in 1..=n {
            for p in 1..=n - r {
                let mut total = 0u128;
                for k in 1..=p.min(r) {
                    let w = t.weight(k, r)?;
                    total = total.checked_add(stirling[p][k].checked_mul(w)?)?;
                }
                t.f[p][r] = total;
            }
        }
        (1..=n).try_fold(0u128, |a, b| a.checked_add(t.f[b][n - b]))?;
        Some(t)
    }

    /// `W(k, r)`: completions once a layer has `k` masses and `r` cells remain (`r ≥ 1`).
    fn weight(&self, k: usize, r: usize) -> Option<u128> {
        let mut w = 0u128;
        for s in k..=r {
            w = w.checked_add(self.binom[s - 1][k - 1].checked_mul(self.f[s][r - s])?)?;
        }
        Some(w)
    }

    fn total(&self) -> u128 {
        (1..=self.n).map(|b| self.f[b][self.n - b]).sum()
    }
}

fn table(n: usize) -> Table {
    assert!(n <= MAX_N, "enumerate: N = {n} exceeds MAX_N = {MAX_N}");
    Table::new(n).expect("counts up to MAX_N fit in u128")
}

/// How many layered fingerprints have `n` cells (0 for `n = 0`), without listing them.
///
/// Panics when `n > MAX_N` (the count would not fit in a `u128`); see [`checked_count`].
pub fn count(n: usize) -> u128 {
    if n == 0 {
        return 0;
    }
    table(n).total()
}

/// [`count`], or `None` when it does not fit in a `u128`.
pub fn checked_count(n: usize) -> Option<u128> {
    if n == 0 {
        return Some(0);
    }
    Table::new(n).map(|t| t.total())
}

/// The K-th of N deterministic parts of the list (`index` from 1 to `of`): the contiguous
/// slice of indices `[⌊(K−1)·T/N⌋, ⌊K·T/N⌋)` of the T fingerprints, so the shards in order
/// concatenate to the whole list and their lengths differ by at most one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub of: u64,
}

impl Shard {
    /// The whole list.
    pub const ALL: Shard = Shard { index: 1, of: 1 };

    pub fn new(index: u64, of: u64) -> Result<Shard, String> {
        if of == 0 {
            return Err("the number of shards N must be at least 1".into());
        }
        if index == 0 || index > of {
            return Err(format!(
                "shard {index} of {of} does not exist: K runs from 1 to N = {of}"
            ));
        }
        Ok(Shard { index, of })
    }

    /// This shard's half-open index range within a list of `total` items.
    pub fn range(&self, total: u128) -> (u128, u128) {
        let at = |k: u64| -> u128 {
            // ⌊k·T/N⌋ without overflow: T = q·N + r.
            let (n, k) = (self.of as u128, k as u128);
            let (q, r) = (total / n, total % n);
            q * k + r * k / n
        };
        (at(self.index - 1), at(self.index))
    }
}

impl FromStr for Shard {
    type Err = String;
    /// `K/N`, e.g. `3/8`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let Some((k, n)) = s.split_once('/') else {
            return Err(format!(
                "`{s}` is not K/N (e.g. `3/8`: the third of eight shards)"
            ));
        };
        let num = |x: &str, what: &str| {
            x.trim()
                .parse::<u64>()
                .map_err(|_| format!("`{x}` in `{s}` is not a {what}: write K/N, e.g. `3/8`"))
        };
        Shard::new(num(k, "shard number K")?, num(n, "shard count N")?)
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.of)
    }
}

/// One inner layer of the fingerprint being built: how the previous layer's `p` cells are
/// partitioned (`rgs`, block `rgs[i]` takes cell i), into `k` masses, which send `sent` cells
/// in all, `comp[j]` from mass j; `r` cells remained before this layer.
#[derive(Clone, Debug, Default)]
struct Level {
    p: usize,
    r: usize,
    rgs: Vec<usize>,
    k: usize,
    sent: usize,
    comp: Vec<usize>,
    prefix_max: Vec<usize>,
}

impl Level {
    /// The first choice: one mass takes everything and sends one cell.
    fn reset(&mut self, p: usize, r: usize) {
        self.p = p;
        self.r = r;
        self.rgs.clear();
        self.rgs.resize(p, 0);
        self.k = 1;
        self.sent = 1;
        self.first_comp();
    }

    fn first_comp(&mut self) {
        self.comp.clear();
        self.comp.resize(self.k - 1, 1);
        self.comp.push(self.sent - self.k + 1);
    }

    /// The lexicographically next composition of `sent` into `k` parts.
    fn next_comp(&mut self) -> bool {
        let k = self.k;
        let Some(j) = (1..k).rev().find(|&j| self.comp[j] > 1) else {
            return false;
        };
        self.comp[j - 1] += 1;
        let last = self.comp[j] - 1;
        for c in &mut self.comp[j..k - 1] {
            *c = 1;
        }
        self.comp[k - 1] = last;
        true
    }

    /// The lexicographically next restricted-growth string with at most `min(p, r)` blocks.
    fn next_rgs(&mut self) -> bool {
        let cap = self.p.min(self.r);
        self.prefix_max.clear();
        let mut m = 0;
        for &v in &self.rgs {
            self.prefix_max.push(m); // max of rgs[..i]
            m = m.max(v);
        }
        for i in (1..self.p).rev() {
            let pm = self.prefix_max[i];
            if self.rgs[i] <= pm && self.rgs[i] + 1 < cap {
                self.rgs[i] += 1;
                let top = pm.max(self.rgs[i]);
                for v in &mut self.rgs[i + 1..] {
                    *v = 0;
                }
                self.k = top + 1;
                return true;
            }
        }
        false
    }

    fn step(&mut self) -> bool {
        if self.next_comp() {
            return true;
        }
        if self.sent < self.r {
            self.sent += 1;
            self.first_comp();
            return true;
        }
        if self.next_rgs() {
            self.sent = self.k;
            self.first_comp();
            return true;
        }
        false
    }

    fn write(&self, layer: &mut Vec<FpMass>) {
        layer.truncate(self.k);
        while layer.len() < self.k {
            layer.push(FpMass {
                front: Some(Vec::new()),
                back: None,
            });
        }
        for (m, &c) in layer.iter_mut().zip(&self.comp) {
            m.front.get_or_insert_with(Vec::new).clear();
            m.back = Some(c);
        }
        for (i, &b) in self.rgs.iter().enumerate() {
            if let Some(f) = layer[b].front.as_mut() {
                f.push(i);
            }
        }
    }
}

/// Streams the layered fingerprints with N cells in the order of the module doc, or a
/// contiguous slice of them, over one reusable buffer.
///
/// [`Enumerator::advance`] lends each fingerprint (no allocation per item once warm);
/// the [`Iterator`] implementation clones it.
///
/// ```
/// use cellc::topology::enumerate::Enumerator;
/// let mut e = Enumerator::new(3);
/// let mut all = Vec::new();
/// while let Some(fp) = e.advance() {
///     all.push(fp.to_string());
/// }
/// assert_eq!(all.len(), 4);
/// assert_eq!(all[0], "[# | 1 | 1 | 1 ; 1 | 1 | 1 | #]");
/// ```
#[derive(Clone, Debug)]
pub struct Enumerator {
    n: usize,
    /// Cells leaving the left end.
    first: usize,
    levels: Vec<Level>,
    depth: usize,
    fp: Fingerprint,
    /// Index of the next item, and the end of the range.
    next: u128,
    end: u128,
    /// The state holds an item not yet handed out.
    fresh: bool,
}

impl Enumerator {
    /// Every fingerprint with `n` cells. Panics if `n > MAX_N`.
    pub fn new(n: usize) -> Enumerator {
        Enumerator::range(n, 0, u128::MAX)
    }

    /// Only the given shard of the list.
    pub fn shard(n: usize, shard: Shard) -> Enumerator {
        let (a, b) = shard.range(count(n));
        Enumerator::range(n, a, b)
    }

    /// The fingerprints with indices `start..end` of the list (clamped to its length),
    /// reached by unranking `start`, not by listing what comes before it.
    pub fn range(n: usize, start: u128, end: u128) -> Enumerator {
        let mut e = Enumerator {
            n,
            first: 1,
            levels: Vec::new(),
            depth: 0,
            fp: Fingerprint { layers: Vec::new() },
            next: start,
            end: 0,
            fresh: true,
        };
        if n == 0 {
            return e;
        }
        let t = table(n);
        let total = t.total();
        e.end = end.min(total);
        if start < e.end {
            e.unrank(&t, start);
            e.sync(0);
        }
        e
    }

    /// The number of cells.
    pub fn cells(&self) -> usize {
        self.n
    }

    /// The index (in the full list) of the fingerprint the next call to `advance` gives.
    pub fn position(&self) -> u128 {
        self.next
    }

    /// How many fingerprints are still to come.
    pub fn remaining(&self) -> u128 {
        self.end.saturating_sub(self.next)
    }

    /// The next fingerprint, lent until the next call.
    pub fn advance(&mut self) -> Option<&Fingerprint> {
        if self.next >= self.end {
            return None;
        }
        if !self.fresh {
            let mut d = self.depth;
            loop {
                if d == 0 {
                    self.first += 1;
                    debug_assert!(self.first <= self.n);
                    break;
                }
                if self.levels[d - 1].step() {
                    break;
                }
                d -= 1;
            }
            self.depth = d;
            self.fill();
            self.sync(d);
        }
        self.fresh = false;
        self.next += 1;
        Some(&self.fp)
    }

    /// Cells of the deepest layer so far and cells still to place.
    fn frontier(&self) -> (usize, usize) {
        if self.depth == 0 {
            (self.first, self.n - self.first)
        } else {
            let l = &self.levels[self.depth - 1];
            (l.sent, l.r - l.sent)
        }
    }

    fn push_level(&mut self) -> &mut Level {
        if self.levels.len() == self.depth {
            self.levels.push(Level::default());
        }
        self.depth += 1;
        &mut self.levels[self.depth - 1]
    }

    /// Extend with first choices until no cells remain.
    fn fill(&mut self) {
        loop {
            let (p, r) = self.frontier();
            if r == 0 {
                return;
            }
            self.push_level().reset(p, r);
        }
    }

    /// Rewrite the fingerprint's layers from layer `from` on (layer j ≥ 1 is level j − 1).
    fn sync(&mut self, from: usize) {
        let (p, _) = self.frontier();
        let layers = &mut self.fp.layers;
        layers.truncate(self.depth + 2);
        while layers.len() < self.depth + 2 {
            layers.push(Vec::new());
        }
        if from == 0 {
            let l0 = &mut layers[0];
            l0.truncate(1);
            if l0.is_empty() {
                l0.push(FpMass {
                    front: None,
                    back: None,
                });
            }
            l0[0].front = None;
            l0[0].back = Some(self.first);
        }
        let from = from.max(1);
        for (layer, level) in layers[from..=self.depth]
            .iter_mut()
            .zip(&self.levels[from - 1..])
        {
            level.write(layer);
        }
        let end = &mut layers[self.depth + 1];
        end.truncate(1);
        if end.is_empty() {
            end.push(FpMass {
                front: Some(Vec::new()),
                back: None,
            });
        }
        let f = end[0].front.get_or_insert_with(Vec::new);
        f.clear();
        f.extend(0..p);
        end[0].back = None;
    }

    /// Set the state to the fingerprint with index `idx` (< total).
    fn unrank(&mut self, t: &Table, mut idx: u128) {
        let n = self.n;
        let mut b = 1;
        loop {
            let c = t.f[b][n - b];
            if idx < c {
                break;
            }
            idx -= c;
            b += 1;
        }
        self.first = b;
        self.depth = 0;
        let (mut p, mut r) = (b, n - b);
        let mut d = Vec::new();
        while r > 0 {
            // Weighted completions of a restricted-growth prefix: d[i][m] for prefix length i
            // with m blocks used, weight W(k, r) for the final block count k.
            let w: Vec<u128> = (0..=p)
                .map(|k| {
                    if k == 0 || k > r {
                        0
                    } else {
                        t.weight(k, r).unwrap_or(0)
                    }
                })
                .collect();
            d.clear();
            d.resize((p + 1) * (p + 2), 0u128);
            let at = |i: usize, m: usize| i * (p + 2) + m;
            for m in 1..=p {
                d[at(p, m)] = w[m];
            }
            for i in (1..p).rev() {
                for m in 1..=i {
                    d[at(i, m)] = (m as u128) * d[at(i + 1, m)] + d[at(i + 1, m + 1)];
                }
            }
            let lv = self.push_level();
            lv.p = p;
            lv.r = r;
            lv.rgs.clear();
            lv.rgs.push(0);
            let mut m = 1;
            for i in 1..p {
                let same = d[at(i + 1, m)];
                let all_same = same * m as u128;
                if idx < all_same {
                    lv.rgs.push((idx / same) as usize);
                    idx %= same;
                } else {
                    idx -= all_same;
                    lv.rgs.push(m);
                    m += 1;
                }
            }
            let k = m;
            lv.k = k;
            let mut s = k;
            loop {
                let blk = t.binom[s - 1][k - 1] * t.f[s][r - s];
                if idx < blk {
                    break;
                }
                idx -= blk;
                s += 1;
            }
            lv.sent = s;
            let sub = t.f[s][r - s];
            let mut ci = idx / sub;
            idx %= sub;
            lv.comp.clear();
            let mut left = s;
            for j in 0..k {
                let q = k - j;
                if q == 1 {
                    lv.comp.push(left);
                    break;
                }
                let mut a = 1;
                loop {
                    let c = t.binom[left - a - 1][q - 2];
                    if ci < c {
                        break;
                    }
                    ci -= c;
                    a += 1;
                }
                lv.comp.push(a);
                left -= a;
            }
            p = s;
            r -= s;
        }
        debug_assert_eq!(idx, 0);
    }
}

impl Iterator for Enumerator {
    type Item = Fingerprint;
    fn next(&mut self) -> Option<Fingerprint> {
        self.advance().cloned()
    }
    fn size_hint(&self) -> (usize, Option<usize>) {
        let r = self.remaining();
        let n = usize::try_from(r).unwrap_or(usize::MAX);
        (n, usize::try_from(r).ok())
    }
}

/// Call `visit` on every fingerprint with `n` cells, in order, over one reusable buffer.
pub fn for_each(n: usize, mut visit: impl FnMut(&Fingerprint)) {
    let mut e = Enumerator::new(n);
    while let Some(fp) = e.advance() {
        visit(fp);
    }
}

/// Append the text form of `fp` (exactly its `Display`, docs/method.md §4) to `out`, without
/// intermediate strings: the fast path for listing millions of fingerprints.
pub fn write_text(fp: &Fingerprint, out: &mut Vec<u8>) {
    fn mask(bits: &[usize], out: &mut Vec<u8>) {
        let top = bits.iter().copied().max().unwrap_or(0);
        let digits = top / 4 + 1;
        let start = out.len();
        out.resize(start + digits, 0);
        for &b in bits {
            let at = start + digits - 1 - b / 4;
            out[at] |= 1 << (b % 4);
        }
        for d in &mut out[start..] {
            *d = b"0123456789ABCDEF"[*d as usize];
        }
    }
    fn num(mut v: usize, out: &mut Vec<u8>) {
        let mut buf = [0u8; 20];
        let mut i = buf.len();
        loop {
            i -= 1;
            buf[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        out.extend_from_slice(&buf[i..]);
    }
    out.push(b'[');
    for front in [true, false] {
        if !front {
            out.extend_from_slice(b" ; ");
        }
        for (k, layer) in fp.layers.iter().enumerate() {
            if k > 0 {
                out.extend_from_slice(b" | ");
            }
            for (i, m) in layer.iter().enumerate() {
                if i > 0 {
                    out.extend_from_slice(b", ");
                }
                match (front, &m.front, m.back) {
                    (true, Some(bits), _) => mask(bits, out),
                    (false, _, Some(c)) => num(c, out),
                    _ => out.push(b'#'),
                }
            }
        }
    }
    out.push(b']');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_match_the_thesis() {
        let c: Vec<u128> = (1..=10).map(count).collect();
        assert_eq!(c, vec![1, 2, 4, 9, 23, 65, 199, 653, 2283, 8467]);
        assert!(checked_count(MAX_N).is_some());
        assert!(checked_count(MAX_N + 1).is_none());
    }

    #[test]
    fn shard_parsing() {
        assert_eq!("3/8".parse::<Shard>(), Ok(Shard { index: 3, of: 8 }));
        assert!("0/8".parse::<Shard>().is_err());
        assert!("9/8".parse::<Shard>().is_err());
        assert!("3".parse::<Shard>().is_err());
        assert!("a/b".parse::<Shard>().is_err());
        let s = Shard::new(2, 3).unwrap();
        assert_eq!(s.range(10), (3, 6));
    }
}
