"""Kernels loaded from numba's on-disk cache without their LLVM modules in memory.

A kernel numba loads from its cache (`cache=True`) comes with two things:
its machine code, which runs, and the LLVM bitcode of its whole call tree,
which numba parses into an LLVM module at load time and keeps, in case a
kernel compiled later calls this one and has to link it in. The parsed
modules are a few MB per process (the footprint fill and the inflation
kernels are the largest) and, once every kernel is loaded, are never used
again unless a new kernel is compiled against them.

`install()` makes numba keep each cached kernel's bitcode bytes instead (a
fraction of the size) and parse them again only when something links
against the kernel: the symbols are registered with the execution engine
at load time exactly as before, and linking sees the same module. Kernels
compiled in this process are not touched.

It changes numba's `CPUCodeLibrary` for the whole process, so the node calls
it for its own process; a program embedding the library may call it too.
It checks the numba internals it relies on and does nothing (returns False)
when they are not there.
"""

import threading

_lock = threading.Lock()
_installed = False


def _library_class():
    try:
        from llvmlite import binding
        from numba.core import codegen
    except ImportError:
        return None, None
    cls = getattr(codegen, "CPUCodeLibrary", None)
    if cls is None or not all(hasattr(cls, name) for name in ("_unserialize", "_get_module_for_linking")):
        return None, None
    return cls, binding


def install():
    """Patch numba so cached kernels keep bitcode, not parsed modules. True when active."""
    global _installed
    with _lock:
        if _installed:
            return True
        cls, binding = _library_class()
        if cls is None:
            return False
        unserialize = cls._unserialize.__func__
        get_module_for_linking = cls._get_module_for_linking

        def lean_unserialize(klass, codegen, state):
            library = unserialize(klass, codegen, state)
            _name, kind, data = state
            if kind == "object" and getattr(library, "_shared_module", None) is not None:
                # numba has registered the module's symbols with its engine;
                # the module itself is only needed to link it elsewhere
                library._lean_bitcode = data[1]
                library._shared_module = None
            return library

        def linking_module(library):
            bitcode = getattr(library, "_lean_bitcode", None)
            if bitcode is not None and library._shared_module is None:
                library._shared_module = binding.parse_bitcode(bitcode)
                library._lean_bitcode = None
            return get_module_for_linking(library)

        cls._unserialize = classmethod(lean_unserialize)
        cls._get_module_for_linking = linking_module
        _installed = True
        return True
