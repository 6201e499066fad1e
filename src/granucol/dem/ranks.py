"""The DEM on N MPI ranks: the same fill and tests, LAMMPS's domain cut into N slabs.

``--ranks N`` (or the case's ``dem.ranks``) runs a fill, a Janssen test or a push as
``mpiexec -n N python -m granucol.dem.ranks DIR``, with the ``mpiexec`` of the ``mpich``
wheel whose ``libmpi.so.12`` the ``lammps`` wheel links (``GRANUCOL_MPIEXEC`` names
another). Every rank imports granucol and calls the same :mod:`granucol.dem` function
with the same arguments (``DIR/request.pkl``), so all ranks send LAMMPS the same commands
in the same order; LAMMPS splits the atoms between them (``processors 1 1 N``, slabs along
the axis balanced by atom count) and everything granucol reads is reduced or gathered over
all ranks (:class:`granucol.dem.engine.Session`). Rank 0 prints each block's sample as a
line on its output (the progress of the calling process) and stores the result in
``DIR/result.pkl``, which the calling process returns. No ``mpi4py``: LAMMPS's own
reductions and gathers are all the communication granucol needs.

The packing of a seed does not depend on the rank count up to the floating-point order of
the force sums (the grains start from the same lattice and velocities, ``velocity ...
loop all``); a settling packing is chaotic, so two rank counts end in packings with the same
grains poured and the same statistics, not the same positions. The same rank count gives
the same packing every time.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import traceback
from pathlib import Path
from typing import Any

from granucol.errors import InputError

#: the line prefix of a block's sample on rank 0's output
PREFIX = "granucol-sample "
#: most ranks accepted (a cluster job is ``dem export``'s)
MAX_RANKS = 4096


def check_ranks(ranks: int, field: str = "ranks") -> int:
    if not 1 <= ranks <= MAX_RANKS:
        raise InputError(f"must lie in [1, {MAX_RANKS}], got {ranks}", field=field)
    return ranks


def mpiexec() -> str:
    """The ``mpiexec`` of the ``mpich`` wheel (next to this Python, or in its files), or
    ``GRANUCOL_MPIEXEC``, or one on ``PATH``; exit 2 when there is none."""
    named = os.environ.get("GRANUCOL_MPIEXEC")
    if named:
        if shutil.which(named) is None:
            raise InputError(f"GRANUCOL_MPIEXEC names {named!r}, not a program", field="ranks")
        return named
    beside = Path(sys.executable).parent / "mpiexec"
    if beside.exists():
        return str(beside)
    try:
        import importlib.metadata

        for file in importlib.metadata.distribution("mpich").files or ():
            if file.name == "mpiexec":
                return str(Path(str(file.locate())).resolve())
    except importlib.metadata.PackageNotFoundError:
        pass
    found = shutil.which("mpiexec")
    if found:
        return found
    raise InputError(
        "several ranks need mpiexec: pip install 'granucol[dem]' (the mpich wheel ships it)",
        field="ranks",
    )


def call(ranks: int, target: str, *args: Any, on_block=None, **kwargs: Any) -> tuple[Any, dict]:
    """``granucol.dem.<target>(*args, **kwargs)`` (or ``module:function``) on ``ranks`` MPI
    ranks: its result and what the ranks collected beside it (``snapshots``).
    ``on_block(sample)`` is called here for every block rank 0 reports."""
    with tempfile.TemporaryDirectory(prefix="granucol-ranks-") as tmp:
        folder = Path(tmp)
        (folder / "request.pkl").write_bytes(
            pickle.dumps({"target": target, "args": args, "kwargs": kwargs})
        )
        command = [
            mpiexec(),
            "-n",
            str(ranks),
            sys.executable,
            "-m",
            "granucol.dem.ranks",
            str(folder),
        ]
        with open(folder / "stderr.txt", "w+") as err:
            returncode = _follow(command, err, on_block)
            err.seek(0)
            errors = err.read()
        result = folder / "result.pkl"
        if not result.exists():
            tail = "\n".join(errors.strip().splitlines()[-5:])
            raise RuntimeError(
                f"mpiexec -n {ranks} (granucol.dem.{target}) exited "
                f"{returncode} without a result: {tail}"
            )
        outcome = pickle.loads(result.read_bytes())
    if "error" in outcome:
        kind, message, field = outcome["error"]
        if kind == "input":
            raise InputError(message, field=field)
        raise RuntimeError(f"granucol.dem.{target} on {ranks} ranks failed: {message}")
    return outcome["result"], outcome.get("extra", {})


def _follow(command: list[str], err, on_block) -> int:
    """Run ``command``; rank 0's sample lines go to ``on_block``, other output is dropped."""
    from granucol.dem.column import Sample

    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=err, text=True, start_new_session=True
    )
    try:
        assert process.stdout is not None
        for line in process.stdout:
            if line.startswith(PREFIX) and on_block is not None:
                on_block(Sample(**json.loads(line[len(PREFIX) :])))
        return process.wait()
    except BaseException:
        process.kill()
        process.wait()
        raise


