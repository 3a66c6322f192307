"""
Completed chunks kept in the output folder as they finish, for ``--resume``.

``DIR/chunks/manifest.json`` names the map (a digest of the checked scenario, its map and
the chunk size); each chunk is ``DIR/chunks/chunk_NNNNNN.npz``, written to a temporary
name and renamed, so that a chunk file is either whole or absent, whenever the run stops.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .compute import FIELDS

MANIFEST = 'manifest.json'


class StoreError(Exception):
    """The output folder cannot take this map (another map's chunks, unwritable...)."""


class ChunkStore:
    """The chunk files of one map in ``folder/chunks``."""

    def __init__(self, folder: Path, digest: str, chunk_count: int):
        self.folder = Path(folder) / 'chunks'
        self.digest = digest
        self.chunk_count = chunk_count

    def _path(self, index: int) -> Path:
        return self.folder / f'chunk_{index:06d}.npz'

    def check(self, resume: bool) -> None:
        """Refuse, writing nothing, a folder that holds another map (or any, unresumed)."""
        manifest = self.folder / MANIFEST
        if not manifest.exists():
            return
        if not resume:
            raise StoreError(f'{self.folder.parent}: holds a map already (rerun with '
                             '--resume to continue it, or choose another --out)')
        try:
            held = json.loads(manifest.read_text(encoding='utf-8')).get('digest')
        except (OSError, ValueError, AttributeError):
            held = None
        if held != self.digest:
            raise StoreError(f'{self.folder.parent}: --resume: its chunks are of another map '
                             '(scenario, map or chunk size differ)')

    def create(self) -> None:
        """Create the folder and its manifest."""
        try:
            self.folder.mkdir(parents=True, exist_ok=True)
            _write_atomic(self.folder / MANIFEST, json.dumps(
                {'digest': self.digest, 'chunks': self.chunk_count}).encode('utf-8'))
        except OSError as exc:
            raise StoreError(f'{self.folder}: cannot write ({exc.strerror or exc})') from None

    def done(self) -> dict[int, dict[str, np.ndarray]]:
        """Return the chunks completed before (a damaged file counts as not done)."""
        out = {}
        for index in range(self.chunk_count):
            path = self._path(index)
            if path.exists():
                try:
                    with np.load(path) as data:
                        out[index] = {k: data[k] for k in FIELDS}
                except (OSError, ValueError, KeyError):
                    continue
        return out

    def save(self, index: int, result: dict[str, np.ndarray]) -> None:
        """Keep a completed chunk."""
        tmp = self._path(index).with_suffix('.tmp')
        with open(tmp, 'wb') as stream:
            np.savez(stream, **result)
        os.replace(tmp, self._path(index))


def _write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_suffix('.tmp')
    tmp.write_bytes(data)
    os.replace(tmp, path)
