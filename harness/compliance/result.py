"""The outcome of one compliance check, shared by every group of the gate."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class CheckResult:
    """One gate check: its name, whether it passed, and the evidence (one line per finding)."""

    name: str
    passed: bool
    details: list[str] = field(default_factory=list)

    def line(self) -> str:
        return f"[{'PASS' if self.passed else 'FAIL'}] {self.name}"
