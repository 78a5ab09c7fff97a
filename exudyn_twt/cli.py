"""Command line: ``twt <command>`` or ``python -m exudyn_twt <command>``.

With no command, the default job runs.
"""
from __future__ import annotations

import argparse
import importlib
import sys

# command -> (module, help); each module has add_arguments(parser) and main(args) -> int
COMMANDS = {
    "demo": ("exudyn_twt.demo", "7-wheel M1A1-like segment settled into LETE sand (figure + report)"),
    "two-wheel": ("exudyn_twt.two_wheel", "two-wheel study of the paper's Sec. 4.1: band vs multi-pitch (Table I, Fig. 7)"),
    "run": ("exudyn_twt.run", "main job: M1A1 full vehicle on the Profile-4-like course (results folder)"),
}
DEFAULT_COMMAND = "run"


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = argparse.ArgumentParser(prog="twt", description="exudyn-twt: track-wheel-terrain super-element")
    sub = parser.add_subparsers(dest="command", metavar="command")
    modules = {}
    for name, (module, help_text) in COMMANDS.items():
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:          # an optional command whose module is missing
            print(f"twt: command {name!r} unavailable: {exc}", file=sys.stderr)
            continue
        modules[name] = mod
        p = sub.add_parser(name, help=help_text, description=(mod.__doc__ or help_text).strip().splitlines()[0])
        mod.add_arguments(p)
    if not argv or argv[0] not in modules and argv[0].startswith("-") and argv[0] not in ("-h", "--help"):
        argv = [DEFAULT_COMMAND] + argv
    args = parser.parse_args(argv)
    return int(modules[args.command].main(args) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
