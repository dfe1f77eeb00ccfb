"""The ``archimedes`` command line.

Every error in the user's input ends the command with one line on stderr,
``archimedes: <where>: <problem>``, and exit status 2; nothing prints a traceback
unless ``--debug`` is given.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .about import version_line, version_text
from .errors import ArchimedesError


def _whole(low: int, high: int | None = None):
    """An argparse type: a whole number from ``low`` (to ``high``)."""
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a whole number: {text!r}") from None
        if value < low or (high is not None and value > high):
            raise argparse.ArgumentTypeError(f"must be {low} or more" if high is None else
                                             f"must be from {low} to {high}, got {value}")
        return value
    return parse


def _seconds(text: str) -> float:
    """An argparse type: a positive, finite number of seconds."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (0 < value < float("inf")):
        raise argparse.ArgumentTypeError(f"must be a positive number of seconds, got {text}")
    return value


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


def _relations(asm):
    from .modeler import ManifoldModeler
    from .relations import analyze

    return analyze(asm, ManifoldModeler(asm))


def cmd_analyze(args) -> int:
    from .fileio import atomic_write
    from .relations import direction_name

    asm = _assembly(args.assembly)
    rel = _relations(asm)
    kinds = {}
    for _, _, data in rel.contacts.edges(data=True):
        for c in data["contacts"]:
            kinds[c.kind] = kinds.get(c.kind, 0) + 1
    lines = [f"{asm.name}: {len(asm.parts)} parts, {rel.contacts.number_of_edges()} touching pairs "
             f"({', '.join(f'{n} {k}' for k, n in sorted(kinds.items())) or 'no contacts'})",
             "candidate directions: " + " ".join(direction_name(d) for d in rel.directions)]
    if rel.removal_order:
        lines.append("assembly order (one feasible sequence; direction of insertion):")
        for p in reversed(rel.removal_order):
            d = rel.removal_direction[p]
            into = "base" if d is None else "along " + direction_name(tuple(-x for x in d))
            lines.append(f"  {p:<16} {into}")
    lines.append(("unidirectional" if rel.unidirectional else "multi-directional")
                 + f" precedence: {rel.precedence.number_of_edges()} constraints, kernel "
                 f"{rel.kernel.number_of_edges()} edges:")
    for u, v in sorted(rel.kernel.edges()):
        lines.append(f"  {u} before {v}")
    for g in rel.groups:
        lines.append(("needs subassemblies: " if g.kind == "subassembly" else "INTERLOCKED: ") + g.describe())
    data = rel.to_data()
    if args.mobility:
        data["mobility"] = {p: {k: (None if v == float("inf") else round(v, 6)) for k, v in m.items()}
                            for p, m in rel.mobility().items()}
        lines.append("free distance (mm) of each part along each direction, assembled:")
        for p, m in data["mobility"].items():
            lines.append(f"  {p:<16} " + "  ".join(f"{k} {'free' if v is None else f'{v:g}'}" for k, v in m.items()))
    print("\n".join(lines))
    if args.out:
        atomic_write(args.out, json.dumps(data, indent=2, sort_keys=True) + "\n")
        print(f"wrote {args.out}")
    return 0


def cmd_explode(args) -> int:
    from .relations.exploded import exploded_offsets
    from .viz import Body, write_view
    from .viz.colors import part_color

    asm = _assembly(args.assembly)
    rel = _relations(asm)
    if any(g.kind == "interlocked" for g in rel.groups):
        from .errors import InputError

        note = "; ".join(g.describe() for g in rel.groups)
        raise InputError(f"no exploded view: {note}", asm.source)
    off = exploded_offsets(asm, rel)
    bodies = [Body(p.name, p.design_vertices + off[p.name], p.faces, part_color(p), p.name)
              for p in asm.parts.values()]
    kind = ("levels of the precedence kernel" if rel.unidirectional and not rel.groups
            else "each part, or subassembly, along its removal direction")
    out = write_view(bodies, args.out, f"{asm.name}: exploded view", kind,
                     {p.name: f"{p.category}" for p in asm.parts.values()}, elevation_deg=16)
    print(f"wrote {out}")
    return 0


