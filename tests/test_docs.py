"""Every ``uavplan`` command line of the README and docs runs as written.

The lines run in order (later ones read what earlier ones wrote; a line repeated in another
document runs once), in this process, in an empty folder with a copy of the repository's
``examples/``. Lines that set a budget (seeds, iterations, frames) get a tiny
one appended — a repeated option takes its last value — so the suite stays quick; lines with a
placeholder for a cluster address or a vehicle's link cannot run without one and are left out.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from uavplan.cli import main

ROOT = Path(__file__).resolve().parents[1]
DOCUMENTS = ("README.md", "docs/bench.md", "docs/results.md", "docs/model.md",
             "docs/geographic.md", "docs/missions.md")
#: Lines that name a machine only a cluster or a vehicle has.
PLACEHOLDERS = ("SCHEDULER", "<address>", "<the six scenarios>", "--connect")
#: Tiny budgets appended per subcommand.
BUDGETS = {
    "plan": "--iterations 20",
    "compare": "--seeds 1 --set iterations=10 --workers 1",
    "reproduce": "--seeds 1 --iterations 5 --workers 1",
    "simulate": "--set iterations=30",
    "animate": "--frames 4",
}
#: Exit 1 is a documented outcome of these (some run did not succeed on a tiny budget).
MAY_FAIL_RUNS = ("compare", "reproduce")


def _code_lines(text: str) -> list[str]:
    """The lines of the bash blocks, continuations joined and comments dropped, and every
    inline span that is a ``uavplan`` command with arguments (not a mere mention of one)."""
    lines = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.replace("\\\n", " ").splitlines():
            command = re.sub(r"\s+#.*$", "", line).strip()
            if command and not command.startswith("#"):
                lines.append(command)
    spans = (" ".join(span.split()) for span in re.findall(r"`(uavplan [^`]+)`", text))
    return lines + [span for span in spans if len(span.split()) > 2]


def documented_commands() -> list[str]:
    """Each ``uavplan`` invocation of the documents, in their order (``&&`` chains split)."""
    commands = []
    for document in DOCUMENTS:
        for line in _code_lines((ROOT / document).read_text()):
            for part in line.split("&&"):
                command = part.strip().replace(".venv/bin/uavplan", "uavplan")
                if command.startswith("uavplan ") and not any(p in command
                                                               for p in PLACEHOLDERS):
                    commands.append(command)
    return commands


#: The population of the waypoint-encoding planners, when a compare lists one.
WAYPOINT_BUDGET = "--set pop_size=6"


def _with_budget(command: str) -> str:
    subcommand = command.split()[1]
    if subcommand not in BUDGETS or (subcommand == "plan" and "--iterations" in command):
        return command
    budget = BUDGETS[subcommand]
    if subcommand == "compare" and re.search(r"\b(pso|ga|de|fa|cmaes)\b", command):
        budget += " " + WAYPOINT_BUDGET
    return f"{command} {budget}"


def test_the_documents_have_the_commands_users_copy() -> None:
    commands = documented_commands()
    subcommands = {c.split()[1] for c in commands}
    assert {"validate", "plan", "evaluate", "compare", "reproduce", "schema", "export",
            "animate", "view", "simulate", "generate", "bench"} <= subcommands
    assert "uavplan bench summarize rows.jsonl" in commands


def _run(command: str, capsys) -> tuple[int, str]:
    """Run one command line in this process (the shell's ``>`` honoured); (exit code, stderr)."""
    arguments, _, target = command.partition(" > ")
    with pytest.raises(SystemExit) as info:
        main(shlex.split(arguments)[1:])
    out, err = capsys.readouterr()
    if target:
        Path(target.strip()).write_text(out)
    return info.value.code, err


def test_every_documented_command_runs_as_written(tmp_path, monkeypatch, capsys) -> None:
    shutil.copytree(ROOT / "examples", tmp_path / "examples")  # what they write stays here
    monkeypatch.chdir(tmp_path)
    for command in dict.fromkeys(_with_budget(c) for c in documented_commands()):
        code, err = _run(command, capsys)
        allowed = (0, 1) if command.split()[1] in MAY_FAIL_RUNS else (0,)
        assert code in allowed, f"{command}: {err[-800:]}"
    assert (tmp_path / "scenario.schema.json").read_text().startswith("{")
    assert (tmp_path / "sim" / "flown.kml").is_file()


@pytest.mark.parametrize("document", DOCUMENTS)
def test_documents_name_only_shipped_example_files(document) -> None:
    for path in re.findall(r"examples/[\w./-]*[\w]", (ROOT / document).read_text()):
        assert (ROOT / path).exists(), f"{document} names {path}"


def test_the_example_planner_runs_and_passes_the_contract() -> None:
    """docs/architecture.md's planner, registered in a fresh process, passes every check of
    tests/test_contract.py by registering alone."""
    text = (ROOT / "docs" / "architecture.md").read_text()
    example = re.search(r"## Adding a planner.*?```python\n(.*?)```", text, flags=re.S)
    assert example is not None
    program = example.group(1) + textwrap.dedent("""
        import test_contract
        for check in test_contract.CHECKS:
            check("straight")
        print("contract ok")
        """)
    done = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True,
                          cwd=ROOT / "tests", timeout=300)
    assert done.returncode == 0 and "contract ok" in done.stdout, done.stderr
