"""Sub-commands of ``usdrake``: one module each (HELP, add_arguments, run)."""

import argparse


def add_scenario_arguments(
    p: argparse.ArgumentParser, help_text: str = "scenario YAML (defaults: paper Table 1)"
) -> None:
    """The positional SCENARIO.yaml and the repeatable ``--set field=value`` override."""
    p.add_argument("scenario", nargs="?", help=help_text)
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override a scenario field (repeatable)",
    )
