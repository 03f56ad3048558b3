"""`python -m symbolctl`."""

from symbolctl.cli import main

main()
