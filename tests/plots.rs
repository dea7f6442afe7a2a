//! Figures: files are valid SVG/PNG with the expected series, titles state
//! the smoothing window, flagged Q-tables show in legends, identical inputs
//! give byte-identical SVGs, and the DFA is drawn by cadent itself (no Graphviz).

use cadent::analysis::synthetic::{write_env, SyntheticEnv, SyntheticMethod};
use cadent::analysis::StatsConfig;
use cadent::orchestrate::report::{write_report_with, ReportOptions};
use cadent::plot::chart::{Figure, Panel, Series};
use cadent::plot::dfa::DfaFigures;
use cadent::plot::env_figures;
use plotters::style::RGBColor;
use std::path::Path;

const STEMS: [&str; 5] = [
    "reward_per_episode",
    "steps_per_episode",
    "reward_per_cumulative_steps",
    "ablation",
    "trust_per_episode",
];

fn synthetic(dir: &Path, methods: &[(&str, f64)]) {
    synthetic_named(dir, "plot_env", methods);
}

fn synthetic_named(dir: &Path, env: &str, methods: &[(&str, f64)]) {
    let methods = methods
        .iter()
        .map(|&(name, mid)| {
            let mut m = SyntheticMethod::new(name, mid);
            m.noise = 5.0;
            if name == "cadent" {
                m.q_out_of_range_seeds = vec![1];
            }
            m
        })
        .collect();
    let spec = SyntheticEnv {
        env: env.into(),
        episodes: 60,
        seeds: vec![0, 1, 2],
        seed_jitter: 0.05,
        methods,
        seed: 3,
    };
    write_env(dir, &spec).unwrap();
}

const ALL: [(&str, f64); 7] = [
    ("no_transfer", 0.5),
    ("ad", 0.4),
    ("pd", 0.45),
    ("cadent", 0.25),
    ("cadent_fixed_trust", 0.3),
    ("cadent_ad_only", 0.35),
    ("cadent_pd_only", 0.35),
];

fn options() -> ReportOptions {
    ReportOptions {
        stats: StatsConfig {
            bootstrap_resamples: 100,
            // The synthetic curves rise from −20 to 100; no file declares them.
            threshold: Some(40.0),
            return_range: Some((-20.0, 100.0)),
            ..StatsConfig::default()
        },
        figures: true,
    }
}

/// Tag balance of an XML document (elements open and close in order).
fn assert_well_formed_xml(text: &str, name: &str) {
    let mut stack: Vec<String> = Vec::new();
    let mut rest = text;
    let mut saw_root = false;
    while let Some(start) = rest.find('<') {
        let after = &rest[start + 1..];
        let end = after
            .find('>')
            .unwrap_or_else(|| panic!("{name}: unclosed tag"));
        let tag = &after[..end];
        rest = &after[end + 1..];
        if tag.starts_with('?') || tag.starts_with('!') {
            continue;
        }
        if let Some(closing) = tag.strip_prefix('/') {
            let open = stack
                .pop()
                .unwrap_or_else(|| panic!("{name}: stray </{closing}>"));
            assert_eq!(open, closing.trim(), "{name}: mismatched tags");
        } else if !tag.ends_with('/') {
            let n = tag.split_whitespace().next().unwrap().to_string();
            if stack.is_empty() {
                assert!(!saw_root, "{name}: two root elements");
                assert_eq!(n, "svg", "{name}: root is not <svg>");
                saw_root = true;
            }
            stack.push(n);
        }
    }
    assert!(
        saw_root && stack.is_empty(),
        "{name}: unbalanced: {stack:?}"
    );
}

/// The trimmed contents of every `<text>` element.
fn svg_texts(svg: &str) -> Vec<String> {
    svg.split("<text")
        .skip(1)
        .filter_map(|t| {
            let body = &t[t.find('>')? + 1..];
            Some(body[..body.find("</text>")?].trim().to_string())
        })
        .collect()
}

fn has_pixel(img: &image::RgbImage, c: RGBColor) -> bool {
    img.pixels().any(|p| p.0 == [c.0, c.1, c.2])
}

