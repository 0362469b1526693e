"""The ``turtlesim2d`` command line.

``turtlesim2d mission``
    Fly the square (or any waypoints) on the simulated Burger, print the autograder's
    verdict, and write the trajectory and its plot.
``turtlesim2d grade FILE``
    Grade a ``trajectory.csv`` with the seed's rubric; or run a student's ``closed_loop.py``
    unmodified (in-process, or ``--ros`` against real ROS 1) and grade its ground truth; or
    do that for every script of a folder.
``turtlesim2d sweep --kp START STOP N --kd START STOP N``
    Fly the square for a whole (Kp, Kd) grid at once and map mission time, worst vertex error
    and score, with the Jury boundary of the linear heading loop (``-o sweep.png``); with
    ``--script closed_loop.py``, the student's own script over the grid (``_kp:=`` ``_kd:=``).
``turtlesim2d report closed_loop.py [-o ros4_report.pdf]``
    The assignment's report, from the student's own script: its graded run, its code, its
    trajectory and its gains (notebook 05 run for that script and exported to PDF).

Every subcommand takes ``--json`` for one JSON object on stdout. Bad input, whether argparse
or the kit finds it, prints one line on stderr naming the problem and what to do, and exits
with status 2, without argparse's usage block and without a traceback (``--help`` still
prints the usage).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

from turtlesim2d.errors import InputError
from turtlesim2d.model import PROFILES

__all__ = ["build_parser", "main"]

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130


def _one_line(text: object) -> str:
    """Join a message's lines, so that bad input is always reported on one line."""
    return " ".join(line.strip() for line in str(text).splitlines() if line.strip())


class _Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line on stderr and exit status 2.

    argparse prints its usage block before the error; here the line names the problem
    and points to ``--help`` instead. Subcommands use the same class
    (``add_subparsers(parser_class=_Parser)``), and an unrecognised option is reported by
    the subcommand it was given to.
    """

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        #: The subcommands' parsers by name (filled in by :func:`build_parser`).
        self.commands: dict[str, argparse.ArgumentParser] = {}

    def error(self, message: str) -> NoReturn:
        """Print one line, PROG: error: MESSAGE; see `PROG --help`, on stderr; exit 2."""
        self.exit(
            EXIT_BAD_INPUT,
            f"{self.prog}: error: {_one_line(message)}; see `{self.prog} --help`\n",
        )

    def parse_args(self, args=None, namespace=None):
        """Parse as argparse does; an unrecognised option is the subcommand's error."""
        parsed, extras = self.parse_known_args(args, namespace)
        if extras:
            owner = self.commands.get(getattr(parsed, "command", None), self)
            owner.error(f"unrecognized arguments: {' '.join(extras)}")
        return parsed


