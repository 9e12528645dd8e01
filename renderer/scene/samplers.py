"""Samplers of custom shaders, bound by name: a fragment shader's `uniform sampler2D NAME;` lines.

Takes the text of a custom shader file; hands the loader the texture names it declares, each with its line
(the scene's [[textures]] entry of that name is what the line samples), and the compiler
(renderer/vulkan/spirv.py) the same text with each declaration given its set and binding,
`layout(set = 1, binding = k) uniform sampler2D NAME;` for the k-th declaration, on the same line, so
that glslang's errors keep the user's line numbers. The rule, for users, is in docs/shaders.md.
"""

from __future__ import annotations

import re

TEXTURE_SET = 1  # set 0 holds the uniform blocks (uniforms.glsl) and the capture records
# A declaration the renderer binds: alone on its line (a trailing // comment aside), without a layout.
_DECLARATION = re.compile(r"^([ \t]*)uniform[ \t]+sampler2D[ \t]+([A-Za-z_][A-Za-z0-9_]*)[ \t]*;[ \t]*$")
_RAW_DECLARATION = re.compile(r"^[ \t]*uniform[ \t]+sampler2D[ \t]+[A-Za-z_][A-Za-z0-9_]*[ \t]*;[ \t]*(//.*)?$")
_UNIFORM_SAMPLER = re.compile(r"\buniform\b.*\b[iu]?sampler\w*|\b[iu]?sampler\w*.*\buniform\b")


class SamplerError(Exception):
    """A sampler declaration the renderer cannot bind; `line` is its 1-based line in the file."""

    def __init__(self, message: str, line: int):
        super().__init__(message)
        self.line = line


def _code_lines(text: str) -> list[str]:
    """The file's lines with comments blanked (a block comment keeps its line breaks)."""
    i, n, in_block = 0, len(text), False
    chars = []
    while i < n:
        if in_block:
            if text.startswith("*/", i):
                in_block, i = False, i + 2
                chars.append(" ")
                continue
            chars.append("\n" if text[i] == "\n" else " ")
            i += 1
        elif text.startswith("/*", i):
            in_block, i = True, i + 2
            chars.append(" ")
        elif text.startswith("//", i):
            end = text.find("\n", i)
            i = n if end < 0 else end
        else:
            chars.append(text[i])
            i += 1
    return "".join(chars).split("\n")


def declarations(text: str, stage: str = "fragment") -> list[tuple[str, int]]:
    """(name, line) of each `uniform sampler2D NAME;` of a shader file, in order. A sampler uniform written
    any other way (with a layout, another sampler type, two on a line, in a vertex shader) is a SamplerError:
    the renderer could not bind it."""
    found: list[tuple[str, int]] = []
    raw = text.split("\n")
    for number, line in enumerate(_code_lines(text), start=1):
        match = _DECLARATION.match(line)
        if match is not None and not _RAW_DECLARATION.match(raw[number - 1]):
            match = None  # a block comment's end on the line: not a line of its own
        if match is None:
            if _UNIFORM_SAMPLER.search(line):
                raise SamplerError("the renderer binds a texture declared as `uniform sampler2D NAME;`, alone on "
                                   "its line and without a layout (NAME: a [[textures]] entry)", number)
            continue
        name = match.group(2)
        if stage != "fragment":
            raise SamplerError(f"`uniform sampler2D {name};` in a vertex shader: textures are bound to fragment "
                               "shaders only", number)
        if any(name == other for other, _ in found):
            raise SamplerError(f"`uniform sampler2D {name};` is declared twice", number)
        found.append((name, number))
    return found


def bound(text: str) -> str:
    """`text` with its k-th declaration written `layout(set = 1, binding = k) uniform sampler2D NAME;` in
    place: the same lines, so the compiler's line numbers are the file's."""
    lines = text.split("\n")
    code = _code_lines(text)
    k = 0
    for i, line in enumerate(code):
        match = _DECLARATION.match(line)
        if match is not None:
            indent, name = match.groups()
            lines[i] = f"{indent}layout(set = {TEXTURE_SET}, binding = {k}) uniform sampler2D {name};"
            k += 1
    return "\n".join(lines)