def _rules_setup(args):
    """(extra rule dirs, disabled rules, params) from --config and --rules."""
    from .expert import load_params
    from .expert.config import load_config

    config = load_config(args.config)
    dirs = list(config["rules"]) + list(args.rules or [])
    return dirs, config["disabled_rules"], load_params(config)


def cmd_rules(args) -> int:
    from .expert.docs import rules_page
    from .expert.engine import all_rules, build_engine
    from .fileio import atomic_write

    dirs, disabled, params = _rules_setup(args)
    build_engine(params, dirs, disabled)          # loads and checks every file
    if args.doc:
        atomic_write(args.doc, rules_page(dirs))
        print(f"wrote {args.doc}")
        return 0
    for module, name, rule in all_rules(dirs):
        state = "disabled" if name in disabled else f"salience {rule.salience}"
        from .expert.engine import summary

        print(f"{module:<20} {name:<36} {state:<12} {summary(rule._wrapped)}")
    return 0


def cmd_evaluate(args) -> int:
    from .expert import Evaluator
    from .modeler import ManifoldModeler
    from .relations import analyze

    asm = _assembly(args.assembly)
    dirs, disabled, params = _rules_setup(args)
    modeler = ManifoldModeler(asm)
    rel = analyze(asm, modeler)
    sequence = [x.strip() for x in args.order.split(",") if x.strip()]
    from .compiler.workcell import load_workcell

    cell = load_workcell(args.workcell)           # its robot's approach cone decides what comes from above
    ev = Evaluator(asm, rel, modeler, params, dirs, disabled,
                   approach_cone_deg=cell.approach_cone_deg).evaluate(sequence, args.orientation)
    if args.explain:
        print("\n".join(ev.explain(facts=args.explain == "facts")))
    else:
        for s in ev.steps:
            op = s.operator
            what = f"{op['kind']} {', '.join(op['parts'])}" if op else "-"
            print(f"  {s.step:>3} {s.item:<20} {what}")
            for inf in s.infeasible:
                print(f"      INFEASIBLE ({inf['kind']}): {inf['reason']}")
            for r in s.reorders:
                print(f"      suggests {r['kind']} {r['target']}".rstrip())
    verdict = "feasible" if ev.feasible else f"infeasible at step {ev.failure.step} ({ev.failure.item})"
    print(f"{asm.name}: {len(sequence)} items, orientation {args.orientation}: {verdict}")
    return 0 if ev.feasible else 1


def cmd_plan(args) -> int:
    from .errors import InputError
    from .pipeline import plan_assembly
    from .planner.query import ask_terminal, parse_split, read_answers

    asm = _assembly(args.assembly)
    dirs, disabled, params = _rules_setup(args)
    split = None
    if args.split:
        split = parse_split(args.split, asm.names)
    elif args.answers:
        split = read_answers(args.answers, asm.names)
    ask = ask_terminal if args.interactive else None
    if args.out and not str(args.out).endswith((".yaml", ".yml", ".json")):
        raise InputError("the plan is written as .yaml or .json", args.out)
    plan = plan_assembly(asm, params, dirs, disabled, args.budget, split=split, ask=ask,
                         discovery=not args.no_discovery, open_modeler=_modeler_opener(args),
                         workcell=args.workcell)
    if args.out:
        plan = plan.to_file(args.out)
    print(plan.text(args.explain))
    if args.out:
        print(f"wrote {args.out}" + "".join(f", {f.stl}" for f in plan.fixtures if f.stl))
    return 0


def _compile(plan, asm, args, out_dir, targets):
    from .pipeline import compile_plan

    _, _, params = _rules_setup(args)
    return compile_plan(plan, asm, args.workcell, targets, out_dir, params, extra_target_dirs=args.targets or ())


