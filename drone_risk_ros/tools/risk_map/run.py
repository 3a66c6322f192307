"""
``risk_map``: the restricted-area map of a scenario, what ``drone-risk map`` calls.

Everything is checked before anything is written: the scenario and its map (the core's
checks, with the overrides laid over the ``map:`` section), the output folder and the
executor.  Completed chunks are kept in ``out/chunks`` as they finish; ``resume`` takes
them up again.  A KeyboardInterrupt stops the run with :class:`MapInterrupted`, the
completed chunks kept.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
from pathlib import Path
import sys
import time
from typing import Any, Mapping

import numpy as np

from .cells import Chunk, CHUNK_CELLS, chunks
from .chunk_store import ChunkStore
from .compute import FIELDS
from .execution import (dask_client, local_workers, run_dask, run_local, run_serial,
                        SCHEDULER_VARIABLE)
from .geodesy import LocalFrame
from .result import RiskMap
from ... import core
from ...share import read_scenario_dict


class MissingLibrary(Exception):
    """A library the asked-for outputs need is not installed."""


def check_libraries(geodetic: bool, out: bool, picture: str | None, progress: bool) -> None:
    """Raise MissingLibrary, before any work, if an output's library is missing."""
    needed = (['pyproj'] if geodetic else []) + (['xarray', 'netCDF4'] if out else [])
    needed += (['matplotlib'] if out and picture else []) + (['tqdm'] if progress else [])
    for name in needed:
        try:
            importlib.import_module(name)
        except ImportError:
            raise MissingLibrary(f'drone-risk map needs {name} (pip install '
                                 "'drone_risk_ros[map]')") from None


class MapInterrupted(Exception):
    """The map was stopped (Ctrl-C) with ``done`` of ``total`` chunks kept."""

    def __init__(self, done: int, total: int, folder: Path | None):
        kept = f'kept in {folder}; rerun with --resume' if folder else 'not kept (no --out)'
        super().__init__(f'stopped: {done} of {total} chunks done, {kept}')
        self.done, self.total = done, total


def prepare(scenario: core.Source, grid: Mapping[str, Any] | None = None
            ) -> tuple[core.Scenario, str]:
    """Return the checked scenario with its map and the digest that names the map."""
    data = read_scenario_dict(scenario)
    if grid:
        data = core.read_scenario_dict({'map': dict(grid)}, data)
    checked = core.build_scenario(data)
    if checked.map_grid is None:
        raise core.ScenarioError('map: the scenario has no map section')
    core.check_map_work(checked, checked.map_grid)
    text = json.dumps(data, sort_keys=True, default=repr)
    return checked, hashlib.sha256(text.encode('utf-8')).hexdigest()


def risk_map(scenario: core.Source, out: str | os.PathLike | None = None, *,
             grid: Mapping[str, Any] | None = None, workers: int | None = None,
             scheduler: Any = None, resume: bool = False, progress: bool | None = None,
             picture: str | None = 'png', uk_zone: bool = False,
             chunk_cells: int = CHUNK_CELLS) -> RiskMap:
    """
    Compute the map of ``scenario`` (a YAML path or a mapping, over the packaged defaults).

    ``grid`` overrides keys of its ``map:`` section.  ``workers``: local processes (default
    every core; 1: this process); ``scheduler``: a Dask scheduler address or Client
    (default $DASK_SCHEDULER_ADDRESS), which takes precedence.  With ``out`` the outputs
    are written there (``picture``: 'png', 'svg' or None) and the chunks kept.
    """
    checked, digest = prepare(scenario, grid)
    digest = hashlib.sha256(f'{digest}/{chunk_cells}'.encode()).hexdigest()
    if progress is None:
        progress = sys.stderr.isatty()
    check_libraries(checked.airport is not None and checked.airport.geodetic, out is not None,
                    picture, progress)
    frame = LocalFrame(checked.airport)
    all_chunks = chunks(checked.map_grid, chunk_cells)
    folder = Path(out) if out is not None else None
    store = ChunkStore(folder, digest, len(all_chunks)) if folder else None
    if folder is not None:
        if folder.exists() and not folder.is_dir():
            raise core.ScenarioError(f'--out: {folder} is not a folder')
        store.check(resume)
    scheduler = scheduler or os.environ.get(SCHEDULER_VARIABLE) or None
    client, own = dask_client(scheduler) if scheduler else (None, False)
    try:
        return _compute(checked, digest, all_chunks, store, frame, client,
                        workers or local_workers(), progress, picture, uk_zone)
    finally:
        if own:
            client.close()


def _compute(scenario: core.Scenario, key: str, all_chunks: list[Chunk],
             store: ChunkStore | None, frame: LocalFrame, client: Any, workers: int,
             progress: bool, picture: str | None, uk_zone: bool) -> RiskMap:
    results: dict[int, dict[str, np.ndarray]] = {}
    if store is not None:
        store.create()
        results.update(store.done())
    todo = [c for c in all_chunks if c.index not in results]
    bar = _progress_bar(scenario.map_grid.cells, sum(all_chunks[i].cells for i in results),
                        progress)

    def done(chunk: Chunk, result: dict[str, np.ndarray]) -> None:
        if store is not None:
            store.save(chunk.index, result)
        results[chunk.index] = result
        bar.update(chunk.cells)

    executor = ('dask' if client is not None else 'serial' if workers == 1 or len(todo) < 2
                else f'{workers} local workers')
    start = time.perf_counter()
    try:
        if client is not None:
            run_dask(scenario, key, todo, client, done)
        elif executor == 'serial':
            run_serial(scenario, key, todo, done)
        else:
            run_local(scenario, key, todo, workers, done)
    except KeyboardInterrupt:
        raise MapInterrupted(len(results), len(all_chunks),
                             store.folder if store else None) from None
    finally:
        bar.close()
    seconds = time.perf_counter() - start
    result = _assemble(scenario, results, all_chunks, frame)
    result.seconds, result.executor = seconds, executor
    result.computed_cells = sum(c.cells for c in todo)
    if store is not None:
        from .outputs import write_outputs
        result.files = write_outputs(result, store.folder.parent, picture, uk_zone)
    return result


def _assemble(scenario: core.Scenario, results: dict[int, dict[str, np.ndarray]],
              all_chunks: list[Chunk], frame: LocalFrame) -> RiskMap:
    shape = scenario.map_grid.shape
    arrays = {k: np.concatenate([results[c.index][k] for c in all_chunks]).reshape(shape)
              for k in FIELDS}
    return RiskMap(scenario, arrays['peak'], arrays['peak_time'], arrays['mode'],
                   arrays['sighting_time'], frame)


class _NoBar:
    def update(self, n: int) -> None:
        pass

    def close(self) -> None:
        pass


def _progress_bar(total: int, initial: int, show: bool) -> Any:
    """Return a tqdm bar of cells (on stderr) if asked, else one that shows nothing."""
    if not show:
        return _NoBar()
    from tqdm import tqdm

    class Bar(tqdm):
        monitor_interval = 0       # no monitor thread: worker processes fork after it
    return Bar(total=total, initial=initial, unit='cell', unit_scale=True,
               desc='drone-risk map', file=sys.stderr, smoothing=0.1)
