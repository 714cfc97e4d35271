"""fmpy's own per-step cost beside the Rust master, for scale (BENCHMARKS.md):
`.venv/bin/python tests/python/bench_fmpy.py` after `cargo xtask fmu`."""
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python"))  # auv_study

from auv_study.cosim import Unit, closed_loop  # noqa: E402


def main():
    plant = Unit(str(ROOT / "target/fmu/auv_plant.fmu"), "plant")
    plant.initialize(u0=1.5)
    plant.put(["thrust"], [3.86])
    n = 20000
    t0 = time.perf_counter()
    for k in range(n):
        plant.fmu.doStep(currentCommunicationPoint=k * 0.02, communicationStepSize=0.02)
    per_step = (time.perf_counter() - t0) / n
    print(f"fmpy FMU2Slave.doStep of the plant (0.02 s): {per_step * 1e6:.2f} us per call")
    plant.close()

    plant, ctrl = Unit(str(ROOT / "target/fmu/auv_plant.fmu"), "plant"), Unit(
        str(ROOT / "target/fmu/auv_controller.fmu"), "controller"
    )
    plant.initialize()
    ctrl.initialize()
    t0 = time.perf_counter()
    closed_loop(plant, ctrl, stop=400.0)
    wall = time.perf_counter() - t0
    print(f"fmpy closed loop of both units, 400 s at 0.02 s (auv_study.cosim.closed_loop): {wall * 1e3:.0f} ms "
          f"({wall / 20000 * 1e6:.1f} us per master step)")


if __name__ == "__main__":
    main()