def _number(text: str) -> float:
    """Parse a finite float for argparse, with a message that names the problem."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def _pairs(text: str, noun: str, names: str, example: str) -> tuple[tuple[float, float], ...]:
    """Parse ``"4,0 4,4"`` (or ``;``-separated) into pairs of finite numbers."""
    pairs = [p for p in text.replace(";", " ").split() if p]
    if not pairs:
        short = " ".join(example.split()[:2])
        raise argparse.ArgumentTypeError(f"the {noun} list is empty: give pairs like '{short}'")
    out = []
    for pair in pairs:
        parts = pair.split(",")
        if len(parts) != 2:
            raise argparse.ArgumentTypeError(
                f"{noun} {pair!r} is not a pair {names}: write them like '{example}'"
            )
        try:
            out.append((_number(parts[0]), _number(parts[1])))
        except argparse.ArgumentTypeError as exc:
            raise argparse.ArgumentTypeError(f"{noun} {pair!r}: {exc}") from None
    return tuple(out)


def _waypoints(text: str) -> tuple[tuple[float, float], ...]:
    """Parse ``"4,0 4,4 0,4 0,0"`` (or ``;``-separated) into waypoints."""
    return _pairs(text, "waypoint", "x,y", "4,0 4,4 0,4 0,0")


def _gain_sets(text: str) -> list[tuple[float, float]]:
    """Parse ``"0.5,0 2,0.5 8,2"`` into (Kp, Kd) gain sets."""
    return list(_pairs(text, "gain set", "Kp,Kd", "0.5,0 2,0.5 8,2"))


def _output_folder(option: str, path: str | Path) -> Path:
    """Make the folder of an output file, before any work whose result it will hold.

    Raises
    ------
    InputError
        When the folder cannot be made or written to, naming the option and the reason.
    """
    out = Path(path)
    folder = out.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"{option} {out}: cannot make the folder {folder} ({exc.strerror or exc}); "
            "give a path in a folder you can write to"
        ) from None
    if not os.access(folder, os.W_OK):
        raise InputError(
            f"{option} {out}: the folder {folder} is not writable; "
            "give a path in a folder you can write to"
        )
    return out


def _print_json(data: dict) -> None:
    json.dump(data, sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def _cmd_mission(args: argparse.Namespace) -> int:
    from turtlesim2d.assignment import SQUARE
    from turtlesim2d.mission import run_mission
    from turtlesim2d.trajectory import save_csv

    if args.output:
        _output_folder("-o", args.output)
    if args.plot:
        if Path(args.plot).suffix.lower() not in {".png", ".pdf", ".svg"}:  # before the run
            raise InputError(f"--plot {args.plot}: the file must end in .png, .pdf or .svg")
        _output_folder("--plot", args.plot)
    result = run_mission(
        args.waypoints or SQUARE,
        kp=args.kp,
        kd=args.kd,
        kv=args.kv,
        max_speed=args.max_speed,
        profile=args.profile,
        dt=args.dt,
    )
    grade = result.grade()
    written = []
    if args.output:
        if args.columns == "sparse":  # what the template's odom_callback logs
            written.append(save_csv(args.output, result.trajectory.sparse(100), columns="xy"))
        else:
            written.append(save_csv(args.output, result.trajectory, columns=args.columns))
    if args.plot:
        written.append(_save_plot(result, args.plot, grade))
    robustness = None
    if args.robust:
        from turtlesim2d.robust import robust_mission

        if args.profile != "gazebo":
            raise InputError("--robust varies the gazebo profile: use it with --profile gazebo")
        robustness = robust_mission(
            args.waypoints or SQUARE,
            kp=args.kp,
            kd=args.kd,
            kv=args.kv,
            max_speed=args.max_speed,
            dt=args.dt,
            seed=args.seed,
            keep_trajectories=False,
        )
    if args.json:
        data = grade.to_dict()
        data.update(
            mission_time=result.mission_time,
            stopped=result.stopped,
            profile=result.profile.name,
            gains={"kp": args.kp, "kd": args.kd, "kv": args.kv, "max_speed": args.max_speed},
            files=[str(p) for p in written],
        )
        if robustness is not None:
            data["robustness"] = robustness.to_dict()
        _print_json(data)
    else:
        g = result.gains
        print(
            f"Square mission, profile {result.profile.name!r}: Kp={g.kp:g}, Kd={g.kd:g}, "
            f"Kv={g.kv:g}, max speed {g.max_speed:g} m/s"
        )
        print(
            f"mission time {result.mission_time:.1f} s, "
            + ("robot stopped" if result.stopped else "robot still MOVING at the end")
            + (", TIMED OUT" if result.timed_out else "")
        )
        print(grade.table())
        if robustness is not None:
            n = robustness.n_variants
            print(f"\nRobustness ({n} plausible Gazebo variants, seed {args.seed}):")
            print(robustness.table())
        for path in written:
            print(f"wrote {path}")
    return 0


def _save_plot(result, path: str, grade) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from turtlesim2d.trajectory import plot_trajectory

    out = Path(path)  # its suffix and folder were checked before the run
    fig, ax = plt.subplots(figsize=(6, 6))
    g = result.gains
    plot_trajectory(
        result.trajectory,
        waypoints=result.waypoints,
        ax=ax,
        label=f"Kp={g.kp:g}, Kd={g.kd:g}, Kv={g.kv:g}",
    )
    ax.set_title(
        f"{result.profile.name} profile: {grade.vertices_reached}/{len(grade.vertices)} vertices, "
        f"{result.mission_time:.1f} s"
    )
    ax.legend(loc="center")
    fig.savefig(out, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return out


def _cmd_grade_script(args: argparse.Namespace, path: Path) -> int:
    """``grade closed_loop.py`` or ``grade FOLDER``: run the script(s), grade the ground truth."""
    from turtlesim2d.runtime import grade_script

    kwargs = {"ros": args.ros, "profile": args.profile, "outdir": args.out,
              "limits": _limits(args), "wall_limit": args.wall}
    if args.script_args:
        if path.is_dir():
            raise InputError("the script's arguments (after --) go with one closed_loop.py, "
                             "not a folder")
        kwargs["args"] = args.script_args
    if path.is_dir():
        return _cmd_grade_folder(args, path, kwargs)
    if isinstance(args.csv, str):
        raise InputError(f"--csv {args.csv}: a gradebook has one row per submission, so give "
                         "a folder of them (for a trajectory, --csv takes no file)")
    if args.robust:
        return _cmd_grade_robust(args, path, kwargs)
    result = grade_script(path, **kwargs)
    check = _closed_loop(args, path, result, kwargs)
    if args.json:
        data = result.to_dict()
        data["closed_loop"] = None if check is None else check.to_dict()
        _print_json(data)
    else:
        print(result.report())
        _print_check(check)
        if args.out:
            print(f"wrote its ground truth, its own trajectory.csv, JSON and plot to {args.out}")
    return 0


def _closed_loop(args: argparse.Namespace, path: Path, result: object,
                 kwargs: dict) -> object | None:
    """Return the closed-loop check of one script, unless --no-closed-loop (in-process)."""
    if not args.closed_loop or args.ros:
        return None
    from turtlesim2d.closedloop import check_closed_loop

    return check_closed_loop(path, nominal=result, **kwargs)


def _print_check(check: object | None) -> None:
    if check is None:
        return
    import textwrap

    text = f"closed-loop check: {check.verdict}: {check.why}"  # type: ignore[attr-defined]
    print(textwrap.fill(text, 88, subsequent_indent="    "))


def _cmd_grade_folder(args: argparse.Namespace, path: Path, kwargs: dict) -> int:
    """``grade FOLDER``: every script at once; a table, JSON, or a gradebook CSV."""
    from turtlesim2d.gradebook import gradebook_rows, write_gradebook
    from turtlesim2d.runtime import folder_table, grade_folder, regrade_folder

    if args.robust and (args.ros or args.profile != "gazebo"):
        raise InputError("--robust runs the gazebo variants in-process: leave out --ros and "
                         "--profile burger")
    if args.csv is True:
        raise InputError("--csv with a folder writes its gradebook: give the file, e.g. "
                         "--csv grades.csv")
    out = _output_folder("--csv", args.csv) if args.csv else None
    results = grade_folder(path, workers=args.workers, **kwargs)
    checks = {}
    if args.closed_loop_folder:
        from turtlesim2d.closedloop import check_closed_loop

        checks = regrade_folder(results, path, check_closed_loop, **kwargs)
    robust = {}
    if args.robust:
        from turtlesim2d.robust import robust_script

        options = {k: v for k, v in kwargs.items() if k not in ("ros", "outdir", "profile")}
        robust = regrade_folder(results, path, robust_script, seed=args.seed, **options)
    rows = gradebook_rows(results, path, checks=checks, robust=robust)
    if out is not None:
        write_gradebook(out, rows)
    if args.json:
        data = {"folder": str(path), "scripts": [r.to_dict() for r in results], "rows": rows}
        _print_json(data)
        return 0
    for r in results:
        print(r.report())
        _print_check(checks.get(r.script))
        if r.script in robust:
            print(f"robustness: {robust[r.script].summary}")
        print()
    print(folder_table(results, path))
    if out is not None:
        print(f"wrote the gradebook ({len(rows)} rows) to {out}")
    return 0


def _cmd_grade_robust(args: argparse.Namespace, path: Path, kwargs: dict) -> int:
    """``grade closed_loop.py --robust``: the verdict under the ensemble of Gazebo variants."""
    from turtlesim2d.robust import robust_script

    if args.ros:
        raise InputError("--robust runs the variants in-process: leave out --ros")
    if args.profile != "gazebo":
        raise InputError("--robust varies the gazebo profile: use it with --profile gazebo")
    options = {k: v for k, v in kwargs.items() if k not in ("ros", "outdir", "profile")}
    robustness = robust_script(path, seed=args.seed, **options)
    result = robustness.nominal.run_result
    check = _closed_loop(args, path, result, options)
    if args.out:
        result.save(args.out)
    if args.json:
        data = result.to_dict()
        data["robustness"] = robustness.to_dict()
        data["closed_loop"] = None if check is None else check.to_dict()
        _print_json(data)
    else:
        print(result.report())
        _print_check(check)
        n = robustness.n_variants
        print(f"\nRobustness ({n} plausible Gazebo variants, seed {args.seed}):")
        print(robustness.table())
        if args.out:
            print(f"wrote the nominal run's ground truth, log, JSON and plot to {args.out}")
    return 0


def _size(text: str) -> int:
    """Parse a size in bytes for argparse: ``2G``, ``512M``, ``64k`` or a plain number."""
    units = {"k": 1 << 10, "m": 1 << 20, "g": 1 << 30}
    t = text.strip().lower().removesuffix("ib").removesuffix("b")
    scale = units.get(t[-1:], 1)
    number = t[:-1] if t[-1:] in units else t
    try:
        value = float(number) * scale
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a size: write it like 2G, 512M or 65536"
        ) from None
    if not math.isfinite(value) or value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive size")
    return int(value)


def _positive(text: str) -> float:
    """Parse a positive finite number for argparse."""
    value = _number(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def _limits(args: argparse.Namespace) -> object:
    """Return the box's limits from ``grade``'s options (the defaults where none is given)."""
    from turtlesim2d.runtime.sandbox import Limits

    return Limits(memory=args.memory, cpu=args.cpu, file_size=args.file_size, disk=args.disk,
                  output=args.output_keep, output_limit=args.output_limit,
                  processes=int(args.processes))


def _add_box_arguments(parser: argparse.ArgumentParser) -> None:
    """Add what a graded script's box may use (turtlesim2d/runtime/sandbox.py)."""
    from turtlesim2d.runtime.sandbox import WALL_LIMIT, Limits

    d = Limits()
    box = parser.add_argument_group(
        "the script's box (README: What a graded script can and cannot do)")
    box.add_argument("--memory", type=_size, default=d.memory, metavar="SIZE",
                     help="address space of each of its processes (2G)")
    box.add_argument("--cpu", type=_positive, default=d.cpu, metavar="S",
                     help="CPU seconds of each of its processes (%(default)g)")
    box.add_argument("--wall", type=_positive, default=WALL_LIMIT, metavar="S",
                     help="wall-clock seconds of a run, whatever it does (%(default)g)")
    box.add_argument("--file-size", type=_size, default=d.file_size, metavar="SIZE",
                     help="largest file it may write (64M)")
    box.add_argument("--disk", type=_size, default=d.disk, metavar="SIZE",
                     help="everything in its folder together (256M)")
    box.add_argument("--output-keep", type=_size, default=d.output, metavar="SIZE",
                     help="of its stdout and stderr, the first and last part kept (1M)")
    box.add_argument("--output-limit", type=_size, default=d.output_limit, metavar="SIZE",
                     help="output after which it is stopped (64M)")
    box.add_argument("--processes", type=_positive, default=d.processes, metavar="N",
                     help="processes at once (%(default)d)")


