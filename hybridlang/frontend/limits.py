"""Limits on the size of what a spec may ask for, so that bad or generated input gets a clear
error instead of exhausting the stack or the memory.

Expressions are trees, and every stage (compiler, code generator, checker) walks them
recursively; the code generator's output is also compiled by Python, whose parser refuses more
than about 200 nested parentheses. An expression may therefore nest at most ``MAX_NESTING``
operators, function calls and conditionals, counted after lets are substituted.
"""

from __future__ import annotations

MAX_NESTING = 100

# Words, numbers and symbols of one file (comments do not count). Parsing costs about 1 KB of
# memory per token, so this bounds a file's parse to some 1.5 GB; 100,000 modes with a jump
# each are about 1.2 million tokens.
MAX_TOKENS = 1_500_000


def nesting_message(depth: int, *, after_lets: bool = False) -> str:
    where = " once its lets are substituted" if after_lets else ""
    return (
        f"this expression is nested too deeply{where} ({depth} levels; the limit is {MAX_NESTING}): "
        f"break it into several simpler expressions (let)"
    )


def too_many_tokens_message() -> str:
    return (
        f"the file is too large to parse: more than {MAX_TOKENS:,} words, numbers and symbols "
        f"(comments do not count); split the spec or generate less"
    )
