"""What a student's ``closed_loop.py`` says, read with :mod:`ast` (the file is never run here).

Two questions the report and ``turtlesim2d sweep --script`` ask of the student's file:

* **Does it read its heading gains as ROS private parameters?** :func:`gain_parameters`
  looks for ``rospy.get_param("~kp", ...)`` and ``rospy.get_param("~kd", ...)`` (any
  spelling of the names that lower-cases to ``kp`` / ``kd``, ``k_p`` included, and
  ``from rospy import get_param``), with their lines and defaults. Such a script can be run at
  other gains unmodified, as ``rosrun`` would: ``_kp:=4 _kd:=1``.
* **Which parts of it explain the code?** :func:`code_excerpts` finds the controller (a class
  with an ``update`` method, as the seed's ``Controller``), the odometry callback (what
  ``rospy.Subscriber`` is handed) and the main loop (``run`` or ``main`` and the loops it
  calls), each with its line numbers, and falls back to the whole file when it finds none.

Reading the source answers the first question at once and names the line; it cannot see a
name built at run time (``rospy.get_param(prefix + "kp")``) nor prove that the value reaches
the controller. :func:`turtlesim2d.sweep.sweep_script` therefore also runs the script at two
values of each gain and refuses it when its commands do not change.

Examples
--------
>>> params = gain_parameters(source='Kp = rospy.get_param("~kp", 2.0)')
>>> params.kp.line, params.kp.default, params.kd is None
(1, '2.0', True)
>>> params.args(4, 1)
['_kp:=4.0']
"""

from __future__ import annotations

import ast
import io
import tokenize
from dataclasses import dataclass
from pathlib import Path

from turtlesim2d.errors import InputError

__all__ = ["Excerpt", "Excerpts", "GainParameter", "GainParameters", "code_excerpts",
           "gain_parameters"]

#: rospy's functions that read a parameter by name.
_GETTERS = ("get_param", "get_param_cached")


@dataclass(frozen=True)
class GainParameter:
    """One ``rospy.get_param`` call that reads a heading gain.

    Attributes
    ----------
    gain : str
        ``"kp"`` or ``"kd"``.
    name : str
        The parameter as the script spells it, e.g. ``"~kp"`` or ``"~Kd"``.
    line : int
        Its line in the file (1-based).
    default : str or None
        The default's source text (``"2.0"``), or None when the call has none.
    """

    gain: str
    name: str
    line: int
    default: str | None

    @property
    def default_value(self) -> float | None:
        """The default as a number, when it is a plain number in the source (else None)."""
        try:
            return float(ast.literal_eval(self.default)) if self.default else None
        except (ValueError, TypeError, SyntaxError):
            return None

    def arg(self, value: float) -> str:
        """Return the ``rosrun`` argument that sets it, e.g. ``_kp:=4.0``.

        Parameters
        ----------
        value : float
            The gain (written as a float, so that the script reads a float).

        Returns
        -------
        str
            ``_NAME:=VALUE``.
        """
        return f"_{self.name[1:]}:={float(value)!r}"


@dataclass(frozen=True)
class GainParameters:
    """The heading gains a script reads as private parameters (None where it reads none).

    Attributes
    ----------
    script : str
        The file's name, for messages.
    kp, kd : GainParameter or None
        The first ``get_param`` call of each gain.
    error : str or None
        Why the file could not be read (not Python 3, not found), else None.
    """

    script: str
    kp: GainParameter | None
    kd: GainParameter | None
    error: str | None = None

    @property
    def reads_both(self) -> bool:
        """True when it reads both ``~kp`` and ``~kd``."""
        return self.kp is not None and self.kd is not None

    @property
    def defaults(self) -> tuple[float, float] | None:
        """Its own default (Kp, Kd), when both are plain numbers in the source."""
        if not self.reads_both:
            return None
        kp, kd = self.kp.default_value, self.kd.default_value  # type: ignore[union-attr]
        return None if kp is None or kd is None else (kp, kd)

    def args(self, kp: float, kd: float) -> list[str]:
        """Return the ``rosrun`` arguments that run it at (Kp, Kd), for the gains it reads.

        Parameters
        ----------
        kp, kd : float
            The gains.

        Returns
        -------
        list of str
            E.g. ``["_kp:=4.0", "_kd:=1.0"]``.
        """
        return [p.arg(v) for p, v in ((self.kp, kp), (self.kd, kd)) if p is not None]

    def describe(self) -> str:
        """Return where it reads them, e.g. ``"~kp (line 62) and ~kd (line 63)"``."""
        found = [f"{p.name} (line {p.line})" for p in (self.kp, self.kd) if p is not None]
        return " and ".join(found) if found else "neither ~kp nor ~kd"

    def problem(self) -> str | None:
        """Return one line on why it cannot be run at other gains, or None when it can."""
        if self.error:
            return f"{self.script}: {self.error}"
        if self.reads_both:
            return None
        missing = [g for g, p in (("kp", self.kp), ("kd", self.kd)) if p is None]
        found = "" if self.kp is None and self.kd is None else f" (it reads {self.describe()})"
        fix = "; ".join(f"{g.capitalize()} = rospy.get_param(\"~{g}\", {d})"
                        for g, d in (("kp", "2.0"), ("kd", "0.5")) if g in missing)
        return (f"{self.script} does not read {' or '.join('~' + g for g in missing)} with "
                f"rospy.get_param{found}, so it cannot be run at other gains: read them as "
                f"private parameters after init_node ({fix})")


