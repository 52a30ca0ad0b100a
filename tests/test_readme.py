"""The README's examples are tests: every ```python block and every ``$ armtrack …`` line
of a ```console block runs as written, in a fresh temporary folder where ``examples/`` is
reachable as from the repository root. A block preceded by the line
``<!-- not tested: REASON -->`` is left out (set-up, the test command itself).

Each block runs on its own (a Python block in a new interpreter, so it must import what it
uses, without the ``test`` extra's packages, which the README's ``pip install .`` does not
install; the commands of one console block share one folder, in order), and must exit 0.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TIMEOUT_S = 600
_FENCE = re.compile(r"^```(\S*)\s*$")
_NOT_TESTED = re.compile(r"^<!--\s*not tested:\s*(.*?)\s*-->\s*$")


@dataclass(frozen=True)
class Block:
    line: int          # 1-based line of the opening fence
    lang: str
    text: str
    not_tested: str | None  # the reason, if marked

    @property
    def id(self) -> str:
        return f"{self.lang}-line{self.line}"


def parse_blocks(markdown: str) -> list[Block]:
    """Fenced code blocks with their language and their "not tested" reason, if any."""
    lines = markdown.splitlines()
    blocks, i = [], 0
    while i < len(lines):
        m = _FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, lang = i, m.group(1).lower()
        j = i + 1
        while j < len(lines) and not lines[j].startswith("```"):
            j += 1
        if j == len(lines):
            raise ValueError(f"README line {start + 1}: code block never closed")
        k = start - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        mark = _NOT_TESTED.match(lines[k]) if k >= 0 else None
        blocks.append(Block(start + 1, lang, "\n".join(lines[start + 1:j]) + "\n", mark.group(1) if mark else None))
        i = j + 1
    return blocks


#: ``$ armtrack …``, optionally after environment assignments (``$ PYTHONPATH=examples armtrack …``)
_COMMAND = re.compile(r"^\$ (\w+=\S* )*armtrack( |$)")


def console_commands(text: str) -> list[str]:
    """The ``$ armtrack …`` lines of a console block (``\\`` continues a line)."""
    out, current = [], None
    for raw in text.splitlines():
        line = raw.rstrip()
        if current is not None:
            current += " " + line.rstrip("\\").strip()
            if not line.endswith("\\"):
                out.append(current)
                current = None
            continue
        if _COMMAND.match(line):
            cmd = line[2:]
            if cmd.endswith("\\"):
                current = cmd.rstrip("\\").strip()
            else:
                out.append(cmd)
    if current is not None:
        out.append(current)
    return out


BLOCKS = parse_blocks(README.read_text(encoding="utf-8"))
TESTED = [b for b in BLOCKS if b.not_tested is None and b.lang in ("python", "console")]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src")] + ([env["PYTHONPATH"]] if env.get("PYTHONPATH") else []))
    env["MPLBACKEND"] = "Agg"
    return env


#: Modules of the ``test`` extra, by distribution: a README block runs after ``pip install .``
#: (the README's own install command), so the block must not need any of them.
_TEST_EXTRA_MODULES = {
    "pytest": ("pytest",), "hypothesis": ("hypothesis",), "pyyaml": ("yaml",), "dask": ("dask", "distributed"),
    "pandas": ("pandas",), "playwright": ("playwright",), "optuna": ("optuna",), "cmaes": ("cmaes",),
    "cryptography": ("cryptography",),
}


def _without_test_extras() -> str:
    """Python lines that make the ``test`` extra's modules unimportable (ImportError)."""
    import tomllib

    extra = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]["test"]
    dists = [re.split(r"[<>=!~\[ ;]", d, maxsplit=1)[0].lower() for d in extra]
    modules = [m for d in dists for m in _TEST_EXTRA_MODULES[d]]  # KeyError: a new test extra to map here
    return f"import sys\nfor _m in {modules!r}:\n    sys.modules[_m] = None\ndel _m, sys\n"


def test_readme_blocks_are_run_without_the_test_extras():
    code = _without_test_extras() + "import pandas\n"
    proc = subprocess.run([sys.executable, "-"], input=code, env=_env(), capture_output=True, text=True, timeout=60)
    assert proc.returncode != 0 and "ModuleNotFoundError: import of pandas halted" in proc.stderr


def _folder(tmp_path: Path) -> Path:
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    return tmp_path