def _cmd_grade(args: argparse.Namespace) -> int:
    from turtlesim2d.grading import grade
    from turtlesim2d.trajectory import load_csv

    path = Path(args.file)
    if path.is_dir() or (args.csv is not True and path.suffix.lower() == ".py"):
        return _cmd_grade_script(args, path)
    if args.ros or args.out:
        raise InputError("--ros and --out apply to a closed_loop.py or a folder of scripts")
    if args.robust:
        raise InputError(
            "--robust re-runs a script under each variant, and a trajectory cannot be re-run: "
            "give the closed_loop.py (or use `turtlesim2d mission --robust` for gains)"
        )
    if path.suffix.lower() != ".csv" and args.csv is not True:
        raise InputError(
            f"{path}: expected a trajectory .csv file (use --csv to grade a file with "
            "another ending as a trajectory)"
        )
    trajectory = load_csv(path)
    verdict = grade(trajectory, mission_time=args.time)
    if args.json:
        data = verdict.to_dict()
        data["file"] = str(path)
        _print_json(data)
    else:
        print(f"Grading {path} ({len(trajectory)} samples)")
        print(verdict.table())
    return 0


def _cmd_sweep(args: argparse.Namespace) -> int:
    from turtlesim2d.sweep import DATA_SUFFIXES, FIGURE_SUFFIXES, sweep

    if args.script and (args.kv is not None or args.max_speed is not None):
        raise InputError("--kv and --max-speed set the kit's own mission; with --script the "
                         "script's own controller sets its speed: leave them out")
    outputs = [Path(p) for p in args.output or []]
    for out in outputs:
        if out.suffix.lower() not in DATA_SUFFIXES + FIGURE_SUFFIXES:
            raise InputError(
                f"-o {out}: the file must end in {', '.join(DATA_SUFFIXES + FIGURE_SUFFIXES)}"
            )
        _output_folder("-o", out)  # before the grid, whose maps it is to hold
    if any(o.suffix.lower() in FIGURE_SUFFIXES for o in outputs):
        import matplotlib

        matplotlib.use("Agg")
    progress = False if args.no_progress else None
    # what was given; the rest are sweep()'s and sweep_script()'s own defaults
    given = {k: v for k in ("kp", "kd", "kv", "max_speed") if (v := getattr(args, k)) is not None}
    if args.script:
        from turtlesim2d.sweep import sweep_script

        result = sweep_script(args.script, **given, profile=args.profile, workers=args.workers,
                              progress=progress)
    else:
        result = sweep(**given, profile=args.profile, workers=args.workers, progress=progress)
    written = [result.save(out) for out in outputs]
    summary = result.summary()
    if args.json:
        data = result.to_dict()
        data["files"] = [str(p) for p in written]
        _print_json(data)
        return 0
    k, d = result.kp, result.kd
    print(f"Sweep of {result.subject()}: Kp {k[0]:g}..{k[-1]:g} ({k.size}), "
          f"Kd {d[0]:g}..{d[-1]:g} ({d.size})")
    print(
        f"{summary['passed']} pass (4/4 vertices on time), {summary['timed_out']} time out; "
        f"inside the Jury region of the linear loop: {summary['passed_inside_jury']} pass, "
        f"{summary['failed_inside_jury']} fail; outside it {summary['passed_outside_jury']} pass"
    )
    best = summary["fastest"]
    if best:
        print(
            f"fastest pass: Kp={best['kp']:.3g}, Kd={best['kd']:.3g} in "
            f"{best['mission_time']:.1f} s (worst vertex {best['worst_error']:.3f} m)"
        )
    unit = "runs" if args.script else "missions"
    print(
        f"{summary['wall_time_s']:.2f} s wall, {summary['missions_per_s']:.3g} {unit}/s, "
        f"{result.batch.stats['workers']} thread(s)"
    )
    for path in written:
        print(f"wrote {path}")
    return 0


