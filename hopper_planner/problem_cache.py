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

Native libraries (config/cache.yaml ``libraries``; :mod:`hopper_planner.native_library`): a
background process (:mod:`hopper_planner.cache_worker`, started by :meth:`DiskCache.request`
after a plan, never during one) compiles an entry's derivative pieces to C and a shared
library, ``<digest>.so``, with the layout beside it in ``<digest>.lib``. ``<digest>`` is the
SHA-256 of the whole header (structure, CasADi version, code digest, format), so a library of
other code or another CasADi is never even looked up; a library that does not load, or whose
layout's header differs, is deleted. A restore from a library takes milliseconds (from the
serialised entry: 0.3-0.8 s). A compile that failed leaves ``<digest>.failed`` with the
compiler's message, and is not tried again for that header; a job in progress holds
``<digest>.job``. $HOPPER_PLANNER_CACHE_LIBRARIES=off turns libraries off.
"""
from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
import shutil
import subprocess
import sys
import tempfile
import time
import zlib
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Optional

import casadi as ca

from hopper_planner import native_library, resources
from hopper_planner.formulation.assembly import Formulation, Snapshot
from hopper_planner.native_library import CompileError, CompilerOptions

FORMAT = 2  # 2: zlib-compressed pickles
COMPRESSION = 1  # zlib level: a 67 MB entry becomes 8.8 MB (0.45 s to write, 0.24 s to read)
ENV = "HOPPER_PLANNER_CACHE_DIR"
LIBRARIES_ENV = "HOPPER_PLANNER_CACHE_LIBRARIES"  # "off": no native libraries
OFF = ("", "off", "none")
STALE_TEMPORARY_S = 3600.0  # a temporary file this old is no write in progress
_PACKAGE = Path(__file__).resolve().parent
# what the NLP is built from: a change to any of these makes every entry stale
_SOURCES = ("formulation/*.py", "terrain/*.py", "integrators.py", "quaternion.py", "nlp.py",
            "phases.py", "model.py", "problem_cache.py", "native_library.py")
_LIBRARY_FILES = (".so", ".lib", ".failed")  # what a header's digest names besides its job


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

    def digest(self) -> str:
        """Names the native library of this header: every field, so that a library built by
        other code or another CasADi is never looked up."""
        return hashlib.sha256(repr(self).encode()).hexdigest()


@dataclass(frozen=True)
class LoadResult:
    snapshot: Optional[Snapshot]
    reason: str  # "hit", "miss", or why an entry was discarded
    library: bool = False  # the snapshot's pieces load from a native library


@dataclass(frozen=True)
class Job:
    """What a background worker is asked to do (pickled into ``<digest>.job``): write the entry
    of `structure` unless it is on disk (building it from `task`), then compile its library."""

    directory: str
    max_bytes: int
    structure: str
    task: object  # the Task whose structure it is
    compiler: Optional[CompilerOptions]
    nice: int


class DiskCache:
    """Snapshots of compiled problems in `directory`, at most `max_bytes` of them."""

    def __init__(self, directory: Path, max_bytes: int,
                 compiler: Optional[CompilerOptions] = None, nice: int = 0):
        self.directory = Path(directory).expanduser()
        self.max_bytes = max_bytes
        self.compiler = compiler  # None: no native libraries
        self.nice = nice  # of the background worker
        self._workers: list[subprocess.Popen] = []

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
        libraries = config.get("libraries") or {"enabled": False}  # an older cache.yaml: off
        compiler, nice = None, 0
        if bool(libraries["enabled"]) and os.environ.get(LIBRARIES_ENV, "on").strip().lower() \
                not in OFF + ("0", "false"):
            compiler = CompilerOptions(command=str(libraries["compiler"]),
                                       flags=tuple(str(f) for f in libraries["flags"]),
                                       timeout_s=float(libraries["timeout_s"]))
            nice = int(libraries["nice"])
        return cls(Path(where), int(float(config["max_megabytes"]) * 1024 * 1024), compiler,
                   nice)

    def path(self, structure: str) -> Path:
        return self.directory / Header.of(structure).file_name()

    def load(self, structure: str, libraries: bool = True) -> LoadResult:
        """The snapshot stored for `structure`, if a valid one is there: from its native
        library when one is (and `libraries`), else from the serialised entry."""
        header = Header.of(structure)
        if libraries and self.compiler is not None:
            found = self._load_library(header)
            if found is not None:
                return found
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
            if isinstance(stored_header, Header):
                self._discard_library(stored_header.digest())
            return LoadResult(None, "stale entry discarded (" + _difference(stored_header, header)
                              + ")")
        os.utime(path)  # least recently used goes first when trimming
        return LoadResult(snapshot, "hit")

    def store(self, structure: str, snapshot: Snapshot) -> Optional[str]:
        """Write the entry; returns None, or why it could not be written (the plan goes on)."""
        header = Header.of(structure)
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            self._write_atomically(self.directory / header.file_name(), zlib.compress(
                pickle.dumps((header, snapshot), protocol=pickle.HIGHEST_PROTOCOL), COMPRESSION))
        except OSError as error:
            return f"disk cache {self.directory} not written: {error}"
        self._trim()
        return None

    # -- native libraries -----------------------------------------------------------------
    def library_path(self, structure: str, suffix: str = ".so") -> Path:
        """Where the library of `structure` (or its layout ``.lib``, its ``.failed`` note, its
        ``.job``) is, for the current header."""
        return self.directory / (Header.of(structure).digest() + suffix)

    def _load_library(self, header: Header) -> Optional[LoadResult]:
        digest = header.digest()
        layout, library = (self.directory / (digest + s) for s in (".lib", ".so"))
        try:
            stored, snapshot, names = pickle.loads(layout.read_bytes())
            if stored != header or not isinstance(snapshot, Snapshot):
                raise ValueError("layout of another header")
            # loaded now, not on first use: a library that does not load is found here
            pieces = {piece: make() for piece, make in
                      native_library.makers(library, names).items()}
        except FileNotFoundError:
            return None
        except Exception:  # noqa: BLE001 - a corrupt or foreign library of any kind is rebuilt
            self._discard_library(digest)
            return None
        for path in (layout, library):
            os.utime(path)
        return LoadResult(dataclasses.replace(snapshot, pieces=pieces), "hit", library=True)

    def store_library(self, structure: str, form: Formulation) -> None:
        """Compile `form`'s pieces into the library of `structure` and write its layout beside
        it (the layout last: a layout on disk means its library is complete). Raises
        CompileError or OSError."""
        if self.compiler is None:
            raise CompileError("native libraries are off")
        header = Header.of(structure)
        digest = header.digest()
        self.directory.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=self.directory, suffix=".build") as work:
            source = Path(work) / "pieces.c"
            names = native_library.generate(form.pieces(), source)
            native_library.compile_library(source, self.directory / (digest + ".so"),
                                           self.compiler)
        self._write_atomically(self.directory / (digest + ".lib"), pickle.dumps(
            (header, form.snapshot(with_pieces=False), names), protocol=pickle.HIGHEST_PROTOCOL))
        self._trim()

    def record_failure(self, structure: str, reason: str) -> None:
        """Note that the library of `structure` could not be made (not tried again)."""
        try:
            self._write_atomically(self.library_path(structure, ".failed"), reason.encode())
        except OSError:
            pass

    def library_state(self, structure: str) -> str:
        """"ready", "pending" (a job is in progress), "failed: why", "absent" or "off"."""
        if self.compiler is None:
            return "off"
        if self.library_path(structure, ".lib").is_file():
            return "ready"
        failed = self.library_path(structure, ".failed")
        if failed.is_file():
            return "failed: " + failed.read_text(errors="replace")
        return "pending" if self._job_running(self.library_path(structure, ".job")) else "absent"

    def request(self, structure: str, task: object) -> str:
        """Start a background worker (:mod:`hopper_planner.cache_worker`) that writes the entry
        of `structure` if it is not on disk — building it from `task` — and compiles its native
        library; returns :meth:`library_state` as it was, or "started". Returns at once."""
        state = self.library_state(structure)
        if state != "absent":
            return state
        job = self.library_path(structure, ".job")
        try:
            self.directory.mkdir(parents=True, exist_ok=True)
            if job.exists():
                job.unlink()  # stale: library_state found no job running
            fd = os.open(job, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o600)
        except FileExistsError:
            return "pending"  # another process asked first
        except OSError as error:
            return f"failed: {error}"
        try:
            with os.fdopen(fd, "wb") as stream:
                pickle.dump(Job(str(self.directory), self.max_bytes, structure, task,
                                self.compiler, self.nice), stream,
                            protocol=pickle.HIGHEST_PROTOCOL)
            self._workers = [w for w in self._workers if w.poll() is None]  # reap finished ones
            self._workers.append(subprocess.Popen(
                [sys.executable, "-m", "hopper_planner.cache_worker", str(job)],
                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                start_new_session=True))  # outlives a short process (hopper-plan) that asked
        except Exception as error:  # noqa: BLE001 - the plan is made: say why, never raise
            self._discard(job)
            return f"failed: the worker was not started ({type(error).__name__}: {error})"
        return "started"

    def pending_jobs(self) -> list[Path]:
        """The jobs in progress (their ``.job`` files)."""
        return [job for job in self.directory.glob("*.job") if self._job_running(job)]

    def _job_running(self, job: Path) -> bool:
        try:
            age = time.time() - job.stat().st_mtime
        except OSError:
            return False
        return age < self._stale_after()  # older: its worker died

    def _stale_after(self) -> float:
        """Age (s) past which a job or a temporary file has no process working on it."""
        return STALE_TEMPORARY_S + (self.compiler.timeout_s if self.compiler is not None else 0.0)

    def _discard_library(self, digest: str) -> None:
        for suffix in _LIBRARY_FILES:
            self._discard(self.directory / (digest + suffix))

    def _write_atomically(self, path: Path, data: bytes) -> None:
        fd, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(fd, "wb") as stream:
            stream.write(data)
        os.replace(temporary, path)

    def _discard(self, path: Path) -> None:
        try:
            path.unlink()
        except OSError:
            pass

    def _trim(self) -> None:
        now = time.time()
        # left by a process stopped mid-write, or a worker stopped mid-compile
        for path in [*self.directory.glob("*.tmp"), *self.directory.glob("*.build")]:
            try:
                if now - path.stat().st_mtime > self._stale_after():
                    shutil.rmtree(path) if path.is_dir() else path.unlink()
            except OSError:
                pass
        entries = []
        for path in [p for pattern in ("*.nlp", "*.so", "*.lib", "*.failed")
                     for p in self.directory.glob(pattern)]:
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
