"""The ``archimedes`` command line.

Every error in the user's input ends the command with one line on stderr,
``archimedes: <where>: <problem>``, and exit status 2; nothing prints a traceback
unless ``--debug`` is given.
"""

from __future__ import annotations

import argparse
import json
import sys

from . import __version__
from .errors import ArchimedesError


def _assembly(arg: str):
    from .model import load_assembly

    return load_assembly(arg)


def cmd_check(args) -> int:
    from .modeler import ManifoldModeler
    from .modeler.checks import check_assembly, format_check

    asm = _assembly(args.assembly)
    report = check_assembly(asm, ManifoldModeler(asm))
    if args.json:
        print(json.dumps(report, indent=2, sort_keys=True))
    else:
        print(format_check(report))
    return 0


def cmd_show(args) -> int:
    from .viz import Body, write_view
    from .viz.colors import part_color

    asm = _assembly(args.assembly)
    bodies = [Body(p.name, p.design_vertices, p.faces, part_color(p), p.name) for p in asm.parts.values()]
    info = {p.name: f"{p.category}, {p.material}" for p in asm.parts.values()}
    out = write_view(bodies, args.out, asm.name, f"{len(bodies)} parts, assembled (design frame, mm)", info)
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="archimedes",
        description="Plan and execute mechanical assemblies from a solid model.")
    parser.add_argument("--version", action="version", version=f"archimedes {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    asm_help = "an assembly YAML file, a directory with assembly.yaml, a scene file, or a library name"

    p = sub.add_parser("check", help="validate an assembly and summarise it")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("show", help="render the assembled model (.png, .html or .glb)")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--out", required=True, help="output file; its extension picks the format")
    p.set_defaults(func=cmd_show)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return args.func(args)
    except ArchimedesError as exc:
        print(f"archimedes: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("archimedes: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0
    except Exception as exc:  # an internal error: one line, unless --debug
        if args.debug:
            raise
        print(f"archimedes: internal error: {type(exc).__name__}: {exc} "
              "(rerun with --debug for the traceback, and please report it)", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
