"""SPIR-V reflection for the checks a compiler does not make: does a fragment shader write its output?

Takes the SPIR-V words glslang produced for a stage; hands back facts about it (here: whether any
instruction stores to the Output variable named `out_color`). A custom fragment shader that never
writes `out_color` compiles cleanly and draws undefined values (transparent black on lavapipe), so
spirv.py warns about it. Reading the module's instructions is cheap (a pass over a few kilobytes) and
needs no extra tool.
"""

from __future__ import annotations

import array

_MAGIC = 0x07230203
_OP_NAME, _OP_FUNCTION_CALL, _OP_VARIABLE, _OP_STORE, _OP_COPY_MEMORY = 5, 57, 59, 62, 63
_OP_ACCESS_CHAINS = (65, 66, 67)  # OpAccessChain, OpInBoundsAccessChain, OpPtrAccessChain
_STORAGE_OUTPUT = 3


def _instructions(spirv: bytes):
    words = array.array("I", spirv)
    if words and words[0] != _MAGIC:
        words.byteswap()
    if len(words) < 5 or words[0] != _MAGIC:
        raise ValueError("not a SPIR-V module")
    i = 5
    while i < len(words):
        count, opcode = words[i] >> 16, words[i] & 0xFFFF
        if count == 0:
            raise ValueError("malformed SPIR-V instruction")
        yield opcode, words[i + 1:i + count]
        i += count


def _string(operands) -> str:
    raw = b"".join(w.to_bytes(4, "little") for w in operands)
    return raw.split(b"\0", 1)[0].decode("utf-8", "replace")


def writes_output(spirv: bytes, name: str = "out_color") -> bool:
    """True when some instruction stores to the Output variable `name` (or to a part of it); True as
    well when the module has no such variable, so the check never invents a problem."""
    names: dict[int, str] = {}
    outputs: set[int] = set()
    pointers: set[int] = set()  # the variable and every access chain into it
    stores: list[tuple[int, tuple]] = []
    for opcode, ops in _instructions(spirv):
        if opcode == _OP_NAME and len(ops) >= 2:
            names[ops[0]] = _string(ops[1:])
        elif opcode == _OP_VARIABLE and len(ops) >= 3 and ops[2] == _STORAGE_OUTPUT:
            outputs.add(ops[1])
        elif opcode in _OP_ACCESS_CHAINS and len(ops) >= 3 and ops[2] in pointers:
            pointers.add(ops[1])
        elif opcode in (_OP_STORE, _OP_COPY_MEMORY) and ops:
            stores.append((opcode, (ops[0],)))
        elif opcode == _OP_FUNCTION_CALL and len(ops) >= 3:
            stores.append((opcode, tuple(ops[3:])))  # a pointer passed on may be written by the callee
        if opcode == _OP_VARIABLE and len(ops) >= 3 and names.get(ops[1]) == name and ops[1] in outputs:
            pointers.add(ops[1])
    if not pointers:
        return True
    return any(p in pointers for _, targets in stores for p in targets)


_OP_DISCARDS = (252, 4416, 5380)  # OpKill, OpTerminateInvocation, OpDemoteToHelperInvocation


def discards(spirv: bytes) -> bool:
    """True when the module can discard a fragment (GLSL `discard`, `terminateInvocation`, `demote`)."""
    return any(opcode in _OP_DISCARDS for opcode, _ in _instructions(spirv))
