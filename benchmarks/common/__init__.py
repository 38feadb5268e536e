"""Shared pieces of the benchmarks: the one evaluator every solver's result goes through, cases."""
