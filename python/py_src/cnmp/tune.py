"""A search over ``cnmp.train``'s settings with Ray Tune.

``search(dataset, space, ...)`` runs one trial per sampled setting: each
trains with ``cnmp.train`` on ``dataset`` (sent once through the object
store) and reports the validation error at each validation through train's
``callback``, so that Tune's schedulers (ASHA by default) stop the poor
trials early. Tune's own search algorithms and schedulers are used as they
are: pass any ``ray.tune`` search space as ``space`` (``tune.loguniform``,
``tune.choice``, ...), any ``Searcher`` as ``search_alg`` and any
``TrialScheduler`` as ``scheduler``. A trial that trains to its end saves
its model (the best one of its run, as ``cnmp.train`` returns) as a Tune
checkpoint, a model file like any other: ``result.model()`` loads the best.

Ray is an optional dependency: ``pip install ./python[ray]``.

>>> from ray import tune  # doctest: +SKIP
>>> result = cnmp.tune.search(  # doctest: +SKIP
...     cnmp.Dataset.builtin("updown"),
...     {"lr": tune.loguniform(1e-4, 1e-2), "width": tune.choice([32, 64])},
...     num_samples=8, steps=2000)
>>> result.best_config, result.best_valid_mse  # doctest: +SKIP
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Union

from ._cnmp import Dataset, Model, train
from .bench import ray_module

__all__ = ["SearchResult", "search"]

MODEL_FILE = "model.cnmp"


@dataclass
class SearchResult:
    """The outcome of a search.

    best_config: the training settings of the best trial (the sampled ones
        and the fixed ones, with the seed): ``cnmp.train(dataset,
        **best_config)`` trains its model again.
    best_valid_mse: its validation error (the best of its run).
    trials: one dict per trial: its sampled settings, ``valid_mse`` (the
        best it reported), ``step`` (the last step reported), ``completed``
        (trained to its end, not stopped by the scheduler), ``error`` (the
        trial's error, if it failed) and ``path`` (its model file, when
        completed).
    result_grid: Tune's ``ResultGrid``, for anything else.
    """

    best_config: Dict[str, Any]
    best_valid_mse: float
    trials: List[Dict[str, Any]]
    result_grid: Any = field(repr=False, default=None)
    best_index: int = 0

    def model(self, trial: Optional[int] = None) -> Model:
        """The model of `trial` (an index into `trials`; default the best),
        loaded from its checkpoint."""
        i = self.best_index if trial is None else trial
        path = self.trials[i]["path"]
        if path is None:
            raise ValueError(f"trial {i} did not train to its end: it saved no model")
        return Model.load(path)

    @property
    def table(self) -> Any:
        """`trials` as a pandas DataFrame (pandas comes with Ray Tune)."""
        import pandas

        return pandas.DataFrame(self.trials)


def _trial(config: Dict[str, Any], dataset: Dataset, fixed: Dict[str, Any], metric: str) -> None:
    """One trial: train with the sampled settings, report at each validation
    and save the model at the end (runs in a Ray worker)."""
    from ray import tune

    best = [float("inf")]

    def report(step: int, loss: float, valid_mse: float) -> None:
        best[0] = min(best[0], valid_mse)
        tune.report({metric: valid_mse, "loss": loss, "step": step, "completed": False})

    options = dict(fixed)
    options.update(config)
    model = train(dataset, progress=False, callback=report, **options)
    with tempfile.TemporaryDirectory() as d:
        model.save(os.path.join(d, MODEL_FILE))
        tune.report(
            {metric: best[0], "loss": float("nan"), "step": options.get("steps") or 0, "completed": True},
            checkpoint=tune.Checkpoint.from_directory(d),
        )


def search(
    dataset: Dataset,
    space: Mapping[str, Any],
    metric: str = "valid_mse",
    executor: str = "ray",
    num_samples: int = 8,
    steps: Optional[int] = None,
    time_budget: Optional[float] = None,
    seed: int = 0,
    *,
    scheduler: Union[str, Any, None] = "asha",
    search_alg: Any = None,
    max_concurrent_trials: Optional[int] = None,
    storage_path: Optional[Union[str, "os.PathLike[str]"]] = None,
    name: Optional[str] = None,
    verbose: int = 0,
    **train_options: Any,
) -> SearchResult:
    """Searches `space` (``cnmp.train`` options to Ray Tune domains or
    values) for the lowest validation error on `dataset`.

    metric: the name the validation error is reported under (``valid_mse``:
        the callback's third argument, the validation demos' error, or the
        training demos' when there are none).
    executor: ``"ray"`` (Tune on the cluster ``ray.init()`` connects to).
    num_samples: trials (settings drawn from `space`).
    steps: training steps per trial (ASHA's largest step count).
    time_budget: seconds for the whole search (Tune's ``time_budget_s``);
        a trial's own clock budget is the training option
        ``trial_time_budget``.
    seed: every trial's training seed (and the random search's).
    scheduler: ``"asha"`` (ASHA over the reported step: stopping at
        ``steps / 9`` at the earliest, reduction factor 3), ``"fifo"`` or
        ``None`` (no early stopping), or a Tune ``TrialScheduler``.
    search_alg: a Tune ``Searcher``; default random search (Tune's
        ``BasicVariantGenerator`` seeded with `seed`).
    train_options: training settings shared by every trial (``batch``,
        ``validate_every``, ...); ``trial_time_budget`` is each trial's
        ``time_budget``.
    """
    if executor != "ray":
        raise ValueError(
            f'executor: a settings search runs on Ray Tune ("ray"), not {executor!r}'
        )
    ray = ray_module()
    from ray import tune
    from ray.tune.schedulers import ASHAScheduler, FIFOScheduler
    from ray.tune.search.basic_variant import BasicVariantGenerator

    clash = sorted(set(space) & set(train_options))
    if clash:
        raise ValueError(f"{', '.join(clash)}: given both in space and as a fixed option")
    fixed = dict(train_options)
    if "trial_time_budget" in fixed:
        fixed["time_budget"] = fixed.pop("trial_time_budget")
    fixed["seed"] = seed
    if steps is not None:
        fixed["steps"] = steps
    if "seed" in space:
        raise ValueError("seed: a search compares settings at one seed; give it as seed=")
    # Every setting is checked here, before any trial starts: one short
    # training with the fixed options and the first value of each domain.
    _check(dataset, space, fixed)

    if scheduler == "asha":
        max_t = steps if steps is not None else 1_000_000
        # ASHA stops a trial that reaches max_t: one past the last step, so
        # that the validation at the last step lets the trial save its model.
        scheduler = ASHAScheduler(
            time_attr="step", max_t=max_t + 1, grace_period=max(1, max_t // 9), reduction_factor=3
        )
    elif scheduler in ("fifo", None):
        scheduler = FIFOScheduler()
    if search_alg is None:
        search_alg = BasicVariantGenerator(random_state=seed)
    if not ray.is_initialized():
        ray.init()
    trainable = tune.with_resources(
        tune.with_parameters(_trial, dataset=dataset, fixed=fixed, metric=metric), {"cpu": 1}
    )
    tuner = tune.Tuner(
        trainable,
        param_space=dict(space),
        tune_config=tune.TuneConfig(
            metric=metric,
            mode="min",
            num_samples=num_samples,
            scheduler=scheduler,
            search_alg=search_alg,
            max_concurrent_trials=max_concurrent_trials,
            time_budget_s=time_budget,
        ),
        run_config=tune.RunConfig(
            storage_path=None if storage_path is None else os.fspath(storage_path),
            name=name,
            verbose=verbose,
        ),
    )
    grid = tuner.fit()
    trials: List[Dict[str, Any]] = []
    for r in grid:
        m = r.metrics or {}
        path = None
        if m.get("completed") and r.checkpoint is not None:
            path = os.path.join(r.checkpoint.path, MODEL_FILE)
        row = dict(r.config or {})
        row.update(
            {
                metric: m.get(metric, float("nan")),
                "step": m.get("step"),
                "completed": bool(m.get("completed")),
                "error": None if r.error is None else str(r.error).strip().splitlines()[-1],
                "path": path,
            }
        )
        trials.append(row)
    done = [i for i, t in enumerate(trials) if t["completed"]]
    if not done:
        errors = [t["error"] for t in trials if t["error"]]
        raise RuntimeError(
            "no trial trained to its end" + (f": {errors[0]}" if errors else "")
        )
    best = min(done, key=lambda i: trials[i][metric])
    config = dict(fixed)
    config.update({k: trials[best][k] for k in space})
    return SearchResult(
        best_config=config,
        best_valid_mse=trials[best][metric],
        trials=trials,
        result_grid=grid,
        best_index=best,
    )


def _first(v: Any) -> Any:
    """A value of a Tune domain (its first category, its lower bound), to
    check the setting's name and type before the search starts."""
    if hasattr(v, "categories"):
        return v.categories[0]
    if hasattr(v, "lower"):
        return v.lower
    return v


def _check(dataset: Dataset, space: Mapping[str, Any], fixed: Dict[str, Any]) -> None:
    options = dict(fixed)
    options.update({k: _first(v) for k, v in space.items()})
    options.update(steps=1, validate_every=1)
    options.pop("time_budget", None)
    options.pop("checkpoint", None)
    train(dataset, progress=False, **options)
