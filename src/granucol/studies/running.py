"""Running a study: every sample evaluated once, resumed from the store, inline, on forked
processes or on Dask."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from granucol.cases import Case, validate_case
from granucol.errors import ConvergenceError, InputError
from granucol.studies import executors, processes
from granucol.studies.methods import check_method, method_function
from granucol.studies.results import StudyResult
from granucol.studies.samples import Sample
from granucol.studies.store import check_store, read_record, write_record

EXECUTORS = ("auto", "inline", "dask", "processes")
#: the ``scheduler`` words that are not a Dask address
SCHEDULER_WORDS = ("inline", "processes", "distributed")


def evaluate_sample(method: str, base: Mapping[str, Any], overrides: Mapping[str, Any],
                    seed: int) -> dict[str, Any]:
    """Pure function of its inputs: the outputs of ``method`` on the overridden case.

    ``seed`` is recorded with the sample (and is part of its resume key); the
    analyses themselves are deterministic. An input that the analysis rejects
    (e.g. a sampled nu >= 0.5) or a calculation that does not converge is
    recorded as a failed sample with its message instead of stopping the study.
    """
    function = method_function(method)  # an unknown method is the caller's error, raised
    try:
        case = validate_case(base).with_overrides(dict(overrides))
        outputs = function(case)
        return {"ok": True, "outputs": {k: float(v) for k, v in outputs.items()}}
    except InputError as exc:
        return {"ok": False, "error": str(exc)}
    except ConvergenceError as exc:  # one sample that does not converge must not end a study
        return {"ok": False, "error": f"no convergence: {exc}"}


def _stored(store: Path, keys: list[str], method: str, samples: Sequence[Sample],
            on_warning: Callable[[str], None] | None) -> list[dict[str, Any] | None]:
    results: list[dict[str, Any] | None] = [None] * len(samples)
    for i, key in enumerate(keys):
        path = store / f"{key}.json"
        if not (path.exists() or path.is_symlink()):
            continue
        results[i], problem = read_record(path, method, samples[i])
        if problem is not None and on_warning is not None:
            on_warning(f"stored sample {samples[i].index} ({path}) is damaged "
                       f"({problem}): recomputed")
    return results


def _route(executor: str, scheduler: str | None) -> str:
    """Where the samples go, decided once before any sample is looked at: ``"inline"``,
    ``"processes"`` (here and forked processes), ``"dask"`` (every sample on Dask: the
    scheduler at an address, or a new LocalCluster) or ``"shared"`` (here and the workers of
    a new LocalCluster). An :class:`InputError` for an executor granucol does not know, a
    word that is no executor, or a combination that contradicts itself (``processes`` and
    ``distributed`` take no address and no other executor; ``processes`` only where it can
    run)."""
    if executor not in EXECUTORS:
        raise InputError(f"must be one of {', '.join(EXECUTORS)}, got {executor!r}",
                         field="executor")
    if scheduler is not None and scheduler not in SCHEDULER_WORDS and ":" not in scheduler:
        # a mistyped word would otherwise be taken for the address of a scheduler
        raise InputError(f"must be {', '.join(SCHEDULER_WORDS)} or the address of a Dask "
                         f"scheduler (e.g. tcp://host:8786), got {scheduler!r}",
                         field="scheduler")
    if scheduler not in (None, *SCHEDULER_WORDS) and executor not in ("auto", "dask"):
        raise InputError(f"a scheduler address runs every sample on that Dask cluster and "
                         f"takes no executor {executor!r}", field="executor")
    if scheduler == "distributed" and executor != "auto":
        raise InputError(f"'distributed' chooses the executor itself and takes no other "
                         f"(executor {executor!r})", field="executor")
    if "processes" in (executor, scheduler):
        field = "executor" if executor == "processes" else "scheduler"
        if scheduler not in (None, "processes") or executor not in ("auto", "processes"):
            raise InputError(f"'processes' computes here and takes no other executor or "
                             f"scheduler (executor {executor!r}, scheduler {scheduler!r})",
                             field=field)
        processes.check_available(field)
    if "inline" in (executor, scheduler):
        return "inline"
    if "processes" in (executor, scheduler) or (
            scheduler is None and executor == "auto" and processes.available()):
        return "processes"
    if executor == "dask" or scheduler not in (None, "distributed"):
        return "dask"
    return "shared"


def run_study(
    kind: str,
    method: str,
    case: Case,
    samples: Sequence[Sample],
    *,
    store: str | Path | None = None,
    scheduler: str | None = None,
    workers: int | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    seed: int = 0,
    extra: Mapping[str, Any] | None = None,
    fresh: bool = False,
    on_warning: Callable[[str], None] | None = None,
    executor: str = "auto",
    on_note: Callable[[str], None] | None = None,
) -> StudyResult:
    """Evaluate every sample, resuming from ``store`` and computing only what is missing.

    ``scheduler``: None (``executor="auto"``) -> the first sample here, timed; then, when
    the work left pays for more processes (:func:`granucol.studies.executors.decide`), this
    process and ``workers - 1`` others from one queue (default: the machine's cores): on
    Linux processes forked from this one, without Dask (:mod:`granucol.studies.processes`),
    elsewhere the workers of an in-process Dask LocalCluster; ``"distributed"`` -> the same
    with the LocalCluster on Linux too; ``"processes"`` -> the forked processes, and an
    error where they cannot run; ``"inline"`` -> sequentially in this process; otherwise
    the address of an existing Dask scheduler, which computes every sample. ``executor``
    (with no address): ``"auto"`` as above, ``"inline"``, ``"processes"`` or ``"dask"`` (a
    LocalCluster of ``workers`` processes computes every sample, this process only
    coordinates) force one; the result's
    ``executor`` says where the samples ran and ``executor_reason`` why; ``on_note`` is
    told the same in one line (for stderr). ``fresh``: ignore the stored samples and
    recompute (and overwrite) every one. A stored record that cannot be read back as this
    sample's result (truncated, garbage, another sample's) is recomputed; ``on_warning``
    is told why.
    """
    check_method(method)  # an unknown method, or one that cannot run here: before any sample
    route = _route(executor, scheduler)
    base = case.model_dump()
    store_dir = check_store(store)
    keys = [s.key(method, base) for s in samples]
    results = ([None] * len(samples) if store_dir is None or fresh
               else _stored(store_dir, keys, method, samples, on_warning))
    todo = [i for i, r in enumerate(results) if r is None]
    done = len(samples) - len(todo)
    if on_progress:
        on_progress(done, len(samples))
    def record(i: int, result: dict[str, Any]) -> None:
        nonlocal done
        if store_dir is not None:
            write_record(store_dir / f"{keys[i]}.json", method, samples[i], result)
        results[i] = result
        done += 1
        if on_progress:
            on_progress(done, len(samples))

    def evaluate(i: int) -> dict[str, Any]:
        return evaluate_sample(method, base, samples[i].overrides, samples[i].seed)

    def submit(client: Any) -> Callable[[int], Any]:
        base_future = client.scatter(base, broadcast=True)
        return lambda i: client.submit(
            evaluate_sample, method, base_future, samples[i].overrides, samples[i].seed,
            key=f"granucol-{method}-{i}-{samples[i].seed}", pure=True)

    if not todo:
        ran = executors.Ran("inline", "every sample was stored: nothing to compute")
    elif route == "inline":
        ran = executors.run_inline(todo, evaluate, record, "inline requested")
    elif route == "processes":
        long_samples = getattr(method_function(method), "long_samples", False)
        ran = processes.run_processes(todo, evaluate, record, workers, long_samples)
    elif route == "dask":
        ran = executors.run_dask(todo, submit, record, scheduler, workers)
    else:
        ran = executors.run_auto(todo, evaluate, submit, record, workers, on_warning=on_warning)
    if on_note is not None:
        on_note(f"executor {ran.executor}: {ran.reason}")
    return StudyResult(kind, method, list(samples), [r or {} for r in results], base, seed,
                       dict(extra or {}), executor=ran.executor, executor_reason=ran.reason)
