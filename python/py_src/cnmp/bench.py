"""The benchmarks of ``cnmp bench`` from Python, on any executor.

``lasa`` and ``few_demos`` return the dict that ``cnmp bench lasa --json``
and ``cnmp bench few-demos --json`` print. Each fold is the library's own
fold function (the same code as the command's), run where ``executor``
says:

- ``None``: this process's threads (``jobs`` of them, as ``--jobs``);
- a ``concurrent.futures.Executor`` (threads or processes): one fold per
  submitted call;
- ``"ray"``: Ray tasks on the cluster ``ray.init()`` connects to (one fold
  per task, one CPU each, the data sent once through the object store; a
  task whose worker dies is run again, up to ``max_retries`` times). Ray
  is an optional dependency: ``pip install ./python[ray]``.

Every executor gives the same numbers, bit for bit, at a fixed step count
(``steps`` given and no ``time_budget_per_fold``: a clock budget paces the
learning-rate schedule, so a budgeted fold depends on the machine's load).

>>> import cnmp.bench
>>> out = cnmp.bench.few_demos(folds=[0], steps=50, progress=False)
>>> out["folds"]
1
"""

from __future__ import annotations

import concurrent.futures
import json
import os
import sys
from typing import Any, Callable, Dict, List, Optional, Sequence, Tuple, Union

from ._cnmp import BenchData

__all__ = ["BenchData", "few_demos", "lasa", "load_few_demos", "load_lasa"]


class _Auto:
    """The default of ``time_budget_per_fold``: 10 s, or none with ``steps``."""

    def __repr__(self) -> str:
        return "10 s, or none when steps is given"


_AUTO: Any = _Auto()

Folds = Union[str, Sequence[int]]


def load_lasa(path: Union[str, "os.PathLike[str]"]) -> BenchData:
    """The LASA benchmark's data: every sub-folder of ``path`` holding CSV
    demos is a shape (as ``cnmp bench lasa --data``)."""
    return BenchData.lasa(os.fspath(path))


def load_few_demos(
    path: Union[str, "os.PathLike[str]", None] = None,
    synthetic: bool = True,
    synthetic_seed: int = 0,
) -> BenchData:
    """The few-demos benchmark's data: the first three demos of each shape
    folder of ``path`` and the synthetic 7-joint set (as ``cnmp bench
    few-demos``)."""
    return BenchData.few_demos(
        None if path is None else os.fspath(path), synthetic, synthetic_seed
    )


def lasa(
    data: Union[str, "os.PathLike[str]", BenchData],
    folds: Folds = "all",
    steps: Optional[int] = None,
    time_budget_per_fold: Union[float, None, _Auto] = _AUTO,
    seed: int = 0,
    executor: Union[None, str, concurrent.futures.Executor] = None,
    *,
    jobs: int = 1,
    pass_through: Union[None, str, float] = None,
    progress: bool = True,
    max_retries: int = 3,
    **train_options: Any,
) -> Dict[str, Any]:
    """The leave-one-demo-out via-point benchmark (``cnmp bench lasa``).

    data: a folder of shape folders, or ``load_lasa``'s data.
    folds: ``"all"`` or the held-out demo indices (of every shape).
    steps, seed, train_options: each fold's training settings (those of
        ``cnmp.train``: ``lr``, ``width``, ``batch``, ...).
    time_budget_per_fold: seconds per fold; default 10, or none (the step
        count alone) when ``steps`` is given; ``None``: no clock budget.
    executor: ``None`` (``jobs`` threads here), a
        ``concurrent.futures.Executor``, or ``"ray"``.
    pass_through: how the conditioned mean meets the via-points (default
        0.1; ``"auto"``, ``"off"`` or a kernel length).
    progress: print each fold's line, ``[done/total] ...``, on stderr.
    max_retries: with Ray, how often a fold whose worker died runs again.

    Returns the dict of ``cnmp bench lasa --json``.
    """
    if not isinstance(data, BenchData):
        data = load_lasa(data)
    _expect(data, "lasa")
    options = _options(folds, steps, time_budget_per_fold, seed, pass_through, train_options)
    return _bench(data, options, executor, jobs, progress, max_retries)


def few_demos(
    data: Union[str, "os.PathLike[str]", BenchData, None] = None,
    folds: Folds = "all",
    steps: Optional[int] = None,
    time_budget_per_fold: Union[float, None, _Auto] = _AUTO,
    seed: int = 0,
    executor: Union[None, str, concurrent.futures.Executor] = None,
    *,
    jobs: int = 1,
    synthetic: bool = True,
    synthetic_seed: int = 0,
    margin: Optional[float] = None,
    pass_through: Union[None, str, float] = None,
    progress: bool = True,
    max_retries: int = 3,
    **train_options: Any,
) -> Dict[str, Any]:
    """Three demos per set, one held out with its start moved outside the
    others' range (``cnmp bench few-demos``).

    data: a folder of LASA-style shape folders (the first three demos of
        each), ``load_few_demos``'s data, or ``None`` (the synthetic set
        alone).
    synthetic, synthetic_seed: add the synthetic 7-joint set (when ``data``
        is a path or ``None``).
    margin: how far outside the training starts the held-out start moves
        (default 0.25 of each dimension's range).
    pass_through: default ``"auto"`` (the model's own length).
    The other arguments are those of ``lasa``.

    Returns the dict of ``cnmp bench few-demos --json``.
    """
    if not isinstance(data, BenchData):
        data = load_few_demos(data, synthetic, synthetic_seed)
    _expect(data, "few_demos")
    options = _options(folds, steps, time_budget_per_fold, seed, pass_through, train_options)
    if margin is not None:
        options["margin"] = margin
    return _bench(data, options, executor, jobs, progress, max_retries)


