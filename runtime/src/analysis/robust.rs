//! Robustness: the critical cell and the worst failure force function (WFFF, thesis §5.1).
//!
//! A broken cell is removed, and with it every cell left dangling (see [`super::prune`]).
//! The caller gives the force function of what is left (`force_of`): by a static solve of
//! the surviving cells ([`super::StaticArray::sub_force_function`], no re-stamping), or by
//! re-stamping the rest with the compiler (the reference path of the tests). It gives the
//! force that survives. For k breaks the WFFF is the force
//! function after the k cells whose loss leaves the least maximum force: found exactly, by
//! trying every k-subset, when there are at most `exact_limit` of them, otherwise greedily
//! (the worst k−1 set plus the worst further cell), and then flagged as heuristic.

use std::collections::HashMap;

use super::graph::{mclu, prune};
use super::SubArray;
use super::{AnalysisError, ForceFunction, Layout};

/// The force function after k breaks.
#[derive(Clone, Debug, PartialEq)]
pub struct Wfff {
    pub k: usize,
    /// The broken cells (0-based, original numbering).
    pub broken: Vec<usize>,
    /// Maximum force left (0 when the ends are disconnected).
    pub max_force: f64,
    /// Fraction of the maximum force lost, 0…1.
    pub loss: f64,
    /// End-to-end stiffness left.
    pub stiffness: f64,
    /// Sensitivity of the tension to each control input (in the original control order).
    pub sensitivity: Vec<f64>,
    /// Found by exhaustive search (else greedily).
    pub exact: bool,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Robustness {
    pub mclu: usize,
    /// The cell whose break loses the most maximum force (0-based).
    pub critical_cell: usize,
    /// The fraction of the maximum force it loses.
    pub critical_cell_loss: f64,
    /// k = 1 … min(k_max, mclu).
    pub wfff: Vec<Wfff>,
}

#[derive(Clone)]
struct Left {
    max_force: f64,
    stiffness: f64,
    sensitivity: Vec<f64>,
}

/// Critical cell and WFFF for k = 1 … min(k_max, MCLU). `max_force` is the intact array's.
pub fn robustness<F>(
    layout: &Layout,
    max_force: f64,
    k_max: usize,
    exact_limit: usize,
    mut force_of: F,
) -> Result<Robustness, AnalysisError>
where
    F: FnMut(&SubArray) -> Result<ForceFunction, AnalysisError>,
{
    let n = layout.cells();
    let cut = mclu(layout);
    if cut == 0 {
        return Err(AnalysisError::EndsNotConnected);
    }
    let nc = layout.control_cells.len();
    let mut cache: HashMap<Vec<usize>, Left> = HashMap::new();
    let mut broken = vec![false; n];
    let mut eval = |set: &[usize]| -> Result<Left, AnalysisError> {
        broken.iter_mut().for_each(|b| *b = false);
        for &c in set {
            broken[c] = true;
        }
        let Some(sub) = prune(layout, &broken) else {
            return Ok(Left {
                max_force: 0.0,
                stiffness: 0.0,
                sensitivity: vec![0.0; nc],
            });
        };
        // keyed by the cells gone (broken or left dangling): the same sub-array, and few
        // cells a key, where the surviving ones would be nearly all of a large array each
        let mut kept = vec![false; n];
        for &c in &sub.cells {
            kept[c] = true;
        }
        let gone: Vec<usize> = (0..n).filter(|&c| !kept[c]).collect();
        if let Some(l) = cache.get(&gone) {
            return Ok(l.clone());
        }
        let ff = force_of(&sub)?;
        let l = Left {
            max_force: ff.max_force(),
            stiffness: ff.tension[1],
            sensitivity: ff.tension_controls().to_vec(),
        };
        cache.insert(gone, l.clone());
        Ok(l)
    };
    // classes of interchangeable cells (see `Layout::cell_kind`); a search tries one of each
    let class = classes(layout);
    let mut wfff: Vec<Wfff> = Vec::new();
    let mut worst_prev: Vec<usize> = Vec::new();
    for k in 1..=k_max.min(cut) {
        let exact = binom_at_most(n, k, exact_limit);
        let mut best: Option<(Vec<usize>, Left)> = None;
        let mut consider = |set: Vec<usize>, best: &mut Option<(Vec<usize>, Left)>| {
            let l = eval(&set)?;
            let better = match best {
                None => true,
                Some(b) => l.max_force < b.1.max_force - 1e-12 * max_force.abs(),
            };
            if better {
                *best = Some((set, l));
            }
            Ok::<(), AnalysisError>(())
        };
        if k == 1 {
            for c in (0..n).filter(|&c| class[c] == c) {
                consider(vec![c], &mut best)?;
            }
        } else if exact {
            let mut idx: Vec<usize> = (0..k).collect();
            loop {
                consider(idx.clone(), &mut best)?;
                // next k-combination in lexicographic order
                let Some(i) = (0..k).rev().find(|&i| idx[i] < n - k + i) else {
                    break;
                };
                idx[i] += 1;
                for j in i + 1..k {
                    idx[j] = idx[j - 1] + 1;
                }
            }
        } else {
            let mut tried = std::collections::HashSet::new();
            for (c, &cl) in class.iter().enumerate() {
                if worst_prev.contains(&c) || !tried.insert(cl) {
                    continue;
                }
                let mut set = worst_prev.clone();
                set.push(c);
                set.sort_unstable();
                consider(set, &mut best)?;
            }
        }
        let (set, l) = best.expect("k ≤ MCLU ≤ cells");
        worst_prev = set.clone();
        wfff.push(Wfff {
            k,
            broken: set,
            loss: loss(max_force, l.max_force),
            max_force: l.max_force,
            stiffness: l.stiffness,
            sensitivity: l.sensitivity,
            exact,
        });
    }
    let first = &wfff[0];
    Ok(Robustness {
        mclu: cut,
        critical_cell: first.broken[0],
        critical_cell_loss: first.loss,
        wfff,
    })
}

/// Each cell's class of interchangeable cells, as the class's first cell: cells between
/// the same nodes, of the same kind and on the same shared controls (a control that drives
/// one cell alone is part of its kind, see [`Layout::cell_kind`]); every cell its own class
/// when the layout has no kinds. Each class is tried once, so an array of n parallel cells
/// with a control each is one class, not n.
fn classes(layout: &Layout) -> Vec<usize> {
    let n = layout.cells();
    let mut class: Vec<usize> = (0..n).collect();
    if layout.cell_kind.len() == n {
        let mut controls: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (v, cs) in layout.control_cells.iter().enumerate() {
            if cs.len() < 2 {
                continue;
            }
            for &c in cs {
                controls[c].push(v);
            }
        }
        let mut first: HashMap<(usize, usize, usize, Vec<usize>), usize> = HashMap::new();
        for c in 0..n {
            let key = (
                layout.left[c],
                layout.right[c],
                layout.cell_kind[c],
                std::mem::take(&mut controls[c]),
            );
            class[c] = *first.entry(key).or_insert(c);
        }
    }
    class
}

fn loss(before: f64, after: f64) -> f64 {
    if before == 0.0 {
        0.0
    } else {
        (1.0 - after / before).clamp(0.0, 1.0)
    }
}

/// Whether C(n, k) ≤ limit (without overflow).
fn binom_at_most(n: usize, k: usize, limit: usize) -> bool {
    let mut c: u128 = 1;
    for i in 0..k {
        c = c * (n - i) as u128 / (i + 1) as u128;
        if c > limit as u128 {
            return false;
        }
    }
    true
}
