"""Project errors: every failure a user can see is one of these.

InputError is bad input (exit 2) and knows where it came from: file, line, key.
RenderError is an internal or device failure (exit 1). The CLI prints either as
one line, `error: FILE:LINE: message`, and never a traceback. `one_line` escapes
what a message echoes from the input, so a key cannot write terminal escapes or a
forged second line.
"""

from __future__ import annotations


def one_line(text: str) -> str:
    """`text` with every non-printable character (newlines, ESC, BEL, U+2028...) escaped as Python does."""
    if text.isprintable():
        return text
    return "".join(ch if ch.isprintable() else repr(ch)[1:-1] for ch in text)


class RendererError(Exception):
    """Base of all project errors; `exit_code` is what the CLI returns."""

    exit_code = 1


class InputError(RendererError):
    """The user's input is wrong: a scene, a mesh, an image, a flag."""

    exit_code = 2

    def __new__(cls, *args, **kwargs):
        # Every InputError a caller meets is also Python's own kind (docs/api.md): one raised as a plain
        # InputError (a missing or malformed file, a shader that does not compile, a value out of range) is
        # an InputValueError; a value of the wrong type is raised as InputTypeError where it is found.
        return super().__new__(InputValueError if cls is InputError else cls, *args, **kwargs)

    def __init__(self, message: str, file: str | None = None, line: int | None = None,
                 key: str | None = None):
        self.message = message
        self.file = None if file is None else str(file)
        self.line = line
        self.key = key
        super().__init__(str(self))

    def __str__(self) -> str:
        where = ""
        if self.file is not None:
            where = self.file + (f":{self.line}" if self.line is not None else "") + ": "
        key = f"{self.key}: " if self.key else ""
        return one_line(f"{where}{key}{self.message}")


class InputTypeError(InputError, TypeError):
    """Bad input of the wrong Python type (a string where a number goes, an unknown keyword argument)."""


class InputValueError(InputError, ValueError):
    """Bad input of the right type and a wrong value (out of range, not one of the choices)."""


def input_error(message: str, file: str | None = None, line: int | None = None, key: str | None = None,
                python: type = ValueError) -> InputError:
    """The InputError that is also Python's `python` (TypeError or ValueError), for `raise`."""
    cls = InputTypeError if python is TypeError else InputValueError
    return cls(message, file=file, line=line, key=key)


def refuse_unexpected_keywords(function: str, given, allowed, listed: str = "options"):
    """Python's unexpected-keyword TypeError, as an InputError at the caller's line with a did-you-mean (or the
    `listed` ones): for the API's functions that take **options and check them themselves."""
    import difflib

    for name in given:
        if name not in allowed:
            close = difflib.get_close_matches(name, allowed, n=1)
            hint = f" (did you mean '{close[0]}'?)" if close else f" ({listed}: {', '.join(allowed)})"
            raise input_error(f"{function}() got an unexpected keyword argument '{name}'{hint}", *python_caller(),
                              python=TypeError)


def python_caller() -> tuple[str, int | None]:
    """File and line of the first frame outside the renderer package: the user's call into the API."""
    import os
    import sys

    package = os.path.normcase(os.path.dirname(os.path.abspath(__file__))) + os.sep
    frame = sys._getframe(1)
    while frame is not None and os.path.normcase(os.path.abspath(frame.f_code.co_filename)).startswith(package):
        frame = frame.f_back
    if frame is None:
        return "<code>", None
    name = frame.f_code.co_filename
    return (name if name.startswith("<") else shown_path(name)), frame.f_lineno


class RenderError(RendererError):
    """The renderer itself failed (Vulkan error, missing tool, internal bug)."""

    exit_code = 1


class ShaderWarning(UserWarning):
    """A shader compiled but will not draw what its author meant (e.g. never writes out_color). Its text is one
    printable line, as an InputError's is (a path may hold a newline)."""

    def __init__(self, message: str):
        super().__init__(one_line(str(message)))


def shown_path(path) -> str:
    """A path as error messages show it: relative to the current directory when inside it, else as given."""
    import os

    path = os.fspath(path)
    try:
        relative = os.path.relpath(path)
    except ValueError:  # another drive (Windows)
        return path
    return path if relative.startswith("..") else relative


def warnings_as_lines():
    """Show the project's warnings (ShaderWarning) as one `warning: message` line on stderr, each time."""
    import sys
    import warnings

    warnings.simplefilter("always", ShaderWarning)  # the compiler says each once per module: watch repeats it
    shown = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ShaderWarning):
            print(f"warning: {one_line(str(message))}", file=sys.stderr, flush=True)
        else:
            shown(message, category, filename, lineno, file, line)

    warnings.showwarning = show
