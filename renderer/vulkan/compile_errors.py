"""Compile-error mapping: glslang's log of a failed stage -> one error naming the user's files and lines.

Takes the stage, glslang's log, the user's shader file (None for the project's own shaders), the
defines, and a `rerun(defines, cascade)` that compiles the same source again; hands back an InputError
(the user's shader, exit 2) or a RenderError (the project's own shader, exit 1). Used by spirv.py on
the error path only, so a successful compile pays nothing for it.

- All errors, not only the first: glslang stops at the first error unless asked to cascade (-C), so
  the stage is compiled again with -C and every error of the user's files is listed (capped), each as
  FILE:LINE. -C can crash glslang on some inputs ("risks crash from accumulation of error
  recoveries"), so the first log is kept when the cascade yields nothing usable.
- A -D define is blamed only when the error comes from its expansion: the error's token is part of
  the expansion and not written on the line itself, or (a syntax error names no token) the error
  goes away when that define alone expands to `0`.
- `#version` in a user file: the renderer supplies it with the interface header, so say that.
- A sampler declared in an included file: the renderer binds only the shader file's own, so say that.
"""

from __future__ import annotations

import re
from collections.abc import Callable
from pathlib import Path

from ..errors import InputError, RenderError, shown_path

MAX_SHOWN = 8  # errors listed in the one error line; the rest are counted
_ERROR = re.compile(r"^ERROR: (.+?):(\d+): (.*)$")
_TOKEN = re.compile(r"^'(.*?)' :")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\d+\.?\d*(?:[eE][-+]?\d+)?|\S")
_STAGE_NAMES = {"vert": "vertex", "frag": "fragment"}
# Macros the renderer itself defines for a program (variant.ProgramKey.defines), never the user's.
_BUILTIN_DEFINE = re.compile(r"^(SHADING_|HAS_|CONSUMES_|FLAT_|PRECISION_)|^CAPTURE$")


def parse_errors(log: str, real_path: Callable[[str], str] = str) -> list[tuple[str, int, str]]:
    """(file, line, message) of each error glslang reported, in order, without its summary lines;
    `real_path` maps a file as glslang named it to the user's (spirv._Aliases)."""
    out = []
    for match in (_ERROR.match(line) for line in log.splitlines()):
        if match and "compilation terminated" not in match.group(3):
            out.append((real_path(match.group(1)), int(match.group(2)), match.group(3).strip()))
    return out


def compile_error(stage: str, log: str, user: Path | None, defines: dict, shader_dir: Path,
                  rerun: Callable[[dict, bool], str] | None = None, real_path: Callable[[str], str] = str,
                  include_dirs: list | None = None) -> Exception:
    errors = parse_errors(log, real_path)
    if not errors:
        linked = _link_error(stage, log, user, include_dirs or [])
        if linked is not None:
            return linked
        return RenderError(f"{stage} shader does not compile:\n{log.strip()}")
    file, line, message = errors[0]
    if user is None and Path(file).resolve().is_relative_to(shader_dir.resolve()):
        more = f" (and {len(errors) - 1} more error(s))" if len(errors) > 1 else ""
        return RenderError(f"{shown_path(file)}:{line}: the project's own shader does not compile: {message}{more}")
    # Otherwise the user's: their shader, or a file of theirs that an include directory put first.
    if rerun is not None:
        cascaded = parse_errors(rerun(defines, True), real_path)
        if cascaded and cascaded[0] == errors[0]:
            errors = cascaded
    wrapper = f"main.{stage}"
    own = [e for e in errors if Path(e[0]).name != wrapper]
    # The wrapper's own lines fail only as a follow-on of an error in the user's file (or when the
    # include of the user's file itself fails): show them only when nothing else is there.
    errors = own or [(str(user or file), None, errors[0][2])]
    seen, shown = set(), []
    for file, line, message in errors:
        item = (shown_path(file), line, _explain(file, line, message, stage, defines, rerun))
        if item not in seen:
            seen.add(item)
            shown.append(item)
    first_file, first_line, first_message = shown[0]
    rest = "".join(f"; {f}:{n}: {m}" if n is not None else f"; {f}: {m}" for f, n, m in shown[1:MAX_SHOWN])
    if len(shown) > MAX_SHOWN:
        rest += f"; (and {len(shown) - MAX_SHOWN} more error(s))"
    return InputError(f"{_STAGE_NAMES[stage]} shader does not compile: {first_message}{rest}",
                      file=first_file, line=first_line)


