"""Errors that name the input at fault and the problem, for users to read."""


class Rp1mError(Exception):
    """Base class of every error rp1m-bench raises on purpose."""


class SongError(Rp1mError):
    """A piece or song id that cannot be turned into goals."""

    def __init__(self, source: str, problem: str) -> None:
        self.source = source
        self.problem = problem
        super().__init__(f"{source}: {problem}")


class ActorError(Rp1mError):
    """An actor spec that cannot be built."""
