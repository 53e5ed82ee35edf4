"""The errors the command line turns into exit statuses, importable without loading the solver."""


class SpecError(ValueError):
    """A spec value jetshape cannot use: names the key path and what is allowed (CLI exit 2)."""

    def __init__(self, path: str, message: str):
        super().__init__(f"{path}: {message}")
        self.path = path
        self.message = message


class SpecDeprecation(FutureWarning):
    """A spec key under a name it no longer has (spec.RENAMED_KEYS), read as the new one: one line on stderr."""


class UsageError(SpecError):
    """A command-line argument jetshape cannot use (e.g. --vary): names it and what is allowed (CLI exit 2)."""


class OutputError(Exception):
    """An output path jetshape will not or cannot write: names the path and why (CLI exit 2)."""

    def __init__(self, path, message: str):
        super().__init__(f"{path}: {message}")
        self.path = str(path)
        self.message = message


class QualityError(RuntimeError):
    """A quantized schedule whose figure breaks its [timing] limit (CLI exit 3).

    `key` is the limit's spec key, `figure` what was measured; both value and
    limit are relative to the move.
    """

    def __init__(self, key: str, figure: str, value: float, limit: float):
        super().__init__(f"{key}: {figure} after quantization is {value:.3g} of the move, above the limit {limit:g}")
        self.key = key
        self.figure = figure
        self.value = value
        self.limit = limit


class EnvelopeError(RuntimeError):
    """The on-board re-solver does not reproduce the certified optimum everywhere in its envelope (CLI exit 3)."""


class NoSolution(RuntimeError):
    """No valid root was found, or a root failed an independent check (CLI exit 4)."""


class ClusterError(RuntimeError):
    """A --scheduler jetshape cannot run the work on: no answer, refused, no workers (CLI exit 2)."""

    def __init__(self, address: str, message: str):
        super().__init__(f"{address}: {message}")
        self.address = address
        self.message = message