#[test]
fn figures_are_valid_svg_and_png_with_the_expected_series() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path(), &ALL);
    let report = write_report_with(dir.path(), &options()).unwrap();
    let figs = dir.path().join("plot_env/figures");
    let main_names = ["No Transfer", "AD", "PD", "CADENT"];
    let ablation_names = ["CADENT", "No Trust Gate", "AD Only", "PD Only"];
    for stem in STEMS {
        let svg_path = figs.join(format!("{stem}.svg"));
        let svg = std::fs::read_to_string(&svg_path).unwrap();
        assert_well_formed_xml(&svg, stem);
        // The window is 10% of 60 episodes.
        assert!(
            svg.contains("trailing moving average over 6 episodes"),
            "{stem}: no smoothing window in the title"
        );
        assert!(svg.contains("±1 standard error") && svg.contains("3 seeds"));
        let expected: &[&str] = match stem {
            "ablation" | "trust_per_episode" => &ablation_names,
            _ => &main_names,
        };
        let texts = svg_texts(&svg);
        for name in expected {
            assert!(
                texts.iter().any(|t| t == name),
                "{stem}: no legend entry {name}"
            );
        }
        if !matches!(stem, "ablation" | "trust_per_episode") {
            assert!(
                !texts.iter().any(|t| t == "AD Only"),
                "{stem}: ablations belong in their own figure"
            );
        }
        // The flagged method is marked in the legend.
        assert!(
            svg.contains("[Q out of range: 1/3 seeds]"),
            "{stem}: Q flag missing"
        );

        let png = image::open(figs.join(format!("{stem}.png")))
            .unwrap()
            .to_rgb8();
        let panels = if stem == "ablation" { 3 } else { 1 };
        assert_eq!(png.dimensions(), (1200, 70 + 600 * panels), "{stem}");
        // CADENT's red line is drawn.
        assert!(
            has_pixel(&png, RGBColor(214, 39, 40)),
            "{stem}: no CADENT pixels"
        );
    }
    let reward = std::fs::read_to_string(figs.join("reward_per_episode.svg")).unwrap();
    assert!(reward.contains("threshold 40"), "threshold line missing");
    // Every run's time to threshold and score: the survival and profile figures.
    for stem in ["survival", "profile"] {
        let svg = std::fs::read_to_string(figs.join(format!("{stem}.svg"))).unwrap();
        assert_well_formed_xml(&svg, stem);
        let texts = svg_texts(&svg);
        for name in main_names {
            // Survival legends add the seeds that reached: "No Transfer (3/3)".
            assert!(
                texts
                    .iter()
                    .any(|t| t == name || t.starts_with(&format!("{name} "))),
                "{stem}: no legend entry {name}: {texts:?}"
            );
        }
    }
    let texts = svg_texts(&reward);
    assert!(texts.iter().any(|t| t == "Episode"));
    assert!(texts.iter().any(|t| t == "Extrinsic return (smoothed)"));
    let cum = std::fs::read_to_string(figs.join("reward_per_cumulative_steps.svg")).unwrap();
    assert!(cum.contains("Cumulative environment steps"));
    // No temporary files are left behind.
    for entry in std::fs::read_dir(&figs).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "left over: {name}");
    }
    assert!(report.files.iter().all(|f| f.exists()));
}

#[test]
fn svgs_are_byte_identical_for_identical_inputs() {
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    synthetic(a.path(), &ALL);
    synthetic(b.path(), &ALL);
    write_report_with(a.path(), &options()).unwrap();
    write_report_with(b.path(), &options()).unwrap();
    for stem in STEMS {
        let f = format!("plot_env/figures/{stem}.svg");
        assert!(
            std::fs::read(a.path().join(&f)).unwrap() == std::fs::read(b.path().join(&f)).unwrap(),
            "{f} differs"
        );
    }
    assert_eq!(
        std::fs::read(a.path().join("summary.md")).unwrap(),
        std::fs::read(b.path().join("summary.md")).unwrap()
    );
}

#[test]
fn figures_without_data_are_not_written() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path(), &[("no_transfer", 0.5), ("pd", 0.4)]);
    let report = write_report_with(dir.path(), &options()).unwrap();
    let stems: Vec<String> = env_figures(&report.summaries[0])
        .into_iter()
        .map(|(s, _)| s)
        .collect();
    assert_eq!(
        stems,
        [
            "reward_per_episode",
            "steps_per_episode",
            "reward_per_cumulative_steps",
            "survival",
            "profile"
        ]
    );
    let figs = dir.path().join("plot_env/figures");
    assert!(!figs.join("ablation.svg").exists() && !figs.join("trust_per_episode.png").exists());
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(md.contains("no claim can be checked"));
    assert!(!md.contains("ablation.svg"));
}

