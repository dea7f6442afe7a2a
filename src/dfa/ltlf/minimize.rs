//! Minimization by partition refinement (Moore 1956): states start split by
//! acceptance and are split again by the blocks of their successors until
//! no block splits; the blocks are the states of the minimal automaton.

/// A complete automaton: `delta[q][letter]`, state 0 initial.
pub struct Complete {
    pub delta: Vec<Vec<usize>>,
    pub accepting: Vec<bool>,
}

/// The minimal automaton of `a` (every state of `a` is reachable), its
/// states numbered breadth-first from the initial one, letters in order.
pub fn minimize(a: &Complete) -> Complete {
    let n = a.delta.len();
    let mut block: Vec<usize> = a.accepting.iter().map(|&x| x as usize).collect();
    let mut n_blocks = block
        .iter()
        .copied()
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    loop {
        let mut keys: std::collections::HashMap<(usize, Vec<usize>), usize> = Default::default();
        let mut next = vec![0; n];
        for q in 0..n {
            let key = (block[q], a.delta[q].iter().map(|&t| block[t]).collect());
            let fresh = keys.len();
            next[q] = *keys.entry(key).or_insert(fresh);
        }
        let m = keys.len();
        block = next;
        if m == n_blocks {
            break;
        }
        n_blocks = m;
    }
    // Renumber the blocks breadth-first from the initial state's.
    let mut id = vec![usize::MAX; n_blocks];
    let mut rep = Vec::new();
    id[block[0]] = 0;
    rep.push(0);
    let mut i = 0;
    while i < rep.len() {
        for &t in &a.delta[rep[i]] {
            if id[block[t]] == usize::MAX {
                id[block[t]] = rep.len();
                rep.push(t);
            }
        }
        i += 1;
    }
    Complete {
        delta: rep
            .iter()
            .map(|&q| a.delta[q].iter().map(|&t| id[block[t]]).collect())
            .collect(),
        accepting: rep.iter().map(|&q| a.accepting[q]).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_equivalent_states_and_numbers_breadth_first() {
        // Over {a, b}: "ends in an accepting state after an a"; states 1 and
        // 2 are equivalent (both accepting, same successors).
        let a = Complete {
            delta: vec![vec![1, 0], vec![2, 0], vec![1, 0]],
            accepting: vec![false, true, true],
        };
        let m = minimize(&a);
        assert_eq!(m.delta, vec![vec![1, 0], vec![1, 0]]);
        assert_eq!(m.accepting, vec![false, true]);
    }
}