def _cmd_report(args: argparse.Namespace) -> int:
    """``report closed_loop.py``: the report of the student's own script, as a PDF."""
    import time

    from turtlesim2d.script_report import pdf_pages, render_report

    script = Path(args.script)
    if script.suffix != ".py" or not script.is_file():
        raise InputError(f"{script}: no such script; give the path of the student's "
                         "closed_loop.py")
    if Path(args.output).suffix.lower() != ".pdf":
        raise InputError(f"-o {args.output}: the report is a PDF: give a file ending in .pdf, "
                         "e.g. ros4_report.pdf")
    out = _output_folder("-o", args.output)
    if args.ipynb:
        _output_folder("--ipynb", args.ipynb)
    sweep = None
    if args.sweep or args.sweep_kp or args.sweep_kd:
        from turtlesim2d.sweep import SCRIPT_KD, SCRIPT_KP

        sweep = {"kp": tuple(args.sweep_kp or SCRIPT_KP), "kd": tuple(args.sweep_kd or SCRIPT_KD)}
    start = time.perf_counter()
    path = render_report(script, out, name=args.name, gains=args.gains, sweep=sweep,
                         profile=args.profile, notebook=args.notebook, ipynb=args.ipynb)
    print(f"wrote {path} ({pdf_pages(path)} pages, {time.perf_counter() - start:.1f} s)"
          + (f" and {args.ipynb}" if args.ipynb else ""))
    return 0