def _plan_assembly(plan, plan_path, given: str | None):
    """The assembly a plan was made for: ``given``, else the plan's source file (or one
    of that name beside the plan), else the library entry of the plan's name."""
    from pathlib import Path

    from .errors import InputError
    from .model import load_assembly

    source = Path(plan.source)
    if not source.is_file():
        source = Path(plan_path).parent / source.name if source.name else source
    try:
        return load_assembly(given or (source if source.is_file() else plan.assembly))
    except InputError as exc:
        raise InputError(f"cannot find the plan's assembly ({exc.message}); give --assembly", str(plan_path)) from None


def cmd_compile(args) -> int:
    from .planner.plan import Plan

    plan = Plan.from_file(args.plan)
    asm = _plan_assembly(plan, args.plan, args.assembly)
    targets = [t for x in args.target for t in x.split(",") if t]
    program = _compile(plan, asm, args, args.out, targets)
    for name, files in program.files.items():
        print(f"{name}: " + ", ".join(files))
    print(f"layout: {Path(args.out) / 'layout.json'}, {Path(args.out) / 'layout.svg'}")
    return 0


def cmd_run(args) -> int:
    """The main job: model -> relations -> plan -> every target -> the simulated cell,
    each stage computed once."""
    from .compiler.workcell import load_workcell
    from .fileio import atomic_write
    from .pipeline import cell_targets, plan_and_compile

    asm = _assembly(args.assembly)
    dirs, disabled, params = _rules_setup(args)
    cell = load_workcell(args.workcell)             # a bad workcell stops the run before any output
    out = Path(args.out)
    targets = cell_targets(cell, args.targets or ())
    plan, program = plan_and_compile(asm, out, params, dirs, disabled, args.budget, targets, cell,
                                     args.targets or ())
    summary = {"assembly": asm.name, "steps": len(plan.steps), "cost": plan.cost,
               "fixtures": [f.name for f in plan.fixtures],
               "targets": {k: [str(Path(f).relative_to(out)) for f in v] for k, v in program.files.items()},
               "simulation": "not run (--no-simulate)"}
    print(plan.text())
    for name, files in program.files.items():
        print(f"{name}: " + ", ".join(str(Path(f).relative_to(out)) for f in files))
    status = 0
    if not args.no_simulate and "sim" in targets:
        result = _simulate(program, args, "sim", out / "sim", None)
        summary["simulation"] = result.verdict
        summary["simulation_ok"] = result.ok
        print(result.verdict)
        status = 0 if result.ok else 4
    atomic_write(out / "summary.json", json.dumps(summary, indent=2, sort_keys=True) + "\n")
    print(f"wrote {out}/ (plan.yaml, layout.svg, summary.json, the programs"
          + (", sim/)" if "simulation_ok" in summary else ")"))
    return status


def _simulate(program, args, target, out_dir, gif):
    from .pipeline import simulate_program

    print(f"simulating {len(program.plan.steps)} steps in the pybullet cell ({target} program)",
          file=sys.stderr, flush=True)
    return simulate_program(program, target, frames=not args.no_frames, out=out_dir, gif=gif,
                            progress=_step_progress)


def _step_progress(done: int, total: int, step) -> None:
    """One line a simulated step on stderr, so that a long simulation is not silent."""
    verdict = "ok" if step.status == "ok" else f"FAILED: {step.reason}"
    print(f"  step {step.index} of {total}: {step.operator} {step.items}: {verdict} "
          f"({step.end_s:.1f} s of cell time)", file=sys.stderr, flush=True)


