"""hybridlang's benchmark suite: ``python -m bench [--quick]`` (or ``python bench/run.py``).

Every comparison is measured side by side in the same process and the same run, product and
baseline repetitions interleaved; figures are medians. Results go to BENCHMARKS.md.
"""