def _read(path: str | Path | None, source: str | None) -> tuple[str, str]:
    """Return (name, text) of a script given by path or as text."""
    if source is not None:
        return "the script", source
    if path is None:
        raise InputError("give a script's path or its source text")
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file; give the path of the student's closed_loop.py")
    return p.name, p.read_bytes().decode("utf-8", errors="replace")


def _parse(text: str) -> tuple[ast.Module | None, str | None]:
    """Parse Python 3 source; on failure return the reason, with the line."""
    try:
        return ast.parse(text), None
    except SyntaxError as exc:
        hint = " (a Python 2 script?)" if "print" in (exc.text or "") else ""
        return None, f"does not parse as Python 3: line {exc.lineno}: {exc.msg}{hint}"
    except ValueError as exc:  # e.g. a NUL byte
        return None, f"does not parse as Python 3: {exc}"


def _is_getter(func: ast.expr) -> bool:
    if isinstance(func, ast.Attribute):
        return func.attr in _GETTERS
    return isinstance(func, ast.Name) and func.id in _GETTERS


def _gain_of(name: str) -> str | None:
    """``"~kp"`` -> ``"kp"``, ``"~K_d"`` -> ``"kd"``; None for another name."""
    if not name.startswith("~"):
        return None
    key = name[1:].lower().replace("_", "")
    return key if key in ("kp", "kd") else None


def gain_parameters(path: str | Path | None = None, *, source: str | None = None
                    ) -> GainParameters:
    """Find the ``rospy.get_param("~kp")`` and ``("~kd")`` calls of a script.

    Parameters
    ----------
    path : str or Path, optional
        The script.
    source : str, optional
        Its text instead of a path.

    Returns
    -------
    GainParameters
        The first call of each gain, with its line and default; ``error`` says why a file
        that does not parse could not be read.

    Raises
    ------
    InputError
        If the file does not exist.
    """
    name, text = _read(path, source)
    tree, error = _parse(text)
    if tree is None:
        return GainParameters(name, None, None, error)
    found: dict[str, GainParameter] = {}
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and _is_getter(n.func)]
    for call in sorted(calls, key=lambda n: (n.lineno, n.col_offset)):
        args = list(call.args)
        kw = {k.arg: k.value for k in call.keywords if k.arg}
        first = args[0] if args else kw.get("param_name")
        if not (isinstance(first, ast.Constant) and isinstance(first.value, str)):
            continue
        gain = _gain_of(first.value)
        if gain is None or gain in found:
            continue
        default = args[1] if len(args) > 1 else kw.get("default")
        found[gain] = GainParameter(gain, first.value, call.lineno,
                                    None if default is None else ast.unparse(default))
    return GainParameters(name, found.get("kp"), found.get("kd"))