def cmd_simulate(args) -> int:
    """Run a plan's program in the pybullet cell; exit 4 when a step fails."""
    from dataclasses import replace

    from .errors import InputError
    from .fileio import read_text_input
    from .pipeline import Program, compile_plan
    from .planner.plan import Plan

    src = Path(args.plan)
    plan_file = src / "plan.yaml" if src.is_dir() else src
    if src.is_dir() and not plan_file.is_file():
        raise InputError("no plan.yaml in this directory (give a run directory or a plan file)", str(src))
    plan = Plan.from_file(plan_file)
    asm = _plan_assembly(plan, plan_file, args.assembly)
    _, _, params = _rules_setup(args)
    if src.is_dir() and (src / "layout.json").is_file():
        # a run folder: its programs as written (edited, perhaps), checked against their layout
        program = Program.from_file(src, asm, args.workcell, params, plan=plan)
        if args.program not in program.texts:
            raise InputError(f"the folder holds no {args.program} program", str(src))
    else:
        # a plan: compiled here for the program it needs (a program file beside it is run as it is)
        program = compile_plan(plan, asm, args.workcell, [args.program], params=params)
        from .compiler.skeleton import registry

        program_file = plan_file.parent / registry()[args.program].file_name(asm.name)
        if program_file.is_file():
            program = replace(program, texts={**program.texts,
                                              args.program: read_text_input(program_file, "program file")})
    out = Path(args.out) if args.out else plan_file.parent / ("sim" if args.program == "sim" else f"sim-{args.program}")
    result = _simulate(program, args, args.program, out, Path(args.gif) if args.gif else None)
    print(result.verdict)
    print(f"wrote {out}/ (" + ", ".join(str(Path(f).relative_to(out)) if Path(f).is_relative_to(out) else f
                                        for f in _summarised(result.files)) + ")")
    return 0 if result.ok else 4


def _summarised(files: list[str]) -> list[str]:
    """The files a simulation wrote, with the key frames as one entry."""
    keys = [f for f in files if Path(f).name.startswith("step_")]
    rest = [f for f in files if f not in keys]
    return rest[:1] + ([f"{len(keys)} key frames"] if keys else []) + rest[1:]


def _modeler_opener(args):
    from .modeler.client import opener

    return opener(getattr(args, "modeler", None))


def cmd_batch(args) -> int:
    """Plan many models; exit 0 when every one planned, 3 when some did not."""
    import signal

    from .batch import run_batch

    targets = [t for x in args.compile or [] for t in x.split(",") if t]
    before = signal.signal(signal.SIGTERM, _interrupt)   # stopped like Ctrl-C: jobs killed, summary kept
    try:
        summary = run_batch(args.inputs, args.out, jobs=args.jobs, timeout=args.timeout or None,
                            scheduler=args.scheduler, targets=targets, budget=args.budget, rules=args.rules,
                            config=args.config, workcell=args.workcell, force=args.force, retry=args.retry)
    finally:
        signal.signal(signal.SIGTERM, before)
    counts = ", ".join(f"{n} {s}" for s, n in summary["counts"].items() if n)
    print(f"{len(summary['models'])} models: {counts} ({summary['reused']} up to date, {summary['ran']} run, "
          f"{summary['seconds']:.1f} s); wrote {args.out}/summary.json and summary.csv")
    return 0 if summary["counts"]["ok"] == len(summary["models"]) else 3


def cmd_bench(args) -> int:
    """Time the stages over growing assemblies; exit 0 when every target is met, 1 if not."""
    from .bench.run import format_targets, header, run_bench
    from .errors import InputError

    try:
        sizes = [int(x) for x in args.sizes.split(",") if x]
    except ValueError:
        raise InputError("sizes are whole numbers of parts, comma-separated", "--sizes") from None
    from .model.generate import FAMILIES

    families = [f for f in args.families.split(",") if f]
    for f in families:
        if f not in FAMILIES:
            raise InputError(f"unknown family '{f}' (families: {', '.join(FAMILIES)})", "--families")
    if args.quick:
        sizes, families, args.no_naive = [13, 50], ["stack"], True
    print(header(), flush=True)
    report = run_bench(sizes, families, naive=not args.no_naive, simulate=args.simulate, limit=args.limit,
                       out=args.out, echo=lambda line: print(line, flush=True),
                       progress=lambda line: print(line, file=sys.stderr, flush=True))
    print("\n".join(format_targets(report)))
    if args.out:
        print(f"wrote {args.out}")
    return 0 if all(t["met"] for t in report["targets"]) else 1


