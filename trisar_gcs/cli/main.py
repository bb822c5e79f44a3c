"""Entry point of the `trisar` console script.

Exit codes: 0 done, 1 the run failed, 2 bad usage or bad input file, 130 interrupted. An expected
TrisarError prints one line on stderr (a traceback only with --debug).
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys

import trisar_gcs.cli as cli_package
from trisar_fleet.contract import argtypes
from trisar_fleet.contract.errors import TrisarError

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130

_NOT_SUBCOMMANDS = {"main", "common"}


def build_parser() -> argparse.ArgumentParser:
    """Return the parser with every subcommand module of trisar_gcs.cli registered."""
    parser = argtypes.OneLineParser(
        prog="trisar",
        description="Fly simulated quadcopter fleets over MAVLink and run the TriSAR study.",
    )
    parser.add_argument("-v", "--verbose", action="count", default=0, help="more log output")
    parser.add_argument("-q", "--quiet", action="store_true", help="warnings and errors only")
    parser.add_argument(
        "--log-level",
        type=argtypes.log_level,
        default=None,
        help="explicit log level (DEBUG, INFO, ...)",
    )
    parser.add_argument("--debug", action="store_true", help="show tracebacks of expected errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for info in sorted(pkgutil.iter_modules(cli_package.__path__), key=lambda m: m.name):
        if info.name in _NOT_SUBCOMMANDS or info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{cli_package.__name__}.{info.name}")
        module.add_parser(sub)
    return parser


def _configure_logging(args: argparse.Namespace) -> None:
    if args.log_level:
        level = args.log_level.upper()
    elif args.quiet:
        level = "WARNING"
    else:
        level = "DEBUG" if args.verbose >= 2 else "INFO" if args.verbose == 1 else "WARNING"
    logging.basicConfig(
        level=level, stream=sys.stderr, format="%(asctime)s %(levelname)s %(name)s: %(message)s"
    )


def main(argv: list[str] | None = None) -> int:
    """Parse argv, run the subcommand, and map its outcome to an exit code."""
    parser = build_parser()
    args = parser.parse_args(argv)
    _configure_logging(args)
    try:
        return int(args.run(args))
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED
    except TrisarError as exc:
        if args.debug:
            raise
        print(f"trisar {args.command}: {exc}", file=sys.stderr)
        return exit_code_of(exc)


def exit_code_of(exc: TrisarError) -> int:
    """Bad input files are usage errors (2); anything else failed the run (1)."""
    from trisar_gcs.errors import ScenarioError

    return EXIT_USAGE if isinstance(exc, ScenarioError) else EXIT_FAILED


if __name__ == "__main__":
    sys.exit(main())