def _expect(data: BenchData, kind: str) -> None:
    if data.kind != kind:
        raise ValueError(f"data: {data.kind} data given to the {kind} benchmark")


def _options(
    folds: Folds,
    steps: Optional[int],
    time_budget_per_fold: Union[float, None, _Auto],
    seed: int,
    pass_through: Union[None, str, float],
    train_options: Dict[str, Any],
) -> Dict[str, Any]:
    if time_budget_per_fold is _AUTO:
        time_budget_per_fold = None if steps is not None else 10.0
    options = dict(train_options)
    options.update(
        folds=folds,
        steps=steps,
        time_budget_per_fold=time_budget_per_fold,
        seed=seed,
        pass_through=pass_through,
    )
    return options


def _printer(progress: bool) -> Optional[Callable[[int, int, str], None]]:
    if not progress:
        return None

    def show(done: int, total: int, line: str) -> None:
        print(f"[{done}/{total}] {line}", file=sys.stderr, flush=True)

    return show


def _bench(
    data: BenchData,
    options: Dict[str, Any],
    executor: Union[None, str, concurrent.futures.Executor],
    jobs: int,
    progress: bool,
    max_retries: int,
) -> Dict[str, Any]:
    # Every setting and fold is checked before any work starts.
    work = data.folds(dict(options, jobs=jobs))
    show = _printer(progress)
    if executor is None:
        results = data.run(dict(options, jobs=jobs), show)
    else:
        if jobs != 1:
            raise ValueError("jobs: only with executor=None (an executor brings its own workers)")
        if isinstance(executor, str):
            if executor != "ray":
                raise ValueError(f'executor: "ray", None or a concurrent.futures.Executor, not {executor!r}')
            results = _on_ray(data, work, options, show, max_retries)
        elif isinstance(executor, concurrent.futures.Executor):
            results = _on_executor(executor, data, work, options, show)
        else:
            raise TypeError(
                f'executor: expected None, "ray" or a concurrent.futures.Executor, got {executor!r}'
            )
    return json.loads(data.report(results, options))


def _fold(data: BenchData, set_index: int, held_out: int, options: Dict[str, Any]) -> str:
    """One fold, by the library's fold function: what every executor runs."""
    return data.run_fold(set_index, held_out, options)


def _on_executor(
    executor: concurrent.futures.Executor,
    data: BenchData,
    work: List[Tuple[int, int]],
    options: Dict[str, Any],
    show: Optional[Callable[[int, int, str], None]],
) -> List[str]:
    futures = {executor.submit(_fold, data, s, h, options): i for i, (s, h) in enumerate(work)}
    results: List[Optional[str]] = [None] * len(work)
    try:
        for done, f in enumerate(concurrent.futures.as_completed(futures), 1):
            results[futures[f]] = f.result()
            if show is not None:
                show(done, len(work), data.line(results[futures[f]]))
    except BaseException:
        for f in futures:
            f.cancel()
        raise
    return [r for r in results if r is not None]


def ray_module() -> Any:
    """The ``ray`` module, or an ImportError in one line saying what to
    install."""
    try:
        import ray
    except ImportError:
        raise ImportError(
            "executor=\"ray\" needs Ray: pip install './python[ray]' (or pip install 'ray[tune]')"
        ) from None
    return ray


def _on_ray(
    data: BenchData,
    work: List[Tuple[int, int]],
    options: Dict[str, Any],
    show: Optional[Callable[[int, int, str], None]],
    max_retries: int,
) -> List[str]:
    ray = ray_module()
    if not ray.is_initialized():
        # RAY_ADDRESS, or the cluster this machine runs, or a local one.
        ray.init()
    # The data goes to the object store once; each node fetches it once.
    data_ref = ray.put(data)
    task = ray.remote(num_cpus=1, max_retries=max_retries, retry_exceptions=False)(_fold)
    names = data.set_names
    refs = [
        task.options(name=f"cnmp-fold {names[s]} demo {h}").remote(data_ref, s, h, options)
        for s, h in work
    ]
    index = {r: i for i, r in enumerate(refs)}
    results: List[Optional[str]] = [None] * len(refs)
    pending = list(refs)
    done = 0
    try:
        while pending:
            ready, pending = ray.wait(pending, num_returns=1)
            for r in ready:
                results[index[r]] = ray.get(r)
                done += 1
                if show is not None:
                    show(done, len(refs), data.line(results[index[r]]))
    except BaseException:
        for r in pending:
            ray.cancel(r)
        raise
    return [r for r in results if r is not None]