# ---------------------------------------------------------------------------------------------
# Code excerpts
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Excerpt:
    """Lines of the student's file, with their numbers.

    Attributes
    ----------
    kind : str
        ``"controller"``, ``"callback"``, ``"loop"`` or ``"file"`` (the whole file).
    name : str
        What it is, e.g. ``"class Controller"`` or ``"Turtlebot.odom_callback"``.
    start, end : int
        First and last line (1-based, inclusive).
    lines : tuple of str
        The lines, tabs expanded.
    """

    kind: str
    name: str
    start: int
    end: int
    lines: tuple[str, ...]

    def numbered(self) -> str:
        """Return the lines, each after its line number (``" 13  class Controller:"``)."""
        width = len(str(self.end))
        return "\n".join(f"{n:>{width}}  {line}".rstrip()
                         for n, line in enumerate(self.lines, start=self.start))

    def markdown(self, script: str) -> str:
        """Return a heading line and the numbered lines in a ``python`` code block.

        Parameters
        ----------
        script : str
            The file's name, for the heading.

        Returns
        -------
        str
            Markdown.
        """
        where = f"lines {self.start}–{self.end}" if self.end > self.start else f"line {self.start}"
        return (f"**`{self.name}`** ({where} of `{script}`)\n\n```python\n"
                f"{self.numbered()}\n```\n")


@dataclass(frozen=True)
class Excerpts:
    """The excerpts of one file, and what was not found.

    Attributes
    ----------
    script : str
        The file's name.
    items : tuple of Excerpt
        In the order controller, callback, loop; or the whole file.
    missing : tuple of str
        Parts not found (``"controller"``, ``"callback"``, ``"loop"``).
    note : str or None
        Why the whole file is shown, when it is.
    total_lines : int
        Lines in the file.
    """

    script: str
    items: tuple[Excerpt, ...]
    missing: tuple[str, ...] = ()
    note: str | None = None
    total_lines: int = 0

    @property
    def whole_file(self) -> bool:
        """True when the excerpt is the whole file (nothing could be singled out)."""
        return len(self.items) == 1 and self.items[0].kind == "file"

    def markdown(self) -> str:
        """Return every excerpt as Markdown, with a line on what was not found.

        Returns
        -------
        str
            Markdown.
        """
        parts = [ex.markdown(self.script) for ex in self.items]
        if self.note:
            parts.insert(0, f"*{self.note}*\n")
        elif self.missing:
            names = ", ".join(_KIND_NAMES[m] for m in self.missing)
            parts.append(f"*Not found in `{self.script}` by the kit: {names}.*\n")
        return "\n".join(parts)


_KIND_NAMES = {
    "controller": "a controller class (a class with an `update` method)",
    "callback": "an odometry callback (the function given to `rospy.Subscriber`)",
    "loop": "a main loop (`run` or `main`, or a function with a `while` loop)",
}


def _definitions(tree: ast.Module) -> list[tuple[str, ast.AST, str | None]]:
    """Every class and function: (qualified name, node, enclosing class name)."""
    out: list[tuple[str, ast.AST, str | None]] = []

    def visit(node: ast.AST, prefix: str, cls: str | None) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                out.append((prefix + child.name, child, cls))
                visit(child, prefix + child.name + ".", child.name)
            elif isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef):
                out.append((prefix + child.name, child, cls))
                visit(child, prefix + child.name + ".", cls)

    visit(tree, "", None)
    return out


def _has_while(node: ast.AST) -> bool:
    return any(isinstance(n, ast.While) for n in ast.walk(node))


def _called_names(node: ast.AST) -> list[str]:
    """Names of functions and methods called in ``node`` (``f()``, ``self.f()``), in order."""
    names = []
    for n in ast.walk(node):
        if isinstance(n, ast.Call):
            f = n.func
            if isinstance(f, ast.Name):
                names.append(f.id)
            elif isinstance(f, ast.Attribute) and isinstance(f.value, ast.Name):
                names.append(f.attr)
    return names


def _subscriber_callbacks(tree: ast.Module) -> list[str]:
    """Names handed to ``rospy.Subscriber(topic, type, callback)``."""
    names = []
    for n in ast.walk(tree):
        if not isinstance(n, ast.Call):
            continue
        f = n.func
        fname = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
        if fname != "Subscriber":
            continue
        cb = n.args[2] if len(n.args) > 2 else {k.arg: k.value for k in n.keywords}.get(
            "callback")
        if isinstance(cb, ast.Attribute):
            names.append(cb.attr)
        elif isinstance(cb, ast.Name):
            names.append(cb.id)
    return names


