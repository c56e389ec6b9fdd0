"""The ``heli-cosim`` command line."""
import argparse
import sys

from . import build


def _cmd_build(args):
    for block, path in build.build_all(args.out).items():
        print(f"{block}: {path}")
    return 0


def parser():
    p = argparse.ArgumentParser(prog="heli-cosim", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="build the four FMUs and print their paths")
    b.add_argument("--out", default="build/fmus", help="output folder (default: build/fmus)")
    b.set_defaults(run=_cmd_build)
    return p


def main(argv=None):
    args = parser().parse_args(argv)
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
