"""Compiled problems kept on disk, so that a fresh process's first plan skips the build.

What is kept: a :class:`~hopper_planner.formulation.assembly.Snapshot` — the variable and
constraint layout with their bounds, the parameter names, and CasADi's serialised derivative
functions (the slow part of a build). Restoring one and making the IPOPT solver takes tens of
milliseconds; the terrain faces' numpy callback is made anew in each process.

Where: ``directory`` of config/cache.yaml (``~/.cache/hopper_planner/nlp``, under
``$XDG_CACHE_HOME`` when that is set); ``$HOPPER_PLANNER_CACHE_DIR`` overrides it; ``off``
disables the disk cache.

Invalidation: an entry's file name is the SHA-256 of the structure key (all that shapes the
NLP: robot, schedule, constraints, cost, solver and formulation options, the terrain's
structure, the goal's shape, the gaps' flights). Its *header* holds that key, the CasADi
version, this format's version and a digest of the source of every module the NLP is built
from, and is compared on load: an entry whose header differs (a stale entry: another CasADi,
changed code; a hash collision) or that does not unpickle is deleted and rebuilt, never used. Writes go to a
temporary file renamed into place, so a concurrent process never reads half an entry; the
directory is trimmed to ``max_megabytes``, least recently used first.
"""
from __future__ import annotations

import hashlib
import os
import pickle
import tempfile
import time
import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Optional

import casadi as ca

from hopper_planner import resources
from hopper_planner.formulation.assembly import Snapshot

FORMAT = 2  # 2: zlib-compressed pickles
COMPRESSION = 1  # zlib level: a 67 MB entry becomes 8.8 MB (0.45 s to write, 0.24 s to read)
ENV = "HOPPER_PLANNER_CACHE_DIR"
OFF = ("", "off", "none")
STALE_TEMPORARY_S = 3600.0  # a temporary file this old is no write in progress
_PACKAGE = Path(__file__).resolve().parent
# what the NLP is built from: a change to any of these makes every entry stale
_SOURCES = ("formulation/*.py", "terrain/*.py", "integrators.py", "quaternion.py", "nlp.py",
            "phases.py", "model.py", "problem_cache.py")


@lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 of the formulation's source files (read once per process)."""
    digest = hashlib.sha256()
    for pattern in _SOURCES:
        for path in sorted(_PACKAGE.glob(pattern)):
            digest.update(path.relative_to(_PACKAGE).as_posix().encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()


@dataclass(frozen=True)
class Header:
    """What must match for an entry to be used."""

    structure: str
    casadi: str
    code: str
    format: int = FORMAT

    @classmethod
    def of(cls, structure: str) -> "Header":
        return cls(structure=structure, casadi=ca.__version__, code=source_digest())

    def file_name(self) -> str:
        """Named by the structure alone: a stale entry of it is found, discarded, replaced."""
        return hashlib.sha256(self.structure.encode()).hexdigest() + ".nlp"


@dataclass(frozen=True)
class LoadResult:
    snapshot: Optional[Snapshot]
    reason: str  # "hit", "miss", or why an entry was discarded


class DiskCache:
    """Snapshots of compiled problems in `directory`, at most `max_bytes` of them."""

    def __init__(self, directory: Path, max_bytes: int):
        self.directory = Path(directory).expanduser()
        self.max_bytes = max_bytes

    @classmethod
    def from_config(cls) -> Optional["DiskCache"]:
        """The configured disk cache (config/cache.yaml, $HOPPER_PLANNER_CACHE_DIR), or None
        when it is off."""
        config = resources.load_yaml(resources.config_dir() / "cache.yaml")
        where = os.environ.get(ENV)
        if where is None:
            where = str(config["directory"])
            xdg = os.environ.get("XDG_CACHE_HOME")
            if xdg and where.startswith("~/.cache/"):
                where = str(Path(xdg) / where[len("~/.cache/"):])
        if where.strip().lower() in OFF:
            return None
        return cls(Path(where), int(float(config["max_megabytes"]) * 1024 * 1024))

    def path(self, structure: str) -> Path:
        return self.directory / Header.of(structure).file_name()

    def load(self, structure: str) -> LoadResult:
        """The snapshot stored for `structure`, if a valid one is there."""
        header = Header.of(structure)
        path = self.directory / header.file_name()
        try:
            stored_header, snapshot = pickle.loads(zlib.decompress(path.read_bytes()))
        except FileNotFoundError:
            return LoadResult(None, "miss")
        except Exception as error:  # noqa: BLE001 - a corrupt entry of any kind is rebuilt
            self._discard(path)
            return LoadResult(None, f"unreadable entry discarded ({type(error).__name__})")
        if stored_header != header or not isinstance(snapshot, Snapshot):
            self._discard(path)
            return LoadResult(None, "stale entry discarded (" + _difference(stored_header, header)
                              + ")")
        os.utime(path)  # least recently used goes first when trimming
        return LoadResult(snapshot, "hit")

    def store(self, structure: str, snapshot: Snapshot) -> Optional[str]:
        """Write the entry; returns None, or why it could not be written (the plan goes on)."""
        header = Header.of(structure)
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            fd, temporary = tempfile.mkstemp(dir=self.directory, suffix=".tmp")
            with os.fdopen(fd, "wb") as stream:
                stream.write(zlib.compress(pickle.dumps(
                    (header, snapshot), protocol=pickle.HIGHEST_PROTOCOL), COMPRESSION))
            os.replace(temporary, self.directory / header.file_name())
        except OSError as error:
            return f"disk cache {self.directory} not written: {error}"
        self._trim()
        return None

    def _discard(self, path: Path) -> None:
        try:
            path.unlink()
        except OSError:
            pass

    def _trim(self) -> None:
        now = time.time()
        for path in self.directory.glob("*.tmp"):  # left by a process stopped mid-write
            try:
                if now - path.stat().st_mtime > STALE_TEMPORARY_S:
                    path.unlink()
            except OSError:
                pass
        entries = []
        for path in self.directory.glob("*.nlp"):
            try:
                stat = path.stat()
            except OSError:
                continue
            entries.append((stat.st_mtime, stat.st_size, path))
        total = sum(size for _, size, _ in entries)
        for _, size, path in sorted(entries):
            if total <= self.max_bytes:
                break
            self._discard(path)
            total -= size


def _difference(stored: object, wanted: Header) -> str:
    if not isinstance(stored, Header):
        return "not an entry of this format"
    changed = [name for name in ("format", "casadi", "code", "structure")
               if getattr(stored, name) != getattr(wanted, name)]
    return "changed: " + ", ".join(changed) if changed else "unknown"
