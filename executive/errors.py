"""Exit statuses of DESIGN.md and the one exception for bad input."""

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130


class BadInput(ValueError):
    """A user error, with a message that says what is wrong; nothing ran."""
