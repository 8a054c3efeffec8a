//! Disjoint sets over `0..n` (union-find with path halving), shared by the compiler (orbits
//! of automorphisms, connected nodes of a system) and the steady-state solve (coupled
//! unknowns).

/// Disjoint sets of the indices `0..n`; each set is named by one of its members, its root.
#[derive(Clone, Debug, Default)]
pub struct UnionFind {
    parent: Vec<usize>,
}

impl UnionFind {
    /// `n` singletons.
    pub fn new(n: usize) -> UnionFind {
        UnionFind {
            parent: (0..n).collect(),
        }
    }

    /// How many indices (not sets) there are.
    pub fn len(&self) -> usize {
        self.parent.len()
    }

    pub fn is_empty(&self) -> bool {
        self.parent.is_empty()
    }

    /// The root of the set holding `x`.
    pub fn find(&mut self, mut x: usize) -> usize {
        while self.parent[x] != x {
            let up = self.parent[self.parent[x]];
            self.parent[x] = up;
            x = up;
        }
        x
    }

    /// Merge the sets of `a` and `b`; the root of `b`'s set becomes the root of both (callers
    /// that order the sets by root rely on this choice).
    pub fn union(&mut self, a: usize, b: usize) {
        let (ra, rb) = (self.find(a), self.find(b));
        self.parent[ra] = rb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_and_keeps_the_second_root() {
        let mut u = UnionFind::new(5);
        u.union(0, 1);
        u.union(3, 4);
        assert_eq!(u.find(0), 1);
        assert_eq!(u.find(3), 4);
        u.union(1, 4);
        assert_eq!(u.find(0), 4);
        assert_eq!(u.find(2), 2);
        assert_eq!(u.len(), 5);
    }
}
