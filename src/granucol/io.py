"""Writing results: atomic files, JSON with numpy arrays, CSV and netCDF.

Every writer goes through :func:`atomic_path`, so a crash or bad input never
leaves a partial file behind: data is written to a temporary file in the
target folder and renamed into place.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path next to ``path``; rename it onto ``path`` on success."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        if tmp.exists():
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp, target)
    finally:
        if tmp.exists():
            tmp.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str) -> Path:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return Path(path)


def to_jsonable(value: Any) -> Any:
    """numpy scalars/arrays to lists and floats; non-finite floats to None (valid JSON)."""
    if isinstance(value, Mapping):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, list | tuple):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return to_jsonable(value.item())
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return value


def dumps_json(payload: Mapping[str, Any]) -> str:
    return json.dumps(to_jsonable(payload), allow_nan=False)


def write_json(path: str | Path, payload: Mapping[str, Any]) -> Path:
    return write_text(path, json.dumps(to_jsonable(payload), indent=2, allow_nan=False) + "\n")


def write_csv(path: str | Path, columns: Mapping[str, Sequence[float] | np.ndarray]) -> Path:
    """Columns of equal length; header names carry units, e.g. ``sigma_z_MPa``."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=float) for n in names])
    with atomic_path(path) as tmp:
        np.savetxt(tmp, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    return Path(path)


def write_netcdf(path: str | Path, dataset: Any) -> Path:
    """Write an xarray Dataset with h5netcdf, atomically."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp, engine="h5netcdf")
    return Path(path)


def save_figure(path: str | Path, figure: Any, dpi: int = 120) -> Path:
    with atomic_path(path) as tmp:
        figure.savefig(tmp, dpi=dpi, format=Path(path).suffix.lstrip(".") or "png")
    return Path(path)


# ------------------------------------------------------------------ output-folder lock
LOCK_NAME = ".granucol.lock"
_HELD: dict[Path, int] = {}  # folders this process holds, with their nesting depth


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # another user's live process
        return True
    return True


def _read_lock(lock: Path) -> tuple[int, str] | None:
    """(pid, host) of a lock file; None when it vanished; pid -1 when unreadable."""
    try:
        text = lock.read_text(encoding="utf-8")
    except FileNotFoundError:
        return None
    try:
        info = json.loads(text)
        return int(info["pid"]), str(info.get("host", ""))
    except (ValueError, KeyError, TypeError):
        return -1, ""


@contextlib.contextmanager
def hold_folder(folder: str | Path, field: str = "--out") -> Iterator[Path]:
    """Hold an output folder for one run: a second run into it exits 2 naming the holder.

    The lock is ``FOLDER/.granucol.lock`` with the holder's pid and host, created
    atomically (``O_CREAT | O_EXCL``). A lock whose process is dead (same host)
    is stale and taken over; one of another host is respected. Re-entrant
    within a process. The folder is created if needed (and removed again on
    release when the run left it empty); the lock is removed on release.
    """
    from granucol.errors import InputError

    path = Path(folder).resolve()
    if path in _HELD:
        _HELD[path] += 1
        try:
            yield path
        finally:
            _HELD[path] -= 1
        return
    if path.exists() and not path.is_dir():
        raise InputError(f"{folder} exists and is not a folder", field=field)
    created = not path.exists()
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"cannot create {folder} ({exc.strerror or exc})", field=field) from None
    lock = path / LOCK_NAME
    host = os.uname().nodename if hasattr(os, "uname") else ""
    payload = json.dumps({"pid": os.getpid(), "host": host}) + "\n"
    for _ in range(10):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            holder = _read_lock(lock)
            if holder is None:
                continue  # released meanwhile: try again
            pid, their_host = holder
            if pid == -1 or (their_host and their_host != host) or _pid_alive(pid):
                who = f"pid {pid}" if pid != -1 else "an unknown process"
                if their_host and their_host != host:
                    who += f" on {their_host}"
                raise InputError(
                    f"{folder} is in use by another granucol run ({who}); wait for it to "
                    f"finish, use another --out, or remove {lock} if that run is gone",
                    field=field,
                ) from None
            _take_over_stale(lock, pid)
            continue
        except OSError as exc:
            raise InputError(f"cannot write in {folder} ({exc.strerror or exc})",
                             field=field) from None
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(payload)
        break
    else:  # pragma: no cover - ten lost races in a row
        raise InputError(f"cannot take the lock {lock}", field=field)
    _HELD[path] = 1
    try:
        yield path
    finally:
        del _HELD[path]
        with contextlib.suppress(FileNotFoundError):
            lock.unlink()
        if created:
            with contextlib.suppress(OSError):
                path.rmdir()  # only succeeds when empty


def _take_over_stale(lock: Path, stale_pid: int) -> None:
    """Move a dead process's lock aside (atomically), restoring it if a live one was hit."""
    grave = lock.with_name(f"{lock.name}.stale-{os.getpid()}")
    try:
        os.replace(lock, grave)
    except FileNotFoundError:
        return
    moved = _read_lock(grave)
    if moved is not None and moved[0] != stale_pid:
        # another run took the stale lock over between our read and the move: give it back
        with contextlib.suppress(FileExistsError, FileNotFoundError):
            os.link(grave, lock)
    with contextlib.suppress(FileNotFoundError):
        grave.unlink()