def _find(tree: ast.Module) -> dict[str, list[tuple[str, ast.AST]]]:
    """Return the controller classes, the callbacks and the loop functions of a module."""
    defs = _definitions(tree)
    by_short: dict[str, list[tuple[str, ast.AST]]] = {}
    for qual, node, _ in defs:
        by_short.setdefault(qual.rsplit(".", 1)[-1], []).append((qual, node))
    controller = [(q, n) for q, n, _ in defs if isinstance(n, ast.ClassDef)
                  and any(isinstance(b, ast.FunctionDef) and b.name == "update" for b in n.body)]
    callbacks = [d for name in _subscriber_callbacks(tree) for d in by_short.get(name, [])]
    if not callbacks:
        callbacks = [(q, n) for q, n, _ in defs if not isinstance(n, ast.ClassDef)
                     and "odom" in q.rsplit(".", 1)[-1].lower()]
    taken = {id(n) for _, n in controller + callbacks}
    loops = [(q, n) for q, n, _ in defs if not isinstance(n, ast.ClassDef)
             and q.rsplit(".", 1)[-1] in ("run", "main") and id(n) not in taken]
    for _, node in list(loops):
        for name in _called_names(node):
            for q, n in by_short.get(name, []):
                if not isinstance(n, ast.ClassDef) and _has_while(n) and id(n) not in taken:
                    loops.append((q, n))
                    taken.add(id(n))
    if not loops:
        loops = [(q, n) for q, n, _ in defs if not isinstance(n, ast.ClassDef)
                 and _has_while(n) and id(n) not in taken]
    if not loops:
        loops = [("while loop", n) for n in tree.body if isinstance(n, ast.While)]
    return {"controller": controller, "callback": _unique(callbacks), "loop": _unique(loops)}


def _unique(items: list[tuple[str, ast.AST]]) -> list[tuple[str, ast.AST]]:
    seen, out = set(), []
    for q, n in items:
        if id(n) not in seen:
            seen.add(id(n))
            out.append((q, n))
    return out


def _comment_lines(text: str) -> set[int]:
    """Lines (1-based) that hold only a comment."""
    lines = set()
    try:
        for tok in tokenize.generate_tokens(io.StringIO(text).readline):
            if tok.type == tokenize.COMMENT and not tok.line[: tok.start[1]].strip():
                lines.add(tok.start[0])
    except (tokenize.TokenError, SyntaxError):
        pass
    return lines


def _span(node: ast.AST, comments: set[int]) -> tuple[int, int]:
    """First and last line of a definition: its decorators and the comments just above."""
    start = min([node.lineno, *(d.lineno for d in getattr(node, "decorator_list", []))])
    while start - 1 in comments:
        start -= 1
    return start, node.end_lineno or node.lineno


def _label(qual: str, node: ast.AST) -> str:
    if isinstance(node, ast.ClassDef):
        return f"class {qual}"
    if isinstance(node, ast.While):
        return "the main while loop"
    return f"{qual}()"


def code_excerpts(path: str | Path | None = None, *, source: str | None = None,
                  name: str | None = None) -> Excerpts:
    """Return the controller, the odometry callback and the main loop of a script.

    Parameters
    ----------
    path : str or Path, optional
        The script.
    source : str, optional
        Its text instead of a path.
    name : str, optional
        The name to show for it (default: the file's name).

    Returns
    -------
    Excerpts
        Each part found, with line numbers, in that order (a definition found twice is shown
        once); the whole file when none is found or the file does not parse.

    Raises
    ------
    InputError
        If the file does not exist.
    """
    file_name, text = _read(path, source)
    file_name = name or file_name
    all_lines = tuple(line.expandtabs(4) for line in text.splitlines())
    whole = Excerpt("file", file_name, 1, max(len(all_lines), 1), all_lines or ("",))
    tree, error = _parse(text)
    if tree is None:
        return Excerpts(file_name, (whole,), note=f"{file_name} {error}: the whole file is "
                        "shown.", total_lines=len(all_lines))
    comments = _comment_lines(text)
    items: list[Excerpt] = []
    missing: list[str] = []
    shown: list[tuple[int, int]] = []
    for kind, found in _find(tree).items():
        if not found:
            missing.append(kind)
        for qual, node in found:
            start, end = _span(node, comments)
            if any(a <= start and end <= b for a, b in shown):  # inside one already shown
                continue
            shown.append((start, end))
            items.append(Excerpt(kind, _label(qual, node), start, end,
                                 all_lines[start - 1 : end]))
    if not items:
        return Excerpts(file_name, (whole,), missing=tuple(missing),
                        note=f"No controller class, odometry callback or main loop was found "
                        f"in {file_name}: the whole file is shown.", total_lines=len(all_lines))
    return Excerpts(file_name, tuple(items), missing=tuple(missing), total_lines=len(all_lines))
