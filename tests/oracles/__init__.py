"""Test oracles: independent numpy versions of the compiled kernels, and reference copies of
earlier implementations, that the library's numbers are checked against."""
