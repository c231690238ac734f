"""AST -> IR: name resolution, type checks and the structural rules of the language.

The stages, each a layer of ``Compiler``: ``names`` (scopes and declarations), ``expressions``
(typing and compiling expressions, lets), ``automata`` (modes, flows, jumps, resets,
invariants), ``build`` (constants, initial sets, properties, the System; the entry point).
Every error found is collected so a user sees all problems of a spec at once.
"""

from __future__ import annotations

from ..loader import LoadedFile
from .build import Compiler, compile_loaded
from .names import DEFAULT_NAME

__all__ = ["DEFAULT_NAME", "Compiler", "LoadedFile", "compile_loaded"]
