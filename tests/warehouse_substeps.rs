//! A measurement, not a check (issue 21): are the warehouse's 12 physics
//! steps per control step needed for what they protect, wall contact at
//! top speed? The same control step (0.6 s) is cut into 12, 6 or 4 physics
//! steps (`dt` 0.05, 0.1, 0.15 s) and the robot is driven east along a
//! free aisle of the built-in target map into the outer wall, from 40
//! starting offsets; the table gives the deepest overlap with the wall,
//! whether the robot's centre ever passed the wall's face, how far from the
//! wall it came to rest, and how its end-of-control-step positions and
//! cells differ from the 12-step world's. Nothing here changes the
//! environment (`docs/PHYSICS.md` §4: `dt` and substeps are part of its
//! version). Run with
//! `cargo test --test warehouse_substeps -- --ignored --nocapture` (rapier
//! is optimized in test builds too).

use cadent::env::warehouse_robotics::{self, Params, Physics, World};
use cadent::{EnvConfig, Variant};
use rapier2d::prelude::{PhysicsPipeline, Vector};

/// How the robot is driven.
#[derive(Clone, Copy)]
enum Drive {
    /// The push held during every physics step: the robot reaches its
    /// terminal speed `push_force/(mass·damping)` before the wall.
    Held,
    /// The environment's protocol: a push during the first 0.15 s of every
    /// control step (the same impulse when 0.15 s is not a whole number of
    /// physics steps), then coasting.
    Pulses,
}

/// What one driven run gave.
struct Run {
    /// Deepest overlap of the robot's disc with the wall, m.
    overlap: f64,
    /// The centre passed the wall's face.
    tunnelled: bool,
    /// Robot centre `x` at the end of each control step.
    ends: Vec<f64>,
    /// Fastest speed seen, m/s.
    top_speed: f64,
}

/// Drives the robot of `p` (with `substeps` physics steps per 0.6 s control
/// step) east from `x0` along row `j` for `steps` control steps.
fn drive(
    p: &Params,
    substeps: usize,
    j: usize,
    x0: f64,
    steps: usize,
    how: Drive,
    wall_x: f64,
) -> Run {
    let control = p.physics.dt * p.physics.substeps as f64;
    let dt = control / substeps as f64;
    let pulse = p.physics.dt * p.physics.push_steps as f64;
    // Push steps and force giving the environment's impulse `F · pulse`.
    let push_steps = ((pulse / dt).round() as usize).max(1);
    let force = p.physics.push_force * pulse / (push_steps as f64 * dt);
    let physics = Physics {
        dt,
        substeps,
        push_steps,
        ..p.physics
    };
    let y = (j as f64 + 0.5) * p.cell_size;
    let mut world = World::build_at(&p.map, p.cell_size, &physics, (x0, y));
    let mut pipeline = PhysicsPipeline::new();
    let r = p.physics.robot_radius;
    let mut run = Run {
        overlap: 0.0,
        tunnelled: false,
        ends: Vec::new(),
        top_speed: 0.0,
    };
    for _ in 0..steps {
        let (f, active) = match how {
            Drive::Held => (p.physics.push_force, substeps),
            Drive::Pulses => (force, push_steps),
        };
        for k in 0..substeps {
            let body = world.robot_mut();
            body.reset_forces(false);
            if k < active {
                body.add_force(Vector::new(f as f32, 0.0), true);
            }
            world.physics.step(&mut pipeline);
            let b = world.robot();
            let x = b.translation().x as f64;
            run.overlap = run.overlap.max(x + r - wall_x);
            run.tunnelled |= x > wall_x;
            run.top_speed = run.top_speed.max(b.linvel().length() as f64);
        }
        run.ends.push(world.robot().translation().x as f64);
    }
    run
}

#[test]
#[ignore = "a measurement: run it with --ignored --nocapture"]
fn substeps_at_top_speed() {
    let cfg = EnvConfig::load("warehouse_robotics", &[]).unwrap();
    let all = warehouse_robotics::parse(&cfg.context()).unwrap();
    for v in Variant::ALL {
        let p = all.get(v).clone();
        let m = &p.map;
        // The longest free run of a row that ends at a wall to the east.
        let (j, i0, i1) = (1..m.height - 1)
            .flat_map(|j| {
                let mut runs = Vec::new();
                let mut i = 1;
                while i < m.width {
                    if m.is_blocked(i, j) {
                        i += 1;
                        continue;
                    }
                    let s = i;
                    while i < m.width && !m.is_blocked(i, j) {
                        i += 1;
                    }
                    runs.push((j, s, i));
                }
                runs
            })
            .max_by_key(|&(_, s, e)| e - s)
            .unwrap();
        let wall_x = i1 as f64 * p.cell_size;
        println!(
            "\n{v}: row {j}, free cells {i0}..{i1}, wall face at x = {wall_x} m, r = {} m, \
             terminal speed {:.2} m/s",
            p.physics.robot_radius,
            p.physics.terminal_speed()
        );
        println!(
            "| drive | substeps (dt) | top speed m/s | deepest overlap mm | tunnelled | \
             max |Δx| vs 12 at control-step ends mm | control-step ends in another cell than with 12 |"
        );
        println!("|---|---|---|---|---|---|---|");
        for how in [Drive::Held, Drive::Pulses] {
            let steps = match how {
                Drive::Held => 6,
                Drive::Pulses => 2 * (i1 - i0) + 4,
            };
            let starts: Vec<f64> = (0..40)
                .map(|k| (i0 as f64 + 0.5) * p.cell_size + k as f64 * 0.025)
                .collect();
            let reference: Vec<Run> = starts
                .iter()
                .map(|&x0| drive(&p, 12, j, x0, steps, how, wall_x))
                .collect();
            for substeps in [12usize, 6, 4] {
                let runs: Vec<Run> = starts
                    .iter()
                    .map(|&x0| drive(&p, substeps, j, x0, steps, how, wall_x))
                    .collect();
                let overlap = runs.iter().map(|r| r.overlap).fold(0.0, f64::max);
                let tunnelled = runs.iter().filter(|r| r.tunnelled).count();
                let top = runs.iter().map(|r| r.top_speed).fold(0.0, f64::max);
                let (mut dx, mut cells, mut total) = (0.0f64, 0, 0);
                for (a, b) in runs.iter().zip(&reference) {
                    for (x, x12) in a.ends.iter().zip(&b.ends) {
                        dx = dx.max((x - x12).abs());
                        cells +=
                            usize::from((x / p.cell_size).floor() != (x12 / p.cell_size).floor());
                        total += 1;
                    }
                }
                println!(
                    "| {} | {substeps} ({:.3} s) | {top:.2} | {:.1} | {tunnelled}/40 | {:.0} | {cells}/{total} |",
                    match how {
                        Drive::Held => "held push",
                        Drive::Pulses => "env pushes",
                    },
                    p.physics.dt * p.physics.substeps as f64 / substeps as f64,
                    overlap * 1e3,
                    dx * 1e3,
                );
            }
        }
        // Free space: how far one push from rest carries the robot.
        let x0 = (i0 as f64 + 0.5) * p.cell_size;
        for substeps in [12usize, 6, 4] {
            let one = drive(&p, substeps, j, x0, 1, Drive::Pulses, wall_x);
            println!(
                "{substeps} physics steps: one push from rest moves {:.3} m",
                one.ends[0] - x0
            );
        }
    }
}
