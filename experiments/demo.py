"""``make demo``: simulate the built pitch-axis FMU and write a CSV and a PNG plot.

Run as ``python -m experiments.demo --out DIR``. Uses the FMU that ``make fmus`` built
(``fmus/build/PitchAxis.fmu``), in Co-Simulation, over its default experiment.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from fmpy import read_model_description, simulate_fmu  # noqa: E402
from fmpy.util import write_csv  # noqa: E402

FMU = Path("fmus/build/PitchAxis.fmu")
OUTPUTS = ["theta", "theta_acc", "phi_enc", "i_m"]


def run(out: Path, fmu: Path = FMU, show_plot: bool = False) -> Path:
    """Simulate ``fmu`` released at 5° with no motor command; return the PNG path."""
    if not fmu.exists():
        raise FileNotFoundError(f"{fmu} not found: run `make fmus` first")
    out.mkdir(parents=True, exist_ok=True)
    md = read_model_description(str(fmu))
    names = {v.name: v for v in md.modelVariables}
    outputs = [n for n in OUTPUTS if n in names]
    start = {"phi0": np.radians(5.0)} if "phi0" in names else {}
    result = simulate_fmu(str(fmu), fmi_type="CoSimulation", output=outputs, start_values=start)
    write_csv(str(out / "pitch_axis.csv"), result)
    fig, axes = plt.subplots(len(outputs), 1, sharex=True, figsize=(8, 2.2 * len(outputs)))
    for ax, name in zip(np.atleast_1d(axes), outputs):
        unit = names[name].unit or ""
        scale = np.degrees(1) if unit == "rad" else 1.0
        ax.plot(result["time"], result[name] * scale)
        ax.set_ylabel(f"{name} [{'deg' if unit == 'rad' else unit}]")
        ax.grid(True)
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    fig.suptitle(f"{md.modelName}: released at 5°, no control (Co-Simulation, our FMU)")
    fig.tight_layout()
    png = out / "pitch_axis.png"
    fig.savefig(png, dpi=120)
    if show_plot:
        plt.show()
    plt.close(fig)
    print(f"wrote {out / 'pitch_axis.csv'} and {png}")
    return png


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m experiments.demo", description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("experiments/out/demo"))
    args = parser.parse_args(argv)
    run(args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
