"""``python -m world render|demo``: see the scene, drive it without a tree."""

from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m world", description=__doc__)
    sub = p.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("render", help="render the scene as a PNG at simulated time T")
    r.add_argument("--seed", type=int, default=0)
    r.add_argument("--at", type=float, default=60.0, help="simulated seconds of the demo run")
    r.add_argument("--out", default="scene.png")
    r.add_argument("--operator", default="intermediate")
    d = sub.add_parser("demo", help="drive sides of the square with a plain script")
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--sides", type=int, default=1, choices=range(1, 5))
    d.add_argument("--operator", default="intermediate")
    a = p.parse_args(argv)
    if a.cmd == "demo":
        from world.demo import main as demo

        return demo(a.seed, a.sides, a.operator)
    from world.render import render_at

    path = render_at(a.seed, a.at, a.out, a.operator)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