#[test]
fn dfa_is_drawn_by_cadent_from_the_automaton_the_runs_learnt_with() {
    let dir = tempfile::tempdir().unwrap();
    synthetic(dir.path(), &[("no_transfer", 0.5), ("cadent", 0.3)]);
    let figs = dir.path().join("plot_env/figures");
    // Nothing is run: the drawing is cadent's own (plotters), of the
    // automaton the manifests record (the synthetic runs' configuration is
    // dungeon_quest's file), not of the results' dfa.dot.
    let report = write_report_with(dir.path(), &options()).unwrap();
    assert!(matches!(report.dfa[0], Some(DfaFigures::Rendered { .. })));
    let dfa = cadent::config::EnvConfig::load("dungeon_quest", &[])
        .unwrap()
        .dfa;
    assert_eq!(
        std::fs::read_to_string(figs.join("dfa.dot")).unwrap(),
        dfa.to_dot("plot_env")
    );
    let svg = std::fs::read_to_string(figs.join("dfa.svg")).unwrap();
    assert_well_formed_xml(&svg, "dfa.svg");
    assert!(
        svg.contains(">\nkey_shield\n</text>"),
        "the manifests' automaton is drawn"
    );
    assert!(std::fs::read(figs.join("dfa.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(md.contains("plot_env/figures/dfa.svg"), "{md}");
    assert!(!md.contains("DOT only") && !md.contains(") only."), "{md}");

    // Without a manifest there is no automaton to draw: the results' DOT is
    // copied, and earlier drawings go.
    for m in ["no_transfer", "cadent"] {
        for seed in 0..3 {
            std::fs::remove_file(dir.path().join(format!("plot_env/{m}/seed-{seed}.json")))
                .unwrap();
        }
    }
    let report = write_report_with(dir.path(), &options()).unwrap();
    assert!(matches!(report.dfa[0], Some(DfaFigures::DotOnly { .. })));
    assert_eq!(
        std::fs::read_to_string(figs.join("dfa.dot")).unwrap(),
        std::fs::read_to_string(dir.path().join("plot_env/dfa.dot")).unwrap()
    );
    assert!(!figs.join("dfa.svg").exists() && !figs.join("dfa.png").exists());
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(
        md.contains("It is not drawn: no run of it has a manifest"),
        "{md}"
    );
}

#[test]
fn degenerate_series_still_draw() {
    let fig = Figure {
        title: "Flat & single <point>".into(),
        subtitle: String::new(),
        panels: vec![Panel {
            title: String::new(),
            x_label: "x".into(),
            y_label: "y".into(),
            series: vec![
                Series {
                    label: "flat".into(),
                    color: RGBColor(1, 2, 3),
                    points: vec![(0.0, 5.0, 0.0), (1.0, 5.0, 0.0)],
                    dashed: false,
                    markers: false,
                },
                Series {
                    label: "one".into(),
                    color: RGBColor(4, 5, 6),
                    points: vec![(0.5, 5.0, 0.0)],
                    dashed: true,
                    markers: false,
                },
            ],
            hlines: Vec::new(),
            log_x: false,
        }],
        columns: 1,
    };
    let svg = fig.to_svg().unwrap();
    assert_well_formed_xml(&svg, "degenerate");
    // Text is escaped.
    assert!(svg.contains("Flat &amp; single &lt;point&gt;"));
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("sub/d.png");
    fig.write_png(&png).unwrap();
    assert_eq!(image::open(&png).unwrap().width(), 1200);
}

#[test]
fn several_environments_also_get_one_figure_per_quantity_with_a_panel_each() {
    let dir = tempfile::tempdir().unwrap();
    synthetic_named(dir.path(), "env_a", &ALL);
    synthetic_named(
        dir.path(),
        "env_b",
        &[("no_transfer", 0.5), ("cadent", 0.3)],
    );
    write_report_with(dir.path(), &options()).unwrap();
    for stem in &STEMS[..3] {
        let svg = std::fs::read_to_string(dir.path().join(format!("figures/{stem}.svg"))).unwrap();
        assert_well_formed_xml(&svg, stem);
        let texts = svg_texts(&svg);
        for env in ["env_a", "env_b"] {
            let title = format!("{env} (window 6 episodes)");
            assert!(texts.contains(&title), "{stem}: no panel {title}");
        }
        assert!(
            !texts.iter().any(|t| t == "AD Only"),
            "{stem}: ablations are per environment"
        );
        let png = image::open(dir.path().join(format!("figures/{stem}.png"))).unwrap();
        assert_eq!(
            (png.width(), png.height()),
            (2400, 670),
            "{stem}: two panels side by side"
        );
    }
    let md = std::fs::read_to_string(dir.path().join("summary.md")).unwrap();
    assert!(md.contains("(figures/reward_per_episode.svg)"));
    // One environment: no cross-environment figures.
    let one = tempfile::tempdir().unwrap();
    synthetic(one.path(), &ALL);
    write_report_with(one.path(), &options()).unwrap();
    assert!(!one.path().join("figures").exists());
}
