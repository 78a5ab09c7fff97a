"""Command line: ``twt <command>`` or ``python -m exudyn_twt <command>``.

With no command, the default job runs.

Errors print one line, ``twt: error: ...``, and set the exit status:

- 2: a bad input (unknown soil, ``--duration -1``, an output folder that holds an earlier
  run's results, ...), found before anything is written;
- 1: the computation failed (the message names what failed);
- 130: interrupted with Ctrl-C.

``--debug`` (before or after the command) prints the traceback as well.
"""
from __future__ import annotations

import argparse
import importlib
import sys
import traceback

from exudyn_twt.support.errors import (EXIT_FAILURE, EXIT_INPUT, EXIT_INTERRUPTED, InputError, RunFailure,
                                       caused_by_interrupt, one_line)

__all__ = ["InputError", "RunFailure", "COMMANDS", "DEFAULT_COMMAND", "main"]

# command -> (module, help); each module has add_arguments(parser) and main(args) -> int
COMMANDS = {
    "demo": ("exudyn_twt.studies.demo", "7-wheel M1A1-like segment settled into LETE sand (figure + report)"),
    "two-wheel": ("exudyn_twt.studies.two_wheel", "two-wheel study of the paper's Sec. 4.1: band vs multi-pitch (Table I, Fig. 7)"),
    "run": ("exudyn_twt.runs.run", "main job: M1A1 full vehicle on the Profile-4-like course (results folder)"),
    "dbp": ("exudyn_twt.studies.dbp", "drawbar pull vs slip of the ground segment on flat soil, with Wong's closed form"),
    "compare": ("exudyn_twt.studies.compare", "track models of the paper's Figs. 19-21, one-way and coupled, in parallel (study)"),
    "ensemble": ("exudyn_twt.studies.ensemble", "the main job's reported features over runs started 1e-6 m apart on the "
                 "course: mean, spread (a chaotic feature's uncertainty)"),
    "modes": ("exudyn_twt.studies.modes", "linear modes of the vehicle settled at rest: frequency, damping ratio and the bodies "
              "that move (Exudyn linearisation with the track element's Jacobian)"),
    "turn": ("exudyn_twt.studies.turn", "steady skid-steered turns of the 3D M1A1 on a soil for sprocket speed ratios, "
             "beside Wong's steady-state theory (turn.csv, figure)"),
    "precompile": ("exudyn_twt.element.precompile", "compile the numba kernels into the cache now (CI, images: the next run "
                   "starts warm)"),
}
DEFAULT_COMMAND = "run"
GLOBAL_FLAGS = ("--debug",)


class _Parser(argparse.ArgumentParser):
    """Argument parser whose errors are one line: ``twt: error: ... (see 'twt run --help')``.

    ``command_parsers``: the parsers of the commands (the top-level parser's only).
    """

    command_parsers: dict[str, argparse.ArgumentParser] = {}

    def error(self, message: str):  # noqa: D401 - argparse API
        self.exit(EXIT_INPUT, f"twt: error: {message} (see '{self.prog} --help')\n")


def _split_global(argv: list[str]) -> tuple[list[str], list[str]]:
    """Leading global flags (``--debug``) and the rest of ``argv``."""
    lead = []
    rest = list(argv)
    while rest and rest[0] in GLOBAL_FLAGS:
        lead.append(rest.pop(0))
    return lead, rest


def build_parser() -> tuple[argparse.ArgumentParser, dict]:
    """The ``twt`` parser and the command modules that could be imported."""
    parser = _Parser(prog="twt", description="exudyn-twt: track-wheel-terrain super-element",
                     epilog="Exit status: 0 done, 1 the computation failed, 2 bad input, 130 interrupted.")
    parser.add_argument("--debug", action="store_true", default=False,
                        help="print the traceback of an error (default: one line)")
    sub = parser.add_subparsers(dest="command", metavar="command", parser_class=_Parser)
    modules = {}
    for name, (module, help_text) in COMMANDS.items():
        try:
            mod = importlib.import_module(module)
        except ImportError as exc:          # an optional command whose module is missing
            print(f"twt: command {name!r} unavailable: {exc}", file=sys.stderr)
            continue
        modules[name] = mod
        p = sub.add_parser(name, help=help_text, description=(mod.__doc__ or help_text).strip().splitlines()[0])
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="print the traceback of an error (default: one line)")
        mod.add_arguments(p)
    parser.command_parsers = dict(sub.choices)
    return parser, modules


def main(argv: list[str] | None = None) -> int:
    """Run ``twt`` with ``argv`` (default: ``sys.argv[1:]``) and return the exit status.

    Parameters
    ----------
    argv : list of str, optional
        Command line without the program name.

    Returns
    -------
    int
        0 done, 1 the computation failed, 2 bad input, 130 interrupted (Ctrl-C).
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    parser, modules = build_parser()
    lead, rest = _split_global(argv)
    if not rest or rest[0] not in modules and rest[0].startswith("-") and rest[0] not in ("-h", "--help"):
        rest = [DEFAULT_COMMAND] + rest
    try:
        args, unknown = parser.parse_known_args(lead + rest)
        if unknown:                      # named by the command's parser: "see 'twt run --help'"
            parser.command_parsers.get(args.command, parser).error(f"unrecognized arguments: {' '.join(unknown)}")
    except SystemExit as exc:            # --help (0) or a usage error (2, printed as one line)
        return exc.code if isinstance(exc.code, int) else EXIT_INPUT
    debug = bool(getattr(args, "debug", False))
    try:
        return int(modules[args.command].main(args) or 0)
    except KeyboardInterrupt:
        if debug:
            traceback.print_exc()
        print("twt: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except InputError as exc:
        if debug:
            traceback.print_exc()
        print(f"twt: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_INPUT
    except Exception as exc:  # noqa: BLE001 - one line for the user, the traceback with --debug
        if debug:
            traceback.print_exc()
        if caused_by_interrupt(exc):
            print("twt: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        text = one_line(exc) if isinstance(exc, RunFailure) else f"{type(exc).__name__}: {one_line(exc)}"
        hint = "" if debug else " (run with --debug for the traceback)"
        print(f"twt: error: {args.command}: {text}{hint}", file=sys.stderr)
        return EXIT_FAILURE


if __name__ == "__main__":
    raise SystemExit(main())