def _interrupt(*_):
    raise KeyboardInterrupt


def cmd_modeler_serve(args) -> int:
    """Serve the modeler over TCP until interrupted."""
    import os
    import signal

    from .modeler.client import TOKEN_ENV
    from .modeler.server import ModelerServer

    from .errors import InputError
    from .fileio import read_text_input

    if args.token and args.token_file:
        raise InputError("give the token once: --token-file or --token", "--token")
    if args.token_file:
        token = read_text_input(args.token_file, "token file").strip()
        if not token or "\n" in token:
            raise InputError("the token file holds one line, the token", args.token_file)
    else:
        token = args.token or os.environ.get(TOKEN_ENV) or None
    if args.token:
        print("archimedes modeler: --token shows in the process list (ps); prefer --token-file or "
              f"{TOKEN_ENV}", file=sys.stderr)
    server = ModelerServer(args.host, args.port, token)
    signal.signal(signal.SIGTERM, _interrupt)
    print(f"archimedes modeler: serving on {server.address} (protocol archimedes.modeler/1"
          + (", token required" if token else "") + "); Ctrl-C stops", file=sys.stderr, flush=True)
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        pass
    finally:
        server.server_close()
    print("archimedes modeler: stopped", file=sys.stderr)
    return 0


def workcell_option(p) -> None:
    p.add_argument("--workcell", metavar="NAME|FILE",
                   help="the workcell: a bundled one (adept_two_cell, the default: a SCARA with a flipper; "
                        "ur5e_cell: a six-axis arm that inserts from the side) or a workcell file")


