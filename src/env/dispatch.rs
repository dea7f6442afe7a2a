//! Loops compiled for one environment type: [`visit`] hands an environment
//! to an [`EnvVisitor`] as its concrete type when it is one of the built-in
//! environments whose step costs about what a tabular update costs (the grid
//! worlds and the classic car), with their action count as a constant, and
//! as it is otherwise. A loop over steps (the learning loop,
//! [`crate::learn::episode::learn_episode`]) then inlines the step and
//! unrolls its scans over a Q-table row; the rapier worlds, whose step costs
//! microseconds, gain nothing from it and stay behind `dyn Env`.
//!
//! An environment reaches its concrete type through [`Env::as_any_mut`];
//! one that is not listed here simply runs the generic loop.

use crate::env::blind_craftsman::BlindCraftsman;
use crate::env::dungeon_quest::DungeonQuest;
use crate::env::grid::{self, GridEnv};
use crate::env::mountain_car::{self, MountainCar};
use crate::env::Env;

/// A computation over an environment, generic over its type.
pub trait EnvVisitor {
    type Output;

    /// Runs on `env`. `N` is its action count when the type fixes it (and
    /// the caller checked it), else 0.
    fn visit<E: Env + ?Sized, const N: usize>(self, env: &mut E) -> Self::Output;
}

/// Action count of every grid world.
const GRID_ACTIONS: usize = grid::ACTIONS.len();
/// Action count of the classic car.
const CAR_ACTIONS: usize = mountain_car::ACTIONS.len();

/// Calls `v` with `env` as its concrete type when that is a grid world or
/// the classic car (and its spec has the type's action count), else as `E`.
#[inline]
pub fn visit<E: Env + ?Sized, V: EnvVisitor>(env: &mut E, v: V) -> V::Output {
    let n_actions = env.spec().n_actions();
    if let Some(any) = env.as_any_mut() {
        if n_actions == GRID_ACTIONS {
            if let Some(e) = any.downcast_mut::<GridEnv<DungeonQuest>>() {
                return v.visit::<_, GRID_ACTIONS>(e);
            }
            if let Some(e) = any.downcast_mut::<GridEnv<BlindCraftsman>>() {
                return v.visit::<_, GRID_ACTIONS>(e);
            }
        }
        if n_actions == CAR_ACTIONS {
            if let Some(e) = any.downcast_mut::<MountainCar>() {
                return v.visit::<_, CAR_ACTIONS>(e);
            }
        }
    }
    v.visit::<E, 0>(env)
}