class OnRanks:
    """:func:`granucol.dem.fill_case`, ``janssen_case`` and ``mobilize_case`` with the same
    arguments, run on ``ranks`` MPI ranks (the fill and the test as two runs of ``mpiexec``,
    so that ``on_packing`` stores the packing here between them)."""

    def __init__(self, ranks: int):
        self.ranks = check_ranks(ranks)
        mpiexec()  # exit 2 now, before any work, when there is none

    def fill_case(self, case, mode: str = "janssen", threads: int = 1, on_block=None):
        from granucol.dem.limits import check_run

        check_run(case, mode)  # before mpiexec starts: the same line as on one rank
        result, _ = call(self.ranks, "fill_case", case, mode, threads=threads, on_block=on_block)
        return result

    def _packing(self, case, mode, threads, on_block, packing, on_packing):
        if packing is None:
            _, packing = self.fill_case(case, mode, threads=threads, on_block=on_block)
            if on_packing is not None:
                on_packing(packing)
        return packing

    def janssen_case(
        self,
        case,
        stages: int = 8,
        threads: int = 1,
        on_block=None,
        snapshot=None,
        packing=None,
        on_packing=None,
    ):
        packing = self._packing(case, "janssen", threads, on_block, packing, on_packing)
        result, extra = call(
            self.ranks,
            "janssen_case",
            case,
            stages=stages,
            threads=threads,
            on_block=on_block,
            packing=packing,
            snapshot=snapshot is not None,
        )
        for item in extra.get("snapshots", ()):
            snapshot(*item)
        return result

    def mobilize_case(
        self,
        case,
        threads: int = 1,
        speed=None,
        inertial: float | None = None,
        on_block=None,
        packing=None,
        on_packing=None,
    ):
        packing = self._packing(case, "mobilize", threads, on_block, packing, on_packing)
        result, _ = call(
            self.ranks,
            "mobilize_case",
            case,
            threads=threads,
            speed=speed,
            inertial=inertial,
            on_block=on_block,
            packing=packing,
        )
        return result


def engine(ranks: int):
    """What runs the DEM functions: :mod:`granucol.dem` itself on one rank, else
    :class:`OnRanks`."""
    if check_ranks(ranks) == 1:
        import granucol.dem

        return granucol.dem
    return OnRanks(ranks)


# ----------------------------------------------------------------------- on every rank
def _rank() -> int:
    for name in ("PMI_RANK", "PMIX_RANK", "OMPI_COMM_WORLD_RANK", "SLURM_PROCID"):
        if name in os.environ:
            return int(os.environ[name])
    return 0


def _report(sample) -> None:
    print(PREFIX + json.dumps(dataclasses.asdict(sample)), flush=True)


def _function(target: str):
    """``name`` of granucol.dem, or ``module:name``."""
    import importlib

    module, _, name = target.rpartition(":")
    return getattr(importlib.import_module(module or "granucol.dem"), name)


def worker(folder: Path) -> int:
    """One rank: the requested function, its result stored by rank 0."""
    request = pickle.loads((folder / "request.pkl").read_bytes())
    rank = _rank()
    kwargs = dict(request["kwargs"])
    snapshots: list = []
    if kwargs.pop("snapshot", False):
        kwargs["snapshot"] = lambda i, x, d: snapshots.append((i, x, d))
    try:
        function = _function(request["target"])
        result = function(*request["args"], on_block=_report if rank == 0 else None, **kwargs)
        outcome: dict = {"result": result, "extra": {"snapshots": snapshots}}
    except InputError as exc:
        outcome = {"error": ("input", exc.message, exc.field)}
    except Exception as exc:  # noqa: BLE001 - handed to the calling process
        outcome = {"error": ("runtime", f"{exc}\n{traceback.format_exc()}", None)}
    if rank == 0:
        partial = folder / "result.pkl.part"
        partial.write_bytes(pickle.dumps(outcome))
        partial.replace(folder / "result.pkl")
    return 1 if "error" in outcome else 0


if __name__ == "__main__":
    sys.stdout.flush()
    os._exit(worker(Path(sys.argv[1])))
