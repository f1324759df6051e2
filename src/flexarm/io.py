"""Atomic output: files and whole output directories appear complete or not at all."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["MANIFEST", "atomic_write_text", "check_output_dir", "output_dir",
           "read_timeseries", "to_jsonable", "write_csv", "write_json", "write_rows"]


def to_jsonable(obj: Any) -> Any:
    """Plain JSON values, the one converter of the package.

    Enums become their *names* (``Status.MAX_NFEV`` -> ``"MAX_NFEV"``, also for
    ``IntEnum``/``StrEnum`` members), mappings become dicts with string keys,
    tuples and numpy arrays become lists, numpy scalars Python scalars, and
    non-finite floats None (JSON has no inf or nan).
    """
    import enum
    import math
    from collections.abc import Mapping

    if isinstance(obj, enum.Enum):
        return obj.name
    if isinstance(obj, Mapping):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, np.generic):
        return to_jsonable(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def atomic_write_text(path: str | Path, text: str | bytes) -> None:
    """Write ``text`` (str as UTF-8, or bytes as is) atomically, the one writer of the package.

    The data go to a temp file in the same folder, are fsynced, and the file
    is renamed over ``path``: a reader sees the old file or the complete new
    one, never a part; on any error (including KeyboardInterrupt) the temp
    file is removed and ``path`` is untouched.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = text.encode("utf-8") if isinstance(text, str) else bytes(text)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        mask = os.umask(0)  # mkstemp creates 0600; published files follow the umask
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def write_json(path: str | Path, obj: Any) -> None:
    """Atomic JSON write (numpy-aware)."""
    atomic_write_text(path, json.dumps(to_jsonable(obj), indent=2) + "\n")


def write_csv(path: str | Path, columns: Sequence[str], data: np.ndarray) -> None:
    """Atomic CSV write of a 2-D array with a header row.

    Parameters
    ----------
    columns : sequence of str, length C
    data : array, shape (N, C)
    """
    data = np.asarray(data, dtype=float)
    lines = [",".join(columns)]
    lines += [",".join(f"{v:.10g}" for v in row) for row in data]
    atomic_write_text(path, "\n".join(lines) + "\n")


def write_rows(path: str | Path, rows: Sequence[dict], columns: Sequence[str] | None = None,
               cell: Any = str) -> None:
    """Atomic CSV write of a list of dicts (one row each) with a header row.

    Parameters
    ----------
    rows : sequence of dict
    columns : sequence of str, optional
        Columns, in order (default: the keys of the first row).
    cell : callable
        Formats one value as text.
    """
    columns = list(rows[0]) if columns is None else list(columns)
    lines = [",".join(columns)] + [",".join(cell(r[c]) for c in columns) for r in rows]
    atomic_write_text(path, "\n".join(lines) + "\n")


def read_timeseries(path: str | Path) -> tuple[list[str], np.ndarray]:
    """Read a CSV written by :func:`write_csv` (or any numeric CSV with a header)."""
    import warnings

    from flexarm.errors import ConfigError

    path = Path(path)
    try:
        with path.open(encoding="utf-8") as fh, warnings.catch_warnings():
            warnings.simplefilter("ignore")
            header = fh.readline().strip().split(",")
            # the text column "phase" (move / hold) of a timeseries.csv is skipped
            cols = [i for i, h in enumerate(header) if h.strip() != "phase"]
            data = np.loadtxt(fh, delimiter=",", ndmin=2,
                              usecols=cols if len(cols) < len(header) else None)
            header = [header[i] for i in cols]
    except (OSError, ValueError, UnicodeDecodeError) as exc:
        reason = getattr(exc, "strerror", None) or exc
        raise ConfigError(str(path), "<file>", f"cannot be read as a numeric CSV: {reason}") \
            from None
    header = [h.strip() for h in header]
    if data.size == 0:
        raise ConfigError(str(path), "<file>", "has no data rows below the header")
    if data.shape[1] != len(header):
        raise ConfigError(str(path), "<file>",
                          f"has {len(header)} header columns but {data.shape[1]} data columns")
    return header, data


def read_input_csv(path: str | Path, source: str, need: list[str]
                   ) -> tuple[list[str], np.ndarray]:
    """A user's input CSV (``--torques``, ``--motion``) with the columns ``need``.

    Errors name ``source`` (the option and the file, e.g. ``"--motion FILE"``): a
    directory, an unreadable file (:func:`read_timeseries`), missing columns.

    Returns
    -------
    header : list of str
    data : array, shape (N, len(header))
    """
    from flexarm.errors import ConfigError

    if Path(path).is_dir():
        raise ConfigError(source, str(path), "is a directory; give the CSV file")
    try:
        header, data = read_timeseries(path)
    except ConfigError as exc:
        raise ConfigError(source, exc.value, exc.allowed) from None
    missing = [c for c in need if c not in header]
    if missing:
        raise ConfigError(source, ",".join(header), "needs columns " + ",".join(need)
                          + " (missing " + ",".join(missing) + ")")
    return header, data


#: Hidden file in an output directory listing the entries flexarm published there.
MANIFEST = ".flexarm-files"


