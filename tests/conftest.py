"""Shared fixtures of the suite."""

from __future__ import annotations

import pytest

import creepgroan.cli.main


@pytest.fixture
def cli():
    """The command line's entry point: ``cli(argv) -> exit code``, as ``creepgroan argv``."""
    return creepgroan.cli.main.main