def _add_report_parser(sub: argparse._SubParsersAction) -> None:
    r = sub.add_parser(
        "report",
        help="the assignment's report of a student's closed_loop.py: ros4_report.pdf from its "
        "own run (notebook 05)",
        epilog="Figures, tables and code excerpts come from the script's own graded run; the "
        "prose is yours: write it in your copy of notebooks/05_report.ipynb and give it with "
        "--notebook (without it the PDF has marked placeholders).",
    )
    r.add_argument("script", metavar="closed_loop.py", help="the student's script")
    r.add_argument("-o", "--output", default="ros4_report.pdf", metavar="PDF",
                   help="the PDF to write (%(default)s, the name the assignment asks for)")
    r.add_argument("--name", default=None, help="the student's name for the title line")
    r.add_argument("--gains", type=_gain_sets, default=None, metavar='"Kp,Kd ..."',
                   help="the gain sets the Kp/Kd section runs (default '0.5,0 2,0.5 8,2 12,4'); "
                   "the script itself when it reads ~kp and ~kd, else the kit's mission")
    r.add_argument("--sweep", action="store_true",
                   help="also run the script over a 5 x 5 (Kp, Kd) grid (it must read ~kp, ~kd)")
    r.add_argument("--sweep-kp", type=_number, nargs=3, metavar=("START", "STOP", "N"),
                   default=None, help="the sweep's Kp grid (1 9 5; implies --sweep)")
    r.add_argument("--sweep-kd", type=_number, nargs=3, metavar=("START", "STOP", "N"),
                   default=None, help="the sweep's Kd grid (0 2 5; implies --sweep)")
    r.add_argument("--profile", choices=sorted(PROFILES), default=None,
                   help="robot behaviour (gazebo, the autograder's world)")
    r.add_argument("--notebook", default=None, metavar="REPORT.ipynb",
                   help="your copy of notebooks/05_report.ipynb, with your prose (default: the "
                   "kit's template)")
    r.add_argument("--ipynb", default=None, metavar="OUT.ipynb",
                   help="also write the executed notebook (open it in JupyterLab to write your "
                   "prose, then give it back with --notebook)")
    r.set_defaults(func=_cmd_report)


