#!/usr/bin/env python
"""Print the wings-level trim of the Aerosonde: python tools/trim.py --backend jsbsim --airspeed 25"""
import argparse
import json
import math
import sys

from jsbsim_env import trim


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--backend", choices=["jsbsim", "ode"], default="jsbsim")
    ap.add_argument("--airspeed", type=float, nargs="+", default=[25.0], help="m/s (several allowed)")
    ap.add_argument("--altitude", type=float, default=200.0, help="m")
    ap.add_argument("--aircraft", default="aerosonde")
    ap.add_argument("--json", metavar="FILE|-", help="also write the results as JSON (- for stdout)")
    args = ap.parse_args(argv)
    rows = [trim(v, backend=args.backend, aircraft=args.aircraft, altitude=args.altitude) for v in args.airspeed]
    print(f"{'Va (m/s)':>9s} {'alpha (deg)':>12s} {'delta_e (deg)':>14s} {'delta_t':>8s}   backend={args.backend}")
    for r in rows:
        print(f"{r['airspeed']:9.1f} {math.degrees(r['alpha']):12.3f} {math.degrees(r['elevator']):14.3f} {r['throttle']:8.4f}")
    if args.json:
        text = json.dumps(rows if len(rows) > 1 else rows[0], indent=2)
        if args.json == "-":
            print(text)
        else:
            with open(args.json, "w") as f:
                f.write(text + "\n")


if __name__ == "__main__":
    sys.exit(main())
