"""Shared fixtures: the packaged FMUs (built by `cargo xtask fmu` into target/fmu/) and the
third-party units built with pythonfmu from tests/python/units/."""
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
FMU_DIR = ROOT / "target" / "fmu"


def _packaged(name):
    path = FMU_DIR / name
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo xtask fmu` first (cargo xtask test does)")
    return str(path)


@pytest.fixture(scope="session")
def plant_fmu():
    return _packaged("auv_plant.fmu")


@pytest.fixture(scope="session")
def controller_fmu():
    return _packaged("auv_controller.fmu")


def _build_python_unit(tmp_dir, script):
    pythonfmu = pathlib.Path(sys.executable).parent / "pythonfmu"
    subprocess.run(
        [str(pythonfmu), "build", "-f", str(ROOT / "tests/python/units" / script), "-d", str(tmp_dir)],
        check=True,
        capture_output=True,
    )
    return str(tmp_dir / script.replace(".py", ".fmu"))


@pytest.fixture(scope="session")
def third_party_controller_fmu(tmp_path_factory):
    return _build_python_unit(tmp_path_factory.mktemp("pid"), "simple_pid_controller.py")


@pytest.fixture(scope="session")
def third_party_filter_fmu(tmp_path_factory):
    return _build_python_unit(tmp_path_factory.mktemp("filter"), "simple_nav_filter.py")


@pytest.fixture(scope="session")
def third_party_plant_fmu(tmp_path_factory):
    return _build_python_unit(tmp_path_factory.mktemp("plant"), "simple_auv_plant.py")


@pytest.fixture(scope="session")
def sensors_fmu():
    return _packaged("auv_sensors.fmu")


@pytest.fixture(scope="session")
def sensors_fmi3_fmu():
    return _packaged("auv_sensors-fmi3.fmu")


@pytest.fixture(scope="session")
def plant_fmi3_fmu():
    return _packaged("auv_plant-fmi3.fmu")


@pytest.fixture(scope="session")
def controller_fmi3_fmu():
    return _packaged("auv_controller-fmi3.fmu")


@pytest.fixture(scope="session")
def system_ssp():
    return _packaged("auv_system.ssp")


@pytest.fixture(scope="session")
def sensors_ssp():
    return _packaged("auv_system_sensors.ssp")


# The many-run study engine (python/auv_study) and the Rust `study` binary it is checked against.
sys.path.insert(0, str(ROOT / "python"))


@pytest.fixture(scope="session")
def study_binary():
    """target/debug/study, built if needed (cargo test --workspace has usually built it)."""
    import os

    cargo = os.environ.get("CARGO", "cargo")
    subprocess.run([cargo, "build", "-q", "-p", "study", "--bin", "study"], cwd=ROOT, check=True)
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    return str(target / "debug" / "study")
