"""The one error a bad spec raises, wherever it is found (spec parsing or plant building)."""


class SpecError(ValueError):
    """A spec value jetshape cannot use: names the key path and what is allowed (CLI exit 2)."""

    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}")
        self.path = path
        self.message = message
