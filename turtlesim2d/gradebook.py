"""A gradebook for a folder of graded scripts: one CSV row per submission.

``turtlesim2d grade FOLDER --csv grades.csv`` writes it. When the folder is a Gradescope
"Export Submissions" download (``submission_metadata.yml`` beside one folder per
submission), the rows carry the students' names, emails and ids from that file.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

from turtlesim2d.errors import InputError

__all__ = ["COLUMNS", "gradebook_rows", "read_gradescope_metadata", "write_gradebook"]

#: The gradebook's columns, in order.
COLUMNS = (
    "submission", "script", "name", "email", "sid", "submission_id", "vertices", "score",
    "max_score", "status", "mission_time", "exited", "stopped", "robust", "closed_loop",
    "problem",
)  # fmt: skip


def read_gradescope_metadata(folder: str | Path) -> dict[str, dict[str, str]]:
    """Read a Gradescope export's ``submission_metadata.yml``, if the folder has one.

    Parameters
    ----------
    folder : str or pathlib.Path
        The unzipped export: ``submission_metadata.yml`` and one folder per submission
        (``submission_123456/``).

    Returns
    -------
    dict
        Folder name -> ``name``, ``email``, ``sid`` (group members joined by ``"; "``) and
        ``submission_id``; empty when there is no such file.

    Raises
    ------
    InputError
        If the file is there but is not the export's YAML.
    """
    path = Path(folder) / "submission_metadata.yml"
    if not path.is_file():
        return {}
    try:
        import yaml
    except ImportError:
        raise InputError(
            f"{path}: reading a Gradescope export needs PyYAML (pip install pyyaml)"
        ) from None
    try:
        data = yaml.safe_load(path.read_text(errors="replace"))
    except yaml.YAMLError as exc:
        raise InputError(f"{path}: not valid YAML ({exc}); is it Gradescope's export?") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: expected a mapping of submission folders to their metadata")
    out: dict[str, dict[str, str]] = {}
    for key, meta in data.items():
        submitters = (meta or {}).get(":submitters") or [] if isinstance(meta, dict) else []
        people = [p for p in submitters if isinstance(p, dict)]
        folder_name = str(key)
        out[folder_name] = {
            "name": "; ".join(str(p.get(":name", "")) for p in people),
            "email": "; ".join(str(p.get(":email", "")) for p in people),
            "sid": "; ".join(str(p.get(":sid", "") or "") for p in people),
            "submission_id": folder_name.removeprefix("submission_"),
        }
    return out


def gradebook_rows(
    results: list[Any],
    root: str | Path,
    *,
    checks: dict[Path, Any] | None = None,
    robust: dict[Path, Any] | None = None,
) -> list[dict[str, Any]]:
    """Return one gradebook row per graded script.

    Parameters
    ----------
    results : list of turtlesim2d.runtime.ScriptResult
        From :func:`turtlesim2d.runtime.grade_folder`.
    root : str or pathlib.Path
        The graded folder (where ``submission_metadata.yml`` may be).
    checks : dict, optional
        Script path -> :class:`~turtlesim2d.closedloop.ClosedLoopCheck`.
    robust : dict, optional
        Script path -> :class:`~turtlesim2d.robust.Robustness`.

    Returns
    -------
    list of dict
        Rows with the keys of :data:`COLUMNS`.
    """
    root = Path(root).resolve()
    meta = read_gradescope_metadata(root)
    rows = []
    for r in results:
        rel = r.script.resolve().relative_to(root)
        submission = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        who = meta.get(submission, {})
        check = (checks or {}).get(r.script)
        rob = (robust or {}).get(r.script)
        rows.append({
            "submission": submission,
            "script": str(rel),
            "name": who.get("name", ""),
            "email": who.get("email", ""),
            "sid": who.get("sid", ""),
            "submission_id": who.get("submission_id", ""),
            "vertices": r.grade.vertices_reached,
            "score": r.grade.score,
            "max_score": r.grade.max_score,
            "status": r.status,
            "mission_time": round(r.mission_time, 3),
            "exited": "yes" if r.exited else "no",
            "stopped": "yes" if r.stopped else "no",
            "robust": "" if rob is None else ("robust" if rob.robust else "fragile"),
            "closed_loop": "not checked" if check is None else check.verdict,
            "problem": r.problem or "",
        })
    return rows


def write_gradebook(path: str | Path, rows: list[dict[str, Any]]) -> Path:
    """Write the rows as CSV (the columns of :data:`COLUMNS`).

    Parameters
    ----------
    path : str or pathlib.Path
        The file to write.
    rows : list of dict
        From :func:`gradebook_rows`.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    out = Path(path)
    with out.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(rows)
    return out
