"""The command-line error class, in a module of its own so that ``python -m validate.cli`` (where the CLI module runs as
``__main__``) and the commands (which import ``validate.cli``) catch one and the same class."""


class UserError(Exception):
    """A mistake in how a command was called (not a bug): printed as one line, exit 2."""
