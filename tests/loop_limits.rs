//! The hand-inlined limits of `benches/loops.rs` do exactly what the
//! library's learning loop does: from the same start, the same episodes give
//! the same returns, steps and Q-table, bit for bit (so the bench ratios
//! measure the abstractions, not different work).

#[path = "../benches/support/limits.rs"]
mod limits;

use cadent::learn::Method;
use cadent::EnvConfig;
use limits::{DqLimit, LibLoop, McLimit};

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn mountain_car_limit_is_the_library_loop() {
    let cfg = EnvConfig::load("mountain_car", &[]).unwrap();
    let mut lib = LibLoop::new(cfg.clone(), Method::NoTransfer);
    let mut lim = McLimit::new(&cfg);
    let mut goals = 0;
    for ep in 0..2000 {
        let st = lib.episode(ep);
        let (ret, steps) = lim.episode(ep);
        assert_eq!(
            (st.ret.to_bits(), st.steps),
            (ret.to_bits(), steps),
            "episode {ep}"
        );
        goals += st.terminated as u32;
    }
    assert_eq!(bits(lib.learner.q.values()), bits(&lim.q));
    assert!(goals > 0, "some episode should reach the goal");
}

#[test]
fn dungeon_quest_limits_are_the_library_loop() {
    let cfg = EnvConfig::load("dungeon_quest", &[]).unwrap();
    for m in [Method::NoTransfer, Method::Cadent] {
        let mut lib = LibLoop::new(cfg.clone(), m);
        let mut lim = DqLimit::new(&cfg, m);
        let mut ended = 0;
        for ep in 0..150 {
            let st = lib.episode(ep);
            let (ret, steps) = lim.episode(ep);
            assert_eq!(
                (st.ret.to_bits(), st.steps),
                (ret.to_bits(), steps),
                "{m} episode {ep}"
            );
            ended += st.terminated as u32;
        }
        assert_eq!(bits(lib.learner.q.values()), bits(&lim.q), "{m}");
        assert!(ended > 0, "{m}: some episode should meet the dragon");
        if m == Method::Cadent {
            assert_eq!(bits(lib.learner.volatility()), bits(lim.volatility()));
            let t = lib.gate.as_ref().unwrap().finish();
            let (abs_td, blocked, reward_updates) = lim.gate();
            assert_eq!(t.blocked_td_share, blocked / abs_td);
            assert_eq!(t.reward_updates, reward_updates);
        }
    }
}
