# The two commands of the README. Both create .venv and install everything on first use.
.PHONY: demo test test-slow bench setup

setup:
	@scripts/bootstrap.sh

demo: setup
	.venv/bin/rp1m-bench demo

test: setup
	.venv/bin/ruff check --quiet .
	.venv/bin/python -m pytest -q

test-slow: setup
	.venv/bin/python -m pytest -q -m slow

bench: setup
	.venv/bin/python benchmarks/env_speed.py
	.venv/bin/python benchmarks/metric_speed.py
