use cadent::config::EnvConfig;
use cadent::env::Variant;
use rand::{Rng, SeedableRng};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: u64 = args[2].parse().unwrap();
    let variant = if args.get(3).map(|s| s.as_str()) == Some("target") { Variant::Target } else { Variant::Source };
    let cfg = EnvConfig::load(&args[1], &[]).unwrap();
    let mut env = cfg.build(variant).unwrap();
    let spec = env.spec().clone();
    let comp = cfg.file.rewards.completion;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let (mut succ, mut fail, mut events) = (0, 0, std::collections::BTreeMap::new());
    let t0 = std::time::Instant::now();
    for ep in 0..n {
        env.reset(ep);
        let mut word = vec![];
        loop {
            let a = rng.random_range(0..spec.n_actions());
            let st = env.step(a).unwrap();
            let k = ((st.reward - cfg.file.rewards.step) / cfg.file.rewards.subgoal).round();
            for l in st.labels.iter() { if k >= 1.0 || st.terminated { word.push(spec.labels[l].clone()); } }
            if st.terminated { if st.reward > comp * 0.5 { succ += 1 } else { fail += 1 } }
            if st.terminated || st.truncated { break; }
        }
        *events.entry(word.len()).or_insert(0) += 1;
    }
    println!("{} {:?}: {n} episodes, {succ} completions, {fail} failures, {:.1}s; word lengths {:?}", args[1], variant, t0.elapsed().as_secs_f64(), events);
}
