"""Validation of generated shaders with glslangValidator (Khronos reference
compiler, Debian package glslang-tools)."""

from __future__ import annotations

import shutil
import subprocess

from ..core.errors import ShaderError, UsageError

INSTALL_HINT = "install glslang-tools (Debian/Ubuntu: apt-get install glslang-tools)"


def glslang_path() -> str | None:
    """Path of glslangValidator, or None when it is not installed."""
    return shutil.which("glslangValidator")


def glslang_version() -> str | None:
    """First line of ``glslangValidator --version``, or None."""
    exe = glslang_path()
    if exe is None:
        return None
    out = subprocess.run([exe, "--version"], capture_output=True, text=True, check=False)
    return out.stdout.splitlines()[0].strip() if out.stdout else None


def validate(source: str, stage: str = "frag") -> None:
    """Raise ShaderError unless glslangValidator accepts ``source`` for ``stage``
    (``frag`` or ``vert``); the ``#version`` line picks desktop GLSL or ES."""
    exe = glslang_path()
    if exe is None:
        raise UsageError(f"glslangValidator not found: {INSTALL_HINT}")
    out = subprocess.run([exe, "--stdin", "-S", stage], input=source, capture_output=True,
                         text=True, check=False)
    if out.returncode != 0:
        log = "\n".join(line for line in out.stdout.splitlines() if "ERROR" in line)
        raise ShaderError(f"glslangValidator rejected the generated {stage} shader:\n"
                          f"{log or out.stdout or out.stderr}")
