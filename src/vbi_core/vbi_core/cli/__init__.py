"""Command line: ``vbi simulate``, ``vbi identify``, ``vbi study``, ``vbi history`` and ``vbi report``.

Scenario values come from the built-in default, then ``--config FILE`` (ROS 2 parameter-file
format), then the flags; ``--set KEY=VALUE`` sets any parameter by its dotted name.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from ..config.files import default_config_path
from ..errors import VbiError
from .identify import _cmd_identify, _identify_parser
from .monitoring import _cmd_history, _cmd_report, _monitoring_parsers
from .simulate import _cmd_simulate, _simulate_parser
from .study import _cmd_study, _study_parser

__all__ = ["default_config_path", "main"]


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``vbi`` command."""
    parser = argparse.ArgumentParser(prog="vbi", description="drive-by bridge damping identification")
    sub = parser.add_subparsers(dest="command", required=True)
    _simulate_parser(sub)
    _identify_parser(sub)
    _study_parser(sub)
    _monitoring_parsers(sub)
    args = parser.parse_args(argv)
    try:
        if args.command == "simulate":
            return _cmd_simulate(args)
        if args.command == "identify":
            return _cmd_identify(args)
        if args.command == "study":
            return _cmd_study(args)
        if args.command == "history":
            return _cmd_history(args)
        if args.command == "report":
            return _cmd_report(args)
    except VbiError as err:
        print(f"vbi {args.command}: error: {err}", file=sys.stderr)
        return 2
    parser.error(f"unknown command {args.command!r}")
    return 2  # pragma: no cover


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
