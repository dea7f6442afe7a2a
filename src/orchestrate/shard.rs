//! `--shard I/N`: one machine's part of a planned run list, for Slurm job
//! arrays or GNU parallel. The plan (environments × methods × seeds, or a
//! sweep's values, or a search's trials) is built the same way on every
//! shard, independently of what is on disk, and run `k` of it (counting from
//! 0) belongs to shard `k mod N + 1`; `cadent merge` joins the shards' trees
//! into exactly the files one machine would have written.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Part `index` (1-based) of `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    pub index: usize,
    pub count: usize,
}

impl Shard {
    /// Parses `I/N` with `1 ≤ I ≤ N`.
    pub fn parse(text: &str) -> Result<Shard> {
        let bad = |why: &str| {
            Error::Input(format!(
                "--shard `{text}`: {why}; expected I/N with 1 <= I <= N, e.g. --shard 2/8"
            ))
        };
        let (i, n) = text.split_once('/').ok_or_else(|| bad("no `/`"))?;
        let index: usize = i
            .trim()
            .parse()
            .map_err(|_| bad("I is not a whole number"))?;
        let count: usize = n
            .trim()
            .parse()
            .map_err(|_| bad("N is not a whole number"))?;
        if count == 0 || index == 0 || index > count {
            return Err(bad("out of range"));
        }
        Ok(Shard { index, count })
    }

    /// Whether planned run `k` (0-based) is this shard's.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count == self.index - 1
    }

    /// This shard's items of a plan, in plan order.
    pub fn select<T>(&self, items: Vec<T>) -> Vec<T> {
        items
            .into_iter()
            .enumerate()
            .filter(|(k, _)| self.owns(*k))
            .map(|(_, x)| x)
            .collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_partition_the_plan() {
        let n = 3;
        let mut seen = [0; 10];
        for i in 1..=n {
            let s = Shard::parse(&format!("{i}/{n}")).unwrap();
            for k in s.select((0..10).collect()) {
                seen[k] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
        for bad in ["0/3", "4/3", "1/0", "x/2", "1-2", "2"] {
            let e = Shard::parse(bad).unwrap_err().to_string();
            assert!(e.contains("--shard") && e.contains("I/N"), "{bad}: {e}");
        }
    }
}