def _cmd_autograder(args: argparse.Namespace) -> int:
    """``autograder build`` / ``run`` / ``selftest``: the Gradescope autograder."""
    from turtlesim2d import autograder as ag

    if args.action == "build":
        _output_folder("-o", args.output)
        config = ag.AutograderConfig(
            profile=args.profile, time_limit=args.time_limit, robust=args.robust,
            closed_loop=args.closed_loop, open_loop_penalty=args.open_loop_penalty,
            points_per_vertex=args.points_per_vertex, points_on_time=args.points_on_time,
            visibility=args.visibility,
        )
        out = ag.build(args.output, config)
        print(f"wrote {out} ({out.stat().st_size / 1e6:.1f} MB): upload it on Gradescope's "
              "Configure Autograder page (Ubuntu 22.04 base image)")
        return 0
    if args.action == "selftest":
        data = ag.selftest(args.source)
        print(f"the reference solution scores {data['score']:g}: the autograder works here")
        return 0
    if args.root is None and args.submission is None:
        raise InputError("autograder run needs --root DIR (laid out like /autograder) or "
                         "--submission DIR (your own folder, to see what Gradescope will say)")
    config = ag.AutograderConfig.load(args.config) if args.config else None
    if args.root is None:  # the student's pre-check
        with tempfile.TemporaryDirectory(prefix="turtlesim2d-precheck-") as tmp:
            data = ag.run(tmp, submission=args.submission, config=config)
    else:
        data = ag.run(args.root, submission=args.submission, config=config)
    if args.json:
        _print_json(data)
    else:
        print(ag.summarize(data))
        if args.root is not None:
            print(f"\nwrote {Path(args.root) / 'results' / 'results.json'}")
    return 0


def _add_autograder_parser(sub: argparse._SubParsersAction) -> None:
    from turtlesim2d.autograder import VISIBILITIES, AutograderConfig

    d = AutograderConfig()  # the defaults are the course-less autograder's
    a = sub.add_parser("autograder", help="the course's Gradescope autograder: build the zip, "
                       "run it on a folder, or pre-check a submission")
    actions = a.add_subparsers(dest="action", metavar="ACTION", required=True)
    b = actions.add_parser("build", help="write autograder.zip for Gradescope")
    b.add_argument("-o", "--output", default="autograder.zip", metavar="ZIP",
                   help="the zip to write (%(default)s)")
    b.add_argument("--profile", choices=sorted(PROFILES), default=d.profile,
                   help="the robot graded on (%(default)s)")
    b.add_argument("--time-limit", type=_positive, default=d.time_limit, metavar="S",
                   help="simulated seconds a script may run (%(default)g)")
    b.add_argument("--no-robust", dest="robust", action="store_false",
                   help="leave out the robustness grading (12 more runs)")
    b.add_argument("--no-closed-loop", dest="closed_loop", action="store_false",
                   help="leave out the closed-loop check (2 more runs)")
    b.add_argument("--open-loop-penalty", type=_number, default=d.open_loop_penalty,
                   metavar="POINTS",
                   help="points off when the check finds open loop (0: only reported)")
    b.add_argument("--points-per-vertex", type=_number, default=d.points_per_vertex,
                   metavar="POINTS",
                   help="(%(default)g)")
    b.add_argument("--points-on-time", type=_number, default=d.points_on_time,
                   metavar="POINTS",
                   help="for finishing on time and exiting by itself (%(default)g)")
    b.add_argument("--visibility", default=d.visibility, choices=VISIBILITIES,
                   help="when students see the tests (%(default)s)")
    r = actions.add_parser("run", help="grade a folder laid out like /autograder, or your own "
                           "submission folder (what Gradescope will say)")
    r.add_argument("--root", default=None, metavar="DIR",
                   help="a folder laid out like /autograder: submission/, results/, source/")
    r.add_argument("--submission", default=None, metavar="DIR",
                   help="grade this folder (your closed_loop.py and ros4_report.pdf)")
    r.add_argument("--config", default=None, metavar="autograder.json",
                   help="the course's settings (default: ROOT/source/autograder.json)")
    r.add_argument("--json", action="store_true", help="print results.json")
    t = actions.add_parser("selftest", help="grade the zip's reference solution (setup.sh)")
    t.add_argument("--source", default="/autograder/source", metavar="DIR",
                   help="the unpacked zip (%(default)s)")
    a.set_defaults(func=_cmd_autograder)


