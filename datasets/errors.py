"""One exception type for bad user input, so the CLI can print one line and exit 2."""


class UserError(Exception):
    """Bad input from the user: an unknown name, a bad number, a missing or corrupt file."""


def exception_line(e: BaseException) -> str:
    """'Type: message', its first line only: how a caught exception is named in a one-line error."""
    return f"{type(e).__name__}: {e}".splitlines()[0]


def unknown(kind: str, name: str, choices) -> UserError:
    """The standard error for a name that is not registered, listing the valid choices."""
    return UserError(f"unknown {kind} {name!r}; valid choices: {', '.join(sorted(choices))}")


class NonFiniteError(RuntimeError):
    """A loss, reward, diagnostic or return became NaN or infinite: the run is recorded as failed."""