def _check(proc: subprocess.CompletedProcess, what: str) -> None:
    assert proc.returncode == 0, (
        f"README {what} exited {proc.returncode}\n--- stdout\n{proc.stdout[-3000:]}\n--- stderr\n{proc.stderr[-3000:]}"
    )


@pytest.mark.parametrize("block", TESTED, ids=[b.id for b in TESTED])
def test_readme_block_runs_as_written(block: Block, tmp_path, monkeypatch, capsys):
    cwd = _folder(tmp_path)
    if block.lang == "python":
        # a new interpreter: the block must import what it uses, and what it registers
        # (controllers) does not leak into other tests
        proc = subprocess.run([sys.executable, "-"], input=_without_test_extras() + block.text, cwd=cwd, env=_env(),
                              capture_output=True, text=True, timeout=TIMEOUT_S)
        _check(proc, f"python block at line {block.line}")
        return
    commands = console_commands(block.text)
    assert commands, f"README console block at line {block.line} has no '$ armtrack' line; mark it not tested"
    from armtrack.cli import main

    monkeypatch.chdir(cwd)
    for cmd in commands:
        words = shlex.split(cmd)
        assignments = dict(w.split("=", 1) for w in words[:words.index("armtrack")])
        argv = words[words.index("armtrack") + 1:]
        if assignments or "--import" in argv:
            # the user's environment, or a module whose registrations must not leak into other
            # tests: a new interpreter, started as the console script is (-P: the current
            # folder is not on its path)
            env = _env()
            for key, value in assignments.items():
                env[key] = os.pathsep.join([value, env[key]]) if key == "PYTHONPATH" else value
            proc = subprocess.run([sys.executable, "-P", "-m", "armtrack.cli", *argv], cwd=cwd, env=env,
                                  capture_output=True, text=True, timeout=TIMEOUT_S)
            _check(proc, f"line {block.line}: `{cmd}`")
            continue
        # `armtrack` is the console script of armtrack.cli:main: call it in this process
        # (a new interpreter per command would only add its start-up time)
        code = main(argv)
        out, err = capsys.readouterr()
        assert code == 0, f"README line {block.line}: `{cmd}` exited {code}\n--- stdout\n{out[-3000:]}\n--- stderr\n{err[-3000:]}"


def test_readme_examples_are_collected():
    # the library examples, the custom controller and the command lines at least
    assert sum(b.lang == "python" for b in TESTED) >= 3
    assert sum(len(console_commands(b.text)) for b in TESTED if b.lang == "console") >= 5


def test_every_command_in_the_readme_is_tested_or_marked():
    # a shell block or an indented block with an armtrack command would escape the tests
    for b in BLOCKS:
        if b.not_tested is not None:
            assert b.not_tested, f"README line {b.line}: 'not tested' needs a reason"
            continue
        if b.lang not in ("python", "console"):
            assert not re.search(r"(^|\$ )armtrack ", b.text, re.M), (
                f"README line {b.line}: an armtrack command in a ```{b.lang} block is never run; use ```console")
    text = README.read_text(encoding="utf-8")
    indented = [ln for ln in text.splitlines() if re.match(r"^( {4}|\t)\s*\$? ?armtrack ", ln)]
    assert not indented, f"indented (untested) armtrack commands in the README: {indented}"


def test_parser_on_a_sample():
    sample = (
        "intro\n\n<!-- not tested: needs a robot -->\n```console\n$ armtrack plan --robot x\n```\n\n"
        "```console\n$ armtrack robots\nname dof\n$ armtrack simulate a.toml \\\n    --out b\n```\n"
        "```python\nprint(1)\n```\n```toml\nx = 1\n```\n"
    )
    blocks = parse_blocks(sample)
    assert [(b.lang, b.line, b.not_tested) for b in blocks] == [
        ("console", 4, "needs a robot"), ("console", 8, None), ("python", 14, None), ("toml", 17, None)]
    assert console_commands(blocks[1].text) == ["armtrack robots", "armtrack simulate a.toml --out b"]
    assert console_commands("$ PYTHONPATH=x armtrack simulate a.toml\n$ echo armtrack\n") == [
        "PYTHONPATH=x armtrack simulate a.toml"]
    with pytest.raises(ValueError, match="never closed"):
        parse_blocks("```python\nx = 1\n")
