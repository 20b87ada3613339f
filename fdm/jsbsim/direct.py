"""Reading JSBSim property nodes from compiled code (the JSBSim plant's observation).

The JSBSim plant reads 44 properties after every observed run(). Through the Python
bindings each read is a method call (`FGPropertyNode.get_double_value()`, ~28 ns: 1.2 us for
the 44) and the values then cross into the compiled observation kernel as a 44-tuple (0.3 us
more). With compiled kernels the kernel reads them itself instead: it calls SimGear's
`SGPropertyNode::getDoubleValue() const` -- the C++ function that get_double_value() calls --
on each node, 0.3 us for all 44. Same function, same doubles: the records do not change.

Two things come from the jsbsim wheel's binary rather than from its Python API:
- the address of `SGPropertyNode::getDoubleValue() const`, an exported symbol of
  jsbsim/_jsbsim.so (`GETTER_SYMBOL`), found with ctypes;
- each node's `SGPropertyNode*`, the pointer the bindings' FGPropertyNode object holds. It
  is located, not assumed: of the pointer-sized words after the object header, the one word
  that is the same in two wrappers of one node and differs between wrappers of two nodes
  (in jsbsim 1.3.3: offset 24, after the Cython vtable pointer at 16).
`direct_reads` checks before anything is called: the jsbsim version is one this was verified
with (`VERIFIED_JSBSIM`), the symbol exists, the search finds exactly one word; then every
node read directly must give exactly the value get_double_value() gives (the plant checks
again after its trim, on the flight's real values). Anything else, and with Python kernels
(FTCBED_JIT=0), the plant reads through the bindings as before: the same numbers, slower.
The pointers are valid while the wrapper objects live: the plant keeps them with its exec.

Imported only when a JSBSim plant is built (it imports Numba when kernels are compiled).
"""
from __future__ import annotations

import ctypes
import os
from collections.abc import Sequence

import numpy as np

from ftcbed.fdm import jit

#: jsbsim versions whose wrapper layout and symbol were verified (pyproject pins 1.3.3)
VERIFIED_JSBSIM = ("1.3.3",)
#: SGPropertyNode::getDoubleValue() const, Itanium C++ ABI name
GETTER_SYMBOL = "_ZNK14SGPropertyNode14getDoubleValueEv"
_WORD = ctypes.sizeof(ctypes.c_void_p)
_HEADER = object.__basicsize__      # PyObject_HEAD: refcount and type


def _word(obj, offset: int) -> int:
    """The pointer-sized word at byte `offset` of the object `obj` (0 for NULL)."""
    return ctypes.c_void_p.from_address(id(obj) + offset).value or 0


def node_pointer_offset(same_a, same_b, other) -> int | None:
    """Byte offset of the SGPropertyNode* in an FGPropertyNode wrapper: the one word equal
    in `same_a` and `same_b` (two wrappers of one node) and different in `other` (a wrapper
    of another node), none of them NULL; None unless exactly one word qualifies."""
    size = type(same_a).__basicsize__
    if type(same_b) is not type(same_a) or type(other) is not type(same_a):
        return None
    found = [off for off in range(_HEADER, size - _WORD + 1, _WORD)
             if _word(same_a, off) == _word(same_b, off) != _word(other, off)
             and _word(same_a, off) and _word(other, off)]
    return found[0] if len(found) == 1 else None


def getter_address() -> int | None:
    """Address of SGPropertyNode::getDoubleValue() const in jsbsim's extension, or None."""
    import jsbsim
    path = os.path.join(os.path.dirname(jsbsim.__file__), "_jsbsim.so")
    try:
        fn = getattr(ctypes.CDLL(path), GETTER_SYMBOL)
    except (OSError, AttributeError):
        return None
    return ctypes.cast(fn, ctypes.c_void_p).value


def direct_reads(nodes: Sequence, probe) -> tuple[int, np.ndarray] | None:
    """(getter address, SGPropertyNode* of each of `nodes` as a uintp array) for
    `read_nodes`, or None when the kernels run as Python or anything does not check out.

    nodes: FGPropertyNode wrappers (kept alive by the caller). probe(path) -> a new wrapper
    of the node at `path` (the property manager's get_node), used to locate the pointer."""
    import jsbsim
    if not jit.enabled() or jsbsim.__version__ not in VERIFIED_JSBSIM or len(nodes) < 2:
        return None
    addr = getter_address()
    if addr is None:
        return None
    a, b = nodes[0], nodes[1]
    off = node_pointer_offset(a, probe(a.get_fully_qualified_name()), b)
    if off is None:
        return None
    ptrs = np.array([_word(n, off) for n in nodes], dtype=np.uintp)
    if not ptrs.all():
        return None
    reads = (addr, ptrs)
    return reads if agrees(reads, nodes) else None


def agrees(reads: tuple[int, np.ndarray], nodes: Sequence) -> bool:
    """True when every node read directly gives exactly (bit for bit) its
    get_double_value() now."""
    addr, ptrs = reads
    out = np.empty(len(ptrs))
    read_nodes(np.uintp(addr), ptrs, out)
    want = np.array([n.get_double_value() for n in nodes])
    return bool(np.array_equal(out.view(np.uint64), want.view(np.uint64)))


if jit.enabled():
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def _get_double(typingctx, getter, node):
        """getter(node) for a `double (*)(const SGPropertyNode*)` at address `getter`."""
        def codegen(context, builder, signature, args):
            fnty = ir.FunctionType(ir.DoubleType(), [ir.IntType(8).as_pointer()])
            fn = builder.inttoptr(args[0], fnty.as_pointer())
            return builder.call(fn, [builder.inttoptr(args[1], ir.IntType(8).as_pointer())])
        return types.float64(types.uintp, types.uintp), codegen

    @jit.kernel
    def read_nodes(getter, nodes, out):
        """out[i] = the double value of the property node at address nodes[i] (uintp),
        read by the function at address `getter` (`getter_address()`)."""
        for i in range(nodes.shape[0]):
            out[i] = _get_double(getter, nodes[i])
else:
    read_nodes = None
