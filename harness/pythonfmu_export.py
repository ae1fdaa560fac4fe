"""pythonfmu 0.7.0's export library without its exit-time double teardown (tools/pythonfmu_export/README.md).

Every pythonfmu FMU ships a copy of pythonfmu's C++ wrapper, libpythonfmu-export.so, renamed to
binaries/linux64/<modelIdentifier>.so. In 0.7.0 that library releases its Python state twice when the
host process exits: once from the C++ static destructor of a file-level std::shared_ptr (an atexit
handler), then again from a library destructor, onLibraryUnload(), that glibc runs later from _dl_fini.
The second release reads and writes the freed control block, and hosts abort with "free(): corrupted ...".

The fix is a no-op onLibraryUnload(): the static destructor alone then ends the interpreter, exactly once,
at exit() (dlclose() never unloads this library). The 0.7.0 sdist ships only the prebuilt library (its
C++ sources are not in it), so the fix is applied to those bytes: 5 bytes of code, in the one function, of
a library identified by its SHA-256. Nothing else in the library changes, so its run-time dependencies
stay those of pythonfmu's own.

This module depends on the standard library only; `patch_fmu` is the build step.
"""

from __future__ import annotations

import hashlib
import os
import struct
import tempfile
import zipfile
from pathlib import Path

PYTHONFMU_VERSION = "0.7.0"
# pythonfmu-0.7.0: pythonfmu/resources/binaries/linux64/libpythonfmu-export.so, as on PyPI.
ORIGINAL_SHA256 = "4be156a552c16f30eb4395805c59855d8d4086056d0f165442565f6c5fbac0c9"
FIXED_SHA256 = "7134b323b46044804ee7252d29c5e2e2908e625029eb063559cb625e79367a1e"
# (anonymous namespace)::onLibraryUnload(), the .fini_array entry of PySlaveInstance.cpp.
SYMBOL = "_ZN12_GLOBAL__N_115onLibraryUnloadEv"
# endbr64; jmp finalizePythonInterpreter@plt  ->  endbr64; ret; 4-byte nop (the jmp's length, so the
# function still disassembles cleanly).
ORIGINAL_CODE = bytes.fromhex("f30f1efae937dcffff")
FIXED_CODE = bytes.fromhex("f30f1efac30f1f4000")
LIBRARY_GLOB = "binaries/linux64/*.so"
# The wrapper's name in an FMU that has the project's loader as its binary (harness.fmu_loader).
WRAPPER_NAME = "pythonfmu-export.so"

_SHT_SYMTAB = 2


class ExportLibraryError(RuntimeError):
    """The library or FMU is not the pythonfmu 0.7.0 build this fix was made for."""


def symbol_offset(elf: bytes, name: str) -> int:
    """File offset of the code of the symbol `name` in a 64-bit little-endian ELF file (its .symtab)."""
    if elf[:6] != b"\x7fELF\x02\x01":
        raise ExportLibraryError("not a 64-bit little-endian ELF file")
    (shoff,) = struct.unpack_from("<Q", elf, 0x28)
    shentsize, shnum = struct.unpack_from("<HH", elf, 0x3A)
    sections = [struct.unpack_from("<IIQQQQIIQQ", elf, shoff + i * shentsize) for i in range(shnum)]
    wanted = name.encode()
    for _, sh_type, _, _, offset, size, link, _, _, entsize in sections:
        if sh_type != _SHT_SYMTAB:
            continue
        strtab_offset = sections[link][4]
        for pos in range(offset, offset + size, entsize):
            st_name, _, _, st_shndx, st_value, _ = struct.unpack_from("<IBBHQQ", elf, pos)
            end = elf.index(b"\0", strtab_offset + st_name)
            if elf[strtab_offset + st_name : end] == wanted:
                sh_addr, sh_offset = sections[st_shndx][3], sections[st_shndx][4]
                return st_value - sh_addr + sh_offset
    raise ExportLibraryError(f"symbol {name} not found (stripped library?)")


def fixed_library(library: bytes) -> bytes:
    """The fixed export library for pythonfmu 0.7.0's original; an already fixed one is returned as is."""
    digest = hashlib.sha256(library).hexdigest()
    if digest == FIXED_SHA256:
        return library
    if digest != ORIGINAL_SHA256:
        raise ExportLibraryError(
            f"export library with SHA-256 {digest} is not pythonfmu {PYTHONFMU_VERSION}'s linux64 "
            f"libpythonfmu-export.so ({ORIGINAL_SHA256}); the exit fix is made for that build only"
        )
    at = symbol_offset(library, SYMBOL)
    if library[at : at + len(ORIGINAL_CODE)] != ORIGINAL_CODE:
        raise ExportLibraryError(f"unexpected code at {SYMBOL} (offset {at:#x})")
    fixed = library[:at] + FIXED_CODE + library[at + len(FIXED_CODE) :]
    if hashlib.sha256(fixed).hexdigest() != FIXED_SHA256:
        raise ExportLibraryError("the fixed library does not have the expected SHA-256")
    return fixed


def patch_fmu(fmu_path: Path) -> None:
    """Replace the FMU's binaries/linux64/*.so with the fixed library, in place and atomically."""
    fmu_path = Path(fmu_path)
    with zipfile.ZipFile(fmu_path) as src:
        items = src.infolist()
        libraries = [i.filename for i in items if Path(i.filename).match(LIBRARY_GLOB)]
        # Beside the project's loader, only the wrapper is pythonfmu's.
        wrappers = [name for name in libraries if Path(name).name == WRAPPER_NAME]
        libraries = wrappers or libraries
        if not libraries:
            raise ExportLibraryError(f"{fmu_path}: no {LIBRARY_GLOB} in the FMU")
        contents = {i.filename: src.read(i.filename) for i in items}
    try:
        fixed = {name: fixed_library(contents[name]) for name in libraries}
    except ExportLibraryError as exc:
        raise ExportLibraryError(f"{fmu_path}: {exc}") from exc
    if all(fixed[name] == contents[name] for name in libraries):
        return
    # Written next to the FMU and renamed over it, so a failure never leaves a half-written FMU.
    fd, tmp = tempfile.mkstemp(prefix=f".{fmu_path.name}.", dir=fmu_path.parent)
    try:
        with os.fdopen(fd, "wb") as out, zipfile.ZipFile(out, "w") as dst:
            for item in items:
                dst.writestr(item, fixed.get(item.filename, contents[item.filename]))
        os.chmod(tmp, fmu_path.stat().st_mode & 0o7777)
        os.replace(tmp, fmu_path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
