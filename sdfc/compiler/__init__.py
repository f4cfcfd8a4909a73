"""Stages lower and linearize: node tree to DAG to SSA program, with local bounds and
acceleration grids."""
