"""The README's promises: its test command is the one CI runs, its Python example runs."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _bash_blocks():
    return re.findall(r"```bash\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)


def _lines_running(script: str, command: str) -> list[str]:
    """The lines of a shell script that run `command` whole: the line is the command, or the command
    then `|| ...`. A commented-out copy, or one inside a longer line (an `echo "..."`), is not one."""
    lines = (line.strip() for line in script.splitlines())
    return [line for line in lines if line == command or line.startswith(command + " || ")]


def test_ci_runs_the_readme_test_command_verbatim():
    test_command = _bash_blocks()[1].strip()
    assert "\n" not in test_command and "pytest" in test_command and "ctest" in test_command
    assert len(_lines_running((ROOT / ".ci" / "run").read_text(), test_command)) == 1


def test_a_commented_out_or_echoed_command_is_not_run():
    command = "pytest && ctest"
    assert _lines_running(f"# {command}\necho '{command}'\n  {command}x\n", command) == []
    assert _lines_running(f"  {command} || exit 1\n", command) == [f"{command} || exit 1"]


def test_readme_python_example_runs():
    code = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)[0]
    exec(compile(code.replace("until=1.0", "until=0.01"), "README.md", "exec"), {})
