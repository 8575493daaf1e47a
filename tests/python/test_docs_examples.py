"""Every example a reader can run, run: the `sh` and `python` blocks of README.md and of the book,
in the order a reader meets them (README first, then docs/SUMMARY.md's order), each from the
repository's root as the page says. A block that cannot run here carries a
`<!-- not run: reason -->` line right above it, and the reason is reported as the skip's.

README's first block is `./scripts/main.sh`: the blocks after it use what it builds and packages,
as a reader who follows the page from the top does."""

import os
import subprocess
import sys

import pytest

from docs import REPO, RUNNABLE, blocks, documents

ALL_BLOCKS = [block for path in documents() for block in blocks(path)]
EXAMPLES = [block for block in ALL_BLOCKS if block.runnable]
# One example may build, package or run a study: minutes on two cores, never more.
TIMEOUT_S = 900


def test_the_documents_have_examples_and_every_skip_says_why():
    assert len(EXAMPLES) >= 10, f"only {len(EXAMPLES)} runnable blocks found: is the parser reading the book?"
    for block in ALL_BLOCKS:
        if block.not_run is not None:
            assert block.not_run, f"{block.where}: `<!-- not run: -->` without a reason"
    # A shell or Python block under another name would be shown and never run.
    disguised = [b.where for b in ALL_BLOCKS if b.language in {"shell", "console", "zsh", "bash-session", "py", "python3", "pycon"}]
    assert disguised == [], f"fence these as sh or python (run) or text (shown): {disguised}"
    assert EXAMPLES[0].path.name == "README.md" and "scripts/main.sh" in EXAMPLES[0].code, (
        "README's first runnable block must be the main job, which builds what the examples use"
    )


def _interpreter(block):
    if RUNNABLE[block.language] == "python":
        return [str(REPO / ".venv" / "bin" / "python"), "-c", block.code]
    return ["bash", "-euo", "pipefail", "-c", block.code]


@pytest.mark.parametrize("block", EXAMPLES, ids=[block.where for block in EXAMPLES])
def test_example_runs(block):
    if block.not_run is not None:
        pytest.skip(f"not run: {block.not_run}")
    env = dict(os.environ)
    # A block that runs `python3` or `.venv/bin/python` gets the project's environment either way.
    env["PATH"] = f"{REPO / '.venv' / 'bin'}{os.pathsep}{env.get('PATH', '')}"
    proc = subprocess.run(
        _interpreter(block), cwd=REPO, env=env, capture_output=True, text=True, timeout=TIMEOUT_S, stdin=subprocess.DEVNULL
    )
    if proc.returncode != 0:
        pytest.fail(
            f"{block.where}: the {block.language} example exited {proc.returncode}\n--- the example ---\n{block.code}"
            f"--- stdout ---\n{proc.stdout[-3000:]}\n--- stderr ---\n{proc.stderr[-5000:]}",
            pytrace=False,
        )
    sys.stdout.write(proc.stdout[-500:])
