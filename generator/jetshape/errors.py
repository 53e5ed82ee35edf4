"""The errors the command line turns into exit statuses, importable without loading the solver."""


class SpecError(ValueError):
    """A spec value jetshape cannot use: names the key path and what is allowed (CLI exit 2)."""

    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}")
        self.path = path
        self.message = message


class NoSolution(RuntimeError):
    """No valid root was found, or a root failed an independent check (CLI exit 4)."""
