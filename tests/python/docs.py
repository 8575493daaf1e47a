"""The documentation as files: README.md and the book's chapters in the order of docs/SUMMARY.md,
and the fenced code blocks in them. Shared by test_book.py and test_docs_examples.py."""

import re
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"

# The languages whose blocks are examples a reader runs; every other fence is shown, not run.
RUNNABLE = {"sh": "sh", "bash": "sh", "python": "python"}
NOT_RUN = re.compile(r"^<!--\s*not run:\s*(?P<reason>.*?)\s*-->$")
# A fence may be indented (a block inside a list item); its code is then dedented by as much.
FENCE = re.compile(r"^(?P<indent> *)(?P<fence>```+|~~~+)\s*(?P<info>[^`]*)$")


@dataclass
class Block:
    path: Path
    line: int  # 1-based line of the opening fence
    language: str  # the info string's first word, lower-cased ("" for none)
    code: str
    not_run: str | None  # the reason given in a `<!-- not run: ... -->` line right above, if any

    @property
    def runnable(self) -> bool:
        return self.language in RUNNABLE

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(REPO)}:{self.line}"


def chapters() -> list[Path]:
    """The chapters docs/SUMMARY.md links, in its order."""
    summary = (DOCS / "SUMMARY.md").read_text(encoding="utf-8")
    return [DOCS / target for target in re.findall(r"\]\(([^)#]+\.md)\)", summary)]


def documents() -> list[Path]:
    """README.md first (its first block builds what the others use), then the book in order."""
    return [REPO / "README.md", *chapters()]


def _dedent(line: str, indent: int) -> str:
    """A line of a block whose fence is indented by `indent`, without that indentation (and no more:
    the code's own indentation stays)."""
    if indent == 0:
        return line
    return line[indent:] if line[:indent].strip(" ") == "" else line.lstrip(" ")


def blocks(path: Path) -> list[Block]:
    found = []
    lines = path.read_text(encoding="utf-8").split("\n")
    i = 0
    while i < len(lines):
        opening = FENCE.match(lines[i])
        if not opening:
            i += 1
            continue
        indent, fence, info = len(opening.group("indent")), opening.group("fence"), opening.group("info").strip()
        language = re.split(r"[\s,]", info, maxsplit=1)[0].lower() if info else ""
        previous = next((lines[j].strip() for j in range(i - 1, -1, -1) if lines[j].strip()), "")
        marker = NOT_RUN.match(previous)
        end = i + 1
        while end < len(lines) and not lines[end].lstrip(" ").startswith(fence[0] * len(fence)):
            end += 1
        if end == len(lines):
            raise AssertionError(f"{path.relative_to(REPO)}:{i + 1}: a code fence that is never closed")
        code = "\n".join(_dedent(line, indent) for line in lines[i + 1 : end])
        found.append(Block(path, i + 1, language, code + "\n", marker.group("reason") if marker else None))
        i = end + 1
    return found
