//! The local symbols of a cell variant: the one numbering the compiler stamps a cell's
//! equations with, its remainder's tape reads, and every consumer of [`crate::VariantInfo`]
//! and [`crate::RemainderInstance::syms`] decodes.
//!
//! 0 `xL`, 1 `xR`, 2 `vL`, 3 `vR`, 4 `t`, then the cell's states, then its inputs, then the
//! model's tunable params it reads, then its delay lines (the value each `delay(…)` reads).

pub const XL: u32 = 0;
pub const XR: u32 = 1;
pub const VL: u32 = 2;
pub const VR: u32 = 3;
pub const T: u32 = 4;
/// The first of the cell's states: the ends and time come before it.
pub const FIRST_STATE: u32 = 5;
/// The names of the symbols before [`FIRST_STATE`], as a cell's equations write them.
pub const FIXED_NAMES: [&str; FIRST_STATE as usize] = ["xL", "xR", "vL", "vR", "t"];

/// A local symbol by what it stands for; the index counts within its kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Local {
    XL,
    XR,
    VL,
    VR,
    T,
    State(usize),
    Input(usize),
    Param(usize),
    Delay(usize),
}

/// How many symbols of each kind a cell variant has after the fixed five.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LocalSymbols {
    pub states: usize,
    pub inputs: usize,
    pub params: usize,
    pub delays: usize,
}

impl LocalSymbols {
    /// The number of a symbol.
    pub fn id(&self, s: Local) -> u32 {
        let after = |n: usize, k: usize| FIRST_STATE + (n + k) as u32;
        match s {
            Local::XL => XL,
            Local::XR => XR,
            Local::VL => VL,
            Local::VR => VR,
            Local::T => T,
            Local::State(q) => after(0, q),
            Local::Input(i) => after(self.states, i),
            Local::Param(k) => after(self.states + self.inputs, k),
            Local::Delay(d) => after(self.states + self.inputs + self.params, d),
        }
    }

    /// What symbol `s` stands for (every number past the params is a delay line).
    pub fn local(&self, s: u32) -> Local {
        match s {
            XL => Local::XL,
            XR => Local::XR,
            VL => Local::VL,
            VR => Local::VR,
            T => Local::T,
            s => {
                let k = (s - FIRST_STATE) as usize;
                let (q, i, p) = (self.states, self.inputs, self.params);
                if k < q {
                    Local::State(k)
                } else if k < q + i {
                    Local::Input(k - q)
                } else if k < q + i + p {
                    Local::Param(k - q - i)
                } else {
                    Local::Delay(k - q - i - p)
                }
            }
        }
    }

    /// How many symbols there are.
    pub fn len(&self) -> usize {
        FIRST_STATE as usize + self.states + self.inputs + self.params + self.delays
    }

    /// Never: the five fixed symbols are always there.
    pub fn is_empty(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbering_round_trips() {
        let l = LocalSymbols {
            states: 2,
            inputs: 1,
            params: 2,
            delays: 1,
        };
        assert_eq!(l.len(), 11);
        for s in 0..l.len() as u32 {
            assert_eq!(l.id(l.local(s)), s);
        }
        assert_eq!(l.local(5), Local::State(0));
        assert_eq!(l.local(7), Local::Input(0));
        assert_eq!(l.local(9), Local::Param(1));
        assert_eq!(l.local(10), Local::Delay(0));
    }
}