def _explain(file: str, line: int | None, message: str, stage: str, defines: dict, rerun) -> str:
    """The message, with what the user needs to know added: the #version rule, the define to blame."""
    message = message.rstrip()
    if message.startswith("'#version'"):
        return (f"'#version' : the renderer supplies #version and the interface header "
                f"(shaders/interface_{stage}.glsl) before this file; remove this line")
    if message.startswith("'binding' : sampler/texture/image requires layout(binding=X)"):
        # The renderer binds the samplers it finds in the shader file itself (renderer/scene/samplers.py).
        return (message + "; the renderer binds a texture declared as `uniform sampler2D NAME;` in the "
                "fragment shader file itself, not in an included file (docs/shaders.md)")
    if not line:
        return message
    try:
        text = Path(file).read_text().splitlines()[line - 1]
    except (OSError, IndexError, UnicodeDecodeError):
        return message
    blamed = [name for name in defines if not _BUILTIN_DEFINE.search(name)
              and re.search(rf"\b{re.escape(name)}\b", text)
              and _from_expansion(name, defines, text, file, line, message, rerun)]
    return message + "".join(f" (in the expansion of -D {name}={defines[name]})" for name in blamed)


def _from_expansion(name: str, defines: dict, text: str, file: str, line: int, message: str, rerun) -> bool:
    match = _TOKEN.match(message)
    token = match.group(1) if match else ""
    if token:
        if token not in _WORD.findall(str(defines[name])):
            return False
        # Written on the line itself (outside the macro's name)? Then the expansion may be innocent.
        if token not in _WORD.findall(re.sub(rf"\b{re.escape(name)}\b", " ", text)):
            return True
    if rerun is None:
        return False
    # Undecided by the token: the error is the define's when it vanishes with the define expanding to 0.
    again = parse_errors(rerun({**defines, name: "0"}, False))  # resolve() below sees through aliases
    return not any(Path(f).resolve() == Path(file).resolve() and n == line and m == message
                   for f, n, m in again)


_LINK = re.compile(r"^ERROR: Linking \w+ stage: (.*)$", re.MULTILINE)
_DEFINITION = re.compile(r"\b(?:void|float|int|uint|bool|[biud]?vec[234]|mat[234](?:x[234])?)\s+(\w+)\s*\(")


def _link_error(stage: str, log: str, user: Path | None, include_dirs: list) -> InputError | None:
    """A link error of the user's program (no main, a function declared and never defined) as an error at
    the user's file and line; None for anything else (the project's own shaders: a RenderError)."""
    match = _LINK.search(log)
    if match is None or user is None:
        return None
    import difflib

    message, shown = match.group(1).strip(), _STAGE_NAMES[stage]
    sources = _sources(user, include_dirs)
    if message.startswith("Missing entry point"):
        names = [(m.group(1), path, text.count("\n", 0, m.start()) + 1) for path, text in sources
                 for m in _DEFINITION.finditer(text)]
        close = difflib.get_close_matches("main", [n for n, _, _ in names], n=1, cutoff=0.5)
        if close:
            _, path, line = next(item for item in names if item[0] == close[0])
            return InputError(f"{shown} shader does not link: there is no main() (is '{close[0]}' meant to be "
                               "main?)", file=shown_path(path), line=line)
        return InputError(f"{shown} shader does not link: there is no main() function", file=shown_path(user))
    if message.startswith("No function definition (body) found"):
        rest = log[match.end():].lstrip().splitlines()
        name = rest[0].strip().partition("(")[0] if rest else ""
        if name:
            declared = re.compile(rf"\b{re.escape(name)}\s*\([^)]*\)\s*;")
            for path, text in sources:
                found = declared.search(text)
                if found:
                    return InputError(f"{shown} shader does not link: '{name}' is declared but never defined "
                                       "(no body)", file=shown_path(path), line=text.count("\n", 0, found.start()) + 1)
            return InputError(f"{shown} shader does not link: '{name}' is declared but never defined (no body)",
                               file=shown_path(user))
    return InputError(f"{shown} shader does not link: {message}", file=shown_path(user))


def _sources(user: Path, include_dirs: list) -> list[tuple[str, str]]:
    """(path, text without comments) of the user's file and what it includes, as the loader found them."""
    from .. import files

    seen: set = set()
    try:
        files.check_includes(Path(user), [Path(d) for d in include_dirs], seen)
    except InputError:
        seen = {str(Path(user).resolve())}
    out = []
    for path in sorted(seen, key=lambda p: p != str(Path(user).resolve())):  # the user's file first
        try:
            out.append((path, files.without_comments(Path(path).read_text(errors="replace"))))
        except OSError:
            continue
    return out