class _Version(argparse.Action):
    """``--version``: a line a package, unwrapped (argparse's own action rewraps)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        print(version_text())
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="archimedes",
        description="Plan and execute mechanical assemblies from a solid model.")
    parser.add_argument("--version", action=_Version,
                        help="archimedes' version and those of the packages its answers depend on")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    # --debug after the command too (the internal-error line tells the user to add it)
    debug = argparse.ArgumentParser(add_help=False)
    debug.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                       help="show tracebacks of internal errors")
    debug.add_argument("--no-cache", action="store_true",
                       help="compute the relations, the interference check and the fixtures afresh, and do not "
                            "store them (the cache is "
                            "~/.cache/archimedes, or $ARCHIMEDES_CACHE_DIR)")
    debug.add_argument("--allow-outside", action="store_true",
                       help="let a model read files outside its own folder (meshes, scenes, a glTF's "
                            "buffers); without it such a reference is refused")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    asm_help = "an assembly YAML file, a directory with assembly.yaml, a scene file, or a library name"

    p = sub.add_parser("check", parents=[debug], help="validate an assembly and summarise it")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("analyze", parents=[debug], help="deduce contacts, blocking, precedence and its kernel")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--out", help="write the relations as JSON")
    p.add_argument("--mobility", action="store_true",
                   help="also give each part's free distance along every direction")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("explode", parents=[debug], help="the automatic exploded view (.png, .html or .glb)")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--out", required=True, help="output file; its extension picks the format")
    p.set_defaults(func=cmd_explode)

    def modeler_option(p):
        p.add_argument("--modeler", metavar="tcp://HOST:PORT",
                       help="ask a modeler server (archimedes modeler serve) instead of the in-process "
                            "modeler; its token, if any, from ARCHIMEDES_MODELER_TOKEN")

    def rule_options(p):
        p.add_argument("--rules", action="append", metavar="DIR",
                       help="a directory of extra rule files (repeatable). Rule files are Python and run "
                            "with your rights: use only those from people you trust")
        p.add_argument("--config", metavar="FILE",
                       help="rules config: disabled_rules, rules dirs, parameter overrides "
                            "(default knowledge_base/rules.yaml); the rules dirs it names are code too")

    p = sub.add_parser("rules", parents=[debug], help="list the rules, or write the rules page (--doc)",
                       description="List the rules, or write the rules page. A rule file is Python: loading "
                                   "one (--rules DIR, or a config's rules:) runs its code with your rights, "
                                   "and batch ships it to every worker. Run rule files only from people "
                                   "you trust.")
    rule_options(p)
    p.add_argument("--doc", metavar="FILE", help="write the rules page as Markdown")
    p.set_defaults(func=cmd_rules)

    p = sub.add_parser("evaluate", parents=[debug], help="run the rules over one candidate sequence")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--order", required=True,
                   help="comma-separated items: part names and weld:<name>")
    p.add_argument("--orientation", default="+z", help="design axis pointing up: +z (upright), -z, ...")
    p.add_argument("--explain", nargs="?", const="words", choices=("words", "facts"),
                   help="print why each rule fired, in sentences (or =facts: the facts as declared)")
    rule_options(p)
    workcell_option(p)
    p.set_defaults(func=cmd_evaluate)

    p = sub.add_parser("plan", parents=[debug], help="plan the assembly: the generic plan (.yaml or .json)")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--out", help="write the plan (.yaml or .json) and its fixtures' STL files")
    p.add_argument("--explain", nargs="?", const="words", choices=("words", "facts"),
                   help="print the rules behind each step, in sentences (or =facts: the facts they matched)")
    p.add_argument("--split", metavar="A,B,...", help="the parts of the first subassembly, if a split is needed")
    p.add_argument("--answers", metavar="FILE", help="an answers file: split: [A, B, ...]")
    p.add_argument("--interactive", action="store_true", help="ask at the terminal for a split when one is needed")
    p.add_argument("--no-discovery", action="store_true", help="do not split into subassemblies automatically")
    p.add_argument("--budget", type=_whole(0), metavar="N", help="steps to try in search of a cheaper plan")
    workcell_option(p)
    modeler_option(p)
    rule_options(p)
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("compile", parents=[debug], help="compile a plan for targets (vplus, rapid, sim, pert, ...)")
    p.add_argument("plan", help="a plan file (.yaml or .json) from archimedes plan")
    p.add_argument("--target", action="append", required=True, metavar="NAME",
                   help="a target name (repeatable, or comma-separated)")
    p.add_argument("--out", required=True, help="output directory")
    workcell_option(p)
    p.add_argument("--targets", action="append", metavar="DIR", help="a directory of extra target folders")
    p.add_argument("--assembly", help="the assembly, if the plan's source is not found")
    rule_options(p)
    p.set_defaults(func=cmd_compile)

    p = sub.add_parser("run", parents=[debug], help="the main job: plan the assembly and compile it for every target")
    p.add_argument("assembly", help=asm_help)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--budget", type=_whole(0), metavar="N", help="steps to try in search of a cheaper plan")
    workcell_option(p)
    p.add_argument("--targets", action="append", metavar="DIR", help="a directory of extra target folders")
    p.add_argument("--no-simulate", action="store_true", help="do not run the sim program in the pybullet cell")
    p.add_argument("--no-frames", action="store_true", help="simulate without key frames and the animation")
    rule_options(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("simulate", parents=[debug], help="run a plan's program in the pybullet workcell and check the result")
    p.add_argument("plan", metavar="PLAN_OR_RUN_DIR", help="a run directory (from archimedes run) or a plan file")
    p.add_argument("--program", choices=("sim", "vplus", "rapid"), default="sim",
                   help="the program to execute: the sim program, the V+ program or the RAPID module, "
                        "each through an interpreter of its controller (default sim)")
    p.add_argument("--gif", help="where to write the animation (default OUT/assembly.gif)")
    p.add_argument("--out", help="output directory (default: sim/, sim-vplus/ or sim-rapid/ beside the plan)")
    p.add_argument("--no-frames", action="store_true",
                   help="no key frames, and no animation unless --gif names one")
    workcell_option(p)
    p.add_argument("--assembly", help="the assembly, if the plan's source is not found")
    rule_options(p)
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("batch", parents=[debug], help="plan (and compile) many assemblies in parallel, resumably")
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="directories, globs, manifests (.txt lines or YAML 'models:'), assembly files or "
                        "library names")
    p.add_argument("--out", required=True, help="output directory: one folder a model, summary.json and .csv")
    p.add_argument("--jobs", type=_whole(1), metavar="N", help="models at once on this machine (default: the cores)")
    p.add_argument("--timeout", type=_seconds, default=600.0, metavar="S",
                   help="seconds a model may take before it is stopped (default 600; 0: no limit)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask cluster (tcp://HOST:8786) instead of the local pool")
    p.add_argument("--compile", action="append", metavar="TARGETS",
                   help="also compile for these targets (comma-separated, repeatable)")
    p.add_argument("--budget", type=_whole(0), metavar="N", help="steps to try in search of a cheaper plan")
    p.add_argument("--force", action="store_true", help="run every model, even those up to date")
    p.add_argument("--retry", action="store_true",
                   help="run again the models that timed out or whose worker failed")
    workcell_option(p)
    rule_options(p)
    p.set_defaults(func=cmd_batch)

    p = sub.add_parser("bench", parents=[debug], help="stage times and memory over growing assemblies, against the targets")
    p.add_argument("--sizes", default="13,50,200,1000", help="numbers of parts (default 13,50,200,1000)")
    p.add_argument("--families", default="stack,multi",
                   help="stack (pins and disks, like the pattern wheel) and multi (pinned from three sides)")
    p.add_argument("--limit", type=_seconds, default=120.0, metavar="S", help="seconds a case may take (default 120)")
    p.add_argument("--no-naive", action="store_true", help="skip the naive baseline")
    p.add_argument("--simulate", action="store_true", help="also time the pattern wheel's simulation")
    p.add_argument("--quick", action="store_true",
                   help="the wheel, the real pairs and stacks of 13 and 50 parts, no naive baseline (under a minute)")
    p.add_argument("--out", help="write the report as JSON")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("modeler", parents=[debug], help="the modeler as a network service")
    msub = p.add_subparsers(dest="modeler_command", metavar="ACTION", required=True)
    q = msub.add_parser("serve", parents=[debug], help="answer modeler queries over TCP (JSON lines, protocol archimedes.modeler/1)")
    q.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1, loopback)")
    q.add_argument("--port", type=_whole(0, 65535), default=7411, help="TCP port (default 7411; 0 picks a free one)")
    q.add_argument("--token-file", metavar="FILE",
                   help="a file holding the shared secret the clients must present (one line, 16 characters "
                        "or more); required beyond loopback. Or set ARCHIMEDES_MODELER_TOKEN")
    q.add_argument("--token", help="the secret itself; it shows in the process list (ps), so prefer "
                                   "--token-file or ARCHIMEDES_MODELER_TOKEN")
    q.set_defaults(func=cmd_modeler_serve)

    p = sub.add_parser("show", parents=[debug], help="render the assembled model (.png, .html or .glb)")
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
    from .model.meshes import ALLOW_OUTSIDE
    from .relations.cache import ENABLED
    from .timing import fewer_collections

    # the options that hold for the whole command, and only for it (main may be called again)
    settings = [ALLOW_OUTSIDE.set(bool(getattr(args, "allow_outside", False))),
                ENABLED.set(not getattr(args, "no_cache", False))]
    try:
        with fewer_collections():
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
              f"(rerun with --debug for the traceback, and please report it with: {version_line()})",
              file=sys.stderr)
        return 1
    finally:
        ALLOW_OUTSIDE.reset(settings[0])
        ENABLED.reset(settings[1])


if __name__ == "__main__":
    sys.exit(main())