def _seed(text: str) -> int:
    """Parse a whole number >= 0 for ``--seed``."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is negative: give a whole number >= 0")
    return value


def _add_robust_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--robust`` and ``--seed`` (see :mod:`turtlesim2d.robust`)."""
    parser.add_argument(
        "--robust",
        action="store_true",
        help="also grade under 12 plausible Gazebo variants and say whether the verdict is "
        "fragile (docs/model-variants.md)",
    )
    parser.add_argument(
        "--seed",
        type=_seed,
        default=0,
        help="seed of --robust's odometry-noise draws (%(default)s)",
    )


def _add_mission_options(parser: argparse.ArgumentParser, *, unset: bool = False) -> None:
    """Add the options that ``mission`` and ``sweep`` share: --kv, --max-speed, --profile.

    With ``unset`` the defaults are None (``sweep`` fills them in, and refuses them with
    ``--script``), and the help names the kit's defaults.
    """
    from turtlesim2d.mission import DEFAULT_GAINS

    kv, speed = DEFAULT_GAINS.kv, DEFAULT_GAINS.max_speed
    parser.add_argument(
        "--kv", type=_number, default=None if unset else kv,
        help=f"distance P gain, 1/s ({kv:g})",
    )
    parser.add_argument(
        "--max-speed",
        type=_number,
        default=None if unset else speed,
        help=f"speed cap, m/s ({speed:g})",
    )
    parser.add_argument(
        "--profile",
        choices=sorted(PROFILES),
        default="gazebo",
        help="robot behaviour (%(default)s)",
    )


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser.

    Returns
    -------
    argparse.ArgumentParser
        The parser with all subcommands.
    """
    from turtlesim2d import __version__
    from turtlesim2d.mission import DEFAULT_GAINS

    parser = _Parser(
        prog="turtlesim2d",
        description="The TurtleBot3 square assignment offline: simulate, grade, analyse.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(
        dest="command", metavar="COMMAND", required=True, parser_class=_Parser
    )

    m = sub.add_parser("mission", help="fly the square under the PD controller and grade it")
    m.add_argument(
        "--kp", type=_number, default=DEFAULT_GAINS.kp, help="heading PD Kp (%(default)s)"
    )
    m.add_argument(
        "--kd", type=_number, default=DEFAULT_GAINS.kd, help="heading PD Kd per tick (%(default)s)"
    )
    _add_mission_options(m)
    m.add_argument("--dt", type=_number, default=0.1, help="control period, s (%(default)s)")
    m.add_argument(
        "--waypoints", type=_waypoints, default=None, help="waypoints as 'x,y x,y ...' (the square)"
    )
    m.add_argument("-o", "--output", metavar="CSV", help="write the full-rate trajectory here")
    m.add_argument(
        "--columns",
        choices=("xy", "sparse", "full"),
        default="xy",
        help="CSV content: 'xy' is the seed's x,y format at the full 30 Hz rate, 'sparse' the "
        "template's own log (one point per 100 odometry messages), 'full' adds a header and "
        "t, theta, v, omega (%(default)s)",
    )
    m.add_argument("--plot", metavar="FILE.png", help="write the seed-style trajectory plot here")
    m.add_argument("--json", action="store_true", help="print one JSON object")
    _add_robust_arguments(m)
    m.set_defaults(func=_cmd_mission)

    g = sub.add_parser(
        "grade",
        epilog="A script's own arguments follow --, as rosrun passes them: "
        "`turtlesim2d grade closed_loop.py -- _kp:=4 _kd:=1` (read with "
        "rospy.get_param('~kp')); remappings (cmd_vel:=/x) too.",
        help="grade a trajectory.csv, or run a student's closed_loop.py (or a folder of them) "
        "and grade it",
    )
    g.add_argument(
        "file",
        metavar="TRAJECTORY.csv|closed_loop.py|FOLDER",
        help="a trajectory to grade, a script to run unmodified and grade, or a folder of scripts",
    )
    g.add_argument(
        "--ros",
        action="store_true",
        help="run the script against real ROS 1 (Debian's packages) instead of in-process",
    )
    g.add_argument(
        "--profile",
        choices=sorted(PROFILES),
        default="gazebo",
        help="robot behaviour for a script (%(default)s)",
    )
    g.add_argument(
        "--out",
        metavar="DIR",
        default=None,
        help="for a script: write its ground truth, its own trajectory.csv, JSON and plot here",
    )
    g.add_argument(
        "--time",
        type=_number,
        default=None,
        help="mission time, s, when the file has no time column",
    )
    g.add_argument(
        "--csv",
        nargs="?",
        const=True,
        default=None,
        metavar="GRADES.csv",
        help="for a folder: write the gradebook here, one row per submission (names and ids "
        "from a Gradescope export's submission_metadata.yml); for a file: grade it as a "
        "trajectory CSV whatever its name",
    )
    g.add_argument("--json", action="store_true", help="print one JSON object")
    g.add_argument(
        "--no-closed-loop",
        dest="closed_loop",
        action="store_false",
        help="for one script: leave out the closed-loop check (two more runs with its "
        "odometry made to lie; see README: open loop)",
    )
    g.add_argument(
        "--closed-loop",
        dest="closed_loop_folder",
        action="store_true",
        help="for a folder: run the closed-loop check on every script too",
    )
    g.add_argument(
        "--workers", type=int, default=None,
        help="for a folder: scripts graded at once (default: one per core)",
    )
    _add_box_arguments(g)
    _add_robust_arguments(g)
    g.set_defaults(func=_cmd_grade)

    _add_autograder_parser(sub)

    w = sub.add_parser(
        "sweep", help="fly the square for a (Kp, Kd) grid and map time, error and score; "
        "--script: a student's own closed_loop.py over the grid",
        epilog="--script runs the script unmodified at each grid point with _kp:=Kp _kd:=Kd "
        "(as rosrun passes private parameters): it must read them with "
        "rospy.get_param('~kp', ...) and rospy.get_param('~kd', ...). That is checked in its "
        "source first (at once, naming the line), then by running it: a corner of the grid "
        "and its two neighbours run first, and the sweep stops unless its commands change "
        "with each gain.",
    )
    w.add_argument(
        "--kp",
        type=_number,
        nargs=3,
        metavar=("START", "STOP", "N"),
        default=None,
        help="Kp grid (default 0.5 20 40; with --script 1 9 5)",
    )
    w.add_argument(
        "--kd",
        type=_number,
        nargs=3,
        metavar=("START", "STOP", "N"),
        default=None,
        help="Kd grid (default -2 8 40; with --script 0 2 5)",
    )
    w.add_argument("--script", default=None, metavar="closed_loop.py",
                   help="run this script over the grid instead of the kit's mission (it reads "
                   "~kp and ~kd); every run in its own box, --workers at a time")
    _add_mission_options(w, unset=True)
    w.add_argument(
        "-o",
        "--output",
        action="append",
        metavar="FILE",
        help="write the maps: .png/.pdf/.svg figure, .csv/.json/.npz data (repeatable)",
    )
    w.add_argument(
        "--workers", type=int, default=None, help="threads (default: one per core)"
    )
    w.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    w.add_argument("--json", action="store_true", help="print one JSON object")
    w.set_defaults(func=_cmd_sweep)

    _add_report_parser(sub)
    parser.commands.update(sub.choices)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (without the program name); ``sys.argv[1:]`` by default.

    Returns
    -------
    int
        Exit status: 0 on success, 2 for bad input, 130 when interrupted.

    Raises
    ------
    SystemExit
        With status 2 for an argument that argparse refuses (after its one line on
        stderr), and 0 after ``--help`` or ``--version``, as argparse does.
    """
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    # ``grade closed_loop.py [options] -- ARG ...``: what follows -- is the script's own
    # command line, as rosrun passes it (private parameters _kp:=4, remappings).
    script_args: list[str] = []
    if "--" in argv:
        cut = argv.index("--")
        argv, script_args = argv[:cut], argv[cut + 1 :]
    args = parser.parse_args(argv)
    if script_args and args.command != "grade":
        parser.error(f"arguments after -- go to a graded script: `turtlesim2d grade "
                     f"closed_loop.py -- {' '.join(script_args)}`")
    args.script_args = script_args
    func: Callable[[argparse.Namespace], int] = args.func
    try:
        return func(args)
    except InputError as exc:
        print(f"turtlesim2d {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"turtlesim2d {args.command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. `turtlesim2d mission --json | head`
        sys.stderr.close()
        return 0
    except OSError as exc:  # a file that cannot be read or written, found late
        where = f"{exc.filename}: " if exc.filename else ""
        print(
            f"turtlesim2d {args.command}: error: {where}{_one_line(exc.strerror or exc)} "
            "(check the path, and that its folder exists and you may write there)",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
