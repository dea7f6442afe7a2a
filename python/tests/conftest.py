"""Shared helpers: the repository root and the `cadent` binary the rollout
tests compare against (`CADENT_BIN`, else target/{release,debug}/cadent)."""

import os
import pathlib
import shutil

import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]

PHYSICS = ("mountain_car_collection", "warehouse_robotics")


def cadent_bin():
    env = os.environ.get("CADENT_BIN")
    if env:
        return env
    for p in (REPO / "target" / "release" / "cadent", REPO / "target" / "debug" / "cadent"):
        if p.exists():
            return str(p)
    return shutil.which("cadent")


@pytest.fixture(scope="session")
def cli():
    b = cadent_bin()
    if b is None:
        pytest.skip("no cadent binary: set CADENT_BIN or run `cargo build` at the repository root")
    return b
