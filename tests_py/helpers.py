"""Deprecated: the end-to-end test support is the `hexpilot_test` package (one module per
concern, and the AutopilotTester façade). This module only re-exports it for test files written
before the split; import from `hexpilot_test` instead. Delete it once nothing imports `helpers`."""

from hexpilot_test import *  # noqa: F401,F403
from hexpilot_test import __all__, die_with_parent  # noqa: F401

_die_with_parent = die_with_parent  # the old private name
