#!/usr/bin/env python
"""Cross-validate the JSBSim Aerosonde against the reference ODE model.

    python tools/crossval.py [--json FILE] [--plots DIR] [--episodes 20] [--seed 0] [--air calm]

Runs the open-loop, closed-loop and random-episode cases on both backends from identical states and
inputs (in calm air, a steady crosswind or Dryden gusts: --air), prints max/RMS differences per
case, the pass/fail of each group against its thresholds, and the autopilot step responses (rise
time, overshoot, settling time, steady error) of both backends.
"""

import argparse
import math
import sys
from pathlib import Path

from jsbsim_env.validation import crossval as cv
from jsbsim_env.validation.step_response import STEPS, attitude_step
from majppo import cli_io

LABELS = [
    ("pn", "m"),
    ("pe", "m"),
    ("h", "m"),
    ("u", "m/s"),
    ("v", "m/s"),
    ("w", "m/s"),
    ("phi", "deg"),
    ("theta", "deg"),
    ("psi", "deg"),
    ("p", "deg/s"),
    ("q", "deg/s"),
    ("r", "deg/s"),
]


def plot_case(result: cv.Result, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(4, 3, figsize=(13, 10), sharex=True)
    for k, ax in enumerate(axes.flat):
        name, unit = LABELS[k]
        scale = math.degrees(1.0) if unit.startswith("deg") else 1.0
        for backend, style in (("jsbsim", "-"), ("ode", "--")):
            x = result.x[backend]
            ax.plot(result.t[: len(x)], x[:, k] * scale, style, label=backend)
        ax.set_ylabel(f"{name} ({unit})")
        ax.grid(alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    axes[0, 0].legend()
    fig.suptitle(f"{result.case.name}: JSBSim vs reference ODE - {result.case.description}")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def step_responses() -> dict:
    out = {}
    for axis in STEPS:
        out[axis] = {b: attitude_step(axis, b)["metrics"] for b in ("jsbsim", "ode")}
    return out


def format_steps(steps: dict) -> str:
    lines = [
        "",
        f"{'step':18s} {'backend':8s} {'rise s':>7s} {'overshoot %':>12s} {'settle s':>9s} "
        f"{'steady err deg':>15s} controlled",
    ]
    for axis, by_backend in steps.items():
        for b, m in by_backend.items():
            lines.append(
                f"{axis + ' ' + str(STEPS[axis][1]) + ' rad':18s} {b:8s} {m['rise_time_s']:7.3f} "
                f"{m['overshoot_pct']:12.2f} {m['settling_time_s']:9.3f} "
                f"{math.degrees(m['steady_error_rad']):15.3f} {m['controlled_flight']}"
            )
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--json", metavar="FILE|-", help="write the report as JSON (- for stdout; the text report then goes to stderr)"
    )
    ap.add_argument("--plots", metavar="DIR", help="write JSBSim-vs-ODE overlay PNGs per case")
    ap.add_argument("--episodes", type=cli_io.nonnegative_int, default=20, help="random episodes (default 20)")
    ap.add_argument("--seed", type=cli_io.nonnegative_int, default=0)
    ap.add_argument("--sim-hz", type=float, default=120.0)
    ap.add_argument("--air", choices=sorted(cv.AIRS), default="calm", help="fly the cases in this air")
    args = ap.parse_args(argv)
    try:
        cli_io.check_json_dest(args.json)
        if args.plots and Path(args.plots).exists() and not Path(args.plots).is_dir():
            raise cli_io.UsageError(f"--plots {args.plots}: not a directory")
        try:
            cases = cv.in_air(cv.all_cases(args.episodes, args.seed), args.air, args.seed, args.sim_hz)
            results = [cv.run_case(c, sim_hz=args.sim_hz) for c in cases]
        except ValueError as e:  # the cases are fixed and valid: only the frame rate can be wrong
            raise cli_io.UsageError(f"--sim-hz {args.sim_hz:g}: {e}") from None
    except cli_io.UsageError as e:
        return cli_io.fail(e)
    report = cv.summarise(results, args.air)
    report["sim_hz"] = args.sim_hz
    report["air"] = args.air
    report["step_responses"] = step_responses()
    out = cli_io.report_stream(args.json)
    print(cv.format_report(report), file=out)
    print(format_steps(report["step_responses"]), file=out)
    if args.json:
        cli_io.write_json(report, args.json)
    if args.plots:
        plots = Path(args.plots)
        plots.mkdir(parents=True, exist_ok=True)
        for r in results:
            plot_case(r, plots / f"{r.case.name}.png")
        print(f"plots written to {plots}/", file=out)
    return 0 if report["passed"] else 1


if __name__ == "__main__":
    sys.exit(main())
