//! Layout of a model's optional states: each potential state ("slot") is present or
//! bypassed (zero time constant); present slots get consecutive local indices in slot order.

use std::sync::OnceLock;

/// Local indices of up to `N ≤ 8` optional state slots.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StateLayout<const N: usize> {
    pos: [u8; N],
    len: usize,
    mask: usize,
}

/// Marker for an absent slot.
const ABSENT: u8 = u8::MAX;

impl<const N: usize> StateLayout<N> {
    /// Layout with the slots flagged `true` present.
    pub fn new(present: [bool; N]) -> Self {
        assert!(N <= 8, "StateLayout supports at most 8 slots");
        let mut pos = [ABSENT; N];
        let mut len = 0;
        let mut mask = 0;
        for (slot, &p) in present.iter().enumerate() {
            if p {
                pos[slot] = len as u8;
                len += 1;
                mask |= 1 << slot;
            }
        }
        StateLayout { pos, len, mask }
    }

    /// Local index of `slot`, if present.
    #[inline]
    pub fn get(&self, slot: usize) -> Option<usize> {
        match self.pos[slot] {
            ABSENT => None,
            p => Some(p as usize),
        }
    }

    /// Number of present states.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no slot is present.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Names of the present states, from the full slot names `all`; `table` caches every
    /// subset once per model so the result is `'static`.
    pub fn names(
        &self,
        all: &'static [&'static str; N],
        table: &'static OnceLock<Vec<Vec<&'static str>>>,
    ) -> &'static [&'static str] {
        let subsets = table.get_or_init(|| {
            (0..1usize << N)
                .map(|m| {
                    all.iter()
                        .enumerate()
                        .filter(|(i, _)| m & (1 << i) != 0)
                        .map(|(_, n)| *n)
                        .collect()
                })
                .collect()
        });
        &subsets[self.mask]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static ALL: [&str; 3] = ["a", "b", "c"];
    static TABLE: OnceLock<Vec<Vec<&'static str>>> = OnceLock::new();

    #[test]
    fn present_slots_are_numbered_in_order() {
        let l = StateLayout::new([true, false, true]);
        assert_eq!((l.get(0), l.get(1), l.get(2)), (Some(0), None, Some(1)));
        assert_eq!(l.len(), 2);
        assert_eq!(l.names(&ALL, &TABLE), &["a", "c"]);
        let full = StateLayout::new([true; 3]);
        assert_eq!(full.names(&ALL, &TABLE), &["a", "b", "c"]);
    }
}
