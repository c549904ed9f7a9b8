"""`python -m executive` is the `executive` command."""

from executive.cli import main

raise SystemExit(main())
