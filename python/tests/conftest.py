"""Paths shared by the FMU cross-checks. The test command builds everything first."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = pathlib.Path(os.environ.get("LYRA_FMU_DIR", ROOT / "target" / "fmu"))
LYRA = pathlib.Path(os.environ.get("LYRA_BIN", ROOT / "target" / "release" / "lyra"))
# The newest glibc the FMUs' library may bind to: the build machine's 2.34 for `cargo xtask fmu`,
# 2.17 for scripts/portable-fmus.sh, which sets it.
GLIBC_FLOOR = tuple(int(p) for p in os.environ.get("LYRA_GLIBC_FLOOR", "2.34").split("."))


@pytest.fixture(scope="session")
def controller_fmu():
    path = FMU_DIR / "LyraController.fmu"
    assert path.exists(), f"{path} is missing: run `cargo xtask fmu` first"
    return str(path)


@pytest.fixture(scope="session")
def plant_fmu():
    path = FMU_DIR / "LyraPlant.fmu"
    assert path.exists(), f"{path} is missing: run `cargo xtask fmu` first"
    return str(path)
