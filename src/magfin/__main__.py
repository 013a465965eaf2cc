"""``python -m magfin``: the CLI."""

from magfin.cli import main

main()
