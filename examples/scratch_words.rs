use cadent::config::EnvConfig;
use cadent::infer::{sample, traces};
use cadent::store::Layout;
use std::collections::BTreeMap;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let cfg = EnvConfig::load(&args[1], &[]).unwrap();
    let n: u64 = args[2].parse().unwrap();
    let q = traces::teacher_table(&cfg, &Layout::new("/tmp/dfa-teachers"), true).unwrap();
    let pol = traces::Policy::Teacher(q);
    let eps = traces::collect(&cfg, &pol, n, 0, |_| {}).unwrap();
    let labels = cfg.dfa.labels();
    let s = sample::decode(&eps, &cfg.file.rewards, labels.len()).unwrap();
    let mut by: BTreeMap<(usize, String), usize> = BTreeMap::new();
    for (i, w) in s.words.iter().enumerate() {
        let txt: Vec<String> = w.events.iter().filter(|e| e.output != cadent::infer::rpni::Output::Unrewarded).map(|e| labels[e.label].clone()).collect();
        *by.entry((i % 6, format!("{} {:?}", txt.join(" "), w.end))).or_default() += 1;
    }
    for ((b, k), v) in by { println!("{b} {v:5} {k}"); }
}
