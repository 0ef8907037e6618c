"""Native libraries of a problem's derivative pieces: CasADi's C code generation, compiled by the
system C compiler and loaded with ``ca.external``.

Why: a disk-cache entry of serialised SX functions costs 0.6-1.4 s to restore (CasADi rebuilds
every graph node), about as much as the build it replaces; a library loads in milliseconds,
and evaluates 2-3x faster than CasADi's SX virtual machine (obstacle, -O0: constraint
Jacobian 1.6 -> 0.6 ms, Lagrangian Hessian 2.9 -> 1.0 ms). The price is the compiler's time,
37 s at -O0 for the obstacle task's 12.6 MB of straight-line C (a worker is done 28-75 s after
a shipped task's first plan, bench/builds.py), which is why
:mod:`hopper_planner.cache_worker` compiles in a background process, never inside a plan.
"""
from __future__ import annotations

import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Mapping

import casadi as ca

_STDERR_KEPT = 2000  # characters of a failed compiler's message kept in the error


class CompileError(RuntimeError):
    """The C compiler failed, timed out or is not there."""


@dataclass(frozen=True)
class CompilerOptions:
    """How libraries are compiled (config/cache.yaml ``compiler``)."""

    command: str
    flags: tuple[str, ...]
    timeout_s: float


def generate(functions: Mapping[str, ca.Function], c_path: Path) -> dict[str, str]:
    """Write C code of every function into one file `c_path`; returns {piece name: the
    function's own name}, the symbol :func:`load` looks up."""
    c_path = Path(c_path)
    generator = ca.CodeGenerator(c_path.name, {"with_header": False})
    for function in functions.values():
        generator.add(function)
    generator.generate(str(c_path.parent) + os.sep)
    return {piece: function.name() for piece, function in functions.items()}


def compile_library(c_path: Path, library: Path, options: CompilerOptions) -> None:
    """Compile `c_path` into the shared library `library`, written under a temporary name and
    renamed into place (a reader never loads half a library). Raises CompileError."""
    library = Path(library)
    fd, temporary = tempfile.mkstemp(dir=library.parent, suffix=".so.tmp")
    os.close(fd)
    command = [options.command, *options.flags, "-o", temporary, str(c_path)]
    try:
        done = subprocess.run(command, capture_output=True, text=True,
                              timeout=options.timeout_s, check=False)
        if done.returncode != 0:
            raise CompileError(f"{' '.join(command)} failed ({done.returncode}): "
                               + done.stderr[-_STDERR_KEPT:])
        os.replace(temporary, library)
    except FileNotFoundError:
        raise CompileError(f"no C compiler {options.command!r}") from None
    except subprocess.TimeoutExpired:
        raise CompileError(f"{options.command} did not finish within {options.timeout_s} s"
                           ) from None
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)


def makers(library: Path, names: Mapping[str, str]) -> dict[str, Callable[[], ca.Function]]:
    """{piece name: a function loading that piece from `library`} (loaded on first use, as
    :class:`~hopper_planner.formulation.derivatives.Pieces` takes them)."""
    path = str(library)
    return {piece: (lambda symbol=symbol: ca.external(symbol, path))
            for piece, symbol in names.items()}
