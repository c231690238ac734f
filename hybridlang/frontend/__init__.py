"""The front end: .ha source text -> AST -> the IR (parse, load imports, resolve names, check)."""