def check_output_dir(path: str | Path, option: str = "--out", staged: bool = True) -> Path:
    """Check, before any computation, that ``path`` can be created or reused.

    Nothing is created: the nearest existing ancestor must be a directory in which
    a folder can be made (probed with a temporary folder that is removed again).

    Every folder still to be created must fit the file system's NAME_MAX, the last one
    (with ``staged``, as :func:`output_dir` stages it) with room for its staging name.

    Raises
    ------
    ConfigError
        ``path`` is an existing file, lies under an existing file, its
        parent does not accept new folders (read-only, ``/proc``, no permission), or a
        name is longer than the file system allows.
    """
    from flexarm.errors import ConfigError

    if not str(path).strip():
        raise ConfigError(option, str(path), "must name a directory (it is empty)")
    path = Path(path)
    if _exists(path) and not path.is_dir():
        raise ConfigError(option, str(path), "is an existing file; give a directory")
    probe = path if _exists(path) else path.parent
    while not _exists(probe) and probe != probe.parent:
        probe = probe.parent
    probe = probe if str(probe) else Path(".")
    if not probe.is_dir():
        raise ConfigError(option, str(path), f"cannot be created: {probe} is a file")
    _check_name_lengths(path, probe, option, STAGE_EXTRA if staged else 0)
    try:
        tmp = tempfile.mkdtemp(prefix=".flexarm-probe-", dir=probe)
        os.rmdir(tmp)
    except OSError as exc:
        raise ConfigError(option, str(path), f"cannot be created in {probe}: "
                          f"{exc.strerror or exc}") from None
    return path


STAGE_EXTRA = len(".") + len(".partial-") + 8
"""Bytes the staging folder of :func:`output_dir` adds to the output directory's name
(``.NAME.partial-XXXXXXXX``)."""


def _exists(path: Path) -> bool:
    """``path.exists()``, False for a name the file system cannot hold (ENAMETOOLONG)."""
    try:
        return path.exists()
    except OSError:
        return False


def _check_name_lengths(path: Path, existing: Path, option: str, stage_extra: int) -> None:
    """Every folder still to be created fits the file system's NAME_MAX (the last one with
    room for its staging name) and the whole path its PATH_MAX."""
    from flexarm.errors import ConfigError

    try:
        name_max = os.pathconf(existing, "PC_NAME_MAX")
        path_max = os.pathconf(existing, "PC_PATH_MAX")
    except (OSError, ValueError):  # pragma: no cover - no pathconf: the POSIX values
        name_max, path_max = 255, 4096
    new = path.parts[len(existing.parts):] if existing != Path(".") else path.parts
    for i, part in enumerate(new):
        size = len(os.fsencode(part))
        last = i == len(new) - 1
        room = name_max - (stage_extra if last else 0)
        if size > room:
            what = "its name" if part == str(path) else f"the name {_short(part)!r}"
            why = (f"; an output directory's name at most {room} (its staging folder "
                   f".NAME.partial-XXXXXXXX adds {stage_extra})" if last and stage_extra
                   else "")
            raise ConfigError(option, _short(str(path)),
                              f"{what} is {size} bytes long: the file system allows "
                              f"{name_max} bytes per name{why}")
    full = len(os.fsencode(os.path.abspath(path))) + stage_extra + 64  # + files inside
    if full > path_max:
        raise ConfigError(option, _short(str(path)), f"the path is too long: the file system "
                          f"allows {path_max} bytes, the output needs about {full}")


def _short(text: str, keep: int = 40) -> str:
    """``text`` cut to ``keep`` characters with its length, for messages about long names."""
    return text if len(text) <= keep else f"{text[:keep]}... ({len(text)} characters)"


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def _follow_umask(root: Path) -> None:
    """Give the staged files 0666 & ~umask and folders 0777 & ~umask (tempfile uses 0600)."""
    mask = _umask()
    for dirpath, _dirs, files in os.walk(root):
        os.chmod(dirpath, 0o777 & ~mask)
        for name in files:
            os.chmod(os.path.join(dirpath, name), 0o666 & ~mask)


@contextlib.contextmanager
def output_dir(path: str | Path) -> Iterator[Path]:
    """Stage an output directory and publish it only if the block succeeds.

    Files are written into a hidden sibling folder; on success its files are
    moved into ``path`` (created if needed); on any error the staging folder is
    removed and ``path`` is left as it was. Entries that an earlier flexarm run
    published into ``path`` (listed in its hidden :data:`MANIFEST`) and that this
    run did not write are removed, so no stale figure survives beside the new
    result; other files (and hidden ones such as ``.checkpoint/``) are kept.
    Published files follow the umask.
    """
    from flexarm.errors import ConfigError

    path = check_output_dir(path)
    parent = path.parent if str(path.parent) else Path(".")
    try:
        parent.mkdir(parents=True, exist_ok=True)
        stage = Path(tempfile.mkdtemp(prefix=f".{path.name}.partial-", dir=parent))
    except OSError as exc:
        raise ConfigError("--out", str(path), f"cannot be created: {exc.strerror or exc}") \
            from None
    try:
        yield stage
        names = sorted(item.name for item in stage.iterdir())
        (stage / MANIFEST).write_text("\n".join(names) + "\n", encoding="utf-8")
        _follow_umask(stage)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    if not path.exists():
        os.replace(stage, path)
        return
    old = path / MANIFEST
    stale = set()
    if old.is_file():
        stale = {n for n in old.read_text("utf-8").splitlines()
                 if n and "/" not in n and not n.startswith(".")} - set(names)
    for item in stage.iterdir():
        target = path / item.name
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target)
        os.replace(item, target)
    for name in stale:
        target = path / name
        if target.is_dir() and not target.is_symlink():
            shutil.rmtree(target, ignore_errors=True)
        else:
            with contextlib.suppress(OSError):
                target.unlink()
    shutil.rmtree(stage, ignore_errors=True)
