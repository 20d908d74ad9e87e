"""User-facing errors: the CLI prints their message as one line and exits non-zero."""


class HarnessError(Exception):
    """An error the user can fix; its message says what was wrong and what to do."""


class DatasetError(HarnessError):
    """A dataset is missing or unreadable."""
