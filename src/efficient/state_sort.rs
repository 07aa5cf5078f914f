//! State sorting (section 6.5): the order in which `per_draw` issues its draws, and the state
//! switches that order costs. A draw needs its shader's pipeline and its material's bind
//! group; drawn in tree order the pipeline and the material change almost every draw, sorted
//! by (shader, material) each changes only when its group ends. The render pass issues the
//! draws in [`order`] and sets state only where [`switches`] counts a change.

/// The state one draw needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DrawState {
    pub shader: u32,
    pub material: u32,
}

/// The draws in the order they are issued: tree order, or sorted by state (stable, so trees
/// of one state keep their order).
pub fn order(states: &[DrawState], sorted: bool) -> Vec<u32> {
    let mut order: Vec<u32> = (0..states.len() as u32).collect();
    if sorted {
        order.sort_by_key(|&i| states.get(i as usize).copied());
    }
    order
}

/// The switches a frame makes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Switches {
    /// Pipeline binds (the first counts).
    pub pipelines: u32,
    /// Material bind-group binds (the first counts).
    pub materials: u32,
}

/// The switches of drawing `states` in `order`: a bind whenever the draw's state differs from
/// the previous draw's.
pub fn switches(states: &[DrawState], order: &[u32]) -> Switches {
    let mut out = Switches::default();
    let mut last: Option<DrawState> = None;
    for s in order.iter().filter_map(|&i| states.get(i as usize)) {
        if last.is_none_or(|l| l.shader != s.shader) {
            out.pipelines += 1;
        }
        if last.is_none_or(|l| l.material != s.material || l.shader != s.shader) {
            out.materials += 1;
        }
        last = Some(*s);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn states(n: u32, shaders: u32, materials: u32) -> Vec<DrawState> {
        (0..n)
            .map(|i| DrawState {
                shader: (i * 7 + i / 3) % shaders,
                material: (i * 5 + i / 2) % materials,
            })
            .collect()
    }

    #[test]
    fn sorting_leaves_one_switch_per_state_group() {
        let s = states(1000, 2, 8);
        let unsorted = switches(&s, &order(&s, false));
        let sorted = switches(&s, &order(&s, true));
        assert_eq!(sorted.pipelines, 2);
        assert_eq!(sorted.materials, 16, "each (shader, material) pair once");
        assert!(
            unsorted.pipelines > 300 && unsorted.materials > 800,
            "{unsorted:?}"
        );
    }

    #[test]
    fn the_sorted_order_is_a_permutation_and_stable() {
        let s = states(500, 2, 3);
        let o = order(&s, true);
        let mut seen = o.clone();
        seen.sort();
        assert_eq!(seen, (0..500).collect::<Vec<_>>());
        for w in o.windows(2) {
            let (a, b) = (s[w[0] as usize], s[w[1] as usize]);
            assert!(a < b || (a == b && w[0] < w[1]));
        }
        assert_eq!(switches(&[], &[]), Switches::default());
    }
}
